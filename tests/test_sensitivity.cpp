// One-at-a-time sensitivities against central finite differences computed here by running
// Simulate directly on hand-perturbed configs, with the outputs computed by loops written in the
// test (not the library's stats). Tolerance: 1e-9 relative (the same simulations, only the
// arithmetic order differs). Also: thread count and sharding do not change the result.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger::analysis {
namespace {

using testing::TempDir;
using testing::WriteFile;

// the reference finger of examples/ (ramp to 1 N in 1 s, hold) for 1.5 s
std::string BaseToml() { return testing::ReferenceToml("1.5"); }

struct Fixture {
  std::filesystem::path dir, file;
  Config base;
  SensitivitySpec spec;
};

// an "experiment": the finger with a 20 % stiffer MCP, q in degrees, sampled every 10 ms
void WriteExperiment(const std::filesystem::path& path, const Config& base) {
  Config c = base;
  c.finger.stiffness[0] *= 1.2;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  std::string csv = "t,q1,q2\n";
  for (std::size_t i = 0; i < r.t.size(); i += 10)
    csv += fmt::format("{},{},{}\n", r.t[i], r.x[i][0] * 180.0 / M_PI, r.x[i][1] * 180.0 / M_PI);
  WriteFile(path, csv);
}

Fixture Make(const std::string& name) {
  Fixture f;
  f.dir = TempDir(name);
  f.file = f.dir / "sens.toml";
  const std::string base = BaseToml();
  const Config probe = ParseConfig(base, f.file);
  WriteExperiment(f.dir / "measured.csv", probe);
  const std::string text = base + R"(
[sensitivity]
parameters = ["finger.stiffness[0]", "finger.damping", "tendon.offset", "finger.masses[2]"]
percent = 2.0
outputs = ["peak_q1", "final_q2", "t90_q1", "rmse_q1"]
experiment = "measured.csv"
experiment_angle_unit = "deg"
)";
  WriteFile(f.file, text);
  f.base = LoadConfig(f.file);  // ignores [sensitivity]
  f.spec = ReadSensitivitySpec(f.file, f.base);
  return f;
}

// outputs by hand: peak = value of largest |q - q(0)|, final, first 90 % crossing (linear
// interpolation), RMSE against the measured samples (rad) at matching times
struct HandOutputs {
  double peak_q1, final_q2, t90_q1, rmse_q1;
};

HandOutputs RunByHand(const Config& c, const std::vector<double>& tm,
                      const std::vector<double>& q1m) {
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  HandOutputs o{};
  std::size_t ip = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (std::abs(r.x[i][0] - r.x[0][0]) > std::abs(r.x[ip][0] - r.x[0][0])) ip = i;
  o.peak_q1 = r.x[ip][0];
  o.final_q2 = r.x.back()[1];
  // in excursions towards the peak (q1 first sags under gravity: the peak is negative)
  const double x0 = r.x[0][0], sign = o.peak_q1 > x0 ? 1.0 : -1.0;
  const double target = 0.9 * sign * (o.peak_q1 - x0);
  for (std::size_t i = 1; i <= ip; ++i) {
    const double b = sign * (r.x[i][0] - x0);
    if (b >= target) {
      const double a = sign * (r.x[i - 1][0] - x0);
      o.t90_q1 = r.t[i - 1] + (r.t[i] - r.t[i - 1]) * (target - a) / (b - a);
      break;
    }
  }
  // the measured times are every 10th output time: compare sample for sample
  double ss = 0;
  for (std::size_t k = 0; k < tm.size(); ++k) {
    const std::size_t i = k * 10;
    EXPECT_NEAR(r.t[i], tm[k], 1e-12);
    ss += (r.x[i][0] - q1m[k]) * (r.x[i][0] - q1m[k]);
  }
  o.rmse_q1 = std::sqrt(ss / static_cast<double>(tm.size()));
  return o;
}

double Get(const HandOutputs& o, const std::string& name) {
  if (name == "peak_q1") return o.peak_q1;
  if (name == "final_q2") return o.final_q2;
  if (name == "t90_q1") return o.t90_q1;
  return o.rmse_q1;
}

TEST(Sensitivity, EqualsFiniteDifferencesComputedByHand) {
  const Fixture f = Make("sens_fd");
  const RunTable runs = RunSensitivityPlan(f.base, f.spec, {}, f.file.string());
  ASSERT_EQ(runs.rows(), 9u);
  const std::vector<SensitivityEntry> entries = Sensitivities(f.base, f.spec, runs);
  ASSERT_EQ(entries.size(), 16u);

  // the experiment, read back by hand (deg -> rad)
  const CsvTable m = CsvTable::Read(f.dir / "measured.csv");
  const std::vector<double> tm = m.Numbers("t");
  std::vector<double> q1m = m.Numbers("q1");
  for (double& v : q1m) v *= M_PI / 180.0;

  const double h = 0.02;
  const HandOutputs nominal = RunByHand(f.base, tm, q1m);
  // perturbations written out per parameter, each element scaled by (1 +/- h)
  auto perturbed = [&](const std::string& p, double factor) {
    Config c = f.base;
    if (p == "finger.stiffness[0]") c.finger.stiffness[0] *= factor;
    if (p == "finger.damping") c.finger.damping *= factor;  // all three elements
    if (p == "tendon.offset") c.actuators[0].tendon.offset *= factor;
    if (p == "finger.masses[2]") c.finger.masses[2] *= factor;
    return c;
  };
  for (const std::string& p : f.spec.parameters) {
    const HandOutputs lo = RunByHand(perturbed(p, 1 - h), tm, q1m);
    const HandOutputs hi = RunByHand(perturbed(p, 1 + h), tm, q1m);
    for (const std::string& out : f.spec.outputs) {
      const double y0 = Get(nominal, out), ym = Get(lo, out), yp = Get(hi, out);
      const double s_fd = (yp - ym) / (2 * h * y0);  // (dY/Y) / (dp/p), central
      const double p0 = GetConfigValue(f.base, p == "finger.damping" ? "finger.damping[0]" : p);
      const double d_fd = (yp - ym) / (2 * h * p0);
      const SensitivityEntry* e = nullptr;
      for (const auto& x : entries)
        if (x.parameter == p && x.output == out) e = &x;
      ASSERT_NE(e, nullptr) << p << " " << out;
      EXPECT_NEAR(e->y0, y0, 1e-12 * std::abs(y0)) << out;
      EXPECT_NEAR(e->y_minus, ym, 1e-12 * std::abs(ym)) << p << " " << out;
      EXPECT_NEAR(e->y_plus, yp, 1e-12 * std::abs(yp)) << p << " " << out;
      EXPECT_NEAR(e->s, s_fd, 1e-9 * std::max(1.0, std::abs(s_fd))) << p << " " << out;
      EXPECT_NEAR(e->dy_dp, d_fd, 1e-9 * std::abs(d_fd)) << p << " " << out;
      EXPECT_EQ(e->nominal, p0);
    }
  }
  // physics sanity (not the proof): a larger tendon offset (moment arm) flexes the PIP more
  for (const auto& e : entries) {
    if (e.output == "final_q2" && e.parameter == "tendon.offset") {
      EXPECT_GT(e.s, 0.5);
    }
  }
}

TEST(Sensitivity, RankedByMagnitudePerOutput) {
  const Fixture f = Make("sens_rank");
  const auto entries = Sensitivities(f.base, f.spec, RunSensitivityPlan(f.base, f.spec, {}, "t"));
  const std::size_t np = f.spec.parameters.size();
  for (std::size_t k = 0; k < f.spec.outputs.size(); ++k) {
    for (std::size_t j = 0; j < np; ++j) {
      const auto& e = entries[k * np + j];
      EXPECT_EQ(e.output, f.spec.outputs[k]);
      EXPECT_EQ(e.rank, static_cast<int>(j + 1));
      if (j > 0) {
        EXPECT_GE(std::abs(entries[k * np + j - 1].s), std::abs(e.s));
      }
    }
  }
  // the terminal / CSV / JSON forms carry every entry
  const std::string csv = SensitivityCsv(entries, f.spec.percent);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(entries.size() + 1));
  EXPECT_NE(SensitivityJson(entries, 2.0).find("\"parameter\": \"tendon.offset\""),
            std::string::npos);
  EXPECT_NE(SensitivityText(entries, 2.0).find("finger.masses[2]"), std::string::npos);
}

TEST(Sensitivity, SameForOneAndTwoThreadsAndForMergedShards) {
  const Fixture f = Make("sens_shards");
  ParallelOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const std::string a = RunTableCsv(RunSensitivityPlan(f.base, f.spec, one, "t"));
  const std::string b = RunTableCsv(RunSensitivityPlan(f.base, f.spec, two, "t"));
  EXPECT_EQ(a, b);
  std::vector<std::filesystem::path> files;
  for (long k = 1; k <= 2; ++k) {
    ParallelOptions o;
    o.shard = {k, 2};
    files.push_back(f.dir / fmt::format("runs_{}.csv", k));
    WriteFile(files.back(), RunTableCsv(RunSensitivityPlan(f.base, f.spec, o, "t")));
  }
  const std::string merged = MergeShards(files);
  EXPECT_EQ(merged, a);
  WriteFile(f.dir / "merged.csv", merged);
  const auto from_file = Sensitivities(f.base, f.spec, ReadRunTable(f.dir / "merged.csv"));
  const auto direct = Sensitivities(f.base, f.spec, RunSensitivityPlan(f.base, f.spec, one, "t"));
  ASSERT_EQ(from_file.size(), direct.size());
  for (std::size_t i = 0; i < direct.size(); ++i) {
    EXPECT_EQ(from_file[i].parameter, direct[i].parameter);
    EXPECT_EQ(from_file[i].s, direct[i].s);  // bit for bit: shortest round-trip numbers
  }
  // a run table from another percent is refused
  SensitivitySpec other = f.spec;
  other.percent = 3.0;
  EXPECT_THROW(Sensitivities(f.base, other, ReadRunTable(f.dir / "merged.csv")), InputError);
}

// the experiment is read and checked once, with the spec: the runs score against that data,
// not a second reading of the file (which may have changed or gone since)
TEST(Sensitivity, RunsScoreTheExperimentReadWithTheSpec) {
  const Fixture f = Make("sens_read_once");
  ParallelOptions one;
  one.threads = 1;
  const std::string before = RunTableCsv(RunSensitivityPlan(f.base, f.spec, one, "t"));
  std::filesystem::remove(f.dir / "measured.csv");
  const std::string after = RunTableCsv(RunSensitivityPlan(f.base, f.spec, one, "t"));
  EXPECT_EQ(after, before);
  EXPECT_NE(before.find("rmse_q1"), std::string::npos);
}

TEST(Sensitivity, ZeroNominalIsAnErrorNamingTheKey) {
  const auto dir = TempDir("sens_zero");
  const std::string text =
      BaseToml() + "\n[sensitivity]\nparameters = [\"initial.q[0]\"]\noutputs = [\"peak_q1\"]\n";
  const Config base = ParseConfig(text, dir / "z.toml");
  try {
    ParseSensitivitySpec(text, dir / "z.toml", base);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("z.toml:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("sensitivity.parameters[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("is 0"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace tcpfinger::analysis
