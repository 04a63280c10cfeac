#include "tcpfinger/analysis/tune.hpp"

#include <fmt/format.h>
#include <nlopt.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <set>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"

#include "../model/controller.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger::analysis {

StepModel FitStepModel(const std::vector<double>& t, const std::vector<double>& y, double t_step,
                       double u_step) {
  StepModel m;
  m.u_step = u_step;
  m.t_step = t_step;
  std::size_t i0 = 0;
  while (i0 + 1 < t.size() && t[i0 + 1] <= t_step) ++i0;
  m.y0 = y[i0];
  m.y_final = y.back();
  const double change = m.y_final - m.y0;
  if (!(std::abs(change) > 0.0) || u_step == 0.0)
    throw InputError("the step response does not change: no model to fit");
  m.gain = change / u_step;
  auto crossing = [&](double fraction) {
    const double level = fraction * std::abs(change);
    const double sign = change > 0 ? 1.0 : -1.0;
    for (std::size_t i = i0 + 1; i < t.size(); ++i) {
      const double b = sign * (y[i] - m.y0);
      if (b < level) continue;
      const double a = sign * (y[i - 1] - m.y0);
      return t[i - 1] + (t[i] - t[i - 1]) * (level - a) / (b - a) - t_step;
    }
    throw InputError(
        fmt::format("the step response never covers {} % of its change", 100 * fraction));
  };
  // 1 - e^(-1/3) = 28.3 % and 1 - e^(-1) = 63.2 %: exact for a first-order response
  m.t28 = crossing(1.0 - std::exp(-1.0 / 3.0));
  m.t63 = crossing(1.0 - std::exp(-1.0));
  m.time_constant = 1.5 * (m.t63 - m.t28);
  m.dead_time = std::max(0.0, m.t63 - m.time_constant);
  return m;
}

StepModel StepTest(const Config& config, std::optional<double> u_step, double duration) {
  const ControllerParams& k = config.controller;
  if (!k.enabled())
    throw InputError(
        fmt::format("{}: no [controller] table: nothing to tune", config.source.string()));
  const double u0 = k.output_min;
  const double u1 = u_step.value_or(0.5 * (k.output_min + k.output_max));
  if (!(u1 > u0 && u1 <= k.output_max))
    throw InputError(
        fmt::format("--step {}: expected a step above output_min = {} and at most "
                    "output_max = {}",
                    FormatNumber(u1), FormatNumber(u0), FormatNumber(k.output_max)));
  if (!(duration > 1.0))
    throw InputError(fmt::format("--step-duration {}: expected more than the 1 s before the step",
                                 FormatNumber(duration)));
  // the plant alone, open loop: the controller's output as a step at t = 1 s
  Config open = config;
  open.controller = ControllerParams{};
  InputSpec& step = open.actuators.at(0).input;
  step = InputSpec{};
  step.quantity = k.quantity;
  step.profile.kind = ProfileKind::kStep;
  step.profile.before = u0;
  step.profile.value = u1;
  step.profile.t0 = 1.0;
  open.simulation.duration = duration;
  open.simulation.output_dt = std::min(k.sample_time, duration / 1000.0);
  ValidateConfig(open, config.source.string() + " (the open-loop step test)");
  const FingerSystem system(open);
  const SimulationResult r = Simulate(system, open);
  if (r.stopped_early)
    throw SimulationError(fmt::format("the open-loop step test stopped early: {}", r.stop_reason));
  // the controlled signal as the controller would measure it (model/controller.hpp)
  const std::vector<double>& t = r.t;
  std::vector<double> y(t.size());
  for (std::size_t i = 0; i < t.size(); ++i)
    y[i] = MeasureSignal(system, k.measure, t[i], r.x[i], system.SegmentPiece(t[i]),
                         r.modes.empty() ? Mode{} : r.modes[i]);
  // settled: the last 10 % moves y by less than 1 % of its change
  const double change = y.back() - y.front();
  double lo = y.back(), hi = y.back();
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= 0.9 * duration) lo = std::min(lo, y[i]), hi = std::max(hi, y[i]);
  if (!(hi - lo <= 0.01 * std::abs(change)))
    throw InputError(fmt::format(
        "the open-loop step response has not settled in {} s (the last 10 % moves it by {:.3g} "
        "of {:.3g}): give a longer --step-duration",
        FormatNumber(duration), hi - lo, change));
  return FitStepModel(t, y, 1.0, u1 - u0);
}

namespace {

std::string ModelSummary(const ControllerParams& k, const StepModel& m, double duration) {
  const std::string yu = MeasureUnit(k.measure), uu = QuantityUnit(k.quantity);
  return fmt::format(
      "open-loop step of {} from {} to {} {} at t = 1 s ({} s):\n"
      "  FOPDT model: K = {:.6g} {}/{}, tau = {:.6g} s, theta = {:.6g} s (two-point: t28 = "
      "{:.6g} s, t63 = {:.6g} s); y0 = {:.6g} {} at u = {}\n",
      QuantityName(k.quantity), FormatNumber(k.output_min), FormatNumber(k.output_min + m.u_step),
      uu, FormatNumber(duration), m.gain, yu, uu, m.time_constant, m.dead_time, m.t28, m.t63, m.y0,
      yu, FormatNumber(k.output_min));
}

}  // namespace

RuleTuning TuneSimc(const Config& config, std::optional<double> tau_c, std::optional<double> u_step,
                    double duration) {
  RuleTuning s;
  s.method = "simc";
  s.model = StepTest(config, u_step, duration);
  const StepModel& m = s.model;
  s.tau_c = tau_c.value_or(std::max(m.dead_time, 0.25 * m.time_constant));
  if (!(s.tau_c > 0))
    throw InputError(
        fmt::format("--tau-c {}: expected a positive time in s", FormatNumber(s.tau_c)));
  const double kc = m.time_constant / (m.gain * (s.tau_c + m.dead_time));
  const double tau_i = std::min(m.time_constant, 4.0 * (s.tau_c + m.dead_time));
  s.kp = kc;
  s.ki = kc / tau_i;
  s.kd = 0.0;
  s.derivative_filter = config.controller.derivative_filter;
  const ControllerParams& k = config.controller;
  const std::string yu = MeasureUnit(k.measure), uu = QuantityUnit(k.quantity);
  s.summary = ModelSummary(k, m, duration) +
              fmt::format(
                  "  SIMC PI with tau_c = {:.6g} s: kp = {:.6g} {}/{}, ki = {:.6g} {}/({} "
                  "s), kd = 0\n",
                  s.tau_c, s.kp, uu, yu, s.ki, uu, yu);
  return s;
}

RuleTuning TuneZieglerNichols(const Config& config, std::optional<double> u_step, double duration) {
  RuleTuning s;
  s.method = "zn";
  s.model = StepTest(config, u_step, duration);
  const StepModel& m = s.model;
  if (!(m.dead_time > 0))
    throw InputError(fmt::format(
        "{}: the step response has no dead time (theta = 0): the Ziegler-Nichols rules divide by "
        "it; use --method simc",
        config.source.string()));
  const double td = 0.5 * m.dead_time, ti = 2.0 * m.dead_time;
  s.kp = 1.2 * m.time_constant / (m.gain * m.dead_time);
  s.ki = s.kp / ti;
  s.kd = s.kp * td;
  s.derivative_filter = td / 10.0;
  const ControllerParams& k = config.controller;
  const std::string yu = MeasureUnit(k.measure), uu = QuantityUnit(k.quantity);
  s.summary = ModelSummary(k, m, duration) +
              fmt::format(
                  "  Ziegler-Nichols PID (T_I = 2 theta = {:.6g} s, T_D = theta / 2 = {:.6g} s): "
                  "kp = {:.6g} {}/{}, ki = {:.6g} {}/({} s), kd = {:.6g} {} s/{}, "
                  "derivative_filter = T_D / 10 = {:.6g} s\n",
                  ti, td, s.kp, uu, yu, s.ki, uu, yu, s.kd, uu, yu, s.derivative_filter);
  return s;
}

ControlMetrics ClosedLoopMetrics(const Config& config, const std::string& label) {
  const FingerSystem system(config);
  const SimulationResult r = Simulate(system, config);
  if (r.stopped_early)
    throw SimulationError(
        fmt::format("{}: the closed loop stopped early: {}", label, r.stop_reason));
  return ComputeControlMetrics(
      ControlSeriesOf(MakeTable(system, r), label),
      std::array<double, 2>{config.controller.output_min, config.controller.output_max});
}

// --- [tune] ---------------------------------------------------------------------------------

namespace {

nlopt_algorithm AlgorithmOf(const std::string& name) {
  if (name == "bobyqa") return NLOPT_LN_BOBYQA;
  if (name == "sbplx") return NLOPT_LN_SBPLX;
  if (name == "cobyla") return NLOPT_LN_COBYLA;
  return NLOPT_LN_NELDERMEAD;
}

// `base` following reference r for its duration
Config ForReference(const Config& base, const TuneReference& r) {
  Config c = base;
  c.controller.reference = r.reference;
  c.simulation.duration = r.duration;
  return c;
}

double& GainOf(ControllerParams& c, const std::string& name) {
  if (name == "kp") return c.kp;
  if (name == "ki") return c.ki;
  if (name == "kd") return c.kd;
  if (name == "derivative_filter") return c.derivative_filter;
  return c.feedforward_gain;
}

}  // namespace

TuneSpec MakeTuneSpec(const Config& config) {
  const std::string file = config.source.string();
  if (!config.tune.given)
    throw InputError(fmt::format(
        "{}: tune: missing [tune] table: the optimiser needs tune.parameters (docs/control.md, "
        "\"Tuning\"); --method simc or zn needs none",
        file));
  if (!config.controller.enabled())
    throw InputError(fmt::format("{}: no [controller] table: nothing to tune", file));
  const Config base = ModelOnly(config);  // every run of the tuning copies it
  TuneSpec s;
  static_cast<TuneTable&>(s) = config.tune;
  s.base = base;
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(fmt::format("{}: {}: {}", WhereGiven(config, key), key, what));
  };
  if (std::isfinite(s.temperature_limit) &&
      base.actuators.at(0).muscle.model != MuscleKind::kThermal)
    fail("tune.temperature_limit", "expected a thermal muscle: the limit is on its temperature");
  // the free gains: the start defaults to the controller's, within the bounds
  for (std::size_t i = 0; i < s.parameters.size(); ++i) {
    TuneParameter& par = s.parameters[i];
    ControllerParams c = base.controller;
    const bool has_start = std::isfinite(par.start);
    if (!has_start) par.start = GainOf(c, par.name);
    const std::string start_what =
        has_start ? "start" : fmt::format("controller.{} (no start given)", par.name);
    if (par.start < par.min || par.start > par.max)
      fail(fmt::format("tune.parameters[{}].{}", i, par.start < par.min ? "min" : "max"),
           fmt::format("the bounds [{}, {}] do not hold {} = {}", FormatNumber(par.min),
                       FormatNumber(par.max), start_what, FormatNumber(par.start)));
  }
  // the references: [[tune.reference]] tables, or the controller's own
  if (s.references.empty())
    s.references.push_back(
        {"controller.reference", base.controller.reference, base.simulation.duration});
  else
    for (std::size_t i = 0; i < s.references.size(); ++i) {
      TuneReference& ref = s.references[i];
      if (ref.name.empty()) ref.name = fmt::format("reference {}", i);
      if (std::isnan(ref.duration)) ref.duration = base.simulation.duration;
      const std::string key = fmt::format("tune.reference[{}]", i);
      if (auto v = FindViolation(ForReference(base, ref)))
        throw InputError(
            fmt::format("{}: {}: {}: {}", WhereGiven(config, key), key, v->key, v->message));
    }
  // the start must be a valid controller
  Config c = base;
  for (const auto& par : s.parameters) GainOf(c.controller, par.name) = par.start;
  if (auto v = FindViolation(c))
    throw InputError(fmt::format("{}: tune.parameters: the start gives an invalid config: {}: {}",
                                 WhereGiven(config, "tune"), v->key, v->message));
  return s;
}

TuneSpec LoadTuneSpec(const std::filesystem::path& path, const Config& base) {
  return MakeTuneSpec(WithAnalysisTable(base, "tune", ReadInputFile(path, "config file"), path));
}

namespace {

Config WithValues(const TuneSpec& spec, const std::vector<double>& values) {
  Config c = spec.base;
  for (std::size_t i = 0; i < spec.parameters.size(); ++i)
    GainOf(c.controller, spec.parameters[i].name) = values[i];
  return c;
}

// one closed-loop run of reference r: its metrics, or the reason it failed
ControlMetrics RunReference(const Config& tuned, const TuneReference& ref, std::string& failure) {
  const Config c = ForReference(tuned, ref);
  try {
    if (auto v = FindViolation(c)) {
      failure = fmt::format("{}: {}", v->key, v->message);
      return {};
    }
    return ClosedLoopMetrics(c, ref.name);
  } catch (const SimulationError& e) {
    failure = e.what();
  } catch (const InputError& e) {
    failure = e.what();
  }
  return {};
}

double RawCost(const TuneSpec& spec, const ControlMetrics& m) {
  switch (spec.cost) {
    case TuneCost::kIse:
      return m.ise;
    case TuneCost::kItae:
      return m.itae;
    case TuneCost::kIae:
      break;
  }
  return m.iae;
}

constexpr double kFailedCost = 1e3;

}  // namespace

TuneEvaluation EvaluateTune(const TuneSpec& spec, const std::vector<double>& values,
                            const TuneEvaluation* start) {
  TuneEvaluation ev;
  ev.values = values;
  const Config tuned = WithValues(spec, values);
  const int n = static_cast<int>(spec.references.size());
  ev.metrics.assign(spec.references.size(), ControlMetrics{});
  std::vector<std::string> failures(spec.references.size());
  std::vector<std::exception_ptr> errors(spec.references.size());
  const int threads = ResolveThreads(spec.threads);
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, std::min(threads, n)))
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {  // nothing may leave the parallel region (std::terminate): rethrown below
      ev.metrics[k] = RunReference(tuned, spec.references[k], failures[k]);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  for (std::size_t i = 0; i < failures.size(); ++i)
    if (!failures[i].empty() && ev.failure.empty())
      ev.failure = fmt::format("{}: {}", spec.references[i].name, failures[i]);
  if (!ev.failure.empty()) {
    ev.cost = kFailedCost;
    return ev;
  }
  double total = 0.0;
  for (std::size_t i = 0; i < ev.metrics.size(); ++i) {
    const ControlMetrics& m = ev.metrics[i];
    const double raw = RawCost(spec, m);
    ev.raw.push_back(raw);
    const double c0 = start ? start->raw[i] : raw;
    double part = c0 > 0 ? raw / c0 : 1.0;
    if (std::isfinite(spec.overshoot_limit) && std::isfinite(m.overshoot))
      part += spec.overshoot_weight * std::max(0.0, m.overshoot - spec.overshoot_limit);
    if (std::isfinite(spec.temperature_limit) && std::isfinite(m.peak_temperature))
      part += spec.temperature_weight * std::max(0.0, m.peak_temperature - spec.temperature_limit);
    if (spec.energy_weight > 0 && std::isfinite(m.energy)) {
      const double e0 = start ? start->metrics[i].energy : m.energy;
      part += spec.energy_weight * (e0 > 0 ? m.energy / e0 : 0.0);
    }
    total += part;
  }
  ev.cost = total / static_cast<double>(ev.metrics.size());
  if (!std::isfinite(ev.cost)) {
    ev.failure = "the cost is not finite";
    ev.cost = kFailedCost;
  }
  return ev;
}

namespace {

struct OptimiserState {
  const TuneSpec* spec;
  const TuneEvaluation* start;
  const TuneProgress* progress;
  TuneResult* result;
  std::exception_ptr error;
  nlopt_opt opt;
  std::vector<double> z0;  // the start, scaled: NLopt's first call, already evaluated
};

double Objective(unsigned n, const double* z, double* grad, void* data) {
  auto* st = static_cast<OptimiserState*>(data);
  (void)grad;  // derivative-free algorithms only
  if (std::equal(st->z0.begin(), st->z0.end(), z)) return st->start->cost;
  try {
    std::vector<double> x(n);
    for (unsigned i = 0; i < n; ++i) {
      const TuneParameter& p = st->spec->parameters[i];
      x[i] = std::clamp(p.min + z[i] * (p.max - p.min), p.min, p.max);
    }
    TuneEvaluation ev = EvaluateTune(*st->spec, x, st->start);
    TuneResult& r = *st->result;
    ++r.evaluations;
    r.history.push_back(ev.cost);
    if (ev.failure.empty() && ev.cost < r.best.cost) r.best = std::move(ev);
    if (*st->progress) (*st->progress)(r.evaluations, r.history.back(), r.best.cost);
    return r.history.back();
  } catch (...) {
    st->error = std::current_exception();
    nlopt_force_stop(st->opt);
    return kFailedCost;
  }
}

std::string ResultText(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "converged";
    case NLOPT_STOPVAL_REACHED:
      return "reached the stop value";
    case NLOPT_FTOL_REACHED:
      return "the cost changed by less than its tolerance";
    case NLOPT_XTOL_REACHED:
      return "the gains moved by less than tune.tolerance";
    case NLOPT_MAXEVAL_REACHED:
      return "reached tune.max_evaluations";
    case NLOPT_MAXTIME_REACHED:
      return "reached the time limit";
    case NLOPT_ROUNDOFF_LIMITED:
      return "limited by round-off";
    case NLOPT_FORCED_STOP:
      return "stopped";
    default:
      return fmt::format("NLopt failed (code {})", static_cast<int>(r));
  }
}

}  // namespace

TuneResult TuneOptimize(const TuneSpec& spec, const TuneProgress& progress) {
  const std::size_t n = spec.parameters.size();
  std::vector<double> x0(n);
  for (std::size_t i = 0; i < n; ++i) x0[i] = spec.parameters[i].start;
  TuneResult result;
  result.start = EvaluateTune(spec, x0);
  if (!result.start.failure.empty())
    throw SimulationError(fmt::format("{}: the closed loop with the start gains fails: {}",
                                      spec.base.source.string(), result.start.failure));
  for (std::size_t i = 0; i < spec.references.size(); ++i) {
    const ControlMetrics& m = result.start.metrics[i];
    const std::string& name = spec.references[i].name;
    if (std::isfinite(spec.overshoot_limit) && !std::isfinite(m.overshoot))
      result.notes.push_back(fmt::format(
          "tune.overshoot_limit does not apply to '{}': it ends without a held final value, so "
          "it has no overshoot",
          name));
    if (spec.energy_weight > 0 && !(m.energy > 0))
      result.notes.push_back(fmt::format(
          "tune.energy_weight does not apply to '{}': its run has no electrical energy", name));
    if (!(result.start.raw[i] > 0))
      result.notes.push_back(fmt::format(
          "the cost of '{}' is 0 at the start: its term counts 1 whatever the gains", name));
  }
  result.evaluations = 1;
  result.history.push_back(result.start.cost);
  result.best = result.start;
  if (progress) progress(1, result.start.cost, result.start.cost);
  // the search runs on z in [0, 1]^n, x = min + z (max - min): every gain on the same scale
  nlopt_opt opt = nlopt_create(AlgorithmOf(spec.algorithm), static_cast<unsigned>(n));
  if (!opt) throw std::runtime_error("NLopt: cannot create the optimiser");
  std::vector<double> z(n), lo(n, 0.0), hi(n, 1.0), step(n), xtol(n, spec.tolerance);
  for (std::size_t i = 0; i < n; ++i) {
    const TuneParameter& p = spec.parameters[i];
    z[i] = (p.start - p.min) / (p.max - p.min);
    // the first steps: a fifth of the range, into the box
    step[i] = z[i] + 0.2 <= 1.0 ? 0.2 : -0.2;
  }
  OptimiserState st{&spec, &result.start, &progress, &result, nullptr, opt, z};
  // NLopt's own count includes its first call at the start, which costs no run here
  const nlopt_result set[] = {
      nlopt_set_lower_bounds(opt, lo.data()),       nlopt_set_upper_bounds(opt, hi.data()),
      nlopt_set_initial_step(opt, step.data()),     nlopt_set_xtol_abs(opt, xtol.data()),
      nlopt_set_maxeval(opt, spec.max_evaluations), nlopt_set_min_objective(opt, Objective, &st)};
  for (const nlopt_result r : set)
    if (r < 0) {
      nlopt_destroy(opt);
      throw std::runtime_error(
          fmt::format("NLopt refused the optimiser's settings (code {})", static_cast<int>(r)));
    }
  double f = 0.0;
  const nlopt_result code = nlopt_optimize(opt, z.data(), &f);
  nlopt_destroy(opt);
  if (st.error) std::rethrow_exception(st.error);
  if (code < 0 && code != NLOPT_ROUNDOFF_LIMITED)
    throw SimulationError(fmt::format("{}: tune: the optimiser failed: {} after {} evaluations",
                                      spec.base.source.string(), ResultText(code),
                                      result.evaluations));
  result.stop_reason = ResultText(code);
  result.tuned = WithValues(spec, result.best.values);
  return result;
}

}  // namespace tcpfinger::analysis
