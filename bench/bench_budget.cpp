// The work budget's calibration (simulation.max_work; docs/solvers.md, "The work budget"): for
// every solver on runs that stress different parts of a step (a free finger, the thermal muscle,
// hard stops, contact, the issue-26 stall, two actuators, many objects), the work the driver
// counts (SolverStats::work, in s of the reference machine) against the CPU time the run took.
// Counter `work_per_cpu` is their ratio: about 1 on the reference machine for every case is
// what the weights in simulate.cpp's WorkModel are for. The stall and the long runs are cut by
// simulation.max_steps (their counters are those up to the cut). Also the raw counters, from
// which the weights were fitted (least squares of CPU time on steps, right-hand sides,
// Jacobians, factorisations and event samples, per solver).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <string>
#include <vector>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/params/config.hpp"
#include "test_support.hpp"

namespace {

using namespace tcpfinger;

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Config Example(const std::string& name) {
  return LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/" + name + ".toml");
}

// the cases; each is cut at about 0.1-0.5 s of CPU
Config Case(int k) {
  switch (k) {
    case 0: {  // the reference finger under a constant force, free, 10 s
      Config c = testing::ReferenceConfig(10.0);
      return c;
    }
    case 1:  // the thermal muscle under 1 W, 20 s
      return Example("power_1.0W");
    case 2: {  // hard stops: 3 N onto two stops, resting there for 10 s
      Config c = testing::ReferenceConfig(10.0);
      c.actuators[0].input.profile.value = 3.0;
      c.finger.joint_limits = {{-3.0, 3.0}, {-0.5, 0.3}, {-0.5, 0.3}};
      return c;
    }
    case 3: {  // hard stops, elastic: a ramp to 10 N rattling in the corner of the stops, 1 s
      Config c = testing::ReferenceConfig(1.0);
      c.actuators[0].input.profile.kind = ProfileKind::kTable;
      c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.01, 10.0}};
      c.finger.joint_limits = {{-0.5, 0.2}, {0.0, 1.5}, {0.0, 1.5}};
      c.finger.restitution = 1.0;
      c.simulation.output_dt = 0.01;
      return c;
    }
    case 4: {  // contact: the grasp example, its first 8 s (closing on the rod and holding it)
      Config c = Example("grasp_cylinder_1W");
      c.simulation.duration = 8.0;
      return c;
    }
    case 5: {  // the issue-26 stall: the grasp with a linear contact of 1e9 N/m
      Config c = Example("grasp_cylinder_1W");
      c.contact.stiffness = 1e9;
      c.contact.exponent = 1.0;
      return c;
    }
    case 6:  // two actuators under power tables
      return Example("antagonist_pair");
    case 7: {  // many objects: the grasp among eight rods (24 contact candidates)
      Config c = Example("grasp_cylinder_1W");
      c.simulation.duration = 8.0;
      for (int i = 1; i < 8; ++i) {
        ObjectParams o = c.objects.front();
        o.center = Eigen::Vector2d(-0.1 - 0.05 * i, -0.1);  // out of reach
        c.objects.push_back(o);
      }
      return c;
    }
    default:
      return testing::ReferenceConfig(1.0);
  }
}
const char* kCaseNames[] = {"free",          "thermal_muscle", "two_stops",     "elastic_stops",
                            "grasp_contact", "stall",          "two_actuators", "eight_objects"};

void Calibrate(benchmark::State& state, Solver solver) {
  Config c = Case(static_cast<int>(state.range(0)));
  c.simulation.solver = solver;
  if (solver == Solver::kRk4) c.simulation.step = 2e-5;
  // each run cut at about 0.2 s of CPU: rk45 and rk4 steps are cheap
  c.simulation.max_steps = solver == Solver::kRk45 || solver == Solver::kRk4 ? 4e5 : 4e4;
  c.simulation.max_work = 1e6;
  const FingerSystem sys(c);
  const State x0 = StartState(sys, c);
  const std::vector<double> times = OutputTimes(c.simulation.duration, c.simulation.output_dt);
  SimulationResult r;
  std::vector<double> cpu;
  for (auto _ : state) {
    const double t0 = ThreadCpuSeconds();
    try {
      SimulateInto(sys, x0, c.simulation, times, {}, r);
    } catch (const SimulationError&) {  // cut by max_steps: the counters up to there
    }
    cpu.push_back(ThreadCpuSeconds() - t0);
  }
  std::sort(cpu.begin(), cpu.end());
  const double median = cpu[cpu.size() / 2];
  state.counters["cpu_s"] = median;
  state.counters["work_s"] = r.stats.work;
  state.counters["work_per_cpu"] = r.stats.work / median;
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["rhs"] = static_cast<double>(r.stats.rhs_evals);
  state.counters["jac"] = static_cast<double>(r.stats.jac_evals);
  state.counters["lu"] = static_cast<double>(r.stats.decompositions);
  state.counters["samples"] = static_cast<double>(r.stats.event_samples);
  state.counters["values"] = static_cast<double>(r.stats.event_values);
  state.counters["out"] = static_cast<double>(r.t.size());
  state.SetLabel(kCaseNames[state.range(0)]);
}

void BM_Budget_rosenbrock(benchmark::State& s) { Calibrate(s, Solver::kRosenbrock); }
void BM_Budget_bdf(benchmark::State& s) { Calibrate(s, Solver::kBdf); }
void BM_Budget_rk45(benchmark::State& s) { Calibrate(s, Solver::kRk45); }
void BM_Budget_rk4(benchmark::State& s) { Calibrate(s, Solver::kRk4); }

BENCHMARK(BM_Budget_rosenbrock)->DenseRange(0, 7)->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Budget_bdf)->DenseRange(0, 7)->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Budget_rk45)->DenseRange(0, 7)->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Budget_rk4)->DenseRange(0, 7)->Iterations(3)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
