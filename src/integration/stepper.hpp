#pragma once
// Private to the library: the seam between the integration driver (simulate.cpp: segments
// between input breakpoints, output sampling, the step budget, events, statistics) and the
// solvers. A Stepper advances one smooth segment one accepted step at a time and interpolates
// inside its last step; everything else is the driver's, the same for every solver.
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"

namespace tcpfinger::integration {

/// A stepper's work so far, for the driver's work budget (simulate.cpp, WorkModel): cumulative
/// over the run, cheap to read after every step.
struct Effort {
  long rhs = 0;             ///< right-hand sides (stages, Newton iterations, difference quotients)
  long jacobians = 0;       ///< exact Jacobians (FingerSystem::Jacobian)
  long decompositions = 0;  ///< LU factorisations (Newton or W matrix)
};

/// What a stepper is told at the start of a piece of a segment.
struct StartInfo {
  double t = 0.0;             ///< start time (a segment start or an event)
  double end = 0.0;           ///< the segment's end: the input piece holds up to here
  double first_output = 0.0;  ///< the first output time after t, or `end` if none is before it
  Piece piece;                ///< the input piece of the segment
  Mode mode;                  ///< the run's discrete mode (locked stops) up to the next restart
};

class Stepper {
 public:
  virtual ~Stepper() = default;
  /// The solver's name in messages ("rk45", ...).
  virtual const char* name() const = 0;
  /// (Re)starts at (info.t, x) with the segment's input piece: at each segment start and after
  /// an event that restarts the solver.
  virtual void Start(const StartInfo& info, const State& x) = 0;
  /// One accepted step from time(). Throws SimulationError if the solver cannot go on. A solver
  /// may step past the segment's end (rk45); the driver then interpolates back to it.
  virtual void Step() = 0;
  /// The end of the last step (the start time before the first step after Start).
  virtual double time() const = 0;
  /// The start of the last step (= time() before the first step after Start).
  virtual double previous_time() const = 0;
  /// The state at time().
  virtual const State& state() const = 0;
  /// The state at t in [previous_time(), time()] from the solver's dense output; exactly state()
  /// at t = time() for the solvers whose samples fall on step ends (rk4, rosenbrock). Writes at
  /// least the first size() states of x; the caller keeps the rest (they never change).
  virtual void Interpolate(double t, State& x) = 0;
  /// Interpolate at each of t[0..count) into out[i], whose states past size() are those of
  /// `fill`: the values of `out[i] = fill; Interpolate(t[i], out[i])`, which is what this
  /// default does. A solver overrides it to save a virtual call and a copy per output sample (a
  /// 10 s run at 1 ms has 10,001 of them).
  virtual void InterpolateMany(const double* t, std::size_t count, const State& fill, State* out) {
    for (std::size_t i = 0; i < count; ++i) {
      out[i] = fill;
      Interpolate(t[i], out[i]);
    }
  }
  /// The last step size or the next one planned (for messages).
  virtual double step_size() const = 0;
  /// Adds the solver's own counters (right-hand sides, rejections, Jacobians, decompositions) to
  /// `stats` (the driver counts steps, segments and events). Called once, at the end.
  virtual void AddStats(SolverStats& stats) = 0;
  /// The work so far (right-hand sides, Jacobians, decompositions), read by the
  /// driver after every step for the work budget.
  virtual Effort effort() const = 0;
  /// Events need an interpolant between step ends (rk4 then keeps f at each step's end).
  virtual void EnableInterpolation() {}
};

/// The order the Rosenbrock solver keeps the finger's states in: perm[i] is the state index of
/// the solver's i-th state, the coupled ones first (q, q', every muscle's states), then the
/// energy integrals, on which f does not depend (quadratures). Returns the coupled count.
int CoupledFirst(const FingerSystem& sys, int* perm);

/// The run's segment boundaries: 0, the input breakpoints inside (0, duration) (those within a
/// rounding error of a sample time moved onto it), duration.
std::vector<double> SegmentBounds(const FingerSystem& sys, const std::vector<double>& times,
                                  double duration);

std::unique_ptr<Stepper> MakeRk45(const FingerSystem& sys, const SimulationOptions& options);
/// rk4 places its fixed steps on the output times (every interval between output times and
/// breakpoints split into equal steps of at most options.step).
std::unique_ptr<Stepper> MakeRk4(const FingerSystem& sys, const SimulationOptions& options,
                                 const std::vector<double>& times);
std::unique_ptr<Stepper> MakeBdf(const FingerSystem& sys, const SimulationOptions& options);
std::unique_ptr<Stepper> MakeRosenbrock(const FingerSystem& sys, const SimulationOptions& options);

/// The driver's failure messages, shared with the steppers.
[[noreturn]] void SolverFailed(double t, const std::string& why);

}  // namespace tcpfinger::integration
