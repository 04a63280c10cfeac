#pragma once
/// @file system.hpp
/// The coupled system that the integrators advance: input -> muscle -> tendon -> joint dynamics,
/// one fixed pipeline per right-hand-side evaluation. FingerSystem holds the model only (the
/// finger, tendon, muscle and input, and whether the finger is held still); solver options,
/// the initial condition and output settings belong to the run (integration/simulate.hpp).
/// It is immutable once built and shared by threads; the integrators keep their own scratch
/// state. The state layout is in model/state.hpp.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/model/event.hpp"
#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/model/muscle.hpp"
#include "tcpfinger/model/state.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger {

/// One actuator of the system: its tendon's moment arms, its muscle and the muscle's input, and
/// where its states are (model/state.hpp).
struct Actuator {
  std::string name;  ///< its [[actuator]] name ("" in the single-actuator form)
  Eigen::Vector3d r = Eigen::Vector3d::Zero();  ///< moment arms, m: tau = F r, s = r . q
  std::shared_ptr<const MuscleModel> muscle;
  InputSignal input{Profile{}};
  Quantity quantity = Quantity::kForce;
  double delay = 0.0;                ///< the muscle's input delay, s
  std::vector<Eigen::Vector2d> fan;  ///< its input's fan switching points
  int base = idx::kEElec;  ///< x[base..base+2]: E_elec, E_loss, W_active; then its muscle's
  int states() const { return 3 + muscle->num_states(); }
};

class FingerSystem {
 public:
  /// The model part of `config`, which must be valid (LoadConfig or ValidateConfig).
  explicit FingerSystem(const Config& config);

  const FingerModel& finger() const { return finger_; }
  /// The first actuator's muscle and input quantity.
  const MuscleModel& muscle() const { return *acts_[0].muscle; }
  Quantity quantity() const { return acts_[0].quantity; }
  /// The actuators, at least one ([[actuator]] tables, or [tendon], [muscle] and [input]).
  int num_actuators() const { return static_cast<int>(acts_.size()); }
  const Actuator& actuator(int a) const { return acts_[static_cast<std::size_t>(a)]; }
  /// The [controller] (ControllerParams::enabled(): a feedback law computes the input).
  const ControllerParams& controller() const { return controller_; }
  bool controlled() const { return controller_.enabled(); }
  /// The finger is held at its initial angles (simulation.isometric).
  bool isometric() const { return isometric_; }
  /// Number of states in use: x[0 .. size()-1].
  int size() const { return acts_.back().base + acts_.back().states(); }
  /// The state at q, q' (zero when isometric) with the muscle's initial states; no equilibrium
  /// search (model/equilibrium.hpp).
  State MakeState(const Eigen::Vector3d& q, const Eigen::Vector3d& qd) const;

  /// Breakpoints of the (possibly delayed) input inside (t_begin, t_end); with a controller,
  /// its sample times k Ts (model/time_grid.hpp) instead of the input profile's.
  std::vector<double> Breakpoints(double t_begin, double t_end) const;
  /// The input piece for the segment that starts at t (integrators hold it for the segment).
  /// The fan (input.fan) is not delayed: it acts on the heat loss, not through the muscle's input.
  Piece SegmentPiece(double t) const;

  /// x' = f(t, x) with the input given by `piece`, every joint free; fills `signals` if not null.
  void Derivative(double t, const State& x, const Piece& piece, State& dx,
                  Signals* signals = nullptr) const;
  /// The same in a run's discrete mode (model/state.hpp): the joints that `mode` locks on their
  /// hard stops have q'' = 0 and q' = 0 (the constrained dynamics, model/limits.hpp), and their
  /// stops' reaction torques go to signals->stop_tau. Compliant stops add their torques
  /// whatever the mode.
  void Derivative(double t, const State& x, const Piece& piece, const Mode& mode, State& dx,
                  Signals* signals = nullptr) const;
  /// The exact Jacobian of Derivative: J = df/dx (entries (i, j) for i, j < size(); the rest
  /// zero; the energy integrals' columns are zero, f does not depend on them) and the
  /// non-autonomous part dfdt = df/dt through the input piece (its derivative, delayed like the
  /// input). Closed form: the finger's forward dynamics (CalcForwardDynamicsJacobian), the
  /// tension-only tendon (F = max(F_law, 0): no force derivative while slack) and the muscle's
  /// own partials (MuscleModel::Partials). Throws as Derivative does.
  void Jacobian(double t, const State& x, const Piece& piece, StateMatrix& J, State& dfdt) const;
  /// The exact Jacobian of Derivative in `mode` (the locked joints' rows of q and q' are zero).
  void Jacobian(double t, const State& x, const Piece& piece, const Mode& mode, StateMatrix& J,
                State& dfdt) const;
  /// The model's own events for one run (fresh objects each call, which may keep state and
  /// refer to `run`, the driver's mode and input piece of that run): the hard stops' impacts,
  /// locks and releases, or the compliant stops' onsets (model/limits.hpp), and the contacts'
  /// onsets and ends (model/contact.hpp); none without finger.joint_limits and objects or when
  /// isometric. A controller's sampling comes first (model/controller.hpp): the stops and
  /// contacts then see the input it sets.
  std::vector<std::unique_ptr<Event>> MakeEvents(RunContext& run) const;
  /// The muscle temperature at (t, x) (Signals::temperature; 0 without one), without a whole
  /// right-hand side: for the temperature limit's check at every sample.
  double Temperature(double t, const State& x) const { return Temperature(t, x, 0); }
  /// Actuator a's muscle temperature at (t, x).
  double Temperature(double t, const State& x, int a) const;
  /// The signals at (t, x) with the segment piece that contains t.
  Signals Evaluate(double t, const State& x) const;
  /// The same in a run's mode (a sample of SimulationResult::modes); with a controller, the
  /// input is the output it holds in the mode (Mode::control.u).
  Signals Evaluate(double t, const State& x, const Mode& mode) const;
  /// Hard stops are in use: finger.joint_limits with finger.stop = "hard", not isometric.
  bool hard_stops() const;
  /// The [[object]] tables and the [contact] law (model/contact.hpp).
  const std::vector<ObjectParams>& objects() const { return objects_; }
  const ContactParams& contact() const { return contact_; }
  /// Contact is in use: some [[object]] and not isometric.
  bool has_contact() const { return !isometric_ && !objects_.empty(); }

 private:
  FingerModel finger_;
  std::vector<Actuator> acts_;
  bool isometric_ = false;
  ControllerParams controller_;
  std::vector<ObjectParams> objects_;
  ContactParams contact_;
};

}  // namespace tcpfinger
