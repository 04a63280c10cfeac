// The C++ side of Python's Simulator.step (docs/python.md, "A controller in Python"): 100 steps
// of 10 ms of bench/stepper_case.toml with SteppedRun (integration/stepped_run.hpp), each with
// its output columns (MakeTable), as Simulator.step does before it makes its Python dict; and,
// as the baseline of the same run, one Simulate of the same 1 s sampled every 10 ms. Arg: the
// solver (0 rk45, 1 rk4, 2 bdf, 3 rosenbrock). bench/python_stepper.py times Simulator.step on
// the same case and reports it against these.
#include <benchmark/benchmark.h>

#include <array>
#include <string>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/integration/stepped_run.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"

namespace {

using namespace tcpfinger;

constexpr std::array<Solver, 4> kSolvers = {Solver::kRk45, Solver::kRk4, Solver::kBdf,
                                            Solver::kRosenbrock};
constexpr int kSteps = 100;
constexpr double kDt = 0.01;

Config StepperCase(int solver) {
  Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/bench/stepper_case.toml");
  c.simulation.solver = kSolvers.at(static_cast<std::size_t>(solver));
  return c;
}

// 100 steps of 10 ms, each with its output columns; the model built once (outside the loop)
void BM_SteppedRun100(benchmark::State& state) {
  const int solver = static_cast<int>(state.range(0));
  SteppedRun run(StepperCase(solver), "stepper_case.toml");
  const std::array<double, 1> u = {0.8};
  double q1 = 0.0;
  for (auto _ : state) {
    run.Reset();
    for (int k = 0; k < kSteps; ++k) {
      const SimulationResult& r = run.Step(u, kDt);
      const Table table = MakeTable(run.step_system(), r);
      q1 += table.columns[1].values.back();
    }
  }
  benchmark::DoNotOptimize(q1);
  state.SetLabel(SolverName(kSolvers.at(static_cast<std::size_t>(solver))));
}
BENCHMARK(BM_SteppedRun100)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

// the baseline: the same 1 s as one run sampled every 10 ms (model and start state made once)
void BM_Simulate1s(benchmark::State& state) {
  const int solver = static_cast<int>(state.range(0));
  const Config c = StepperCase(solver);
  const FingerSystem system(c);
  const State x0 = StartState(system, c);  // as SteppedRun's, once
  const std::vector<double> times = OutputTimes(c.simulation.duration, c.simulation.output_dt);
  SimulationResult r;
  for (auto _ : state) {
    SimulateInto(system, x0, c.simulation, times, {}, r);
    benchmark::DoNotOptimize(r.x.back());
  }
  state.SetLabel(SolverName(kSolvers.at(static_cast<std::size_t>(solver))));
}
BENCHMARK(BM_Simulate1s)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
