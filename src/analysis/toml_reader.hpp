#pragma once
// Internal: strict reading of the analysis tables ([sweep], [sensitivity]) with toml++.
// Errors are InputError "file:line:col: key: what was expected", as in src/params/config.cpp.

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "tcpfinger/analysis/runs.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::analysis::detail {

inline std::string DescribeNode(const toml::node& n) {
  if (auto v = n.as_string()) return fmt::format("\"{}\"", v->get());
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) return FormatNumber(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date/time";
}

/// Parses the whole file; throws InputError for a syntax error.
inline toml::table ParseToml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open config file", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Reader {
 public:
  Reader(const toml::table& t, std::string prefix, std::string file)
      : t_(t), prefix_(std::move(prefix)), file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  std::string Path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  bool Has(const std::string& key) const { return t_.contains(key); }
  const toml::table& table() const { return t_; }

  [[noreturn]] void Fail(const toml::source_region& where, const std::string& key,
                         const std::string& what) const {
    throw InputError(fmt::format("{}:{}:{}: {}: {}", file_, where.begin.line, where.begin.column, key, what));
  }
  [[noreturn]] void FailKey(const std::string& key, const std::string& what) const {
    const toml::node* n = t_.get(key);
    Fail(n ? n->source() : t_.source(), Path(key), what);
  }
  [[noreturn]] void Missing(const std::string& key, const std::string& what) const {
    Fail(t_.source(), Path(key), "missing required key: expected " + what);
  }

  const toml::node* Node(const std::string& key) {
    used_.insert(key);
    return t_.get(key);
  }

  std::string String(const std::string& key, const std::string& def) {
    const toml::node* n = Node(key);
    if (!n) return def;
    if (!n->is_string()) Fail(n->source(), Path(key), "expected a string, got " + DescribeNode(*n));
    return n->as_string()->get();
  }
  std::string RequiredString(const std::string& key, const std::string& what) {
    if (!Has(key)) Missing(key, what);
    return String(key, "");
  }
  std::string Choice(const std::string& key, const std::string& def,
                     const std::vector<std::string>& options, bool required = false) {
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "\"" : " | \"") + o + "\"";
    if (required && !Has(key)) Missing(key, list);
    const std::string v = String(key, def);
    for (const auto& o : options)
      if (o == v) return v;
    FailKey(key, fmt::format("expected {}, got \"{}\"", list, v));
  }
  double Number(const std::string& key, double def, const std::string& unit) {
    const toml::node* n = Node(key);
    return n ? AsNumber(*n, Path(key), unit) : def;
  }
  double RequiredNumber(const std::string& key, const std::string& unit) {
    if (!Has(key)) Missing(key, "a number in " + unit);
    return Number(key, 0.0, unit);
  }
  long Integer(const std::string& key, long def, long min, long max, const std::string& what) {
    const toml::node* n = Node(key);
    if (!n) return def;
    if (!n->is_integer())
      Fail(n->source(), Path(key), fmt::format("expected {} (an integer), got {}", what, DescribeNode(*n)));
    const std::int64_t v = n->as_integer()->get();
    if (v < min || v > max)
      Fail(n->source(), Path(key), fmt::format("expected {} in [{}, {}], got {}", what, min, max, v));
    return static_cast<long>(v);
  }
  std::vector<double> Numbers(const std::string& key, const std::string& unit) {
    const toml::node* n = Node(key);
    if (!n) return {};
    const toml::array* a = n->as_array();
    if (!a) Fail(n->source(), Path(key), fmt::format("expected an array of numbers in {}, got {}", unit, DescribeNode(*n)));
    std::vector<double> out;
    for (std::size_t i = 0; i < a->size(); ++i)
      out.push_back(AsNumber((*a)[i], fmt::format("{}[{}]", Path(key), i), unit));
    return out;
  }
  /// An array of strings; `where` receives each element's position.
  std::vector<std::string> Strings(const std::string& key, std::vector<toml::source_region>* where = nullptr) {
    const toml::node* n = Node(key);
    if (!n) return {};
    const toml::array* a = n->as_array();
    if (!a) Fail(n->source(), Path(key), "expected an array of strings, got " + DescribeNode(*n));
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!(*a)[i].is_string())
        Fail((*a)[i].source(), fmt::format("{}[{}]", Path(key), i), "expected a string, got " + DescribeNode((*a)[i]));
      out.push_back((*a)[i].as_string()->get());
      if (where) where->push_back((*a)[i].source());
    }
    return out;
  }
  /// Every key not read is an error; keys in `not_applicable` get "does not apply <why>".
  void Finish(const std::set<std::string>& not_applicable = {}, const std::string& why = "") const {
    for (auto&& [k, v] : t_) {
      const std::string key(k.str());
      if (not_applicable.count(key)) Fail(v.source(), Path(key), "does not apply " + why);
      if (!used_.count(key)) Fail(v.source(), Path(key), "unknown key");
    }
  }

 private:
  double AsNumber(const toml::node& n, const std::string& path, const std::string& unit) const {
    if (!n.is_number()) Fail(n.source(), path, fmt::format("expected a number in {}, got {}", unit, DescribeNode(n)));
    const double v = n.value<double>().value();
    if (!std::isfinite(v)) Fail(n.source(), path, fmt::format("expected a finite number in {}, got {}", unit, DescribeNode(n)));
    return v;
  }

  const toml::table& t_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> used_;
};

}  // namespace tcpfinger::analysis::detail

namespace tcpfinger::analysis::detail {

/// 64-bit FNV-1a of a text (identifies a plan in run-table metadata).
inline std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace tcpfinger::analysis::detail

namespace tcpfinger::analysis::detail {

struct ExperimentKeys {
  std::filesystem::path path;  // resolved; empty if none
  std::string time_column = "t";
  AngleUnit unit = AngleUnit::kRad;
};

/// experiment, experiment_time_column, experiment_angle_unit; the path is relative to the
/// config file's folder. The file is loaded here so that a bad table is reported now.
inline ExperimentKeys ReadExperimentKeys(Reader& r, const std::filesystem::path& source,
                                         std::shared_ptr<const Experiment>* loaded) {
  ExperimentKeys k;
  const std::string file = r.String("experiment", "");
  k.time_column = r.String("experiment_time_column", "t");
  k.unit = r.Choice("experiment_angle_unit", "rad", {"rad", "deg"}) == "deg" ? AngleUnit::kDeg : AngleUnit::kRad;
  if (file.empty()) {
    if (r.Has("experiment")) r.FailKey("experiment", "expected a CSV file path, got \"\"");
    for (const char* key : {"experiment_time_column", "experiment_angle_unit"})
      if (r.Has(key)) r.FailKey(key, "does not apply without experiment (a measured CSV)");
    return k;
  }
  std::filesystem::path f(file);
  if (f.is_relative()) f = (source.has_parent_path() ? source.parent_path() : std::filesystem::path(".")) / f;
  k.path = f.lexically_normal();
  try {
    *loaded = std::make_shared<const Experiment>(LoadExperiment(k.path, k.time_column, k.unit));
  } catch (const InputError& e) {
    r.FailKey("experiment", e.what());
  }
  return k;
}

/// outputs: a non-empty array of output names, each checked against the columns of a run of
/// `base` and the experiment.
inline std::vector<std::string> ReadOutputs(Reader& r, const Config& base,
                                            const std::shared_ptr<const Experiment>& experiment) {
  if (!r.Has("outputs")) r.Missing("outputs", "an array of output names such as [\"peak_q1\", \"t90_q1\"]");
  std::vector<toml::source_region> where;
  std::vector<std::string> names = r.Strings("outputs", &where);
  if (names.empty()) r.FailKey("outputs", "expected at least one output name such as \"peak_q1\"");
  std::vector<OutputSpec> all;
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      all.push_back(ParseOutput(names[i]));
      const OutputEvaluator check(base, {all.back()}, experiment);
      for (std::size_t j = 0; j < i; ++j)
        if (names[j] == names[i]) throw InputError(fmt::format("output '{}' is listed twice", names[i]));
    } catch (const InputError& e) {
      r.Fail(where[i], fmt::format("{}[{}]", r.Path("outputs"), i), e.what());
    }
  }
  return names;
}

/// Identifies the base config's values (numbers and input profile) for run-table metadata, so
/// that shards of different configs are not merged. Paths are left out: they differ between
/// machines.
inline std::string ConfigFingerprint(const Config& c) {
  std::string s;
  for (const auto& p : ConfigValuePaths()) s += p + "=" + FormatNumber(GetConfigValue(c, p)) + ";";
  s += fmt::format("model={};muscle={};quantity={};profile={};", static_cast<int>(c.finger.model),
                   static_cast<int>(c.muscle.model), static_cast<int>(c.input.quantity),
                   static_cast<int>(c.input.profile.kind));
  for (const auto& pt : c.input.profile.points) s += FormatNumber(pt[0]) + ":" + FormatNumber(pt[1]) + ";";
  for (double v : c.muscle.numerator) s += FormatNumber(v) + ";";
  for (double v : c.muscle.denominator) s += FormatNumber(v) + ";";
  const auto& o = c.simulation;
  s += fmt::format("sim={};{};{};{};{};{};{};{};", FormatNumber(o.duration), FormatNumber(o.output_dt),
                   static_cast<int>(o.solver), FormatNumber(o.rtol), FormatNumber(o.atol),
                   FormatNumber(o.step), FormatNumber(o.max_step), o.isometric);
  s += fmt::format("bools={};{};", c.muscle.work_coupling, c.muscle.stop_at_max_temperature);
  return s;
}

/// Checks a parameter path against `base`; fails at `where` with the reason.
inline void CheckParameterPath(const Reader& r, const toml::source_region& where, const std::string& key,
                               const std::string& path, const Config& base) {
  try {
    (void)GetConfigValue(base, path);
  } catch (const InputError& e) {
    r.Fail(where, key, e.what());
  }
}

/// "finger.damping" and "finger.damping[1]" (or the same path twice) write the same value.
inline bool PathsOverlap(const std::string& a, const std::string& b) {
  if (a == b) return true;
  auto base = [](const std::string& p) { return p.substr(0, p.find('[')); };
  const bool ai = a.find('[') != std::string::npos, bi = b.find('[') != std::string::npos;
  return base(a) == base(b) && (!ai || !bi);
}

}  // namespace tcpfinger::analysis::detail
