#include "tcpfinger/integration/simulate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "../model/contact.hpp"
#include "../model/time_grid.hpp"
#include "rosenbrock.hpp"
#include "stepper.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/interrupt.hpp"
#include "tcpfinger/model/equilibrium.hpp"

namespace tcpfinger {

namespace integration {

void SolverFailed(double t, const std::string& why) {
  throw SimulationError(
      fmt::format("t = {:.6g} s: the solver could not go on ({}); try a looser "
                  "tolerance, solver = \"bdf\", or check the parameters",
                  t, why));
}

// Breakpoints within a rounding error of an output time are moved onto it (a table point at
// 1.4 s and the sample 140 * 0.01 s must be one time, not two 2e-16 s apart).
static std::vector<double> SnappedBreakpoints(const FingerSystem& sys,
                                              const std::vector<double>& times, double duration) {
  std::vector<double> bp = sys.Breakpoints(0.0, duration);
  const double eps = 1e-9 * duration;
  for (double& b : bp) {
    auto it = std::lower_bound(times.begin(), times.end(), b);
    if (it != times.end() && *it - b < eps) b = *it;
    if (it != times.begin() && b - *(it - 1) < eps) b = *(it - 1);
  }
  bp.erase(
      std::remove_if(bp.begin(), bp.end(), [&](double b) { return b <= 0.0 || b >= duration; }),
      bp.end());
  bp.erase(std::unique(bp.begin(), bp.end()), bp.end());
  return bp;
}

std::vector<double> SegmentBounds(const FingerSystem& sys, const std::vector<double>& times,
                                  double duration) {
  std::vector<double> b{0.0};
  for (double t : SnappedBreakpoints(sys, times, duration)) b.push_back(t);
  b.push_back(duration);
  return b;
}

}  // namespace integration

std::vector<double> OutputTimes(double duration, double output_dt) {
  // the last grid of this thread again (a sweep's runs share theirs): a copy, not 1e3-1e5
  // decimal conversions
  thread_local double last_duration = -1.0, last_dt = -1.0;
  thread_local std::vector<double> last;
  if (duration == last_duration && output_dt == last_dt) return last;
  const long n = static_cast<long>(std::floor(duration / output_dt * (1.0 + 1e-12) + 1e-9));
  std::vector<double> t(static_cast<std::size_t>(n + 1));
  const bool decimal = std::isfinite(output_dt) && output_dt > 0;
  if (decimal) {
    const TimeGrid grid(output_dt);
    for (long k = 0; k <= n; ++k) t[static_cast<std::size_t>(k)] = grid(k);
  } else {
    for (long k = 0; k <= n; ++k)
      t[static_cast<std::size_t>(k)] = static_cast<double>(k) * output_dt;
  }
  last_duration = duration;
  last_dt = output_dt;
  last = t;
  return t;
}

namespace {

using integration::Stepper;

// Collects output samples, checks them, and decides whether the run goes on.
class Recorder {
 public:
  /// `mode`: the run's mode, recorded with every sample (SimulationResult::modes), or null.
  Recorder(const FingerSystem& sys, SimulationResult& out, const Mode* mode)
      : sys_(sys), out_(out), mode_(mode), n_(sys.size()) {
    for (int a = 0; a < sys.num_actuators(); ++a)
      if (const auto limit = sys.actuator(a).muscle->temperature_limit())
        watches_.push_back({a, limit->max, limit->ceiling(), limit->stop});
  }

  /// Records (t, x); false when the run must stop (temperature limit with stop set).
  bool Emit(double t, const State& x) {
    CheckFinite(t, x, n_);
    const bool stop = Watch(t, x, out_.t.empty() ? nullptr : &out_.t.back());
    out_.t.push_back(t);
    out_.x.push_back(x);
    if (mode_) out_.modes.push_back(*mode_);
    return !stop;
  }

  /// Appends `count` states for the caller to write (then Commit with their times).
  State* Append(std::size_t count) {
    const std::size_t old = out_.x.size();
    out_.x.resize(old + count);
    return out_.x.data() + old;
  }
  /// Records the times t[0..count) of the states Append gave, as `count` Emit calls would
  /// (the same checks, warnings and stop).
  bool Commit(const double* t, std::size_t count) {
    const std::size_t first = out_.x.size() - count;
    std::size_t kept = count;
    bool stop = false;
    for (std::size_t i = 0; i < count && !stop; ++i) {
      if (NonFinite(out_.x[first + i], n_)) {  // the samples before it kept, as Emit's would be
        const State bad = out_.x[first + i];
        out_.x.resize(first + i);
        Record(t, i);
        CheckFinite(t[i], bad, n_);  // throws
      }
      if (!watches_.empty()) {
        const double* previous = i > 0 ? &t[i - 1] : (out_.t.empty() ? nullptr : &out_.t.back());
        stop = Watch(t[i], out_.x[first + i], previous);
        if (stop) kept = i + 1;
      }
    }
    out_.x.resize(first + kept);
    Record(t, kept);
    return !stop;
  }

  /// Some state of x[0..n) is not finite: one test of the sum (not finite if any state is not,
  /// or if it overflows), then each.
  static bool NonFinite(const State& x, int n) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += x[i];
    if (std::isfinite(sum)) return false;
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(x[i])) return true;
    return false;
  }
  static void CheckFinite(double t, const State& x, int n) {
    if (!NonFinite(x, n)) return;
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(x[i])) {
        throw SimulationError(fmt::format(
            "t = {:.6g} s: the state became non-finite (q = [{:.4g}, {:.4g}, {:.4g}] rad, "
            "q' = [{:.4g}, {:.4g}, {:.4g}] rad/s): the simulation blew up; check stiffness, "
            "damping, masses and the input's size, or try solver = \"bdf\"",
            t, x[0], x[1], x[2], x[3], x[4], x[5]));
      }
    }
  }

 private:
  const FingerSystem& sys_;
  SimulationResult& out_;
  const Mode* mode_;
  int n_;  // sys_.size(), a virtual call away

  void Record(const double* t, std::size_t count) {
    out_.t.insert(out_.t.end(), t, t + count);
    if (mode_) out_.modes.insert(out_.modes.end(), count, *mode_);
  }
  // the temperature limits at sample (t, x) (`previous`: the last sample's time, or null);
  // true when the run must stop there
  bool Watch(double t, const State& x, const double* previous) {
    for (Limit& w : watches_) {
      const double temp = sys_.Temperature(t, x, w.actuator);
      // linear interpolation between the last two samples for the time a level was crossed
      const auto crossing = [&](double level) {
        if (previous && w.last_temp <= level)
          return *previous + (t - *previous) * (level - w.last_temp) / (temp - w.last_temp);
        return t;
      };
      const std::string& name = sys_.actuator(w.actuator).name;
      const std::string who = name.empty() ? "muscle" : "actuator " + name + "'s muscle";
      const std::string key = name.empty() ? "" : fmt::format("actuator[{}].", w.actuator);
      if (temp > w.t_max && !w.crossed) {
        w.crossed = true;
        const std::string msg = fmt::format(
            "{} temperature crossed {}muscle.max_temperature = {} deg C at t = {:.4f} s", who, key,
            w.t_max, crossing(w.t_max));
        out_.warnings.push_back(msg);
        if (w.stop) {
          out_.stopped_early = true;
          out_.stop_reason = msg;
          return true;
        }
      }
      // beyond any fibre material: the model describes no muscle any more (a blow-up of the
      // heat balance: far more power than the muscle can lose), whatever stop_at_max says
      if (temp > w.ceiling) {
        const std::string msg = fmt::format(
            "{} temperature passed {} deg C at t = {:.4f} s ({:.6g} deg C at that sample), beyond "
            "what any fibre material survives (nylon 6,6 melts at about 260 deg C): the model "
            "no longer describes a muscle (more heating than it can lose? check the input and "
            "the heat loss); {}muscle.max_temperature above {} deg C moves this limit",
            who, w.ceiling, crossing(w.ceiling), temp, key, kBeyondAnyMaterial);
        out_.warnings.push_back(msg);
        out_.stopped_early = true;
        out_.stop_reason = msg;
        return true;
      }
      w.last_temp = temp;
    }
    return false;
  }
  // a muscle's temperature limit (model/muscle.hpp): crossed once per run, warned or stopped
  // at; the run stops above its ceiling in any case
  struct Limit {
    int actuator = 0;
    double t_max = 0.0, ceiling = kBeyondAnyMaterial;
    bool stop = false, crossed = false;
    double last_temp = -1e300;
  };
  std::vector<Limit> watches_;
};

// A run that needs more steps than simulation.max_steps stops (exit code 3) instead of crawling
// for hours: an explicit method on a very stiff system (a huge tendon offset, a tiny heat
// capacity), or a stiff solver that cannot get past a point.
// how often a run asks whether to stop (io/interrupt.hpp): every that many steps
constexpr long kInterruptPollSteps = 64;

long StepBudget(const SimulationOptions& o) { return static_cast<long>(o.max_steps); }

[[noreturn]] void TooManySteps(double t, const char* solver, double dt, long budget) {
  throw SimulationError(
      fmt::format("t = {:.6g} s: {} needed more than {:.3g} steps (simulation.max_steps; the last "
                  "step {:.3g} s): the system is too stiff for it or the parameters are not "
                  "physical; try solver = \"bdf\", check the parameters, or raise "
                  "simulation.max_steps",
                  t, solver, static_cast<double>(budget), dt),
      SimulationError::Reason::kStepBudget);
}

// The work budget (simulation.max_work; docs/solvers.md, "The work budget"): a run's work
// counted from what its steps did, each right-hand side, Jacobian, LU factorisation, accepted
// step and event sample weighted by what it costs on the reference machine (bench_budget
// measures the weights; they depend on the solver and on the model's size: its states, its
// actuators and the contact candidates every right-hand side tests). In units of 1 s of CPU
// there, so that max_work = 15 stops a run after about 15 s whatever the solver and the model;
// the count is the same on every machine and under any load, so whether a run stops, and
// where, never depends on them.
class WorkModel {
 public:
  WorkModel(const FingerSystem& sys, Solver solver) {
    const double candidates = ContactEvents(sys);
    const double actuators = static_cast<double>(sys.num_actuators() - 1);
    const double size = static_cast<double>(sys.size()) / 11.0;  // vector work grows with it
    const int s = static_cast<int>(solver);
    rhs_ = 1e-9 * (kRhs + kRhsPerActuator * actuators + kRhsPerCandidate * candidates);
    jacobian_ = 1e-9 * (kJac + kJacPerActuator * actuators + kJacPerCandidate * candidates);
    step_ = 1e-9 * kStep[s] * size;
    decomposition_ = 1e-9 * kDecomposition[s] * size * size;
    sample_ = 1e-9 * kSample[s] * size;
    output_ = 1e-9 * kOutput[s] * size;
  }
  /// the contact events among the model's own (FingerSystem::MakeEvents: the last ones), one
  /// per contact candidate
  static int ContactEvents(const FingerSystem& sys) {
    return sys.has_contact()
               ? ContactCandidates(sys.contact(), static_cast<int>(sys.objects().size()))
               : 0;
  }
  /// the work of one evaluation of an event's g (or g and its rate): a contact's clearance, or
  /// any other event's
  static double ValueWork(bool contact) { return 1e-9 * (contact ? kValueContact : kValue); }

  /// the work so far: steps accepted, the stepper's effort, dense-output states for events,
  /// event values (their work, summed), output samples
  double Of(long steps, const integration::Effort& e, long samples, double values,
            std::size_t outputs) const {
    return step_ * static_cast<double>(steps) + rhs_ * static_cast<double>(e.rhs) +
           jacobian_ * static_cast<double>(e.jacobians) +
           decomposition_ * static_cast<double>(e.decompositions) +
           sample_ * static_cast<double>(samples) + values + output_ * static_cast<double>(outputs);
  }

  // the weights, ns on the reference machine (bench_budget's calibration, docs/benchmarks.md,
  // "The work budget's weights"):
  // a right-hand side and an exact Jacobian of the finger with one actuator and no objects,
  // and what each further actuator and each contact candidate (an object against the
  // fingertip, or against each link's capsule) adds
  static constexpr double kRhs = 55.0, kRhsPerActuator = 60.0, kRhsPerCandidate = 105.0;
  static constexpr double kJac = 250.0, kJacPerActuator = 150.0, kJacPerCandidate = 1100.0;
  // per solver (Solver's order: rk45, rk4, bdf, rosenbrock), for 11 states: an accepted step's
  // own work (the solver's vector operations, step control), an LU factorisation, a
  // dense-output state for event location, an output sample
  static constexpr double kStep[4] = {200.0, 100.0, 2500.0, 400.0};
  static constexpr double kDecomposition[4] = {0.0, 0.0, 600.0, 100.0};
  static constexpr double kSample[4] = {45.0, 45.0, 45.0, 45.0};
  static constexpr double kOutput[4] = {60.0, 60.0, 60.0, 60.0};
  // an event value: a contact candidate's clearance, any other event's g
  static constexpr double kValueContact = 45.0, kValue = 60.0;

 private:
  double rhs_ = 0.0, jacobian_ = 0.0, step_ = 0.0, decomposition_ = 0.0, sample_ = 0.0,
         output_ = 0.0;
};

// The stall detector: every kStallWindow steps the driver compares the work the run would need
// at the pace of the last window to reach its end with what is left of its work budget; after
// kStallWindows windows in a row at a pace that would need more than kStallFactor times the
// rest of the budget, the run stops (exit code 3) at once, saying when, at what step size and
// what is stiff, instead of crawling on to the budget's end. Counted, not timed.
constexpr long kStallWindow = 10000;
constexpr int kStallWindows = 5;
constexpr double kStallFactor = 100.0;

// what may make a run stiff at (t, x): contact (which objects, how hard), locked stops, the
// events of the stalled stretch; "" if nothing of the kind
std::string StiffnessHint(const FingerSystem& sys, const State& x, const Mode& mode, long events,
                          long steps) {
  std::vector<std::string> what;
  if (sys.has_contact()) {
    const ContactForces cf = CalcContactForces(sys.finger(), sys.objects(), sys.contact(),
                                               x.segment<3>(idx::kQ), x.segment<3>(idx::kQd));
    if (cf.in_contact) {
      std::string objects;
      for (std::size_t o = 0; o < sys.objects().size(); ++o)
        if (cf.object_fn[o] != 0.0 || cf.object_ft[o] != 0.0)
          objects += fmt::format("{}{}", objects.empty() ? "" : ", ", o + 1);
      what.push_back(fmt::format(
          "the finger is in contact with object {} (normal force {:.3g} N; contact.stiffness = "
          "{:.3g}, exponent = {:.3g}, damping = {:.3g}, slip_velocity = {:.3g} m/s: a stiffer "
          "contact, a lower exponent or a smaller slip velocity needs smaller steps)",
          objects, cf.fn, sys.contact().stiffness, sys.contact().exponent, sys.contact().damping,
          sys.contact().slip_velocity));
    }
  }
  std::string locked;
  for (int j = 0; j < 3; ++j)
    if (mode.stop[static_cast<std::size_t>(j)] != 0)
      locked += fmt::format("{}q{}", locked.empty() ? "" : ", ", j + 1);
  if (!locked.empty()) what.push_back(fmt::format("{} rest on their stops", locked));
  if (events > 0)
    what.push_back(fmt::format("{} events in those {} steps (contacts made and lost, stops hit)",
                               events, steps));
  std::string out;
  for (std::size_t i = 0; i < what.size(); ++i) out += (i ? "; " : "") + what[i];
  return out;
}

// the input piece of segment [a, b], taken at its midpoint (immune to snapping)
Piece PieceOf(const FingerSystem& sys, double a, double b) {
  return sys.SegmentPiece(0.5 * (a + b));
}

// A falling event with a rate (Event::Rate) whose g stays positive at the samples of
// [from, tc] (BracketSignChange found no sign change) but dips to zero or below between two of
// them: where the rate turns from negative to positive between samples, its root (Illinois) is
// a minimum of g; if g <= 0 there, the bracket of the fall before it. `g_rate(t, g, rate)` gives
// both from one dense-output state; false if it has no rate. Returns true with the bracket.
template <class G, class GR>
bool BracketDip(double from, double tc, G&& g, GR&& g_rate, const rosenbrock::EventOptions& o,
                double& before, double& after, double& g_after) {
  if (!(tc > from)) return false;
  const int n = std::max(1, o.samples);
  double ta = from, ga = 0.0, ra = 0.0;
  if (!g_rate(ta, ga, ra)) return false;
  for (int k = 1; k <= n; ++k) {
    const double tb =
        k == n ? tc : from + (tc - from) * static_cast<double>(k) / static_cast<double>(n);
    double gb = 0.0, rb = 0.0;
    g_rate(tb, gb, rb);
    if (ga > 0.0 && gb > 0.0 && ra < 0.0 && rb > 0.0) {
      // the rate's root in (ta, tb): Illinois on the rate
      double t0 = ta, t1 = tb, f0 = ra, f1 = rb, gm = ga;
      int side = 0;
      const double tol = o.rel_tol * std::max({std::abs(from), std::abs(tc), tc - from});
      double tm = ta;
      for (int it = 0; it < o.max_iterations && t1 - t0 > tol; ++it) {
        tm = t1 - f1 * (t1 - t0) / (f1 - f0);
        if (!(tm > t0 && tm < t1) || it % 8 == 7) tm = 0.5 * (t0 + t1);
        if (!(tm > t0 && tm < t1)) break;
        double rm = 0.0;
        g_rate(tm, gm, rm);
        if (gm <= 0.0) break;  // below zero already: the fall is before tm
        if (rm < 0.0) {
          t0 = tm;
          f0 = rm;
          if (side == -1) f1 *= 0.5;
          side = -1;
        } else {
          t1 = tm;
          f1 = rm;
          if (side == +1) f0 *= 0.5;
          side = +1;
        }
      }
      if (gm <= 0.0 && tm > ta)
        return rosenbrock::BracketSignChange(ta, tm, g, rosenbrock::EventDirection::kFalling, o,
                                             before, after, g_after);
    }
    ta = tb;
    ga = gb;
    ra = rb;
  }
  return false;
}

// The dense-output states of the last few times asked for within one step: the events of a
// run sample the same times (BracketSignChange's equal sub-intervals), so each is interpolated
// once. Reset (n = 0) whenever the step or the window changes.
struct SampleCache {
  static constexpr int kSize = 8;
  int n = 0;
  double t[kSize] = {};
  State x[kSize];
  // the state at t: a cached one, or interpolated into `scratch` (and cached while there is room)
  long misses = 0;  // states interpolated (SolverStats::event_samples)
  const State& At(double time, Stepper& stepper, State& scratch) {
    for (int i = 0; i < n; ++i)
      if (t[i] == time) return x[i];
    stepper.Interpolate(time, scratch);
    ++misses;
    if (n == kSize) return scratch;
    t[n] = time;
    x[n] = scratch;
    return x[n++];
  }
};

// The events of a run: the model's own (FingerSystem::MakeEvents) and the caller's.
struct RunEvents {
  std::vector<std::unique_ptr<Event>> owned;
  std::vector<Event*> all;
};

// The one driver of every solver: segments between input breakpoints (the stepper restarted at
// each with the segment's input piece), output samples from the stepper's dense output, the step
// budget, events located on the dense output, statistics.
// The run's mode and input piece (run) are shared with the model's events: each segment starts
// with every event's SegmentStart, and the stepper (re)starts with the mode they leave.
// `value_work[e]`: the work of one evaluation of event e's g (WorkModel::ValueWork).
void Drive(const FingerSystem& sys, const State& x0, const SimulationOptions& o,
           const std::vector<double>& times, const std::vector<Event*>& events,
           const std::vector<double>& value_work, RunContext& run, Stepper& stepper, Recorder& rec,
           SimulationResult& out) {
  SolverStats& st = out.stats;
  std::vector<double> bounds = integration::SegmentBounds(sys, times, o.duration);
  // rk4 integrates up to its last sample, which may sit a rounding error past the duration
  if (o.solver == Solver::kRk4) bounds.back() = std::max(bounds.back(), times.back());
  if (!events.empty()) stepper.EnableInterpolation();
  const long budget = StepBudget(o);
  const WorkModel work(sys, o.solver);
  long values = 0;           // event values evaluated (SolverStats::event_values)
  double values_work = 0.0;  // and their work
  // the stall detector's window: where it began (step count, time, work, events)
  long window_steps = 0, window_events = 0;
  double window_t = 0.0, window_work = 0.0;
  int slow_windows = 0;
  double stall_t = 0.0;                     // the time the slow windows began at
  long stall_events = 0;                    // and the events then
  const rosenbrock::EventOptions locate{};  // 4 samples per step, then Illinois to 1e-13
  State x = x0, xe = x0;
  SampleCache samples;
  std::vector<char> found(events.size(), 0);
  std::vector<double> before(events.size(), 0.0), after(events.size(), 0.0);
  double g_after = 0.0;
  std::size_t k = 0;
  auto emit_until = [&](double t_end,
                        bool inclusive) {  // the samples up to t_end from the dense output
    std::size_t end = k;
    while (end < times.size() && (inclusive ? times[end] <= t_end : times[end] < t_end)) ++end;
    if (end == k) return true;
    const std::size_t count = end - k;
    stepper.InterpolateMany(&times[k], count, x0, rec.Append(count));
    const bool go = rec.Commit(&times[k], count);
    k = end;
    return go;
  };
  auto next_output = [&](double t, double b) {
    const auto it = std::upper_bound(times.begin(), times.end(), t);
    return it != times.end() && *it <= b ? *it : b;
  };
  auto segment_start = [&](double a, double b) {
    run.piece = PieceOf(sys, a, b);
    for (Event* e : events) e->SegmentStart(a, x);
  };
  segment_start(bounds[0], bounds[1]);
  if (!rec.Emit(times[k++], x)) return;
  auto finish = [&]() {
    // the work first: AddStats may fold the stepper's counters (bdf: CVODE's since a restart)
    st.work = work.Of(st.steps, stepper.effort(), samples.misses, values_work, k);
    stepper.AddStats(st);
    st.event_samples = samples.misses;
    st.event_values = values;
  };
  // with a controller, the samples at a segment's end come after the next segment's start (the
  // controller's sample there): a row at a sample time t_k shows sample k, not k - 1
  const bool sampled = sys.controlled();
  for (std::size_t s = 0; s + 1 < bounds.size(); ++s) {
    const double a = bounds[s], b = bounds[s + 1];
    if (s > 0) {
      segment_start(a, b);
      while (sampled && k < times.size() && times[k] <= a)
        if (!rec.Emit(times[k++], x)) return finish();
    }
    const bool hold_end = sampled && s + 2 < bounds.size();
    const Piece piece = run.piece;
    stepper.Start({a, b, next_output(a, b), piece, run.mode}, x);
    ++st.segments;
    while (stepper.time() < b) {
      stepper.Step();
      if (++st.steps > budget) {
        finish();  // the counters so far, for a caller that keeps `out` (bench_budget)
        TooManySteps(stepper.time(), stepper.name(), stepper.step_size(), budget);
      }
      if (st.steps % kInterruptPollSteps == 0) PollInterrupt();
      if (const double w = work.Of(st.steps, stepper.effort(), samples.misses, values_work, k);
          w > o.max_work) {
        const std::string hint = StiffnessHint(sys, stepper.state(), run.mode,
                                               st.events - window_events, st.steps - window_steps);
        finish();
        throw SimulationError(
            fmt::format("t = {:.6g} s: {} used up the work budget (simulation.max_work = {}, "
                        "about {} s of CPU: {} steps, the last {:.3g} s){}: the system is too "
                        "stiff for it or the parameters are not physical; raise "
                        "simulation.max_work to let it go on, try another solver, or check the "
                        "parameters",
                        stepper.time(), stepper.name(), FormatNumber(o.max_work),
                        FormatNumber(o.max_work), st.steps, stepper.step_size(),
                        hint.empty() ? "" : "; " + hint),
            SimulationError::Reason::kWorkBudget);
      } else if (st.steps - window_steps == kStallWindow) {
        // the pace of the last window: the work it would take to reach the end
        const double t_now = stepper.time(), advanced = t_now - window_t;
        const double needed = advanced > 0.0 ? (o.duration - t_now) / advanced * (w - window_work)
                                             : std::numeric_limits<double>::infinity();
        slow_windows = needed > kStallFactor * (o.max_work - w) ? slow_windows + 1 : 0;
        if (slow_windows == kStallWindows) {
          const long steps = kStallWindow * kStallWindows;
          const std::string hint =
              StiffnessHint(sys, stepper.state(), run.mode, st.events - stall_events, steps);
          finish();
          throw SimulationError(
              fmt::format(
                  "t = {:.6g} s: {} stalled: its last {} steps advanced {:.3g} s (steps of "
                  "{:.3g} s on average, the last {:.3g} s); at that pace the remaining {:.3g} s "
                  "need more than {:.0f} times what is left of the work budget "
                  "(simulation.max_work = {}){}: the system is too stiff for it or the "
                  "parameters are not physical; check the parameters, try another solver, or "
                  "raise simulation.max_work",
                  t_now, stepper.name(), steps, t_now - stall_t, (t_now - stall_t) / steps,
                  stepper.step_size(), o.duration - t_now, kStallFactor, FormatNumber(o.max_work),
                  hint.empty() ? "" : "; " + hint),
              SimulationError::Reason::kWorkBudget);
        }
        if (slow_windows == 0) {
          stall_t = t_now;
          stall_events = st.events;
        }
        window_events = st.events;
        window_steps = st.steps;
        window_t = t_now;
        window_work = w;
      }
      Recorder::CheckFinite(stepper.time(), stepper.state(), sys.size());
      const double tc = std::min(stepper.time(), b);
      // events: the first sign change of any g in (from, tc]
      double from = stepper.previous_time();
      bool restarted = false;
      while (!events.empty()) {
        // the dense-output states at the sample times of (from, tc], shared by every event (each
        // samples the same times; a run with three stops interpolated each state three times)
        samples.n = 0;
        // each event's bracket of its first sign change in (from, tc]; the earliest right end
        double t_hit = 0.0;
        bool any = false;
        for (std::size_t e = 0; e < events.size(); ++e) {
          const Event& ev = *events[e];
          if (!ev.located()) {
            found[e] = 0;
            continue;
          }
          const double vw = value_work[e];
          auto g = [&](double t) {
            ++values;
            values_work += vw;
            return ev.Value(t, samples.At(t, stepper, xe));
          };
          const auto dir =
              ev.direction() == EventDirection::kRising    ? rosenbrock::EventDirection::kRising
              : ev.direction() == EventDirection::kFalling ? rosenbrock::EventDirection::kFalling
                                                           : rosenbrock::EventDirection::kEither;
          found[e] =
              rosenbrock::BracketSignChange(from, tc, g, dir, locate, before[e], after[e], g_after);
          if (!found[e] && dir == rosenbrock::EventDirection::kFalling && ev.has_rate()) {
            auto g_rate = [&](double t, double& gv, double& rv) {
              ++values;
              values_work += vw;
              const State& xs = samples.At(t, stepper, xe);
              gv = ev.Value(t, xs);
              return ev.Rate(t, xs, rv);
            };
            found[e] = BracketDip(from, tc, g, g_rate, locate, before[e], after[e], g_after);
          }
          if (found[e] && (!any || after[e] < t_hit)) t_hit = after[e];
          any = any || found[e];
        }
        if (!any) break;
        if (!emit_until(t_hit, false)) return finish();
        // every event whose sign changed by t_hit happens there, in the order they were given
        State xh = x0;
        stepper.Interpolate(t_hit, xh);
        EventAction action = EventAction::kContinue;
        for (std::size_t e = 0; e < events.size() && action != EventAction::kStop; ++e) {
          if (!found[e] || !(before[e] < t_hit)) continue;
          ++st.events;
          const EventOutcome outcome = events[e]->Apply(t_hit, xh);
          if (outcome.action == EventAction::kStop) {
            out.stopped_early = true;
            out.stop_reason = outcome.message.empty()
                                  ? fmt::format("an event stopped the run at t = {:.6g} s", t_hit)
                                  : outcome.message;
            action = EventAction::kStop;
          } else {
            if (!outcome.message.empty()) out.warnings.push_back(outcome.message);
            if (outcome.action == EventAction::kRestart) action = EventAction::kRestart;
          }
        }
        if (action == EventAction::kStop) return finish();
        if (action == EventAction::kRestart) {
          Recorder::CheckFinite(t_hit, xh, sys.size());
          stepper.Start({t_hit, b, next_output(t_hit, b), piece, run.mode}, xh);
          if (!emit_until(t_hit, true)) return finish();
          restarted = true;
          break;
        }
        from = t_hit;  // kContinue: look for the next ones in the rest of the step
      }
      if (restarted) continue;
      if (!emit_until(tc, !(hold_end && tc >= b))) return finish();
    }
    if (stepper.time() == b)
      x = stepper.state();
    else
      stepper.Interpolate(b, x);
  }
  finish();
  // the last sample may sit a rounding error beyond the last segment end
  while (k < times.size()) {
    if (!rec.Emit(times[k++], x)) return;
  }
}

RunEvents MakeRunEvents(const FingerSystem& sys, RunContext& run, std::span<Event* const> extra) {
  RunEvents ev;
  ev.owned = sys.MakeEvents(run);
  for (auto& e : ev.owned) ev.all.push_back(e.get());
  for (Event* e : extra) ev.all.push_back(e);
  return ev;
}

}  // namespace

State StartState(const FingerSystem& system, const Config& config) {
  State x = system.MakeState(config.initial.q, config.initial.dq);
  if (config.initial.equilibrium && !system.isometric()) {
    const EquilibriumResult eq = SolveStaticEquilibrium(system, config.initial.q);
    if (!eq.converged)
      throw InputError(
          fmt::format("{}initial.equilibrium: no static equilibrium found from initial.q under the "
                      "t = 0 input (Newton did not converge); give initial.q instead",
                      config.source.empty() ? std::string() : config.source.string() + ": "));
    x.segment<3>(idx::kQd).setZero();
    x.segment<3>(idx::kQ) = eq.q;
    const FingerParams& f = config.finger;
    for (int i = 0; f.has_limits() && i < 3; ++i) {
      const Eigen::Vector2d& r = f.joint_limits[static_cast<std::size_t>(i)];
      if (!(eq.q[i] >= r[0] && eq.q[i] <= r[1]))
        throw InputError(fmt::format(
            "{}initial.equilibrium: the static equilibrium without stops has q{} = {:.6g} rad, "
            "outside finger.joint_limits[{}] = [{}, {}] rad; give initial.q instead",
            config.source.empty() ? std::string() : config.source.string() + ": ", i + 1, eq.q[i],
            i, r[0], r[1]));
    }
  }
  return x;
}

SimulationResult Simulate(const FingerSystem& system, const Config& config) {
  return Simulate(system, StartState(system, config), config.simulation);
}

SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options) {
  return Simulate(system, x0, options, OutputTimes(options.duration, options.output_dt));
}

SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options, const std::vector<double>& times) {
  return Simulate(system, x0, options, times, {});
}

SimulationResult Simulate(const FingerSystem& system, const State& x0,
                          const SimulationOptions& options, const std::vector<double>& times,
                          std::span<Event* const> events) {
  SimulationResult out;
  SimulateInto(system, x0, options, times, events, out);
  return out;
}

void SimulateInto(const FingerSystem& system, const Config& config, SimulationResult& out) {
  SimulateInto(system, StartState(system, config), config.simulation,
               OutputTimes(config.simulation.duration, config.simulation.output_dt), {}, out);
}

void SimulateInto(const FingerSystem& system, const State& x0, const SimulationOptions& options,
                  const std::vector<double>& times, std::span<Event* const> events,
                  SimulationResult& out) {
  if (times.empty() || times.front() != 0.0 || times.back() > options.duration * (1 + 1e-12))
    throw InputError("output times must start at 0 s and end at most at simulation.duration");
  if (times.size() > kMaxOutputSamples)
    throw InputError(fmt::format("output times: {} samples, expected at most {:.3g}", times.size(),
                                 static_cast<double>(kMaxOutputSamples)));
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1]))
      throw InputError(
          fmt::format("output times must increase: {} s follows {} s", times[i], times[i - 1]));
  out.t.clear();  // keeping the vectors' capacity
  out.x.clear();
  out.modes.clear();
  out.stats = SolverStats{};
  out.warnings.clear();
  out.stopped_early = false;
  out.stop_reason.clear();
  out.t.reserve(times.size());
  out.x.reserve(times.size());
  RunContext run;
  const bool modes = system.hard_stops() || system.controlled();
  // the modes too: grown sample by sample, their vector (about 100 bytes a sample) was moved
  // and its new memory faulted in at every doubling, which doubled a run with hard stops
  if (modes) out.modes.reserve(times.size());
  Recorder rec(system, out, modes ? &run.mode : nullptr);
  std::unique_ptr<Stepper> stepper;
  switch (options.solver) {
    case Solver::kRk45:
      stepper = integration::MakeRk45(system, options);
      break;
    case Solver::kRk4:
      stepper = integration::MakeRk4(system, options, times);
      break;
    case Solver::kBdf:
      stepper = integration::MakeBdf(system, options);
      break;
    case Solver::kRosenbrock:
      stepper = integration::MakeRosenbrock(system, options);
      break;
  }
  const RunEvents ev = MakeRunEvents(system, run, events);
  // the contact events are the last of the model's own
  std::vector<double> value_work(ev.all.size(), WorkModel::ValueWork(false));
  const std::size_t contact = static_cast<std::size_t>(WorkModel::ContactEvents(system));
  for (std::size_t e = ev.owned.size() - contact; e < ev.owned.size(); ++e)
    value_work[e] = WorkModel::ValueWork(true);
  Drive(system, x0, options, times, ev.all, value_work, run, *stepper, rec, out);
  if (const ControlState& c = run.mode.control; system.controlled() && c.supervisor_acts > 0)
    out.warnings.push_back(fmt::format(
        "controller: the temperature supervisor switched the output off {} time{} (first at "
        "t = {:.4f} s): the muscle went above controller.max_temperature = {} deg C",
        c.supervisor_acts, c.supervisor_acts == 1 ? "" : "s", c.supervisor_first,
        FormatNumber(system.controller().max_temperature)));
}

}  // namespace tcpfinger
