#pragma once
// Synthetic experiments for the fit tests and the fit benchmark: a known config is simulated
// with Simulate (tight tolerances) and its signals, optionally with seeded Gaussian noise,
// become the "measured" data of a FitExperiment.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/system.hpp"
#include "test_support.hpp"

namespace tcpfinger::testing {

/// The reference finger with the thermal muscle, heated with `power` W from 0 to `t_off` s.
inline Config PowerConfig(double power, double duration, double t_off) {
  Config c = ReferenceConfig(duration);
  c.actuators[0].input.quantity = Quantity::kPower;
  c.actuators[0].muscle.model = MuscleKind::kThermal;
  c.actuators[0].input.profile.kind = ProfileKind::kStep;
  c.actuators[0].input.profile.value = power;
  c.actuators[0].input.profile.t0 = 0.0;
  c.actuators[0].input.profile.t1 = t_off;
  return c;
}

/// The reference finger under a force table (ramp up, hold, release) over `duration`.
inline Config ForceConfig(double duration) {
  Config c = ReferenceConfig(duration);
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {
      {0.0, 0.0}, {0.3 * duration, 1.0}, {0.6 * duration, 1.0}, {0.7 * duration, 0.2}};
  return c;
}

/// Simulates `truth` at k * dt, k = 0..duration/dt, and returns the named signals (q1..q3,
/// dq1..dq3, F, T, P) in SI units, plus Gaussian noise of standard deviation `sigma` (SI).
inline analysis::FitExperiment SyntheticExperiment(const Config& truth,
                                                   const std::vector<std::string>& signals,
                                                   double dt, double sigma = 0.0, unsigned seed = 1,
                                                   const std::string& name = "synthetic") {
  analysis::FitExperiment e;
  e.name = name;
  e.file = name + ".csv";
  e.config = truth;
  const FingerSystem sys(truth);
  SimulationOptions o = truth.simulation;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  e.times = OutputTimes(truth.simulation.duration, dt);
  const SimulationResult r = Simulate(sys, StartState(sys, truth), o, e.times);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const auto& s : signals) {
    analysis::FitSignal fs;
    fs.name = s;
    fs.column = s;
    fs.unit = s[0] == 'q'   ? "rad"
              : s[0] == 'd' ? "rad/s"
              : s == "F"    ? "N"
              : s == "T"    ? "deg C"
                            : "W";
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      const State& x = r.x[k];
      const Signals sg = sys.Evaluate(r.t[k], x);
      double v = s[0] == 'q'   ? x[s[1] - '1']
                 : s[0] == 'd' ? x[3 + (s[2] - '1')]
                 : s == "F"    ? sg.actuators[0].force
                 : s == "T"    ? sg.actuators[0].temperature
                               : sg.actuators[0].power;
      if (sigma > 0) v += sigma * noise(rng);
      fs.measured.push_back(v);
    }
    e.signals.push_back(std::move(fs));
  }
  return e;
}

inline analysis::FitParameter Param(const std::string& name, double start, double min, double max) {
  analysis::FitParameter p;
  p.name = name;
  p.start = start;
  p.min = min;
  p.max = max;
  p.scale = min > 0 ? analysis::FitScale::kLog : analysis::FitScale::kLinear;
  p.origin = "test";
  return p;
}

}  // namespace tcpfinger::testing
