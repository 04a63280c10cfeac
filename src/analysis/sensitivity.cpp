#include "tcpfinger/analysis/sensitivity.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "plan_reader.hpp"
#include "tcpfinger/io/json.hpp"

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

SensitivitySpec ParseSensitivitySpec(const std::string& text, const std::filesystem::path& source,
                                     const Config& base) {
  const std::string file = source.string();
  const toml::table root = detail::ParseToml(text, file);
  detail::TableReader r(detail::PlanTable(root, "sensitivity", file, "parameters and outputs"),
                        "sensitivity", file);
  SensitivitySpec spec;
  if (!r.Has("parameters"))
    r.Missing("parameters",
              "an array of config paths such as [\"finger.stiffness[0]\", \"tendon.offset\"]");
  std::vector<toml::source_region> where;
  spec.parameters = r.Strings("parameters", &where);
  if (spec.parameters.empty()) r.FailKey("parameters", "expected at least one config path");
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const std::string key = fmt::format("sensitivity.parameters[{}]", i);
    const std::string& p = spec.parameters[i];
    detail::CheckParameterPath(r, where[i], key, p, base);
    for (std::size_t j = 0; j < i; ++j)
      if (ConfigPathsOverlap(spec.parameters[j], p))
        r.Fail(where[i], key,
               fmt::format("\"{}\" overlaps sensitivity.parameters[{}] (\"{}\")", p, j,
                           spec.parameters[j]));
    const double p0 = GetConfigValue(base, Elements(base, p).front());
    if (!std::isfinite(p0))
      r.Fail(where[i], key,
             fmt::format("{} has no nominal number in the config (not given, or given as a "
                         "table such as muscle.thermal_strain's): a relative perturbation needs "
                         "one (give a number, or sweep it)",
                         Elements(base, p).front()));
    if (p0 == 0)
      r.Fail(where[i], key,
             fmt::format("the nominal value of {} is 0: a relative perturbation of +/- percent "
                         "is undefined (sweep it instead)",
                         Elements(base, p).front()));
  }
  spec.percent = r.Number("percent", 5.0, "%");
  // below 1e-6 % the perturbation drowns in rounding (1e-320 % gave 0/0)
  if (!(spec.percent >= 1e-6 && spec.percent < 100))
    r.FailKey("percent", fmt::format("expected a perturbation in [1e-6, 100) %, got {}",
                                     FormatNumber(spec.percent)));
  detail::ReadExperimentAndOutputs(r, source, base, spec);
  r.Finish();
  return spec;
}

SensitivitySpec ReadSensitivitySpec(const std::filesystem::path& config_file, const Config& base) {
  return ParseSensitivitySpec(detail::ReadText(config_file), config_file, base);
}

long SensitivityRunCount(const SensitivitySpec& spec) {
  return 1 + 2 * static_cast<long>(spec.parameters.size());
}

Config SensitivityConfig(const Config& base, const SensitivitySpec& spec, long run) {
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
  const OutputEvaluator evaluator = detail::MakeEvaluator(base, spec);
  return RunPlan(
      "sensitivity", PlanMetadata(base, spec), SensitivityRunCount(spec), spec.parameters,
      [&](long i) { return SensitivityConfig(base, spec, i); },
      [&](long i) { return RecordedParameters(SensitivityConfig(base, spec, i), spec); }, evaluator,
      context + ": [sensitivity]", options,
      NominalStepBudget(base, spec.step_budget, context + ": [sensitivity]"));
}

std::vector<SensitivityEntry> Sensitivities(const Config& base, const SensitivitySpec& spec,
                                            const RunTable& runs) {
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
    std::stable_sort(group.begin(), group.end(),
                     [](const SensitivityEntry& a, const SensitivityEntry& b) {
                       const bool an = std::isnan(a.s), bn = std::isnan(b.s);
                       if (an != bn) return bn;
                       return !an && std::abs(a.s) > std::abs(b.s);
                     });
    for (std::size_t i = 0; i < group.size(); ++i) group[i].rank = static_cast<int>(i + 1);
    out.insert(out.end(), group.begin(), group.end());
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
      fmt::format("one-at-a-time sensitivity, central difference at +/-{} %; S = (dY/Y)/(dp/p)\n",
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
