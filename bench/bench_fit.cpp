// The fit benchmark of issue 4: 6 parameters (kt1..kt3, c_d of the MCP joint, the muscle's heat
// loss lambda and thermal coefficient c) fitted to 3 synthetic power-input experiments
// (0.5, 1.0, 1.5 W for 10 s, then 10 s cooling; 20 s each sampled at 1 kHz; q1..q3 measured),
// from a start 20-50 % off the truth. Goal: under 5 s on the 2-core machine.
// Baseline in the same run: BM_Baseline_3Experiments, one simulation of each of the 3
// experiments at the fit's tolerances (serial), so the fit can be read as "equivalent
// simulation sets"; the fit benchmark also reports that ratio itself (fit_in_baselines).
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include <chrono>
#include <ctime>

#include "fit_support.hpp"
#include "tcpfinger/params/names.hpp"

namespace {

using namespace tcpfinger;

const analysis::FitProblem& Problem() {
  static const analysis::FitProblem p = [] {
    analysis::FitProblem pb;
    const std::vector<std::string> q = {"q1", "q2", "q3"};
    for (double w : {0.5, 1.0, 1.5}) {
      Config c = testing::PowerConfig(w, 20.0, 10.0);
      pb.experiments.push_back(
          testing::SyntheticExperiment(c, q, 1e-3, 0.0, 1, fmt::format("{}W", w)));
    }
    pb.base = pb.experiments[0].config;
    const Config& t = pb.base;  // the truth
    pb.parameters = {
        testing::Param("finger.stiffness[0]", 1.3 * t.finger.stiffness[0], 1e-4, 0.1),
        testing::Param("finger.stiffness[1]", 0.75 * t.finger.stiffness[1], 1e-4, 0.1),
        testing::Param("finger.stiffness[2]", 1.2 * t.finger.stiffness[2], 1e-4, 0.1),
        testing::Param("finger.damping[0]", 1.5 * t.finger.damping[0], 1e-6, 1e-2),
        testing::Param("muscle.heat_loss", 0.8 * t.actuators[0].muscle.heat_loss, 1e-3, 0.1),
        testing::Param("muscle.thermal_coefficient",
                       1.25 * t.actuators[0].muscle.thermal_coefficient, 1e-3, 0.2),
    };
    return pb;
  }();
  return p;
}

double TruthValue(const std::string& name) {
  return GetConfigValue(Problem().experiments[0].config, name);
}

double BaselineSeconds(const analysis::FitProblem& pb = Problem()) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& e : pb.experiments) {
    auto sim = analysis::SimulateExperiment(e, e.config, pb.options);
    benchmark::DoNotOptimize(sim.data());
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_Baseline_3Experiments(benchmark::State& state) {
  Problem();
  for (auto _ : state) BaselineSeconds();
  state.SetLabel("one simulation of each experiment, 3 x 20 s at 1 kHz, rtol 1e-10");
}
BENCHMARK(BM_Baseline_3Experiments)->Unit(benchmark::kMillisecond)->UseRealTime();

// Arg: 0 = rk45, central differences; 1 = rk45, forward differences during the iterations;
// 2 = bdf, central; 3 = bdf, forward; 4 = rosenbrock, central; 5 = rosenbrock, forward;
// 6 = rosenbrock, forward sensitivities (the defaults); 7 = bdf, forward sensitivities (CVODES)
void BM_Fit6Params3Experiments(benchmark::State& state) {
  analysis::FitProblem pb = Problem();
  const Solver solvers[] = {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock};
  const bool sensitivities = state.range(0) >= 6;
  const Solver solver = state.range(0) == 6   ? Solver::kRosenbrock
                        : state.range(0) == 7 ? Solver::kBdf
                                              : solvers[state.range(0) / 2];
  pb.options.sensitivities = sensitivities;
  pb.options.forward_differences = !sensitivities && state.range(0) % 2 == 1;
  for (auto& e : pb.experiments) e.config.simulation.solver = solver;
  const double baseline = BaselineSeconds(pb);
  analysis::FitResult r;
  double process_cpu = 0.0;  // every thread's CPU time (Google Benchmark's column: this thread's)
  for (auto _ : state) {
    const std::clock_t c0 = std::clock();
    r = analysis::Fit(pb);
    process_cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    benchmark::DoNotOptimize(r.values.data());
  }
  state.counters["process_cpu_s"] = process_cpu;
  double worst = 0.0;
  for (std::size_t j = 0; j < r.names.size(); ++j)
    worst = std::max(
        worst, std::abs(r.values[static_cast<Eigen::Index>(j)] / TruthValue(r.names[j]) - 1.0));
  state.counters["seconds"] = r.seconds;
  state.counters["fit_in_baselines"] = r.seconds / baseline;
  state.counters["baseline_ms"] = 1e3 * baseline;
  state.counters["simulations"] = static_cast<double>(r.simulations);
  state.counters["iterations"] = r.iterations;
  state.counters["max_rel_error"] = worst;
  state.counters["final_cost"] = r.final_cost;
  state.SetLabel(fmt::format("{}, {}, {}", SolverName(solver),
                             sensitivities                    ? "sensitivities"
                             : pb.options.forward_differences ? "forward differences"
                                                              : "central differences",
                             r.converged ? "converged" : "NOT converged"));
}
BENCHMARK(BM_Fit6Params3Experiments)
    ->DenseRange(0, 7)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
