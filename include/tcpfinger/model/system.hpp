#pragma once
/// @file system.hpp
/// The coupled system that the integrators advance: input -> muscle -> tendon -> joint dynamics,
/// one fixed pipeline per right-hand-side evaluation. FingerSystem is immutable once built; the
/// integrators keep their own scratch state.
///
/// State layout (docs/equations.md):
///   x[0..2]  q (rad)          x[3..5]  q' (rad/s)
///   x[6]  W_tendon = int F s' dt (J)      x[7]  E_damp = int q'^T c_d q' dt (J)
///   x[8]  E_elec = int P dt (J)           x[9]  E_loss = int lambda (T - T_amb) dt (J)
///   x[10] W_active = int c (T - T_amb) s' dt while taut (J)
///   x[11..] muscle states: thermal: T (deg C); transfer function: its n states.

#include <Eigen/Core>
#include <vector>

#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger {

inline constexpr int kStateCapacity = 16;
using State = Eigen::Matrix<double, kStateCapacity, 1>;

namespace idx {
inline constexpr int kQ = 0, kQd = 3, kWTendon = 6, kEDamp = 7, kEElec = 8, kELoss = 9,
                     kWActive = 10, kMuscle = 11;
}  // namespace idx

/// Everything the pipeline computes at one instant (for outputs and tests).
struct Signals {
  double input = 0.0;        ///< the input quantity's value (N, W, V, A or deg C)
  double power = 0.0;        ///< electrical power P, W (0 for force input)
  double temperature = 0.0;  ///< muscle temperature, deg C (thermal / temperature input)
  double resistance = 0.0;   ///< R(T), ohm (electric inputs)
  double force = 0.0;        ///< tendon force F >= 0, N
  double force_raw = 0.0;    ///< the force law's value before the tension-only clamp, N
  bool slack = false;        ///< the tendon transmits nothing (force law <= 0)
  double excursion = 0.0;    ///< s = e (alpha q1 + beta q2 + gamma q3), m
  double excursion_rate = 0.0;  ///< s', m/s
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();  ///< tendon torques, N m
  Eigen::Vector3d qdd = Eigen::Vector3d::Zero();  ///< joint accelerations, rad/s^2
};

class FingerSystem {
 public:
  /// `config` must be valid (LoadConfig or ValidateConfig).
  explicit FingerSystem(const Config& config);

  const Config& config() const { return config_; }
  const FingerModel& finger() const { return finger_; }
  bool has_thermal_state() const { return muscle_states_ == 1 && config_.muscle.model == MuscleKind::kThermal; }
  bool has_temperature() const;
  bool has_power() const { return config_.input.quantity != Quantity::kForce; }
  /// Number of states in use: x[0 .. size()-1].
  int size() const { return idx::kMuscle + muscle_states_; }
  State InitialState() const;

  /// Breakpoints of the (possibly delayed) input inside (t_begin, t_end).
  std::vector<double> Breakpoints(double t_begin, double t_end) const;
  /// The input piece for the segment that starts at t (integrators hold it for the segment).
  Piece SegmentPiece(double t) const { return input_.PieceAt(t - delay_); }

  /// x' = f(t, x) with the input given by `piece`; fills `signals` if not null.
  void Derivative(double t, const State& x, const Piece& piece, State& dx,
                  Signals* signals = nullptr) const;
  /// The signals at (t, x) with the segment piece that contains t.
  Signals Evaluate(double t, const State& x) const;

 private:
  Config config_;
  FingerModel finger_;
  InputSignal input_;
  double delay_ = 0.0;
  int muscle_states_ = 0;
  // transfer function in controllable canonical form: z' = A z + B u, y = C z + Dd u
  Eigen::Matrix<double, 5, 1> tf_a_ = Eigen::Matrix<double, 5, 1>::Zero();  // a1..an
  Eigen::Matrix<double, 5, 1> tf_c_ = Eigen::Matrix<double, 5, 1>::Zero();
  double tf_d_ = 0.0;
};

}  // namespace tcpfinger
