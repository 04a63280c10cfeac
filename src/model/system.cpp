#include "tcpfinger/model/system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "contact.hpp"
#include "controller.hpp"
#include "limits.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "time_grid.hpp"

namespace tcpfinger {

FingerSystem::FingerSystem(const Config& config)
    : finger_(config.finger, config.actuators.at(0).tendon),
      isometric_(config.simulation.isometric),
      controller_(config.controller),
      objects_(config.objects),
      contact_(config.contact) {
  int base = idx::kEElec;
  for (int a = 0; a < config.num_actuators(); ++a) {
    const ActuatorParams& p = config.actuators[static_cast<std::size_t>(a)];
    Actuator act;
    act.name = config.actuator_form() ? p.name : "";
    act.r = a == 0 ? finger_.moment_arms() : p.tendon.arms();
    act.muscle = MakeMuscleModel(p.muscle, p.input.quantity);
    act.input = InputSignal(p.input.profile);
    act.quantity = p.input.quantity;
    act.delay = act.muscle->input_delay();
    act.fan = p.input.fan;
    act.base = base;
    base += act.states();
    if (base > kStateCapacity || acts_.size() >= static_cast<std::size_t>(kMaxActuators))
      throw InputError(fmt::format(
          "{}actuator: the actuators need {} states or more, at most {} fit, and at most {} "
          "actuators (ValidateConfig says which)",
          config.source.empty() ? "" : EscapeControl(config.source.string()) + ": ", base,
          kStateCapacity, kMaxActuators));
    acts_.push_back(std::move(act));
  }
}

State FingerSystem::MakeState(const Eigen::Vector3d& q, const Eigen::Vector3d& qd) const {
  State x = State::Zero();
  x.segment<3>(idx::kQ) = q;
  if (!isometric_) x.segment<3>(idx::kQd) = qd;
  for (const Actuator& a : acts_) a.muscle->InitialState(x.data() + a.base + 3);
  return x;
}

Piece FingerSystem::SegmentPiece(double t) const {
  Piece p;
  static_cast<PieceShape&>(p) = acts_[0].input.PieceAt(t - acts_[0].delay);
  p.fan = FanAt(acts_[0].fan, t);
  for (std::size_t a = 1; a < acts_.size(); ++a) {
    PieceShape& o = p.others[a - 1];
    o = acts_[a].input.PieceAt(t - acts_[a].delay);
    o.fan = FanAt(acts_[a].fan, t);
  }
  return p;
}

std::vector<double> FingerSystem::Breakpoints(double t_begin, double t_end) const {
  std::vector<double> bp;
  if (controlled()) {
    // the sample times strictly inside (t_begin, t_end)
    const double ts = controller_.sample_time;
    for (long k = std::max(0L, static_cast<long>(std::floor(t_begin / ts)));; ++k) {
      const double t = GridTime(k, ts);
      if (t >= t_end) break;
      if (t > t_begin) bp.push_back(t);
    }
  }
  for (std::size_t a = 0; a < acts_.size(); ++a) {
    const Actuator& act = acts_[a];
    const double delay = act.delay;
    if (!(a == 0 && controlled()))  // the controller drives the first actuator
      for (double t : act.input.Breakpoints(t_begin - delay, t_end - delay))
        bp.push_back(t + delay);
    if (delay > t_begin && delay < t_end) bp.push_back(delay);
    for (double t : FanBreakpoints(act.fan, t_begin, t_end)) bp.push_back(t);
  }
  std::sort(bp.begin(), bp.end());
  bp.erase(std::unique(bp.begin(), bp.end()), bp.end());
  return bp;
}

namespace {
const Mode kAllFree{};
}  // namespace

bool FingerSystem::hard_stops() const {
  return !isometric_ && finger_.params().has_limits() && finger_.params().stop == StopKind::kHard;
}

std::vector<std::unique_ptr<Event>> FingerSystem::MakeEvents(RunContext& run) const {
  std::vector<std::unique_ptr<Event>> events;
  if (controlled()) events.push_back(MakeControllerEvent(*this, run));
  const FingerParams& p = finger_.params();
  if (isometric_) return events;
  if (p.has_limits()) {
    auto stops =
        p.stop == StopKind::kHard ? MakeHardStopEvents(*this, run) : MakeCompliantStopEvents(p);
    for (auto& e : stops) events.push_back(std::move(e));
  }
  if (has_contact())
    for (auto& e : MakeContactEvents(finger_, objects_, contact_)) events.push_back(std::move(e));
  return events;
}

void FingerSystem::Derivative(double t, const State& x, const Piece& piece, State& dx,
                              Signals* signals) const {
  Derivative(t, x, piece, kAllFree, dx, signals);
}

void FingerSystem::Derivative(double t, const State& x, const Piece& piece, const Mode& mode,
                              State& dx, Signals* signals) const {
  const Eigen::Vector3d q = x.segment<3>(idx::kQ);
  const Eigen::Vector3d qd = x.segment<3>(idx::kQd);
  dx.setZero();

  // every actuator: input -> muscle (force law, power and heat, its own states) -> its tendon,
  // tension only; the tendons' torques and work add up
  Eigen::Vector3d tau;
  double tendon_power = 0.0;
  for (std::size_t a = 0; a < acts_.size(); ++a) {
    const Actuator& act = acts_[a];
    const PieceShape& pc = piece.of(static_cast<int>(a));
    const double u = pc(t - act.delay);
    const double s = act.r.dot(q);
    const double sd = act.r.dot(qd);
    MuscleOut m;
    act.muscle->Evaluate({t, u, s, sd, pc.fan}, x.data() + act.base + 3, m,
                         dx.data() + act.base + 3);
    dx[act.base] = m.power;
    dx[act.base + 1] = m.heat_loss;
    dx[act.base + 2] = m.active_power;
    const double force = m.force_raw > 0.0 ? m.force_raw : 0.0;
    if (a == 0) {
      tau = force * act.r;
      tendon_power = force * sd;
    } else {
      tau += force * act.r;
      tendon_power += force * sd;
    }
    if (signals) {
      ActuatorSignals& as = signals->actuators[a];
      as.input = u;
      as.power = m.power;
      as.temperature = m.temperature;
      as.resistance = m.resistance;
      as.force = force;
      as.force_raw = m.force_raw;
      as.slack = !(m.force_raw > 0.0);
      as.excursion = s;
      as.excursion_rate = sd;
    }
  }

  // joint dynamics
  Eigen::Vector3d qdd = Eigen::Vector3d::Zero();
  Eigen::Vector3d stop_tau = Eigen::Vector3d::Zero();
  double stop_dissipation = 0.0;
  const FingerParams& fp = finger_.params();
  // contact: its torques J_c^T f_c join the tendon's (only while some part of the finger
  // overlaps an object, so that a run whose finger never touches is the run without objects)
  ContactForces cf;
  if (has_contact()) cf = CalcContactForces(finger_, objects_, contact_, q, qd);
  const Eigen::Vector3d tau_ext = cf.in_contact ? Eigen::Vector3d(tau + cf.tau) : tau;
  if (!isometric_) {
    if (fp.has_limits() && fp.stop == StopKind::kCompliant) {
      const StopTorque st = CalcCompliantStopTorque(fp, q, qd);
      stop_tau = st.tau;
      stop_dissipation = st.dissipation;
      qdd = CalcForwardDynamics(finger_, q, qd, tau_ext + st.tau);
    } else if (mode.any_locked()) {
      const ConstrainedDynamics cd = CalcConstrainedDynamics(finger_, q, qd, tau_ext, mode.stop);
      qdd = cd.qdd;
      stop_tau = cd.lambda;
    } else {
      qdd = CalcForwardDynamics(finger_, q, qd, tau_ext);
    }
    dx.segment<3>(idx::kQ) = qd;
    dx.segment<3>(idx::kQd) = qdd;
    for (int j = 0; j < 3; ++j)
      if (mode.stop[static_cast<std::size_t>(j)] != 0) dx[idx::kQ + j] = 0.0;
  }
  dx[idx::kWTendon] = tendon_power;
  dx[idx::kEDamp] = qd.dot(fp.damping.cwiseProduct(qd));
  if (stop_dissipation != 0.0) dx[idx::kEDamp] += stop_dissipation;
  if (cf.in_contact) dx[idx::kEDamp] += cf.dissipation;

  if (signals) {
    signals->tau = tau;
    signals->qdd = qdd;
    signals->stop_tau = stop_tau;
    signals->contact_tau = cf.tau;
    signals->contact_fn = cf.fn;
    signals->contact_ft = cf.ft;
    signals->contact_point = cf.point;
    signals->in_contact = cf.in_contact;
    signals->object_fn = cf.object_fn;
    signals->object_ft = cf.object_ft;
  }
}

void FingerSystem::Jacobian(double t, const State& x, const Piece& piece, StateMatrix& J,
                            State& dfdt) const {
  Jacobian(t, x, piece, kAllFree, J, dfdt);
}

void FingerSystem::Jacobian(double t, const State& x, const Piece& piece, const Mode& mode,
                            StateMatrix& J, State& dfdt) const {
  using P = MusclePartials;
  const Eigen::Vector3d q = x.segment<3>(idx::kQ);
  const Eigen::Vector3d qd = x.segment<3>(idx::kQd);
  J.setZero();
  dfdt.setZero();

  // every actuator's force law first (the joint dynamics' torque is their sum)
  std::array<double, kMaxActuators> force{}, sd{};
  Eigen::Vector3d tau_t;
  State dz_scratch = State::Zero();
  for (std::size_t a = 0; a < acts_.size(); ++a) {
    const Actuator& act = acts_[a];
    const PieceShape& pc = piece.of(static_cast<int>(a));
    const double u = pc(t - act.delay);
    sd[a] = act.r.dot(qd);
    MuscleOut m;
    act.muscle->Evaluate({t, u, act.r.dot(q), sd[a], pc.fan}, x.data() + act.base + 3, m,
                         dz_scratch.data());
    force[a] = m.force_raw > 0.0 ? m.force_raw : 0.0;  // tension only
    if (a == 0)
      tau_t = force[a] * act.r;
    else
      tau_t += force[a] * act.r;
  }

  const FingerParams& fp = finger_.params();
  // contact (model/contact.hpp): its torque as in Derivative, its partials by central
  // differences
  ContactForces cf;
  ContactPartials cp;
  if (has_contact()) {
    cf = CalcContactForces(finger_, objects_, contact_, q, qd);
    cp = CalcContactPartials(finger_, objects_, contact_, q, qd);
  }
  const Eigen::Vector3d tau_ext = cf.in_contact ? Eigen::Vector3d(tau_t + cf.tau) : tau_t;
  ForwardDynamicsJacobian fd;
  if (!isometric_) {
    J.block<3, 3>(idx::kQ, idx::kQd).setIdentity();
    if (fp.has_limits() && fp.stop == StopKind::kCompliant) {
      const StopTorque st = CalcCompliantStopTorque(fp, q, qd);
      fd = CalcForwardDynamicsJacobian(finger_, finger_.kind(), q, qd, tau_ext + st.tau);
      fd.d_q += fd.d_tau * st.d_q.asDiagonal();
      fd.d_qd += fd.d_tau * st.d_qd.asDiagonal();
      J.block<1, 3>(idx::kEDamp, idx::kQ) += st.dissipation_d_q.transpose();
      J.block<1, 3>(idx::kEDamp, idx::kQd) += st.dissipation_d_qd.transpose();
    } else if (mode.any_locked()) {
      fd = CalcConstrainedDynamicsJacobian(finger_, q, qd, tau_ext, mode.stop);
      for (int j = 0; j < 3; ++j)
        if (mode.stop[static_cast<std::size_t>(j)] != 0) J(idx::kQ + j, idx::kQd + j) = 0.0;
    } else {
      fd = CalcForwardDynamicsJacobian(finger_, finger_.kind(), q, qd, tau_ext);
    }
    if (cp.touched) {
      fd.d_q += fd.d_tau * cp.tau_q;
      fd.d_qd += fd.d_tau * cp.tau_qd;
      J.block<1, 3>(idx::kEDamp, idx::kQ) += cp.dissipation_q.transpose();
      J.block<1, 3>(idx::kEDamp, idx::kQd) += cp.dissipation_qd.transpose();
    }
    J.block<3, 3>(idx::kQd, idx::kQ) = fd.d_q;
    J.block<3, 3>(idx::kQd, idx::kQd) = fd.d_qd;
  }

  // each actuator's muscle partials, by the chain rule through s = r . q, s' = r . q' and the
  // input's rate
  for (std::size_t a = 0; a < acts_.size(); ++a) {
    const Actuator& act = acts_[a];
    const PieceShape& pc = piece.of(static_cast<int>(a));
    const double u = pc(t - act.delay);
    const double du = pc.Derivative(t - act.delay);
    const Eigen::Vector3d& r = act.r;
    const int nz = act.muscle->num_states();
    const int zb = act.base + 3;
    MusclePartials mp;
    act.muscle->Partials({t, u, r.dot(q), sd[a], pc.fan}, x.data() + zb, mp);
    // muscle output `row` (a MusclePartials row) into state row `i`, scaled
    auto chain = [&](int row, int i, double scale) {
      if (scale == 0.0) return;
      J.block<1, 3>(i, idx::kQ) += (scale * mp.d(row, P::kS)) * r.transpose();
      J.block<1, 3>(i, idx::kQd) += (scale * mp.d(row, P::kSd)) * r.transpose();
      for (int k = 0; k < nz; ++k) J(i, zb + k) += scale * mp.d(row, P::kState + k);
      dfdt[i] += scale * mp.d(row, P::kU) * du;
    };
    chain(P::kPower, act.base, 1.0);
    chain(P::kHeatLoss, act.base + 1, 1.0);
    chain(P::kActivePower, act.base + 2, 1.0);
    for (int k = 0; k < nz; ++k) chain(P::kStateRate + k, zb + k, 1.0);
    // the tendon: no force derivative while slack
    const double clamp = force[a] > 0.0 ? 1.0 : 0.0;
    if (!isometric_) {
      const Eigen::Vector3d dqdd_df = fd.d_tau * r;  // q'' through this tendon's force
      for (int i = 0; i < 3; ++i) chain(P::kForceRaw, idx::kQd + i, clamp * dqdd_df[i]);
    }
    // W_tendon' = sum F s'
    chain(P::kForceRaw, idx::kWTendon, clamp * sd[a]);
    J.block<1, 3>(idx::kWTendon, idx::kQd) += force[a] * r.transpose();
  }
  // E_damp' = q'^T c_d q' (+ the compliant stops' dissipation, above)
  J.block<1, 3>(idx::kEDamp, idx::kQd) += 2.0 * fp.damping.cwiseProduct(qd).transpose();
}

double FingerSystem::Temperature(double t, const State& x, int a) const {
  const Actuator& act = acts_[static_cast<std::size_t>(a)];
  const double u = act.input(t - act.delay);  // this actuator's piece only
  return act.muscle->Temperature(
      {t, u, act.r.dot(x.segment<3>(idx::kQ)), act.r.dot(x.segment<3>(idx::kQd))},
      x.data() + act.base + 3);
}

Signals FingerSystem::Evaluate(double t, const State& x) const { return Evaluate(t, x, kAllFree); }

Signals FingerSystem::Evaluate(double t, const State& x, const Mode& mode) const {
  Signals sig;
  State dx;
  Piece piece = SegmentPiece(t);
  if (controlled()) {
    const double fan = piece.fan;
    static_cast<PieceShape&>(piece) = PieceShape{.c0 = mode.control.u, .fan = fan};
  }
  Derivative(t, x, piece, mode, dx, &sig);
  return sig;
}

}  // namespace tcpfinger
