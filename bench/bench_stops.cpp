// Hard stops (issue 26): the cost of a run that takes its joint limits against the same run
// without them, for rosenbrock, bdf and rk45. Two cases:
// - BM_TenNewtons: the reproducer, 10 N onto the limits [[-0.5, 0.2], [0, 1.5],
//   [0, 1.5]] for 0.1 s (output every 10 ms): a few impacts, then all three joints locked;
//   without limits the finger curls freely;
// - BM_RestOnTwoStops: 10 s of a finger resting on two stops (PIP and DIP on their upper stops
//   at 0.3 rad under 3 N, the MCP free and settled), output every 1 ms, against the same 10 s
//   without limits (the finger settles at its free equilibrium).
// Arg(0): without limits, Arg(1): with; the ratio of the two is the figure (goal: at most 2).
// Counters: steps, events, right-hand sides.
#include <benchmark/benchmark.h>

#include <vector>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/params/config.hpp"
#include "test_support.hpp"

namespace {

using namespace tcpfinger;

Config TenNewtons(Solver solver, bool limits) {
  Config c = testing::ReferenceConfig(0.1);
  c.actuators[0].input.quantity = Quantity::kForce;
  c.actuators[0].input.profile.kind = ProfileKind::kConstant;
  c.actuators[0].input.profile.value = 10.0;
  c.simulation.output_dt = 0.01;
  c.simulation.solver = solver;
  if (limits) c.finger.joint_limits = {{-0.5, 0.2}, {0.0, 1.5}, {0.0, 1.5}};
  return c;
}

Config RestOnTwoStops(Solver solver, bool limits) {
  Config c = testing::ReferenceConfig(10.0);
  c.actuators[0].input.quantity = Quantity::kForce;
  c.actuators[0].input.profile.kind = ProfileKind::kConstant;
  c.actuators[0].input.profile.value = 3.0;
  c.simulation.output_dt = 1e-3;
  c.simulation.solver = solver;
  if (limits) c.finger.joint_limits = {{-3.0, 3.0}, {-0.5, 0.3}, {-0.5, 0.3}};
  return c;
}

template <Config (*Make)(Solver, bool)>
void Run(benchmark::State& state, Solver solver) {
  const Config c = Make(solver, state.range(0) != 0);
  const FingerSystem sys(c);
  const State x0 = StartState(sys, c);
  const std::vector<double> times = OutputTimes(c.simulation.duration, c.simulation.output_dt);
  SimulationResult r;
  for (auto _ : state) {
    SimulateInto(sys, x0, c.simulation, times, {}, r);
    benchmark::DoNotOptimize(r.x.data());
  }
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["events"] = static_cast<double>(r.stats.events);
  state.counters["rhs"] = static_cast<double>(r.stats.rhs_evals);
  state.counters["rejected"] = static_cast<double>(r.stats.rejected);
}

void BM_TenNewtons_rosenbrock(benchmark::State& s) { Run<TenNewtons>(s, Solver::kRosenbrock); }
void BM_TenNewtons_bdf(benchmark::State& s) { Run<TenNewtons>(s, Solver::kBdf); }
void BM_TenNewtons_rk45(benchmark::State& s) { Run<TenNewtons>(s, Solver::kRk45); }
void BM_RestOnTwoStops_rosenbrock(benchmark::State& s) {
  Run<RestOnTwoStops>(s, Solver::kRosenbrock);
}
void BM_RestOnTwoStops_bdf(benchmark::State& s) { Run<RestOnTwoStops>(s, Solver::kBdf); }
void BM_RestOnTwoStops_rk45(benchmark::State& s) { Run<RestOnTwoStops>(s, Solver::kRk45); }

BENCHMARK(BM_TenNewtons_rosenbrock)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TenNewtons_bdf)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TenNewtons_rk45)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RestOnTwoStops_rosenbrock)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RestOnTwoStops_bdf)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RestOnTwoStops_rk45)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
