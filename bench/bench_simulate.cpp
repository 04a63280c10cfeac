// Simulating 10 s of the reference finger with each solver (output kept in memory, every 1 ms).
// The input is the bundled example's force table (ramp, hold, release) stretched to 10 s; with
// Arg(1) the thermal muscle under a 1 W heating/cooling cycle (power input, 5 s on, 5 s off).
// Baseline in the same run: BM_DerivativeCalls10k, ten thousand right-hand-side evaluations,
// so each figure can be read as "equivalent RHS evaluations". BM_Simulate10s_limits: the force
// run with joint limits that it reaches (Arg(2): hard stops, Arg(3): compliant stops) against
// Arg(0), the same run without them.
#include <benchmark/benchmark.h>

#include "tcpfinger/integration/simulate.hpp"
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
    c.input.quantity = Quantity::kPower;
    c.muscle.model = MuscleKind::kThermal;
    c.input.profile.kind = ProfileKind::kStep;
    c.input.profile.value = 1.0;
    c.input.profile.t0 = 0.0;
    c.input.profile.t1 = 5.0;
  } else {
    c.input.profile.kind = ProfileKind::kTable;
    c.input.profile.points = {{0.0, 0.0}, {2.0, 1.0}, {6.0, 1.0}, {7.0, 0.0}};
  }
  return c;
}

void Run(benchmark::State& state, Solver solver, double rtol) {
  Config config = TenSeconds(solver, state.range(0) == 1, rtol);
  if (state.range(0) >= 2) {  // reached during the 1 N hold, left during the release
    config.finger.joint_limits = {{-0.5, 0.3}, {-0.2, 0.5}, {-0.2, 0.6}};
    config.finger.stop = state.range(0) == 2 ? StopKind::kHard : StopKind::kCompliant;
  }
  const FingerSystem sys(config);
  SolverStats st;
  for (auto _ : state) {
    SimulationResult r = Simulate(sys, config);
    st = r.stats;
    benchmark::DoNotOptimize(r.x.data());
  }
  state.counters["steps"] = static_cast<double>(st.steps);
  state.counters["rhs_evals"] = static_cast<double>(st.rhs_evals);
  state.counters["events"] = static_cast<double>(st.events);
  const char* labels[] = {"force input", "thermal muscle, power input", "force input, hard stops",
                          "force input, compliant stops"};
  state.SetLabel(labels[state.range(0)]);
}

void BM_Simulate10s_rk45(benchmark::State& s) { Run(s, Solver::kRk45, 1e-8); }
void BM_Simulate10s_rk45_rtol1e6(benchmark::State& s) { Run(s, Solver::kRk45, 1e-6); }
void BM_Simulate10s_rk4_step1e4(benchmark::State& s) { Run(s, Solver::kRk4, 1e-8); }
void BM_Simulate10s_bdf(benchmark::State& s) { Run(s, Solver::kBdf, 1e-8); }
BENCHMARK(BM_Simulate10s_rk45)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rk45_rtol1e6)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_rk4_step1e4)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_bdf)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
void BM_Simulate10s_limits_rk45(benchmark::State& s) { Run(s, Solver::kRk45, 1e-8); }
void BM_Simulate10s_limits_bdf(benchmark::State& s) { Run(s, Solver::kBdf, 1e-8); }
void BM_Simulate10s_limits_rosenbrock(benchmark::State& s) { Run(s, Solver::kRosenbrock, 1e-8); }
BENCHMARK(BM_Simulate10s_limits_rk45)->Arg(0)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_limits_bdf)->Arg(0)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Simulate10s_limits_rosenbrock)->Arg(0)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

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
