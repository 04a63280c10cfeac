// TOML -> Config and back, driven by the config schema (config_schema.cpp mounts the tables,
// each declared in its schema_<table>.cpp): the boundary where every user value is type-checked
// and range-checked.
#include "tcpfinger/params/config.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>

#include "schema_impl.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"
#include "toml_reader.hpp"

namespace tcpfinger {

namespace {

using detail::Positions;
using detail::TableReader;
using schema::BoundGroup;
using schema::BoundKey;
using schema::ConfigSchema;

const BoundGroup& GroupNamed(const std::string& table) {
  for (const auto& g : ConfigSchema())
    if (g.table == table) return g;
  throw std::out_of_range("no config table " + table);
}

// the analysis tables (BoundGroup::analysis), in the read order
const std::vector<std::string>& AnalysisTables() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const std::string& t : schema::ReadOrder())
      if (GroupNamed(t).analysis) out.push_back(t);
    return out;
  }();
  return names;
}

bool IsAnalysisTable(const std::string& table) {
  const auto& t = AnalysisTables();
  return std::find(t.begin(), t.end(), table) != t.end();
}

// the analysis table `table` as absent
void ClearTable(Config& c, const std::string& table) {
  if (table == "fit") c.fit = FitTable{};
  if (table == "sweep") c.sweep = SweepTable{};
  if (table == "sensitivity") c.sensitivity = SensitivityTable{};
  if (table == "tune") c.tune = TuneTable{};
}

// the positions as "file:line:col" texts (Config::key_positions)
std::shared_ptr<const std::map<std::string, std::string>> PositionTexts(const Positions& p,
                                                                        const std::string& file) {
  auto out = std::make_shared<std::map<std::string, std::string>>();
  for (const auto& [k, pos] : p) (*out)[k] = detail::Where(file, pos);
  return out;
}

// a violation found after reading, at the key if it was written, else at its table
[[noreturn]] void ThrowAt(const Config& c, const Violation& v) {
  throw InputError(fmt::format("{}: {}: {}", WhereGiven(c, v.key), v.key, v.message));
}

const BoundKey* KeyAt(const std::string& path) {
  for (const auto& g : ConfigSchema())
    for (const auto& k : g.keys)
      if (k.path == path) return &k;
  return nullptr;
}

}  // namespace

const char* QuantityName(Quantity q) { return NameIn(kQuantityNames, q); }

const char* QuantityUnit(Quantity q) {
  switch (q) {
    case Quantity::kForce:
      return "N";
    case Quantity::kPower:
      return "W";
    case Quantity::kVoltage:
      return "V";
    case Quantity::kCurrent:
      return "A";
    case Quantity::kTemperature:
      return "deg C";
  }
  return "?";
}

const char* ProfileKindName(ProfileKind k) { return NameIn(kProfileKindNames, k); }

const char* MeasureName(MeasureKind m) { return NameIn(kMeasureNames, m); }

const char* MeasureUnit(MeasureKind m) {
  switch (m) {
    case MeasureKind::kQ1:
    case MeasureKind::kQ2:
    case MeasureKind::kQ3:
    case MeasureKind::kQSum:
      return "rad";
    case MeasureKind::kTipX:
    case MeasureKind::kTipY:
    case MeasureKind::kS:
      return "m";
    case MeasureKind::kF:
      return "N";
  }
  return "?";
}

std::optional<Violation> FindViolation(const Config& c) {
  if (c.actuators.empty()) return Violation{"actuator", "expected at least one actuator"};
  for (const std::string& table : schema::ReadOrder())
    if (auto v = GroupNamed(table).validate(c)) return v;
  return std::nullopt;
}

void ValidateConfig(const Config& config, const std::string& context) {
  if (auto v = FindViolation(config))
    throw InputError(fmt::format("{}: {}: {}", context, v->key, v->message));
}

Config ParseConfig(const std::string& text, const std::filesystem::path& source) {
  const toml::table root = detail::ParseToml(text, source.string());
  Positions positions;
  Config c;
  c.source = source;
  const std::filesystem::path base = source.has_parent_path() ? source.parent_path() : ".";
  TableReader top(root, "", source.string(), &positions);
  // an unknown table first: a misspelt [simulaton] is that, not a missing [simulation]
  std::vector<std::string> tables = schema::ReadOrder();
  const std::vector<std::string> others = {"plot"};  // read by that command
  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (std::find(tables.begin(), tables.end(), key) != tables.end() ||
        std::find(others.begin(), others.end(), key) != others.end())
      continue;
    std::vector<std::string> names = tables;
    names.insert(names.end(), others.begin(), others.end());
    const std::string near = detail::Closest(key, names);
    const std::string what = v.is_table() ? "unknown table" : "unknown key";
    top.Fail(v, key, what + (near.empty() ? "" : fmt::format("; did you mean [{}]?", near)));
  }
  const bool actuators = root.contains("actuator");
  for (const std::string& name : schema::ReadOrder()) {
    const BoundGroup& g = GroupNamed(name);
    if (actuators && (name == "tendon" || name == "input" || name == "muscle")) {
      // each [[actuator]] has its own routing, [actuator.input] and [actuator.muscle]
      if (const toml::node* n = root.get(name))
        top.Fail(*n, name,
                 fmt::format("does not apply with [[actuator]] tables (give each actuator's {} "
                             "in its table{})",
                             name == "tendon" ? "moment_arms or offset" : name,
                             name == "tendon" ? "" : fmt::format(", [actuator.{}]", name)));
      continue;
    }
    if (name == "input" && c.controller.enabled()) {
      // the controller computes the input: [input] holds only its quantity (docs/control.md)
      if (const toml::node* n = root.get("input"))
        top.Fail(*n, "input",
                 "does not apply with a [controller] (it computes the muscle's input; give its "
                 "quantity as controller.quantity)");
      c.actuators.front().input = InputSpec{};
      c.actuators.front().input.quantity = c.controller.quantity;
      top.MarkUsed("input");
      continue;
    }
    if (g.array) {
      g.read_array(c, top, base);
      continue;
    }
    if (const toml::table* t = top.Table(name)) {
      TableReader r = top.Sub(*t, name);
      g.read(c, r, base);
    } else if (g.required) {
      top.Missing(name, g.required_what);
    } else if (g.on_absent) {
      g.on_absent(c);
    }
  }
  for (const std::string& k : others) top.MarkUsed(k);
  top.Finish();
  // a muscle given by its geometry has its resistance per metre of fibre instead of R0
  const MuscleParams& muscle = c.actuators.front().muscle;
  const Quantity quantity = c.actuators.front().input.quantity;
  const bool geometry =
      muscle.model == MuscleKind::kThermal && muscle.parameters == MuscleParameters::kGeometry;
  const char* resistance_key = geometry ? "muscle.resistance_per_length" : "muscle.resistance";
  if (!actuators && (quantity == Quantity::kVoltage || quantity == Quantity::kCurrent) &&
      !positions.count(resistance_key)) {
    const auto where =
        root.get("muscle") ? root.get("muscle")->source() : root.get("input")->source();
    top.Fail(where, resistance_key,
             fmt::format(
                 "missing required key: a {} input needs the muscle's {}", QuantityName(quantity),
                 geometry ? "resistance per metre of fibre in ohm/m" : "resistance R0 in ohm"));
  }
  for (const auto& [key, _] : positions) c.keys_given.insert(ConfigKeyOf(key));
  c.key_positions = PositionTexts(positions, source.string());
  if (auto v = FindViolation(c)) ThrowAt(c, *v);
  return c;
}

std::string WhereGiven(const Config& c, const std::string& path) {
  if (c.key_positions) {
    const auto& at = *c.key_positions;
    std::string k = path;
    auto it = at.find(k);
    // up the path one component at a time: "actuator[1].muscle.x" -> "actuator[1].muscle"
    while (it == at.end() && !k.empty() && (k.find('.') != std::string::npos || k.back() == ']')) {
      k = k.back() == ']' ? k.substr(0, k.rfind('[')) : k.substr(0, k.rfind('.'));
      it = at.find(k);
    }
    if (it != at.end()) return it->second;
  }
  return c.source.empty() ? std::string("config") : c.source.string() + ":1:1";
}

std::string AnalysisTableToml(const Config& c, const std::string& table) {
  if (!IsAnalysisTable(table)) throw std::out_of_range("no analysis table " + table);
  return GroupNamed(table).write(c, true);
}

Config WithAnalysisTable(const Config& base, const std::string& table, const std::string& text,
                         const std::filesystem::path& source) {
  if (!IsAnalysisTable(table)) throw std::out_of_range("no analysis table " + table);
  const toml::table root = detail::ParseToml(text, source.string());
  Positions positions;
  TableReader top(root, "", source.string(), &positions);
  Config c = base;
  ClearTable(c, table);
  if (const toml::table* t = top.Table(table)) {
    TableReader r = top.Sub(*t, table);
    GroupNamed(table).read(c, r, source.has_parent_path() ? source.parent_path() : ".");
  }
  auto at = std::make_shared<std::map<std::string, std::string>>();
  if (base.key_positions) *at = *base.key_positions;
  const auto read = PositionTexts(positions, source.string());
  for (const auto& [k, v] : *read) (*at)[k] = v;
  c.key_positions = std::move(at);
  if (auto v = GroupNamed(table).validate(c)) ThrowAt(c, *v);
  return c;
}

std::string EntryPath(const std::string& path, const std::string& name) {
  return detail::MapEntryPath(path, name);
}

Config ModelOnly(const Config& config) {
  Config c = config;
  for (const std::string& t : AnalysisTables()) ClearTable(c, t);
  return c;
}

bool IsAnalysisPath(const std::string& path) {
  const std::string table = path.substr(0, path.find_first_of(".["));
  return IsAnalysisTable(table);
}

std::vector<std::string> PlausibilityWarnings(const Config& c) {
  std::vector<std::string> out;
  for (const BoundGroup& g : ConfigSchema())
    for (auto& line : g.implausible(c)) {
      const std::string key = line.substr(0, line.find(':'));
      if (c.keys_given.empty() || c.keys_given.count(key)) out.push_back(std::move(line));
    }
  return out;
}

Config LoadConfig(const std::filesystem::path& path) {
  return ParseConfig(detail::ReadText(path), path);
}

std::string EscapeControl(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '\n')
      out += "\\n";
    else if (ch == '\r')
      out += "\\r";
    else if (ch == '\t')
      out += "\\t";
    else if (u < 0x20 || u == 0x7f)
      out += fmt::format("\\u{:04x}", u);
    else
      out += ch;
  }
  return out;
}

std::string TomlQuote(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else {
      out += EscapeControl(std::string(1, ch));
    }
  }
  return out + "\"";
}

std::string ToToml(const Config& c, bool file_paths) {
  std::string out;
  for (const BoundGroup& g : ConfigSchema()) {
    if (g.analysis) continue;  // AnalysisTableToml
    const std::string table = g.write(c, file_paths);
    if (table.empty()) continue;
    out += (out.empty() ? "" : "\n") + table;
  }
  return out;
}

std::string ConfigKeyOf(const std::string& path) {
  const auto dot = path.rfind('.');
  const auto br = path.find('[', dot == std::string::npos ? 0 : dot);
  return br == std::string::npos ? path : path.substr(0, br);
}

namespace {

struct Resolved {
  const BoundKey* key;
  int index;    // -1: every element
  int element;  // the element of an array of tables ("object[1].radius"); -1: none
};

// "name" or "name[index]" with a 0-based index (up to 6 digits); `path` names it in messages
std::pair<std::string, int> SplitIndex(const std::string& text, const std::string& path) {
  const auto br = text.find('[');
  if (br == std::string::npos) return {text, -1};
  const auto close = text.find(']', br);
  const std::string idx =
      text.substr(br + 1, close == std::string::npos ? std::string::npos : close - br - 1);
  if (close != text.size() - 1 || idx.empty() || idx.size() > 6 ||
      idx.find_first_not_of("0123456789") != std::string::npos)
    throw InputError(
        fmt::format("parameter '{}': expected name or name[index] with a 0-based index", path));
  return {text.substr(0, br), std::stoi(idx)};
}

bool Settable(KeyType t) {
  return t == KeyType::kNumber || t == KeyType::kVector2 || t == KeyType::kVector3 ||
         t == KeyType::kInteger;
}

int SizeOf(KeyType t) { return t == KeyType::kVector2 ? 2 : t == KeyType::kVector3 ? 3 : 0; }

// a key --set may give as text: a choice, a flag, a string (not a file: the run record resolves
// it against the config's folder)
bool TextSettable(KeyType t) {
  return t == KeyType::kChoice || t == KeyType::kBool || t == KeyType::kString;
}

// the paths --set reaches (numbers, choices, flags, strings), in the form a path is written
// ("object[i].radius" for an element key)
std::vector<std::string> SettablePaths() {
  std::vector<std::string> out;
  for (const BoundGroup& g : ConfigSchema())
    for (const BoundKey& k : g.keys)
      if (Settable(k.type) || TextSettable(k.type)) out.push_back(k.path);
  return out;
}

Resolved Resolve(const std::string& path, bool text = false) {
  std::string name = path;
  int element = -1;
  // an element of an array of tables: table[i].key (object[0].center[1])
  const auto dot = path.find("].");
  if (dot != std::string::npos) {
    const auto [table, i] = SplitIndex(path.substr(0, dot + 1), path);
    element = i;
    name = table + "[i]." + path.substr(dot + 2);
  }
  const auto [base, index] =
      SplitIndex(element >= 0 ? name.substr(name.find("[i].") + 4) : name, path);
  if (element >= 0)
    name = name.substr(0, name.find("[i].") + 4) + base;
  else
    name = base;
  const BoundKey* key = KeyAt(name);
  if (!key || !(Settable(key->type) || (text && TextSettable(key->type))) ||
      (key->element != (element >= 0))) {
    if (key && key->element == (element >= 0) && TextSettable(key->type))
      throw InputError(fmt::format("parameter '{}': expected a number, got a {} key", path,
                                   key->type == KeyType::kChoice ? "choice"
                                   : key->type == KeyType::kBool ? "true/false"
                                                                 : "string"));
    const std::string close = detail::Closest(name, SettablePaths());
    throw InputError(fmt::format(
        "parameter '{}': unknown config path{} (paths: finger.stiffness[0..2], "
        "finger.damping, muscle.heat_loss, object[0].radius, simulation.solver, ...; see "
        "docs/config.md)",
        path, close.empty() ? "" : fmt::format(" (did you mean '{}'?)", close)));
  }
  if (index >= 0 && TextSettable(key->type))
    throw InputError(fmt::format("parameter '{}': '{}' is a {}, not an array", path,
                                 path.substr(0, path.rfind('[')),
                                 key->type == KeyType::kBool ? "flag" : "name"));
  if (index >= 0) {
    if (SizeOf(key->type) == 0)
      throw InputError(fmt::format("parameter '{}': '{}' is a number, not an array", path,
                                   path.substr(0, path.rfind('['))));
    if (index >= SizeOf(key->type))
      throw InputError(
          fmt::format("parameter '{}': index {} out of range: '{}' has {} elements (0-based)", path,
                      index, path.substr(0, path.rfind('[')), SizeOf(key->type)));
  }
  return {key, index, element};
}

double* Element(schema::Value& v, int i) {
  if (auto* d = std::get_if<double>(&v)) return d;
  if (auto* v2 = std::get_if<Eigen::Vector2d>(&v)) return v2->data() + i;
  return std::get<Eigen::Vector3d>(v).data() + i;
}

// the value of r's key in `config` (an element's: checked against the config's elements)
schema::Value ValueOf(const Config& config, const Resolved& r, const std::string& path) {
  if (r.element < 0) return r.key->get(config);
  const std::size_t n = r.key->count(config);
  if (static_cast<std::size_t>(r.element) >= n)
    throw InputError(fmt::format("parameter '{}': the config has {} [[{}]] table{} (0-based)", path,
                                 n, r.key->table, n == 1 ? "" : "s"));
  return r.key->get_at(config, static_cast<std::size_t>(r.element));
}

// with [[actuator]] tables the first actuator's keys are actuator[0].*, not tendon.*, input.*,
// muscle.*
void CheckActuatorForm(const Config& config, const Resolved& r, const std::string& path) {
  if (!config.actuator_form() || r.element >= 0) return;
  const std::string& t = r.key->table;
  if (t == "tendon" || t == "input" || t == "muscle")
    throw InputError(fmt::format(
        "parameter '{}': the config gives its actuators as [[actuator]] tables: name the "
        "actuator, e.g. actuator[0].{}{}",
        path, t == "tendon" ? "" : t + ".", path.substr(path.find('.') + 1)));
}

}  // namespace

int MuscleStateCount(const MuscleParams& m, Quantity q) {
  switch (m.model) {
    case MuscleKind::kNone:
      return 0;
    case MuscleKind::kThermal:
      return q == Quantity::kTemperature ? 0 : 1;
    case MuscleKind::kTransferFunction:
      return m.denominator.empty() ? 1 : static_cast<int>(m.denominator.size()) - 1;
  }
  return 0;
}

double GetConfigValue(const Config& config, const std::string& path) {
  const Resolved r = Resolve(path);
  CheckActuatorForm(config, r, path);
  schema::Value v = ValueOf(config, r, path);
  if (const auto* n = std::get_if<std::int64_t>(&v)) return static_cast<double>(*n);
  return *Element(v, std::max(r.index, 0));
}

void SetConfigValue(Config& config, const std::string& path, double value) {
  const Resolved r = Resolve(path);
  // as a config file and --set: a value is a finite number (inf or nan would reach the run
  // record, which could not be read back)
  if (!std::isfinite(value))
    throw InputError(
        fmt::format("parameter '{}': expected a finite number, got {}", path, FormatNumber(value)));
  CheckActuatorForm(config, r, path);
  schema::Value v = ValueOf(config, r, path);
  if (r.key->type == KeyType::kInteger) {
    // a count or a seed: a whole number that an int64 holds (2^63 is the first that does not)
    if (!(value == std::floor(value) && std::abs(value) < 9.2233720368547758e18))
      throw InputError(
          fmt::format("parameter '{}': expected an integer, got {}", path, FormatNumber(value)));
    v = static_cast<std::int64_t>(value);
    if (r.element < 0)
      r.key->set(config, v);
    else
      r.key->set_at(config, static_cast<std::size_t>(r.element), v);
    return;
  }
  const int n = std::max(SizeOf(r.key->type), 1);
  for (int i = 0; i < n; ++i)
    if (r.index < 0 || r.index == i) *Element(v, i) = value;
  if (r.element < 0)
    r.key->set(config, v);
  else
    r.key->set_at(config, static_cast<std::size_t>(r.element), v);
}

bool IsNumericConfigPath(const std::string& path) {
  // a choice with an index (simulation.solver[0]) is a text path too: SetConfigText names it
  for (const std::string& p : {path, path.back() == ']' ? path.substr(0, path.rfind('[')) : path}) {
    try {
      return Settable(Resolve(p, true).key->type);
    } catch (const InputError&) {
    }
  }
  return true;  // unknown: the number's check comes first, as before text values
}

void SetConfigText(Config& config, const std::string& path, const std::string& text) {
  const Resolved r = Resolve(path, true);
  if (Settable(r.key->type)) {
    double v = 0;
    if (!ParseDouble(text, v))
      throw InputError(fmt::format("parameter '{}': {}", path, NumberProblem(text)));
    SetConfigValue(config, path, v);
    return;
  }
  CheckActuatorForm(config, r, path);
  schema::Value v;
  switch (r.key->type) {
    case KeyType::kChoice: {
      const auto& c = r.key->choices;
      if (std::find(c.begin(), c.end(), text) == c.end()) {
        const std::string close = detail::Closest(text, c);
        throw InputError(fmt::format(
            "parameter '{}': expected {}, got {}{}", path, detail::ChoiceList(c), QuoteValue(text),
            close.empty() ? "" : fmt::format(" (did you mean \"{}\"?)", close)));
      }
      v = text;
      break;
    }
    case KeyType::kBool:
      if (text != "true" && text != "false")
        throw InputError(
            fmt::format("parameter '{}': expected true or false, got {}", path, QuoteValue(text)));
      v = text == "true";
      break;
    default:  // a string
      v = text;
      break;
  }
  if (r.element < 0)
    r.key->set(config, v);
  else {
    (void)ValueOf(config, r, path);  // the element exists
    r.key->set_at(config, static_cast<std::size_t>(r.element), v);
  }
}

std::optional<std::string> UnusedConfigValue(const Config& c, const std::string& path) {
  // an element of an array of tables ("actuator[1].muscle.gain"): its table's own rules
  if (path.find("].") != std::string::npos) {
    try {
      const Resolved r = Resolve(path, true);
      if (!r.key->present(c)) return r.key->absent_why;
      if (r.element >= 0 && r.key->unused_at &&
          static_cast<std::size_t>(r.element) < r.key->count(c))
        return r.key->unused_at(c, static_cast<std::size_t>(r.element));
    } catch (const InputError&) {
    }
    return std::nullopt;
  }
  const BoundKey* key = KeyAt(path.substr(0, path.find('[')));
  if (!key) return std::nullopt;
  if (!key->present(c)) return key->absent_why;
  if (auto na = key->refused(c)) return na->no_effect;
  return key->unused(c);
}

bool ConfigPathsOverlap(const std::string& a, const std::string& b) {
  if (a == b) return true;
  // the key without a component index at its end ("object[0].center[1]" -> "object[0].center")
  auto whole = [](const std::string& p) {
    const auto br = p.rfind('[');
    const auto dot = p.rfind('.');
    return br != std::string::npos && p.back() == ']' && (dot == std::string::npos || br > dot)
               ? p.substr(0, br)
               : p;
  };
  const std::string wa = whole(a), wb = whole(b);
  return wa == wb && (wa == a || wb == b);
}

std::vector<std::string> ConfigValuePaths() {
  std::vector<std::string> out;
  for (const BoundGroup& g : ConfigSchema())
    for (const BoundKey& k : g.keys) {
      if (!k.settable()) continue;
      out.push_back(k.path);
      for (int i = 0; i < k.size(); ++i) out.push_back(fmt::format("{}[{}]", k.path, i));
    }
  return out;
}

}  // namespace tcpfinger
