// The [fit] table of a config -> FitProblem: every key type- and range-checked, every error one
// line naming the file, line, column and key (docs/fit.md lists the keys).
#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "../params/toml_reader.hpp"
#include "plan_reader.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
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
  if (c.more_actuators.empty()) return names;
  names.push_back(c.actuator_name);
  for (const ActuatorParams& a : c.more_actuators) names.push_back(a.name);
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

using detail::DescribeNode;
using detail::TableReader;
using tcpfinger::detail::Where;

// every key of the [fit] tables not read is an error
void Finish(const TableReader& r) { r.Finish({}, "", "unknown key (docs/fit.md lists the keys)"); }

// "file:line:col: key: " + message of an InputError thrown below a key, unless it already
// starts with the config file's name (then it carries its own position)
[[noreturn]] void Rethrow(const InputError& e, const std::string& file, const std::string& at,
                          const std::string& key) {
  const std::string what = e.what();
  if (what.rfind(file + ":", 0) == 0) throw;
  throw InputError(fmt::format("{}: {}: {}", at, key, what));
}

// signal name -> weight, from a `weights = { q1 = 1.0, ... }` table
void ReadWeights(TableReader& parent, const std::string& key, const Config& base,
                 std::map<std::string, double>& weights) {
  const toml::table* t = parent.Table(key);
  if (!t) return;
  for (auto&& [k, v] : *t) {
    const std::string name(k.str());
    const std::string path = parent.Path(key) + "." + name;
    if (SignalActuator(name, base) < 0)
      parent.Fail(v, path, fmt::format("unknown signal (signals: {})", SignalList(base)));
    if (!v.is_number() || !(tcpfinger::detail::NumberValue(v) > 0) ||
        !std::isfinite(tcpfinger::detail::NumberValue(v)))
      parent.Fail(v, path,
                  fmt::format("expected a positive weight in 1/(signal unit, SI), got {}",
                              DescribeNode(v)));
    weights[name] = tcpfinger::detail::NumberValue(v);
  }
}

FitParameter ReadParameter(const toml::node& node, std::size_t i, const std::string& file,
                           const Config& base) {
  const std::string prefix = fmt::format("fit.parameters[{}]", i);
  if (!node.is_table())
    throw InputError(
        fmt::format("{}: {}: expected a table {{ name = \"finger.stiffness[0]\", start = ..., min "
                    "= ..., max = ... }}, got {}",
                    Where(file, node), prefix, DescribeNode(node)));
  TableReader r(*node.as_table(), prefix, file);
  FitParameter p;
  p.origin = r.At();
  p.name = r.RequiredString("name", "a config path, e.g. \"finger.stiffness[0]\"");
  double current = 0.0;
  try {
    current = GetConfigValue(base, p.name);
  } catch (const InputError& e) {
    Rethrow(e, file, r.At(*r.table().get("name")), r.Path("name"));
  }
  bool has_start = false;
  p.start = r.Number("start", current, "the parameter's unit", &has_start);
  p.min = r.RequiredNumber("min", "the parameter's unit");
  p.max = r.RequiredNumber("max", "the parameter's unit");
  const std::string scale = r.Choice("scale", p.min > 0 ? "log" : "linear", {"log", "linear"});
  p.scale = scale == "log" ? FitScale::kLog : FitScale::kLinear;
  const toml::node& at_min = *r.table().get("min");
  const toml::node& at_max = *r.table().get("max");
  if (!(p.min < p.max))
    r.Fail(
        at_max, r.Path("max"),
        fmt::format("expected max > min = {}, got {}", FormatNumber(p.min), FormatNumber(p.max)));
  const std::string start_what = has_start ? "start" : "the config's value (no start given)";
  if (p.start < p.min)
    r.Fail(at_min, r.Path("min"),
           fmt::format("bound above the start: min = {} > {} = {}", FormatNumber(p.min), start_what,
                       FormatNumber(p.start)));
  if (p.start > p.max)
    r.Fail(at_max, r.Path("max"),
           fmt::format("bound below the start: max = {} < {} = {}", FormatNumber(p.max), start_what,
                       FormatNumber(p.start)));
  if (p.scale == FitScale::kLog && !(p.min > 0))
    r.Fail(at_min, r.Path("min"),
           fmt::format("scale = \"log\" needs min > 0, got {}; use scale = \"linear\"",
                       FormatNumber(p.min)));
  Finish(r);
  return p;
}

FitExperiment ReadExperiment(const toml::node& node, std::size_t i, const std::string& file,
                             const std::filesystem::path& source, const Config& base,
                             const std::vector<FitParameter>& params,
                             const std::map<std::string, double>& default_weights,
                             std::vector<std::string>& warnings) {
  const std::string prefix = fmt::format("fit.experiment[{}]", i);
  if (!node.is_table())
    throw InputError(fmt::format("{}: {}: expected a table ([[fit.experiment]]), got {}",
                                 Where(file, node), prefix, DescribeNode(node)));
  TableReader r(*node.as_table(), prefix, file);
  FitExperiment e;
  e.origin = r.At();
  const std::string rel = r.RequiredString("file", "the measured CSV (relative to the config)");
  std::filesystem::path f(rel);
  if (f.is_relative())
    f = (source.has_parent_path() ? source.parent_path() : std::filesystem::path(".")) / f;
  e.file = std::filesystem::absolute(f).lexically_normal().string();
  // the name is a field of the residual CSV and of comment lines: no commas, quotes or control
  // characters (a default from a file name has them replaced by '_')
  auto plain = [](char ch) {
    return ch != ',' && ch != '"' && static_cast<unsigned char>(ch) >= 0x20 && ch != 0x7f;
  };
  std::string stem = std::filesystem::path(rel).stem().string();
  for (char& ch : stem)
    if (!plain(ch)) ch = '_';
  e.name = r.String("name", stem.empty() ? std::string("experiment") : stem);
  if (e.name.empty() || !std::all_of(e.name.begin(), e.name.end(), plain))
    r.FailKey("name",
              fmt::format(
                  "expected a non-empty name without commas, quotes or control characters, got {}",
                  TomlQuote(e.name)));
  const std::string time_column = r.String("time_column", "t");
  const bool unit_given = r.Has("angle_unit");  // else the header's ("q1 [deg]"), else rad
  std::string angle_unit = r.Choice("angle_unit", "rad", {"rad", "deg"});

  // signals and their columns
  const toml::array* sig = r.Array("signals", "an array of signal names");
  if (!sig || sig->empty()) {
    if (sig)
      r.Fail(*r.table().get("signals"), r.Path("signals"),
             fmt::format("expected at least one signal ({})", SignalList(base)));
    r.Missing("signals", fmt::format("an array of the signals to compare ({})", SignalList(base)));
  }
  std::vector<std::string> names;
  std::vector<const toml::node*> name_nodes;
  for (std::size_t k = 0; k < sig->size(); ++k) {
    const toml::node& n = (*sig)[k];
    const std::string path = fmt::format("{}[{}]", r.Path("signals"), k);
    if (!n.is_string()) r.Fail(n, path, "expected a signal name, got " + DescribeNode(n));
    const std::string s = n.as_string()->get();
    if (SignalActuator(s, base) < 0)
      r.Fail(n, path, fmt::format("unknown signal \"{}\" (signals: {})", s, SignalList(base)));
    if (std::find(names.begin(), names.end(), s) != names.end())
      r.Fail(n, path, fmt::format("signal \"{}\" is listed twice", s));
    names.push_back(s);
    name_nodes.push_back(&n);
  }
  std::map<std::string, std::string> columns;
  std::map<std::string, const toml::node*> column_nodes;
  if (const toml::table* ct = r.Table("columns")) {
    for (auto&& [k, v] : *ct) {
      const std::string s(k.str());
      const std::string path = r.Path("columns") + "." + s;
      if (std::find(names.begin(), names.end(), s) == names.end())
        r.Fail(v, path, fmt::format("\"{}\" is not one of this experiment's signals", s));
      if (!v.is_string()) r.Fail(v, path, "expected a CSV column name, got " + DescribeNode(v));
      columns[s] = v.as_string()->get();
      column_nodes[s] = &v;
    }
  }
  std::map<std::string, double> weights = default_weights;
  ReadWeights(r, "weights", base, weights);

  // the model of this experiment
  e.config = base;
  if (const toml::table* in = r.Table("input")) {
    try {
      e.config.input = tcpfinger::detail::ReadInputTable(*in, r.Path("input"), source);
    } catch (const InputError& err) {
      Rethrow(err, file, r.At(*in), r.Path("input"));
    }
    // as ParseConfig: electric inputs drive the muscle model, a force input needs none
    if (e.config.input.quantity == Quantity::kForce)
      e.config.muscle.model = MuscleKind::kNone;
    else if (e.config.muscle.model == MuscleKind::kNone)
      e.config.muscle.model = MuscleKind::kThermal;
  }
  if (const toml::table* st = r.Table("set")) {
    for (auto&& [k, v] : *st) {
      const std::string key(k.str());
      const std::string path = r.Path("set") + ".\"" + key + "\"";
      if (!v.is_number() || !std::isfinite(tcpfinger::detail::NumberValue(v)))
        r.Fail(v, path, "expected a number, got " + DescribeNode(v));
      for (const auto& p : params)
        if (ConfigPathsOverlap(p.name, key))
          r.Fail(v, path, fmt::format("'{}' is a free parameter of the fit", p.name));
      try {
        SetConfigValue(e.config, key, tcpfinger::detail::NumberValue(v));
      } catch (const InputError& err) {
        Rethrow(err, file, r.At(v), path);
      }
    }
  }
  Finish(r);
  if (auto v = FindViolation(e.config))
    throw InputError(fmt::format("{}: {}: this experiment's model is invalid: {}: {}", e.origin,
                                 prefix, v->key, v->message));

  // the measured data
  const toml::node& file_node = *r.table().get("file");
  const std::string file_key = r.Path("file");
  try {
    const CsvTable csv = CsvTable::Read(e.file);
    auto have = [&]() {
      std::string s;
      for (const auto& c : csv.columns()) s += (s.empty() ? "" : ", ") + c;
      return s;
    };
    if (!csv.Has(time_column)) {
      const toml::node* tn = r.table().get("time_column");
      r.Fail(tn ? *tn : file_node, r.Path("time_column"),
             fmt::format("{} has no time column '{}' (columns: {})", e.file, time_column, have()));
    }
    if (!unit_given) {
      if (const auto h = HeaderAngleUnit(csv)) {
        angle_unit = *h == AngleUnit::kDeg ? "deg" : "rad";
      } else {
        const auto w =
            DegreeWarnings(csv, columns, fmt::format("{} = \"deg\"", r.Path("angle_unit")));
        warnings.insert(warnings.end(), w.begin(), w.end());
      }
    }
    e.times = csv.Numbers(time_column);
    if (e.times.size() < 2)
      r.Fail(file_node, file_key,
             fmt::format("{}: expected at least 2 data rows, got {}", e.file, e.times.size()));
    for (std::size_t k = 0; k < e.times.size(); ++k) {
      if (e.times[k] < 0)
        r.Fail(file_node, file_key,
               fmt::format("{}:{}: column '{}': expected times >= 0 s (the simulation starts at t "
                           "= 0), got {}",
                           e.file, csv.LineOf(k), time_column, FormatNumber(e.times[k])));
      if (k > 0 && !(e.times[k] > e.times[k - 1]))
        r.Fail(file_node, file_key,
               fmt::format("{}:{}: column '{}': time must increase: {} s follows {} s", e.file,
                           csv.LineOf(k), time_column, FormatNumber(e.times[k]),
                           FormatNumber(e.times[k - 1])));
    }
    // a run of this experiment simulates from t = 0 to its last sample, at every sample: its
    // duration and sample count within limits before any simulation (a last time of 1e300 s
    // would run for minutes), and the model's checks that depend on the duration (rk4 step
    // count, max_step, periods of the input) for that duration, not the config's
    if (e.times.size() > kMaxExperimentSamples)
      r.Fail(file_node, file_key,
             fmt::format("{}: expected at most {:.0e} samples, got {}", e.file,
                         static_cast<double>(kMaxExperimentSamples), e.times.size()));
    if (!e.times.empty() && e.times.back() > kMaxExperimentSeconds)
      r.Fail(file_node, file_key,
             fmt::format("{}:{}: column '{}': expected the last sample at most {:.0e} s after "
                         "t = 0 (the run simulates up to it), got {} s",
                         e.file, csv.LineOf(e.times.size() - 1), time_column, kMaxExperimentSeconds,
                         FormatNumber(e.times.back())));
    if (!e.times.empty() && e.times.back() > 0) {
      Config run = e.config;
      run.simulation.duration = e.times.back();
      run.simulation.output_dt = std::min(run.simulation.output_dt, run.simulation.duration);
      if (auto v = FindViolation(run))
        r.Fail(file_node, file_key,
               fmt::format("{}: a run to its last sample ({} s) is invalid: {}: {}", e.file,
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
      s.column = columns.count(s.name) ? columns[s.name] : s.name;
      const toml::node& at = column_nodes.count(s.name) ? *column_nodes[s.name] : *name_nodes[k];
      const std::string at_key = column_nodes.count(s.name)
                                     ? r.Path("columns") + "." + s.name
                                     : fmt::format("{}[{}]", r.Path("signals"), k);
      if (!csv.Has(s.column))
        r.Fail(at, at_key,
               fmt::format("signal '{}' needs column '{}', which {} does not have (columns: {})",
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
        r.Fail(at, at_key,
               fmt::format("signal '{}' needs a muscle temperature{}: a thermal muscle model or a "
                           "temperature input",
                           s.name, whose));
      if (quantity == 'P' && !has_column(run_column))
        r.Fail(at, at_key,
               fmt::format("signal '{}' needs an electric input{} (power, voltage or current)",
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
    Rethrow(err, file, r.At(file_node), file_key);
  }
  return e;
}

}  // namespace

char MuscleSignalQuantity(std::string_view name) {
  if (name.empty() || (name[0] != 'F' && name[0] != 'T' && name[0] != 'P')) return 0;
  if (name.size() == 1) return name[0];
  return name.size() > 2 && name[1] == '_' ? name[0] : 0;
}

FitProblem ParseFitProblem(const std::string& text, const std::filesystem::path& source,
                           const std::vector<std::pair<std::string, double>>& overrides) {
  FitProblem p;
  p.source = source;
  p.base = ParseConfig(text, source);  // the model, and TOML syntax errors
  for (const auto& [path, value] : overrides) SetConfigValue(p.base, path, value);
  if (!overrides.empty()) ValidateConfig(p.base, source.string() + " (after --set)");
  const std::string file = source.string();
  const toml::table root = detail::ParseToml(text, file);
  const toml::node* fit_node = root.get("fit");
  if (!fit_node || !fit_node->is_table())
    throw InputError(
        fmt::format("{}: fit: missing [fit] table: `tcpfinger fit` needs fit.parameters and "
                    "[[fit.experiment]] tables (docs/fit.md)",
                    file));
  TableReader fit(*fit_node->as_table(), "fit", file);
  FitOptions& o = p.options;
  o.starts = static_cast<int>(fit.Integer("starts", o.starts, 1, kMaxStarts, "a number of starts"));
  o.seed = static_cast<unsigned long>(fit.IntegerAtLeast("seed", static_cast<long>(o.seed), 0));
  o.max_iterations = static_cast<int>(
      fit.Integer("max_iterations", o.max_iterations, 1, 1000000, "a number of iterations"));
  o.threads =
      static_cast<int>(fit.Integer("threads", o.threads, 0, kMaxThreads, "a number of threads"));
  auto positive = [&](const std::string& key, double& v, const char* unit, double upper) {
    bool present = false;
    v = fit.Number(key, v, unit, &present);
    if (present && !(v > 0 && v < upper))
      fit.Fail(*fit.table().get(key), fit.Path(key),
               fmt::format("expected a number in (0, {}), got {}", FormatNumber(upper),
                           FormatNumber(v)));
  };
  positive("function_tolerance", o.function_tolerance, "1 (relative)", 1.0);
  positive("gradient_tolerance", o.gradient_tolerance, "cost units", 1e300);
  positive("parameter_tolerance", o.parameter_tolerance, "1 (relative)", 1.0);
  positive("fd_step", o.fd_step, "scaled parameter units", 1.0);
  positive("rtol", o.rtol, "1 (relative)", 1.0);
  positive("atol", o.atol, "state units", 1.0);  // an atol of 1 rad or more controls nothing
  positive("sensitivity_rtol", o.sensitivity_rtol, "1 (relative)", 1.0);
  positive("confidence", o.confidence, "1 (fraction)", 1.0);
  const std::string derivatives =
      fit.Choice("derivatives", "sensitivities", {"sensitivities", "central", "forward"});
  o.sensitivities = derivatives == "sensitivities";
  o.forward_differences = derivatives == "forward";
  std::vector<std::string> solvers = NamesOf(kSolverNames);
  solvers.insert(solvers.begin(), "");  // "": the base config's solver
  const std::string solver = fit.Choice("solver", "", solvers);
  if (!solver.empty()) p.base.simulation.solver = *ValueIn(kSolverNames, solver);

  // free parameters
  const toml::array* params =
      fit.Array("parameters", "an array of { name, start, min, max } tables");
  if (!params || params->empty()) {
    const std::string what =
        "no free parameters: list at least one, e.g. parameters = "
        "[{ name = \"finger.stiffness[0]\", start = 0.005, min = 1e-4, max = 0.1 }]";
    if (params) fit.Fail(*fit.table().get("parameters"), fit.Path("parameters"), what);
    throw InputError(fmt::format("{}: fit.parameters: {}", fit.At(), what));
  }
  for (std::size_t i = 0; i < params->size(); ++i) {
    FitParameter par = ReadParameter((*params)[i], i, file, p.base);
    for (const auto& q : p.parameters)
      if (ConfigPathsOverlap(q.name, par.name))
        throw InputError(
            fmt::format("{}: fit.parameters[{}].name: '{}' overlaps '{}', listed before",
                        par.origin, i, par.name, q.name));
    p.parameters.push_back(par);
  }
  for (const auto& par : p.parameters) SetConfigValue(p.base, par.name, par.start);
  if (auto v = FindViolation(p.base))
    throw InputError(
        fmt::format("{}: fit.parameters: the start values give an invalid config: {}: {}",
                    Where(file, *fit.table().get("parameters")), v->key, v->message));

  std::map<std::string, double> weights;
  ReadWeights(fit, "weights", p.base, weights);

  // experiments
  const toml::node* ex = fit.Node("experiment");
  if (!ex)
    throw InputError(
        fmt::format("{}: fit.experiment: missing: add at least one [[fit.experiment]] table with "
                    "file and signals",
                    fit.At()));
  if (!ex->is_array() || ex->as_array()->empty())
    fit.Fail(*ex, "fit.experiment", "expected [[fit.experiment]] tables (an array of tables)");
  std::set<std::string> used_names;
  for (std::size_t i = 0; i < ex->as_array()->size(); ++i) {
    FitExperiment e = ReadExperiment((*ex->as_array())[i], i, file, source, p.base, p.parameters,
                                     weights, p.warnings);
    if (used_names.count(e.name)) e.name = fmt::format("{}_{}", e.name, i);
    used_names.insert(e.name);
    p.experiments.push_back(std::move(e));
  }
  Finish(fit);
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

FitProblem LoadFitProblem(const std::filesystem::path& path,
                          const std::vector<std::pair<std::string, double>>& overrides) {
  return ParseFitProblem(detail::ReadText(path), path, overrides);
}

}  // namespace tcpfinger::analysis
