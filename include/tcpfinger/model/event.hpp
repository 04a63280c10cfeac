#pragma once
/// @file event.hpp
/// The event seam between the model and the integration driver (integration/simulate.hpp,
/// docs/solvers.md "Events"): the model declares its events here, every solver locates them. A
/// state-dependent event function g(t, x) whose sign change every solver locates on
/// its own dense output, and a handler that says what happens there: nothing (the run goes on),
/// a restart of the solver at the event with a changed state (a velocity jump: a hard stop, an
/// impact), or the end of the run. The model's own events come from FingerSystem::MakeEvents
/// (hard and compliant joint limits, contact onsets); tests pass their own to Simulate.

#include <string>

#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/model/state.hpp"

namespace tcpfinger {

/// Which sign changes of g count.
enum class EventDirection {
  kEither,
  kRising,   ///< g goes from negative to zero or positive
  kFalling,  ///< g goes from positive to zero or negative
};

/// What the run does after an event.
enum class EventAction {
  kContinue,  ///< nothing changes; the solver goes on with its step (the state must not change)
  kRestart,   ///< the solver restarts at the event time from the (possibly changed) state
  kStop,      ///< the run ends at the event (SimulationResult::stopped_early, stop_reason)
};

struct EventOutcome {
  EventAction action = EventAction::kContinue;
  /// kStop: the stop reason; otherwise, if not empty, a warning added to the run's warnings.
  std::string message;
};

/// What the driver shares with the model's own events in one run (FingerSystem::MakeEvents):
/// the discrete mode, which the right-hand side reads and an event's Apply may change (the
/// solver then restarts with it), and the input piece of the current segment (for an event
/// whose value needs the right-hand side: a hard stop's reaction torque).
struct RunContext {
  Mode mode;
  Piece piece;
  /// The run's error tolerances (simulation.rtol, atol; the driver sets them): a hard stop's
  /// rest height, below which a bounce is a rest (model/limits.hpp, StopRestHeight).
  double rtol = 1e-8;
  double atol = 1e-10;
};

/// One event of one run. An object may keep state between its calls (a mode, a count): the
/// driver uses one object per run and never shares it between threads.
class Event {
 public:
  virtual ~Event() = default;
  /// At the start of every segment (t = 0 and each input breakpoint), before the solver starts
  /// there with the segment's input piece (in the run's RunContext): may change x and the mode
  /// (a stop that holds at t = 0, or no longer holds under the new input piece).
  virtual void SegmentStart(double /*t*/, State& /*x*/) {}
  /// g(t, x): the event is where it changes sign (in `direction`). Called on the solver's dense
  /// output inside each accepted step; must be cheap, continuous in t and free of side effects.
  virtual double Value(double t, const State& x) const = 0;
  /// False for an event that acts only at segment starts (SegmentStart) and has no g to locate
  /// (a sampled controller): the driver then never calls Value or Apply.
  virtual bool located() const { return true; }
  virtual EventDirection direction() const { return EventDirection::kEither; }
  /// dg/dt at (t, x), if the event can give it (true; a free joint's distance to its stop:
  /// -+q'). A falling event with a rate is also found where g dips to zero or below and back
  /// within one step, between two samples (a minimum of g where the rate turns from negative to
  /// positive): a joint that touches its stop and is knocked off it again within a step.
  virtual bool Rate(double /*t*/, const State& /*x*/, double& /*rate*/) const { return false; }
  /// Whether Rate gives a rate now (checked once per step, before any dense-output state).
  virtual bool has_rate() const { return false; }
  /// At the located event: t is the first time found at or past the sign change (within
  /// 1e-13 max(|t|, step) of it), x the dense-output state there. A kRestart may change x; the
  /// samples at or after t then come from the restarted solver. Throws SimulationError to fail
  /// the run.
  virtual EventOutcome Apply(double t, State& x) = 0;
};

}  // namespace tcpfinger
