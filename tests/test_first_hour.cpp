// The mistakes a person makes in the first hour (tests/data/first_hour): values in the wrong
// unit run with a warning naming the key, the value and the likely mistake, and --strict makes
// each an error (exit code 2, no output); typos name the closest valid name.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;

const fs::path kFirstHour = fs::path(TCPFINGER_SOURCE_DIR) / "tests/data/first_hour";

// the text after "# <tag>: " on the file's first lines
std::string Tagged(const fs::path& file, const std::string& tag) {
  const std::string text = ReadFile(file), t = "# " + tag + ": ";
  const auto p = text.find(t);
  if (p == std::string::npos) return {};
  return text.substr(p + t.size(), text.find('\n', p) - p - t.size());
}

std::vector<fs::path> Cases() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kFirstHour))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(FirstHour, EachMistakeIsNamedAndStrictRefusesIt) {
  const fs::path dir = TempDir("first_hour");
  int warned = 0, refused = 0;
  for (const fs::path& f : Cases()) {
    SCOPED_TRACE(f.filename().string());
    const std::string warn = Tagged(f, "warn"), error = Tagged(f, "error");
    ASSERT_NE(warn.empty(), error.empty()) << "each case has one '# warn:' or '# error:' line";
    const fs::path out = dir / (f.stem().string() + ".csv");
    // without --strict: a warning runs, an error does not
    auto r = RunCli("simulate '" + f.string() + "' -o '" + out.string() + "'", dir);
    if (!warn.empty()) {
      EXPECT_EQ(r.exit_code, 0) << r.err;
      EXPECT_NE(r.err.find("warning: " + f.string() + ": " + warn + "\n"), std::string::npos)
          << "expected the warning '" << warn << "' in:\n"
          << r.err;
      EXPECT_TRUE(fs::exists(out));
      ++warned;
    } else {
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_NE(r.err.find(error), std::string::npos) << "expected '" << error << "' in: " << r.err;
    }
    fs::remove(out);
    // with --strict: exit code 2, one line with the same words, no output
    r = RunCli("simulate --strict '" + f.string() + "' -o '" + out.string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(warn.empty() ? error : warn + " (--strict)"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    ++refused;
  }
  EXPECT_GE(warned, 7);
  EXPECT_EQ(refused, static_cast<int>(Cases().size()));
}

// the bundled examples are plausible: no warning
TEST(FirstHour, TheExamplesRaiseNoWarning) {
  for (const char* name : {"reference_finger_fis.toml", "power_0.5W.toml", "power_1.0W.toml",
                           "power_1.5W.toml", "sweep.toml", "sensitivity.toml",
                           "sensitivity_sobol.toml", "fit/truth.toml", "fit/fit_power.toml"}) {
    const Config c = LoadConfig(fs::path(TCPFINGER_SOURCE_DIR) / "examples" / name);
    EXPECT_TRUE(PlausibilityWarnings(c).empty()) << name << ": " << PlausibilityWarnings(c).front();
  }
}

// a default that follows from a wrong value is not blamed: only the keys given are checked
TEST(FirstHour, OnlyTheKeysGivenAreBlamed) {
  const Config c = LoadConfig(kFirstHour / "lengths_in_mm.toml");
  const std::vector<std::string> w = PlausibilityWarnings(c);
  ASSERT_EQ(w.size(), 1u);  // not finger.com (lengths / 2) nor finger.inertias (m l^2 / 12)
  EXPECT_EQ(w[0].rfind("finger.lengths: ", 0), 0u);
  // a config built in code has every key checked
  Config code;
  code.finger.com = {25, 15, 11};
  EXPECT_EQ(PlausibilityWarnings(code).size(), 1u);
}

// --set values are checked too
TEST(FirstHour, ASetInTheWrongUnitIsNamed) {
  const fs::path dir = TempDir("first_hour_set");
  const auto r =
      RunCli("simulate '" + (kFirstHour / "../../../examples/reference_finger_fis.toml").string() +
                 "' --set tendon.offset=4.5 --set simulation.duration=0.01 -o x.csv",
             dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(
      r.err.find(
          "tendon.offset: 4.5 m is outside the plausible range [0.0002, 0.03] m; mm? use 0.0045"),
      std::string::npos)
      << r.err;
}

// measured angles in degrees read without a unit: every command that reads measured data names
// the column and the option that gives the unit; --strict refuses it; a given unit or a unit in
// the header ("q1 [deg]") is believed
TEST(FirstHour, MeasuredAnglesInDegreesAreNamed) {
  const fs::path dir = TempDir("first_hour_degrees");
  const fs::path examples = fs::path(TCPFINGER_SOURCE_DIR) / "examples";
  for (const char* f :
       {"measured_0.5W.csv", "measured_1.0W.csv", "measured_1.5W.csv", "fit_power.toml"})
    fs::copy_file(examples / "fit" / f, dir / f);
  // the measured angles are degrees (t,q1,q2,q3,T,P): the experiments of the fit example
  auto drop = [&](const fs::path& from, const fs::path& to, const std::string& line_start) {
    std::string text = ReadFile(from), out;
    std::size_t a = 0;
    while (a < text.size()) {
      const std::size_t b = std::min(text.find('\n', a), text.size());
      const std::string line = text.substr(a, b - a);
      if (line.rfind(line_start, 0) != 0) out += line + "\n";
      a = b + 1;
    }
    std::ofstream(to) << out;
  };
  drop(dir / "fit_power.toml", dir / "fit_nounit.toml", "angle_unit");
  drop(examples / "sweep.toml", dir / "sweep_nounit.toml", "experiment_angle_unit");
  {
    std::string sweep = ReadFile(dir / "sweep_nounit.toml");
    const auto at = sweep.find("experiment = \"fit/");
    ASSERT_NE(at, std::string::npos);
    sweep.erase(at + 14, 4);
    std::ofstream(dir / "sweep_nounit.toml") << sweep;
  }
  {  // the same data with the unit in its header
    std::string csv = ReadFile(dir / "measured_1.0W.csv");
    ASSERT_EQ(csv.rfind("t,q1,q2,q3,", 0), 0u);
    csv.replace(0, 11, "t [s],q1 [deg],q2 [deg],q3 [deg],");
    std::ofstream(dir / "header_deg.csv") << csv;
  }
  // the simulated run of that experiment (radians)
  auto r = RunCli("simulate '" + (examples / "power_1.0W.toml").string() + "' -o sim.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const std::string warn = "column q1 reaches ";
  // compare: warned, refused with --strict, quiet with the unit given or in the header
  r = RunCli("compare sim.csv measured_1.0W.csv --signals q1", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: measured_1.0W.csv: " + warn), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("more than a full turn: degrees? give --angle-unit deg\n"),
            std::string::npos)
      << r.err;
  r = RunCli("compare sim.csv measured_1.0W.csv --signals q1 --strict -o m.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(warn), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.csv"));
  r = RunCli(
      "compare sim.csv measured_1.0W.csv --signals q1 --angle-unit deg --strict -o given.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  r = RunCli("compare sim.csv header_deg.csv --signals q1 --strict -o header.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  // the header's unit gives the same metrics as the unit given
  EXPECT_EQ(ReadFile(dir / "header.csv"), ReadFile(dir / "given.csv"));
  // a mapped column is checked as the angle it stands for
  std::string mapped = ReadFile(dir / "measured_1.0W.csv");
  mapped.replace(0, 4, "t,mcp");
  std::ofstream(dir / "mapped.csv") << mapped;
  r = RunCli("compare sim.csv mapped.csv --signals q1 --column q1=mcp --strict", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("mapped.csv: column mcp reaches "), std::string::npos) << r.err;

  // fit, sweep and plot name their own way of giving the unit
  r = RunCli("fit fit_nounit.toml --strict -o fitted.toml", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(warn), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("give fit.experiment[0].angle_unit = \"deg\""), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "fitted.toml"));
  r = RunCli("sweep sweep_nounit.toml --strict -o runs.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("give sweep.experiment_angle_unit = \"deg\""), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "runs.csv"));
  r = RunCli("plot sim.csv -o figs --experiment measured_1.0W.csv --strict", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(warn), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "figs"));
}

}  // namespace
}  // namespace tcpfinger
