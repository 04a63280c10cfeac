// The [fit] table of a config -> FitProblem. The config schema has read the table and checked
// its own values (src/params/schema_fit.cpp); here is what needs the model or the measured
// data: the parameter paths and starts, the signals, each experiment's model and CSV. Every
// error is one line naming the file, line, column and key (docs/fit.md lists the keys).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "plan_reader.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/measured.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config_files.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/columns.hpp"

namespace tcpfinger::analysis {

namespace {

// the limits of a fit experiment (docs/analysis.md): a lab measurement of a finger, not a year;
// as many samples as a simulation may output (simulation.output_dt: 5e7)
constexpr double kMaxExperimentSeconds = 1e6;
constexpr std::size_t kMaxExperimentSamples = kMaxOutputSamples;

const std::vector<std::string> kSignals = {"q1", "q2", "q3", "dq1", "dq2", "dq3", "F", "T", "P"};

bool IsAngle(const std::string& s) { return AngleColumnIndex(s) >= 0 && AngleColumnIndex(s) < 3; }
bool IsRate(const std::string& s) { return AngleColumnIndex(s) >= 3; }

// the actuators' names when the output columns carry them (F_<name>, T_<name>, ...: with
// several actuators, docs/output.md), else none
std::vector<std::string> ActuatorNames(const Config& c) {
  std::vector<std::string> names;
  if (c.num_actuators() == 1) return names;
  for (const ActuatorParams& a : c.actuators) names.push_back(a.name);
  return names;
}

std::string SignalList(const Config& base) {
  std::string out;
  for (const auto& s : kSignals) out += (out.empty() ? "" : ", ") + s;
  for (const std::string& a : ActuatorNames(base)) out += fmt::format(", F_{0}, T_{0}, P_{0}", a);
  return out;
}

// the actuator a signal name is of (0 for q, dq and plain F, T, P; F_<name>: that actuator's
// index), or -1 if it is no signal of `base`
int SignalActuator(const std::string& s, const Config& base) {
  if (std::find(kSignals.begin(), kSignals.end(), s) != kSignals.end()) return 0;
  if (MuscleSignalQuantity(s) == 0) return -1;
  const std::vector<std::string> names = ActuatorNames(base);
  for (std::size_t a = 0; a < names.size(); ++a)
    if (s.substr(2) == names[a]) return static_cast<int>(a);
  return -1;
}

using detail::FailAt;

// "<at>: key: " + message of an InputError thrown below a key, unless it already starts with
// the config file's name (then it carries its own position)
[[noreturn]] void Rethrow(const InputError& e, const std::string& file, const std::string& at,
                          const std::string& key) {
  const std::string what = e.what();
  if (!file.empty() && what.rfind(file + ":", 0) == 0) throw;
  throw InputError(fmt::format("{}: {}: {}", at, key, what));
}

// every signal name of `weights` (a table at `key`) is one of the config's
void CheckWeights(const Config& config, const std::string& key,
                  const std::map<std::string, double>& weights, const Config& base) {
  for (const auto& [name, w] : weights)
    if (SignalActuator(name, base) < 0)
      FailAt(config, EntryPath(key, name),
             fmt::format("unknown signal (signals: {})", SignalList(base)));
}

FitParameter ResolveParameter(const Config& config, const FitParameter& given, std::size_t i,
                              const Config& base) {
  const std::string prefix = fmt::format("fit.parameters[{}]", i);
  FitParameter p = given;
  detail::CheckParameterPath(config, prefix + ".name", p.name);
  const double current = GetConfigValue(base, p.name);
  const bool has_start = std::isfinite(p.start);
  if (!has_start) p.start = current;
  const std::string start_what = has_start ? "start" : "the config's value (no start given)";
  if (p.start < p.min)
    FailAt(config, prefix + ".min",
           fmt::format("bound above the start: min = {} > {} = {}", FormatNumber(p.min), start_what,
                       FormatNumber(p.start)));
  if (p.start > p.max)
    FailAt(config, prefix + ".max",
           fmt::format("bound below the start: max = {} < {} = {}", FormatNumber(p.max), start_what,
                       FormatNumber(p.start)));
  return p;
}

FitExperiment ReadExperiment(const Config& config, const FitExperimentTable& t, std::size_t i,
                             const Config& base, const std::vector<FitParameter>& params,
                             const std::map<std::string, double>& default_weights,
                             std::vector<std::string>& warnings) {
  const std::string prefix = fmt::format("fit.experiment[{}]", i);
  const std::string file = config.source.string();
  auto key = [&](const std::string& k) { return prefix + "." + k; };
  FitExperiment e;
  e.origin = t.origin.empty() ? WhereGiven(config, prefix) : t.origin;
  e.file = t.file_resolved;
  e.name = t.name;
  const std::string& time_column = t.time_column;
  const bool unit_given = !t.angle_unit.empty();  // else the header's ("q1 [deg]"), else rad
  std::string angle_unit = unit_given ? t.angle_unit : "rad";

  // signals and their columns
  const std::vector<std::string>& names = t.signals;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string path = fmt::format("{}[{}]", key("signals"), k);
    const std::string& s = names[k];
    if (SignalActuator(s, base) < 0)
      FailAt(config, path, fmt::format("unknown signal \"{}\" (signals: {})", s, SignalList(base)));
    if (std::find(names.begin(), names.begin() + static_cast<long>(k), s) !=
        names.begin() + static_cast<long>(k))
      FailAt(config, path, fmt::format("signal \"{}\" is listed twice", s));
  }
  const std::map<std::string, std::string>& columns = t.columns;
  std::map<std::string, double> weights = default_weights;
  CheckWeights(config, key("weights"), t.weights, base);
  for (const auto& [name, w] : t.weights) weights[name] = w;

  // the model of this experiment
  e.config = base;
  if (t.has_input) {
    e.config.actuators.at(0).input = t.input;
    // as ParseConfig: electric inputs drive the muscle model, a force input needs none
    ActuatorParams& first = e.config.actuators.at(0);
    if (first.input.quantity == Quantity::kForce)
      first.muscle.model = MuscleKind::kNone;
    else if (first.muscle.model == MuscleKind::kNone)
      first.muscle.model = MuscleKind::kThermal;
  }
  for (const auto& [k, v] : t.set) {
    const std::string path = EntryPath(key("set"), k);
    for (const auto& p : params)
      if (ConfigPathsOverlap(p.name, k))
        FailAt(config, path, fmt::format("'{}' is a free parameter of the fit", p.name));
    if (IsAnalysisPath(k))
      FailAt(
          config, path,
          fmt::format("'{}' is a value of an analysis table, not of this experiment's model", k));
    try {
      SetConfigValue(e.config, k, v);
    } catch (const InputError& err) {
      Rethrow(err, file, WhereGiven(config, path), path);
    }
  }
  if (auto v = FindViolation(e.config))
    throw InputError(fmt::format("{}: {}: this experiment's model is invalid: {}: {}", e.origin,
                                 prefix, v->key, v->message));

  // the measured data
  const std::string file_key = key("file");
  const std::string at_file = WhereGiven(config, file_key);
  try {
    const CsvTable csv = CsvTable::Read(e.file);
    auto have = [&]() {
      std::string c;
      for (const auto& col : csv.columns()) c += (c.empty() ? "" : ", ") + col;
      return c;
    };
    if (!csv.Has(time_column)) {
      const std::string tc = key("time_column");
      const bool given = config.key_positions && config.key_positions->count(tc);
      throw InputError(fmt::format("{}: {}: {} has no time column '{}' (columns: {})",
                                   given ? WhereGiven(config, tc) : at_file, tc, e.file,
                                   time_column, have()));
    }
    if (!unit_given) {
      if (const auto h = HeaderAngleUnit(csv)) {
        angle_unit = *h == AngleUnit::kDeg ? "deg" : "rad";
      } else {
        const auto w = DegreeWarnings(csv, columns, fmt::format("{} = \"deg\"", key("angle_unit")));
        warnings.insert(warnings.end(), w.begin(), w.end());
      }
    }
    e.times = csv.Numbers(time_column);
    auto fail = [&](const std::string& what) {
      throw InputError(fmt::format("{}: {}: {}", at_file, file_key, what));
    };
    if (e.times.size() < 2)
      fail(fmt::format("{}: expected at least 2 data rows, got {}", e.file, e.times.size()));
    for (std::size_t k = 0; k < e.times.size(); ++k) {
      if (e.times[k] < 0)
        fail(
            fmt::format("{}:{}: column '{}': expected times >= 0 s (the simulation starts at t "
                        "= 0), got {}",
                        e.file, csv.LineOf(k), time_column, FormatNumber(e.times[k])));
      if (k > 0 && !(e.times[k] > e.times[k - 1]))
        fail(fmt::format("{}:{}: column '{}': time must increase: {} s follows {} s", e.file,
                         csv.LineOf(k), time_column, FormatNumber(e.times[k]),
                         FormatNumber(e.times[k - 1])));
    }
    // a run of this experiment simulates from t = 0 to its last sample, at every sample: its
    // duration and sample count within limits before any simulation (a last time of 1e300 s
    // would run for minutes), and the model's checks that depend on the duration (rk4 step
    // count, max_step, periods of the input) for that duration, not the config's
    if (e.times.size() > kMaxExperimentSamples)
      fail(fmt::format("{}: expected at most {:.0e} samples, got {}", e.file,
                       static_cast<double>(kMaxExperimentSamples), e.times.size()));
    if (!e.times.empty() && e.times.back() > kMaxExperimentSeconds)
      fail(
          fmt::format("{}:{}: column '{}': expected the last sample at most {:.0e} s after "
                      "t = 0 (the run simulates up to it), got {} s",
                      e.file, csv.LineOf(e.times.size() - 1), time_column, kMaxExperimentSeconds,
                      FormatNumber(e.times.back())));
    if (!e.times.empty() && e.times.back() > 0) {
      Config run = e.config;
      run.simulation.duration = e.times.back();
      run.simulation.output_dt = std::min(run.simulation.output_dt, run.simulation.duration);
      if (auto v = FindViolation(run))
        fail(fmt::format("{}: a run to its last sample ({} s) is invalid: {}: {}", e.file,
                         FormatNumber(e.times.back()), v->key, v->message));
    }
    // the signals a run of this experiment has (T: a muscle temperature, P: an electric input)
    const FingerSystem run_system(e.config);
    const std::vector<ColumnSpec> run_columns = OutputColumns(run_system);
    auto has_column = [&](const std::string& name) {
      return std::any_of(run_columns.begin(), run_columns.end(),
                         [&](const ColumnSpec& c) { return c.name == name; });
    };
    for (std::size_t k = 0; k < names.size(); ++k) {
      FitSignal s;
      s.name = names[k];
      s.column = columns.count(s.name) ? columns.at(s.name) : s.name;
      const std::string at_key = columns.count(s.name) ? EntryPath(key("columns"), s.name)
                                                       : fmt::format("{}[{}]", key("signals"), k);
      auto fail_at = [&](const std::string& what) {
        throw InputError(fmt::format("{}: {}: {}", WhereGiven(config, at_key), at_key, what));
      };
      if (!csv.Has(s.column))
        fail_at(fmt::format("signal '{}' needs column '{}', which {} does not have (columns: {})",
                            s.name, s.column, e.file, have()));
      s.actuator = SignalActuator(s.name, e.config);
      const char quantity = MuscleSignalQuantity(s.name);
      // the run's own column of it (with several actuators each one's carries its name)
      const std::string run_column =
          ActuatorColumn(run_system, std::string(1, quantity), s.actuator);
      const std::string whose =
          run_system.num_actuators() == 1
              ? ""
              : fmt::format(" of actuator '{}'", run_system.actuator(s.actuator).name);
      if (quantity == 'T' && !has_column(run_column))
        fail_at(
            fmt::format("signal '{}' needs a muscle temperature{}: a thermal muscle model or "
                        "a temperature input",
                        s.name, whose));
      if (quantity == 'P' && !has_column(run_column))
        fail_at(fmt::format("signal '{}' needs an electric input{} (power, voltage or current)",
                            s.name, whose));
      const double deg = std::numbers::pi / 180.0;
      if (IsAngle(s.name)) {
        s.unit = angle_unit;
        s.to_si = angle_unit == "deg" ? deg : 1.0;
      } else if (IsRate(s.name)) {
        s.unit = angle_unit + "/s";
        s.to_si = angle_unit == "deg" ? deg : 1.0;
      } else {
        s.unit = quantity == 'F' ? "N" : quantity == 'T' ? "deg C" : "W";
      }
      s.weight = weights.count(s.name) ? weights[s.name] : 1.0;
      s.measured = csv.Numbers(s.column);
      for (double& v : s.measured) v *= s.to_si;
      e.signals.push_back(std::move(s));
    }
  } catch (const InputError& err) {
    Rethrow(err, file, at_file, file_key);
  }
  return e;
}

}  // namespace

char MuscleSignalQuantity(std::string_view name) {
  if (name.empty() || (name[0] != 'F' && name[0] != 'T' && name[0] != 'P')) return 0;
  if (name.size() == 1) return name[0];
  return name.size() > 2 && name[1] == '_' ? name[0] : 0;
}

FitProblem MakeFitProblem(const Config& config) {
  if (!config.fit.given)
    throw InputError(
        fmt::format("{}: fit: missing [fit] table: `tcpfinger fit` needs fit.parameters and "
                    "[[fit.experiment]] tables (docs/fit.md)",
                    config.source.string()));
  const FitTable& t = config.fit;
  FitProblem p;
  p.source = config.source;
  p.base = ModelOnly(config);  // every simulation of the fit copies it
  p.options = t.options;
  if (!t.solver.empty()) p.base.simulation.solver = *ValueIn(kSolverNames, t.solver);
  // free parameters (the table's own checks, and that no two overlap, are the schema's)
  for (std::size_t i = 0; i < t.parameters.size(); ++i)
    p.parameters.push_back(ResolveParameter(config, t.parameters[i], i, p.base));
  p.table = t;
  for (std::size_t i = 0; i < p.parameters.size(); ++i)
    p.table.parameters[i].start = p.parameters[i].start;
  for (const auto& par : p.parameters) SetConfigValue(p.base, par.name, par.start);
  if (auto v = FindViolation(p.base))
    throw InputError(
        fmt::format("{}: fit.parameters: the start values give an invalid config: {}: {}",
                    WhereGiven(config, "fit.parameters"), v->key, v->message));
  CheckWeights(config, "fit.weights", t.weights, p.base);
  // experiments
  std::set<std::string> used_names;
  for (std::size_t i = 0; i < t.experiments.size(); ++i) {
    FitExperiment e =
        ReadExperiment(config, t.experiments[i], i, p.base, p.parameters, t.weights, p.warnings);
    if (used_names.count(e.name)) e.name = fmt::format("{}_{}", e.name, i);
    used_names.insert(e.name);
    p.table.experiments[i].name = e.name;
    p.experiments.push_back(std::move(e));
  }
  return p;
}

void AddFitInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                  const FitProblem& problem) {
  AddConfigInputs(inputs, config_path, problem.base);
  for (const auto& e : problem.experiments) {
    inputs.push_back({e.file, "the experiment file", "(of [[fit.experiment]] " + e.name + ")"});
    AddConfigInputs(inputs, config_path, e.config);
  }
}

std::string FitTableToml(const FitProblem& problem) {
  Config c;
  c.fit = problem.table;
  return AnalysisTableToml(c, "fit");
}

FitProblem ParseFitProblem(const std::string& text, const std::filesystem::path& source,
                           const std::vector<std::pair<std::string, std::string>>& overrides) {
  Config c = ParseConfig(text, source);
  for (const auto& [key, value] : overrides) SetConfigText(c, key, value);
  if (!overrides.empty()) ValidateConfig(c, source.string() + " (after --set)");
  return MakeFitProblem(c);
}

FitProblem LoadFitProblem(const std::filesystem::path& path,
                          const std::vector<std::pair<std::string, std::string>>& overrides) {
  return ParseFitProblem(ReadInputFile(path, "config file"), path, overrides);
}

}  // namespace tcpfinger::analysis
