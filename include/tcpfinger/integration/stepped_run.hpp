#pragma once
/// @file stepped_run.hpp
/// A run advanced step by step with inputs set from outside, e.g. by a controller written in
/// Python (tcpfinger.Simulator, docs/python.md). The config is copied and checked once and the
/// start state found once; each step sets every actuator's input to a constant in that copy,
/// checks the inputs as the config's [input] tables would (FindInputViolation; no whole-config
/// check), makes the model of the step from it and runs the driver of simulate.hpp for that one
/// segment from the current state: the solver starts there afresh, as it does at an input
/// breakpoint of a whole run.

#include <span>
#include <string>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/input_check.hpp"

namespace tcpfinger {

class SteppedRun {
 public:
  /// `config` must be valid (LoadConfig or ValidateConfig); `context` names it in messages
  /// (e.g. "FILE (Simulator.step)"). Starts at the config's start state (StartState) at t = 0.
  SteppedRun(const Config& config, std::string context);

  /// The model of the config (its actuators' inputs are the config's).
  const FingerSystem& system() const { return system_; }
  /// The model of the last step: the same with each actuator's input held at that step's u
  /// (before the first step, system()). Its signals at the step's end give its output columns.
  const FingerSystem& step_system() const { return stepped_ ? step_system_ : system_; }
  int num_actuators() const { return system_.num_actuators(); }
  double t() const { return t_; }
  const State& state() const { return x_; }
  const State& start_state() const { return x0_; }
  /// Back to the start state at t = 0.
  void Reset();

  /// Holds actuator a's input at u[a] (in its input quantity's unit: N, W, V, A or deg C) for
  /// dt seconds from the current state, with the config's solver and tolerances. Returns that
  /// step's run: samples at 0 and dt (the step's own time; t() before the call is its start),
  /// its statistics and warnings. The state and t() move to the step's end, also when the run
  /// stopped early (SimulationResult::stopped_early; t() then is where it stopped). Throws
  /// InputError, and changes nothing, for dt not positive and finite, u of another size than
  /// num_actuators(), a u that is not finite, or one that the actuator's input table refuses
  /// (a negative force or power: FindInputViolation's key and message); SimulationError as
  /// Simulate does.
  const SimulationResult& Step(std::span<const double> u, double dt);

 private:
  std::string context_;
  Config config_;  // the config with every input a constant profile (its values: the held u)
  FingerSystem system_;
  FingerSystem step_system_;
  bool stepped_ = false;
  State x0_, x_;
  double t_ = 0.0;
  std::vector<double> times_{0.0, 0.0};  // a step's sample times: 0 and dt
  SimulationResult result_;              // the last step's (its vectors' capacity reused)
};

}  // namespace tcpfinger
