// The command line: every bad-input class gives one clear line naming the file and the key or
// line, exit code 2 and no output file; good runs write whole files and a runnable run record.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

const fs::path kBad = fs::path(TCPFINGER_SOURCE_DIR) / "tests/data/bad";
const fs::path kExample = fs::path(TCPFINGER_SOURCE_DIR) / "examples/reference_finger_fis.toml";

std::string Expectation(const fs::path& config) {
  const std::string text = ReadFile(config);
  const std::string tag = "# expect: ";
  const auto p = text.find(tag);
  if (p == std::string::npos) return {};
  return text.substr(p + tag.size(), text.find('\n', p) - p - tag.size());
}

// one test per file in tests/data/bad: exit 2, one line on stderr with the file and message
TEST(BadInput, EveryBadConfigGetsOneClearLineAndExitCode2) {
  const fs::path dir = TempDir("bad_input");
  int checked = 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kBad))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.filename().string());
    const std::string expect = Expectation(f);
    ASSERT_FALSE(expect.empty()) << "no '# expect:' line";
    const fs::path out = dir / (f.stem().string() + ".csv");
    const auto r = RunCli("simulate '" + f.string() + "' -o '" + out.string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << "expected '" << expect << "' in: " << r.err;
    // the message names the config or the CSV file it read
    EXPECT_TRUE(r.err.find(f.filename().string()) != std::string::npos ||
                r.err.find(".csv") != std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(out)) << "an output file was written for bad input";
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST(BadInput, MissingConfigFileAndBadSet) {
  const fs::path dir = TempDir("bad_misc");
  auto r = RunCli("simulate '" + (dir / "nope.toml").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nope.toml: cannot open config file"), std::string::npos) << r.err;
  r = RunCli("simulate '" + kExample.string() + "' --set finger.stiffnes[0]=1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("finger.stiffnes[0]"), std::string::npos) << r.err;
  r = RunCli("simulate '" + kExample.string() + "' --set finger.masses[0]=-1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("finger.masses[0]: expected a positive mass"), std::string::npos) << r.err;
  r = RunCli("simulate '" + kExample.string() + "' --set simulation.output_dt=0", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("simulation.output_dt: expected a positive output interval"),
            std::string::npos)
      << r.err;
  r = RunCli("simulate '" + kExample.string() + "' --set simulation.duration=0.01", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(CsvTable::Parse(r.out, "stdout").rows(), 11u);  // --set reaches [simulation] too
  r = RunCli("simulate", dir);  // missing argument: a usage error is bad input too
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: config is required (see tcpfinger --help)\n");
  r = RunCli(
      "simulate '" + kExample.string() + "' -o '" + (dir / "no/such/dir/out.csv").string() + "'",
      dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("out.csv"), std::string::npos) << r.err;
}

// --set takes a choice, a flag or a name as well as a number (issue 26): the same run as the
// command's own option, the run record holds it, and a bad one is one line naming the path with
// the names it takes
TEST(BadInput, SetTakesChoicesAndFlags) {
  const fs::path dir = TempDir("set_text");
  const std::string base = "simulate '" + kExample.string() + "' --set simulation.duration=0.05 ";
  auto r = RunCli(base + "--set simulation.solver=bdf -o set.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli(base + "--solver bdf -o option.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "set.csv"), ReadFile(dir / "option.csv"));
  EXPECT_NE(ReadFile(dir / "set.config.toml").find("solver = \"bdf\""), std::string::npos);
  r = RunCli(base + "--set simulation.solver=rosenbrock -o default.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir / "default.csv"), ReadFile(dir / "set.csv"));  // the solver changed
  for (const auto& [set, want] : std::vector<std::pair<std::string, std::string>>{
           {"simulation.solver=bdfx",
            "error: parameter 'simulation.solver': expected \"rk45\" | \"rk4\" | \"bdf\" | "},
           {"simulation.solver=bdfx", "got 'bdfx' (did you mean \"bdf\"?)"},
           {"simulation.solver[0]=bdf", "'simulation.solver' is a name, not an array"},
           {"simulation.isometric=maybe", "expected true or false, got 'maybe'"},
           {"finger.stifness[0]=1", "unknown config path (did you mean 'finger.stiffness'?)"},
           {"simulation.duration=abc", "--set simulation.duration: expected a finite number"},
           {"simulation.solverr=bdf", "--set simulation.solverr: expected a finite number"}}) {
    r = RunCli(base + "--set '" + set + "' -o bad.csv", dir);
    EXPECT_EQ(r.exit_code, 2) << set;
    EXPECT_NE(r.err.find(want), std::string::npos) << set << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "bad.csv"));
  }
  // a flag: the isometric run holds the angles where they start
  r = RunCli(base + "--set simulation.isometric=true -o iso.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable iso = CsvTable::Parse(ReadFile(dir / "iso.csv"), "iso.csv");
  const auto q1 = iso.Numbers("q1");
  EXPECT_EQ(q1.front(), q1.back());
}

TEST(Cli, VersionAndHelp) {
  const fs::path dir = TempDir("version");
  auto r = RunCli("--version", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("tcpfinger ", 0), 0u) << r.out;
  r = RunCli("simulate --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--output"), std::string::npos) << r.out;
}

TEST(Cli, SimulateWritesCsvAndRunnableRunRecord) {
  const fs::path dir = TempDir("simulate");
  const fs::path out = dir / "run.csv";
  auto r = RunCli("simulate '" + kExample.string() + "' -o '" + out.string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = ReadFile(out);
  EXPECT_EQ(csv.rfind("t,q1,q2,q3,dq1,dq2,dq3,F", 0), 0u);
  const CsvTable t = CsvTable::Parse(csv, "run.csv");
  EXPECT_EQ(t.rows(), 5001u);  // 5 s every 1 ms, both ends
  EXPECT_EQ(t.Numbers("t").back(), 5.0);
  // the run record reproduces the run bit for bit
  const fs::path rec = dir / "run.config.toml";
  ASSERT_TRUE(fs::exists(rec));
  EXPECT_NE(ReadFile(rec).find("# written by tcpfinger"), std::string::npos);
  r = RunCli("simulate '" + rec.string() + "' -o '" + (dir / "again.csv").string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "again.csv"), csv);
  // without -o the CSV goes to standard output, the same bytes
  r = RunCli("simulate '" + kExample.string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, csv);
  // no temporary files are left behind
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(Cli, CsvInputPathIsRelativeToTheConfig) {
  const fs::path dir = TempDir("relative");
  fs::create_directories(dir / "cfg");
  WriteFile(dir / "cfg/force.csv", "time,force\n0,0\n0.05,1\n0.1,1\n");
  WriteFile(dir / "cfg/run.toml",
            "[input]\ntype = \"csv\"\nfile = \"force.csv\"\ntime_column = \"time\"\n"
            "value_column = \"force\"\n[simulation]\nduration = 0.1\noutput_dt = 0.05\n");
  // run from another folder: the CSV is found next to the config
  const auto r = RunCli("simulate cfg/run.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable t = CsvTable::Parse(r.out, "stdout");
  EXPECT_EQ(t.Numbers("F"), (std::vector<double>{0.0, 1.0, 1.0}));
}

TEST(Cli, BlowUpExitsWith3AndWritesNothing) {
  const fs::path dir = TempDir("blowup");
  WriteFile(dir / "unstable.toml",
            "[input]\ntype = \"constant\"\nvalue = 1.0\n"
            "[simulation]\nduration = 2.0\nsolver = \"rk4\"\nstep = 0.02\noutput_dt = 0.02\n");
  const auto r = RunCli("simulate unstable.toml -o out.csv", dir);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("non-finite"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.csv"));
}

TEST(Cli, BatchRunsThePowerLevels) {
  const fs::path dir = TempDir("batch");
  const fs::path ex = fs::path(TCPFINGER_SOURCE_DIR) / "examples";
  const auto r = RunCli("batch '" + (ex / "power_0.5W.toml").string() + "' '" +
                            (ex / "power_1.0W.toml").string() + "' '" +
                            (ex / "power_1.5W.toml").string() + "' -d out",
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  double last_peak = 0.0;
  for (const char* name : {"power_0.5W", "power_1.0W", "power_1.5W"}) {
    const CsvTable t = CsvTable::Read(dir / "out" / (std::string(name) + ".csv"));
    const auto T = t.Numbers("T");
    const double peak = *std::max_element(T.begin(), T.end());
    EXPECT_GT(peak, last_peak) << name;  // more power, hotter muscle
    last_peak = peak;
    EXPECT_TRUE(fs::exists(dir / "out" / (std::string(name) + ".config.toml")));
  }
}

// two configs that would write the same DIR/<name>.csv are refused before any run; a run that
// blows up names its config
TEST(Cli, BatchRefusesOutputNameClashesAndNamesTheConfigThatFailed) {
  const fs::path dir = TempDir("batch_clash");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const std::string text = testing::ReferenceToml("0.1");
  WriteFile(dir / "a" / "run.toml", text);
  WriteFile(dir / "b" / "run.toml", text);
  auto r = RunCli("batch a/run.toml b/run.toml -d out", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("batch: a/run.toml and b/run.toml would both write out/run.csv"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "run.csv"));
  // an rk4 step far beyond the stability limit blows up: exit 3, the message names the config
  std::string unstable = testing::ReferenceToml("5.0\nstep = 0.02");
  unstable.replace(unstable.find("solver = \"rosenbrock\""), 21, "solver = \"rk4\"");
  unstable.replace(unstable.find("output_dt = 0.001"), 17, "output_dt = 0.02");
  WriteFile(dir / "b" / "unstable.toml", unstable);
  r = RunCli("batch a/run.toml b/unstable.toml -d out", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(
      r.err.find("a/run.toml -> out/run.csv\nerror: simulation stopped: b/unstable.toml: t = "),
      std::string::npos)
      << r.err;
}

// model-diff: its CSV holds both models' runs, and they equal separate simulate runs with
// --model full / --model paper; the diff columns are their difference
TEST(Cli, ModelDiffEqualsTwoSimulateRuns) {
  const fs::path dir = TempDir("model_diff");
  auto r = RunCli("model-diff '" + kExample.string() + "' -o diff.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("PIP"), std::string::npos) << r.out;
  ASSERT_EQ(RunCli("simulate '" + kExample.string() + "' --model full -o full.csv", dir).exit_code,
            0);
  ASSERT_EQ(
      RunCli("simulate '" + kExample.string() + "' --model paper -o paper.csv", dir).exit_code, 0);
  const CsvTable d = CsvTable::Read(dir / "diff.csv"), full = CsvTable::Read(dir / "full.csv"),
                 paper = CsvTable::Read(dir / "paper.csv");
  ASSERT_EQ(d.rows(), full.rows());
  double biggest = 0.0;
  for (const char* j : {"1", "2", "3"}) {
    const std::string q = std::string("q") + j;
    const auto a = d.Numbers(q + "_full"), b = d.Numbers(q + "_paper"),
               diff = d.Numbers(q + "_diff");
    const auto fa = full.Numbers(q), pb = paper.Numbers(q);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i], fa[i]);
      EXPECT_EQ(b[i], pb[i]);
      EXPECT_NEAR(diff[i], pb[i] - fa[i], 1e-15);
      biggest = std::max(biggest, std::abs(diff[i]));
    }
  }
  // the dropped terms matter for the reference finger: the models differ by more than 1 degree
  EXPECT_GT(biggest, 1.0 * M_PI / 180.0);
}

// a CSV or report that could not be written to standard output is an error, not exit code 0
TEST(BadInput, FailedWriteToStandardOutputIsAnError) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  const fs::path dir = TempDir("stdout_full");
  const auto err = dir / "err.txt";
  for (const std::string cmd : {"simulate", "model-diff"}) {
    SCOPED_TRACE(cmd);
    const std::string line =
        std::string("'") + TCPFINGER_CLI + "' " + cmd + " '" + kExample.string() +
        "' --set simulation.duration=0.2 > /dev/full 2> '" + err.string() + "'";
    const int status = std::system(line.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const std::string msg = ReadFile(err);
    EXPECT_EQ(msg, "error: standard output: write failed (No space left on device)\n");
  }
}
// an output name with a newline: the run record's comment lines escape it and the record runs
TEST(BadInput, RunRecordOfAnOutputNameWithANewlineIsValidToml) {
  const fs::path dir = TempDir("newline_name");
  const std::string name = "a\nb";
  auto r = RunCli(
      "simulate '" + kExample.string() + "' --set simulation.duration=0.1 -o '" + name + ".csv'",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path record = dir / (name + ".config.toml");
  ASSERT_TRUE(fs::exists(record));
  const std::string text = ReadFile(record);
  EXPECT_NE(text.find("a\\nb.csv"), std::string::npos) << text;
  r = RunCli("simulate '" + record.string() + "' -o again.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "again.csv"), ReadFile(dir / (name + ".csv")));
}

// a spreadsheet's CSV (UTF-8 byte-order mark, CRLF line ends) and a config saved with a BOM
// read like plain files: the same CSV comes out
TEST(Cli, ByteOrderMarkAndCrlfAreRead) {
  const fs::path dir = TempDir("bom");
  const std::string cfg =
      "[input]\ntype = \"csv\"\nfile = \"force.csv\"\ntime_column = \"t\"\nvalue_column = \"F\"\n"
      "[simulation]\nduration = 0.2\noutput_dt = 0.01\n";
  WriteFile(dir / "plain.toml", cfg);
  WriteFile(dir / "force.csv", "t,F\n0,0\n0.1,1\n0.2,1\n");
  auto r = RunCli("simulate plain.toml -o plain.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  WriteFile(dir / "bom.toml", "\xEF\xBB\xBF" + cfg);
  WriteFile(dir / "force.csv", "\xEF\xBB\xBFt,F\r\n0,0\r\n0.1,1\r\n0.2,1\r\n");
  r = RunCli("simulate bom.toml -o bom.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "bom.csv"), ReadFile(dir / "plain.csv"));
}

// a --set that cannot change the run is a warning line (the run goes on); one that can, none
TEST(Cli, SetWithoutEffectIsAWarning) {
  const fs::path dir = TempDir("set_unused");
  auto r = RunCli("simulate '" + kExample.string() +
                      "' --set simulation.duration=0.05 --set muscle.heat_loss=0.1 -o a.csv",
                  dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err,
            "warning: --set muscle.heat_loss=0.1 has no effect: the config has no muscle model (a "
            "force input "
            "drives the tendon)\n");
  r = RunCli(
      "simulate '" + kExample.string() +
          "' --set simulation.duration=0.05 --solver rk4 --set simulation.step=1e-4 -o b.csv",
      dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

// a signal the program was started with ignored (nohup, trap '' TERM) stays ignored: the run
// survives it and writes its CSV
TEST(Cli, IgnoredSignalsStayIgnored) {
  const fs::path dir = TempDir("nohup");
  const std::string script =
      "trap '' TERM HUP\n'" + std::string(TCPFINGER_CLI) + "' simulate '" + kExample.string() +
      "' --solver rk4 --set simulation.step=1e-5 --set simulation.duration=20 -o run.csv & p=$!\n"
      "sleep 0.2; kill -TERM $p; kill -HUP $p; wait $p; echo $? > status\n";
  WriteFile(dir / "run.sh", script);
  ASSERT_EQ(std::system(("cd '" + dir.string() + "' && /bin/sh run.sh").c_str()), 0);
  EXPECT_EQ(ReadFile(dir / "status"), "0\n");
  EXPECT_TRUE(fs::exists(dir / "run.csv"));
}

// found by fuzzing: each of these was an internal error, a two-line message or a NaN in the CSV
TEST(BadInput, FuzzFindingsGiveOneLineAndTheRightExitCode) {
  const fs::path dir = TempDir("fuzz_findings");
  auto one_line = [](const testing::CliResult& r) {
    return std::count(r.err.begin(), r.err.end(), '\n') == 1 && r.err.rfind("error: ", 0) == 0;
  };
  // a string value with a newline is shown escaped
  WriteFile(dir / "ml.toml", "[finger]\nmodel = \"a\\nb\"\n");
  auto r = RunCli("simulate ml.toml", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  EXPECT_NE(r.err.find("got \"a\\nb\""), std::string::npos) << r.err;
  // the step-count check also sees a solver chosen on the command line
  r = RunCli("simulate '" + kExample.string() + "' --solver rk4 --set simulation.step=1e-300", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  EXPECT_NE(
      r.err.find("simulation.step: expected at most simulation.max_steps = 20000000 rk4 steps"),
      std::string::npos)
      << r.err;
  // an index too large for an int
  r = RunCli("simulate '" + kExample.string() + "' --set 'finger.masses[99999999999999999999]=1'",
             dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  // an output folder that cannot be created (below a file) is bad input, not an internal error
  WriteFile(dir / "a_file", "x");
  r = RunCli("batch '" + kExample.string() + "' -d a_file/sub", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line(r)) << r.err;
  // a finger 1e308 m long overflows its inertia (and its energies): exit 3 saying so, no CSV
  // (after the warning that it is not a plausible finger)
  r = RunCli("simulate '" + kExample.string() + "' --set 'finger.lengths[0]=1e308' -o l.csv", dir);
  EXPECT_EQ(r.exit_code, 3);
  const std::string warning = r.err.substr(0, r.err.find('\n') + 1);
  EXPECT_NE(warning.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(warning.find("finger.lengths: [1e+308, 0.025, 0.02] m is a 1e+308 m finger"),
            std::string::npos)
      << r.err;
  r.err.erase(0, warning.size());
  EXPECT_TRUE(one_line(r)) << r.err;
  EXPECT_TRUE(r.err.find("is not finite") != std::string::npos ||
              r.err.find("became non-finite") != std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "l.csv"));
}

// integer options say their range (not a 309-digit bound, not a silent clamp), an empty -d is
// named, a long value is quoted shortened, and a failed batch leaves no folder behind
TEST(BadInput, OptionValuesGetOneShortClearLine) {
  const fs::path dir = TempDir("option_values");
  const fs::path ex = fs::path(TCPFINGER_SOURCE_DIR) / "examples";
  const std::string sweep = "sweep '" + (ex / "sweep.toml").string() + "'";
  const std::string fit = "fit '" + (ex / "fit/fit_power.toml").string() + "'";
  const std::string digits(1000, '9');
  struct Case {
    std::string args, want;
  };
  const std::vector<Case> cases = {
      {sweep + " --seed -1",
       "error: --seed: expected an integer from 0 to 18446744073709551615, got '-1'"},
      {sweep + " --seed 18446744073709551616",
       "error: --seed: expected an integer from 0 to 18446744073709551615, got "
       "'18446744073709551616'"},
      {sweep + " --threads -1",
       "error: --threads: expected an integer from 0 to 4096 (0: every core), got '-1'"},
      {fit + " --threads -1",
       "error: --threads: expected an integer from 0 to 4096 (0: every core), got '-1'"},
      {fit + " --starts 0", "error: --starts: expected an integer from 1 to 10000, got '0'"},
      {fit + " --seed -1",
       "error: --seed: expected an integer from 0 to 9223372036854775807, got '-1'"},
      {"tune '" + (ex / "control_tune.toml").string() + "' -o t.toml --threads 5000",
       "error: --threads: expected an integer from 0 to 4096 (0: every core), got '5000'"},
      {"merge-shards -o '' a.csv",
       "error: merge-shards -o '': expected a file name, got an empty argument"},
      {"batch '" + kExample.string() + "' -d ''", "error: batch -d '': expected a folder name"},
      {"simulate '" + kExample.string() + "' --set finger.damping[0]=" + digits,
       "error: --set finger.damping[0]: expected a finite number, got '" + digits.substr(0, 60) +
           "...' (1000 characters)"},
      {"simulate '" + kExample.string() + "' --set finger.damping[0]=1e-400",
       "error: --set finger.damping[0]: expected a finite number, got '1e-400', which is below the "
       "smallest double"},
      {sweep + " --seed " + digits, "got '" + digits.substr(0, 60) + "...' (1000 characters)"},
      {"compare a.csv b.csv --dt 1e-400",
       "error: --dt: expected a finite number, got '1e-400', which is below the smallest double"},
      {"animate a.csv -o a.gif --speed 1e999",
       "error: --speed: expected a finite number, got '1e999', which is beyond"},
      {"plot x.csv -o figs --width " + digits, "... (1000 characters)"},
      // a value that the analysis code echoes (--shard): the safety net of main
      {sweep + " --shard " + digits + "/2",
       "--shard " + digits.substr(0, 60) + "... (1003 characters)"},
      {"compare a.csv b.csv --angle-unit " + digits,
       "error: --angle-unit: expected \"rad\" | \"deg\", got '" + digits.substr(0, 60) +
           "...' (1000 characters)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args.substr(0, 100));
    const auto r = RunCli(c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 300u) << r.err;
  }
  // the largest seed is a seed
  auto r =
      RunCli(sweep + " --seed 18446744073709551615 --set simulation.duration=0.1 -o s.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // a batch whose run blows up creates no output folder; one that works creates it
  std::string unstable = testing::ReferenceToml("5.0\nstep = 0.02");
  unstable.replace(unstable.find("solver = \"rosenbrock\""), 21, "solver = \"rk4\"");
  unstable.replace(unstable.find("output_dt = 0.001"), 17, "output_dt = 0.02");
  WriteFile(dir / "unstable.toml", unstable);
  r = RunCli("batch unstable.toml -d out/new", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "a failed batch left its folder";
  WriteFile(dir / "short.toml", testing::ReferenceToml("0.05"));
  r = RunCli("batch short.toml -d out/new", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out/new/short.csv"));
  // a folder below a file is refused before any run
  r = RunCli("batch short.toml -d short.toml/sub", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(
      r.err,
      "error: short.toml/sub: cannot create the output folder: short.toml is a regular file\n");
}

}  // namespace
// The t column prints the grid's times as written: row k holds k x output_dt, the exact decimal
// product of k and output_dt's shortest decimal (0.035, not 0.035000000000000003), in the
// shortest text that reads back as the same double; every t of an example run is checked
// against decimal arithmetic done here on the digits, and against std::to_chars' shortest form.
namespace {
// "0.0350" -> digits "35", exponent -3 (value = digits x 10^exponent), trailing zeros dropped
std::pair<std::string, int> Decimal(const std::string& text) {
  std::string digits;
  int exponent = 0;
  bool point = false;
  std::size_t i = 0;
  for (; i < text.size() && text[i] != 'e' && text[i] != 'E'; ++i) {
    if (text[i] == '.')
      point = true;
    else {
      digits += text[i];
      if (point) --exponent;
    }
  }
  if (i < text.size()) exponent += std::stoi(text.substr(i + 1));
  while (digits.size() > 1 && digits.front() == '0') digits.erase(digits.begin());
  while (digits.size() > 1 && digits.back() == '0') {
    digits.pop_back();
    ++exponent;
  }
  if (digits == "0") exponent = 0;
  return {digits, exponent};
}
// k x (digits x 10^e), by schoolbook multiplication of the digit string
std::pair<std::string, int> Times(long k, std::pair<std::string, int> d) {
  std::string out(d.first.size() + 20, '0');
  for (std::size_t i = 0; i < d.first.size(); ++i) {
    long carry = 0;
    const long digit = d.first[d.first.size() - 1 - i] - '0';
    std::size_t j = i;
    // add digit * k at position i (from the right)
    long add = digit * k;
    while (add > 0 || carry > 0) {
      const long cur = (out[out.size() - 1 - j] - '0') + add % 10 + carry;
      out[out.size() - 1 - j] = static_cast<char>('0' + cur % 10);
      carry = cur / 10;
      add /= 10;
      ++j;
    }
  }
  return Decimal(fmt::format("{}e{}", out, d.second));
}
}  // namespace

TEST(Cli, TimeColumnIsTheGridAsWritten) {
  const auto dir = TempDir("cli_tcol");
  for (const char* example : {"power_1.0W.toml", "reference_finger_fis.toml", "sweep.toml"}) {
    SCOPED_TRACE(example);
    const auto r = RunCli(
        fmt::format("simulate '{}/examples/{}' -o out.csv", TCPFINGER_SOURCE_DIR, example), dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string csv = ReadFile(dir / "out.csv");
    const auto rec = ReadFile(dir / "out.config.toml");
    const auto at = rec.find("output_dt = ");
    ASSERT_NE(at, std::string::npos);
    const double dt = std::stod(rec.substr(at + 12));
    char buf[64];
    const std::string dt_text(buf, std::to_chars(buf, buf + sizeof buf, dt).ptr);
    std::size_t pos = csv.find('\n') + 1;
    long k = 0, checked = 0;
    for (; pos < csv.size(); ++k) {
      const std::size_t comma = csv.find(',', pos);
      const std::string t = csv.substr(pos, comma - pos);
      pos = csv.find('\n', pos) + 1;
      ASSERT_EQ(Decimal(t), Times(k, Decimal(dt_text))) << "row " << k << ": t = " << t;
      double v = 0.0;
      std::from_chars(t.data(), t.data() + t.size(), v);
      ASSERT_EQ(std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr), t) << "row " << k;
      ++checked;
      if (pos == 0) break;
    }
    EXPECT_GT(checked, 100);
  }
}

// issue 26: the grasp example with a linear contact of 1e9 N/m stalled at steps of 1.5e-9 s and
// exited 3 after 2e7 steps (about 3.7 min). The work budget's stall rule stops it after 50,000
// steps of the stall, with exit code 3, a message saying when and why, and no output file
TEST(Cli, AStalledRunStopsEarlyWithExitCode3SayingWhenAndWhy) {
  const fs::path dir = TempDir("stall");
  const fs::path config = fs::path(TCPFINGER_SOURCE_DIR) / "examples" / "grasp_cylinder_1W.toml";
  const fs::path out = dir / "stall.csv";
  const auto r =
      RunCli("simulate '" + config.string() +
                 "' --set contact.stiffness=1e9 --set contact.exponent=1 -o '" + out.string() + "'",
             dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("t = 3.00"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rosenbrock stalled: its last 50000 steps"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the last 1.4"), std::string::npos) << r.err;  // the step size, s
  EXPECT_NE(r.err.find("simulation.max_work = 15"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "stall.config.toml"));
}

}  // namespace tcpfinger
