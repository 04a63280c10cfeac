// Integration: conservation laws, energy balance, static equilibrium, breakpoints, convergence
// order of each solver, output sampling and blow-up detection.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

#include "../src/model/time_grid.hpp"
#include "finger_cases.hpp"
#include "model_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReferenceConfig;

double Energy(const FingerSystem& sys, const State& x) {
  const Eigen::Vector3d q = x.segment<3>(0), qd = x.segment<3>(3);
  return CalcKineticEnergy(sys.finger(), q, qd) + CalcPotentialEnergy(sys.finger(), q);
}

Config Conservative(Solver solver) {
  Config c = ReferenceConfig(2.0);
  c.finger.damping.setZero();
  c.actuators[0].input.profile.value = 0.0;
  c.initial.q = {0.4, -0.3, 0.5};
  c.initial.dq = {2.0, -3.0, 4.0};
  c.simulation.solver = solver;
  c.simulation.rtol = 1e-12;
  c.simulation.atol = 1e-14;
  c.simulation.step = 1e-5;
  c.simulation.output_dt = 1e-2;
  return c;
}

double MaxRelativeEnergyDrift(const Config& c) {
  FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const double e0 = Energy(sys, r.x.front());
  // E has an arbitrary zero, so the scale is the energy that moves between K and P: the
  // largest kinetic energy of the run
  double scale = 0.0, worst = 0.0;
  for (const State& x : r.x)
    scale = std::max(scale, CalcKineticEnergy(sys.finger(), x.segment<3>(0), x.segment<3>(3)));
  for (const State& x : r.x) worst = std::max(worst, std::abs(Energy(sys, x) - e0));
  return worst / scale;
}

// Without damping and input the full model is Hamiltonian: E = K + P is constant.
TEST(Conservation, EnergyConservedRk45) {
  EXPECT_LT(MaxRelativeEnergyDrift(Conservative(Solver::kRk45)), 1e-9);
}

TEST(Conservation, EnergyConservedRk4) {
  // RK4 with h = 10 us: the fastest mode is ~300 rad/s, h w = 3e-3, global error ~ (h w)^4.
  EXPECT_LT(MaxRelativeEnergyDrift(Conservative(Solver::kRk4)), 1e-9);
}

TEST(Conservation, EnergyConservedRosenbrock) {
  // Rodas5P (not symplectic either) at rtol 1e-12
  EXPECT_LT(MaxRelativeEnergyDrift(Conservative(Solver::kRosenbrock)), 1e-9);
}

TEST(Conservation, EnergyConservedBdf) {
  // BDF (order <= 5, not symplectic) at rtol 1e-12: measured ~2e-9; 1e-8 leaves a margin.
  EXPECT_LT(MaxRelativeEnergyDrift(Conservative(Solver::kBdf)), 1e-8);
}

// With damping and input: E(t) - E(0) = W_tendon(t) - E_damp(t). The work and dissipation are
// also recomputed in the test by Simpson's rule from the sampled F s' and q'^T c_d q'.
TEST(Conservation, EnergyBalanceWithDampingAndInput) {
  Config c = ReferenceConfig(1.0);
  c.actuators[0].input.profile.kind = ProfileKind::kSine;
  c.actuators[0].input.profile.offset = 1.0;
  c.actuators[0].input.profile.amplitude = 0.8;
  c.actuators[0].input.profile.frequency = 3.0;
  c.simulation.rtol = 1e-11;
  c.simulation.atol = 1e-13;
  c.simulation.output_dt = 1e-4;
  FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const std::size_t n = r.t.size();
  ASSERT_EQ((n - 1) % 2, 0u);
  const auto& F = tab.Find("F")->values;
  double w_simpson = 0.0, d_simpson = 0.0;
  auto power = [&](std::size_t i) {
    const Eigen::Vector3d qd = r.x[i].segment<3>(3);
    return F[i] * sys.finger().moment_arms().dot(qd);
  };
  auto diss = [&](std::size_t i) {
    const Eigen::Vector3d qd = r.x[i].segment<3>(3);
    return qd.dot(c.finger.damping.cwiseProduct(qd));
  };
  const double h = c.simulation.output_dt;
  for (std::size_t i = 0; i + 2 < n; i += 2) {
    w_simpson += h / 3.0 * (power(i) + 4.0 * power(i + 1) + power(i + 2));
    d_simpson += h / 3.0 * (diss(i) + 4.0 * diss(i + 1) + diss(i + 2));
  }
  const State& xe = r.x.back();
  const double dE = Energy(sys, xe) - Energy(sys, r.x.front());
  const double w = xe[idx::kWTendon], d = xe[idx::kEDamp];
  ASSERT_GT(w, 1e-4);
  // the integrated quadratures close the balance to the solver's tolerance
  EXPECT_NEAR(dE, w - d, 1e-8 * w);
  // Simpson on 0.1 ms samples: error ~ h^4 f'''' -> 1e-6 relative is ample
  EXPECT_NEAR(w_simpson, w, 1e-6 * w);
  EXPECT_NEAR(d_simpson, d, 1e-6 * w);
}

// Under a constant force the damped finger settles where phi(q) = tau (Newton in the test).
TEST(Equilibrium, SettlesAtRootOfPotentialGradient) {
  Config c = ReferenceConfig(30.0);
  c.actuators[0].input.profile.value = 1.0;
  c.simulation.output_dt = 0.5;
  c.simulation.rtol = 1e-10;
  c.simulation.atol = 1e-12;
  FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Eigen::Vector3d q_sim = r.x.back().segment<3>(0);
  const Eigen::Vector3d tau = CalcTendonTorques(sys.finger(), 1.0);
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector3d f = CalcPotentialGradient(sys.finger(), q) - tau;
    Eigen::Matrix3d J;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d dq = Eigen::Vector3d::Zero();
      dq[j] = 1e-6;
      J.col(j) = (CalcPotentialGradient(sys.finger(), q + dq) -
                  CalcPotentialGradient(sys.finger(), q - dq)) /
                 2e-6;
    }
    q -= J.partialPivLu().solve(f);
  }
  ASSERT_LT((CalcPotentialGradient(sys.finger(), q) - tau).norm(), 1e-14);
  // slowest mode decays like exp(-t/0.5 s) at most; 30 s leaves far below 1e-8 rad
  EXPECT_LT((q_sim - q).cwiseAbs().maxCoeff(), 1e-8)
      << q_sim.transpose() << " vs " << q.transpose();
  EXPECT_LT(r.x.back().segment<3>(3).norm(), 1e-8);
}

// Output sampling: exactly k * output_dt (the decimal product, rounded once) from 0 to duration.
TEST(Sampling, OutputTimesAreExactMultiples) {
  for (Solver s : {Solver::kRk45, Solver::kRk4, Solver::kBdf, Solver::kRosenbrock}) {
    Config c = ReferenceConfig(0.35);
    c.simulation.output_dt = 0.01;
    c.simulation.solver = s;
    FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    ASSERT_EQ(r.t.size(), 36u);
    // the double nearest to the decimal k / 100 (0.35, not the product 35 * 0.01 =
    // 0.35000000000000003)
    for (std::size_t k = 0; k < r.t.size(); ++k) EXPECT_EQ(r.t[k], static_cast<double>(k) / 100.0);
    EXPECT_EQ(r.t.back(), 0.35);
  }
}

// The grid's times are k dt's decimal product rounded once (k / 10^d for a dt of 10^-d, k 7 /
// 10^4 for 7e-4, exact integers for dt = 1.5 and 2.5e3): TimeGrid (dt read once) and GridTime
// give the same doubles, up to k = 1e9.
TEST(Sampling, TimeGridIsTheDecimalProduct) {
  for (const double dt : {0.01, 0.001, 0.1, 7e-4, 1.5, 2.5e3, 0.02}) {
    const TimeGrid grid(dt);
    for (const long k : {0L, 1L, 3L, 35L, 1000L, 123457L, 1000000000L}) {
      EXPECT_EQ(grid(k), GridTime(k, dt)) << dt << " " << k;
      double expect = 0.0;
      if (dt == 0.01) expect = static_cast<double>(k) / 100.0;
      if (dt == 0.001) expect = static_cast<double>(k) / 1000.0;
      if (dt == 0.1) expect = static_cast<double>(k) / 10.0;
      if (dt == 7e-4) expect = static_cast<double>(7 * k) / 10000.0;
      if (dt == 1.5) expect = 1.5 * static_cast<double>(k);
      if (dt == 2.5e3) expect = 2500.0 * static_cast<double>(k);
      if (dt == 0.02) expect = static_cast<double>(2 * k) / 100.0;
      EXPECT_EQ(grid(k), expect) << dt << " " << k;
    }
  }
}

// A force step at t0 (not on the output grid): the integrator restarts at t0, so the result
// equals two separate runs glued at t0 (the second from the first's final state).
TEST(Breakpoints, StepEqualsTwoGluedRuns) {
  const double t0 = 0.1237, t_end = 0.5;
  for (Solver s : {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock}) {
    Config c = ReferenceConfig(t_end);
    c.actuators[0].input.profile.kind = ProfileKind::kStep;
    c.actuators[0].input.profile.value = 2.0;
    c.actuators[0].input.profile.t0 = t0;
    c.simulation.solver = s;
    c.simulation.rtol = 1e-11;
    c.simulation.atol = 1e-13;
    FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    EXPECT_EQ(r.stats.segments, 2);

    // first run: F = 0 up to t0
    Config a = ReferenceConfig(t0);
    a.actuators[0].input.profile.value = 0.0;
    a.simulation = c.simulation;
    a.simulation.duration = t0;
    a.simulation.output_dt = t0;
    const SimulationResult ra = Simulate(FingerSystem(a), a);
    // second run: F = 2 from the glued state, time shifted by t0
    Config b = ReferenceConfig(t_end - t0);
    b.actuators[0].input.profile.value = 2.0;
    b.simulation = c.simulation;
    b.simulation.duration = t_end - t0;
    b.simulation.output_dt = t_end - t0;
    b.initial.q = ra.x.back().segment<3>(0);
    b.initial.dq = ra.x.back().segment<3>(3);
    const SimulationResult rb = Simulate(FingerSystem(b), b);
    const Eigen::Vector3d q_glued = rb.x.back().segment<3>(0);
    const Eigen::Vector3d q_step = r.x.back().segment<3>(0);
    const double tol = s == Solver::kBdf ? 1e-7 : 1e-9;
    EXPECT_LT((q_glued - q_step).cwiseAbs().maxCoeff(), tol) << "solver " << static_cast<int>(s);
  }
}

// Reference solution of a smooth problem for convergence studies.
Config SmoothProblem() {
  Config c = ReferenceConfig(0.5);
  c.actuators[0].input.profile.kind = ProfileKind::kSine;
  c.actuators[0].input.profile.offset = 1.0;
  c.actuators[0].input.profile.amplitude = 0.5;
  c.actuators[0].input.profile.frequency = 4.0;
  c.initial.dq = {1.0, 0.0, -1.0};
  c.simulation.output_dt = 0.5;
  return c;
}

// the least-squares slope b of y = a + b x
double LeastSquaresSlope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

Eigen::Vector3d FinalQ(Config c) { return Simulate(FingerSystem(c), c).x.back().segment<3>(0); }

Eigen::Vector3d ReferenceFinalQ() {
  Config c = SmoothProblem();
  c.simulation.rtol = 1e-13;
  c.simulation.atol = 1e-15;
  return FinalQ(c);
}

// The smooth problem with 100x the link inertias: its fastest mode is ~10x slower, so RK4's
// error at stable steps stays far above the reference's (~1e-13) and round-off.
Config SlowSmoothProblem() {
  Config c = SmoothProblem();
  c.finger.inertias *= 100.0;
  return c;
}

// RK4 is fourth order: halving the step divides the error by 2^4.
TEST(Convergence, Rk4IsFourthOrder) {
  Config rc = SlowSmoothProblem();
  rc.simulation.rtol = 1e-13;
  rc.simulation.atol = 1e-15;
  const Eigen::Vector3d ref = FinalQ(rc);
  double prev = 0.0;
  std::vector<double> orders;
  // steps well inside RK4's stability region (h w < 0.1 for the fastest mode)
  for (double h : {4e-3, 2e-3, 1e-3, 5e-4}) {
    Config c = SlowSmoothProblem();
    c.simulation.solver = Solver::kRk4;
    c.simulation.step = h;
    const double err = (FinalQ(c) - ref).norm();
    if (prev > 0) orders.push_back(std::log2(prev / err));
    prev = err;
  }
  ASSERT_EQ(orders.size(), 3u);
  for (double p : orders) EXPECT_NEAR(p, 4.0, 0.3);
}

// Dormand-Prince 5(4), adaptive: error ~ N^-5 in the number of steps N (tolerance proportional).
TEST(Convergence, Rk45IsFifthOrderInSteps) {
  const Eigen::Vector3d ref = ReferenceFinalQ();
  std::vector<double> logn, loge;
  for (double tol : {1e-6, 1e-7, 1e-8, 1e-9}) {
    Config c = SmoothProblem();
    c.simulation.solver = Solver::kRk45;
    c.simulation.rtol = tol;
    c.simulation.atol = tol * 1e-2;
    FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    logn.push_back(std::log(static_cast<double>(r.stats.steps)));
    loge.push_back(std::log((r.x.back().segment<3>(0) - ref).norm()));
  }
  const double slope = LeastSquaresSlope(logn, loge);  // log error against log steps
  EXPECT_GT(-slope, 4.0);
  EXPECT_LT(-slope, 6.5);
}

// BDF: error proportional to the tolerance (slope ~1 in log-log) and within 100x of it. CVODE's
// global error is not exactly proportional to the tolerance and jumps about from one tolerance
// to the next (on this problem 9.8e-8 at rtol 1e-6 but 3.3e-7 at 3e-7): the slope is the
// least-squares one over nine tolerances (measured 0.69), not the one through two of them
// (0.59), which a change in the last bits of the sines (glibc's vector sin, tried and not kept:
// docs/benchmarks.md) moved to 0.41.
TEST(Convergence, BdfErrorFollowsTolerance) {
  const Eigen::Vector3d ref = ReferenceFinalQ();
  std::vector<double> logt, loge;
  const std::vector<double> tols = {1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10};
  for (double tol : tols) {
    Config c = SmoothProblem();
    c.simulation.solver = Solver::kBdf;
    c.simulation.rtol = tol;
    c.simulation.atol = tol * 1e-2;
    const double err = (FinalQ(c) - ref).norm();
    EXPECT_LT(err, 100 * tol * ref.norm()) << "rtol " << tol;
    RecordProperty("err_" + std::to_string(loge.size()), fmt::format("{:.3e}", err));
    logt.push_back(std::log(tol));
    loge.push_back(std::log(err));
  }
  const double slope = LeastSquaresSlope(logt, loge);
  RecordProperty("slope", std::to_string(slope));
  EXPECT_GT(slope, 0.5);
  EXPECT_LT(slope, 1.5);
}

// Rodas5P, adaptive: fifth order, so error ~ N^-5 in the number of steps N; and its global error
// follows the tolerance (within 10x of rtol |q| here).
TEST(Convergence, RosenbrockIsFifthOrderInSteps) {
  const Eigen::Vector3d ref = ReferenceFinalQ();
  std::vector<double> logn, loge;
  for (double tol : {1e-6, 1e-7, 1e-8, 1e-9}) {
    Config c = SmoothProblem();
    c.simulation.solver = Solver::kRosenbrock;
    c.simulation.rtol = tol;
    c.simulation.atol = tol * 1e-2;
    const SimulationResult r = Simulate(FingerSystem(c), c);
    const double err = (r.x.back().segment<3>(0) - ref).norm();
    EXPECT_LT(err, 10 * tol * ref.norm()) << "rtol " << tol;
    logn.push_back(std::log(static_cast<double>(r.stats.steps)));
    loge.push_back(std::log(err));
  }
  const double slope = LeastSquaresSlope(logn, loge);
  RecordProperty("slope", std::to_string(slope));
  EXPECT_GT(-slope, 4.0);
  EXPECT_LT(-slope, 6.5);
}

// The four solvers agree on the bundled-example-like problem with table kinks.
TEST(Solvers, AgreeOnTableInput) {
  Config c = ReferenceConfig(2.0);
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.5, 1.0}, {1.2, 1.0}, {1.4, 0.2}};
  c.simulation.output_dt = 0.01;
  c.simulation.rtol = 1e-10;
  c.simulation.atol = 1e-12;
  c.simulation.step = 1e-4;
  std::vector<SimulationResult> rs;
  for (Solver s : {Solver::kRk45, Solver::kRk4, Solver::kBdf, Solver::kRosenbrock}) {
    c.simulation.solver = s;
    rs.push_back(Simulate(FingerSystem(c), c));
  }
  EXPECT_EQ(rs[0].stats.segments, 4);
  EXPECT_EQ(rs[3].stats.segments, 4);
  for (std::size_t k = 0; k < rs[0].t.size(); ++k) {
    EXPECT_LT((rs[0].x[k].head<6>() - rs[1].x[k].head<6>()).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((rs[0].x[k].head<6>() - rs[2].x[k].head<6>()).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT((rs[0].x[k].head<6>() - rs[3].x[k].head<6>()).cwiseAbs().maxCoeff(), 1e-8);
  }
}

// The rk45 statistics add up: Dormand-Prince is FSAL, so every tried step (accepted or
// rejected) costs 6 evaluations plus one to start each segment. This proves the rejection
// counter of the step-size controller; a run where stability limits the step (the fast mode
// of the reference finger) must reject some steps, and only a few (the PI controller).
TEST(Solvers, Rk45StatisticsAddUp) {
  Config c = ReferenceConfig(3.0);
  c.simulation.solver = Solver::kRk45;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.5, 1.0}, {1.2, 1.0}, {1.4, 0.2}};
  const SimulationResult r = Simulate(FingerSystem(c), c);
  EXPECT_EQ(r.stats.rhs_evals, 6 * (r.stats.steps + r.stats.rejected) + r.stats.segments);
  EXPECT_GT(r.stats.rejected, 0);
  EXPECT_LT(r.stats.rejected, r.stats.steps / 20);
}

// The rosenbrock statistics add up: Rodas5P has 8 stages, the first at f(t0, x0), which each
// accepted step evaluates once with its Jacobian; every attempt (accepted or rejected) adds 7
// stages and one decomposition; the initial-step algorithm adds one evaluation.
TEST(Solvers, RosenbrockStatisticsAddUp) {
  Config c = ReferenceConfig(3.0);
  c.simulation.solver = Solver::kRosenbrock;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.5, 1.0}, {1.2, 1.0}, {1.4, 0.2}};
  const SimulationResult r = Simulate(FingerSystem(c), c);
  const SolverStats& s = r.stats;
  EXPECT_EQ(s.rhs_evals, s.steps + 7 * (s.steps + s.rejected) + 1);
  EXPECT_EQ(s.jac_evals, s.steps);
  EXPECT_EQ(s.decompositions, s.steps + s.rejected);
  EXPECT_EQ(s.segments, 4);
  EXPECT_GT(s.rejected, 0);
  EXPECT_LT(s.rejected, s.steps / 5);
}

// simulation.max_steps stops a run of every solver with exit code 3 (SimulationError): a run
// that needs N steps stops with a budget of N - 1 and finishes with a budget of N.
TEST(StepBudget, EverySolverStopsAtMaxSteps) {
  for (const Solver solver : {Solver::kRk45, Solver::kRk4, Solver::kBdf, Solver::kRosenbrock}) {
    SCOPED_TRACE(static_cast<int>(solver));
    Config c = ReferenceConfig(0.5);
    c.simulation.solver = solver;
    const long need = Simulate(FingerSystem(c), c).stats.steps;
    ASSERT_GT(need, 200);
    c.simulation.max_steps = static_cast<double>(need);
    EXPECT_NO_THROW(Simulate(FingerSystem(c), c));
    c.simulation.max_steps = static_cast<double>(need - 1);
    try {
      Simulate(FingerSystem(c), c);
      FAIL() << "expected a SimulationError";
    } catch (const SimulationError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(fmt::format("needed more than {:.3g} steps (simulation.max_steps",
                                     c.simulation.max_steps)),
                std::string::npos)
          << msg;
    }
  }
}

// The work budget (simulation.max_work) against the issue-26 reproducer: the grasp example with
// a linear contact of 1e9 N/m stalled rosenbrock at steps of 1.5e-9 s and exited 3 after about
// 3 min (2e7 steps). The stall detector stops it within its budget, early, saying when and why;
// every assertion is on counters (the work is a count), none on time.
Config StiffGrasp(Solver solver) {
  Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/grasp_cylinder_1W.toml");
  c.contact.stiffness = 1e9;
  c.contact.exponent = 1.0;
  c.simulation.solver = solver;
  return c;
}

TEST(WorkBudget, TheStiffGraspStallsAndStopsEarlyWithinItsBudget) {
  const Config c = StiffGrasp(Solver::kRosenbrock);
  const FingerSystem sys(c);
  SimulationResult r;
  try {
    SimulateInto(sys, c, r);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.reason(), SimulationError::Reason::kWorkBudget);
    // when (the contact begins at about 2.95 s), why, and how to go on
    EXPECT_NE(msg.find("t = 3.00"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rosenbrock stalled: its last 50000 steps"), std::string::npos) << msg;
    EXPECT_NE(msg.find("simulation.max_work = 15"), std::string::npos) << msg;
    EXPECT_NE(msg.find("raise simulation.max_work"), std::string::npos) << msg;
    EXPECT_NE(msg.find("contact"), std::string::npos) << msg;
  }
  // stopped early: a small part of the budget, far fewer steps than max_steps
  EXPECT_GT(r.stats.work, 0.0);
  EXPECT_LT(r.stats.work, 0.25 * c.simulation.max_work);
  EXPECT_LT(r.stats.steps, 200000);
  EXPECT_GT(r.stats.events, 0);
  // what it counts: every step, right-hand side and Jacobian costs something
  EXPECT_GE(r.stats.rhs_evals, 7 * r.stats.steps);
  EXPECT_EQ(r.stats.jac_evals, r.stats.steps);
  EXPECT_GT(r.stats.event_samples, 0);
  EXPECT_GT(r.stats.event_values, 0);
}

// every solver stops at simulation.max_work (lowered here so that the test is quick): the work
// counted when it stops has just passed the budget, by at most one step's work
TEST(WorkBudget, EverySolverStopsAtMaxWork) {
  for (const Solver solver : {Solver::kRosenbrock, Solver::kBdf, Solver::kRk45}) {
    SCOPED_TRACE(SolverName(solver));
    Config c = StiffGrasp(solver);
    c.simulation.max_work = 0.2;
    const FingerSystem sys(c);
    SimulationResult r;
    try {
      SimulateInto(sys, c, r);
      FAIL() << "expected a SimulationError";
    } catch (const SimulationError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.reason(), SimulationError::Reason::kWorkBudget);
      EXPECT_NE(msg.find("simulation.max_work = 0.2"), std::string::npos) << msg;
      EXPECT_NE(msg.find("raise simulation.max_work"), std::string::npos) << msg;
    }
    const double per_step = r.stats.work / static_cast<double>(r.stats.steps);
    EXPECT_LE(r.stats.work, c.simulation.max_work + 100 * per_step);
    EXPECT_GT(r.stats.steps, 1000);
    // the same run stops at the same step and counts the same work (a count, not a clock)
    SimulationResult again;
    EXPECT_THROW(SimulateInto(sys, c, again), SimulationError);
    EXPECT_EQ(again.stats.steps, r.stats.steps);
    EXPECT_EQ(again.stats.work, r.stats.work);
  }
}

// the runs tcpfinger is for never come near the budget: the 13 finger cases with every solver
// (under 2 % of it) and the bundled examples with their own (under 15 %; their goldens are
// bit-identical with the budget)
TEST(WorkBudget, NormalRunsStayFarBelowIt) {
  for (const testing::FingerCase& fc : testing::FingerCases())
    for (const Solver solver : {Solver::kRosenbrock, Solver::kBdf, Solver::kRk45}) {
      SCOPED_TRACE(fc.name + " " + SolverName(solver));
      Config c = fc.config;
      c.simulation.solver = solver;
      const SimulationResult r = Simulate(FingerSystem(c), c);
      EXPECT_GT(r.stats.work, 0.0);
      EXPECT_LT(r.stats.work, 0.02 * c.simulation.max_work);
    }
  for (const char* name :
       {"antagonist_pair", "control_sine", "control_step", "geometry_strain_table",
        "grasp_cylinder_1W", "power_1.0W", "reference_finger_fis", "tendon_per_joint"}) {
    SCOPED_TRACE(name);
    const Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/" + name + ".toml");
    const SimulationResult r = Simulate(FingerSystem(c), c);
    EXPECT_FALSE(r.stopped_early);
    // the costliest, grasp_cylinder_1W (20 s of contact at 1 kHz), counts about 1.5
    EXPECT_LT(r.stats.work, 0.15 * c.simulation.max_work);
  }
}

// UnusedConfigValue (the --set "has no effect" warning) against the truth: for nine configs
// (force table, thermal power step, transfer function under a voltage sine, the same with
// numerator/denominator under a current sine, temperature PWM, isometric, bdf, the thermal step
// with rosenbrock, rk4 from equilibrium),
// every numeric path it calls unused leaves the whole output table
// unchanged, bit for bit, when its value changes by 7 %; and a few paths it calls used do
// change it (the check is not vacuous).
TEST(UnusedConfigValue, UnusedValuesDoNotChangeTheRun) {
  std::vector<Config> configs;
  Config c = ReferenceConfig(0.05);
  c.simulation.output_dt = 0.005;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.02, 1.0}, {0.05, 0.5}};
  configs.push_back(c);
  c = ReferenceConfig(0.05);
  c.simulation.output_dt = 0.005;
  c.actuators[0].input.quantity = Quantity::kPower;
  c.actuators[0].muscle.model = MuscleKind::kThermal;
  c.actuators[0].input.profile.kind = ProfileKind::kStep;
  c.actuators[0].input.profile.value = 1.0;
  c.actuators[0].input.profile.t0 = 0.01;
  c.actuators[0].input.profile.t1 = 0.04;
  configs.push_back(c);
  Config tf = c;
  tf.actuators[0].input.quantity = Quantity::kVoltage;
  tf.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  tf.actuators[0].muscle.resistance = 5.0;
  tf.actuators[0].muscle.dead_time = 0.002;
  tf.actuators[0].input.profile.kind = ProfileKind::kSine;
  tf.actuators[0].input.profile.amplitude = 1.0;
  tf.actuators[0].input.profile.offset = 1.5;
  tf.actuators[0].input.profile.frequency = 20.0;
  configs.push_back(tf);
  Config temp = c;
  temp.actuators[0].input.quantity = Quantity::kTemperature;
  temp.actuators[0].input.profile.kind = ProfileKind::kPwm;
  temp.actuators[0].input.profile.amplitude = 60.0;
  temp.actuators[0].input.profile.before = 25.0;
  temp.actuators[0].input.profile.period = 0.02;
  temp.actuators[0].input.profile.duty = 0.5;
  configs.push_back(temp);
  Config tf2 = tf;  // numerator/denominator instead of gain/time_constant, current input
  tf2.actuators[0].input.quantity = Quantity::kCurrent;
  tf2.actuators[0].muscle.numerator = {0.05};
  tf2.actuators[0].muscle.denominator = {0.01, 0.2, 1.0};
  configs.push_back(tf2);
  Config iso = configs[1];  // the thermal muscle pulling on a finger held at initial.q
  iso.simulation.isometric = true;
  configs.push_back(iso);
  Config bdf = configs.front();
  bdf.simulation.solver = Solver::kBdf;
  configs.push_back(bdf);
  Config rosenbrock = configs[1];
  rosenbrock.simulation.solver = Solver::kRosenbrock;
  configs.push_back(rosenbrock);
  Config rk4 = ReferenceConfig(0.05);
  rk4.simulation.output_dt = 0.005;
  rk4.simulation.solver = Solver::kRk4;
  rk4.initial.equilibrium = true;
  configs.push_back(rk4);

  auto run = [](const Config& cfg) {
    const FingerSystem sys(cfg);
    return ToCsv(MakeTable(sys, Simulate(sys, cfg)));
  };
  int unused = 0, used_changed = 0;
  for (std::size_t k = 0; k < configs.size(); ++k) {
    ASSERT_FALSE(FindViolation(configs[k]).has_value())
        << k << ": " << FindViolation(configs[k])->message;
    const std::string reference = run(configs[k]);
    for (const std::string& path : ConfigValuePaths()) {
      Config changed = configs[k];
      const double v = GetConfigValue(changed, path);
      if (!std::isfinite(v)) continue;
      SetConfigValue(changed, path, v == 0.0 ? 0.01 : v * 1.07);
      if (FindViolation(changed)) continue;
      const bool says_unused = UnusedConfigValue(configs[k], path).has_value();
      const std::string out = run(changed);
      if (says_unused) {
        ++unused;
        EXPECT_EQ(out, reference) << "config " << k << ": " << path
                                  << " is called unused but changes the run";
      } else if (out != reference) {
        ++used_changed;
      }
    }
  }
  EXPECT_GT(unused, 50);
  EXPECT_GT(used_changed, 100);
}

// An unstable fixed step blows up; the error says when.
TEST(BlowUp, NonFiniteStateStopsWithTime) {
  Config c = ReferenceConfig(5.0);
  c.simulation.solver = Solver::kRk4;
  c.simulation.step = 0.02;  // far beyond RK4's stability limit for the ~1 ms DIP mode
  c.simulation.output_dt = 0.02;
  try {
    Simulate(FingerSystem(c), c);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  }
}

// The fused forward dynamics equals D^-1 (tau - C q' - phi - c_d q') built from the separate
// term functions (and the diagonal version for the paper model).
TEST(ForwardDynamics, FusedEqualsSeparateTerms) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  // the reference finger, and one with an almost massless fingertip whose D has cond(D) up to
  // ~1e13 (from the scale of its entries; scaled to a unit diagonal it stays well conditioned,
  // which is what the adjugate solve's accuracy follows); the difference to Eigen's LDLT of the
  // separate terms is held to 1e-12 (relative) for both
  Config light = ReferenceConfig();
  light.finger.masses[2] = 1e-10;
  light.finger.inertias[2] = 1e-18;
  light.finger.com[2] = 1e-4;
  double worst_cond = 0.0;
  for (Config c : {ReferenceConfig(), light}) {
    c.finger.gravity = {1.5, -9.0};
    c.finger.rest_angles = {0.1, 0.2, -0.1};
    const FingerModel m(c.finger, c.actuators[0].tendon);
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d q(u(rng), u(rng), u(rng)), qd(u(rng), u(rng), u(rng)),
          tau(1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng));
      const Eigen::Matrix3d D = CalcMassMatrix(m, q);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(D);
      const double cond = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
      worst_cond = std::max(worst_cond, cond);
      const Eigen::Vector3d rhs = tau - CalcPotentialGradient(m, q) - CalcDampingTorques(m, qd);
      const Eigen::Vector3d full = D.ldlt().solve(rhs - CalcCoriolisTorques(m, q, qd));
      const Eigen::Vector3d paper = rhs.cwiseQuotient(D.diagonal());
      EXPECT_LT((CalcForwardDynamics(m, ModelKind::kFull, q, qd, tau) - full).norm(),
                1e-12 * full.norm())
          << "cond " << cond;
      EXPECT_LT((CalcForwardDynamics(m, ModelKind::kPaper, q, qd, tau) - paper).norm(),
                1e-15 * paper.norm());
    }
  }
  EXPECT_GT(worst_cond, 1e7) << worst_cond;  // the light finger is ill conditioned
}

// the chirp profile (a linear frequency sweep) against its closed form
// u(t) = offset + A sin(phase + 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T))), tau = t - t0, T = t1 - t0
TEST(Chirp, ProfileIsItsClosedFormWithBreakpointsOnlyAtItsEnds) {
  Profile p;
  p.kind = ProfileKind::kChirp;
  p.amplitude = 0.7;
  p.offset = 1.1;
  p.phase = 0.3;
  p.frequency = 0.5;
  p.frequency_end = 12.0;
  p.t0 = 0.25;
  p.t1 = 3.25;
  p.before = 0.2;
  const InputSignal u(p);
  const double pi = std::numbers::pi, T = p.t1 - p.t0;
  auto closed = [&](double t) {
    if (t < p.t0 || t >= p.t1) return p.before;
    const double tau = t - p.t0;
    return p.offset + p.amplitude * std::sin(p.phase + 2 * pi *
                                                           (p.frequency * tau +
                                                            (p.frequency_end - p.frequency) * tau *
                                                                tau / (2 * T)));
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> when(0.0, 4.0);
  for (int i = 0; i < 2000; ++i) {
    const double t = when(rng);
    // the phase reaches 2 pi (f0 + f1) T / 2 = 116 rad: a few ulps of it
    EXPECT_NEAR(u(t), closed(t), 1e-13 * 128) << "t = " << t;
    // du/dt against a central difference of the closed form (away from the ends)
    if (t > p.t0 + 1e-3 && t < p.t1 - 1e-3) {
      const double h = 1e-6;
      EXPECT_NEAR(u.PieceAt(t).Derivative(t), (closed(t + h) - closed(t - h)) / (2 * h), 1e-6 * 60)
          << t;
    }
  }
  // the instantaneous frequency is f0 at t0 and f1 at t1
  const PieceShape piece = u.PieceAt(p.t0);
  EXPECT_NEAR(piece.omega / (2 * pi), p.frequency, 1e-15);
  EXPECT_NEAR((piece.omega + piece.rate * T) / (2 * pi), p.frequency_end, 1e-12);
  // smooth inside: the only breakpoints are t0 and t1
  EXPECT_EQ(u.Breakpoints(0.0, 10.0), (std::vector<double>{p.t0, p.t1}));
  // equal frequencies give the plain sine, bit for bit
  Profile same = p;
  same.frequency_end = same.frequency;
  Profile sine = p;
  sine.kind = ProfileKind::kSine;
  for (double t : {0.3, 1.0, 2.9}) EXPECT_EQ(InputSignal(same)(t), InputSignal(sine)(t));
}

TEST(Chirp, AForceChirpDrivesTheFingerAndReadsFromToml) {
  const std::string toml = R"(
[input]
type = "chirp"
amplitude = 0.4
offset = 0.5
frequency = 1.0
frequency_end = 20.0
t0 = 0.1
t1 = 1.1
[simulation]
duration = 1.2
output_dt = 0.002
)";
  const Config c = ParseConfig(toml, "chirp.toml");
  // the record reads back to itself
  EXPECT_EQ(ToToml(ParseConfig(ToToml(c), "record.toml")), ToToml(c));
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const Column& f = *tab.Find("F");
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double t = r.t[i], tau = t - 0.1;
    const double want =
        t < 0.1 || t >= 1.1
            ? 0.0
            : 0.5 + 0.4 * std::sin(2 * std::numbers::pi * (tau + 19.0 * tau * tau / 2.0));
    EXPECT_NEAR(f.values[i], want, 1e-12) << t;
  }
  // the finger follows the sweep: it moves while the force varies
  EXPECT_GT(tab.Find("q3")->values[300] - tab.Find("q3")->values[0], 0.01);
  // a chirp needs its end time; sine keys and chirp keys are told apart
  std::string no_t1 = toml;
  no_t1.erase(no_t1.find("t1 = 1.1"), 8);
  EXPECT_THROW(
      {
        try {
          ParseConfig(no_t1, "chirp.toml");
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("input.t1: expected the chirp's end time"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);
  std::string sine = toml;
  sine.replace(sine.find("\"chirp\""), 7, "\"sine\"");
  EXPECT_THROW(
      {
        try {
          ParseConfig(sine, "sine.toml");
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find(
                        "input.frequency_end: does not apply to input type \"sine\""),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);
}

}  // namespace
}  // namespace tcpfinger

namespace tcpfinger {
namespace {

using testing::ReferenceConfig;

using testing::FingerCase;
using testing::FingerCases;

// The largest difference between two runs over all samples and states, each state scaled by
// its largest magnitude in the reference run (at least 1).
double ScaledDifference(const SimulationResult& a, const SimulationResult& ref, int n) {
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    double scale = 1.0;
    for (const State& x : ref.x) scale = std::max(scale, std::abs(x[i]));
    for (std::size_t k = 0; k < ref.x.size(); ++k)
      worst = std::max(worst, std::abs(a.x[k][i] - ref.x[k][i]) / scale);
  }
  return worst;
}

// The Rosenbrock solver against rk45 and CVODE on every case at tight tolerances: all states
// (angles, rates, energy integrals, muscle states) at every sample.
TEST(Solvers, RosenbrockAgreesWithRk45AndCvodeOnEveryFingerCase) {
  bool saw_slack = false;
  for (const FingerCase& fc : FingerCases()) {
    SCOPED_TRACE(fc.name);
    ASSERT_FALSE(FindViolation(fc.config).has_value()) << FindViolation(fc.config)->message;
    const FingerSystem sys(fc.config);
    auto run = [&](Solver s, double rtol) {
      Config c = fc.config;
      c.simulation.solver = s;
      c.simulation.rtol = rtol;
      c.simulation.atol = rtol * 1e-2;
      return Simulate(sys, c);
    };
    const SimulationResult rk45 = run(Solver::kRk45, 1e-12);
    const SimulationResult rb = run(Solver::kRosenbrock, 1e-10);
    const SimulationResult bdf = run(Solver::kBdf, 1e-10);
    ASSERT_EQ(rb.x.size(), rk45.x.size());
    const double d_rk45 = ScaledDifference(rb, rk45, sys.size());
    const double d_bdf = ScaledDifference(rb, bdf, sys.size());
    EXPECT_LT(d_rk45, 1e-8);
    EXPECT_LT(d_bdf, 1e-6);
    EXPECT_EQ(rb.stats.segments, rk45.stats.segments);
    RecordProperty(fc.name, testing::Sci(d_rk45) + " / " + testing::Sci(d_bdf));
    for (std::size_t k = 0; k < rb.x.size(); ++k)
      saw_slack = saw_slack || sys.Evaluate(rb.t[k], rb.x[k]).actuators[0].slack;
  }
  EXPECT_TRUE(saw_slack);
}

}  // namespace
}  // namespace tcpfinger
