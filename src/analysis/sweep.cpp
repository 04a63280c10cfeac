#include "tcpfinger/analysis/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "plan_reader.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/params/config_files.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::analysis {

namespace {

double ToUnit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

// a well-mixed 64-bit word for (seed, stream, i, j); distinct streams for random and lhs
std::uint64_t Hash(std::uint64_t seed, std::uint64_t stream, std::uint64_t i, std::uint64_t j) {
  std::uint64_t h = SplitMix64(seed ^ (stream * 0xD1B54A32D192ED03ull));
  h = SplitMix64(h ^ i);
  return SplitMix64(h ^ (j * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull));
}

// u in [0, 1) -> value in the parameter's range
double FromUnit(const SweepParameter& p, double u) {
  if (p.spacing == Spacing::kLog) {
    const double a = std::log(p.min), b = std::log(p.max);
    return std::clamp(std::exp(a + (b - a) * u), p.min, p.max);
  }
  return std::clamp(p.min + (p.max - p.min) * u, p.min, p.max);
}

double GridLevel(const SweepParameter& p, long k) {
  if (!p.values.empty()) return p.values[static_cast<std::size_t>(k)];
  if (k == 0) return p.min;
  if (k == p.levels - 1) return p.max;
  const double f = static_cast<double>(k) / static_cast<double>(p.levels - 1);
  if (p.spacing == Spacing::kLog) {
    const double a = std::log(p.min), b = std::log(p.max);
    return std::exp(a + (b - a) * f);
  }
  // weighted sum then one division: levels such as 0, 0.1, ..., 1 come out as the nearest doubles
  const auto lo = static_cast<double>(p.levels - 1 - k), hi = static_cast<double>(k);
  return (p.min * lo + p.max * hi) / static_cast<double>(p.levels - 1);
}

long Levels(const SweepParameter& p) {
  return p.values.empty() ? p.levels : static_cast<long>(p.values.size());
}

std::string PlanMetadata(const Config& base, const SweepSpec& spec) {
  std::string plan =
      std::string(SweepMethodName(spec.method)) + ";" + detail::ConfigFingerprint(base);
  for (const auto& p : spec.parameters) {
    plan += fmt::format("{}:{}:{}:{}:{}", p.path, FormatNumber(p.min), FormatNumber(p.max),
                        p.levels, static_cast<int>(p.spacing));
    for (double v : p.values) {
      plan += ',';
      plan += FormatNumber(v);
    }
    plan += ";";
  }
  for (const auto& o : spec.outputs) plan += o + ";";
  plan += FormatNumber(spec.step_budget) + ";";
  plan += fmt::format("{};{};", spec.experiment.filename().string(),
                      static_cast<int>(spec.experiment_angle_unit));
  std::string meta = fmt::format("method={}", SweepMethodName(spec.method));
  if (spec.method != SweepMethod::kGrid)
    meta += fmt::format(" samples={} seed={}", spec.samples, spec.seed);
  return meta + fmt::format(" plan={:016x}", detail::Fnv1a(plan + std::to_string(spec.seed) +
                                                           std::to_string(spec.samples)));
}

}  // namespace

const char* SweepMethodName(SweepMethod m) { return NameIn(kSweepMethodNames, m); }

SweepSpec MakeSweepSpec(const Config& config) {
  detail::NeedTable(config, config.sweep.given, "sweep",
                    "method, [[sweep.parameters]] and outputs");
  const SweepTable& t = config.sweep;
  SweepSpec spec;
  spec.method = t.method;
  spec.samples = t.samples;
  spec.seed = t.seed;
  spec.parameters = t.parameters;
  for (std::size_t i = 0; i < spec.parameters.size(); ++i)
    detail::CheckParameterPath(config, fmt::format("sweep.parameters[{}].path", i),
                               spec.parameters[i].path);
  detail::ExperimentAndOutputs(config, "sweep", t.plan, spec);
  return spec;
}

SweepSpec ParseSweepSpec(const std::string& text, const std::filesystem::path& source,
                         const Config& base) {
  return MakeSweepSpec(WithAnalysisTable(base, "sweep", text, source));
}

void AddSweepInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                    const Config& base, const SweepSpec& spec) {
  AddConfigInputs(inputs, config_path, base);
  inputs.push_back({spec.experiment, "the experiment file", "(sweep.experiment)"});
}

SweepSpec ReadSweepSpec(const std::filesystem::path& config_file, const Config& base) {
  return ParseSweepSpec(ReadInputFile(config_file, "config file"), config_file, base);
}

SweepDesign::SweepDesign(const SweepSpec& spec) : spec_(spec) {
  if (spec_.parameters.empty()) throw InputError("sweep: no parameters");
  if (spec_.method == SweepMethod::kGrid) {
    size_ = 1;
    for (const auto& p : spec_.parameters) size_ *= Levels(p);
    return;
  }
  size_ = spec_.samples;
}

std::uint64_t PermuteIndex(std::uint64_t i, std::uint64_t n, std::uint64_t seed,
                           std::uint64_t key) {
  int bits = 2;
  while (bits < 62 && (std::uint64_t{1} << bits) < n) bits += 2;
  const int half = bits / 2;
  const std::uint64_t mask = (std::uint64_t{1} << half) - 1;
  std::uint64_t x = i;
  do {  // the Feistel map permutes [0, 2^bits): walking its cycle from i < n returns below n
    std::uint64_t l = x >> half, r = x & mask;
    for (std::uint64_t round = 0; round < 4; ++round) {
      const std::uint64_t f = Hash(seed, 4 + round, r, key) & mask;
      const std::uint64_t next = l ^ f;
      l = r;
      r = next;
    }
    x = (l << half) | r;
  } while (x >= n);
  return x;
}

std::vector<double> SweepDesign::UnitSample(long i) const {
  std::vector<double> u(spec_.parameters.size());
  const auto ui = static_cast<std::uint64_t>(i);
  for (std::size_t j = 0; j < u.size(); ++j) {
    if (spec_.method == SweepMethod::kRandom) {
      u[j] = ToUnit(Hash(spec_.seed, 1, ui, j));
    } else if (spec_.method == SweepMethod::kLhs) {
      // stratum s of n, jittered uniformly inside it; nudged so that floor(u n) == s exactly
      const double n = static_cast<double>(size_);
      const double s =
          static_cast<double>(PermuteIndex(ui, static_cast<std::uint64_t>(size_), spec_.seed, j));
      double v = (s + ToUnit(Hash(spec_.seed, 3, ui, j))) / n;
      while (v > 0 && std::floor(v * n) > s) v = std::nextafter(v, 0.0);
      while (std::floor(v * n) < s) v = std::nextafter(v, 1.0);
      u[j] = v;
    } else {
      u[j] = 0.0;
    }
  }
  return u;
}

std::vector<double> SweepDesign::Sample(long i) const {
  if (i < 0 || i >= size_)
    throw InputError(fmt::format("sweep: sample {} out of range [0, {})", i, size_));
  std::vector<double> v(spec_.parameters.size());
  if (spec_.method == SweepMethod::kGrid) {
    long rest = i;  // the last parameter varies fastest
    for (std::size_t j = v.size(); j-- > 0;) {
      const long levels = Levels(spec_.parameters[j]);
      v[j] = GridLevel(spec_.parameters[j], rest % levels);
      rest /= levels;
    }
    return v;
  }
  const std::vector<double> u = UnitSample(i);
  for (std::size_t j = 0; j < v.size(); ++j) v[j] = FromUnit(spec_.parameters[j], u[j]);
  return v;
}

Config ApplySample(const Config& base, const SweepSpec& spec, const std::vector<double>& values) {
  Config c = base;
  for (std::size_t j = 0; j < spec.parameters.size(); ++j)
    SetConfigValue(c, spec.parameters[j].path, values[j]);
  return c;
}

RunTable RunSweep(const Config& base, const SweepSpec& spec, const ParallelOptions& options,
                  const std::string& context) {
  const SweepDesign design(spec);
  const OutputEvaluator evaluator = detail::MakeEvaluator(base, spec);
  std::vector<std::string> names;
  for (const auto& p : spec.parameters) names.push_back(p.path);
  const Config model = ModelOnly(base);  // each run copies it
  return RunPlan(
      "sweep", PlanMetadata(base, spec), design.size(), names,
      [&](long i) { return ApplySample(model, spec, design.Sample(i)); },
      [&](long i) { return design.Sample(i); }, evaluator, context + ": [sweep]", options,
      PlanStepBudget(base, spec.step_budget));
}

}  // namespace tcpfinger::analysis
