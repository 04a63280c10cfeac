#pragma once
/// @file state.hpp
/// The state vector the integrators advance and the signals the pipeline computes at one
/// instant. Fixed capacity, so nothing allocates in the step loop.
///
/// State layout (docs/equations.md):
///   x[0..2]  q (rad)          x[3..5]  q' (rad/s)
///   x[6]  W_tendon = int F s' dt (J)      x[7]  E_damp = int q'^T c_d q' dt (J)
///   x[8]  E_elec = int P dt (J)           x[9]  E_loss = int heat loss dt (J)
///   x[10] W_active = int active force x s' dt while taut (J)
///   x[11..] the muscle model's own states (thermal: T in deg C; transfer function: its n states).
/// x[8..] is the first actuator's block; each further actuator ([[actuator]] tables) appends a
/// block of its own with the same layout, [E_elec, E_loss, W_active, its muscle's states]
/// (FingerSystem::actuator(a).base), and W_tendon sums the work of every tendon.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/contact.hpp"

namespace tcpfinger {

inline constexpr int kStateCapacity = kMaxStates;
using State = Eigen::Matrix<double, kStateCapacity, 1>;
/// A Jacobian df/dx of the state's rates (FingerSystem::Jacobian).
using StateMatrix = Eigen::Matrix<double, kStateCapacity, kStateCapacity>;

namespace idx {
inline constexpr int kQ = 0, kQd = 3, kWTendon = 6, kEDamp = 7, kEElec = 8, kELoss = 9,
                     kWActive = 10, kMuscle = 11;
}  // namespace idx

/// The layout of one actuator's block of states, x[base ..] (FingerSystem::actuator(a).base;
/// the first actuator's block starts at idx::kEElec): its energies, then its muscle's states.
namespace block {
inline constexpr int kEElec = 0, kELoss = 1, kWActive = 2, kMuscle = 3;
}  // namespace block

/// The most states a muscle model may have.
inline constexpr int kMaxMuscleStates = 5;

/// A sampled controller's memory and its latest sample (model/controller.hpp,
/// docs/control.md): set at each sample time t_k, held until the next.
struct ControlState {
  long k = -1;                                  ///< the last sample's index (-1: none yet)
  double ref = 0.0, y = 0.0, u = 0.0, e = 0.0;  ///< r(t_k), y_k (as measured), u_k, e_k
  double integral = 0.0;                        ///< I_k
  double derivative = 0.0;                      ///< D_k
  bool supervisor_off = false;    ///< the temperature supervisor holds the output at 0
  long supervisor_acts = 0;       ///< how often it switched the output off
  double supervisor_first = 0.0;  ///< s, when it first did (valid when supervisor_acts > 0)
};

/// The discrete part of a run's state, which only events change (docs/equations.md, "Joint
/// limits"): which hard stops hold their joints, and the kinetic energy lost at impacts so far.
/// One per run, kept by the integration driver (in the run's RunContext, model/event.hpp) and
/// passed with every right-hand side; each output sample records the one it was computed with.
/// FingerSystem stays immutable. The default is "every joint free".
struct Mode {
  /// per joint: +1 held on its upper stop, -1 on its lower, 0 free
  std::array<std::int8_t, 3> stop{0, 0, 0};
  double impact_energy = 0.0;  ///< J, the kinetic energy lost at impacts since t = 0
  ControlState control;        ///< the controller's, when there is one ([controller])
  bool any_locked() const { return stop[0] != 0 || stop[1] != 0 || stop[2] != 0; }
};

/// One actuator's signals at one instant.
struct ActuatorSignals {
  double input = 0.0;           ///< its input quantity's value (N, W, V, A or deg C)
  double power = 0.0;           ///< electrical power P, W
  double temperature = 0.0;     ///< muscle temperature, deg C
  double resistance = 0.0;      ///< R(T), ohm
  double force = 0.0;           ///< tendon force F >= 0, N
  double force_raw = 0.0;       ///< the force law before the tension-only clamp, N
  bool slack = false;           ///< the tendon transmits nothing
  double excursion = 0.0;       ///< s = r . q, m
  double excursion_rate = 0.0;  ///< s', m/s
};

/// Everything the pipeline computes at one instant (for outputs and tests): each actuator's
/// signals in `actuators` (the first actuator's is actuators[0]), then the finger's.
struct Signals {
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();  ///< tendon torques, N m
  Eigen::Vector3d qdd = Eigen::Vector3d::Zero();  ///< joint accelerations, rad/s^2
  /// the reaction torque of each joint's stop, N m (0 when free): a hard stop's constraint
  /// torque while it holds, a compliant stop's spring-damper torque
  Eigen::Vector3d stop_tau = Eigen::Vector3d::Zero();
  Eigen::Vector3d contact_tau = Eigen::Vector3d::Zero();  ///< J_c^T f_c of every contact, N m
  /// contact with objects (model/contact.hpp; 0 without objects): the total normal and
  /// tangential force on the finger (N), the point of the largest normal force (m), whether
  /// any part of the finger overlaps an object, and the forces per object
  double contact_fn = 0.0;
  double contact_ft = 0.0;
  Eigen::Vector2d contact_point = Eigen::Vector2d::Zero();
  bool in_contact = false;
  std::array<double, kMaxObjects> object_fn{};
  std::array<double, kMaxObjects> object_ft{};
  std::array<ActuatorSignals, kMaxActuators> actuators{};  ///< actuator a's signals
};

/// An output quantity a muscle model adds to its actuator's columns (docs/output.md): its CSV
/// name, unit, meaning, and its value at a sample from the actuator's own signals and its
/// block of states (`block` points at x[base]: the block:: layout), so that the same column
/// works in any actuator.
struct SignalColumn {
  std::string name;
  std::string unit;
  std::string meaning;
  std::function<double(const ActuatorSignals&, const double* block)> value;
};

}  // namespace tcpfinger
