// Sweeps: sample designs (grid order, Latin-hypercube strata, seeded counter-based samples),
// determinism (1 vs 2 threads bit for bit; shards 1/3, 2/3, 3/3 merged == the whole run), the
// merge checks, and a bad sample named with its run and key.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <set>

#include "tcpfinger/analysis/sweep.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/interrupt.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger::analysis {
namespace {

using testing::TempDir;
using testing::WriteFile;

std::string BaseToml(double duration) {
  return testing::ReferenceToml(fmt::format("{}", duration));
}

SweepSpec Spec(const std::string& sweep_table, const Config** base_out = nullptr) {
  static Config base;
  const std::string text = BaseToml(0.6) + "\n" + sweep_table;
  base = ParseConfig(text, "sweep.toml");
  if (base_out) *base_out = &base;
  return ParseSweepSpec(text, "sweep.toml", base);
}

const char* kLhs = R"(
[sweep]
method = "lhs"
samples = 50
seed = 7
outputs = ["peak_q1", "final_q3", "t90_q2"]
[[sweep.parameters]]
path = "finger.stiffness[0]"
min = 0.005
max = 0.02
[[sweep.parameters]]
path = "finger.damping"
min = 1e-4
max = 1e-3
spacing = "log"
[[sweep.parameters]]
path = "tendon.offset"
min = 0.003
max = 0.006
)";

TEST(Sweep, LatinHypercubeHitsEveryStratumOnce) {
  const SweepSpec spec = Spec(kLhs);
  const SweepDesign d(spec);
  ASSERT_EQ(d.size(), 50);
  for (std::size_t j = 0; j < spec.parameters.size(); ++j) {
    std::vector<int> hits(50, 0);
    for (long i = 0; i < 50; ++i) {
      const double u = d.UnitSample(i)[j];
      ASSERT_GE(u, 0.0);
      ASSERT_LT(u, 1.0);
      hits[static_cast<std::size_t>(std::floor(u * 50))]++;
      const double v = d.Sample(i)[j];
      EXPECT_GE(v, spec.parameters[j].min);
      EXPECT_LE(v, spec.parameters[j].max);
    }
    for (int s = 0; s < 50; ++s)
      EXPECT_EQ(hits[static_cast<std::size_t>(s)], 1) << "parameter " << j << " stratum " << s;
  }
  // log spacing: the strata are even in log(value)
  const auto& p = spec.parameters[1];
  std::set<long> strata;
  for (long i = 0; i < 50; ++i) {
    const double v = d.Sample(i)[1];
    strata.insert(static_cast<long>(
        std::floor((std::log(v) - std::log(p.min)) / (std::log(p.max) - std::log(p.min)) * 50)));
  }
  EXPECT_EQ(strata.size(), 50u);
}

// the strata permutation is a bijection of [0, n) for every n (odd sizes, powers of 2 and one
// more), differs between keys, and needs no table: a 1e9-sample Latin hypercube is built at once
// and its last run has a stratum in range
TEST(Sweep, StrataPermutationIsABijectionForEverySize) {
  for (const std::uint64_t n : {1ull, 2ull, 3ull, 5ull, 64ull, 65ull, 100ull, 1000ull, 4097ull}) {
    SCOPED_TRACE(n);
    std::vector<int> hits(n, 0);
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t p = PermuteIndex(i, n, 7, 0);
      ASSERT_LT(p, n);
      ++hits[p];
    }
    EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), static_cast<long>(n));
  }
  int same = 0;
  for (std::uint64_t i = 0; i < 1000; ++i)
    same += PermuteIndex(i, 1000, 7, 0) == PermuteIndex(i, 1000, 7, 1);
  EXPECT_LT(same, 10);  // two parameters get (nearly) independent permutations
  SweepSpec spec = Spec(kLhs);
  spec.samples = 1'000'000'000;
  const SweepDesign d(spec);
  const std::vector<double> u = d.UnitSample(999'999'999);
  for (double v : u) {
    EXPECT_GE(v, 0.0);
    EXPECT_LT(v, 1.0);
  }
}

TEST(Sweep, SameSeedSameSamplesAndSampleDependsOnlyOnIndex) {
  SweepSpec spec = Spec(kLhs);
  const SweepDesign a(spec), b(spec);
  for (long i = 0; i < 50; ++i) EXPECT_EQ(a.Sample(i), b.Sample(i));
  SweepSpec other = spec;
  other.seed = 8;
  EXPECT_NE(SweepDesign(other).Sample(0), a.Sample(0));
  // random: sample i is the same whatever the number of samples (counter-based)
  spec.method = SweepMethod::kRandom;
  SweepSpec more = spec;
  more.samples = 5000;
  const SweepDesign r(spec), rm(more);
  for (long i = 0; i < 50; ++i) EXPECT_EQ(r.Sample(i), rm.Sample(i));
  // and roughly uniform: the mean of 5000 unit samples is 0.5 +/- 4 sigma (sigma =
  // 0.289/sqrt(5000))
  double sum = 0;
  for (long i = 0; i < 5000; ++i) sum += rm.UnitSample(i)[0];
  EXPECT_NEAR(sum / 5000, 0.5, 4 * 0.2887 / std::sqrt(5000.0));
  // the values are fixed across platforms: SplitMix64 of a known input (reference value of the
  // published algorithm: state 0 -> first output 0xE220A8397B1DCDAF)
  EXPECT_EQ(SplitMix64(0), 0xE220A8397B1DCDAFull);
}

TEST(Sweep, GridOrderLastParameterFastest) {
  const SweepSpec spec = Spec(R"(
[sweep]
method = "grid"
outputs = ["peak_q1"]
[[sweep.parameters]]
path = "finger.stiffness[0]"
min = 0.01
max = 0.03
levels = 3
[[sweep.parameters]]
path = "tendon.offset"
values = [0.004, 0.005]
)");
  const SweepDesign d(spec);
  ASSERT_EQ(d.size(), 6);
  const std::vector<std::vector<double>> want{{0.01, 0.004}, {0.01, 0.005}, {0.02, 0.004},
                                              {0.02, 0.005}, {0.03, 0.004}, {0.03, 0.005}};
  for (long i = 0; i < 6; ++i) EXPECT_EQ(d.Sample(i), want[static_cast<std::size_t>(i)]) << i;
}

// a non-physical corner (a 1000 m tendon offset: rk45 would crawl through 2e7 steps) fails
// within the plan's step budget, step_budget (100) x the nominal run's steps per simulated
// second x the run's duration, at least 1e5, and says so; the rest runs. The budget scales
// with each run's duration: a run 100 times longer than the nominal is not cut short.
TEST(Sweep, NonPhysicalRunFailsWithinThePlanStepBudget) {
  const Config* base = nullptr;
  const SweepSpec spec = Spec(R"(
[sweep]
method = "grid"
outputs = ["peak_q1"]
[[sweep.parameters]]
path = "tendon.offset"
values = [0.0045, 1000.0]
)",
                              &base);
  const double rate = PlanStepBudget(*base, spec.step_budget);
  const long nominal = Simulate(FingerSystem(*base), *base).stats.steps;
  EXPECT_DOUBLE_EQ(rate, 100.0 * static_cast<double>(nominal) / base->simulation.duration);
  EXPECT_EQ(PlanStepBudget(*base, 0.0), 0.0);
  const RunTable t = RunSweep(*base, spec, ParallelOptions{}, "sweep.toml");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.outcomes[0].status, RunStatus::kOk);
  EXPECT_TRUE(std::isfinite(t.outcomes[0].values[0]));
  EXPECT_EQ(t.outcomes[1].status, RunStatus::kFailed);
  const double budget = std::max(1e5, rate * base->simulation.duration);
  EXPECT_NE(t.outcomes[1].message.find(fmt::format("needed more than {:.3g} steps", budget)),
            std::string::npos)
      << t.outcomes[1].message;
  EXPECT_NE(t.outcomes[1].message.find("raise step_budget or set it to 0"), std::string::npos)
      << t.outcomes[1].message;

  const SweepSpec longer = Spec(R"(
[sweep]
method = "grid"
outputs = ["final_q1"]
[[sweep.parameters]]
path = "simulation.duration"
values = [0.6, 60.0]
)",
                                &base);
  const RunTable l = RunSweep(*base, longer, ParallelOptions{}, "sweep.toml");
  ASSERT_EQ(l.rows(), 2u);
  EXPECT_EQ(l.outcomes[1].status, RunStatus::kOk) << l.outcomes[1].message;
}

// a small sweep that runs fast: 12 runs of 0.6 s
const char* kSmall = R"(
[sweep]
method = "random"
samples = 12
seed = 3
outputs = ["peak_q1", "tpeak_q2", "final_q3", "t90_q1", "peak_F"]
[[sweep.parameters]]
path = "finger.stiffness[1]"
min = 0.003
max = 0.012
[[sweep.parameters]]
path = "finger.inertias[2]"
min = 3e-8
max = 1.2e-7
)";

TEST(Sweep, IdenticalForOneAndTwoThreads) {
  const Config* base = nullptr;
  const SweepSpec spec = Spec(kSmall, &base);
  ParallelOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const RunTable a = RunSweep(*base, spec, one, "sweep.toml");
  const RunTable b = RunSweep(*base, spec, two, "sweep.toml");
  ASSERT_EQ(a.rows(), 12u);
  for (std::size_t r = 0; r < a.rows(); ++r) {
    EXPECT_EQ(a.run[r], static_cast<long>(r));
    EXPECT_EQ(a.outcomes[r].status, RunStatus::kOk);
    for (std::size_t k = 0; k < a.outcomes[r].values.size(); ++k)
      EXPECT_EQ(a.outcomes[r].values[k], b.outcomes[r].values[k]);  // bit for bit
  }
  EXPECT_EQ(RunTableCsv(a), RunTableCsv(b));
  // the outputs vary with the parameters (the sweep is not a constant)
  std::set<double> peaks;
  for (const auto& o : a.outcomes) peaks.insert(o.values[0]);
  EXPECT_EQ(peaks.size(), 12u);
}

TEST(Sweep, ShardsMergedEqualTheWholeRun) {
  const Config* base = nullptr;
  const SweepSpec spec = Spec(kSmall, &base);
  const auto dir = TempDir("sweep_shards");
  const std::string whole = RunTableCsv(RunSweep(*base, spec, {}, "sweep.toml"));
  std::vector<std::filesystem::path> files;
  long rows = 0;
  for (long k = 1; k <= 3; ++k) {
    ParallelOptions o;
    o.shard = {k, 3};
    o.threads = static_cast<int>(k % 2 + 1);  // mixed thread counts too
    const RunTable t = RunSweep(*base, spec, o, "sweep.toml");
    rows += static_cast<long>(t.rows());
    files.push_back(dir / fmt::format("shard_{}.csv", k));
    WriteFile(files.back(), RunTableCsv(t));
  }
  EXPECT_EQ(rows, 12);
  // merge in any order
  std::reverse(files.begin(), files.end());
  EXPECT_EQ(MergeShards(files), whole);

  // a shard twice: duplicate indices
  try {
    MergeShards({files[0], files[1], files[2], files[0]});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("appears twice"), std::string::npos) << e.what();
  }
  // a shard missing
  try {
    MergeShards({files[0], files[2]});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
  // a shard of another plan (other seed)
  SweepSpec other = spec;
  other.seed = 4;
  ParallelOptions o;
  o.shard = {2, 3};
  WriteFile(dir / "other.csv", RunTableCsv(RunSweep(*base, other, o, "sweep.toml")));
  try {
    MergeShards({files[0], dir / "other.csv", files[2]});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("different plan"), std::string::npos) << e.what();
  }
}

// A shard is read as a run table (every field checked), and the merge is written as one: a
// merged CSV merges again to itself. Before, merge-shards copied header and rows as text: a
// quoted header name holding a comma (a fuzz finding) came out as several columns, one
// without a name, and the merge could not be read again; a row's bad number went through.
TEST(Sweep, MergeChecksFieldsAndMergesAgainToItself) {
  const auto dir = TempDir("sweep_merge_fields");
  const std::string meta = "# tcpfinger sweep: total_runs=2 parameters=1 outputs=1 plan=x\n";
  WriteFile(dir / "a.csv", meta + "run,p,o,status\n1,0.5,2,ok\n");
  WriteFile(dir / "b.csv", meta + "run,p,o,status\n0,0.25,nan,failed\n");
  const std::string merged = MergeShards({dir / "a.csv", dir / "b.csv"});
  EXPECT_EQ(merged, meta + "run,p,o,status\n0,0.25,nan,failed\n1,0.5,2,ok\n");
  WriteFile(dir / "merged.csv", merged);
  EXPECT_EQ(MergeShards({dir / "merged.csv"}), merged);

  const auto refused = [&](const std::string& text, const std::string& expected) {
    WriteFile(dir / "bad.csv", text);
    try {
      MergeShards({dir / "bad.csv", dir / "a.csv"});
      ADD_FAILURE() << "merged: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  // the fuzz finding's shape: a quote that is not closed (it made the header one name with
  // commas; the CSV reader refuses it now)
  refused("# tcpfinger sweep: total_runs=0 parameters=2 outputs=2 method=grid\n\",0.02,0.3,x\n",
          "bad.csv:2: header: field 1 opens a quote (\") that is not closed on its line");
  refused(meta + "run,\"p,q\",o,status\n", "bad.csv:2: header: column 2 ('p,q'): expected a name");
  refused(meta + "run,p,o,status\n0,zero,2,ok\n",
          "bad.csv:3: column 'p': expected a number, got 'zero'");
  refused(meta + "run,p,o,status\n0,1,2,fine\n", "bad.csv:3: status: expected ok | stopped");
  refused(meta + "run;p;o;status\n0;1;2;ok\n", "bad.csv:2: header: expected comma-separated");
  refused("# tcpfinger sweep: total_runs=2 parameters=1 outputs=1 plan=y\nrun,p,o,status\n",
          "different plan");
  refused(meta + "run,p,other,status\n0,1,2,ok\n", "header differs from");
}

TEST(Sweep, ShardRangesCoverEveryRunOnce) {
  for (long total : {0L, 1L, 7L, 10000L}) {
    for (long n : {1L, 2L, 3L, 8L, 13L}) {
      long next = 0;
      for (long k = 1; k <= n; ++k) {
        const auto [a, b] = ShardRange(total, {k, n});
        EXPECT_EQ(a, next);
        EXPECT_LE(b - a, total / n + 1);
        next = b;
      }
      EXPECT_EQ(next, total);
    }
  }
  EXPECT_THROW(ParseShard("0/3"), InputError);
  EXPECT_THROW(ParseShard("4/3"), InputError);
  EXPECT_THROW(ParseShard("2-3"), InputError);
  EXPECT_EQ(ParseShard("2/3").k, 2);
}

TEST(Sweep, BadSampleIsAnErrorNamingRunAndKey) {
  const Config* base = nullptr;
  const SweepSpec spec = Spec(R"(
[sweep]
method = "grid"
outputs = ["peak_q1"]
[[sweep.parameters]]
path = "finger.stiffness[0]"
values = [0.01, -0.002]
)",
                              &base);
  try {
    RunSweep(*base, spec, {}, "sweep.toml");
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(
        msg.find("sweep.toml: [sweep] run 1 (finger.stiffness[0] = -0.002): finger.stiffness[0]:"),
        std::string::npos)
        << msg;
  }
}

TEST(Sweep, RunTableReadsBack) {
  const Config* base = nullptr;
  const SweepSpec spec = Spec(kSmall, &base);
  const auto dir = TempDir("sweep_read");
  const RunTable t = RunSweep(*base, spec, {}, "sweep.toml");
  WriteFile(dir / "t.csv", RunTableCsv(t));
  const RunTable back = ReadRunTable(dir / "t.csv");
  EXPECT_EQ(back.parameter_names, t.parameter_names);
  EXPECT_EQ(back.output_names, t.output_names);
  ASSERT_EQ(back.rows(), t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    EXPECT_EQ(back.parameters[r], t.parameters[r]);
    EXPECT_EQ(back.outcomes[r].values, t.outcomes[r].values);
  }
}

// The power-input finger heated for 4 s with a limit of 60 deg C, the power swept over
// 0.25 .. 1.5 W: a first-order muscle (C_th T' = P - lambda (T - T_amb), the small work term
// aside) reaches T_amb + P / lambda (1 - exp(-lambda t / C_th)) = 25 + 42.9 P deg C at 4 s, so
// the runs at 1, 1.25 and 1.5 W are above the limit and 0.25 .. 0.75 W (at most 57.2 deg C)
// are not. The count, the hottest run and its temperature are checked against the closed form
// and against simulating each run on its own (simulate's warning, the T column's maximum).
std::string HotBase() {
  std::string s =
      testing::ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/power_1.0W.toml");
  auto swap = [&](const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
  };
  swap("duration = 20.0", "duration = 4.0");
  swap("output_dt = 0.001", "output_dt = 0.01");
  swap("max_temperature = 150.0", "max_temperature = 60.0");
  return s;
}

TEST(Sweep, RunsAboveTheTemperatureLimitAreCountedAsSimulateWarnsThem) {
  const std::string text = HotBase() + R"(
[sweep]
method = "grid"
outputs = ["max_T"]
[[sweep.parameters]]
path = "input.value"
values = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
)";
  const Config base = ParseConfig(text, "hot.toml");
  const SweepSpec spec = ParseSweepSpec(text, "hot.toml", base);
  const RunTable t = RunSweep(base, spec, ParallelOptions{}, "hot.toml");
  ASSERT_EQ(t.rows(), 6u);
  const double ta = base.actuators[0].muscle.ambient_temperature,
               lambda = base.actuators[0].muscle.heat_loss,
               c = base.actuators[0].muscle.heat_capacity;
  long warned = 0;
  double hottest = -1e300;
  long hottest_run = -1;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const double p = t.parameters[r][0];
    const Config cr = ApplySample(base, spec, {p});
    const SimulationResult sim = Simulate(FingerSystem(cr), cr);
    bool warns = false;
    for (const auto& w : sim.warnings) warns |= w.find("max_temperature") != std::string::npos;
    warned += warns;
    const double closed = ta + p / lambda * (1.0 - std::exp(-lambda * 4.0 / c));
    EXPECT_NEAR(t.outcomes[r].peak_temperature, closed, 0.5) << p;
    EXPECT_EQ(t.outcomes[r].over_temperature(), warns) << p;
    EXPECT_EQ(t.outcomes[r].over_temperature(), closed > 60.0) << p;
    EXPECT_EQ(t.outcomes[r].max_temperature, 60.0);
    EXPECT_DOUBLE_EQ(t.outcomes[r].peak_temperature, t.outcomes[r].values[0]);  // the max_T output
    if (t.outcomes[r].peak_temperature > hottest) {
      hottest = t.outcomes[r].peak_temperature;
      hottest_run = t.run[r];
    }
  }
  EXPECT_EQ(warned, 3);
  const HotRuns h = FindHotRuns(t);
  EXPECT_EQ(h.count, warned);
  EXPECT_EQ(h.runs, 6);
  EXPECT_EQ(t.run[h.worst_row], hottest_run);
  EXPECT_EQ(t.parameters[h.worst_row][0], 1.5);
  EXPECT_EQ(h.worst_temperature, hottest);
  EXPECT_EQ(h.limit, 60.0);
  EXPECT_EQ(
      HotRunsWarning(t, "sweep"),
      fmt::format(
          "sweep: 3 of 6 runs exceeded muscle.max_temperature; the hottest, run {} (input.value = "
          "1.5), reached {:.2f} deg C (its limit 60 deg C)",
          hottest_run, hottest));
  // under the limit everywhere: no line
  RunTable cool = t;
  for (auto& o : cool.outcomes) o.max_temperature = 1000.0;
  EXPECT_EQ(FindHotRuns(cool).count, 0);
  EXPECT_EQ(HotRunsWarning(cool, "sweep"), "");
}

// --- the interrupt check (io/interrupt.hpp): Ctrl-C in Python ---------------------------------

// a check that says stop at its `stop_at`-th call, counting every call
std::atomic<long> g_checks{0};
long g_stop_at = 0;
bool CountingCheck() { return ++g_checks >= g_stop_at; }

struct InstalledCheck {
  explicit InstalledCheck(long stop_at) {
    g_checks = 0;
    g_stop_at = stop_at;
    SetInterruptCheck(&CountingCheck);
  }
  ~InstalledCheck() { SetInterruptCheck(nullptr); }
};

TEST(Interrupt, SimulateStopsPromptlyWithInterrupted) {
  const Config c = ParseConfig(BaseToml(20.0), "long.toml");
  const FingerSystem system(c);
  const long steps = Simulate(system, c).stats.steps;  // no check: the whole run
  ASSERT_GT(steps, 2 * 64 * 5);
  {
    const InstalledCheck check(5);
    EXPECT_THROW(Simulate(system, c), Interrupted);
    EXPECT_EQ(g_checks.load(), 5);  // polled every 64 steps: stopped after 320 of the steps
  }
  // without a check again: the same run as before
  EXPECT_EQ(Simulate(system, c).stats.steps, steps);
}

TEST(Interrupt, APlanStopsWithInterruptedNotWithFailedRuns) {
  const Config* base = nullptr;
  SweepSpec spec = Spec(kLhs, &base);
  const InstalledCheck check(3);
  ParallelOptions two;
  two.threads = 2;
  EXPECT_THROW(RunSweep(*base, spec, two, "sweep.toml"), Interrupted);
  // the check said stop once; the runs after it were skipped (not 50 runs of polling)
  EXPECT_LT(g_checks.load(), 3 + 2 * 50);
}

}  // namespace
}  // namespace tcpfinger::analysis
