// Strict TOML table reading shared by the config and the analysis tables (toml_reader.hpp).
#include "toml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::detail {

std::string DescribeNode(const toml::node& n) {
  if (auto v = n.as_string()) return fmt::format("\"{}\"", v->get());
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) return FormatNumber(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date/time";
}

double NumberValue(const toml::node& n) {
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  return n.as_floating_point()->get();
}

std::string Where(const std::string& file, const toml::source_position& at) {
  return fmt::format("{}:{}:{}", file, at.line, at.column);
}

std::string Where(const std::string& file, const toml::node& n) {
  return Where(file, n.source().begin);
}

toml::table ParseToml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("{}: TOML syntax error: {}", Where(source, e.source().begin), e.description()));
  }
}

std::string ReadText(const std::filesystem::path& path) {
  return ReadInputFile(path, "config file");
}

TableReader::TableReader(const toml::table& t, std::string prefix, std::string file,
                         Positions* positions)
    : t_(t), prefix_(std::move(prefix)), file_(std::move(file)), positions_(positions) {}

TableReader TableReader::Sub(const toml::table& t, std::string prefix) const {
  return TableReader(t, std::move(prefix), file_, positions_);
}

std::string TableReader::Path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void TableReader::Fail(const toml::source_region& where, const std::string& key,
                       const std::string& what) const {
  throw InputError(fmt::format("{}: {}: {}", Where(file_, where.begin), key, what));
}

void TableReader::FailKey(const std::string& key, const std::string& what) const {
  const toml::node* n = t_.get(key);
  Fail(n ? n->source() : t_.source(), Path(key), what);
}

void TableReader::Missing(const std::string& key, const std::string& what) const {
  Fail(t_.source(), Path(key), "missing required key: expected " + what);
}

const toml::node* TableReader::Node(const std::string& key) {
  used_.insert(key);
  const toml::node* n = t_.get(key);
  if (n && positions_) (*positions_)[Path(key)] = n->source().begin;
  return n;
}

double TableReader::Number(const std::string& key, double def, const std::string& unit,
                           bool* present) {
  const toml::node* n = Node(key);
  if (present) *present = n != nullptr;
  return n ? AsNumber(*n, Path(key), unit) : def;
}

double TableReader::RequiredNumber(const std::string& key, const std::string& unit) {
  if (!Has(key)) Missing(key, "a number in " + unit);
  return Number(key, 0.0, unit);
}

std::vector<double> TableReader::Numbers(const std::string& key, const std::string& unit) {
  const toml::node* n = Node(key);
  if (!n) return {};
  const toml::array* a = n->as_array();
  if (!a)
    Fail(*n, Path(key),
         fmt::format("expected an array of numbers in {}, got {}", unit, DescribeNode(*n)));
  return Elements(*a, Path(key), unit);
}

std::vector<double> TableReader::Numbers(const std::string& key, std::size_t n_min,
                                         std::size_t n_max, const std::string& unit,
                                         bool* present) {
  const toml::node* n = Node(key);
  if (present) *present = n != nullptr;
  if (!n) return {};
  const toml::array* a = n->as_array();
  const std::string count =
      n_min == n_max ? std::to_string(n_min) : fmt::format("{} to {}", n_min, n_max);
  if (!a)
    Fail(*n, Path(key),
         fmt::format("expected an array of {} numbers in {}, got {}", count, unit,
                     DescribeNode(*n)));
  if (a->size() < n_min || a->size() > n_max)
    Fail(*n, Path(key), fmt::format("expected {} numbers in {}, got {}", count, unit, a->size()));
  return Elements(*a, Path(key), unit);
}

long TableReader::Integer(const std::string& key, long def, long min, long max,
                          const std::string& what) {
  const toml::node* n = Node(key);
  if (!n) return def;
  if (!n->is_integer())
    Fail(*n, Path(key), fmt::format("expected {} (an integer), got {}", what, DescribeNode(*n)));
  const std::int64_t v = n->as_integer()->get();
  if (v < min || v > max)
    Fail(*n, Path(key), fmt::format("expected {} in [{}, {}], got {}", what, min, max, v));
  return static_cast<long>(v);
}

long TableReader::IntegerAtLeast(const std::string& key, long def, long min) {
  const toml::node* n = Node(key);
  if (!n) return def;
  if (!n->is_integer() || n->as_integer()->get() < min)
    Fail(*n, Path(key), fmt::format("expected an integer >= {}, got {}", min, DescribeNode(*n)));
  return static_cast<long>(n->as_integer()->get());
}

std::int64_t TableReader::Integer64(const std::string& key, std::int64_t def,
                                    const std::string& what) {
  const toml::node* n = Node(key);
  if (!n) return def;
  if (!n->is_integer())
    Fail(*n, Path(key), fmt::format("expected {} (an integer), got {}", what, DescribeNode(*n)));
  return n->as_integer()->get();
}

bool TableReader::Bool(const std::string& key, bool def) {
  const toml::node* n = Node(key);
  if (!n) return def;
  if (!n->is_boolean()) Fail(*n, Path(key), "expected true or false, got " + DescribeNode(*n));
  return n->as_boolean()->get();
}

std::string TableReader::String(const std::string& key, const std::string& def) {
  const toml::node* n = Node(key);
  if (!n) return def;
  if (!n->is_string()) Fail(*n, Path(key), "expected a string, got " + DescribeNode(*n));
  return n->as_string()->get();
}

std::string TableReader::RequiredString(const std::string& key, const std::string& what) {
  if (!Has(key)) Missing(key, what);
  return String(key, "");
}

std::string ChoiceList(const std::vector<std::string>& options) {
  std::string list;
  for (const auto& o : options) list += (list.empty() ? "\"" : " | \"") + o + "\"";
  return list;
}

std::string TableReader::Choice(const std::string& key, const std::string& def,
                                const std::vector<std::string>& options, bool required) {
  const std::string list = ChoiceList(options);
  if (required && !Has(key)) Missing(key, list);
  const std::string v = String(key, def);
  for (const auto& o : options)
    if (o == v) return v;
  FailKey(key, fmt::format("expected {}, got \"{}\"", list, v));
}

std::vector<std::string> TableReader::Strings(const std::string& key,
                                              std::vector<toml::source_region>* where) {
  const toml::node* n = Node(key);
  if (!n) return {};
  const toml::array* a = n->as_array();
  if (!a) Fail(*n, Path(key), "expected an array of strings, got " + DescribeNode(*n));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = (*a)[i];
    if (!e.is_string())
      Fail(e, fmt::format("{}[{}]", Path(key), i), "expected a string, got " + DescribeNode(e));
    out.push_back(e.as_string()->get());
    Record(fmt::format("{}[{}]", Path(key), i), e);
    if (where) where->push_back(e.source());
  }
  return out;
}

std::string MapEntryPath(const std::string& path, const std::string& name) {
  const bool bare = !name.empty() && std::all_of(name.begin(), name.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
  return path + "." + (bare ? name : "\"" + name + "\"");
}

std::map<std::string, double> TableReader::NumberMap(const std::string& key,
                                                     const std::string& what) {
  std::map<std::string, double> out;
  const toml::table* t = Table(key);
  if (!t) return out;
  for (auto&& [k, v] : *t) {
    const std::string name(k.str());
    const std::string path = MapEntryPath(Path(key), name);
    Record(path, v);
    if (!v.is_number() || !std::isfinite(NumberValue(v)))
      Fail(v, path, fmt::format("expected {}, got {}", what, DescribeNode(v)));
    out[name] = NumberValue(v);
  }
  return out;
}

std::map<std::string, std::string> TableReader::StringMap(const std::string& key,
                                                          const std::string& what) {
  std::map<std::string, std::string> out;
  const toml::table* t = Table(key);
  if (!t) return out;
  for (auto&& [k, v] : *t) {
    const std::string name(k.str());
    const std::string path = MapEntryPath(Path(key), name);
    Record(path, v);
    if (!v.is_string()) Fail(v, path, fmt::format("expected {}, got {}", what, DescribeNode(v)));
    out[name] = v.as_string()->get();
  }
  return out;
}

const toml::table* TableReader::Table(const std::string& key) {
  const toml::node* n = Node(key);
  if (!n) return nullptr;
  if (!n->is_table()) Fail(*n, Path(key), "expected a table, got " + DescribeNode(*n));
  return n->as_table();
}

const toml::array* TableReader::Array(const std::string& key, const std::string& what) {
  const toml::node* n = Node(key);
  if (!n) return nullptr;
  if (!n->is_array())
    Fail(*n, Path(key), fmt::format("expected {}, got {}", what, DescribeNode(*n)));
  return n->as_array();
}

void TableReader::Finish(const std::set<std::string>& not_applicable, const std::string& why,
                         const std::string& unknown) const {
  std::map<std::string, std::string> reasons;
  for (const auto& k : not_applicable) reasons.emplace(k, why);
  FinishWith(reasons, unknown);
}

void TableReader::FinishWith(const std::map<std::string, std::string>& not_applicable,
                             const std::string& unknown) const {
  for (auto&& [k, v] : t_) {
    const std::string key(k.str());
    if (auto it = not_applicable.find(key); it != not_applicable.end())
      Fail(v, Path(key), "does not apply " + it->second);
    if (used_.count(key)) continue;
    // the closest name this table knows
    std::vector<std::string> names(known_.begin(), known_.end());
    names.insert(names.end(), used_.begin(), used_.end());
    for (const auto& [name, _] : not_applicable) names.push_back(name);
    const std::string near = Closest(key, names);
    Fail(v, Path(key), unknown + (near.empty() ? "" : "; did you mean " + near + "?"));
  }
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  // optimal string alignment: insertions, deletions, substitutions and swaps of neighbours
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::string Closest(const std::string& name, const std::vector<std::string>& candidates) {
  if (name.size() > 64) return "";  // a long garbage key gets no guess
  std::string best;
  std::size_t best_d = std::max<std::size_t>(1, std::min<std::size_t>(3, name.size() / 3)) + 1;
  for (const auto& c : candidates) {
    if (c == name) continue;
    const std::size_t d = EditDistance(name, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

double TableReader::AsNumber(const toml::node& n, const std::string& path,
                             const std::string& unit) const {
  if (!n.is_number())
    Fail(n, path, fmt::format("expected a number in {}, got {}", unit, DescribeNode(n)));
  const double v = NumberValue(n);
  if (!std::isfinite(v))
    Fail(n, path, fmt::format("expected a finite number in {}, got {}", unit, DescribeNode(n)));
  return v;
}

std::vector<double> TableReader::Elements(const toml::array& a, const std::string& path,
                                          const std::string& unit) {
  std::vector<double> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = fmt::format("{}[{}]", path, i);
    if (positions_) (*positions_)[p] = a[i].source().begin;
    out.push_back(AsNumber(a[i], p, unit));
  }
  return out;
}

}  // namespace tcpfinger::detail
