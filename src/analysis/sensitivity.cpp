#include "tcpfinger/analysis/sensitivity.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "../integration/sensitivities.hpp"
#include "../io/json.hpp"
#include "plan_reader.hpp"
#include "tcpfinger/analysis/stats.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config_files.hpp"

namespace tcpfinger::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// the element paths a parameter path scales in `c`: "finger.damping" -> finger.damping[0..2],
// "actuator[1].moment_arms" -> actuator[1].moment_arms[0..2]; a number: the path itself
std::vector<std::string> Elements(const Config& c, const std::string& path) {
  if (!path.empty() && path.back() == ']') return {path};
  std::vector<std::string> out;
  for (int k = 0; k < 3; ++k) {
    const std::string e = fmt::format("{}[{}]", path, k);
    try {
      (void)GetConfigValue(c, e);
    } catch (const InputError&) {
      break;  // not an array, or past its end
    }
    out.push_back(e);
  }
  if (out.empty()) out.push_back(path);
  return out;
}

}  // namespace

SensitivitySpec MakeSensitivitySpec(const Config& config) {
  detail::NeedTable(config, config.sensitivity.given, "sensitivity", "parameters and outputs");
  const SensitivityTable& t = config.sensitivity;
  SensitivitySpec spec;
  spec.parameters = t.parameters;
  spec.method = t.method;
  if (spec.method != SensitivityMethod::kOat) {
    // the schema checked the design's keys; the paths need the model
    for (std::size_t i = 0; i < spec.parameters.size(); ++i)
      detail::CheckParameterPath(config, fmt::format("sensitivity.parameters[{}]", i),
                                 spec.parameters[i]);
    spec.low = t.low;
    spec.high = t.high;
    spec.samples = t.samples;
    spec.second_order = t.second_order;
    spec.trajectories = static_cast<int>(t.trajectories);
    spec.levels = static_cast<int>(t.levels);
    spec.seed = t.seed;
    spec.bootstrap = static_cast<int>(t.bootstrap);
    if (spec.parameters.size() > static_cast<std::size_t>(gsa::kMaxInputs))
      detail::FailAt(config, "sensitivity.parameters",
                     fmt::format("{} parameters: expected at most {}", spec.parameters.size(),
                                 gsa::kMaxInputs));
    detail::ExperimentAndOutputs(config, "sensitivity", t.plan, spec);
    return spec;
  }
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const std::string key = fmt::format("sensitivity.parameters[{}]", i);
    const std::string& p = spec.parameters[i];
    detail::CheckParameterPath(config, key, p);
    const double p0 = GetConfigValue(config, Elements(config, p).front());
    if (!std::isfinite(p0))
      detail::FailAt(config, key,
                     fmt::format("{} has no nominal number in the config (not given, or given as "
                                 "a table such as muscle.thermal_strain's): a relative "
                                 "perturbation needs one (give a number, or sweep it)",
                                 Elements(config, p).front()));
    if (p0 == 0)
      detail::FailAt(config, key,
                     fmt::format("the nominal value of {} is 0: a relative perturbation of +/- "
                                 "percent is undefined (sweep it instead)",
                                 Elements(config, p).front()));
  }
  spec.exact = t.exact;
  spec.percent = t.percent;
  detail::ExperimentAndOutputs(config, "sensitivity", t.plan, spec);
  return spec;
}

void AddSensitivityInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                          const Config& base, const SensitivitySpec& spec) {
  AddConfigInputs(inputs, config_path, base);
  inputs.push_back({spec.experiment, "the experiment file", "(sensitivity.experiment)"});
}

SensitivitySpec ParseSensitivitySpec(const std::string& text, const std::filesystem::path& source,
                                     const Config& base) {
  return MakeSensitivitySpec(WithAnalysisTable(base, "sensitivity", text, source));
}

SensitivitySpec ReadSensitivitySpec(const std::filesystem::path& config_file, const Config& base) {
  return ParseSensitivitySpec(ReadInputFile(config_file, "config file"), config_file, base);
}

long SensitivityRunCount(const SensitivitySpec& spec) {
  const int d = static_cast<int>(spec.parameters.size());
  switch (spec.method) {
    case SensitivityMethod::kSobol:
      return gsa::SaltelliRows({d, spec.samples, spec.second_order, spec.seed});
    case SensitivityMethod::kMorris:
      return static_cast<long>(spec.trajectories) * (d + 1);
    case SensitivityMethod::kOat:
      break;
  }
  return 1 + 2 * static_cast<long>(spec.parameters.size());
}

Config SensitivityConfig(const Config& base, const SensitivitySpec& spec, long run) {
  if (spec.method != SensitivityMethod::kOat)
    return GlobalSensitivityConfig(base, spec, GlobalSensitivityDesign(spec), run);
  if (run < 0 || run >= SensitivityRunCount(spec))
    throw InputError(
        fmt::format("sensitivity: run {} out of range [0, {})", run, SensitivityRunCount(spec)));
  Config c = base;
  if (run == 0) return c;
  const auto j = static_cast<std::size_t>((run - 1) / 2);
  const double h = spec.percent / 100.0;
  const double factor = run % 2 == 1 ? 1.0 - h : 1.0 + h;
  for (const auto& e : Elements(base, spec.parameters[j]))
    SetConfigValue(c, e, GetConfigValue(base, e) * factor);
  return c;
}

namespace {

// one output's entries ranked by |S| (NaN last), appended to `out`
void RankInto(std::vector<SensitivityEntry>& group, std::vector<SensitivityEntry>& out) {
  std::stable_sort(group.begin(), group.end(),
                   [](const SensitivityEntry& a, const SensitivityEntry& b) {
                     const bool an = std::isnan(a.s), bn = std::isnan(b.s);
                     if (an != bn) return bn;
                     return !an && std::abs(a.s) > std::abs(b.s);
                   });
  for (std::size_t i = 0; i < group.size(); ++i) group[i].rank = static_cast<int>(i + 1);
  out.insert(out.end(), group.begin(), group.end());
}

std::vector<double> RecordedParameters(const Config& c, const SensitivitySpec& spec) {
  std::vector<double> v;
  for (const auto& p : spec.parameters) v.push_back(GetConfigValue(c, Elements(c, p).front()));
  return v;
}

std::string PlanMetadata(const Config& base, const SensitivitySpec& spec) {
  std::string plan = detail::ConfigFingerprint(base) + FormatNumber(spec.percent) + ";" +
                     FormatNumber(spec.step_budget) + ";";
  for (const auto& p : spec.parameters) plan += p + ";";
  for (const auto& o : spec.outputs) plan += o + ";";
  plan += fmt::format("{};{};", spec.experiment.filename().string(),
                      static_cast<int>(spec.experiment_angle_unit));
  return fmt::format("percent={} plan={:016x}", FormatNumber(spec.percent), detail::Fnv1a(plan));
}

}  // namespace

RunTable RunSensitivityPlan(const Config& base, const SensitivitySpec& spec,
                            const ParallelOptions& options, const std::string& context) {
  if (spec.method != SensitivityMethod::kOat)
    return RunGlobalSensitivityPlan(base, spec, options, context);
  const OutputEvaluator evaluator = detail::MakeEvaluator(base, spec);
  const Config model = ModelOnly(base);  // each run copies it
  return RunPlan(
      "sensitivity", PlanMetadata(base, spec), SensitivityRunCount(spec), spec.parameters,
      [&](long i) { return SensitivityConfig(model, spec, i); },
      [&](long i) { return RecordedParameters(SensitivityConfig(base, spec, i), spec); }, evaluator,
      context + ": [sensitivity]", options,
      NominalStepBudget(base, spec.step_budget, context + ": [sensitivity]"));
}

std::vector<SensitivityEntry> Sensitivities(const Config& base, const SensitivitySpec& spec,
                                            const RunTable& runs) {
  if (spec.method != SensitivityMethod::kOat)
    throw InputError("sensitivity: a sobol or morris plan gives indices (GlobalSensitivities)");
  const long total = SensitivityRunCount(spec);
  if (runs.kind != "sensitivity" || runs.total_runs != total ||
      runs.parameter_names != spec.parameters || runs.output_names != spec.outputs)
    throw InputError(fmt::format(
        "sensitivity: the run table is not this plan (expected a sensitivity table of {} "
        "runs with parameters {} and outputs {})",
        total, fmt::join(spec.parameters, ", "), fmt::join(spec.outputs, ", ")));
  // the plan fingerprint covers every value of the base config (not only the perturbed ones)
  if (runs.metadata != PlanMetadata(base, spec))
    throw InputError(
        fmt::format("sensitivity: the run table was made from a different config or plan (its "
                    "metadata '{}', this config's '{}')",
                    runs.metadata, PlanMetadata(base, spec)));
  std::vector<long> row_of(static_cast<std::size_t>(total), -1);
  for (std::size_t r = 0; r < runs.rows(); ++r)
    row_of[static_cast<std::size_t>(runs.run[r])] = static_cast<long>(r);
  for (long i = 0; i < total; ++i) {
    const long r = row_of[static_cast<std::size_t>(i)];
    if (r < 0)
      throw InputError(
          fmt::format("sensitivity: run {} is missing from the run table (merge every shard)", i));
    const std::vector<double> expected = RecordedParameters(SensitivityConfig(base, spec, i), spec);
    const auto& got = runs.parameters[static_cast<std::size_t>(r)];
    for (std::size_t j = 0; j < expected.size(); ++j)
      if (got[j] != expected[j])
        throw InputError(
            fmt::format("sensitivity: run {}: {} = {} in the run table but {} for this config and "
                        "percent: the table was made from a different config",
                        i, spec.parameters[j], FormatNumber(got[j]), FormatNumber(expected[j])));
  }
  auto row = [&](long i) -> std::size_t {
    return static_cast<std::size_t>(row_of[static_cast<std::size_t>(i)]);
  };
  auto ok = [&](long i) { return runs.outcomes[row(i)].status != RunStatus::kFailed; };
  std::vector<SensitivityEntry> out;
  const std::size_t np = spec.parameters.size();
  for (std::size_t k = 0; k < spec.outputs.size(); ++k) {
    std::vector<SensitivityEntry> group;
    const double y0 = runs.outcomes[row(0)].values[k];
    for (std::size_t j = 0; j < np; ++j) {
      const long im = 2 * static_cast<long>(j) + 1, ip = im + 1;
      SensitivityEntry e;
      e.output = spec.outputs[k];
      e.parameter = spec.parameters[j];
      e.nominal = runs.parameters[row(0)][j];
      e.y0 = y0;
      e.y_minus = runs.outcomes[row(im)].values[k];
      e.y_plus = runs.outcomes[row(ip)].values[k];
      const double dp = runs.parameters[row(ip)][j] - runs.parameters[row(im)][j];
      if (ok(0) && ok(im) && ok(ip)) {
        e.dy_dp = (e.y_plus - e.y_minus) / dp;
        e.s = y0 != 0 ? e.dy_dp * e.nominal / y0 : kNaN;
      } else {
        e.dy_dp = e.s = kNaN;
      }
      group.push_back(e);
    }
    RankInto(group, out);
  }
  return out;
}

namespace {

// The derivative of one output along a parameter: the metric's own formula differentiated,
// from the samples y of its column and their derivatives dy (docs/analysis.md, "Exact
// derivatives"). tpeak_ is a sample time: piecewise constant, no derivative (NaN).
double MetricDerivative(const OutputSpec& o, const std::vector<double>& t,
                        const std::vector<double>& y, const std::vector<double>& dy,
                        const Experiment* experiment) {
  switch (o.kind) {
    case OutputKind::kFinal:
      return dy.back();
    case OutputKind::kMax:
      return dy[static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin())];
    case OutputKind::kMin:
      return dy[static_cast<std::size_t>(std::min_element(y.begin(), y.end()) - y.begin())];
    case OutputKind::kPeak:
      return dy[stats::FindPeak(t, y).index];
    case OutputKind::kTimeToPeak:
      return kNaN;
    case OutputKind::kT90: {
      // stats::TimeToFraction: t90 = t[i-1] + (t[i] - t[i-1]) N / D with N = target - e[i-1],
      // D = e[i] - e[i-1], e = sign (y - y0), target = sign 0.9 (peak - y0)
      const stats::Peak p = stats::FindPeak(t, y);
      const double y0 = y[0];
      if (p.value == y0) return kNaN;
      const double sign = p.value > y0 ? 1.0 : -1.0;
      const double target = sign * 0.9 * (p.value - y0);
      const double dtarget = sign * 0.9 * (dy[p.index] - dy[0]);
      for (std::size_t i = 1; i <= p.index; ++i) {
        const double e = sign * (y[i] - y0);
        if (e >= target) {
          if (e == target) return 0.0;
          const double ep = sign * (y[i - 1] - y0);
          const double n = target - ep, d = e - ep;
          const double dn = dtarget - sign * (dy[i - 1] - dy[0]);
          const double dd = sign * (dy[i] - dy[i - 1]);
          return (t[i] - t[i - 1]) * (dn * d - n * dd) / (d * d);
        }
      }
      return kNaN;
    }
    case OutputKind::kRmse:
    case OutputKind::kNrmse:
    case OutputKind::kR2: {
      const std::vector<double>& ym = experiment->columns.at(o.column);
      try {
        const std::vector<double> grid = stats::CommonGrid(t, experiment->t);
        const std::vector<double> a = stats::Interpolate(t, y, grid);
        const std::vector<double> da = stats::Interpolate(t, dy, grid);  // linear in y
        const std::vector<double> b = stats::Interpolate(experiment->t, ym, grid);
        double sum = 0.0;  // sum (a - b) da
        for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * da[i];
        const double m = static_cast<double>(a.size());
        if (o.kind == OutputKind::kR2) {
          const double mean = stats::Mean(b);
          double ss_tot = 0.0;
          for (double v : b) ss_tot += (v - mean) * (v - mean);
          return ss_tot > 0 ? -2.0 * sum / ss_tot : kNaN;
        }
        const double rmse = stats::Rmse(a, b);
        const double d = rmse > 0 ? sum / (m * rmse) : kNaN;
        if (o.kind == OutputKind::kRmse) return d;
        const auto [mn, mx] = std::minmax_element(b.begin(), b.end());
        return *mx > *mn ? d / (*mx - *mn) : kNaN;
      } catch (const InputError&) {
        return kNaN;
      }
    }
  }
  return kNaN;
}

// the value of a column the exact derivatives cover at (t, x): q1..q3, dq1..dq3, F, T, P
double ColumnValue(const FingerSystem& sys, const std::string& column, double t, const State& x) {
  if (const int i = AngleColumnIndex(column); i >= 0) return x[i];
  const Signals sg = sys.Evaluate(t, x);
  const ActuatorSignals& first = sg.actuators[0];
  return column == "F" ? first.force : column == "T" ? first.temperature : first.power;
}

}  // namespace

std::vector<SensitivityEntry> ExactSensitivities(const Config& base, const SensitivitySpec& spec) {
  const std::string where =
      base.source.empty() ? std::string("sensitivity") : base.source.string() + ": sensitivity";
  const OutputEvaluator evaluator = detail::MakeEvaluator(base, spec);
  const FingerSystem sys(base);
  if (const std::string why = SensitivitiesUnsupported(sys); !why.empty())
    throw InputError(fmt::format(
        "{}.derivatives: \"sensitivities\" do not cover {}; use \"differences\"", where, why));
  const std::vector<OutputSpec>& outputs = evaluator.outputs();
  std::vector<std::string> columns;  // the distinct columns the outputs read
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const std::string& c = outputs[i].column;
    if (AngleColumnIndex(c) < 0 && c != "F" && c != "T" && c != "P")
      throw InputError(fmt::format(
          "{}.outputs[{}]: \"{}\": exact derivatives cover the columns q1..q3, dq1..dq3, F, T "
          "and P; use derivatives = \"differences\" for {}",
          where, i, outputs[i].name, c));
    if (std::find(columns.begin(), columns.end(), c) == columns.end()) columns.push_back(c);
  }
  const RunOutcome nominal = evaluator.Run(base);
  if (nominal.status == RunStatus::kFailed)
    throw SimulationError(fmt::format("{}: the nominal run failed: {}", where, nominal.message),
                          nominal.failure);
  if (nominal.status == RunStatus::kStopped)
    throw InputError(fmt::format(
        "{}.derivatives: the nominal run stopped early ({}); exact derivatives need the whole "
        "run: raise the limit or use \"differences\"",
        where, nominal.message));
  std::shared_ptr<const Experiment> experiment = spec.experiment_data;
  if (!experiment && !spec.experiment.empty())
    experiment = std::make_shared<const Experiment>(
        LoadExperiment(spec.experiment, spec.experiment_time_column, spec.experiment_angle_unit));

  // each parameter's common scale lambda (p = lambda p0), perturbed by +- kDelta
  constexpr double kDelta = 1e-6;
  const std::size_t np = spec.parameters.size(), nc = columns.size();
  std::vector<Config> configs;
  configs.reserve(2 * np);
  for (const auto& path : spec.parameters)
    for (const double f : {1.0 + kDelta, 1.0 - kDelta}) {
      Config c = base;
      for (const auto& e : Elements(base, path)) SetConfigValue(c, e, GetConfigValue(base, e) * f);
      configs.push_back(std::move(c));
    }
  std::vector<FingerSystem> systems;
  systems.reserve(configs.size());
  for (const Config& c : configs) systems.emplace_back(c);
  const State x0 = StartState(sys, base);
  const std::vector<double> times =
      OutputTimes(base.simulation.duration, base.simulation.output_dt);
  std::vector<std::vector<double>> y(nc, std::vector<double>(times.size()));
  // dy[c][j][k]: column c's derivative in parameter j's scale at sample k
  std::vector<std::vector<std::vector<double>>> dy(
      nc, std::vector<std::vector<double>>(np, std::vector<double>(times.size())));
  const int capacity = SensitivityCapacity(sys, base.simulation.solver);
  for (std::size_t j0 = 0; j0 < np; j0 += static_cast<std::size_t>(capacity)) {
    const std::size_t j1 = std::min(np, j0 + static_cast<std::size_t>(capacity));
    std::vector<SensitivityParameter> params(j1 - j0);
    for (std::size_t j = j0; j < j1; ++j) {
      SensitivityParameter& p = params[j - j0];
      p.plus = &systems[2 * j];
      p.minus = &systems[2 * j + 1];
      p.up = p.down = kDelta;
      p.s0 = (StartState(*p.plus, configs[2 * j]) - StartState(*p.minus, configs[2 * j + 1])) /
             p.span();
    }
    auto sink = [&](std::size_t k, double t, const State& x, std::span<const State> s) {
      for (std::size_t c = 0; c < nc; ++c) {
        const std::string& col = columns[c];
        if (j0 == 0) y[c][k] = ColumnValue(sys, col, t, x);
        const int si = AngleColumnIndex(col);
        for (std::size_t j = j0; j < j1; ++j) {
          const State& sj = s[j - j0];
          dy[c][j][k] = si >= 0 ? sj[si]
                                : (ColumnValue(systems[2 * j], col, t, x + kDelta * sj) -
                                   ColumnValue(systems[2 * j + 1], col, t, x - kDelta * sj)) /
                                      (2 * kDelta);
        }
      }
    };
    try {
      (void)SimulateSensitivities(sys, x0, params, base.simulation, times, sink);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}.derivatives: {}", where, e.what()));
    }
  }

  std::vector<SensitivityEntry> out;
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const std::size_t c = static_cast<std::size_t>(
        std::find(columns.begin(), columns.end(), outputs[k].column) - columns.begin());
    std::vector<SensitivityEntry> group;
    for (std::size_t j = 0; j < np; ++j) {
      SensitivityEntry e;
      e.output = spec.outputs[k];
      e.parameter = spec.parameters[j];
      e.nominal = GetConfigValue(base, Elements(base, spec.parameters[j]).front());
      e.y0 = nominal.values[k];
      e.y_minus = e.y_plus = kNaN;
      const double d = MetricDerivative(outputs[k], times, y[c], dy[c][j], experiment.get());
      e.dy_dp = d / e.nominal;
      e.s = e.y0 != 0 ? d / e.y0 : kNaN;
      group.push_back(e);
    }
    RankInto(group, out);
  }
  return out;
}

std::string SensitivityCsv(const std::vector<SensitivityEntry>& entries, double percent) {
  std::string o =
      "output,rank,parameter,percent,nominal,y_nominal,y_minus,y_plus,dy_dp,sensitivity\n";
  for (const auto& e : entries)
    o += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", e.output, e.rank, e.parameter,
                     FormatNumber(percent), FormatNumber(e.nominal), FormatNumber(e.y0),
                     FormatNumber(e.y_minus), FormatNumber(e.y_plus), FormatNumber(e.dy_dp),
                     FormatNumber(e.s));
  return o;
}

std::string SensitivityJson(const std::vector<SensitivityEntry>& entries, double percent) {
  std::string o =
      fmt::format("{{\n  \"percent\": {},\n  \"sensitivities\": [", JsonNumber(percent));
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    o += fmt::format(
        "{}\n    {{\"output\": {}, \"rank\": {}, \"parameter\": {}, \"nominal\": {}, "
        "\"y_nominal\": {}, "
        "\"y_minus\": {}, \"y_plus\": {}, \"dy_dp\": {}, \"sensitivity\": {}}}",
        i ? "," : "", JsonString(e.output), e.rank, JsonString(e.parameter), JsonNumber(e.nominal),
        JsonNumber(e.y0), JsonNumber(e.y_minus), JsonNumber(e.y_plus), JsonNumber(e.dy_dp),
        JsonNumber(e.s));
  }
  return o + "\n  ]\n}\n";
}

std::string SensitivityText(const std::vector<SensitivityEntry>& entries, double percent) {
  std::size_t wo = 6, wp = 9;
  for (const auto& e : entries) {
    wo = std::max(wo, e.output.size());
    wp = std::max(wp, e.parameter.size());
  }
  std::string o =
      percent == 0
          ? std::string(
                "one-at-a-time sensitivity, exact local derivatives (forward "
                "sensitivities); S = (dY/Y)/(dp/p)\n")
          : fmt::format(
                "one-at-a-time sensitivity, central difference at +/-{} %; S = (dY/Y)/(dp/p)\n",
                FormatNumber(percent));
  o += fmt::format("{:<{}}  {:>4}  {:<{}}  {:>12}  {:>12}  {:>12}  {:>9}\n", "output", wo, "rank",
                   "parameter", wp, "nominal", "Y", "dY/dp", "S");
  std::string last;
  for (const auto& e : entries) {
    if (!last.empty() && e.output != last) o += "\n";
    last = e.output;
    o += fmt::format("{:<{}}  {:>4}  {:<{}}  {:>12.5g}  {:>12.5g}  {:>12.5g}  {:>9.4f}\n", e.output,
                     wo, e.rank, e.parameter, wp, e.nominal, e.y0, e.dy_dp, e.s);
  }
  return o;
}

}  // namespace tcpfinger::analysis
