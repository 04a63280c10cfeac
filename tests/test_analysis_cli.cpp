// The compare / sensitivity / sweep / merge-shards commands: bad [sweep] and [sensitivity]
// tables and bad compare inputs exit with code 2 and a message naming the file (with line and
// column for TOML) and the key; the shard -> merge-shards workflow gives the whole run's file.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <utility>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

std::string BaseToml() { return testing::ReferenceToml("0.6"); }

// 1-based line of the first occurrence of `needle` in `text`
int LineOf(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

const char* kSweep = R"(
[sweep]
method = "lhs"
samples = 8
seed = 11
outputs = ["peak_q1", "t90_q1", "final_q2"]

[[sweep.parameters]]
path = "finger.stiffness[0]"
min = 0.006
max = 0.015

[[sweep.parameters]]
path = "tendon.offset"
min = 0.004
max = 0.005
)";

struct BadCase {
  std::string name;
  std::string from, to;  // replace `from` in kSweep by `to` (from empty: append `to`)
  std::string key;       // the key the message must name
  std::string marker;    // text whose line the message must point at ("" = no line check)
  std::string what;      // part of the explanation
};

// The message of a bad case names its key and its explanation, and (with a marker) the marker's
// line of `text`, written to `file`.
void ExpectNamesKeyAndLine(const BadCase& c, const std::filesystem::path& file,
                           const std::string& text, const std::string& err) {
  EXPECT_NE(err.find(c.key + ":"), std::string::npos) << c.name << ": " << err;
  EXPECT_NE(err.find(c.what), std::string::npos) << c.name << ": " << err;
  if (!c.marker.empty()) {
    const std::string at = fmt::format("{}:{}:", file.string(), LineOf(text, c.marker));
    EXPECT_NE(err.find(at), std::string::npos) << c.name << ": expected " << at << " in " << err;
  }
}

TEST(AnalysisCli, BadSweepTablesExit2NamingFileLineAndKey) {
  const auto dir = TempDir("cli_bad_sweep");
  WriteFile(dir / "bad_time.csv", "t,q1\n0,0\n0.2,0.1\n0.1,0.2\n");
  const std::vector<BadCase> cases = {
      {"unknown", "", "bogus = 1\n", "sweep.bogus", "bogus = 1", "unknown key"},
      {"method", "method = \"lhs\"", "method = \"sobol\"", "sweep.method", "method = \"sobol\"",
       "expected \"grid\" | \"random\" | \"lhs\""},
      {"nosamples", "samples = 8\n", "", "sweep.samples", "", "missing required key"},
      {"fraction", "samples = 8", "samples = 8.5", "sweep.samples", "samples = 8.5", "integer"},
      {"path", "finger.stiffness[0]", "finger.stiffnes[0]", "sweep.parameters[0].path",
       "finger.stiffnes[0]", "unknown config path"},
      {"index", "finger.stiffness[0]", "finger.stiffness[3]", "sweep.parameters[0].path",
       "finger.stiffness[3]", "out of range"},
      {"levels", "max = 0.015\n", "max = 0.015\nlevels = 4\n", "sweep.parameters[0].levels",
       "levels = 4", "does not apply"},
      {"range", "max = 0.015", "max = 0.001", "sweep.parameters[0].max", "max = 0.001",
       "above min"},
      {"output", "\"peak_q1\"", "\"peak_q9\"", "sweep.outputs[0]", "peak_q9", "no column 'q9'"},
      {"metric", "\"peak_q1\"", "\"best_q1\"", "sweep.outputs[0]", "best_q1", "<metric>_<column>"},
      {"noexp", "\"peak_q1\"", "\"rmse_q1\"", "sweep.outputs[0]", "rmse_q1", "experiment"},
      {"badexp", "seed = 11\n", "seed = 11\nexperiment = \"bad_time.csv\"\n", "sweep.experiment",
       "experiment =", "bad_time.csv:4: column 't': time must increase"},
      {"overlap", "path = \"tendon.offset\"", "path = \"finger.stiffness\"",
       "sweep.parameters[1].path", "path = \"finger.stiffness\"", "same value"},
      {"log", "min = 0.004", "min = -0.004\nspacing = \"log\"", "sweep.parameters[1].min",
       "min = -0.004", "min > 0"},
  };
  for (const auto& c : cases) {
    std::string table = kSweep;
    if (c.from.empty()) {
      table.insert(table.find("outputs"), c.to);
    } else {
      ASSERT_NE(table.find(c.from), std::string::npos) << c.name;
      table.replace(table.find(c.from), c.from.size(), c.to);
    }
    const std::string text = BaseToml() + table;
    const auto file = dir / (c.name + ".toml");
    WriteFile(file, text);
    const auto r =
        RunCli("sweep '" + file.string() + "' -o '" + (dir / "out.csv").string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(file.string() + ":"), std::string::npos) << c.name << ": " << r.err;
    ExpectNamesKeyAndLine(c, file, text, r.err);
    EXPECT_FALSE(std::filesystem::exists(dir / "out.csv")) << c.name;
  }
  // no [sweep] table at all
  WriteFile(dir / "none.toml", BaseToml());
  auto r = RunCli("sweep '" + (dir / "none.toml").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing [sweep] table"), std::string::npos) << r.err;
  // a bad --shard and a --seed for a grid
  WriteFile(dir / "ok.toml", BaseToml() + kSweep);
  r = RunCli("sweep '" + (dir / "ok.toml").string() + "' --shard 3/2", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--shard 3/2"), std::string::npos) << r.err;
  // a sample that breaks a physical constraint: named by run and key
  std::string neg = kSweep;
  neg.replace(neg.find("min = 0.006"), 11, "min = -0.01");
  WriteFile(dir / "neg.toml", BaseToml() + neg);
  r = RunCli("sweep '" + (dir / "neg.toml").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("[sweep] run "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("finger.stiffness[0]: expected a stiffness >= 0"), std::string::npos)
      << r.err;
}

TEST(AnalysisCli, BadSensitivityTablesExit2) {
  const auto dir = TempDir("cli_bad_sens");
  const std::string good =
      "\n[sensitivity]\nparameters = [\"finger.stiffness[0]\", \"tendon.offset\"]\n"
      "percent = 5\noutputs = [\"peak_q1\"]\n";
  const std::vector<BadCase> cases = {
      {"percent", "percent = 5", "percent = 150", "sensitivity.percent", "percent = 150",
       "[1e-6, 100)"},
      {"tiny", "percent = 5", "percent = 1e-320", "sensitivity.percent", "percent = 1e-320",
       "[1e-6, 100)"},
      {"path", "\"tendon.offset\"", "\"tendon.ofset\"", "sensitivity.parameters[1]",
       "parameters =", "unknown config path"},
      {"zero", "\"tendon.offset\"", "\"initial.q[1]\"", "sensitivity.parameters[1]",
       "parameters =", "is 0"},
      {"unknown", "percent = 5", "percent = 5\nmethod = \"central\"", "sensitivity.method",
       "method =", "got \"central\""},
      {"nooutputs", "outputs = [\"peak_q1\"]\n", "", "sensitivity.outputs", "",
       "missing required key"},
      {"string", "percent = 5", "percent = \"5\"", "sensitivity.percent",
       "percent =", "expected a number"},
  };
  for (const auto& c : cases) {
    std::string table = good;
    table.replace(table.find(c.from), c.from.size(), c.to);
    const std::string text = BaseToml() + table;
    const auto file = dir / (c.name + ".toml");
    WriteFile(file, text);
    const auto r = RunCli("sensitivity '" + file.string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    ExpectNamesKeyAndLine(c, file, text, r.err);
  }
  WriteFile(dir / "ok.toml", BaseToml() + good);
  const auto r = RunCli("sensitivity '" + (dir / "ok.toml").string() + "' --shard 1/2", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--runs-output"), std::string::npos) << r.err;
}

// method = "sobol" | "morris": each bad key exits 2 with one line naming the file, the line and
// the key, and writes nothing
TEST(AnalysisCli, BadGlobalSensitivityTablesExit2WithOneLine) {
  const auto dir = TempDir("cli_bad_gsa");
  const std::string good =
      "\n[sensitivity]\nmethod = \"sobol\"\n"
      "parameters = [\"finger.stiffness[0]\", \"tendon.offset\"]\n"
      "low = [0.005, 0.004]\nhigh = [0.01, 0.005]\nsamples = 4\noutputs = [\"peak_q1\"]\n";
  const std::vector<BadCase> cases = {
      {"pow2", "samples = 4", "samples = 100", "sensitivity.samples", "samples = 100",
       "expected a power of 2"},
      {"pow2_one", "samples = 4", "samples = 1", "sensitivity.samples", "samples = 1",
       "a power of 2 in [2, 16777216]"},
      {"reversed", "high = [0.01, 0.005]", "high = [0.01, 0.003]", "sensitivity.high[1]",
       "high =", "expected a value above sensitivity.low[1] = 0.004"},
      {"equal", "high = [0.01, 0.005]", "high = [0.005, 0.005]", "sensitivity.high[0]",
       "high =", "expected a value above sensitivity.low[0] = 0.005"},
      {"count", "low = [0.005, 0.004]", "low = [0.005]", "sensitivity.low",
       "low =", "expected 2 numbers, one per parameter"},
      {"nolow", "low = [0.005, 0.004]\n", "", "sensitivity.low", "", "missing required key"},
      {"nosamples", "samples = 4\n", "", "sensitivity.samples", "", "missing required key"},
      {"method", "method = \"sobol\"", "method = \"sobolev\"", "sensitivity.method",
       "method =", "got \"sobolev\""},
      {"percent", "samples = 4", "samples = 4\npercent = 5", "sensitivity.percent",
       "percent =", "does not apply to method \"sobol\""},
      {"levels_sobol", "samples = 4", "samples = 4\nlevels = 4", "sensitivity.levels",
       "levels =", "does not apply to method \"sobol\""},
      {"odd_levels", "method = \"sobol\"", "method = \"morris\"\ntrajectories = 4\nlevels = 5",
       "sensitivity.levels", "levels = 5", "expected an even number of levels"},
      {"one_trajectory", "method = \"sobol\"", "method = \"morris\"\ntrajectories = 1",
       "sensitivity.trajectories", "trajectories = 1", "[2, 1000000]"},
      {"path", "\"tendon.offset\"", "\"tendon.ofset\"", "sensitivity.parameters[1]",
       "parameters =", "unknown config path"},
  };
  for (const auto& c : cases) {
    std::string table = good;
    table.replace(table.find(c.from), c.from.size(), c.to);
    if (c.name == "odd_levels" || c.name == "one_trajectory")
      table.replace(table.find("samples = 4\n"), 12, "");
    const std::string text = BaseToml() + table;
    const auto file = dir / (c.name + ".toml");
    WriteFile(file, text);
    const auto r = RunCli("sensitivity '" + file.string() + "' -o out.csv", dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    ExpectNamesKeyAndLine(c, file, text, r.err);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.csv")) << c.name;
  }
  // the sobol/morris keys with oat, --seed with oat
  WriteFile(dir / "oat.toml", BaseToml() +
                                  "\n[sensitivity]\nparameters = [\"tendon.offset\"]\nsamples = 8\n"
                                  "outputs = [\"peak_q1\"]\n");
  auto r = RunCli("sensitivity oat.toml", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("sensitivity.samples: does not apply to method \"oat\""), std::string::npos)
      << r.err;
  WriteFile(dir / "oat2.toml", BaseToml() +
                                   "\n[sensitivity]\nparameters = [\"tendon.offset\"]\n"
                                   "outputs = [\"peak_q1\"]\n");
  r = RunCli("sensitivity oat2.toml --seed 3", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--seed: does not apply to sensitivity.method = \"oat\""), std::string::npos)
      << r.err;
}

TEST(AnalysisCli, BadCompareInputsExit2NamingFileAndLine) {
  const auto dir = TempDir("cli_bad_compare");
  const std::string sim = (dir / "sim.csv").string();
  WriteFile(sim, "t,q1,q2,F\n0,0,0,0\n0.1,0.1,0.05,0.5\n0.2,0.2,0.1,1\n0.3,0.25,0.12,1\n");
  struct Case {
    std::string name, measured, args, want;
  };
  const std::vector<Case> cases = {
      {"time", "t,q1\n0,0\n0.2,0.1\n0.1,0.2\n", "", "time.csv:4: column 't': time must increase"},
      {"field", "t,q1\n0,0\n0.1,abc\n", "",
       "field.csv:3: column 'q1': expected a finite number, got 'abc'"},
      {"column", "t,q1\n0,0\n0.1,0.1\n", "--signals q1,q3", "sim.csv: no column 'q3'"},
      {"nocommon", "t,angle\n0,0\n0.1,0.1\n", "", "no column in common"},
      {"notime", "time,q1\n0,0\n0.1,0.1\n", "", "notime.csv: no time column 't'"},
      {"overlap", "t,q1\n1,0\n2,0.1\n", "", "do not overlap"},
      {"rows", "t,q1\n0,0\n", "", "rows.csv: expected at least 2 data rows"},
      {"fields", "t,q1\n0,0\n0.1\n", "", "fields.csv:3: expected 2 fields"},
      {"unit", "t,q1\n0,0\n0.1,0.1\n", "--angle-unit furlong",
       "--angle-unit: expected \"rad\" | \"deg\""},
  };
  for (const auto& c : cases) {
    const auto m = dir / (c.name + ".csv");
    WriteFile(m, c.measured);
    const auto r = RunCli("compare '" + sim + "' '" + m.string() + "' " + c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << c.name << ": " << r.err;
  }
  const auto r = RunCli("compare '" + sim + "' '" + (dir / "absent.csv").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("absent.csv: cannot open"), std::string::npos) << r.err;
}

TEST(AnalysisCli, CompareSimulationWithItselfInDegrees) {
  const auto dir = TempDir("cli_compare");
  WriteFile(dir / "f.toml", BaseToml());
  auto r = RunCli(
      "simulate '" + (dir / "f.toml").string() + "' -o '" + (dir / "sim.csv").string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // the "measurement": every 5th sample of q1, q2 in degrees
  const CsvTable sim = CsvTable::Read(dir / "sim.csv");
  const auto t = sim.Numbers("t"), q1 = sim.Numbers("q1"), q2 = sim.Numbers("q2");
  std::string m = "t,q1,q2\n";
  for (std::size_t i = 0; i < t.size(); i += 5)
    m += fmt::format("{},{},{}\n", t[i], q1[i] * 180.0 / M_PI, q2[i] * 180.0 / M_PI);
  WriteFile(dir / "meas.csv", m);
  r = RunCli("compare '" + (dir / "sim.csv").string() + "' '" + (dir / "meas.csv").string() +
                 "' --angle-unit deg -o '" + (dir / "m.csv").string() + "' --json '" +
                 (dir / "m.json").string() + "'",
             dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("q1"), std::string::npos) << r.out;
  const CsvTable metrics = CsvTable::Read(dir / "m.csv");
  ASSERT_EQ(metrics.rows(), 2u);
  for (double v : metrics.Numbers("rmse")) EXPECT_LT(v, 1e-12);  // deg; only rad->deg rounding
  for (double v : metrics.Numbers("r2")) EXPECT_NEAR(v, 1.0, 1e-12);
  for (double v : metrics.Numbers("t_peak_error")) EXPECT_EQ(v, 0.0);
  EXPECT_NE(ReadFile(dir / "m.json").find("\"unit\": \"deg\""), std::string::npos);
}

// compare reports each signal in the unit its column is declared with (results/columns.cpp): the
// columns of the run the record beside the CSV describes (a controller's ref and u in the units
// of its measure, q1, and of its output, power), else those of the usual runs (q1 in rad, T in
// deg C, no unit for ref or u, whose unit depends on the run)
TEST(AnalysisCli, CompareUnitsAreTheColumnsDeclaredUnits) {
  const auto dir = TempDir("cli_compare_units");
  const std::string example = std::string(TCPFINGER_SOURCE_DIR) + "/examples/control_step.toml";
  auto r = RunCli("simulate '" + example + "' -o '" + (dir / "sim.csv").string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable sim = CsvTable::Read(dir / "sim.csv");
  const auto t = sim.Numbers("t"), q1 = sim.Numbers("q1"), ref = sim.Numbers("ref"),
             u = sim.Numbers("u"), temp = sim.Numbers("T");
  std::string m = "t,q1,ref,u,T\n";
  for (std::size_t i = 0; i < t.size(); i += 10)
    m += fmt::format("{},{},{},{},{}\n", t[i], q1[i], ref[i], u[i], temp[i]);
  WriteFile(dir / "meas.csv", m);
  std::filesystem::copy_file(dir / "sim.csv", dir / "alone.csv");  // no run record beside it
  auto units = [&](const std::string& csv) {
    const auto out = dir / (csv + ".metrics.csv");
    const auto run = RunCli("compare '" + (dir / csv).string() + "' '" +
                                (dir / "meas.csv").string() + "' -o '" + out.string() + "'",
                            dir);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    const CsvTable metrics = CsvTable::Read(out);
    std::map<std::string, std::string> got;
    const auto signal = static_cast<std::size_t>(metrics.Index("signal")),
               unit = static_cast<std::size_t>(metrics.Index("unit"));
    for (std::size_t i = 0; i < metrics.rows(); ++i)
      got[metrics.Row(i).at(signal)] = metrics.Row(i).at(unit);
    return got;
  };
  EXPECT_EQ(units("sim.csv"), (std::map<std::string, std::string>{
                                  {"q1", "rad"}, {"ref", "rad"}, {"u", "W"}, {"T", "deg C"}}));
  EXPECT_EQ(units("alone.csv"), (std::map<std::string, std::string>{
                                    {"q1", "rad"}, {"ref", ""}, {"u", ""}, {"T", "deg C"}}));
}

TEST(AnalysisCli, ShardedSweepMergedEqualsWholeRun) {
  const auto dir = TempDir("cli_shards");
  const std::string cfg = (dir / "s.toml").string();
  WriteFile(cfg, BaseToml() + kSweep);
  auto p = [&](const std::string& f) { return fmt::format("'{}'", (dir / f).string()); };
  auto r = RunCli("sweep '" + cfg + "' --threads 2 -o " + p("whole.csv"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");  // quiet when stderr is not a terminal
  r = RunCli("sweep '" + cfg + "' --threads 1 -o " + p("one.csv"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "whole.csv"), ReadFile(dir / "one.csv"));
  for (int k = 1; k <= 3; ++k) {
    r = RunCli(fmt::format("sweep '{}' --shard {}/3 -o {}", cfg, k, p(fmt::format("s{}.csv", k))),
               dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  r = RunCli(
      "merge-shards " + p("merged.csv") + " " + p("s3.csv") + " " + p("s1.csv") + " " + p("s2.csv"),
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "merged.csv"), ReadFile(dir / "whole.csv"));
  // the output named as every command names it: -o, then every file a shard
  r = RunCli("merge-shards " + p("s2.csv") + " -o " + p("merged_o.csv") + " " + p("s1.csv") + " " +
                 p("s3.csv"),
             dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "merged_o.csv"), ReadFile(dir / "whole.csv"));
  r = RunCli("merge-shards -o " + p("s1.csv") + " " + p("s1.csv") + " " + p("s2.csv"), dir);
  EXPECT_EQ(r.exit_code, 2);  // -o is an input
  EXPECT_NE(r.err.find("-o"), std::string::npos) << r.err;
  // a missing shard
  r = RunCli("merge-shards " + p("bad.csv") + " " + p("s1.csv") + " " + p("s3.csv"), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing"), std::string::npos) << r.err;
  // the table: 8 rows, header run, parameters, outputs, status
  const CsvTable t = CsvTable::Read(dir / "whole.csv");
  EXPECT_EQ(t.rows(), 8u);
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"run", "finger.stiffness[0]", "tendon.offset",
                                                   "peak_q1", "t90_q1", "final_q2", "status"}));
  // --seed changes the samples
  r = RunCli("sweep '" + cfg + "' --seed 12 -o " + p("seed12.csv"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir / "seed12.csv"), ReadFile(dir / "whole.csv"));
}

TEST(AnalysisCli, ShardedSensitivityMergedEqualsWholeRun) {
  const auto dir = TempDir("cli_sens");
  const std::string cfg = (dir / "s.toml").string();
  WriteFile(cfg, BaseToml() +
                     "\n[sensitivity]\nparameters = [\"finger.stiffness[0]\", \"finger.damping\", "
                     "\"tendon.offset\"]\noutputs = [\"peak_q1\", \"final_q3\"]\n");
  auto p = [&](const std::string& f) { return fmt::format("'{}'", (dir / f).string()); };
  auto r =
      RunCli("sensitivity '" + cfg + "' -o " + p("whole.csv") + " --json " + p("whole.json"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("finger.damping"), std::string::npos) << r.out;
  for (int k = 1; k <= 2; ++k) {
    r = RunCli(fmt::format("sensitivity '{}' --shard {}/2 --runs-output {}", cfg, k,
                           p(fmt::format("r{}.csv", k))),
               dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  r = RunCli("merge-shards " + p("runs.csv") + " " + p("r1.csv") + " " + p("r2.csv"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("sensitivity '" + cfg + "' --from-runs " + p("runs.csv") + " -o " + p("merged.csv"),
             dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "merged.csv"), ReadFile(dir / "whole.csv"));
  const CsvTable t = CsvTable::Read(dir / "whole.csv");
  EXPECT_EQ(t.rows(), 6u);  // 2 outputs x 3 parameters
  // the run table of another config (a value that is not perturbed changed) is refused
  r = RunCli("sensitivity '" + cfg + "' --set finger.masses[2]=0.0025 --from-runs " + p("runs.csv"),
             dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("different config"), std::string::npos) << r.err;
}

// Bounded work (issue 11): a run of a plan that could not finish or whose outputs are not finite
// numbers is counted as failed and named; when no run succeeded there is no result: exit code 3
// and nothing written. A 1000 m tendon offset is far outside the model's physics (rk45 crawls:
// the plan's step budget stops it); a run that ends before the experiment begins has no rmse.
TEST(AnalysisCli, SweepWithNoSuccessfulRunExits3AndWritesNothing) {
  const auto dir = TempDir("cli_sweep_none");
  const std::string grid =
      "\n[sweep]\nmethod = \"grid\"\noutputs = [\"peak_q1\"]\n[[sweep.parameters]]\n"
      "path = \"tendon.offset\"\nvalues = [VALUES]\n";
  auto config = [&](const std::string& values) {
    std::string g = grid;
    g.replace(g.find("VALUES"), 6, values);
    return BaseToml() + g;
  };
  WriteFile(dir / "none.toml", config("1000.0, 2000.0"));
  auto r = RunCli("sweep none.toml -o none.csv", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(
      r.err.find(
          "error: simulation stopped: sweep: none of the 2 run(s) succeeded, so nothing is written "
          "(the first: run 0 failed: "),
      std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("step budget"), std::string::npos) << r.err;  // the message names the budget
  EXPECT_NE(r.err.find("2 of 2 run(s) failed (2 could not finish, 0 gave nan outputs)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "none.csv"));
  // one good run: the table is written, the failed run is named and marked failed
  WriteFile(dir / "some.toml", config("0.0045, 1000.0"));
  r = RunCli("sweep some.toml -o some.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: sweep run 1 failed: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1 of 2 run(s) failed (1 could not finish, 0 gave nan outputs)"),
            std::string::npos)
      << r.err;
  const analysis::RunTable t = analysis::ReadRunTable(dir / "some.csv");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.outcomes[0].status, analysis::RunStatus::kOk);
  EXPECT_EQ(t.outcomes[1].status, analysis::RunStatus::kFailed);
}

TEST(AnalysisCli, NanOutputsCountAsFailedRuns) {
  const auto dir = TempDir("cli_sweep_nan");
  // measured from 0.5 s on: a run of 0.2 or 0.3 s ends before it, so its rmse is not a number
  WriteFile(dir / "exp.csv", "t,q1\n0.5,0.1\n0.55,0.1\n0.6,0.1\n");
  const std::string sweep =
      "\n[sweep]\nmethod = \"grid\"\nexperiment = \"exp.csv\"\n"
      "outputs = [\"peak_q1\", \"rmse_q1\"]\n[[sweep.parameters]]\n"
      "path = \"simulation.duration\"\nvalues = [VALUES]\n";
  auto config = [&](const std::string& values) {
    std::string g = sweep;
    g.replace(g.find("VALUES"), 6, values);
    return BaseToml() + g;
  };
  WriteFile(dir / "none.toml", config("0.2, 0.3"));
  auto r = RunCli("sweep none.toml -o none.csv", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("warning: sweep run 0 failed: output(s) rmse_q1 not a finite number (nan)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("2 of 2 run(s) failed (0 could not finish, 2 gave nan outputs)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("error: simulation stopped: sweep: none of the 2 run(s) succeeded"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "none.csv"));
  WriteFile(dir / "some.toml", config("0.6, 0.2"));
  r = RunCli("sweep some.toml -o some.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: sweep run 1 failed: output(s) rmse_q1 not a finite number (nan)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1 of 2 run(s) failed (0 could not finish, 1 gave nan outputs)"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "some.csv"));
}

// a sensitivity is nothing without its nominal run: when that fails, the plan stops after it
// (one run, not 2 per parameter more), exit code 3, nothing written; the message names the
// budget that stopped it (here simulation.max_steps, lowered so that the test is quick)
TEST(AnalysisCli, SensitivityWhoseNominalRunFailsExits3AfterOneRun) {
  const auto dir = TempDir("cli_sens_nominal");
  WriteFile(dir / "s.toml",
            BaseToml() +
                "\n[sensitivity]\nparameters = [\"finger.stiffness[0]\", "
                "\"finger.damping\", \"tendon.offset\"]\noutputs = [\"peak_q1\"]\n");
  auto r = RunCli(
      "sensitivity s.toml --set tendon.offset=1000 --set simulation.max_steps=1e5 -o s.csv --json "
      "s.json "
      "--runs-output runs.csv",
      dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("[sensitivity]: the nominal run (the config as given) failed, so no "
                       "perturbed run is tried: "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("simulation.max_steps"), std::string::npos) << r.err;
  for (const char* f : {"s.csv", "s.json", "runs.csv"})
    EXPECT_FALSE(std::filesystem::exists(dir / f)) << f;
}

// sweep and sensitivity say on stderr how many runs went above muscle.max_temperature (the
// power finger at 60 deg C: 25 + 42.9 P deg C after 4 s, so 1 and 1.5 W are hot, 0.5 W not)
TEST(AnalysisCli, SweepAndSensitivityReportRunsAboveTheTemperatureLimit) {
  const auto dir = TempDir("cli_hot");
  std::string base = ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/power_1.0W.toml");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"duration = 20.0", "duration = 4.0"},
        {"output_dt = 0.001", "output_dt = 0.01"},
        {"max_temperature = 150.0", "max_temperature = 60.0"}})
    base.replace(base.find(from), from.size(), to);
  WriteFile(dir / "sw.toml",
            base +
                "\n[sweep]\nmethod = \"grid\"\noutputs = [\"max_T\"]\n[[sweep.parameters]]\n"
                "path = \"input.value\"\nvalues = [0.5, 1.0, 1.5]\n");
  auto r = RunCli("sweep sw.toml -o sw.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(
      r.err.find("warning: sweep: 2 of 3 runs exceeded muscle.max_temperature; the hottest, run 2 "
                 "(input.value = 1.5), reached "),
      std::string::npos)
      << r.err;
  WriteFile(dir / "se.toml",
            base + "\n[sensitivity]\nparameters = [\"input.value\"]\noutputs = [\"max_T\"]\n");
  r = RunCli("sensitivity se.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(
      r.err.find(
          "warning: sensitivity: 3 of 3 runs exceeded muscle.max_temperature; the hottest, run 2 "
          "(input.value = 1.05), reached "),
      std::string::npos)
      << r.err;
  // a cool sweep says nothing of it
  WriteFile(dir / "cool.toml",
            base +
                "\n[sweep]\nmethod = \"grid\"\noutputs = [\"max_T\"]\n[[sweep.parameters]]\n"
                "path = \"input.value\"\nvalues = [0.25, 0.5]\n");
  r = RunCli("sweep cool.toml -o cool.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("max_temperature"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace tcpfinger
