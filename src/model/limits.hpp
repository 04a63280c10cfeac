#pragma once
/// @file limits.hpp
/// Joint limits (FingerParams::joint_limits, docs/equations.md "Joint limits").
///
/// Hard stops hold exactly. A free joint that reaches its limit is an event (located on the
/// solver's dense output); there the joint velocities jump by impulses through the full inertia
/// matrix (the impact law, CalcStopImpact: Moreau's law with one Newton restitution e for every
/// stop of the impact, so that no impact creates energy)
///
///     dq+ = dq- - (1 + e) D^-1 J^T (J D^-1 J^T)^-1 J dq-,   J = the rows of the active stops,
///
/// a bounce lower than the rest height (StopRestHeight) is a rest, and a joint that comes to rest
/// on its stop stays locked there while the stop's reaction torque pushes: the run's Mode
/// (model/state.hpp) says which joints are locked, and the locked system's dynamics are the
/// constrained ones (CalcConstrainedDynamics)
///
///     D q'' = rhs + lambda,   q''_j = 0 and q'_j = 0 for every locked joint j,
///
/// with lambda_j the reaction torque. A locked joint leaves its stop when lambda_j would have
/// to pull: an event on lambda's sign. Compliant stops are a one-sided spring-damper instead
/// (CalcCompliantStopTorque), whose onsets are events.

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/event.hpp"
#include "tcpfinger/model/finger_model.hpp"

namespace tcpfinger {

class FingerSystem;

/// Which joints are locked, and on which stop: Mode::stop (+1 upper, -1 lower, 0 free).
using StopSet = std::array<std::int8_t, 3>;

/// A free joint this close to a limit (rad) when a stop event happens is on its stop too (it
/// hits at the same time); a free joint's event is where it passes its limit by this much (so
/// that one that starts on its limit and moves into it is seen). For a range narrower than
/// 1e-9 rad it is a thousandth of the range (StopContactTolerance).
inline constexpr double kStopContactTolerance = 1e-12;

/// The contact tolerance of a joint with limits `range` (rad): min(kStopContactTolerance,
/// 1e-3 (hi - lo)), so that no range is passed by more than a thousandth of its width.
double StopContactTolerance(const Eigen::Vector2d& range);

/// A stop's rest height (rad): the run's error tolerance on the joint angle at the stop,
/// atol + rtol |limit|. A joint that leaves its stop after an impact so slowly that it would
/// come back within this height (v^2 / 2a < rest height, a its acceleration back into the
/// stop) rests on it instead: no Zeno sequence of ever smaller bounces, whose heights the solver
/// could not resolve anyway.
double StopRestHeight(const RunContext& run, double limit);

/// The inertia matrix of the model's own equations of motion: D(q) for the full model,
/// diag(D(q)) for the paper model, kg m^2.
Eigen::Matrix3d CalcModelInertia(const FingerModel& model, const Eigen::Vector3d& q);

/// The constrained forward dynamics with the joints of `stop` locked.
struct ConstrainedDynamics {
  Eigen::Vector3d qdd = Eigen::Vector3d::Zero();  ///< rad/s^2, 0 for the locked joints
  Eigen::Vector3d lambda =
      Eigen::Vector3d::Zero();  ///< the stops' reaction torques, N m (0 when free)
};

/// Solves D q'' = rhs + lambda with q''_j = 0 for the locked joints j and lambda_j = 0 for the
/// free ones (D the model's inertia, rhs = tau - C q' - phi - c_d q' of the model's kind): the
/// free joints' q''_F = D_FF^-1 rhs_F, lambda_L = D_LF q''_F - rhs_L. Without a locked joint it
/// is CalcForwardDynamics.
ConstrainedDynamics CalcConstrainedDynamics(const FingerModel& model, const Eigen::Vector3d& q,
                                            const Eigen::Vector3d& qd, const Eigen::Vector3d& tau,
                                            const StopSet& stop);

/// Its exact Jacobian (docs/equations.md, "The Jacobian of the locked system"): with P the
/// projector N (N^T D N)^-1 N^T onto the free joints (N their columns of I), differentiating
/// D q'' = rhs + E lambda, E^T q'' = 0 gives dq'' = P (dtau - dID), so every block is P D times
/// the unconstrained forward dynamics' Jacobian taken with the reaction as an external torque,
/// tau + lambda (CalcForwardDynamicsJacobian). The locked joints' rows are zero.
ForwardDynamicsJacobian CalcConstrainedDynamicsJacobian(const FingerModel& model,
                                                        const Eigen::Vector3d& q,
                                                        const Eigen::Vector3d& qd,
                                                        const Eigen::Vector3d& tau,
                                                        const StopSet& stop);

/// The velocity jump of an impact.
struct ImpactResult {
  Eigen::Vector3d dq = Eigen::Vector3d::Zero();  ///< q' after, rad/s
  Eigen::Vector3d impulse =
      Eigen::Vector3d::Zero();  ///< D (q'+ - q'-): the stops' angular impulse, N m s
  double energy_lost = 0.0;     ///< 1/2 q'-^T D q'- - 1/2 q'+^T D q'+ with the model's inertia D, J
};

/// dq+ = dq- - D^-1 J^T (J D^-1 J^T)^-1 (I + E) J dq- with J the rows e_j^T of the joints in
/// `rows`, E = diag(restitution_j) and D the model's inertia at q: J dq+ = -E J dq-, and the
/// impulse D (dq+ - dq-) lies in the span of J^T (the other joints' momenta are unchanged). With
/// one restitution e for every row the energy lost is (1 - e^2) / 2 (J dq-)^T (J D^-1 J^T)^-1 (J
/// dq-).
ImpactResult CalcImpact(const FingerModel& model, const Eigen::Vector3d& q,
                        const Eigen::Vector3d& dq, const std::array<bool, 3>& rows,
                        const Eigen::Vector3d& restitution);
/// The same with one restitution for every row.
ImpactResult CalcImpact(const FingerModel& model, const Eigen::Vector3d& q,
                        const Eigen::Vector3d& dq, const std::array<bool, 3>& rows,
                        double restitution);

/// An impact at stops with one restitution e (CalcStopImpact).
struct StopImpact {
  Eigen::Vector3d dq = Eigen::Vector3d::Zero();       ///< q' after, rad/s
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();  ///< p_j >= 0 into joint j's stop, N m s
  std::array<bool, 3> rows{};  ///< the joints that took an impulse (the held ones included)
  double energy_lost = 0.0;    ///< (1 - e)/(2 (1 + e)) p^T A p >= 0, J
};

/// The impact law of the hard stops (Moreau's impact law with Newton's restitution, through
/// the full inertia D): with side_j = +1 (upper), -1 (lower) or 0 (not at a stop), G the rows
/// side_j e_j^T of the joints at a stop, v = G dq- their approach speeds and A = G D^-1 G^T,
/// the impulses p solve the linear complementarity problem
///
///     v+ = v- - A p,   p >= 0,   w = -(v+ + e v-) >= 0,   p_j w_j = 0,
///
/// dq+ = dq- - D^-1 G^T p (every subset of the joints at a stop is tried; A is a P-matrix, so
/// exactly one solves it). The `held` joints are equality rows instead (v+_j = -e v-_j, p_j of
/// either sign). With one e for every row the kinetic energy lost is (1 - e)/2 p.v- = (1 - e)/
/// (2 (1 + e)) p^T A p >= 0 whatever the active set: an elastic impact (e = 1) keeps it exactly,
/// and no impact creates energy (a restitution per row could, through the coupling of D).
StopImpact CalcStopImpact(const Eigen::Matrix3d& D, const Eigen::Vector3d& dq,
                          const std::array<int, 3>& side, const std::array<bool, 3>& held,
                          double e);

/// A compliant stop's torque and its (diagonal) partial derivatives, with its energy terms for
/// the audit: the spring's energy (in E_pot) and the power it dissipates (in E_damp).
struct StopTorque {
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();               ///< N m
  Eigen::Vector3d d_q = Eigen::Vector3d::Zero();               ///< dtau_j/dq_j, N m/rad
  Eigen::Vector3d d_qd = Eigen::Vector3d::Zero();              ///< dtau_j/dq'_j, N m s/rad
  double energy = 0.0;                                         ///< sum 1/2 stop_stiffness d^2, J
  double dissipation = 0.0;                                    ///< -tau . q' - d(energy)/dt >= 0, W
  Eigen::Vector3d dissipation_d_q = Eigen::Vector3d::Zero();   ///< W/rad
  Eigen::Vector3d dissipation_d_qd = Eigen::Vector3d::Zero();  ///< W s/rad
};

/// tau_j = -s max(0, stop_stiffness d + stop_damping d') for a joint past its limit by d > 0
/// (s = +1, d = q - hi above; s = -1, d = lo - q below), 0 inside: a spring-damper that never
/// pulls. It dissipates stop_damping d'^2 while it pushes, -stop_stiffness d d' (>= 0) while the
/// joint leaves faster than the spring relaxes (the stop then gives no torque).
StopTorque CalcCompliantStopTorque(const FingerParams& params, const Eigen::Vector3d& q,
                                   const Eigen::Vector3d& qd);

/// The hard stops of one run (FingerSystem::MakeEvents): one event per joint, which keeps the
/// run's mode in `run`. A free joint's event is where it reaches a limit (min(hi - q, q - lo) +
/// kStopContactTolerance falls through 0); a locked joint's is where its stop's push -s lambda (s =
/// +1 upper, -1 lower) falls through 0. Each event's Apply and SegmentStart resolve every joint at
/// once (ResolveHardStops): the impact, then which joints rest on their stops.
std::vector<std::unique_ptr<Event>> MakeHardStopEvents(const FingerSystem& system, RunContext& run);

/// What happens at (t, x) with the run's mode and input piece: every free joint at (within
/// StopContactTolerance of) a limit or past it is put on it; if any of them moves into its
/// stop, the impact (CalcStopImpact, restitution `finger.restitution`), its energy added to
/// mode.impact_energy. A joint at a stop that the impact leaves moving off it so slowly that it
/// would return within its rest height (StopRestHeight) rests: if every joint leaving a stop
/// does, the impact is plastic (e = 0); otherwise such a joint that was at rest before the
/// impact is held on its stop (an equality row of CalcStopImpact, e times 0 = 0). Then the
/// joints at a stop with q' = 0 are locked in the one set where every locked stop pushes (lambda
/// strictly into the stop) and no free one at a stop accelerates into it.
void ResolveHardStops(const FingerSystem& system, RunContext& run, double t, State& x);

/// The onsets of the compliant stops: one event per joint, where it reaches a limit (the
/// solver restarts there, so that the kink of the spring-damper is on a step boundary).
std::vector<std::unique_ptr<Event>> MakeCompliantStopEvents(const FingerParams& params);

}  // namespace tcpfinger
