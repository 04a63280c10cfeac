// The race of the stiffness issue: 500 s of the reference finger under a repeated
// heating/cooling force profile (bench_simulate's force case, a 10 s cycle: the force ramps to
// 1 N in 2 s as the muscle heats, holds for 4 s, falls in 1 s as it cools, rests 3 s; 50 cycles,
// a table of 200 points), in tcpfinger (rk45, bdf, rosenbrock over several tolerances) and in
// MuJoCo 2.2.2's RK4 (the MJCF of ExportMjcf, the same finger, the force set at each RK4 stage
// from the same table, exactly as docs/mujoco.md drives it) over several steps, down to its
// largest stable step. Every run samples q every 10 ms (50,001 samples) and reports max_dq_err,
// the largest joint-angle error against a reference (rosenbrock at rtol 1e-12, atol 1e-14; its
// agreement with rk45 at rtol 1e-12 is the reference case's ref_vs_rk45 counter), and its CPU
// time. These are the points of docs/images/work_precision.png (scripts/work_precision.sh).
//
// BM_Race_MujocoLargestStableStep finds MuJoCo's largest stable step h = 10 ms / n (the
// smallest n = 10, 11, ... whose run stays finite, warning-free and within 0.1 rad of the
// reference) and BM_Race_Matched reports the race at matched accuracy (1e-6 rad): the loosest
// tcpfinger tolerance that reaches 1e-6 rad against MuJoCo at its largest step that reaches it
// (and at its largest stable step), measured alternately in the same run: the ratio
// mujoco_cpu_over_tcpfinger is the goal's (at least 100).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <vector>

#include "mujoco_support.hpp"
#include "tcpfinger/export/mjcf.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/params/names.hpp"
#include "test_support.hpp"

namespace {

using namespace tcpfinger;
using Vec3 = Eigen::Vector3d;

constexpr double kDuration = 500.0, kOutputDt = 0.01;
constexpr long kCycles = 50;

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Config RaceConfig(Solver solver, double rtol) {
  Config c = testing::ReferenceConfig(kDuration);
  c.simulation.solver = solver;
  c.simulation.rtol = rtol;
  c.simulation.atol = rtol * 1e-2;
  c.simulation.output_dt = kOutputDt;
  c.simulation.max_steps = 1e8;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points.clear();
  for (long k = 0; k < kCycles; ++k) {
    const double t0 = 10.0 * static_cast<double>(k);
    for (const auto& [dt, f] : {std::pair{0.0, 0.0}, {2.0, 1.0}, {6.0, 1.0}, {7.0, 0.0}})
      c.actuators[0].input.profile.points.emplace_back(t0 + dt, f);
  }
  c.actuators[0].input.profile.points.emplace_back(kDuration, 0.0);
  return c;
}

std::vector<Vec3> Angles(const SimulationResult& r) {
  std::vector<Vec3> q;
  q.reserve(r.x.size());
  for (const State& x : r.x) q.push_back(x.segment<3>(idx::kQ));
  return q;
}

double MaxDiff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double e = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double d = (a[k] - b[k]).cwiseAbs().maxCoeff();
    if (!std::isfinite(d)) return std::numeric_limits<double>::infinity();
    e = std::max(e, d);
  }
  return e;
}

const std::vector<Vec3>& Reference() {
  static const std::vector<Vec3> ref = [] {
    const Config c = RaceConfig(Solver::kRosenbrock, 1e-12);
    return Angles(Simulate(FingerSystem(c), c));
  }();
  return ref;
}

// --- tcpfinger ------------------------------------------------------------------------------

struct Run {
  double cpu = 0.0, err = 0.0;
  long steps = 0;
};

Run RunTcpfinger(Solver solver, double rtol) {
  const Config c = RaceConfig(solver, rtol);
  const FingerSystem sys(c);
  const double t0 = CpuSeconds();
  const SimulationResult r = Simulate(sys, c);
  Run run;
  run.cpu = CpuSeconds() - t0;
  run.err = MaxDiff(Angles(r), Reference());
  run.steps = r.stats.steps;
  return run;
}

const Solver kSolvers[] = {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock};

// Args: solver (0 rk45, 1 bdf, 2 rosenbrock), k: rtol = 10^(-k/2)
void BM_Race_Tcpfinger(benchmark::State& state) {
  const Solver solver = kSolvers[state.range(0)];
  const double rtol = std::pow(10.0, -0.5 * static_cast<double>(state.range(1)));
  Reference();
  Run run;
  for (auto _ : state) {
    run = RunTcpfinger(solver, rtol);
    state.SetIterationTime(run.cpu);
  }
  state.counters["rtol"] = rtol;
  state.counters["max_dq_err"] = run.err;
  state.counters["cpu_s"] = run.cpu;
  state.counters["steps"] = static_cast<double>(run.steps);
  state.SetLabel(fmt::format("{} rtol {:.3g}", SolverName(solver), rtol));
}
BENCHMARK(BM_Race_Tcpfinger)
    ->ArgsProduct({{0}, {8, 10, 12, 14, 16, 18, 20}})
    ->ArgsProduct({{1}, {6, 8, 10, 12, 14, 16, 18, 20}})
    ->ArgsProduct({{2}, {4, 6, 7, 8, 9, 10, 12, 14, 16, 18, 20}})
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// --- MuJoCo ---------------------------------------------------------------------------------

struct MujocoModel {
  testing::ModelPtr model;
};

// mjcb_control is a global function: the current run's force, from the piece of the table that
// holds the current step's midpoint (the piece is advanced only when the step passes a
// breakpoint), evaluated at the stage time MuJoCo gives
struct ControlState {
  const InputSignal* signal = nullptr;
  std::vector<double> breakpoints;
  std::size_t next = 0;
  PieceShape piece;
};
ControlState g_control;
void Control(const mjModel*, mjData* d) { d->ctrl[0] = g_control.piece(d->time); }

struct MjRun {
  Run run;
  bool stable = false;
  int warnings = 0;
};

// MuJoCo RK4 at h = 10 ms / n for the whole race
MjRun RunMujoco(long n) {
  const Config c = RaceConfig(Solver::kRk4, 1e-8);
  const double h = kOutputDt / static_cast<double>(n);
  MjcfOptions o;
  o.timestep = h;
  o.integrator = MjcfIntegrator::kRk4;
  o.visual_geoms = false;
  std::string error;
  const testing::ModelPtr m = testing::LoadMjcf(ExportMjcf(c, o), &error);
  if (!m) throw std::runtime_error("MuJoCo: " + error);
  const InputSignal signal(c.actuators[0].input.profile);
  g_control.signal = &signal;
  g_control.breakpoints = signal.Breakpoints(0.0, kDuration);
  g_control.next = 0;
  g_control.piece = signal.PieceAt(0.5 * h);
  testing::DataPtr d(mj_makeData(m.get()));
  mj_resetDataKeyframe(m.get(), d.get(), 0);
  const long steps = n * std::lround(kDuration / kOutputDt);
  std::vector<Vec3> q;
  q.reserve(static_cast<std::size_t>(steps / n + 1));
  mjcb_control = &Control;
  const double t0 = CpuSeconds();
  q.emplace_back(d->qpos[0], d->qpos[1], d->qpos[2]);
  for (long k = 0; k < steps; ++k) {
    const double t_mid = (static_cast<double>(k) + 0.5) * h;
    if (g_control.next < g_control.breakpoints.size() &&
        t_mid >= g_control.breakpoints[g_control.next]) {
      while (g_control.next < g_control.breakpoints.size() &&
             t_mid >= g_control.breakpoints[g_control.next])
        ++g_control.next;
      g_control.piece = signal.PieceAt(t_mid);
    }
    d->time = static_cast<double>(k) * h;  // no rounding accumulates in the time
    mj_step(m.get(), d.get());
    if ((k + 1) % n == 0) q.emplace_back(d->qpos[0], d->qpos[1], d->qpos[2]);
  }
  MjRun out;
  out.run.cpu = CpuSeconds() - t0;
  mjcb_control = nullptr;
  out.run.steps = steps;
  out.run.err = MaxDiff(q, Reference());
  out.warnings = testing::DataWarnings(d.get());
  out.stable = out.warnings == 0 && out.run.err < 0.1;
  return out;
}

// Arg: n, the steps per 10 ms output interval (h = 10 ms / n)
void BM_Race_Mujoco(benchmark::State& state) {
  const long n = state.range(0);
  Reference();
  MjRun r;
  for (auto _ : state) {
    r = RunMujoco(n);
    state.SetIterationTime(r.run.cpu);
  }
  state.counters["h"] = kOutputDt / static_cast<double>(n);
  state.counters["max_dq_err"] = r.run.err;
  state.counters["cpu_s"] = r.run.cpu;
  state.counters["steps"] = static_cast<double>(r.run.steps);
  state.counters["stable"] = r.stable ? 1 : 0;
  state.SetLabel(fmt::format("MuJoCo RK4 h = {:.4g} ms", 1e3 * kOutputDt / static_cast<double>(n)));
}
BENCHMARK(BM_Race_Mujoco)
    ->Arg(13)
    ->Arg(14)
    ->Arg(16)
    ->Arg(20)
    ->Arg(25)
    ->Arg(35)
    ->Arg(50)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

long LargestStableN() {
  static const long n = [] {
    for (long k = 10; k <= 40; ++k)
      if (RunMujoco(k).stable) return k;
    return 0L;
  }();
  return n;
}

void BM_Race_MujocoLargestStableStep(benchmark::State& state) {
  Reference();
  long n = 0;
  for (auto _ : state) {
    const double t0 = CpuSeconds();
    n = LargestStableN();
    state.SetIterationTime(CpuSeconds() - t0);
  }
  state.counters["n"] = static_cast<double>(n);
  state.counters["h"] = n > 0 ? kOutputDt / static_cast<double>(n) : 0.0;
  state.SetLabel(n > 0 ? fmt::format("largest stable step 10 ms / {} = {:.4g} ms", n,
                                     10.0 / static_cast<double>(n))
                       : "no stable step found");
}
BENCHMARK(BM_Race_MujocoLargestStableStep)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// MuJoCo's largest step that reaches 1e-6 rad: its largest stable step if that one does, else
// the next smaller steps of 10 ms / n
long MatchedN() {
  static const long n = [] {
    for (long k = std::max(10L, LargestStableN()); k <= 400; k = k < 20 ? k + 1 : k * 5 / 4)
      if (RunMujoco(k).run.err <= 1e-6) return k;
    return 0L;
  }();
  return n;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The race at matched accuracy, 1e-6 rad: tcpfinger's solver (Arg: 2 rosenbrock, 1 bdf,
// 0 rk45) at the loosest rtol of the grid 10^(-k/4) whose error is at most 1e-6 rad, against
// MuJoCo RK4 at its largest step that reaches 1e-6 rad (mujoco_*) and at its largest stable step
// (mujoco_stable_*, less accurate when that step does not reach 1e-6 rad); CPU times are the
// medians of three runs each, tcpfinger's and MuJoCo's alternating.
void BM_Race_Matched(benchmark::State& state) {
  const Solver solver = kSolvers[state.range(0)];
  Reference();
  const long n_stable = LargestStableN(), n = MatchedN();
  if (n_stable == 0 || n == 0) {
    state.SkipWithError("MuJoCo has no stable step, or none that reaches 1e-6 rad");
    return;
  }
  double rtol = 0.0, err = 0.0, ours = 0.0, mj = 0.0, mj_err = 0.0, mj_stable = 0.0,
         mj_stable_err = 0.0;
  for (auto _ : state) {
    for (int k = 8; k <= 48 && rtol == 0.0; ++k) {
      const double r = std::pow(10.0, -0.25 * k);
      const Run run = RunTcpfinger(solver, r);
      if (run.err <= 1e-6) {
        rtol = r;
        err = run.err;
      }
    }
    std::vector<double> t_ours, t_mj;
    for (int rep = 0; rep < 3; ++rep) {
      t_ours.push_back(RunTcpfinger(solver, rtol).cpu);
      const MjRun m = RunMujoco(n);
      t_mj.push_back(m.run.cpu);
      mj_err = m.run.err;
    }
    const MjRun st = RunMujoco(n_stable);
    mj_stable = st.run.cpu;
    mj_stable_err = st.run.err;
    ours = Median(t_ours);
    mj = Median(t_mj);
    state.SetIterationTime(ours);
  }
  state.counters["rtol"] = rtol;
  state.counters["max_dq_err"] = err;
  state.counters["cpu_s"] = ours;
  state.counters["mujoco_h"] = kOutputDt / static_cast<double>(n);
  state.counters["mujoco_err"] = mj_err;
  state.counters["mujoco_cpu_s"] = mj;
  state.counters["mujoco_cpu_over_tcpfinger"] = mj / ours;
  state.counters["mujoco_stable_h"] = kOutputDt / static_cast<double>(n_stable);
  state.counters["mujoco_stable_err"] = mj_stable_err;
  state.counters["mujoco_stable_cpu_s"] = mj_stable;
  state.counters["mujoco_stable_cpu_over_tcpfinger"] = mj_stable / ours;
  state.SetLabel(
      fmt::format("{} at rtol {:.3g} vs MuJoCo RK4 at h = {:.4g} ms (largest stable {:.4g} ms)",
                  SolverName(solver), rtol, 10.0 / static_cast<double>(n),
                  10.0 / static_cast<double>(n_stable)));
}
BENCHMARK(BM_Race_Matched)
    ->Arg(2)
    ->Arg(1)
    ->Arg(0)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// the reference's own check: rk45 at rtol 1e-12 against it
void BM_Race_Reference(benchmark::State& state) {
  double diff = 0.0;
  for (auto _ : state) {
    const double t0 = CpuSeconds();
    const Config c = RaceConfig(Solver::kRk45, 1e-12);
    diff = MaxDiff(Angles(Simulate(FingerSystem(c), c)), Reference());
    state.SetIterationTime(CpuSeconds() - t0);
  }
  state.counters["ref_vs_rk45"] = diff;
  state.SetLabel("rk45 at rtol 1e-12 against the reference (rosenbrock at rtol 1e-12)");
}
BENCHMARK(BM_Race_Reference)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
