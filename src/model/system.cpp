#include "tcpfinger/model/system.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/dynamics.hpp"

namespace tcpfinger {

FingerSystem::FingerSystem(const Config& config)
    : config_(config), finger_(config.finger, config.tendon), input_(config.input.profile) {
  const MuscleParams& m = config_.muscle;
  if (m.model == MuscleKind::kThermal && config_.input.quantity != Quantity::kTemperature) {
    muscle_states_ = 1;
  } else if (m.model == MuscleKind::kTransferFunction) {
    delay_ = m.dead_time;
    std::vector<double> num = m.numerator, den = m.denominator;
    if (den.empty()) {  // K / (tau s + 1)
      num = {m.gain};
      den = {m.time_constant, 1.0};
    }
    const int n = static_cast<int>(den.size()) - 1;
    muscle_states_ = n;
    // normalise: s^n + a1 s^(n-1) + ... + an; numerator padded to n+1 coefficients b0..bn
    const double lead = den.front();
    std::vector<double> b(static_cast<std::size_t>(n + 1), 0.0);
    for (std::size_t i = 0; i < num.size(); ++i) b[static_cast<std::size_t>(n + 1) - num.size() + i] = num[i] / lead;
    tf_d_ = b[0];
    for (int i = 1; i <= n; ++i) tf_a_[i - 1] = den[static_cast<std::size_t>(i)] / lead;
    // y = sum_k (b_{n-k} - a_{n-k} b0) z_{k+1}, k = 0..n-1
    for (int k = 0; k < n; ++k)
      tf_c_[k] = b[static_cast<std::size_t>(n - k)] - tf_a_[n - k - 1] * tf_d_;
  }
}

bool FingerSystem::has_temperature() const {
  return config_.muscle.model == MuscleKind::kThermal;
}

State FingerSystem::InitialState() const {
  State x = State::Zero();
  x.segment<3>(idx::kQ) = config_.initial.q;
  if (!config_.simulation.isometric) x.segment<3>(idx::kQd) = config_.initial.dq;
  if (has_thermal_state()) x[idx::kMuscle] = config_.muscle.initial_temperature;
  if (config_.initial.equilibrium && !config_.simulation.isometric) {
    // Newton on q'' (q, q' = 0) = 0 with the t = 0 input; finite-difference Jacobian
    x.segment<3>(idx::kQd).setZero();
    const Piece piece = SegmentPiece(0.0);
    auto qdd = [&](const Eigen::Vector3d& q) {
      State xs = x, dx;
      xs.segment<3>(idx::kQ) = q;
      Derivative(0.0, xs, piece, dx);
      return Eigen::Vector3d(dx.segment<3>(idx::kQd));
    };
    Eigen::Vector3d q = config_.initial.q;
    bool converged = false;
    for (int it = 0; it < 100 && !converged; ++it) {
      const Eigen::Vector3d f = qdd(q);
      Eigen::Matrix3d J;
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d h = Eigen::Vector3d::Zero();
        h[j] = 1e-7;
        J.col(j) = (qdd(q + h) - qdd(q - h)) / 2e-7;
      }
      Eigen::Vector3d step = J.partialPivLu().solve(f);
      if (!step.allFinite()) break;
      if (step.norm() > 0.5) step *= 0.5 / step.norm();  // damped: stay near the basin
      q -= step;
      converged = step.norm() < 1e-13 || qdd(q).norm() < 1e-12;
    }
    if (!converged || !q.allFinite())
      throw InputError(fmt::format("{}initial.equilibrium: no static equilibrium found from initial.q under the "
                                   "t = 0 input (Newton did not converge); give initial.q instead",
                                   config_.source.empty() ? std::string() : config_.source.string() + ": "));
    x.segment<3>(idx::kQ) = q;
  }
  return x;
}

std::vector<double> FingerSystem::Breakpoints(double t_begin, double t_end) const {
  std::vector<double> bp = input_.Breakpoints(t_begin - delay_, t_end - delay_);
  for (double& t : bp) t += delay_;
  if (delay_ > t_begin && delay_ < t_end) bp.push_back(delay_);
  std::sort(bp.begin(), bp.end());
  bp.erase(std::unique(bp.begin(), bp.end()), bp.end());
  return bp;
}

void FingerSystem::Derivative(double t, const State& x, const Piece& piece, State& dx,
                              Signals* signals) const {
  const MuscleParams& m = config_.muscle;
  const Eigen::Vector3d q = x.segment<3>(idx::kQ);
  const Eigen::Vector3d qd = x.segment<3>(idx::kQd);
  dx.setZero();

  // input
  const double u = piece(t - delay_);

  // tendon kinematics
  const Eigen::Vector3d& r = finger_.moment_arms();
  const double s = r.dot(q);
  const double sd = r.dot(qd);

  // muscle: electrical power, temperature, force law
  double power = 0.0, temp = 0.0, resistance = 0.0, force_raw = 0.0;
  const Quantity qty = config_.input.quantity;
  switch (m.model) {
    case MuscleKind::kNone:
      force_raw = u;
      break;
    case MuscleKind::kThermal: {
      temp = qty == Quantity::kTemperature ? u : x[idx::kMuscle];
      if (qty == Quantity::kVoltage || qty == Quantity::kCurrent) {
        resistance = m.resistance * (1.0 + m.resistance_tempco * (temp - m.reference_temperature));
        if (!(resistance > 0.0))
          throw SimulationError(fmt::format(
              "t = {:.6g} s: muscle resistance R(T) = {:.4g} ohm at T = {:.4g} deg C is not positive "
              "(check muscle.resistance_tempco)", t, resistance, temp));
        power = qty == Quantity::kVoltage ? u * u / resistance : u * u * resistance;
      } else if (qty == Quantity::kPower) {
        power = u;
      }
      const double dtemp = temp - m.ambient_temperature;
      force_raw = m.pretension - m.stiffness * s - m.damping * sd + m.thermal_coefficient * dtemp;
      const bool taut = force_raw > 0.0;
      const double active = taut ? m.thermal_coefficient * dtemp * sd : 0.0;
      if (qty != Quantity::kTemperature) {
        const double coupling = m.work_coupling ? active : 0.0;
        dx[idx::kMuscle] = (power - m.heat_loss * dtemp - coupling) / m.heat_capacity;
        dx[idx::kEElec] = power;
        dx[idx::kELoss] = m.heat_loss * dtemp;
      }
      dx[idx::kWActive] = active;
      break;
    }
    case MuscleKind::kTransferFunction: {
      resistance = m.resistance;
      power = qty == Quantity::kVoltage   ? u * u / resistance
              : qty == Quantity::kCurrent ? u * u * resistance
                                          : u;
      const int n = muscle_states_;
      const auto z = x.segment<5>(idx::kMuscle);
      double y = tf_d_ * power;
      double last = power;
      for (int k = 0; k < n; ++k) {
        y += tf_c_[k] * z[k];
        last -= tf_a_[n - k - 1] * z[k];
      }
      for (int k = 0; k + 1 < n; ++k) dx[idx::kMuscle + k] = z[k + 1];
      dx[idx::kMuscle + n - 1] = last;
      force_raw = m.pretension + y;
      dx[idx::kEElec] = power;
      break;
    }
  }
  const double force = force_raw > 0.0 ? force_raw : 0.0;

  // joint dynamics
  const Eigen::Vector3d tau = force * r;
  Eigen::Vector3d qdd = Eigen::Vector3d::Zero();
  if (!config_.simulation.isometric) {
    qdd = CalcForwardDynamics(finger_, q, qd, tau);
    dx.segment<3>(idx::kQ) = qd;
    dx.segment<3>(idx::kQd) = qdd;
  }
  dx[idx::kWTendon] = force * sd;
  dx[idx::kEDamp] = qd.dot(finger_.params().damping.cwiseProduct(qd));

  if (signals) {
    signals->input = u;
    signals->power = power;
    signals->temperature = temp;
    signals->resistance = resistance;
    signals->force = force;
    signals->force_raw = force_raw;
    signals->slack = !(force_raw > 0.0);
    signals->excursion = s;
    signals->excursion_rate = sd;
    signals->tau = tau;
    signals->qdd = qdd;
  }
}

Signals FingerSystem::Evaluate(double t, const State& x) const {
  Signals sig;
  State dx;
  Derivative(t, x, SegmentPiece(t), dx, &sig);
  return sig;
}

}  // namespace tcpfinger
