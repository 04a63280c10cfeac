// The config schema: every table of a run config mounted in the docs' (and the run record's)
// order. Each table's keys are declared once, next to its struct, in its own file
// (schema_finger.cpp, schema_muscle.cpp, ...: schema_declare.hpp lists them); reading, range
// checks, the run record, path rewriting, --set paths, the no-effect warnings and the
// docs/config.md tables all come from those declarations (schema_engine.hpp, config.cpp). To
// add a key: one declaration in its table's file and its use (docs/architecture.md).
#include <fmt/format.h>

#include <cmath>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

std::string Range::Words() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (hi_inf && !lo_inf) return fmt::format("{} {}", lo_open ? ">" : ">=", Num(lo));
  if (lo_inf && !hi_inf) return fmt::format("{} {}", hi_open ? "<" : "<=", Num(hi));
  if (lo_inf && hi_inf) return "";
  return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", Num(lo), Num(hi), hi_open ? ")" : "]");
}

// a number as TOML: -0.0 keeps its sign and stays a float ("-0" would be the integer 0, and a
// record of it would not reproduce its run; found by fuzz/fuzz_config)
namespace {
std::string TomlNum(double x) { return x == 0 && std::signbit(x) ? std::string("-0.0") : Num(x); }
}  // namespace

std::string FormatValue(KeyType type, const Value& v) {
  switch (type) {
    case KeyType::kNumber:
      return TomlNum(std::get<double>(v));
    case KeyType::kVector2: {
      const auto& x = std::get<Eigen::Vector2d>(v);
      return fmt::format("[{}, {}]", TomlNum(x[0]), TomlNum(x[1]));
    }
    case KeyType::kVector3: {
      const auto& x = std::get<Eigen::Vector3d>(v);
      return fmt::format("[{}, {}, {}]", TomlNum(x[0]), TomlNum(x[1]), TomlNum(x[2]));
    }
    case KeyType::kBool:
      return std::get<bool>(v) ? "true" : "false";
    case KeyType::kChoice:
    case KeyType::kString:
    case KeyType::kFile:
      return TomlQuote(std::get<std::string>(v));
    case KeyType::kNumbers: {
      std::string s = "[";
      const auto& x = std::get<std::vector<double>>(v);
      for (std::size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + TomlNum(x[i]);
      return s + "]";
    }
    case KeyType::kPoints:
    case KeyType::kRanges: {
      std::string s = "[";
      const auto& x = std::get<std::vector<Eigen::Vector2d>>(v);
      for (std::size_t i = 0; i < x.size(); ++i)
        s += fmt::format("{}[{}, {}]", i ? ", " : "", TomlNum(x[i][0]), TomlNum(x[i][1]));
      return s + "]";
    }
    case KeyType::kInteger:
      return std::to_string(std::get<std::int64_t>(v));
    case KeyType::kStrings: {
      std::string s = "[";
      const auto& x = std::get<std::vector<std::string>>(v);
      for (std::size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + TomlQuote(x[i]);
      return s + "]";
    }
    case KeyType::kNumberMap:
    case KeyType::kStringMap: {
      // { name = value, ... }: a name that is no bare key in quotes (MapEntryPath's rule)
      auto name = [](const std::string& n) {
        const std::string p = detail::MapEntryPath("", n);
        return p.substr(1);
      };
      std::string s;
      if (type == KeyType::kNumberMap) {
        for (const auto& [n, x] : std::get<std::map<std::string, double>>(v))
          s += (s.empty() ? "" : ", ") + name(n) + " = " + TomlNum(x);
      } else {
        for (const auto& [n, x] : std::get<std::map<std::string, std::string>>(v))
          s += (s.empty() ? "" : ", ") + name(n) + " = " + TomlQuote(x);
      }
      return s.empty() ? "{}" : "{ " + s + " }";
    }
    case KeyType::kTables:
    case KeyType::kTable:
      break;
  }
  return "";
}

const std::vector<BoundGroup>& ConfigSchema() {
  static const std::vector<BoundGroup> schema = {
      Bind(FingerGroup()), Bind(TendonGroup()), Bind(InitialGroup()), Bind(InputGroup()),
      Bind(ControllerGroup()), Bind(ReferenceGroup()), Bind(FeedforwardGroup()),
      Bind(MuscleGroup()), BindActuators(), Bind(SimulationGroup()), BindArray(ObjectGroup()),
      Bind(ContactGroup()),
      // the analysis tables (not in the run record)
      Bind(FitGroup()), Bind(SweepGroup()), Bind(SensitivityGroup()), Bind(TuneGroup())};
  return schema;
}

const std::vector<std::string>& ReadOrder() {
  // [simulation] and [input] are required and reported in this order; [muscle] needs the input,
  // which a [controller] replaces (read before [input]); [controller.reference] is read with
  // [controller]
  static const std::vector<std::string> order = {
      "finger",   "tendon", "initial", "simulation", "controller", "input",       "muscle",
      "actuator", "object", "contact", "fit",        "sweep",      "sensitivity", "tune"};
  return order;
}

}  // namespace tcpfinger::schema

namespace tcpfinger {

std::vector<TableDescription> DescribeConfig() {
  std::vector<TableDescription> out;
  for (const auto& g : schema::ConfigSchema()) {
    out.push_back(g.describe());
    out.back().page = g.page;
    if (!g.describe_nested) continue;
    for (auto& t : g.describe_nested()) {
      t.page = g.page;
      out.push_back(std::move(t));
    }
  }
  return out;
}

std::vector<std::string> ConfigTableNames() {
  std::vector<std::string> out;
  for (const auto& t : DescribeConfig()) out.push_back(t.name);
  return out;
}

std::string KeyTableMarkdown(const std::string& table) {
  for (const TableDescription& t : DescribeConfig()) {
    if (t.name != table) continue;
    std::string md =
        "| key | unit | default | source | range | plausible | applies when | meaning |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& k : t.keys)
      md += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} | {} |\n", k.name, k.unit,
                        k.default_text, k.source, k.range.empty() ? "-" : k.range,
                        k.plausible.empty() ? "-" : k.plausible,
                        k.applies.empty() ? "always" : k.applies, k.meaning);
    return md;
  }
  throw std::out_of_range("no config table " + table);
}

}  // namespace tcpfinger
