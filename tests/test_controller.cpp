// The controller in the loop ([controller], docs/control.md), through the CLI and the CSV it
// writes: the discrete PID law recomputed step by step from the columns, the zero-order hold,
// a PI loop's steady state, anti-windup, the temperature supervisor, the sensor (delay, noise,
// quantization) and the bad-input messages.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/analysis/tune.hpp"
#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

// the reference finger and thermal muscle of examples/power_1.0W.toml (q1 rests at -0.277 rad;
// 1 W holds it near -0.07 rad)
const char* kPlant = R"([finger]
model = "full"
lengths   = [0.045, 0.025, 0.020]
com       = [0.0225, 0.0125, 0.010]
masses    = [0.006, 0.003, 0.002]
inertias  = [1.0e-6, 1.6e-7, 6.7e-8]
stiffness = [0.01, 0.006, 0.004]
damping   = [5e-4, 3e-4, 2e-4]
gravity   = [0.0, -9.81]
[tendon]
offset = 0.0045
[initial]
equilibrium = true
[muscle]
model = "thermal"
heat_capacity = 0.055
heat_loss = 0.016
ambient_temperature = 25.0
stiffness = 150.0
damping = 0.5
thermal_coefficient = 0.02
pretension = 0.5
)";

// a P controller holding q1 at -0.2 rad (the bad-table tests change one key of it)
const char* kHoldAngle = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 5.0
sample_time = 0.01
output_max = 1.5
[controller.reference]
type = "constant"
value = -0.2
)";

std::string Config(const std::string& controller, double duration, double output_dt) {
  return fmt::format("{}\n{}\n[simulation]\nduration = {}\noutput_dt = {}\n", kPlant, controller,
                     duration, output_dt);
}

CsvTable Simulated(const std::filesystem::path& dir, const std::string& name,
                   const std::string& toml, std::string* err = nullptr) {
  WriteFile(dir / (name + ".toml"), toml);
  const auto r = RunCli(fmt::format("simulate {0}.toml -o {0}.csv", name), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (err) *err = r.err;
  return CsvTable::Read(dir / (name + ".csv"));
}

// the law of docs/control.md, written out again from its statement
struct Law {
  double kp, ki, kd, ts, tf, lo, hi;
  bool clamp = true;
  double i = 0, d = 0, e_prev = 0;
  bool first = true;
  int holds = 0, saturated = 0;
  double Step(double r, double y, double ff = 0.0) {
    const double e = r - y;
    if (first) e_prev = e;
    const double d_new = (tf * d + kd * (e - e_prev)) / (tf + ts);
    const double v = kp * e + i + ki * ts * e + d_new + ff;
    const bool hold = clamp && ((v > hi && e > 0) || (v < lo && e < 0));
    holds += hold;
    if (!hold) i += ki * ts * e;
    d = d_new;
    e_prev = e;
    first = false;
    const double raw = kp * e + i + d + ff;
    saturated += raw > hi || raw < lo;
    return std::min(std::max(raw, lo), hi);
  }
};

TEST(Controller, DiscreteLawReproducedFromTheCsvColumns) {
  const auto dir = TempDir("ctrl_law");
  // a saturating step (the output sits at output_max for seconds: windup), a filtered
  // derivative, then a drop of the reference below what no heating gives (output_min)
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 8.0
ki = 4.0
kd = 0.3
derivative_filter = 0.05
sample_time = 0.01
output_min = 0.0
output_max = 0.9
[controller.reference]
type = "table"
points = [[0.0, -0.25], [1.0, -0.25], [1.2, -0.05], [6.0, -0.05], [6.5, -0.3]]
)";
  const CsvTable c = Simulated(dir, "law", Config(ctrl, 9.0, 0.01));
  const auto t = c.Numbers("t"), ref = c.Numbers("ref"), y = c.Numbers("y"), u = c.Numbers("u"),
             e = c.Numbers("e"), q1 = c.Numbers("q1"), P = c.Numbers("P");
  ASSERT_EQ(t.size(), 901u);
  Law law{8.0, 4.0, 0.3, 0.01, 0.05, 0.0, 0.9};
  double worst = 0;
  // every row but the last is a sample (the run ends at t = 9 s, where no sample is taken)
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    EXPECT_EQ(y[k], q1[k]) << k;  // no sensor effects: y is q1 at the sample
    EXPECT_EQ(e[k], ref[k] - y[k]) << k;
    const double want = law.Step(ref[k], y[k]);
    worst = std::max(worst, std::abs(u[k] - want));
    EXPECT_EQ(P[k], u[k]) << k;  // the muscle gets the held output
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(law.holds, 50);       // the anti-windup acted
  EXPECT_GT(law.saturated, 100);  // at both bounds over the run
  EXPECT_EQ(*std::max_element(u.begin(), u.end()), 0.9);
  EXPECT_EQ(*std::min_element(u.begin(), u.end()), 0.0);
  EXPECT_EQ(u.back(), u[u.size() - 2]);  // the last row holds the last sample
}

// feedforward: ff(t_k) = feedforward_gain r(t_k) + the [controller.feedforward] profile at t_k,
// inside the law (before the clamp, in the anti-windup test)
TEST(Controller, FeedforwardEntersTheLawBeforeTheClamp) {
  const auto dir = TempDir("ctrl_ff");
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 6.0
ki = 3.0
kd = 0.1
derivative_filter = 0.02
feedforward_gain = 2.5
sample_time = 0.01
output_max = 1.2
[controller.reference]
type = "table"
points = [[0.0, -0.25], [1.0, -0.25], [1.5, -0.1], [5.0, -0.1], [5.5, -0.2]]
[controller.feedforward]
type = "step"
before = 0.4
value = 0.9
t0 = 2.0
t1 = 4.0
)";
  const CsvTable c = Simulated(dir, "ff", Config(ctrl, 8.0, 0.01));
  const auto t = c.Numbers("t"), ref = c.Numbers("ref"), y = c.Numbers("y"), u = c.Numbers("u");
  Law law{6.0, 3.0, 0.1, 0.01, 0.02, 0.0, 1.2};
  double worst = 0;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const double profile = t[k] >= 2.0 && t[k] < 4.0 ? 0.9 : 0.4;
    worst = std::max(worst, std::abs(u[k] - law.Step(ref[k], y[k], 2.5 * ref[k] + profile)));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(law.saturated, 10);
  // feedforward alone (no feedback): u = clamp(ff) exactly
  const std::string open = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
feedforward_gain = -4.0
sample_time = 0.01
output_max = 1.0
[controller.reference]
type = "table"
points = [[0.0, -0.05], [2.0, -0.3]]
[controller.feedforward]
type = "constant"
value = 0.1
)";
  const CsvTable o = Simulated(dir, "ff_open", Config(open, 2.0, 0.01));
  const auto ro = o.Numbers("ref"), uo = o.Numbers("u");
  for (std::size_t k = 0; k + 1 < uo.size(); ++k)
    EXPECT_EQ(uo[k], std::clamp(-4.0 * ro[k] + 0.1, 0.0, 1.0)) << k;
  EXPECT_DOUBLE_EQ(uo.front(), 0.3);
  EXPECT_EQ(uo[uo.size() - 2], 1.0);  // clamped at the end
  // the run record keeps both, and reruns to the same CSV
  auto r = RunCli("simulate ff.config.toml -o ff2.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "ff.csv"), ReadFile(dir / "ff2.csv"));
  // the feedforward's CSV is an input: an output of the same name is refused
  WriteFile(dir / "ffp.csv", "t,u\n0,0.1\n8,0.1\n");
  std::string with_csv = ctrl;
  with_csv.replace(with_csv.find("[controller.feedforward]"), std::string::npos,
                   "[controller.feedforward]\ntype = \"csv\"\nfile = \"ffp.csv\"\n"
                   "value_column = \"u\"\n");
  WriteFile(dir / "ffcsv.toml", Config(with_csv, 1.0, 0.01));
  r = RunCli("simulate ffcsv.toml -o ffp.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("feedforward CSV"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(dir / "ffp.csv"), "t,u\n0,0.1\n8,0.1\n");
  // a feedforward table with a quantity (it has the controller's) is refused, naming the key
  WriteFile(dir / "bad.toml", Config(std::string(ctrl) + "quantity = \"power\"\n", 1.0, 0.01));
  r = RunCli("simulate bad.toml -o bad.csv", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("controller.feedforward.quantity"), std::string::npos) << r.err;
}

TEST(Controller, OutputChangesOnlyAtSampleTimes) {
  const auto dir = TempDir("ctrl_hold");
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q_sum"
kp = 4.0
ki = 2.0
sample_time = 0.025
output_max = 1.5
[controller.reference]
type = "sine"
offset = 0.26
amplitude = 0.04
frequency = 0.5
)";
  const CsvTable c = Simulated(dir, "hold", Config(ctrl, 3.0, 0.005));
  const auto t = c.Numbers("t"), u = c.Numbers("u"), P = c.Numbers("P");
  int changes = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    EXPECT_EQ(P[i], u[i]);
    if (u[i] != u[i - 1]) {
      ++changes;
      // a sample time: i * 0.005 a multiple of 0.025
      EXPECT_EQ(i % 5, 0u) << "u changed at t = " << t[i];
    }
  }
  EXPECT_GT(changes, 60);  // of 120 samples (some saturate at 0)
}

TEST(Controller, PiLoopReachesAReachableStepWithoutSteadyStateError) {
  const auto dir = TempDir("ctrl_pi");
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 10.0
ki = 6.0
sample_time = 0.01
output_max = 1.5
[controller.reference]
type = "constant"
value = -0.15
)";
  const CsvTable c = Simulated(dir, "pi", Config(ctrl, 60.0, 0.01));
  const auto q1 = c.Numbers("q1"), u = c.Numbers("u");
  EXPECT_LT(std::abs(q1.back() - -0.15), 1e-4);
  EXPECT_LT(u.back(), 1.5);  // reached without saturating
  EXPECT_GT(u.back(), 0.0);
}

// an unreachable reference saturates the output; when it drops to a reachable one, the clamped
// integrator overshoots less than the one that wound up
TEST(Controller, AntiWindupLimitsTheOvershootAfterSaturation) {
  const auto dir = TempDir("ctrl_windup");
  auto ctrl = [](const char* aw) {
    return fmt::format(R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 5.0
ki = 3.0
sample_time = 0.01
output_max = 0.6
anti_windup = "{}"
[controller.reference]
type = "table"
points = [[0.0, 0.0], [15.0, 0.0], [15.01, -0.2]]
)",
                       aw);
  };
  const CsvTable a = Simulated(dir, "clamp", Config(ctrl("clamp"), 40.0, 0.01));
  const CsvTable b = Simulated(dir, "none", Config(ctrl("none"), 40.0, 0.01));
  auto overshoot = [](const CsvTable& c) {  // the largest q1 above -0.2 after t = 15 s
    const auto t = c.Numbers("t"), q1 = c.Numbers("q1"), u = c.Numbers("u");
    double m = -1e9;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] > 16.0) m = std::max(m, q1[i] + 0.2);
    return m;
  };
  const auto ua = a.Numbers("u");
  EXPECT_EQ(ua[1400], 0.6);  // saturated while the reference is out of reach
  const double oa = overshoot(a), ob = overshoot(b);
  EXPECT_LT(oa, ob);
  EXPECT_GT(ob - oa, 0.01) << "clamp " << oa << " vs none " << ob;
}

TEST(Controller, SupervisorKeepsTheMuscleBelowItsTemperatureLimit) {
  const auto dir = TempDir("ctrl_supervisor");
  auto ctrl = [](const char* extra) {
    return fmt::format(R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 20.0
ki = 5.0
sample_time = 0.01
output_max = 3.0
{}
[controller.reference]
type = "constant"
value = 0.2
)",
                       extra);
  };
  const CsvTable free = Simulated(dir, "free", Config(ctrl(""), 20.0, 0.01));
  const auto tf = free.Numbers("T");
  ASSERT_GT(*std::max_element(tf.begin(), tf.end()), 80.0);  // it would overheat
  std::string err;
  const CsvTable held = Simulated(
      dir, "held", Config(ctrl("max_temperature = 60.0\nhysteresis = 2.0"), 20.0, 0.01), &err);
  const auto th = held.Numbers("T");
  EXPECT_LT(*std::max_element(th.begin(), th.end()), 61.0);
  EXPECT_GT(*std::max_element(th.begin(), th.end()), 57.0);  // it heats up to the limit
  EXPECT_NE(err.find("temperature supervisor switched the output off"), std::string::npos) << err;
  // the run record says so too, with the same count and first time
  const std::string record = ReadFile(dir / "held.config.toml");
  const auto w = err.find("controller: the temperature supervisor");
  ASSERT_NE(w, std::string::npos);
  const std::string line = err.substr(w, err.find('\n', w) - w);
  EXPECT_NE(record.find("# the run's warnings:\n#   " + line), std::string::npos) << record;
  EXPECT_EQ(ReadFile(dir / "free.config.toml").find("warnings"), std::string::npos);
}

TEST(Controller, SensorDelayNoiseAndQuantization) {
  const auto dir = TempDir("ctrl_sensor");
  auto ctrl = [](const char* extra) {
    return fmt::format(R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 5.0
ki = 1.0
sample_time = 0.01
output_max = 1.5
{}
[controller.reference]
type = "constant"
value = -0.2
)",
                       extra);
  };
  // delay: two samples
  const CsvTable d = Simulated(dir, "delay", Config(ctrl("delay = 0.02"), 2.0, 0.01));
  const auto q1 = d.Numbers("q1"), y = d.Numbers("y");
  EXPECT_EQ(y[0], q1[0]);
  EXPECT_EQ(y[1], q1[0]);  // before t = delay: y(0)
  for (std::size_t k = 2; k + 1 < y.size(); ++k) EXPECT_NEAR(y[k], q1[k - 2], 1e-15) << k;
  // noise: seeded, the same twice, another with another seed, of the standard deviation given
  const CsvTable n1 = Simulated(dir, "n1", Config(ctrl("noise = 0.001\nseed = 7"), 20.0, 0.01));
  const CsvTable n2 = Simulated(dir, "n2", Config(ctrl("noise = 0.001\nseed = 7"), 20.0, 0.01));
  const CsvTable n3 = Simulated(dir, "n3", Config(ctrl("noise = 0.001\nseed = 8"), 20.0, 0.01));
  EXPECT_EQ(ReadFile(dir / "n1.csv"), ReadFile(dir / "n2.csv"));
  EXPECT_NE(n1.Numbers("y"), n3.Numbers("y"));
  const auto qn = n1.Numbers("q1"), yn = n1.Numbers("y");
  double m = 0, ss = 0;
  const std::size_t n = yn.size() - 1;
  for (std::size_t k = 0; k < n; ++k) m += (yn[k] - qn[k]) / n;
  for (std::size_t k = 0; k < n; ++k) ss += (yn[k] - qn[k] - m) * (yn[k] - qn[k] - m);
  EXPECT_NEAR(std::sqrt(ss / (n - 1)), 0.001, 0.0001);  // 2000 samples: ~2 % standard error
  EXPECT_LT(std::abs(m), 0.0001);
  // quantization: y a multiple of the step, the nearest to q1
  const CsvTable qz = Simulated(dir, "quant", Config(ctrl("quantization = 0.01"), 2.0, 0.01));
  const auto qq = qz.Numbers("q1"), yq = qz.Numbers("y");
  for (std::size_t k = 0; k + 1 < yq.size(); ++k) {
    EXPECT_EQ(yq[k], 0.01 * std::round(qq[k] / 0.01)) << k;
  }
}

TEST(Controller, BadControllerTablesNameTheKey) {
  const auto dir = TempDir("ctrl_bad");
  const std::string good = kHoldAngle;
  struct Case {
    std::string from, to, want;
  };
  const std::vector<Case> cases = {
      {"measure = \"q1\"\n", "", "controller.measure: missing required key"},
      {"sample_time = 0.01", "sample_time = 0", "controller.sample_time: expected a positive"},
      {"output_max = 1.5", "output_max = 1.5\noutput_min = 2.0",
       "controller.output_min: expected less than output_max"},
      {"output_max = 1.5", "", "controller.output_max: missing required key"},
      {"value = -0.2", "value = 30.0",
       "controller.reference: reaches 30 rad, more than a full turn"},
      {"[controller.reference]\ntype = \"constant\"\nvalue = -0.2\n", "",
       "controller.reference: missing required key"},
      {"quantity = \"power\"", "quantity = \"force\"\nmax_temperature = 80.0",
       "controller.max_temperature: expected a thermal muscle driven by power"},
      {"quantity = \"power\"", "quantity = \"temperature\"", "controller.quantity"},
      {"type = \"pid\"", "type = \"pi\"", "controller.type"},
  };
  int i = 0;
  for (Case c : cases) {
    ++i;
    std::string text = good;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    WriteFile(dir / fmt::format("bad{}.toml", i), Config(text, 1.0, 0.01));
    const auto r = RunCli(fmt::format("simulate bad{0}.toml -o bad{0}.csv", i), dir);
    EXPECT_EQ(r.exit_code, 2) << c.want << "\n" << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(fmt::format("bad{}.toml", i)), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / fmt::format("bad{}.csv", i)));
  }
  // [input] and [controller] at once
  WriteFile(dir / "both.toml",
            Config(good + "[input]\nquantity = \"power\"\ntype = \"constant\"\nvalue = 1.0\n", 1.0,
                   0.01));
  auto r = RunCli("simulate both.toml -o both.csv", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("input: does not apply with a [controller]"), std::string::npos) << r.err;
  // a force output measuring the force
  std::string f = good;
  f.replace(f.find("quantity = \"power\""), 18, "quantity = \"force\"");
  f.replace(f.find("measure = \"q1\""), 14, "measure = \"F\"");
  f.replace(f.find("value = -0.2"), 12, "value = 0.5");
  WriteFile(dir / "force.toml", std::string(Config(f, 1.0, 0.01)));
  r = RunCli("simulate force.toml -o force.csv", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("controller.measure: expected a signal other than F"), std::string::npos)
      << r.err;
}

using analysis::ComputeControlMetrics;
using analysis::ControlMetrics;

// a synthetic controlled result: a reference step from 0 to 1 at t = 0 and a response y(t)
CsvTable Synthetic(double (*y)(double), double duration, double dt) {
  std::string csv = "t,ref,y,u,e\n";
  const long n = std::lround(duration / dt);
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt, v = y(t);
    csv += fmt::format("{},1,{},0.5,{}\n", t, v, 1.0 - v);
  }
  return CsvTable::Parse(csv, "synthetic.csv");
}

// y = 1 - exp(-t/tau), tau = 1: rise tau ln 9, settling tau ln 50, no overshoot; IAE, ISE and
// ITAE in closed form
TEST(ControlMetrics, FirstOrderStepMatchesClosedForms) {
  const double T = 10.0, dt = 1e-4;
  const ControlMetrics m =
      ComputeControlMetrics(Synthetic([](double t) { return 1.0 - std::exp(-t); }, T, dt));
  ASSERT_TRUE(m.has_step);
  EXPECT_EQ(m.step_time, 0.0);
  EXPECT_NEAR(m.rise_time, std::log(9.0), 1e-7);
  EXPECT_NEAR(m.settling_time, std::log(50.0), 1e-7);
  EXPECT_EQ(m.overshoot, 0.0);
  EXPECT_NEAR(m.steady_state_error, std::exp(-T), 1e-15);
  // left rectangles of a decreasing |e|: O(dt) above the integral
  EXPECT_NEAR(m.iae, 1.0 - std::exp(-T), 1e-4);
  EXPECT_NEAR(m.ise, 0.5 * (1.0 - std::exp(-2 * T)), 1e-4);
  EXPECT_NEAR(m.itae, 1.0 - (1.0 + T) * std::exp(-T), 1e-4);
  EXPECT_TRUE(std::isnan(m.peak_power));  // no P column
  EXPECT_TRUE(std::isnan(m.saturated_time));
}

// an underdamped second-order step: overshoot exp(-pi zeta / sqrt(1 - zeta^2))
TEST(ControlMetrics, SecondOrderOvershootMatchesTheClosedForm) {
  const ControlMetrics m = ComputeControlMetrics(Synthetic(
      [](double t) {
        const double z = 0.3, w = 2.0, wd = w * std::sqrt(1 - z * z);
        return 1.0 - std::exp(-z * w * t) *
                         (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t));
      },
      30.0, 1e-4));
  const double z = 0.3;
  EXPECT_NEAR(m.overshoot, 100.0 * std::exp(-std::numbers::pi * z / std::sqrt(1 - z * z)), 1e-5);
  EXPECT_GT(m.settling_time, 4.0 / (z * 2.0) * 0.8);  // ~4 / (zeta w) for 2 %
  EXPECT_LT(m.settling_time, 4.0 / (z * 2.0) * 1.3);
}

TEST(ControlMetrics, CommandAgreesWithTheLibraryAndCountsSaturation) {
  const auto dir = tcpfinger::testing::TempDir("ctrl_metrics");
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 8.0
ki = 4.0
sample_time = 0.01
output_max = 0.9
[controller.reference]
type = "table"
points = [[0.0, -0.25], [1.0, -0.25], [1.2, -0.1]]
)";
  tcpfinger::testing::WriteFile(dir / "m.toml", Config(ctrl, 12.0, 0.01));
  auto r = tcpfinger::testing::RunCli("simulate m.toml -o m.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = tcpfinger::testing::RunCli("metrics m.csv --json m.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable c = CsvTable::Read(dir / "m.csv");
  const ControlMetrics lib = ComputeControlMetrics(c, {{0.0, 0.9}});
  const std::string json = tcpfinger::testing::ReadFile(dir / "m.json");
  EXPECT_NE(json.find(fmt::format("\"iae\": {}", FormatNumber(lib.iae))), std::string::npos)
      << json;
  EXPECT_NE(json.find(fmt::format("\"rise_time_s\": {}", FormatNumber(lib.rise_time))),
            std::string::npos);
  // the time saturated: the rows (the samples) with u at a bound, 10 ms each
  const auto u = c.Numbers("u");
  long at_bound = 0;
  for (std::size_t i = 0; i + 1 < u.size(); ++i) at_bound += u[i] == 0.0 || u[i] == 0.9;
  ASSERT_GT(at_bound, 10);
  EXPECT_NEAR(lib.saturated_time, 0.01 * static_cast<double>(at_bound), 1e-9);
  EXPECT_NE(json.find(fmt::format("\"saturated_time_s\": {}", FormatNumber(lib.saturated_time))),
            std::string::npos)
      << json;
  EXPECT_EQ(lib.step_time, 1.0);
  EXPECT_EQ(lib.step_to, -0.1);
  // a result without a controller: one line, exit 2, no JSON
  tcpfinger::testing::WriteFile(dir / "open.csv", "t,q1\n0,0\n1,0.1\n");
  r = tcpfinger::testing::RunCli("metrics open.csv --json open.json", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("open.csv: no column ref"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "open.json"));
}

}  // namespace
}  // namespace tcpfinger

namespace tcpfinger {
namespace {

// the two-point method on an exact first-order-plus-dead-time response
TEST(Tune, TwoPointMethodRecoversAFirstOrderPlusDeadTimeModel) {
  const double K = -0.4, tau = 2.5, theta = 0.3, t_step = 1.0, du = 0.8, y0 = 0.1;
  std::vector<double> t, y;
  for (int i = 0; i <= 40000; ++i) {
    const double ti = i * 1e-3, s = ti - t_step - theta;
    t.push_back(ti);
    y.push_back(y0 + (s > 0 ? K * du * (1.0 - std::exp(-s / tau)) : 0.0));
  }
  const analysis::StepModel m = analysis::FitStepModel(t, y, t_step, du);
  EXPECT_NEAR(m.gain, K, 1e-6);  // y has settled to 1 - exp(-15.6)
  EXPECT_NEAR(m.time_constant, tau, 1e-5);
  EXPECT_NEAR(m.dead_time, theta, 1e-5);
  EXPECT_NEAR(m.t63, theta + tau, 1e-5);
}

// tune on the bundled example: gains by the SIMC formulas from the model it reports, a config
// that simulate runs, and a better loop than the example's own gains
TEST(Tune, SimcGainsFollowTheReportedModelAndImproveTheExample) {
  const auto dir = TempDir("ctrl_tune");
  const std::string example = std::string(TCPFINGER_SOURCE_DIR) + "/examples/control_step.toml";
  auto r = RunCli("tune '" + example + "' -o tuned.toml --report tune.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = ReadFile(dir / "tune.json");
  auto number = [&](const std::string& key, std::size_t from = 0) {
    const auto at = json.find("\"" + key + "\": ", from);
    EXPECT_NE(at, std::string::npos) << key;
    return std::stod(json.substr(at + key.size() + 4));
  };
  const double K = number("gain"), tau = number("time_constant_s"), theta = number("dead_time_s"),
               tau_c = number("tau_c_s"), kp = number("kp"), ki = number("ki");
  EXPECT_GT(K, 0.0);
  EXPECT_GT(tau, 1.0);  // the muscle's thermal lag (C_th / lambda = 3.4 s)
  EXPECT_EQ(tau_c, std::max(theta, tau / 4));
  EXPECT_NEAR(kp, tau / (K * (tau_c + theta)), 1e-12 * kp);
  EXPECT_NEAR(ki, kp / std::min(tau, 4 * (tau_c + theta)), 1e-12 * ki);
  const double iae_before = number("iae", json.find("\"before\"")),
               iae_after = number("iae", json.find("\"after\""));
  EXPECT_LT(iae_after, iae_before);
  // the tuned config runs, with the tuned gains
  r = RunCli("simulate tuned.toml -o tuned.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string toml = ReadFile(dir / "tuned.toml");
  EXPECT_NE(toml.find(fmt::format("kp = {}", FormatNumber(kp))), std::string::npos) << toml;
  // a config without a controller: exit 2, nothing written
  r = RunCli(
      "tune '" + std::string(TCPFINGER_SOURCE_DIR) + "/examples/power_1.0W.toml' -o none.toml",
      dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no [controller] table"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "none.toml"));
}

// Ziegler-Nichols' reaction-curve PID from the same step test: the formulas on the reported model
TEST(Tune, ZieglerNicholsGainsFollowTheReportedModel) {
  const auto dir = TempDir("ctrl_tune_zn");
  const std::string example = std::string(TCPFINGER_SOURCE_DIR) + "/examples/control_step.toml";
  auto r = RunCli("tune '" + example + "' --method zn -o zn.toml --report zn.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = ReadFile(dir / "zn.json");
  auto number = [&](const std::string& key) {
    const auto at = json.find("\"" + key + "\": ");
    EXPECT_NE(at, std::string::npos) << key;
    return std::stod(json.substr(at + key.size() + 4));
  };
  const double K = number("gain"), tau = number("time_constant_s"), theta = number("dead_time_s");
  const double kp = number("kp"), ki = number("ki"), kd = number("kd"),
               tf = number("derivative_filter_s");
  ASSERT_GT(theta, 0.0);
  EXPECT_NEAR(kp, 1.2 * tau / (K * theta), 1e-12 * kp);
  EXPECT_NEAR(ki, kp / (2 * theta), 1e-12 * ki);
  EXPECT_NEAR(kd, kp * theta / 2, 1e-12 * kd);
  EXPECT_NEAR(tf, theta / 20, 1e-15);
  r = RunCli("simulate zn.toml -o zn.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // --tau-c is SIMC's
  r = RunCli("tune '" + example + "' --method zn --tau-c 0.1 -o x.toml", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--tau-c"), std::string::npos) << r.err;
  // --threads is the optimiser's (tune.threads); --json is --report's other spelling
  r = RunCli("tune '" + example + "' --method zn --threads 2 -o x.toml", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("tune: --threads applies to --method optimize"), std::string::npos) << r.err;
  r = RunCli("tune '" + example + "' --method zn -o zn.toml --json zn2.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "zn2.json"), json);
}

// a small step the loop can follow without saturating: the faster the loop the more it overshoots
std::string TuneConfig(const std::string& tune_extra) {
  const std::string ctrl = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 5.0
ki = 1.5
sample_time = 0.01
output_max = 1.5
[controller.reference]
type = "step"
before = -0.25
value = -0.22
t0 = 2.0
)";
  return Config(ctrl, 8.0, 0.01) + R"(
[tune]
cost = "iae"
parameters = [
  { name = "kp", min = 0.5, max = 300.0 },
  { name = "ki", min = 0.0, max = 300.0 },
]
)" + tune_extra;
}

double JsonNumberAt(const std::string& json, const std::string& key, std::size_t from = 0) {
  const auto at = json.find("\"" + key + "\": ", from);
  EXPECT_NE(at, std::string::npos) << key;
  return at == std::string::npos ? std::nan("") : std::stod(json.substr(at + key.size() + 4));
}

// the optimiser: a lower cost than the start, inside the bounds, the overshoot limit met where
// the unconstrained optimum breaks it, the same result twice, and a tuned config that simulate
// runs to the metrics the report gives
TEST(Tune, OptimiserImprovesTheCostWithinBoundsAndMeetsTheOvershootLimit) {
  const auto dir = TempDir("ctrl_tune_opt");
  WriteFile(dir / "free.toml", TuneConfig(""));
  WriteFile(dir / "limited.toml", TuneConfig("overshoot_limit = 0.3\n"));
  auto r = RunCli("tune free.toml -o free_tuned.toml --report free.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("tune limited.toml -o tuned.toml --report tune.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string free = ReadFile(dir / "free.json"), json = ReadFile(dir / "tune.json");
  // the unconstrained optimum overshoots more than 0.3 %: the limit binds
  EXPECT_GT(JsonNumberAt(free, "overshoot_percent", free.find("\"tuned\": {")), 0.3);
  const double c0 = JsonNumberAt(json, "cost_start"), c1 = JsonNumberAt(json, "cost_tuned");
  EXPECT_EQ(c0, 1.0);  // normalised by the start (no overshoot there: no penalty)
  EXPECT_LT(c1, 0.5);  // the tuned loop's IAE is less than half the start's
  EXPECT_NE(json.find("\"limits_met\": true"), std::string::npos) << json;
  const auto tuned_at = json.find("\"tuned\": {");
  EXPECT_LE(JsonNumberAt(json, "overshoot_percent", tuned_at), 0.3);
  // inside the bounds
  const double kp = JsonNumberAt(json, "tuned", json.find("\"name\": \"kp\"")),
               ki = JsonNumberAt(json, "tuned", json.find("\"name\": \"ki\""));
  EXPECT_GE(kp, 0.5);
  EXPECT_LE(kp, 300.0);
  EXPECT_GE(ki, 0.0);
  EXPECT_LE(ki, 300.0);
  // deterministic: the same gains and config again
  r = RunCli("tune limited.toml -o again.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string tuned = ReadFile(dir / "tuned.toml"), again = ReadFile(dir / "again.toml");
  auto body = [](const std::string& t) { return t.substr(t.find("\n[finger]")); };
  EXPECT_EQ(body(tuned), body(again));
  EXPECT_NE(tuned.find(fmt::format("kp = {}", FormatNumber(kp))), std::string::npos) << tuned;
  // the tuned config runs to the report's metrics
  r = RunCli("simulate tuned.toml -o tuned.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("metrics tuned.csv --json m.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string m = ReadFile(dir / "m.json");
  const double iae = JsonNumberAt(json, "iae", tuned_at);
  EXPECT_NEAR(JsonNumberAt(m, "iae"), iae, 1e-9 * iae);
  EXPECT_NEAR(JsonNumberAt(m, "overshoot_percent"),
              JsonNumberAt(json, "overshoot_percent", tuned_at), 1e-6);
}

// the bundled example (two references, overshoot and temperature limits): a lower cost than the
// start, gains inside the bounds, both limits met
TEST(Tune, BundledExampleImprovesWithinBoundsAndLimits) {
  const auto dir = TempDir("ctrl_tune_example");
  const std::string example = std::string(TCPFINGER_SOURCE_DIR) + "/examples/control_tune.toml";
  const auto r = RunCli("tune '" + example + "' -o tuned.toml --report tune.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = ReadFile(dir / "tune.json");
  EXPECT_LT(JsonNumberAt(json, "cost_tuned"), 0.6 * JsonNumberAt(json, "cost_start"));
  EXPECT_NE(json.find("\"limits_met\": true"), std::string::npos) << json;
  const double kp = JsonNumberAt(json, "tuned", json.find("\"name\": \"kp\"")),
               ki = JsonNumberAt(json, "tuned", json.find("\"name\": \"ki\""));
  EXPECT_GE(kp, 0.5);
  EXPECT_LE(kp, 60.0);
  EXPECT_GE(ki, 0.0);
  EXPECT_LE(ki, 30.0);
  for (const char* ref : {"\"name\": \"small step\"", "\"name\": \"large step\""}) {
    const auto tuned = json.find("\"tuned\": {", json.find(ref));
    EXPECT_LE(JsonNumberAt(json, "overshoot_percent", tuned), 5.0) << ref;
    EXPECT_LE(JsonNumberAt(json, "peak_temperature_degC", tuned), 110.0) << ref;
  }
}

// several references at once, with sensor noise: the same result on one thread and on two
TEST(Tune, SeveralNoisyReferencesGiveTheSameResultOnAnyThreadCount) {
  const auto dir = TempDir("ctrl_tune_threads");
  auto config = [](int threads) {
    std::string c = TuneConfig(fmt::format(R"(max_evaluations = 30
threads = {}
[[tune.reference]]
name = "up"
type = "step"
before = -0.25
value = -0.22
t0 = 2.0
[[tune.reference]]
name = "down"
type = "table"
points = [[0.0, -0.2], [2.0, -0.2], [2.5, -0.24]]
duration = 6.0
)",
                                           threads));
    const std::string at = "output_max = 1.5\n";
    return c.replace(c.find(at), at.size(), at + "noise = 0.001\nseed = 11\n");
  };
  WriteFile(dir / "one.toml", config(1));
  WriteFile(dir / "two.toml", config(2));
  auto r = RunCli("tune one.toml -o one_tuned.toml --report one.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("tune two.toml -o two_tuned.toml --report two.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto history = [](const std::string& j) { return j.substr(j.find("\"history\"")); };
  const std::string one = ReadFile(dir / "one.json"), two = ReadFile(dir / "two.json");
  EXPECT_EQ(history(one), history(two));
  EXPECT_EQ(JsonNumberAt(one, "cost_tuned"), JsonNumberAt(two, "cost_tuned"));
  EXPECT_NE(one.find("\"name\": \"down\", \"duration_s\": 6"), std::string::npos) << one;
  EXPECT_EQ(JsonNumberAt(one, "evaluations"), 30);
  // the history holds every evaluation once: the start (cost 1) is not run twice
  const std::string h = history(one);
  EXPECT_EQ(std::count(h.begin(), h.end(), ','), 29) << h;
  EXPECT_EQ(h.find("[1, 1,"), std::string::npos) << h;
}

// a cost term that cannot act is said, not silently dropped: an overshoot limit on a reference
// that never holds a final value
TEST(Tune, AnOvershootLimitOnASineIsReportedAsNotApplying) {
  const auto dir = TempDir("ctrl_tune_notes");
  WriteFile(dir / "sine.toml", TuneConfig(R"(max_evaluations = 5
overshoot_limit = 1.0
[[tune.reference]]
name = "sine"
type = "sine"
offset = -0.22
amplitude = 0.02
frequency = 0.5
)"));
  const auto r = RunCli("tune sine.toml -o tuned.toml --report tune.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: tune.overshoot_limit does not apply to 'sine'"), std::string::npos)
      << r.err;
  EXPECT_NE(ReadFile(dir / "tune.json").find("\"notes\": [\"tune.overshoot_limit does not apply"),
            std::string::npos);
}

TEST(Tune, BadTuneTablesNameTheKey) {
  const auto dir = TempDir("ctrl_tune_bad");
  struct Case {
    std::string tune, key;
  };
  const std::string params = "parameters = [{ name = \"kp\", min = 0.5, max = 50.0 }]\n";
  const std::vector<Case> cases = {
      {"cost = \"rms\"\n" + params, "tune.cost"},
      {"algorithm = \"lbfgs\"\n" + params, "tune.algorithm"},
      {"costs = \"iae\"\n" + params, "tune.costs"},
      {"parameters = []\n", "tune.parameters"},
      {"parameters = [{ name = \"stiffness\", min = 0.5, max = 50.0 }]\n",
       "tune.parameters[0].name"},
      {"parameters = [{ name = \"kp\", min = 5.0, max = 1.0 }]\n", "tune.parameters[0].max"},
      {"parameters = [{ name = \"kp\", min = 6.0, max = 10.0 }]\n", "tune.parameters[0].min"},
      {"parameters = [{ name = \"kp\", min = 0.5, max = 10.0, step = 1 }]\n",
       "tune.parameters[0].step"},
      {"parameters = [{ name = \"kp\", min = 0.5, max = 9 }, { name = \"kp\", min = 1, max = 2 "
       "}]\n",
       "tune.parameters[1].name"},
      {"overshoot_limit = -1\n" + params, "tune.overshoot_limit"},
      {"max_evaluations = 1\n" + params, "tune.max_evaluations"},
      {params + "[[tune.reference]]\ntype = \"constant\"\nvalue = 30.0\n", "controller.reference"},
      {params + "[[tune.reference]]\ntype = \"constant\"\nvalue = -0.2\nduration = -1\n",
       "tune.reference[0].duration"},
      {params + "[[tune.reference]]\nquantity = \"power\"\ntype = \"constant\"\nvalue = -0.2\n",
       "tune.reference[0].quantity"},
  };
  const std::string ctrl = kHoldAngle;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    WriteFile(dir / "bad.toml", Config(ctrl, 2.0, 0.01) + "\n[tune]\n" + cases[i].tune);
    const auto r = RunCli("tune bad.toml -o out.toml", dir);
    EXPECT_EQ(r.exit_code, 2) << i << ": " << r.err;
    EXPECT_NE(r.err.find(cases[i].key), std::string::npos) << i << ": " << r.err;
    EXPECT_NE(r.err.find("bad.toml"), std::string::npos) << i << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.toml")) << i;
  }
  // simulate ignores the [tune] table; without one, the optimiser is refused by name
  WriteFile(dir / "plain.toml", Config(ctrl, 1.0, 0.01));
  auto r = RunCli("tune plain.toml --method optimize -o out.toml", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing [tune] table"), std::string::npos) << r.err;
  WriteFile(dir / "ok.toml", Config(ctrl, 1.0, 0.01) + "\n[tune]\n" + params);
  r = RunCli("simulate ok.toml -o ok.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace tcpfinger
