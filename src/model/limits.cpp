// Joint limits (model/limits.hpp, docs/equations.md "Joint limits"): the constrained dynamics
// of the locked joints, the impact law, the compliant stops and the hard stops' events.
#include "limits.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tcpfinger/model/system.hpp"

namespace tcpfinger {

namespace {

// D restricted to the free joints, with the locked joints' rows and columns replaced by those of
// I: its inverse is (N^T D N)^-1 on the free joints and I on the locked ones (fixed size, no
// allocation in the step loop)
Eigen::Matrix3d FreeBlock(const Eigen::Matrix3d& D, const StopSet& stop) {
  Eigen::Matrix3d M = D;
  for (int j = 0; j < 3; ++j) {
    if (stop[static_cast<std::size_t>(j)] == 0) continue;
    M.row(j).setZero();
    M.col(j).setZero();
    M(j, j) = 1.0;
  }
  return M;
}

}  // namespace

Eigen::Matrix3d CalcModelInertia(const FingerModel& model, const Eigen::Vector3d& q) {
  const Eigen::Matrix3d D = CalcMassMatrix(model, q);
  if (model.kind() == ModelKind::kPaper) return D.diagonal().asDiagonal();
  return D;
}

ConstrainedDynamics CalcConstrainedDynamics(const FingerModel& model, const Eigen::Vector3d& q,
                                            const Eigen::Vector3d& qd, const Eigen::Vector3d& tau,
                                            const StopSet& stop) {
  ConstrainedDynamics out;
  // rhs = tau - C q' - phi - c_d q' (no Coriolis term in the paper model)
  Eigen::Vector3d rhs = tau - CalcPotentialGradient(model, q) - CalcDampingTorques(model, qd);
  if (model.kind() == ModelKind::kFull) rhs -= CalcCoriolisTorques(model, q, qd);
  const Eigen::Matrix3d D = CalcModelInertia(model, q);
  Eigen::Vector3d rhs_f = rhs;
  for (int j = 0; j < 3; ++j)
    if (stop[static_cast<std::size_t>(j)] != 0) rhs_f[j] = 0.0;
  out.qdd = FreeBlock(D, stop).llt().solve(rhs_f);  // q''_F = D_FF^-1 rhs_F, 0 on the locked joints
  // lambda = D q'' - rhs on the locked joints
  const Eigen::Vector3d r = D * out.qdd - rhs;
  for (int j = 0; j < 3; ++j) {
    if (stop[static_cast<std::size_t>(j)] == 0) continue;
    out.qdd[j] = 0.0;
    out.lambda[j] = r[j];
  }
  return out;
}

ForwardDynamicsJacobian CalcConstrainedDynamicsJacobian(const FingerModel& model,
                                                        const Eigen::Vector3d& q,
                                                        const Eigen::Vector3d& qd,
                                                        const Eigen::Vector3d& tau,
                                                        const StopSet& stop) {
  const ConstrainedDynamics cd = CalcConstrainedDynamics(model, q, qd, tau, stop);
  ForwardDynamicsJacobian fd =
      CalcForwardDynamicsJacobian(model, model.kind(), q, qd, tau + cd.lambda);
  const Eigen::Matrix3d D = CalcModelInertia(model, q);
  // P = N (N^T D N)^-1 N^T: the free block's inverse, zero on the locked rows and columns
  Eigen::Matrix3d P = FreeBlock(D, stop).inverse();
  for (int j = 0; j < 3; ++j) {
    if (stop[static_cast<std::size_t>(j)] == 0) continue;
    P.row(j).setZero();
    P.col(j).setZero();
  }
  ForwardDynamicsJacobian out;
  out.qdd = cd.qdd;
  out.d_q = P * D * fd.d_q;
  out.d_qd = P * D * fd.d_qd;
  out.d_tau = P;
  return out;
}

ImpactResult CalcImpact(const FingerModel& model, const Eigen::Vector3d& q,
                        const Eigen::Vector3d& dq, const std::array<bool, 3>& rows,
                        const Eigen::Vector3d& restitution) {
  ImpactResult out;
  out.dq = dq;
  int m = 0;
  for (bool r : rows) m += r ? 1 : 0;
  const Eigen::Matrix3d D = CalcModelInertia(model, q);
  if (m > 0) {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, 3);
    Eigen::VectorXd e(m);
    int i = 0;
    for (int j = 0; j < 3; ++j)
      if (rows[static_cast<std::size_t>(j)]) {
        J(i, j) = 1.0;
        e[i++] = restitution[j];
      }
    const Eigen::Matrix3d Dinv = D.inverse();
    const Eigen::MatrixXd A = J * Dinv * J.transpose();
    const Eigen::VectorXd Jdq = J * dq;
    const Eigen::VectorXd p =
        A.ldlt().solve((Jdq.array() * (1.0 + e.array())).matrix());  // the row impulses
    out.dq = dq - Dinv * J.transpose() * p;
    out.impulse = -J.transpose() * p;
  }
  out.energy_lost = 0.5 * dq.dot(D * dq) - 0.5 * out.dq.dot(D * out.dq);
  return out;
}

ImpactResult CalcImpact(const FingerModel& model, const Eigen::Vector3d& q,
                        const Eigen::Vector3d& dq, const std::array<bool, 3>& rows,
                        double restitution) {
  return CalcImpact(model, q, dq, rows, Eigen::Vector3d::Constant(restitution));
}

StopTorque CalcCompliantStopTorque(const FingerParams& p, const Eigen::Vector3d& q,
                                   const Eigen::Vector3d& qd) {
  StopTorque out;
  if (!p.has_limits()) return out;
  const double k = p.stop_stiffness, c = p.stop_damping;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector2d& r = p.joint_limits[static_cast<std::size_t>(j)];
    double s = 0.0, d = 0.0;
    if (q[j] > r[1]) {
      s = 1.0;
      d = q[j] - r[1];
    } else if (q[j] < r[0]) {
      s = -1.0;
      d = r[0] - q[j];
    } else {
      continue;
    }
    const double dd = s * qd[j];  // d'
    const double h = k * d + c * dd;
    out.energy += 0.5 * k * d * d;
    if (h > 0.0) {
      out.tau[j] = -s * h;
      out.d_q[j] = -k;   // d(-s h)/dq = -s k s
      out.d_qd[j] = -c;  // d(-s h)/dq' = -s c s
      out.dissipation += c * dd * dd;
      out.dissipation_d_qd[j] = 2.0 * c * dd * s;
    } else {
      out.dissipation += -k * d * dd;
      out.dissipation_d_q[j] = -k * dd * s;
      out.dissipation_d_qd[j] = -k * d * s;
    }
  }
  return out;
}

double StopContactTolerance(const Eigen::Vector2d& range) {
  return std::min(kStopContactTolerance, 1e-3 * (range[1] - range[0]));
}

double StopRestHeight(const RunContext& run, double limit) {
  return run.atol + run.rtol * std::abs(limit);
}

StopImpact CalcStopImpact(const Eigen::Matrix3d& D, const Eigen::Vector3d& dq,
                          const std::array<int, 3>& side, const std::array<bool, 3>& held,
                          double e) {
  // in the stops' own directions: row j of G is side_j e_j^T, v = G dq the approach speeds,
  // p >= 0 the stops' impulses (D dq+ = D dq- - G^T p), A = G D^-1 G^T
  const Eigen::Matrix3d Dinv = D.inverse();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    if (side[si] == 0) continue;
    v[i] = side[si] * dq[i];
    for (int j = 0; j < 3; ++j)
      if (side[static_cast<std::size_t>(j)] != 0)
        A(i, j) = side[si] * side[static_cast<std::size_t>(j)] * Dinv(i, j);
  }
  const double v_scale = 1.0 + v.cwiseAbs().maxCoeff();
  StopImpact best;
  double best_violation = std::numeric_limits<double>::infinity();
  // every set S of the free joints at a stop (the held ones always take part): the rows
  // R = S + held get the impulses that give v+_R = -e v-_R; S is the solution when its impulses
  // push (p_S >= 0) and every other joint at a stop ends no faster into its stop than -e times
  // its approach (v+_j + e v-_j <= 0). The matrix is a P-matrix: exactly one S qualifies; with
  // rounding, the one that violates least
  for (int mask = 7; mask >= 0; --mask) {
    std::array<bool, 3> rows{};
    bool ok = true;
    int m = 0;
    for (std::size_t j = 0; j < 3; ++j) {
      const bool in_s = (mask >> j) & 1;
      if (in_s && (side[j] == 0 || held[j])) ok = false;
      rows[j] = in_s || held[j];
      m += rows[j] ? 1 : 0;
    }
    if (!ok) continue;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (m > 0) {
      Eigen::Matrix3d Ar = Eigen::Matrix3d::Identity();  // A on R, I elsewhere
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (int i = 0; i < 3; ++i) {
        if (!rows[static_cast<std::size_t>(i)]) continue;
        b[i] = (1.0 + e) * v[i];
        for (int j = 0; j < 3; ++j)
          if (rows[static_cast<std::size_t>(j)]) Ar(i, j) = A(i, j);
      }
      p = Ar.ldlt().solve(b);
      for (int i = 0; i < 3; ++i)
        if (!rows[static_cast<std::size_t>(i)]) p[i] = 0.0;
    }
    const Eigen::Vector3d vp = v - A * p;
    const double p_scale = 1e-300 + p.cwiseAbs().maxCoeff();
    double violation = 0.0;
    for (int j = 0; j < 3; ++j) {
      const std::size_t sj = static_cast<std::size_t>(j);
      if (side[sj] == 0 || held[sj]) continue;
      if (rows[sj])
        violation = std::max(violation, -p[j] / p_scale);
      else
        violation = std::max(violation, (vp[j] + e * v[j]) / v_scale);
    }
    if (violation < best_violation) {
      best_violation = violation;
      best.rows = rows;
      best.impulse = p;
      Eigen::Vector3d gp = Eigen::Vector3d::Zero();  // G^T p
      for (int j = 0; j < 3; ++j) gp[j] = side[static_cast<std::size_t>(j)] * p[j];
      best.dq = dq - Dinv * gp;
      // the energy lost, (1 - e)/2 p.v- = (1 - e)/(2 (1 + e)) p^T A p >= 0 (A_RR p_R = (1 + e)
      // v-_R): never negative, whatever the signs of the held rows' impulses
      best.energy_lost = 0.5 * (1.0 - e) / (1.0 + e) * p.dot(A * p);
    }
    if (violation <= 1e-12) break;
  }
  return best;
}

void ResolveHardStops(const FingerSystem& system, RunContext& run, double t, State& x) {
  const FingerModel& model = system.finger();
  const FingerParams& p = model.params();
  if (!p.has_limits() || p.stop != StopKind::kHard || system.isometric()) return;
  Mode& mode = run.mode;
  // 1. every joint at or past a limit (within its contact tolerance) is put on it
  std::array<int, 3> side{0, 0, 0};
  Eigen::Vector3d rest_height = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < 3; ++j) {
    const Eigen::Vector2d& r = p.joint_limits[j];
    const int i = static_cast<int>(j);
    const double tol = StopContactTolerance(r);
    if (mode.stop[j] != 0) {
      side[j] = mode.stop[j];
    } else if (x[idx::kQ + i] >= r[1] - tol) {
      side[j] = 1;
    } else if (x[idx::kQ + i] <= r[0] + tol) {
      side[j] = -1;
    }
    if (side[j] != 0) {
      x[idx::kQ + i] = side[j] > 0 ? r[1] : r[0];
      rest_height[i] = StopRestHeight(run, x[idx::kQ + i]);
    }
  }
  const Eigen::Vector3d q = x.segment<3>(idx::kQ);
  // 2. the impact, if a joint at a stop moves into it
  Eigen::Vector3d dq = x.segment<3>(idx::kQd);
  bool approaching = false;
  for (std::size_t j = 0; j < 3; ++j)
    approaching = approaching || side[j] * dq[static_cast<int>(j)] > 0.0;
  if (approaching) {
    const Eigen::Matrix3d D = CalcModelInertia(model, q);
    double e = p.restitution;
    std::array<bool, 3> held{};
    StopImpact imp = CalcStopImpact(D, dq, side, held, e);
    // a joint at a stop that leaves it so slowly that it would come back within its rest
    // height (v^2 / 2a below the solver's tolerance on the angle there, a its acceleration back
    // into the stop) rests instead: if every joint that leaves a stop does so, the impact is
    // plastic; a joint that was at rest before (or every one, after a plastic impact) is held
    // on its stop by the impact (an equality row). Each pass holds one more joint or makes the
    // impact plastic, so at most 4 passes: the chatter of ever smaller bounces (and of two
    // coupled joints knocking each other off their stops) ends in a bounded number of events
    for (int pass = 0; pass < 4; ++pass) {
      State xp = x;
      xp.segment<3>(idx::kQd) = imp.dq;
      const double v_tol = 1e-12 * (1.0 + imp.dq.cwiseAbs().maxCoeff());
      // the joints that stay on their stops (rows whose target speed is 0), locked while the
      // others' accelerations back are taken
      Mode stays;
      for (std::size_t j = 0; j < 3; ++j) {
        const int i = static_cast<int>(j);
        if (imp.rows[j] && (e == 0.0 || dq[i] == 0.0)) {
          stays.stop[j] = static_cast<std::int8_t>(side[j]);
          xp[idx::kQd + i] = 0.0;
        }
      }
      State dx;
      Signals sig;
      system.Derivative(t, xp, run.piece, stays, dx, &sig);
      std::array<bool, 3> micro{};
      bool any_micro = false, all_micro = true;
      for (std::size_t j = 0; j < 3; ++j) {
        const int i = static_cast<int>(j);
        if (side[j] == 0 || held[j] || stays.stop[j] != 0) continue;
        const double v_out = -side[j] * imp.dq[i];  // > 0: leaving
        if (!(v_out > v_tol)) continue;
        const double a = side[j] * sig.qdd[i];  // > 0: back into the stop
        micro[j] = a > 0.0 && v_out * v_out < 2.0 * a * rest_height[i];
        any_micro = any_micro || micro[j];
        all_micro = all_micro && micro[j];
      }
      if (!any_micro) break;
      if (e > 0.0 && all_micro) {
        e = 0.0;
      } else {
        bool added = false;
        for (std::size_t j = 0; j < 3; ++j)
          if (micro[j] && (e == 0.0 || dq[static_cast<int>(j)] == 0.0)) held[j] = added = true;
        if (!added) break;
      }
      imp = CalcStopImpact(D, dq, side, held, e);
    }
    mode.impact_energy += imp.energy_lost;
    for (std::size_t j = 0; j < 3; ++j) {
      const int i = static_cast<int>(j);
      // a row whose target speed is 0 (a plastic impact, or a joint at rest before): exactly
      // on its stop
      const bool stays = imp.rows[j] && (e == 0.0 || dq[i] == 0.0);
      dq[i] = stays ? 0.0 : imp.dq[i];
    }
    x.segment<3>(idx::kQd) = dq;
  }
  // 3. which joints at a stop and at rest are locked: every locked stop pushes (strictly), no
  // free one at a stop accelerates into it (to rounding: a free joint's event catches the rest);
  // the largest such set. If rounding leaves none, the largest set whose locked stops push
  std::array<bool, 3> rest{};
  for (std::size_t j = 0; j < 3; ++j) rest[j] = side[j] != 0 && dq[static_cast<int>(j)] == 0.0;
  StopSet best{0, 0, 0};
  bool found = false;
  for (int pass = 0; pass < 2 && !found; ++pass) {
    for (int mask = 7; mask >= 0 && !found; --mask) {
      Mode trial = mode;
      bool ok = true;
      for (std::size_t j = 0; j < 3; ++j) {
        const bool lock = (mask >> j) & 1;
        if (lock && !rest[j]) ok = false;
        trial.stop[j] = lock ? static_cast<std::int8_t>(side[j]) : std::int8_t{0};
      }
      if (!ok) continue;
      State dx;
      Signals sig;
      system.Derivative(t, x, run.piece, trial, dx, &sig);
      const double a_tol = 1e-12 * (1.0 + sig.qdd.cwiseAbs().maxCoeff());
      for (std::size_t j = 0; j < 3 && ok; ++j) {
        const int i = static_cast<int>(j);
        if (trial.stop[j] != 0)
          ok = -side[j] * sig.stop_tau[i] > 0.0;  // pushes
        else if (rest[j] && pass == 0)
          ok = side[j] * sig.qdd[i] <= a_tol;  // leaves, or stays put
      }
      if (ok) {
        best = trial.stop;
        found = true;
      }
    }
  }
  mode.stop = best;
}

namespace {

class HardStopEvent final : public Event {
 public:
  HardStopEvent(const FingerSystem& system, RunContext& run, int joint)
      : system_(system),
        run_(run),
        j_(joint),
        range_(system.finger().params().joint_limits[static_cast<std::size_t>(joint)]),
        tol_(StopContactTolerance(range_)) {}
  void SegmentStart(double t, State& x) override { ResolveHardStops(system_, run_, t, x); }
  double Value(double t, const State& x) const override {
    const int s = run_.mode.stop[static_cast<std::size_t>(j_)];
    // a free joint: the distance to the nearer limit plus its contact tolerance, so that a
    // joint that starts on its limit (g > 0 there) and then moves into it is a sign change too
    if (s == 0) return std::min(range_[1] - x[idx::kQ + j_], x[idx::kQ + j_] - range_[0]) + tol_;
    State dx;
    Signals sig;
    system_.Derivative(t, x, run_.piece, run_.mode, dx, &sig);
    return -s * sig.stop_tau[j_];  // the stop's push (N m)
  }
  EventDirection direction() const override { return EventDirection::kFalling; }
  bool has_rate() const override { return run_.mode.stop[static_cast<std::size_t>(j_)] == 0; }
  bool Rate(double, const State& x, double& rate) const override {
    if (!has_rate()) return false;
    const double q = x[idx::kQ + j_];
    rate = range_[1] - q < q - range_[0] ? -x[idx::kQd + j_] : x[idx::kQd + j_];
    return true;
  }
  EventOutcome Apply(double t, State& x) override {
    ResolveHardStops(system_, run_, t, x);
    return {EventAction::kRestart, ""};
  }

 private:
  const FingerSystem& system_;
  RunContext& run_;
  int j_;
  Eigen::Vector2d range_;
  double tol_;
};

class CompliantStopEvent final : public Event {
 public:
  CompliantStopEvent(const Eigen::Vector2d& range, int joint) : range_(range), j_(joint) {}
  double Value(double, const State& x) const override {
    return std::min(range_[1] - x[idx::kQ + j_], x[idx::kQ + j_] - range_[0]);
  }
  EventOutcome Apply(double, State&) override { return {EventAction::kRestart, ""}; }

 private:
  Eigen::Vector2d range_;
  int j_;
};

}  // namespace

std::vector<std::unique_ptr<Event>> MakeHardStopEvents(const FingerSystem& system,
                                                       RunContext& run) {
  std::vector<std::unique_ptr<Event>> out;
  for (int j = 0; j < 3; ++j) out.push_back(std::make_unique<HardStopEvent>(system, run, j));
  return out;
}

std::vector<std::unique_ptr<Event>> MakeCompliantStopEvents(const FingerParams& params) {
  std::vector<std::unique_ptr<Event>> out;
  for (int j = 0; j < 3; ++j)
    out.push_back(
        std::make_unique<CompliantStopEvent>(params.joint_limits[static_cast<std::size_t>(j)], j));
  return out;
}

}  // namespace tcpfinger
