// Simulating 10 s of the reference finger with each solver (output kept in memory, every 1 ms).
// The input is the bundled example's force table (ramp, hold, release) stretched to 10 s; with
// Arg(1) the thermal muscle under a 1 W heating/cooling cycle (power input, 5 s on, 5 s off).
// Baseline in the same run: BM_DerivativeCalls10k, ten thousand right-hand-side evaluations,
// so each figure can be read as "equivalent RHS evaluations". Every case also reports its
// accuracy, max_dq_err: the largest joint-angle error over the 10,000 samples against a
// reference (rk45 at rtol 1e-12, atol 1e-14, on which rosenbrock at 1e-12 agrees to 1e-14 rad).
// The goal: max_dq_err <= 2e-8 rad (what CVODE gives at rtol 1e-8) in under 0.5 ms.
// BM_Simulate10s_limits: the force
// run with joint limits that it reaches (Arg(2): hard stops, Arg(3): compliant stops) or a plane
// its fingertip presses on (Arg(4): contact, default Hunt-Crossley law) against Arg(0), the same
// run without them.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <limits>
#include <vector>

#include "finger_cases.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/names.hpp"
#include "test_support.hpp"

namespace {

using namespace tcpfinger;

Config TenSeconds(Solver solver, bool muscle, double rtol) {
  Config c = testing::ReferenceConfig(10.0);
  c.simulation.solver = solver;
  c.simulation.rtol = rtol;
  c.simulation.atol = rtol * 1e-2;
  c.simulation.step = 1e-4;
  c.simulation.output_dt = 1e-3;
  if (muscle) {
    c.actuators[0].input.quantity = Quantity::kPower;
    c.actuators[0].muscle.model = MuscleKind::kThermal;
    c.actuators[0].input.profile.kind = ProfileKind::kStep;
    c.actuators[0].input.profile.value = 1.0;
    c.actuators[0].input.profile.t0 = 0.0;
    c.actuators[0].input.profile.t1 = 5.0;
  } else {
    c.actuators[0].input.profile.kind = ProfileKind::kTable;
    c.actuators[0].input.profile.points = {{0.0, 0.0}, {2.0, 1.0}, {6.0, 1.0}, {7.0, 0.0}};
  }
  return c;
}

// the reference run of each case (computed once)
const SimulationResult& Reference(bool muscle) {
  static const SimulationResult ref[2] = {[] {
                                            const Config c =
                                                TenSeconds(Solver::kRk45, false, 1e-12);
                                            return Simulate(FingerSystem(c), c);
                                          }(),
                                          [] {
                                            const Config c = TenSeconds(Solver::kRk45, true, 1e-12);
                                            return Simulate(FingerSystem(c), c);
                                          }()};
  return ref[muscle ? 1 : 0];
}

double MaxAngleError(const SimulationResult& r, bool muscle) {
  const SimulationResult& ref = Reference(muscle);
  double e = 0.0;
  for (std::size_t k = 0; k < ref.x.size() && k < r.x.size(); ++k)
    e = std::max(e, (r.x[k].head<3>() - ref.x[k].head<3>()).cwiseAbs().maxCoeff());
  return e;
}

void Run(benchmark::State& state, Solver solver, double rtol) {
  const bool muscle = state.range(0) % 10 == 1;
  Config config = TenSeconds(solver, muscle, rtol);
  if (state.range(0) == 2 || state.range(0) == 3) {  // reached in the 1 N hold, left after
    config.finger.joint_limits = {{-0.5, 0.3}, {-0.2, 0.5}, {-0.2, 0.6}};
    config.finger.stop = state.range(0) == 2 ? StopKind::kHard : StopKind::kCompliant;
  }
  if (state.range(0) == 4) {  // a ceiling at y = 30 mm: the tip presses on it in the 1 N hold
    ObjectParams ceiling;
    ceiling.type = ObjectKind::kPlane;
    ceiling.point = {0.0, 0.03};
    ceiling.normal = {0.0, -1.0};
    config.objects = {ceiling};
  }
  const FingerSystem sys(config);
  Reference(muscle);
  SolverStats st;
  SimulationResult last;
  if (state.range(0) >= 10) {  // 10, 11: cases 0, 1 into one reused result (SimulateInto)
    for (auto _ : state) {
      SimulateInto(sys, config, last);
      benchmark::DoNotOptimize(last.x.data());
    }
    st = last.stats;
  } else {
    for (auto _ : state) {
      SimulationResult r = Simulate(sys, config);
      benchmark::DoNotOptimize(r.x.data());
      if (st.steps == 0) last = std::move(r);
      st = last.stats;
    }
  }
  state.counters["steps"] = static_cast<double>(st.steps);
  state.counters["rhs_evals"] = static_cast<double>(st.rhs_evals);
  state.counters["jac_evals"] = static_cast<double>(st.jac_evals);
  state.counters["events"] = static_cast<double>(st.events);
  // the error against the reference without limits means something only without them
  if (state.range(0) % 10 < 2) state.counters["max_dq_err"] = MaxAngleError(last, muscle);
  const char* labels[] = {"force input", "thermal muscle, power input", "force input, hard stops",
                          "force input, compliant stops", "force input, contact with a plane"};
  state.SetLabel(std::string(labels[state.range(0) % 10]) +
                 (state.range(0) >= 10 ? ", result buffer reused (SimulateInto)" : ""));
}

void BM_Simulate10s_rk45(benchmark::State& s) { Run(s, Solver::kRk45, 1e-8); }
void BM_Simulate10s_rk45_rtol1e6(benchmark::State& s) { Run(s, Solver::kRk45, 1e-6); }
void BM_Simulate10s_rk4_step1e4(benchmark::State& s) { Run(s, Solver::kRk4, 1e-8); }
void BM_Simulate10s_bdf(benchmark::State& s) { Run(s, Solver::kBdf, 1e-8); }
BENCHMARK(BM_Simulate10s_rk45)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rk45_rtol1e6)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rk4_step1e4)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_bdf)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
void BM_Simulate10s_bdf_rtol1e6(benchmark::State& s) { Run(s, Solver::kBdf, 1e-6); }
BENCHMARK(BM_Simulate10s_bdf_rtol1e6)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// rosenbrock (Rodas5P, exact Jacobian) at the default tolerances and at the loosest rtol of the
// grid 1e-6, 1.5e-6, 2e-6 whose max_dq_err meets the goal's 2e-8 rad (1.5e-6: 1.2e-8 rad;
// 2e-6: 2.2e-8)
void BM_Simulate10s_rosenbrock(benchmark::State& s) { Run(s, Solver::kRosenbrock, 1e-8); }
void BM_Simulate10s_rosenbrock_rtol1e6(benchmark::State& s) { Run(s, Solver::kRosenbrock, 1e-6); }
void BM_Simulate10s_rosenbrock_rtol15e7(benchmark::State& s) {
  Run(s, Solver::kRosenbrock, 1.5e-6);
}
BENCHMARK(BM_Simulate10s_rosenbrock)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rosenbrock_rtol1e6)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rosenbrock_rtol15e7)
    ->Arg(0)
    ->Arg(1)
    ->Arg(10)
    ->Arg(11)
    ->Unit(benchmark::kMicrosecond);

// The default solver's choice: every kind of finger run of the solver tests
// (tests/finger_cases.hpp: force table, slack, paper model with a sine, from equilibrium, the
// thermal muscle under power, voltage, current and prescribed temperature, isometric, the
// transfer functions) at the default tolerances (rtol 1e-8, atol 1e-10), rk45, bdf and
// rosenbrock run alternately 9 times each; the counters are the median CPU times (ms), their
// ratios to rosenbrock's, and each solver's max joint-angle error against rk45 at rtol 1e-12.
// Arg: the case's index.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double MaxAngleDiff(const SimulationResult& a, const SimulationResult& ref) {
  if (a.x.size() != ref.x.size()) return std::numeric_limits<double>::infinity();
  double e = 0.0;
  for (std::size_t k = 0; k < ref.x.size(); ++k)
    e = std::max(e,
                 (a.x[k].segment<3>(idx::kQ) - ref.x[k].segment<3>(idx::kQ)).cwiseAbs().maxCoeff());
  return e;
}

void BM_EveryFingerCase(benchmark::State& state) {
  const testing::FingerCase fc =
      testing::FingerCases().at(static_cast<std::size_t>(state.range(0)));
  const FingerSystem sys(fc.config);
  const Solver solvers[] = {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock};
  Config ref_config = fc.config;
  ref_config.simulation.solver = Solver::kRk45;
  ref_config.simulation.rtol = 1e-12;
  ref_config.simulation.atol = 1e-14;
  const SimulationResult ref = Simulate(sys, ref_config);
  std::vector<double> cpu[3];
  double err[3] = {0, 0, 0};
  long steps[3] = {0, 0, 0}, rejected[3] = {0, 0, 0}, segments = 0;
  for (auto _ : state) {
    for (int s = 0; s < 3; ++s) {
      Config c = fc.config;
      c.simulation.solver = solvers[s];
      for (int rep = 0; rep < 9; ++rep) {
        const double t0 = ThreadCpuSeconds();
        const SimulationResult r = Simulate(sys, c);
        cpu[s].push_back(ThreadCpuSeconds() - t0);
        if (rep == 0) {
          err[s] = MaxAngleDiff(r, ref);
          steps[s] = r.stats.steps;
          rejected[s] = r.stats.rejected;
          segments = r.stats.segments;
        }
      }
    }
  }
  double median[3];
  for (int s = 0; s < 3; ++s) {
    std::sort(cpu[s].begin(), cpu[s].end());
    median[s] = cpu[s][cpu[s].size() / 2];
    state.counters[std::string(SolverName(solvers[s])) + "_ms"] = 1e3 * median[s];
    state.counters[std::string(SolverName(solvers[s])) + "_err"] = err[s];
    state.counters[std::string(SolverName(solvers[s])) + "_steps"] = static_cast<double>(steps[s]);
    state.counters[std::string(SolverName(solvers[s])) + "_rejected"] =
        static_cast<double>(rejected[s]);
  }
  state.counters["segments"] = static_cast<double>(segments);
  state.counters["rk45_over_rosenbrock"] = median[0] / median[2];
  state.counters["bdf_over_rosenbrock"] = median[1] / median[2];
  state.SetLabel(fc.name);
}
BENCHMARK(BM_EveryFingerCase)->DenseRange(0, 12)->Iterations(1)->Unit(benchmark::kMillisecond);

// The bundled examples with restarts (their own solver, rosenbrock, and tolerances): a sampled
// controller's step response (control_step: 2,000 segments of 10 ms), its sine tracking
// (control_sine), a grasp with contact (grasp_cylinder_1W) and an antagonistic pair under
// power tables (antagonist_pair). Counters: accepted steps, rejected attempts, segments.
void BM_BundledExample(benchmark::State& state) {
  const char* names[] = {"control_step", "control_sine", "grasp_cylinder_1W", "antagonist_pair"};
  const char* name = names[state.range(0)];
  const Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/" + name + ".toml");
  const FingerSystem sys(c);
  SimulationResult r;
  for (auto _ : state) {
    SimulateInto(sys, c, r);
    benchmark::DoNotOptimize(r.x.data());
  }
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["rejected"] = static_cast<double>(r.stats.rejected);
  state.counters["segments"] = static_cast<double>(r.stats.segments);
  state.counters["rhs_evals"] = static_cast<double>(r.stats.rhs_evals);
  state.SetLabel(name);
}
BENCHMARK(BM_BundledExample)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_Simulate10s_limits_rk45(benchmark::State& s) { Run(s, Solver::kRk45, 1e-8); }
void BM_Simulate10s_limits_bdf(benchmark::State& s) { Run(s, Solver::kBdf, 1e-8); }
void BM_Simulate10s_limits_rosenbrock(benchmark::State& s) { Run(s, Solver::kRosenbrock, 1e-8); }
BENCHMARK(BM_Simulate10s_limits_rk45)
    ->Arg(0)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_limits_bdf)->Arg(0)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_limits_rosenbrock)
    ->Arg(0)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Unit(benchmark::kMicrosecond);

void BM_DerivativeCalls10k(benchmark::State& state) {
  const Config config = TenSeconds(Solver::kRk45, false, 1e-8);
  const FingerSystem sys(config);
  const Piece piece = sys.SegmentPiece(1.0);
  State x = StartState(sys, config), dx;
  for (auto _ : state) {
    for (int i = 0; i < 10000; ++i) {
      x[0] = 1e-5 * i;
      sys.Derivative(1.0, x, piece, dx);
      benchmark::DoNotOptimize(dx);
    }
  }
}
BENCHMARK(BM_DerivativeCalls10k)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
