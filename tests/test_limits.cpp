// Joint limits (model/limits.hpp, issue 12), against independent truth: hard stops that hold
// within 1e-9 rad for every solver under 20 N of tendon force; their reaction torques equal the
// static balance phi(q) - tau of a finger resting on them; a ramped-down force releases the first
// joint where the static balance crosses zero (predicted in closed form); the impact law against
// a second algorithm (the momentum balance and the restitution law solved as one linear system),
// at t = 0 for two joints at once and for the DIP alone while the others move; bounces with
// restitution 0.5 whose losses sum to E_impact; the energy audit W_tendon - E_damp - E_impact =
// E_mech(t) - E_mech(0); the locked system's Jacobian against numeric derivatives; compliant
// stops at their static balance; limits never reached change no state bit; bad limits refused.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "../src/model/limits.hpp"
#include "model_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReferenceConfig;

const std::vector<Solver> kSolvers = {Solver::kRk45, Solver::kRk4, Solver::kBdf,
                                      Solver::kRosenbrock};

const std::vector<Eigen::Vector2d> kLimits = {{-0.3, 0.6}, {0.0, 0.8}, {0.0, 0.7}};

Config Limited(Solver s, double duration, double force) {
  Config c = ReferenceConfig(duration);
  c.actuators[0].input.profile.value = force;
  c.finger.joint_limits = kLimits;
  c.simulation.solver = s;
  c.simulation.output_dt = 1e-3;
  return c;
}

double Column(const Table& t, const std::string& name, std::size_t i) {
  const tcpfinger::Column* c = t.Find(name);
  EXPECT_NE(c, nullptr) << name;
  return c ? c->values[i] : std::nan("");
}

// the worst excursion past any limit over every sample, rad (<= 0 inside)
double WorstPenetration(const SimulationResult& r,
                        const std::vector<Eigen::Vector2d>& limits = kLimits) {
  double worst = -1e300;
  for (const State& x : r.x)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2d& lim = limits[static_cast<std::size_t>(j)];
      worst = std::max({worst, x[idx::kQ + j] - lim[1], lim[0] - x[idx::kQ + j]});
    }
  return worst;
}

TEST(HardStops, HoldUnderTwentyNewtonsForEverySolverAndBalanceStatically) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    const Config c = Limited(s, 1.0, 20.0);
    ASSERT_FALSE(FindViolation(c).has_value());
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    ASSERT_EQ(r.modes.size(), r.t.size());
    EXPECT_LE(WorstPenetration(r), 1e-9);
    EXPECT_GE(r.stats.events, 3);  // each joint hits its upper stop
    // at the end every joint rests on its upper stop, exactly
    const State& x = r.x.back();
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(r.modes.back().stop[static_cast<std::size_t>(j)], 1) << j;
      EXPECT_EQ(x[idx::kQ + j], kLimits[static_cast<std::size_t>(j)][1]) << j;
      EXPECT_EQ(x[idx::kQd + j], 0.0) << j;
    }
    // the reaction torques from the CSV columns: D 0 = tau - phi(q) + lambda, so lambda = phi - F r
    const Table t = MakeTable(sys, r);
    const std::size_t n = r.t.size() - 1;
    const Eigen::Vector3d q(Column(t, "q1", n), Column(t, "q2", n), Column(t, "q3", n));
    const double F = Column(t, "F", n);
    const Eigen::Vector3d expected =
        CalcPotentialGradient(sys.finger(), q) - F * sys.finger().moment_arms();
    for (int j = 0; j < 3; ++j) {
      const double got = Column(t, fmt::format("stop_tau{}", j + 1), n);
      EXPECT_NEAR(got, expected[j], 1e-12 * std::abs(expected[j]) + 1e-15) << j;
      EXPECT_LT(got, 0.0) << j;  // an upper stop pushes down
    }
    // the energy audit: W_tendon - E_damp - E_impact = E_mech(t) - E_mech(0)
    const double audit = Column(t, "W_tendon", n) - Column(t, "E_damp", n) -
                         Column(t, "E_impact", n) -
                         (Column(t, "E_mech", n) - Column(t, "E_mech", 0));
    EXPECT_GT(Column(t, "E_impact", n), 0.0);
    EXPECT_LT(std::abs(audit), 1e-5 * Column(t, "W_tendon", n)) << audit;
    RecordProperty(std::string("penetration_") + SolverName(s), testing::Sci(WorstPenetration(r)));
  }
}

TEST(HardStops, RampedDownForceReleasesWhereTheStaticBalanceCrossesZero) {
  // 20 N until 0.3 s, then linearly to 0 at 0.7 s: the three joints rest on their upper stops
  // (static) until the first push F r_j - phi_j(q_hi) reaches zero, at F_j = phi_j / r_j
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    Config c = Limited(s, 0.8, 20.0);
    c.actuators[0].input.profile.kind = ProfileKind::kTable;
    c.actuators[0].input.profile.points = {{0.0, 20.0}, {0.3, 20.0}, {0.7, 0.0}};
    const FingerSystem sys(c);
    const Eigen::Vector3d q_hi(kLimits[0][1], kLimits[1][1], kLimits[2][1]);
    const Eigen::Vector3d phi = CalcPotentialGradient(sys.finger(), q_hi);
    const Eigen::Vector3d r_arm = sys.finger().moment_arms();
    int first = 0;
    for (int j = 1; j < 3; ++j)
      if (phi[j] / r_arm[j] > phi[first] / r_arm[first]) first = j;
    const double F_release = phi[first] / r_arm[first];
    ASSERT_GT(F_release, 0.0);
    ASSERT_LT(F_release, 20.0);
    const double t_release = 0.3 + 0.4 * (20.0 - F_release) / 20.0;
    std::vector<double> times;
    for (int k = 0; k <= 60; ++k) times.push_back(0.01 * k);
    for (double d : {-1e-7, 1e-7}) times.push_back(t_release + d);
    times.push_back(0.8);
    std::sort(times.begin(), times.end());
    const SimulationResult r = Simulate(sys, StartState(sys, c), c.simulation, times);
    EXPECT_LE(WorstPenetration(r), 1e-9);
    std::size_t before = 0;
    while (r.t[before] < t_release - 2e-7) ++before;
    ASSERT_NEAR(r.t[before], t_release - 1e-7, 1e-12);
    const Mode& m0 = r.modes[before];
    const Mode& m1 = r.modes[before + 1];
    EXPECT_EQ(m0.stop[static_cast<std::size_t>(first)], 1);
    EXPECT_EQ(m1.stop[static_cast<std::size_t>(first)], 0);
    for (int j = 0; j < 3; ++j)
      if (j != first) {
        EXPECT_EQ(m1.stop[static_cast<std::size_t>(j)], 1) << j;
      }
    // the reaction torque there, from the run's own signals, is near zero and crosses it
    const Signals s0 = sys.Evaluate(r.t[before], r.x[before], m0);
    EXPECT_LT(s0.stop_tau[first], 0.0);
    EXPECT_LT(std::abs(s0.stop_tau[first]), 1e-7 * 20.0 / 0.4 * r_arm[first] * 1.01);
    RecordProperty(std::string("t_release_") + SolverName(s), testing::Sci(t_release));
  }
}

// the impact by a second algorithm: the momenta of the unconstrained directions are kept
// (D dq+ = D dq- + J^T p) and the restitution law J dq+ = -e J dq-, one linear system
Eigen::Vector3d ImpactBySaddlePoint(const Eigen::Matrix3d& D, const Eigen::Vector3d& dq,
                                    const std::vector<int>& rows, double e) {
  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 + m, 3 + m);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(3 + m);
  A.topLeftCorner(3, 3) = D;
  b.head(3) = D * dq;
  for (int i = 0; i < m; ++i) {
    A(rows[static_cast<std::size_t>(i)], 3 + i) = -1.0;
    A(3 + i, rows[static_cast<std::size_t>(i)]) = 1.0;
    b[3 + i] = -e * dq[rows[static_cast<std::size_t>(i)]];
  }
  return A.fullPivLu().solve(b).head(3);
}

TEST(HardStops, ImpactLawMatchesTheMomentumBalance) {
  const Config c = ReferenceConfig();
  const FingerModel model(c.finger, c.actuators[0].tendon);
  const Eigen::Vector3d q(0.2, 0.5, 0.4), dq(1.5, 2.0, 3.0);
  const Eigen::Matrix3d D = CalcMassMatrix(model, q);
  for (double e : {0.0, 0.5, 1.0})
    for (const std::vector<int>& rows : std::vector<std::vector<int>>{{2}, {1, 2}, {0, 1, 2}}) {
      std::array<bool, 3> mask{};
      for (int j : rows) mask[static_cast<std::size_t>(j)] = true;
      const ImpactResult imp = CalcImpact(model, q, dq, mask, e);
      const Eigen::Vector3d truth = ImpactBySaddlePoint(D, dq, rows, e);
      EXPECT_LT((imp.dq - truth).norm(), 1e-12 * dq.norm()) << e << " " << rows.size();
      const double lost = 0.5 * dq.dot(D * dq) - 0.5 * truth.dot(D * truth);
      EXPECT_NEAR(imp.energy_lost, lost, 1e-12 * 0.5 * dq.dot(D * dq));
      if (e == 1.0) {
        EXPECT_NEAR(imp.energy_lost, 0.0, 1e-14);
      }
    }
}

// a run that starts on the stops with q' into them: the impact at t = 0 through the driver
void ExpectImpactAtStart(Solver s, const Eigen::Vector3d& q0, const Eigen::Vector3d& dq0,
                         const std::vector<int>& rows, double e) {
  Config c = Limited(s, 0.01, 20.0);  // the stops then push (a plastic impact locks)
  c.finger.restitution = e;
  c.initial.q = q0;
  c.initial.dq = dq0;
  ASSERT_FALSE(FindViolation(c).has_value()) << FindViolation(c)->message;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Eigen::Matrix3d D = CalcMassMatrix(sys.finger(), q0);
  const Eigen::Vector3d truth = ImpactBySaddlePoint(D, dq0, rows, e);
  const Eigen::Vector3d got = r.x.front().segment<3>(idx::kQd);
  EXPECT_LT((got - truth).norm(), 1e-12 * dq0.norm())
      << got.transpose() << " vs " << truth.transpose();
  const double lost = 0.5 * dq0.dot(D * dq0) - 0.5 * truth.dot(D * truth);
  EXPECT_NEAR(r.modes.front().impact_energy, lost, 1e-12 * 0.5 * dq0.dot(D * dq0));
  EXPECT_LE(WorstPenetration(r), 1e-9);
  for (int j : rows)
    EXPECT_EQ(r.modes.front().stop[static_cast<std::size_t>(j)] != 0, e == 0.0) << j;
}

TEST(HardStops, TwoJointsHitAtOnceAndTheDipAloneWhileTheOthersMove) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    // PIP and DIP on their upper stops, moving into them (the MCP moves inside its range)
    ExpectImpactAtStart(s, {0.1, 0.8, 0.7}, {0.5, 2.0, 3.0}, {1, 2}, 0.0);
    ExpectImpactAtStart(s, {0.1, 0.8, 0.7}, {0.5, 2.0, 3.0}, {1, 2}, 0.5);
    // only the DIP on its stop; MCP and PIP move
    ExpectImpactAtStart(s, {0.1, 0.3, 0.7}, {1.0, -2.0, 3.0}, {2}, 0.0);
    ExpectImpactAtStart(s, {0.1, 0.3, 0.0}, {1.0, -2.0, -3.0}, {2}, 0.5);
  }
}

// records the state after each DIP stop impact (the model's events come first, so x is after
// the velocity jump)
class DipBounces final : public Event {
 public:
  explicit DipBounces(const Eigen::Vector2d& range) : range_(range) {}
  double Value(double, const State& x) const override {
    return std::min(range_[1] - x[idx::kQ + 2], x[idx::kQ + 2] - range_[0]) +
           kStopContactTolerance;  // as the model's
  }
  EventDirection direction() const override { return EventDirection::kFalling; }
  EventOutcome Apply(double t, State& x) override {
    times.push_back(t);
    after.push_back(x);
    return {EventAction::kContinue, ""};
  }
  std::vector<double> times;
  std::vector<State> after;

 private:
  Eigen::Vector2d range_;
};

TEST(HardStops, BouncesWithRestitutionLoseThePredictedEnergy) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    Config c = Limited(s, 0.4, 0.0);
    c.finger.restitution = 0.5;
    c.finger.damping = {0.0, 0.0, 0.0};
    c.finger.joint_limits = {{-3.0, 3.0}, {-3.0, 3.0}, kLimits[2]};  // only the DIP reaches a stop
    c.initial.q = {0.0, 0.3, 0.3};
    c.initial.dq = {0.0, 0.0, 30.0};
    c.simulation.rtol = 1e-10;
    c.simulation.atol = 1e-12;
    c.simulation.step = 1e-5;
    const FingerSystem sys(c);
    DipBounces probe(kLimits[2]);
    Event* extra[] = {&probe};
    const SimulationResult r =
        Simulate(sys, StartState(sys, c), c.simulation, OutputTimes(0.4, 1e-3), extra);
    EXPECT_LE(WorstPenetration(r, c.finger.joint_limits), 1e-9);
    ASSERT_GE(probe.after.size(), 2u);
    // each bounce: from the state after it, the state before (D dq- = D dq+ - p e3, dq-_3 = -dq+_3
    // / e) and the energy lost; a plastic one (the DIP stays) is left out of the sum only if it
    // lost nothing the prefix sums of the predicted losses over the bounces (a plastic impact ends
    // them)
    std::vector<double> predicted{0.0};
    for (const State& x : probe.after) {
      const Eigen::Vector3d q = x.segment<3>(idx::kQ), dqp = x.segment<3>(idx::kQd);
      if (dqp[2] == 0.0) break;  // plastic: the approach speed or the bounce too small
      const Eigen::Matrix3d D = CalcMassMatrix(sys.finger(), q);
      Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
      Eigen::Vector4d b;
      A.topLeftCorner<3, 3>() = D;
      A(2, 3) = 1.0;
      A(3, 2) = 1.0;
      b.head<3>() = D * dqp;
      b[3] = -dqp[2] / 0.5;
      const Eigen::Vector3d dqm = A.fullPivLu().solve(b).head<3>();
      predicted.push_back(predicted.back() + 0.5 * dqm.dot(D * dqm) - 0.5 * dqp.dot(D * dqp));
    }
    const std::size_t bounces = predicted.size() - 1;
    ASSERT_GE(bounces, 2u);
    // E_impact at every sample after n <= bounces impacts is the n-th prefix sum
    int compared = 0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      const auto nb = static_cast<std::size_t>(
          std::upper_bound(probe.times.begin(), probe.times.end(), r.t[k]) - probe.times.begin());
      if (nb > bounces) break;
      EXPECT_NEAR(r.modes[k].impact_energy, predicted[nb], 1e-9 * predicted.back()) << r.t[k];
      compared += nb > 0 ? 1 : 0;
    }
    EXPECT_GT(compared, 10);
    // free swinging, no damping, no tendon work: E_mech(t) - E_mech(0) = -E_impact
    const Table t = MakeTable(sys, r);
    const std::size_t n = r.t.size() - 1;
    const double audit = Column(t, "E_mech", n) - Column(t, "E_mech", 0) +
                         Column(t, "E_impact", n) - Column(t, "W_tendon", n);
    EXPECT_LT(std::abs(audit), 1e-6 * Column(t, "E_impact", n)) << audit;
    RecordProperty(std::string("bounces_") + SolverName(s), static_cast<int>(bounces));
  }
}

template <class F>
Eigen::VectorXd NumericColumn(const F& f, double h) {
  const Eigen::VectorXd d1 = (f(h) - f(-h)) / (2.0 * h);
  const Eigen::VectorXd d2 = (f(0.5 * h) - f(-0.5 * h)) / h;
  return (4.0 * d2 - d1) / 3.0;
}

TEST(HardStops, LockedAndCompliantJacobiansMatchNumericDerivatives) {
  for (StopKind kind : {StopKind::kHard, StopKind::kCompliant})
    for (ModelKind model : {ModelKind::kFull, ModelKind::kPaper}) {
      Config c = Limited(Solver::kBdf, 1.0, 5.0);
      c.finger.stop = kind;
      c.finger.model = model;
      c.finger.stop_damping = 0.02;
      const FingerSystem sys(c);
      const Piece piece = sys.SegmentPiece(0.0);
      State x = sys.MakeState({0.6, 0.4, 0.7}, {0.0, 0.7, 0.0});
      Mode mode;
      if (kind == StopKind::kHard) {
        mode.stop = {1, 0, 1};
      } else {  // past two stops: MCP and DIP, pushed by the spring-damper
        x[idx::kQ + 0] = 0.61;
        x[idx::kQ + 2] = 0.72;
        x[idx::kQd + 0] = 0.3;
        x[idx::kQd + 2] = -1.5;  // the DIP leaves faster than its spring relaxes: no torque
      }
      const int n = sys.size();
      StateMatrix J;
      State dfdt;
      sys.Jacobian(0.1, x, piece, mode, J, dfdt);
      double worst = 0.0;
      for (int j = 0; j < n; ++j) {
        if (kind == StopKind::kHard &&
            (j == idx::kQ + 0 || j == idx::kQ + 2 || j == idx::kQd + 0 || j == idx::kQd + 2))
          continue;  // the locked joints stay put: their columns are not used
        const double h = 1e-5 * std::max(1.0, std::abs(x[j]));
        const Eigen::VectorXd num = NumericColumn(
            [&](double d) {
              State xp = x, dx;
              xp[j] += d;
              sys.Derivative(0.1, xp, piece, mode, dx);
              return Eigen::VectorXd(dx.head(n));
            },
            h);
        for (int i = 0; i < n; ++i)
          worst = std::max(worst, std::abs(J(i, j) - num[i]) / std::max(1.0, std::abs(num[i])));
      }
      EXPECT_LT(worst, 1e-6) << static_cast<int>(kind) << " " << static_cast<int>(model);
      if (kind == StopKind::kHard) {
        for (int i : {idx::kQ + 0, idx::kQ + 2, idx::kQd + 0, idx::kQd + 2})
          EXPECT_EQ(J.row(i).cwiseAbs().sum(), 0.0) << i;
      }
    }
}

TEST(CompliantStops, SettleAtTheirStaticBalance) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    Config c = Limited(s, 3.0, 20.0);
    c.finger.stop = StopKind::kCompliant;
    c.finger.stop_damping = 0.01;
    c.simulation.output_dt = 1e-2;
    c.simulation.step = 2e-6;  // rk4: the stops' springs are stiff (sqrt(k / I3) = 1.2e4 rad/s)
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    EXPECT_TRUE(r.modes.empty());
    const Table t = MakeTable(sys, r);
    const std::size_t n = r.t.size() - 1;
    const Eigen::Vector3d q(Column(t, "q1", n), Column(t, "q2", n), Column(t, "q3", n));
    const Eigen::Vector3d stop(Column(t, "stop_tau1", n), Column(t, "stop_tau2", n),
                               Column(t, "stop_tau3", n));
    // F r + tau_stop - phi(q) = 0 at rest, and tau_stop = -k d with d the excursion past hi
    const Eigen::Vector3d residual = Column(t, "F", n) * sys.finger().moment_arms() + stop -
                                     CalcPotentialGradient(sys.finger(), q);
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-6 * 0.09) << residual.transpose();
    for (int j = 0; j < 3; ++j) {
      const double d = q[j] - kLimits[static_cast<std::size_t>(j)][1];
      EXPECT_GT(d, 0.0);
      EXPECT_NEAR(stop[j], -c.finger.stop_stiffness * d, 1e-6 * std::abs(stop[j]));
    }
    // the audit with the stops' springs in E_pot and their dampers in E_damp
    const double audit = Column(t, "W_tendon", n) - Column(t, "E_damp", n) -
                         (Column(t, "E_mech", n) - Column(t, "E_mech", 0));
    EXPECT_LT(std::abs(audit), 1e-4 * Column(t, "W_tendon", n)) << audit;
  }
}

TEST(HardStops, LimitsNeverReachedChangeNoStateBit) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    Config free = ReferenceConfig(0.5);
    free.simulation.solver = s;
    Config wide = free;
    wide.finger.joint_limits = {{-3.0, 3.0}, {-3.0, 3.0}, {-3.0, 3.0}};
    const SimulationResult a = Simulate(FingerSystem(free), free);
    const SimulationResult b = Simulate(FingerSystem(wide), wide);
    ASSERT_EQ(a.x.size(), b.x.size());
    for (std::size_t i = 0; i < a.x.size(); ++i) ASSERT_EQ(a.x[i], b.x[i]) << i;
    EXPECT_EQ(b.stats.events, 0);
  }
}

std::string BadLimit(const std::string& limits, const std::string& extra = "") {
  std::string toml = testing::ReferenceToml("0.1");
  toml += "\n";
  // [finger] is the first table of the example: the limits go right under its header
  const std::string header = "[finger]\n";
  const auto at = toml.find(header);
  if (at == std::string::npos) {
    toml = header + "joint_limits = " + limits + "\n" + extra + toml;
  } else {
    toml.insert(at + header.size(), "joint_limits = " + limits + "\n" + extra);
  }
  try {
    ParseConfig(toml, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(HardStops, BadLimitsAreRefusedNamingTheKey) {
  EXPECT_NE(BadLimit("[[0.5, 0.1], [0, 1], [0, 1]]").find("finger.joint_limits[0]"),
            std::string::npos)
      << BadLimit("[[0.5, 0.1], [0, 1], [0, 1]]");
  EXPECT_NE(BadLimit("[[0, 1], [0.2, 0.2], [0, 1]]").find("finger.joint_limits[1]"),
            std::string::npos);
  EXPECT_NE(BadLimit("[[0, 1], [0, 1]]").find("finger.joint_limits"), std::string::npos);
  EXPECT_NE(BadLimit("[[0.1, 1], [0, 1], [0, 1]]").find("initial.q[0]"), std::string::npos)
      << BadLimit("[[0.1, 1], [0, 1], [0, 1]]");
  EXPECT_NE(BadLimit("[[0, 1], [0, 1], [0, 1]]", "restitution = 1.5\n").find("finger.restitution"),
            std::string::npos);
  EXPECT_EQ(BadLimit("[[-0.1, 1], [-0.1, 1], [-0.1, 1]]"), "accepted");
}

// --- issue 26: stops that never chatter, stall or create energy -----------------------------

// the issue's reproducer, as given (every other key at its default)
std::string StopsToml(const std::string& input, const std::string& duration,
                      const std::string& extra_finger = "") {
  return "[finger]\njoint_limits = [[-0.5, 0.2], [0.0, 1.5], [0.0, 1.5]]\n" + extra_finger +
         "[input]\nquantity = \"force\"\n" + input + "[simulation]\nduration = " + duration +
         "\noutput_dt = 0.01\n";
}
const std::vector<Eigen::Vector2d> kIssueLimits = {{-0.5, 0.2}, {0.0, 1.5}, {0.0, 1.5}};

TEST(HardStops, TenNewtonsRestOnThreeStopsAtFullStepForEverySolver) {
  // 0.1 s took more than 40 s (rk45: 3.4e6 steps, 99.9 % rejected): the MCP and the DIP knocked
  // each other off their stops ever more weakly, for ever. Now a few impacts, then the three
  // joints locked, for 1 s too (which exited 3, too stiff, after 4.5 min)
  for (const std::string duration : {"0.1", "1"})
    for (Solver s : kSolvers) {
      SCOPED_TRACE(std::string(SolverName(s)) + " " + duration + " s");
      Config c = ParseConfig(StopsToml("type = \"constant\"\nvalue = 10.0\n", duration), "c.toml");
      c.simulation.solver = s;
      const FingerSystem sys(c);
      const SimulationResult r = Simulate(sys, c);
      EXPECT_LE(WorstPenetration(r, kIssueLimits), 1e-12);
      EXPECT_LE(r.stats.events, 40);
      EXPECT_LE(r.stats.steps, s == Solver::kRk4 ? 10100 : 1000);
      EXPECT_LE(r.stats.rejected, 100);
      // every joint locked on its upper stop, exactly, at the end
      const State& x = r.x.back();
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(r.modes.back().stop[static_cast<std::size_t>(j)], 1) << j;
        EXPECT_EQ(x[idx::kQ + j], kIssueLimits[static_cast<std::size_t>(j)][1]) << j;
        EXPECT_EQ(x[idx::kQd + j], 0.0) << j;
      }
      // the reaction torques against the static balance lambda = phi(q) - F r, computed here
      // from the model's potential and the moment arms
      const Table t = MakeTable(sys, r);
      const std::size_t n = r.t.size() - 1;
      const Eigen::Vector3d q(0.2, 1.5, 1.5);
      const Eigen::Vector3d expected =
          CalcPotentialGradient(sys.finger(), q) - 10.0 * sys.finger().moment_arms();
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(Column(t, fmt::format("stop_tau{}", j + 1), n), expected[j],
                    1e-12 * std::abs(expected[j]))
            << j;
      const double audit = Column(t, "W_tendon", n) - Column(t, "E_damp", n) -
                           Column(t, "E_impact", n) -
                           (Column(t, "E_mech", n) - Column(t, "E_mech", 0));
      EXPECT_LT(std::abs(audit), 1e-6 * Column(t, "W_tendon", n)) << audit;
      RecordProperty(std::string("steps_") + SolverName(s) + "_" + duration,
                     static_cast<int>(r.stats.steps));
      RecordProperty(std::string("events_") + SolverName(s) + "_" + duration,
                     static_cast<int>(r.stats.events));
    }
}

TEST(HardStops, WeakerForcesTakeTheStopsInBoundedSteps) {
  // 2 N took 346,625 steps (344,382 rejected), 5 N 22 s; restitution 0 to 0.9 alike
  for (double force : {2.0, 5.0})
    for (double e : {0.0, 0.5, 0.9})
      for (Solver s : {Solver::kRosenbrock, Solver::kBdf, Solver::kRk45}) {
        SCOPED_TRACE(fmt::format("{} N, e = {}, {}", force, e, SolverName(s)));
        Config c = ParseConfig(StopsToml(fmt::format("type = \"constant\"\nvalue = {}\n", force),
                                         "0.1", fmt::format("restitution = {}\n", e)),
                               "c.toml");
        c.simulation.solver = s;
        const FingerSystem sys(c);
        const SimulationResult r = Simulate(sys, c);
        EXPECT_LE(WorstPenetration(r, kIssueLimits), 1e-12);
        EXPECT_LE(r.stats.events, 600);
        EXPECT_LE(r.stats.steps, 15000);
        double last = 0.0;
        for (const Mode& m : r.modes) {
          EXPECT_GE(m.impact_energy, last);
          last = m.impact_energy;
        }
      }
}

TEST(HardStops, ElasticStopsCreateNoEnergyAndTheAuditCloses) {
  // restitution 1 with a ramp to 10 N (and 1000 N): E_impact was -1.3e-5 J (-0.027 J) and the
  // audit residual about 1000 times its tolerance. The impact law with one restitution for every
  // stop of an impact loses (1 - e)/(2 (1 + e)) p^T A p >= 0, exactly 0 when elastic
  // (at 1000 N the elastic finger rattles in the corner of its stops, tens of thousands of
  // impacts a second until its damping has taken the energy: rosenbrock only, to keep it quick)
  for (double force : {10.0, 1000.0})
    for (Solver s : {Solver::kRosenbrock, Solver::kBdf, Solver::kRk45}) {
      if (force > 10.0 && s != Solver::kRosenbrock) continue;
      SCOPED_TRACE(fmt::format("{} N, {}", force, SolverName(s)));
      Config c = ParseConfig(
          StopsToml(fmt::format("type = \"table\"\npoints = [[0, 0], [0.01, {}]]\n", force), "1",
                    "restitution = 1.0\n"),
          "c.toml");
      c.simulation.solver = s;
      const FingerSystem sys(c);
      const SimulationResult r = Simulate(sys, c);
      EXPECT_LE(WorstPenetration(r, kIssueLimits), 1e-12);
      double last = 0.0;
      for (const Mode& m : r.modes) {
        EXPECT_GE(m.impact_energy, last);
        last = m.impact_energy;
      }
      const Table t = MakeTable(sys, r);
      const std::size_t n = r.t.size() - 1;
      const double w = Column(t, "W_tendon", n);
      const double audit = w - Column(t, "E_damp", n) - Column(t, "E_impact", n) -
                           (Column(t, "E_mech", n) - Column(t, "E_mech", 0));
      EXPECT_LT(std::abs(audit), 2e-6 * w) << audit;
      EXPECT_LE(r.stats.events, force > 10.0 ? 100000 : 20000);
      RecordProperty(fmt::format("events_{}_{}N", SolverName(s), force),
                     static_cast<int>(r.stats.events));
      RecordProperty(fmt::format("audit_{}_{}N", SolverName(s), force), testing::Sci(audit / w));
    }
}

// the impact law against the conditions it must meet, on random inertias, velocities and stops:
// p >= 0 on the free rows, w = -(v+ + e v-) >= 0 at every other stop, p_j w_j = 0; the held rows
// v+ = -e v-; the momentum of D (dq+ - dq-) = -G^T p; the kinetic energy never grows and the
// reported loss is the kinetic energy's change
TEST(HardStops, ImpactLawSolvesTheComplementarityProblemAndNeverCreatesEnergy) {
  std::srand(26);
  auto uniform = [](double a, double b) {
    return a + (b - a) * static_cast<double>(std::rand()) / RAND_MAX;
  };
  int cases = 0, grew = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j <= i; ++j) L(i, j) = i == j ? uniform(0.2, 2.0) : uniform(-1.5, 1.5);
    const Eigen::Matrix3d D = 1e-6 * L * L.transpose();
    Eigen::Vector3d dq(uniform(-3, 3), uniform(-3, 3), uniform(-3, 3));
    std::array<int, 3> side{};
    std::array<bool, 3> held{};
    bool any = false;
    for (std::size_t j = 0; j < 3; ++j) {
      side[j] = static_cast<int>(std::rand() % 3) - 1;
      if (side[j] != 0 && std::rand() % 4 == 0) {
        held[j] = true;
        dq[static_cast<int>(j)] = 0.0;  // held joints were at rest
      }
      any = any || (side[j] != 0 && side[j] * dq[static_cast<int>(j)] > 0.0);
    }
    if (!any) continue;
    const double e = std::vector<double>{0.0, 0.3, 1.0}[static_cast<std::size_t>(trial % 3)];
    const StopImpact imp = CalcStopImpact(D, dq, side, held, e);
    ++cases;
    const double ke0 = 0.5 * dq.dot(D * dq), ke1 = 0.5 * imp.dq.dot(D * imp.dq);
    if (ke1 > ke0 * (1 + 1e-12)) ++grew;
    EXPECT_NEAR(imp.energy_lost, ke0 - ke1, 1e-10 * ke0) << trial;
    EXPECT_GE(imp.energy_lost, 0.0);
    if (e == 1.0) {
      EXPECT_NEAR(ke1, ke0, 1e-12 * ke0);
    }
    Eigen::Vector3d gp = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) gp[j] = side[static_cast<std::size_t>(j)] * imp.impulse[j];
    EXPECT_LT((D * (imp.dq - dq) + gp).norm(), 1e-12 * (D * dq).norm() + 1e-18) << trial;
    const double v_scale = 1e-9 * (1.0 + dq.cwiseAbs().maxCoeff());
    for (int j = 0; j < 3; ++j) {
      const std::size_t sj = static_cast<std::size_t>(j);
      if (side[sj] == 0) {
        EXPECT_EQ(imp.impulse[j], 0.0);
        continue;
      }
      const double vm = side[sj] * dq[j], vp = side[sj] * imp.dq[j], w = -(vp + e * vm);
      if (held[sj]) {
        EXPECT_NEAR(w, 0.0, v_scale) << trial;
        continue;
      }
      EXPECT_GE(imp.impulse[j], -1e-9 * (1e-300 + imp.impulse.cwiseAbs().maxCoeff())) << trial;
      EXPECT_GE(w, -v_scale) << trial;
      EXPECT_LT(std::abs(imp.impulse[j] * w), 1e-9 * (1.0 + imp.impulse.cwiseAbs().maxCoeff()))
          << trial;
    }
  }
  EXPECT_GT(cases, 1000);
  EXPECT_EQ(grew, 0);
}

TEST(HardStops, ZenoBouncesEndInABoundedNumberOfImpacts) {
  // the DIP pressed onto its stop by 2 N with restitution 0.8: a bouncing ball's geometric
  // series of bounces, ended where a bounce would be lower than the rest height (atol + rtol
  // |limit|): the heights fall by e^2 a bounce, so at most log(h0 / h_rest) / log(1 / e^2) + a few
  for (Solver s : kSolvers) {
    SCOPED_TRACE(SolverName(s));
    Config c = Limited(s, 0.2, 2.0);
    c.finger.restitution = 0.8;
    c.finger.joint_limits = {{-3.0, 3.0}, {-3.0, 3.0}, kLimits[2]};
    c.initial.q = {0.0, 0.0, 0.3};
    c.initial.dq = {0.0, 0.0, 20.0};
    c.simulation.step = 1e-5;
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    EXPECT_LE(WorstPenetration(r, c.finger.joint_limits), 1e-12);
    // the first approach is at about 20 rad/s, the DIP's acceleration into its stop about
    // 1e4 rad/s^2 or more: h0 < 400 / 2e4 = 0.02 rad; the rest height 1e-10 + 1e-8 0.7
    const double bound = std::log(0.02 / 7e-9) / std::log(1.0 / 0.64) + 5.0;
    EXPECT_LE(r.stats.events, static_cast<long>(bound)) << bound;
    EXPECT_GE(r.stats.events, 10);
    EXPECT_EQ(r.modes.back().stop[2], 1);
    EXPECT_EQ(r.x.back()[idx::kQ + 2], kLimits[2][1]);
    RecordProperty(std::string("events_") + SolverName(s), static_cast<int>(r.stats.events));
  }
}

TEST(HardStops, NarrowLimitsArePassedByNoMoreThanAThousandthOfTheirWidth) {
  // joint_limits of +-1e-12 rad were passed by 1e-12 rad (the contact tolerance was absolute)
  for (const std::string input :
       {"type = \"constant\"\nvalue = 10.0\n", "type = \"table\"\npoints = [[0, 0], [0.01, 10]]\n"})
    for (Solver s : kSolvers) {
      SCOPED_TRACE(SolverName(s));
      std::string toml = StopsToml(input, "0.1");
      toml.replace(toml.find("[[-0.5, 0.2], [0.0, 1.5], [0.0, 1.5]]"), 37,
                   "[[-1e-12, 1e-12], [-1e-12, 1e-12], [-1e-12, 1e-12]]");
      Config c = ParseConfig(toml, "c.toml");
      c.simulation.solver = s;
      c.simulation.output_dt = 1e-3;
      const std::vector<Eigen::Vector2d> lim(3, Eigen::Vector2d(-1e-12, 1e-12));
      const FingerSystem sys(c);
      const SimulationResult r = Simulate(sys, c);
      EXPECT_LE(WorstPenetration(r, lim), 2e-15);
      EXPECT_LE(r.stats.events, 400);
    }
}

}  // namespace
}  // namespace tcpfinger
