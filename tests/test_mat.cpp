// MAT-files (results/mat.hpp): names, both formats read back with matio itself, the CLI's .mat
// outputs against its CSVs. (tests/python/test_mat.py reads them with scipy.io and h5py.)
#include <gtest/gtest.h>
#include <matio.h>

#include <memory>
#include <ostream>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/results/mat.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {

// the test names show the format, not its bytes
void PrintTo(MatFormat f, std::ostream* os) { *os << "MAT " << MatFormatName(f); }

namespace {

using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFree>;

MatPtr Open(const std::filesystem::path& p) { return MatPtr(Mat_Open(p.c_str(), MAT_ACC_RDONLY)); }

std::vector<double> ReadVector(mat_t* m, const std::string& name) {
  VarPtr v(Mat_VarRead(m, name.c_str()));
  if (!v || v->class_type != MAT_C_DOUBLE || v->rank != 2) return {};
  const auto* d = static_cast<const double*>(v->data);
  return std::vector<double>(d, d + v->dims[0] * v->dims[1]);
}

std::u16string Chars(const matvar_t* v) {
  const auto* d = static_cast<const char16_t*>(v->data);
  return std::u16string(d, d + v->dims[0] * v->dims[1]);
}

std::u16string ReadString(mat_t* m, const std::string& name) {
  VarPtr v(Mat_VarRead(m, name.c_str()));
  if (!v || v->class_type != MAT_C_CHAR) return u"<missing>";
  return Chars(v.get());
}

std::vector<std::u16string> ReadStrings(mat_t* m, const std::string& name) {
  VarPtr v(Mat_VarRead(m, name.c_str()));
  std::vector<std::u16string> out;
  if (!v || v->class_type != MAT_C_CELL) return out;
  for (std::size_t i = 0; i < v->dims[0] * v->dims[1]; ++i)
    out.push_back(Chars(Mat_VarGetCell(v.get(), static_cast<int>(i))));
  return out;
}

std::u16string U16(const std::string& ascii) { return std::u16string(ascii.begin(), ascii.end()); }

TEST(MatNames, ValidMatlabIdentifiers) {
  EXPECT_EQ(MatVariableName("q1"), "q1");
  EXPECT_EQ(MatVariableName("E_kin"), "E_kin");
  EXPECT_EQ(MatVariableName("finger.stiffness[0]"), "finger_stiffness_0");
  EXPECT_EQ(MatVariableName("finger.damping"), "finger_damping");
  EXPECT_EQ(MatVariableName("a__b"), "a__b");
  EXPECT_EQ(MatVariableName("x_"), "x_");
  EXPECT_EQ(MatVariableName("2nd"), "x2nd");
  EXPECT_EQ(MatVariableName("_t"), "x_t");
  EXPECT_EQ(MatVariableName(""), "x");
  EXPECT_EQ(MatVariableName("end"), "end_");
  EXPECT_EQ(MatVariableName("T (deg C)"), "T_deg_C");
  EXPECT_EQ(MatVariableName(std::string(80, 'a')).size(), 63u);
  EXPECT_EQ(MatVariableNames({"a.b", "a_b", "a[b]"}),
            (std::vector<std::string>{"a_b", "a_b_2", "a_b_3"}));
  EXPECT_EQ(MatVariableNames({"run"}, {"run"}), (std::vector<std::string>{"run_2"}));
  EXPECT_TRUE(IsMatPath("x.mat"));
  EXPECT_TRUE(IsMatPath("dir/X.MAT"));
  EXPECT_FALSE(IsMatPath("x.csv"));
  EXPECT_FALSE(IsMatPath("mat"));
  EXPECT_EQ(ParseMatFormat("7.3", "--mat-format"), MatFormat::kV73);
  try {
    ParseMatFormat("7", "--mat-format");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--mat-format 7: expected 5 or 7.3 (the MAT-file version)");
  }
}

class MatFormats : public ::testing::TestWithParam<MatFormat> {};

TEST_P(MatFormats, EveryKindOfVariableReadsBack) {
  const auto dir = TempDir(std::string("mat_kinds_") + MatFormatName(GetParam()));
  const auto path = dir / "k.mat";
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  WriteMatFile(path, GetParam(), [&](MatWriter& w) {
    w.Vector("v", std::vector<double>{1.5, -2.25, 1e-300});
    w.Vector("empty", std::vector<double>{});
    w.Matrix("m", m);
    w.Scalar("s", 42.0);
    w.String("text",
             "T in \xc2\xb0"
             "C\nline 2");  // UTF-8 in
    w.String("no_text", "");
    w.Strings("cells", {"finger.stiffness[0]", "", "x"});
    w.Strings("no_cells", {});
  });
  const MatPtr f = Open(path);
  ASSERT_TRUE(f);
  EXPECT_EQ(Mat_GetVersion(f.get()), GetParam() == MatFormat::kV5 ? MAT_FT_MAT5 : MAT_FT_MAT73);
  EXPECT_EQ(ReadVector(f.get(), "v"), (std::vector<double>{1.5, -2.25, 1e-300}));
  EXPECT_TRUE(ReadVector(f.get(), "empty").empty());
  VarPtr mv(Mat_VarRead(f.get(), "m"));
  ASSERT_TRUE(mv);
  EXPECT_EQ(mv->dims[0], 2u);
  EXPECT_EQ(mv->dims[1], 3u);
  EXPECT_EQ(ReadVector(f.get(), "m"), (std::vector<double>{1, 4, 2, 5, 3, 6}));  // column-major
  EXPECT_EQ(ReadVector(f.get(), "s"), std::vector<double>{42.0});
  EXPECT_EQ(ReadString(f.get(), "text"), u"T in \u00b0C\nline 2");
  EXPECT_EQ(ReadString(f.get(), "no_text"), u"");
  EXPECT_EQ(ReadStrings(f.get(), "cells"),
            (std::vector<std::u16string>{u"finger.stiffness[0]", u"", u"x"}));
  EXPECT_TRUE(ReadStrings(f.get(), "no_cells").empty());
}

// a bad variable name is a bug of the caller (std::invalid_argument, from the child process of a
// 7.3 file too); nothing is left behind
TEST_P(MatFormats, ABadNameIsRefusedAndLeavesNothing) {
  const auto dir = TempDir(std::string("mat_names_") + MatFormatName(GetParam()));
  EXPECT_THROW(WriteMatFile(dir / "a.mat", GetParam(),
                            [](MatWriter& w) {
                              w.Scalar("s", 42.0);
                              w.Scalar("s", 1.0);  // twice
                            }),
               std::invalid_argument);
  EXPECT_THROW(
      WriteMatFile(dir / "a.mat", GetParam(), [](MatWriter& w) { w.Scalar("not valid", 1.0); }),
      std::invalid_argument);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST_P(MatFormats, AnUnfinishedFileLeavesNothing) {
  const auto dir = TempDir(std::string("mat_abort_") + MatFormatName(GetParam()));
  try {
    WriteMatFile(dir / "a.mat", GetParam(), [](MatWriter& w) {
      w.Scalar("x", 1.0);
      throw std::runtime_error("stopped half way");
    });
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "stopped half way");
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  {
    OutputSet outputs;  // written, never committed
    WriteMatFile(outputs, dir / "a.mat", GetParam(), [](MatWriter& w) { w.Scalar("x", 1.0); });
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  try {
    WriteMatFile(dir / "missing" / "a.mat", GetParam(), [](MatWriter& w) { w.Scalar("x", 1.0); });
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  (dir / "missing" / "a.mat").string() + ": cannot write output file", 0),
              0u)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Both, MatFormats, ::testing::Values(MatFormat::kV5, MatFormat::kV73),
                         [](const auto& p) { return p.param == MatFormat::kV5 ? "v5" : "v73"; });

TEST(MatCli, SimulateMatHoldsTheCsvColumnsAndTheRunRecord) {
  const auto dir = TempDir("mat_cli_simulate");
  const std::string config = std::string(TCPFINGER_SOURCE_DIR) + "/examples/power_0.5W.toml";
  ASSERT_EQ(RunCli("simulate '" + config + "' -o r.csv", dir).exit_code, 0);
  for (const char* format : {"5", "7.3"}) {
    const auto r = RunCli("simulate '" + config + "' -o r.mat --mat-format " + format, dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const CsvTable csv = CsvTable::Read(dir / "r.csv");
    const MatPtr f = Open(dir / "r.mat");
    ASSERT_TRUE(f);
    std::vector<std::u16string> names;
    for (const auto& c : csv.columns()) {
      names.push_back(U16(c));
      EXPECT_EQ(ReadVector(f.get(), c), csv.Numbers(c)) << c;  // every column, exactly
    }
    EXPECT_EQ(ReadStrings(f.get(), "column_names"), names);
    EXPECT_EQ(ReadStrings(f.get(), "variable_names"), names);
    EXPECT_EQ(ReadString(f.get(), "run_record"), U16(ReadFile(dir / "r.config.toml")));
  }
  const auto bad = RunCli("simulate '" + config + "' -o r.mat --mat-format 6", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, "error: --mat-format 6: expected 5 or 7.3 (the MAT-file version)\n");
}

TEST(MatCli, SweepMatNamesTheParameters) {
  const auto dir = TempDir("mat_cli_sweep");
  const std::string config = std::string(TCPFINGER_SOURCE_DIR) + "/examples/sweep.toml";
  ASSERT_EQ(RunCli("sweep '" + config + "' -o s.csv", dir).exit_code, 0);
  ASSERT_EQ(RunCli("sweep '" + config + "' -o s.mat", dir).exit_code, 0);
  const std::string text = ReadFile(dir / "s.csv");
  const CsvTable csv = CsvTable::Parse(text.substr(text.find('\n') + 1), "s.csv");
  const MatPtr f = Open(dir / "s.mat");
  ASSERT_TRUE(f);
  EXPECT_EQ(ReadVector(f.get(), "run"), csv.Numbers("run"));
  EXPECT_EQ(ReadVector(f.get(), "finger_stiffness_0"), csv.Numbers("finger.stiffness[0]"));
  EXPECT_EQ(ReadVector(f.get(), "muscle_heat_loss"), csv.Numbers("muscle.heat_loss"));
  EXPECT_EQ(ReadVector(f.get(), "rmse_q1"), csv.Numbers("rmse_q1"));
  EXPECT_EQ(ReadStrings(f.get(), "parameter_names"),
            (std::vector<std::u16string>{u"finger.stiffness[0]", u"muscle.heat_loss",
                                         u"muscle.thermal_coefficient"}));
  EXPECT_EQ(ReadStrings(f.get(), "status").size(), 64u);
  EXPECT_EQ(ReadString(f.get(), "kind"), u"sweep");
}

}  // namespace
}  // namespace tcpfinger
