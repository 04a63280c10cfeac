// The analysis tables ([fit], [sweep], [sensitivity], [tune]) in the config schema, through the
// command line on copies of the bundled examples: a misspelt key of each table (and of its
// arrays of tables) is named with the closest known one, a value out of range names its key
// and line, --set reaches each table's numbers, and the fit's and tune's reports hold the table
// as resolved.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "../src/io/json.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/tune.hpp"
#include "tcpfinger/params/config.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

const fs::path kExamples = fs::path(TCPFINGER_SOURCE_DIR) / "examples";

// the examples with the analysis tables, laid out as in examples/ (the fit's measured CSVs in
// fit/, which the sweep's experiment names too)
fs::path ExampleDir(const std::string& name) {
  const fs::path dir = TempDir(name);
  fs::create_directories(dir / "fit");
  for (const char* f : {"sweep.toml", "sensitivity.toml", "control_tune.toml"})
    fs::copy_file(kExamples / f, dir / f, fs::copy_options::overwrite_existing);
  for (const auto& e : fs::directory_iterator(kExamples / "fit"))
    fs::copy_file(e.path(), dir / "fit" / e.path().filename(),
                  fs::copy_options::overwrite_existing);
  return dir;
}

struct Edit {
  std::string command;  // "sweep", ...
  std::string file;     // relative to the example dir
  std::string from, to;
  std::string want;  // in the message
};

std::string Args(const std::string& command) {
  return command == "fit" ? " -q" : command == "tune" ? " -o tuned.toml" : "";
}

// each edit of an example is refused before any run: exit 2, one line naming the file, the
// line of the edit and the key
void ExpectRefused(const fs::path& dir, const std::vector<Edit>& edits) {
  for (const Edit& e : edits) {
    std::string text = ReadFile(dir / e.file);
    const auto at = text.find(e.from);
    ASSERT_NE(at, std::string::npos) << e.file << ": " << e.from;
    text.replace(at, e.from.size(), e.to);
    const fs::path file = dir / fs::path(e.file).replace_filename("edited.toml");
    WriteFile(file, text);
    const auto r = RunCli(e.command + " '" + file.string() + "'" + Args(e.command), dir);
    EXPECT_EQ(r.exit_code, 2) << e.want << ": " << r.err;
    EXPECT_NE(r.err.find(e.want), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    // the line of the edit (where `to` first differs from `from`)
    std::size_t same = 0;
    while (same < e.from.size() && same < e.to.size() && e.from[same] == e.to[same]) ++same;
    const long line =
        1 + std::count(text.begin(), text.begin() + static_cast<long>(at + same), '\n');
    const std::string where = fmt::format("{}:{}:", file.string(), line);
    EXPECT_NE(r.err.find(where), std::string::npos) << "expected " << where << " in " << r.err;
  }
}

TEST(AnalysisTables, AMisspeltKeyOfEachTableIsNamedWithTheClosest) {
  const fs::path dir = ExampleDir("tables_typo");
  ExpectRefused(dir,
                {
                    {"sweep", "sweep.toml", "seed = 1 ", "sed = 1 ",
                     "sweep.sed: unknown key; did you mean seed?"},
                    {"sweep", "sweep.toml", "spacing = \"log\"", "spaceing = \"log\"",
                     "sweep.parameters[0].spaceing: unknown key; did you mean spacing?"},
                    {"sensitivity", "sensitivity.toml", "percent = 5.0", "percnt = 5.0",
                     "sensitivity.percnt: unknown key; did you mean percent?"},
                    {"fit", "fit/fit_power.toml", "[fit]\n", "[fit]\nstrats = 2\n",
                     "fit.strats: unknown key; did you mean starts?"},
                    {"fit", "fit/fit_power.toml", "angle_unit = \"deg\"", "angle_units = \"deg\"",
                     "fit.experiment[0].angle_units: unknown key; did you mean angle_unit?"},
                    {"fit", "fit/fit_power.toml", "start = 0.007,", "stat = 0.007,",
                     "fit.parameters[0].stat: unknown key; did you mean start?"},
                    {"tune", "control_tune.toml", "max_evaluations = 120", "max_evaluation = 120",
                     "tune.max_evaluation: unknown key; did you mean max_evaluations?"},
                    {"tune", "control_tune.toml", "duration = 20.0", "duraton = 20.0",
                     "tune.reference[0].duraton: unknown key; did you mean duration?"},
                });
}

TEST(AnalysisTables, AValueOutOfRangeInEachTableNamesItsKeyAndLine) {
  const fs::path dir = ExampleDir("tables_range");
  ExpectRefused(
      dir, {
               {"sweep", "sweep.toml", "samples = 64", "samples = 0",
                "sweep.samples: expected a number of runs in [1, 1000000000], got 0"},
               {"sweep", "sweep.toml", "max = 0.02\n", "max = 0.001\n",
                "sweep.parameters[0].max: expected a value above min = 0.005, got 0.001"},
               {"sensitivity", "sensitivity.toml", "percent = 5.0", "percent = 150",
                "sensitivity.percent: expected a perturbation in [1e-6, 100) %, got 150"},
               {"fit", "fit/fit_power.toml", "[fit]\n", "[fit]\nmax_iterations = 0\n",
                "fit.max_iterations: expected a number of iterations in [1, 1000000], got 0"},
               {"fit", "fit/fit_power.toml", "max = 0.1 },   # kt1", "max = 1e-5 },   # kt1",
                "fit.parameters[0].max: expected max > min = 0.0001, got 1e-05"},
               {"tune", "control_tune.toml", "max_evaluations = 120", "max_evaluations = 1",
                "tune.max_evaluations: expected a number of evaluations in [2, 100000], got 1"},
               {"tune", "control_tune.toml", "duration = 20.0", "duration = -1.0",
                "tune.reference[0].duration: expected a run length in (0, 1e6] s, got -1"},
           });
}

// a --set of each table's number that is no integer, or out of range: exit 2 naming the path
TEST(AnalysisTables, ABadSetOfEachTableIsRefused) {
  const fs::path dir = ExampleDir("tables_badset");
  struct Case {
    std::string command, file, set, want;
  };
  for (const Case& c : std::vector<Case>{
           {"sweep", "sweep.toml", "sweep.samples=2.5",
            "parameter 'sweep.samples': expected an integer, got 2.5"},
           {"sweep", "sweep.toml", "sweep.parameters[3].min=1",
            "parameter 'sweep.parameters[3].min': the config has 3 [[sweep.parameters]] tables"},
           {"sensitivity", "sensitivity.toml", "sensitivity.percent=0",
            "(after --set): sensitivity.percent: expected a perturbation in [1e-6, 100) %, got 0"},
           {"fit", "fit/fit_power.toml", "fit.confidence=1",
            "(after --set): fit.confidence: expected a number in (0, 1), got 1"},
           {"tune", "control_tune.toml", "tune.threads=5000",
            "(after --set): tune.threads: expected a number of threads in [0, 4096], got 5000"},
       }) {
    const auto r = RunCli(
        c.command + " '" + (dir / c.file).string() + "' --set " + c.set + Args(c.command), dir);
    EXPECT_EQ(r.exit_code, 2) << c.set << ": " << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
  }
}

// a --set of an analysis table that the command does not read has no effect, and says so
TEST(AnalysisTables, ASetOfATableTheCommandDoesNotReadIsAWarning) {
  const fs::path dir = ExampleDir("tables_unread");
  auto r = RunCli("simulate sweep.toml --set sweep.samples=3 -o sim.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: --set sweep.samples=3 has no effect: this command does not read "
                       "the [sweep] table"),
            std::string::npos)
      << r.err;
  r = RunCli("sweep sweep.toml --set sweep.samples=3 --set tune.threads=2 -o out.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("sweep.samples=3 has no effect"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--set tune.threads=2 has no effect: this command does not read the "
                       "[tune] table"),
            std::string::npos)
      << r.err;
}

// --set sweep.samples and a parameter's range run that sweep: the runs of the same sweep with
// the file edited, row for row
TEST(AnalysisTables, SweepSetRunsTheSetTable) {
  const fs::path dir = ExampleDir("tables_sweep");
  const auto r = RunCli(
      "sweep sweep.toml --set sweep.samples=6 --set sweep.parameters[1].max=0.018 -o out.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = ReadFile(dir / "out.csv");
  EXPECT_NE(csv.find("total_runs=6 "), std::string::npos) << csv.substr(0, 200);
  std::string text = ReadFile(dir / "sweep.toml");
  const auto samples = text.find("samples = 64");
  ASSERT_NE(samples, std::string::npos);
  text.replace(samples, 12, "samples = 6");
  const auto max = text.find("max = 0.020", text.find("\"muscle.heat_loss\""));
  ASSERT_NE(max, std::string::npos) << text;
  text.replace(max, 11, "max = 0.018");
  WriteFile(dir / "edited.toml", text);
  const Config edited = LoadConfig(dir / "edited.toml");
  EXPECT_EQ(edited.sweep.samples, 6);
  EXPECT_EQ(edited.sweep.parameters.at(1).max, 0.018);
  const auto again = RunCli("sweep edited.toml -o again.csv", dir);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  // the lines but the comments (which name the command and the config)
  auto rows = [](const std::string& t) {
    std::string out;
    for (std::size_t at = 0; at < t.size();) {
      const std::size_t end = std::min(t.find('\n', at), t.size());
      if (t[at] != '#') out += t.substr(at, end - at + 1);
      at = end + 1;
    }
    return out;
  };
  EXPECT_EQ(rows(ReadFile(dir / "again.csv")), rows(csv));
}

TEST(AnalysisTables, SensitivitySetRunsTheSetTable) {
  const fs::path dir = ExampleDir("tables_sens");
  const auto r = RunCli(
      "sensitivity sensitivity.toml --set sensitivity.percent=2 --set sensitivity.step_budget=50 "
      "--json out.json",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir / "out.json").find("\"percent\": 2,"), std::string::npos);
  Config c = LoadConfig(dir / "sensitivity.toml");
  SetConfigValue(c, "sensitivity.percent", 2);
  SetConfigValue(c, "sensitivity.step_budget", 50);
  EXPECT_TRUE(c.sensitivity.given);
  EXPECT_EQ(c.sensitivity.percent, 2.0);
  EXPECT_EQ(c.sensitivity.plan.step_budget, 50.0);
}

// --set fit.max_iterations: the fit stops after that many iterations, and its report holds the
// [fit] table as it ran (FitTableToml of the problem, starts resolved), FITTED.toml a copy in
// comments
TEST(AnalysisTables, FitSetAndReport) {
  const fs::path dir = ExampleDir("tables_fit");
  const auto r = RunCli(
      "fit fit/fit_power.toml --set fit.max_iterations=1 --set fit.parameters[3].max=0.05 -q "
      "--report fit.json -o fitted.toml",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const analysis::FitProblem pb =
      analysis::LoadFitProblem(dir / "fit" / "fit_power.toml",
                               {{"fit.max_iterations", "1"}, {"fit.parameters[3].max", "0.05"}});
  EXPECT_EQ(pb.options.max_iterations, 1);
  EXPECT_EQ(pb.parameters[3].max, 0.05);
  const std::string table = analysis::FitTableToml(pb);
  EXPECT_NE(table.find("max_iterations = 1\n"), std::string::npos) << table;
  EXPECT_NE(table.find("\n[[fit.parameters]]\nname = \"muscle.heat_loss\"\nstart = 0.02\nmin = "
                       "0.001\nmax = 0.05\n"),
            std::string::npos)
      << table;
  const std::string report = ReadFile(dir / "fit.json");
  EXPECT_NE(report.find("\"fit_table\": " + JsonString(table) + ",\n"), std::string::npos);
  EXPECT_NE(r.err.find("Maximum number of iterations reached"), std::string::npos) << r.err;
  EXPECT_NE(ReadFile(dir / "fitted.toml").find("#   max_iterations = 1\n"), std::string::npos);
  // the table reads back to itself
  const Config back = WithAnalysisTable(pb.base, "fit", table, dir / "fit" / "fit_power.toml");
  EXPECT_EQ(AnalysisTableToml(back, "fit"), table);
}

TEST(AnalysisTables, TuneSetAndReport) {
  const fs::path dir = ExampleDir("tables_tune");
  const auto r = RunCli(
      "tune control_tune.toml --set tune.max_evaluations=3 --set tune.parameters[0].max=40 "
      "-o tuned.toml --report tune.json",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(", 3 evaluations ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(bounds [0.5, 40])"), std::string::npos) << r.out;
  Config c = LoadConfig(dir / "control_tune.toml");
  SetConfigValue(c, "tune.max_evaluations", 3);
  SetConfigValue(c, "tune.parameters[0].max", 40);
  Config tuning = c;
  tuning.tune = analysis::MakeTuneSpec(c);  // starts and references resolved
  const std::string table = AnalysisTableToml(tuning, "tune");
  EXPECT_NE(table.find("max_evaluations = 3\n"), std::string::npos) << table;
  EXPECT_NE(table.find("name = \"kp\"\nstart = 5\nmin = 0.5\nmax = 40\n"), std::string::npos)
      << table;
  EXPECT_NE(ReadFile(dir / "tune.json").find("\"tune_table\": " + JsonString(table) + ",\n"),
            std::string::npos);
  EXPECT_NE(ReadFile(dir / "tuned.toml").find("# max_evaluations = 3\n"), std::string::npos);
}

}  // namespace
}  // namespace tcpfinger
