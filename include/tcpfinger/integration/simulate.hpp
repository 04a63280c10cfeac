#pragma once
/// @file simulate.hpp
/// Integration of a FingerSystem from t = 0 to the configured duration, with output sampled
/// exactly every output_dt. Four methods:
///   rk45: Dormand-Prince 5(4) with dense output (Boost.Odeint), the method of Simulink's ode45;
///   rk4:  classic fixed-step Runge-Kutta (Boost.Odeint), steps of at most `step`;
///   bdf:  variable-order BDF with a dense Newton solver (SUNDIALS CVODE), exact Jacobian;
///   rosenbrock: Rodas5P (integration/rosenbrock.hpp) with the exact Jacobian, the energy
///         integrals as quadratures: for stiff cases.
/// One driver serves them all (docs/solvers.md, "The finger's integration"): the integration
/// stops and restarts at every input breakpoint, so that inside a segment the input is one
/// smooth piece and kinks and jumps cost no accuracy; output samples come from each solver's
/// dense output; the step budget and statistics are counted alike; and state-dependent events
/// (event.hpp) are located on the dense output and may restart the solver with a changed state
/// or end the run.

#include <span>
#include <string>
#include <vector>

#include "tcpfinger/model/event.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger {

struct SolverStats {
  long steps = 0;           ///< accepted steps
  long rhs_evals = 0;       ///< right-hand-side evaluations (including Jacobian estimates)
  long rejected = 0;        ///< error-test failures (rk45, bdf, rosenbrock)
  long jac_evals = 0;       ///< Jacobian evaluations (bdf, rosenbrock)
  long decompositions = 0;  ///< LU decompositions of the Newton / W matrix (bdf, rosenbrock)
  long segments = 0;        ///< smooth segments between input breakpoints
  long events = 0;          ///< located events (event.hpp)
  /// dense-output states the driver interpolated to locate events (not the output samples)
  long event_samples = 0;
  long event_values = 0;  ///< event functions g evaluated to locate events (and their rates)
  /// the run's work in simulation.max_work units (about 1 s of CPU each on the reference
  /// machine; docs/solvers.md, "The work budget"), counted from the steps, right-hand sides,
  /// Jacobians, LU factorisations, event samples and values above and the output samples: the
  /// same on every machine
  double work = 0.0;
};

struct SimulationResult {
  std::vector<double> t;  ///< output times, s
  std::vector<State> x;   ///< states at the output times
  /// the discrete mode each sample was computed in (which hard stops hold, the energy lost at
  /// impacts so far): one per sample with hard stops (FingerSystem::hard_stops), else empty
  std::vector<Mode> modes;
  SolverStats stats;
  std::vector<std::string> warnings;  ///< e.g. temperature limit crossed, with the time
  bool stopped_early = false;         ///< stopped at the temperature limit (as configured)
  std::string stop_reason;
};

/// Output sample times t_k = k * output_dt, k = 0 .. floor(duration / output_dt): each the
/// double nearest to the exact decimal product of k and output_dt's shortest decimal (a product,
/// never a running sum), so t_35 of output_dt = 0.01 is 0.35, not 35 * 0.01 =
/// 0.35000000000000003, and prints as 0.35 in shortest round-trip form.
std::vector<double> OutputTimes(double duration, double output_dt);

/// The state a run of `config` starts from: initial.q and initial.dq (at rest when isometric)
/// with the muscle's initial states, or with initial.equilibrium the static equilibrium under
/// the t = 0 input. Throws InputError naming config.source and initial.equilibrium if there is
/// none.
State StartState(const FingerSystem& system, const Config& config);

/// Runs the system from `x0` with `options`, sampling at `times` (sorted, strictly increasing,
/// starting at 0, the last one at most options.duration), e.g. the sample times of a measured
/// experiment. Throws SimulationError with the time if the state becomes non-finite or the
/// solver cannot go on.
SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options, const std::vector<double>& times);
/// As above with events besides the model's own (FingerSystem::MakeEvents): each is located on
/// the solver's dense output to 1e-13 relative in t and handled as its Apply says (event.hpp).
/// The caller keeps the objects alive for the call; they are not shared between runs.
SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options, const std::vector<double>& times,
                          std::span<Event* const> events);
/// As above into `out`, which is cleared first: its vectors keep their capacity, so a caller
/// that runs many configs (a sweep) reuses one buffer instead of allocating and freeing the
/// samples of every run.
void SimulateInto(const FingerSystem& system, const State& x0, const SimulationOptions& options,
                  const std::vector<double>& times, std::span<Event* const> events,
                  SimulationResult& out);
/// A run of `config` (as Simulate(system, config) below) into `out`, reusing its capacity.
void SimulateInto(const FingerSystem& system, const Config& config, SimulationResult& out);
/// As above at the output times of `options` (every output_dt).
SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options);
/// A run of `config` (whose model part `system` was built from): StartState, then its
/// [simulation] options.
SimulationResult Simulate(const FingerSystem& system, const Config& config);

}  // namespace tcpfinger
