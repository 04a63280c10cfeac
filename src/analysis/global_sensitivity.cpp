// Global sensitivity of the [sensitivity] table's outputs: method = "sobol" | "morris"
// (analysis/sensitivity.hpp, docs/analysis.md "Global sensitivity"). The design comes from the
// estimators of analysis/gsa.hpp; each of its rows is a run of the config through RunPlan
// (parallel, shardable, the same bits on any thread count), and GlobalSensitivities turns the
// complete run table into the indices.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "../io/json.hpp"
#include "plan_reader.hpp"
#include "tcpfinger/analysis/gsa.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::analysis {

static_assert(kMaxSensitivitySamples == gsa::kMaxSobolSamples,
              "sensitivity.samples' limit is the Sobol design's");

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

gsa::SobolDesign SobolOf(const SensitivitySpec& spec) {
  return {static_cast<int>(spec.parameters.size()), spec.samples, spec.second_order, spec.seed};
}

gsa::MorrisDesign MorrisOf(const SensitivitySpec& spec) {
  return {static_cast<int>(spec.parameters.size()), spec.trajectories, spec.levels, spec.seed};
}

const char* MethodName(SensitivityMethod m) { return NameIn(kSensitivityMethodNames, m); }

// the plan words of the run table: what makes its runs (not the bootstrap, which only reads them)
std::string GlobalMetadata(const Config& base, const SensitivitySpec& spec) {
  std::string plan = detail::ConfigFingerprint(base) + MethodName(spec.method) + ";" +
                     FormatNumber(spec.step_budget) + ";";
  for (std::size_t j = 0; j < spec.parameters.size(); ++j)
    plan += fmt::format("{}:{}:{};", spec.parameters[j], FormatNumber(spec.low[j]),
                        FormatNumber(spec.high[j]));
  for (const auto& o : spec.outputs) plan += o + ";";
  plan += fmt::format("{};{};", spec.experiment.filename().string(),
                      static_cast<int>(spec.experiment_angle_unit));
  std::string words = fmt::format("method={}", MethodName(spec.method));
  if (spec.method == SensitivityMethod::kSobol) {
    words += fmt::format(" samples={} second_order={}", spec.samples, spec.second_order ? 1 : 0);
    plan += fmt::format("{};{};", spec.samples, spec.second_order ? 1 : 0);
  } else {
    words += fmt::format(" trajectories={} levels={}", spec.trajectories, spec.levels);
    plan += fmt::format("{};{};", spec.trajectories, spec.levels);
  }
  plan += std::to_string(spec.seed);
  return fmt::format("{} seed={} plan={:016x}", words, spec.seed, detail::Fnv1a(plan));
}

std::vector<double> Row(const gsa::Design& d, long run) {
  std::vector<double> v(static_cast<std::size_t>(d.columns));
  for (int j = 0; j < d.columns; ++j)
    v[static_cast<std::size_t>(j)] = d.at(static_cast<int>(run), j);
  return v;
}

void RankGroup(std::vector<GlobalEntry>& group, const std::vector<double>& key,
               std::vector<GlobalEntry>& out) {
  const std::vector<int> order = gsa::RankDescending(key);
  for (std::size_t r = 0; r < order.size(); ++r) {
    GlobalEntry e = group[static_cast<std::size_t>(order[r])];
    e.rank = static_cast<int>(r) + 1;
    out.push_back(std::move(e));
  }
}

gsa::Estimate NaNEstimate() { return {kNaN, kNaN, kNaN}; }

}  // namespace

GlobalDesign GlobalSensitivityDesign(const SensitivitySpec& spec) {
  const std::string what = "sensitivity";
  GlobalDesign d;
  if (spec.method == SensitivityMethod::kSobol)
    d.unit = gsa::SaltelliSample(SobolOf(spec), what);
  else if (spec.method == SensitivityMethod::kMorris)
    d.unit = gsa::MorrisSample(MorrisOf(spec), what);
  else
    throw InputError("sensitivity: method \"oat\" has no global design");
  d.values = gsa::ScaleToBounds(d.unit, spec.low, spec.high, what);
  return d;
}

Config GlobalSensitivityConfig(const Config& base, const SensitivitySpec& spec,
                               const GlobalDesign& design, long run) {
  if (run < 0 || run >= design.values.rows)
    throw InputError(
        fmt::format("sensitivity: run {} out of range [0, {})", run, design.values.rows));
  Config c = base;
  for (std::size_t j = 0; j < spec.parameters.size(); ++j)
    SetConfigValue(c, spec.parameters[j],
                   design.values.at(static_cast<int>(run), static_cast<int>(j)));
  return c;
}

RunTable RunGlobalSensitivityPlan(const Config& base, const SensitivitySpec& spec,
                                  const ParallelOptions& options, const std::string& context) {
  const OutputEvaluator evaluator = detail::MakeEvaluator(base, spec);
  const Config model = ModelOnly(base);  // each run copies it
  const GlobalDesign design = GlobalSensitivityDesign(spec);
  return RunPlan(
      "sensitivity", GlobalMetadata(base, spec), design.values.rows, spec.parameters,
      [&](long i) { return GlobalSensitivityConfig(model, spec, design, i); },
      [&](long i) { return Row(design.values, i); }, evaluator, context + ": [sensitivity]",
      options, PlanStepBudget(base, spec.step_budget));
}

GlobalSensitivity GlobalSensitivities(const Config& base, const SensitivitySpec& spec,
                                      const RunTable& runs) {
  const GlobalDesign design = GlobalSensitivityDesign(spec);
  const long total = design.values.rows;
  const std::string metadata = GlobalMetadata(base, spec);
  if (runs.kind != "sensitivity" || runs.total_runs != total ||
      runs.parameter_names != spec.parameters || runs.output_names != spec.outputs)
    throw InputError(fmt::format(
        "sensitivity: the run table is not this plan (expected a sensitivity table of {} "
        "runs with parameters {} and outputs {})",
        total, fmt::join(spec.parameters, ", "), fmt::join(spec.outputs, ", ")));
  if (runs.metadata != metadata)
    throw InputError(
        fmt::format("sensitivity: the run table was made from a different config or plan (its "
                    "metadata '{}', this config's '{}')",
                    runs.metadata, metadata));
  std::vector<long> row_of(static_cast<std::size_t>(total), -1);
  for (std::size_t r = 0; r < runs.rows(); ++r)
    if (runs.run[r] >= 0 && runs.run[r] < total)
      row_of[static_cast<std::size_t>(runs.run[r])] = static_cast<long>(r);
  const std::size_t np = spec.parameters.size();
  for (long i = 0; i < total; ++i) {
    const long r = row_of[static_cast<std::size_t>(i)];
    if (r < 0)
      throw InputError(
          fmt::format("sensitivity: run {} is missing from the run table (merge every shard)", i));
    const auto& got = runs.parameters[static_cast<std::size_t>(r)];
    for (std::size_t j = 0; j < np; ++j) {
      const double expected = design.values.at(static_cast<int>(i), static_cast<int>(j));
      if (got[j] != expected)
        throw InputError(fmt::format(
            "sensitivity: run {}: {} = {} in the run table but {} for this config, bounds and "
            "seed: the table was made from a different plan",
            i, spec.parameters[j], FormatNumber(got[j]), FormatNumber(expected)));
    }
  }

  GlobalSensitivity g;
  g.method = spec.method;
  g.samples = spec.samples;
  g.second_order = spec.second_order;
  g.trajectories = spec.trajectories;
  g.levels = spec.levels;
  g.seed = spec.seed;
  g.bootstrap = spec.bootstrap;
  g.runs = total;
  const std::uint64_t bseed = gsa::BootstrapSeed(spec.seed);
  for (std::size_t k = 0; k < spec.outputs.size(); ++k) {
    std::vector<double> y(static_cast<std::size_t>(total));
    long bad = -1;
    for (long i = 0; i < total; ++i) {
      const RunOutcome& o =
          runs.outcomes[static_cast<std::size_t>(row_of[static_cast<std::size_t>(i)])];
      y[static_cast<std::size_t>(i)] = o.values[k];
      if (bad < 0 && (o.status == RunStatus::kFailed || !std::isfinite(o.values[k]))) bad = i;
    }
    std::vector<GlobalEntry> group(np);
    for (std::size_t j = 0; j < np; ++j) {
      GlobalEntry& e = group[j];
      e.output = spec.outputs[k];
      e.parameter = spec.parameters[j];
      e.low = spec.low[j];
      e.high = spec.high[j];
      e.first = e.total = e.mu = e.mu_star = e.sigma = NaNEstimate();
    }
    std::vector<double> key(np, kNaN);
    double mean = kNaN, variance = kNaN;
    if (bad >= 0) {
      g.warnings.push_back(fmt::format(
          "sensitivity: {}: no indices (NaN): run {} {}; every run must give it (narrow the "
          "bounds, or drop the output)",
          spec.outputs[k], bad,
          runs.outcomes[static_cast<std::size_t>(row_of[static_cast<std::size_t>(bad)])].status ==
                  RunStatus::kFailed
              ? "failed"
              : "gave a value that is not a finite number"));
    } else if (spec.method == SensitivityMethod::kSobol) {
      const gsa::SobolIndices s =
          gsa::SobolAnalyze(SobolOf(spec), y, spec.bootstrap, bseed, "sensitivity");
      mean = s.mean;
      variance = s.variance;
      for (std::size_t j = 0; j < np; ++j) {
        group[j].first = s.first[j];
        group[j].total = s.total[j];
        key[j] = s.total[j].value;
      }
      if (spec.second_order)
        for (std::size_t i = 0; i < np; ++i)
          for (std::size_t j = i + 1; j < np; ++j)
            g.second.push_back(
                {spec.outputs[k], spec.parameters[i], spec.parameters[j], s.second[i * np + j]});
      if (!(s.variance > 0))
        g.warnings.push_back(fmt::format(
            "sensitivity: {}: the same value in every run (variance 0): no Sobol indices (NaN)",
            spec.outputs[k]));
    } else {
      const gsa::MorrisIndices m =
          gsa::MorrisAnalyze(MorrisOf(spec), design.unit, y, spec.bootstrap, bseed, "sensitivity");
      double sum = 0.0, sum2 = 0.0;
      for (double v : y) sum += v;
      mean = sum / static_cast<double>(total);
      for (double v : y) sum2 += (v - mean) * (v - mean);
      variance = sum2 / static_cast<double>(total);
      for (std::size_t j = 0; j < np; ++j) {
        group[j].mu = m.mu[j];
        group[j].mu_star = m.mu_star[j];
        group[j].sigma = m.sigma[j];
        key[j] = m.mu_star[j].value;
      }
    }
    if (bad >= 0 && spec.second_order)
      for (std::size_t i = 0; i < np; ++i)
        for (std::size_t j = i + 1; j < np; ++j)
          g.second.push_back(
              {spec.outputs[k], spec.parameters[i], spec.parameters[j], NaNEstimate()});
    g.mean.push_back(mean);
    g.variance.push_back(variance);
    RankGroup(group, key, g.entries);
  }
  return g;
}

namespace {

std::string Plan(const GlobalSensitivity& g) {
  if (g.method == SensitivityMethod::kSobol)
    return fmt::format("N = {} base samples{}, {} runs, seed {}", g.samples,
                       g.second_order ? " (second order)" : "", g.runs, g.seed);
  return fmt::format("r = {} trajectories on {} levels, {} runs, seed {}", g.trajectories, g.levels,
                     g.runs, g.seed);
}

std::string Csv3(const gsa::Estimate& e) {
  return fmt::format("{},{},{}", FormatNumber(e.value), FormatNumber(e.low), FormatNumber(e.high));
}

std::string Json3(const char* name, const gsa::Estimate& e) {
  return fmt::format("\"{0}\": {1}, \"{0}_low\": {2}, \"{0}_high\": {3}", name, JsonNumber(e.value),
                     JsonNumber(e.low), JsonNumber(e.high));
}

}  // namespace

std::string GlobalSensitivityCsv(const GlobalSensitivity& g) {
  const bool sobol = g.method == SensitivityMethod::kSobol;
  std::string o = sobol ? "output,rank,parameter,low,high,S1,S1_low,S1_high,ST,ST_low,ST_high\n"
                        : "output,rank,parameter,low,high,mu,mu_low,mu_high,mu_star,mu_star_low,"
                          "mu_star_high,sigma,sigma_low,sigma_high\n";
  for (const GlobalEntry& e : g.entries) {
    o += fmt::format("{},{},{},{},{},", e.output, e.rank, e.parameter, FormatNumber(e.low),
                     FormatNumber(e.high));
    o += sobol ? Csv3(e.first) + "," + Csv3(e.total)
               : Csv3(e.mu) + "," + Csv3(e.mu_star) + "," + Csv3(e.sigma);
    o += "\n";
  }
  return o;
}

std::string GlobalSensitivityJson(const GlobalSensitivity& g) {
  const bool sobol = g.method == SensitivityMethod::kSobol;
  std::string o = fmt::format("{{\n  \"method\": {},\n", JsonString(MethodName(g.method)));
  if (sobol)
    o += fmt::format("  \"samples\": {},\n  \"second_order\": {},\n", g.samples,
                     g.second_order ? "true" : "false");
  else
    o += fmt::format("  \"trajectories\": {},\n  \"levels\": {},\n", g.trajectories, g.levels);
  o += fmt::format("  \"seed\": {},\n  \"bootstrap\": {},\n  \"runs\": {},\n  \"indices\": [",
                   g.seed, g.bootstrap, g.runs);
  for (std::size_t i = 0; i < g.entries.size(); ++i) {
    const GlobalEntry& e = g.entries[i];
    o += fmt::format(
        "{}\n    {{\"output\": {}, \"rank\": {}, \"parameter\": {}, \"low\": {}, \"high\": {}, ",
        i ? "," : "", JsonString(e.output), e.rank, JsonString(e.parameter), JsonNumber(e.low),
        JsonNumber(e.high));
    o += sobol ? Json3("S1", e.first) + ", " + Json3("ST", e.total)
               : Json3("mu", e.mu) + ", " + Json3("mu_star", e.mu_star) + ", " +
                     Json3("sigma", e.sigma);
    o += "}";
  }
  o += "\n  ]";
  if (sobol && g.second_order) {
    o += ",\n  \"second_order_indices\": [";
    for (std::size_t i = 0; i < g.second.size(); ++i) {
      const SecondOrderEntry& e = g.second[i];
      o += fmt::format("{}\n    {{\"output\": {}, \"parameters\": [{}, {}], {}}}", i ? "," : "",
                       JsonString(e.output), JsonString(e.parameter_i), JsonString(e.parameter_j),
                       Json3("S2", e.s));
    }
    o += "\n  ]";
  }
  return o + "\n}\n";
}

std::string GlobalSensitivityText(const GlobalSensitivity& g) {
  const bool sobol = g.method == SensitivityMethod::kSobol;
  std::size_t wo = 6, wp = 9;
  for (const auto& e : g.entries) {
    wo = std::max(wo, e.output.size());
    wp = std::max(wp, e.parameter.size());
  }
  std::string o = sobol ? fmt::format(
                              "Sobol indices (first order S1, total ST), {}; 95 % bootstrap "
                              "intervals ({} resamples)\n",
                              Plan(g), g.bootstrap)
                        : fmt::format(
                              "Morris elementary effects per unit of each range (mu, mu*, sigma), "
                              "{}; 95 % bootstrap intervals ({} resamples)\n",
                              Plan(g), g.bootstrap);
  auto est = [](const gsa::Estimate& e) {
    return fmt::format("{:>8.4f} [{:>8.4f}, {:>8.4f}]", e.value, e.low, e.high);
  };
  auto est_g = [](const gsa::Estimate& e) {
    return fmt::format("{:>10.4g} [{:>10.4g}, {:>10.4g}]", e.value, e.low, e.high);
  };
  if (sobol)
    o += fmt::format("{:<{}}  {:>4}  {:<{}}  {:<28}  {}\n", "output", wo, "rank", "parameter", wp,
                     "S1 [95 %]", "ST [95 %]");
  else
    o += fmt::format("{:<{}}  {:>4}  {:<{}}  {:<34}  {:<34}  {}\n", "output", wo, "rank",
                     "parameter", wp, "mu [95 %]", "mu* [95 %]", "sigma [95 %]");
  std::string last;
  for (const auto& e : g.entries) {
    if (!last.empty() && e.output != last) o += "\n";
    last = e.output;
    if (sobol)
      o += fmt::format("{:<{}}  {:>4}  {:<{}}  {}  {}\n", e.output, wo, e.rank, e.parameter, wp,
                       est(e.first), est(e.total));
    else
      o += fmt::format("{:<{}}  {:>4}  {:<{}}  {}  {}  {}\n", e.output, wo, e.rank, e.parameter, wp,
                       est_g(e.mu), est_g(e.mu_star), est_g(e.sigma));
  }
  if (!g.second.empty()) {
    std::size_t wpair = 0;
    for (const auto& e : g.second)
      wpair = std::max(wpair, e.parameter_i.size() + 3 + e.parameter_j.size());
    o += "\nsecond order S_ij [95 %]\n";
    for (const auto& e : g.second)
      o += fmt::format("{:<{}}  {:<{}}  {}\n", e.output, wo, e.parameter_i + " x " + e.parameter_j,
                       wpair, est(e.s));
  }
  return o;
}

}  // namespace tcpfinger::analysis
