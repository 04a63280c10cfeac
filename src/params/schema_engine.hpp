#pragma once
// Private to the library: the generic engines over a schema Group (schema_impl.hpp): reading a
// TOML table, checking ranges, writing the run record's table, describing it for the docs,
// and binding it to the whole Config. Included by the schema files (schema_declare.hpp) only.

#include <fmt/format.h>

#include <cmath>
#include <map>

#include "schema_impl.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::schema {

namespace engine {

template <class Owner>
std::string UnitOf(const Key<Owner>& k, const Owner& o) {
  return k.unit_of ? k.unit_of(o) : k.unit;
}

template <class Owner>
std::optional<NotApplicable> Refused(const Key<Owner>& k, const Owner& o, const Context& ctx) {
  return k.refused ? k.refused(o, ctx) : std::nullopt;
}

inline std::string RequiredWhat(KeyType type, const std::string& unit, std::string what) {
  if (what.empty()) return type == KeyType::kNumber ? "a number in " + unit : "a value";
  if (const auto at = what.find("{unit}"); at != std::string::npos) what.replace(at, 6, unit);
  return what;
}

// an array key with no elements, a table of names without names, a string or an optional choice
// not given (the record leaves it out when the key says so)
inline bool IsEmpty(KeyType type, const Value& v) {
  if (type == KeyType::kNumbers) return std::get<std::vector<double>>(v).empty();
  if (type == KeyType::kPoints || type == KeyType::kRanges)
    return std::get<std::vector<Eigen::Vector2d>>(v).empty();
  if (type == KeyType::kStrings) return std::get<std::vector<std::string>>(v).empty();
  if (type == KeyType::kNumberMap) return std::get<std::map<std::string, double>>(v).empty();
  if (type == KeyType::kStringMap) return std::get<std::map<std::string, std::string>>(v).empty();
  if (type == KeyType::kChoice || type == KeyType::kString || type == KeyType::kFile)
    return std::get<std::string>(v).empty();
  return false;
}

// an array of tables or a sub-table: its keys hold its values
inline bool IsNested(KeyType type) { return type == KeyType::kTables || type == KeyType::kTable; }

// joint ranges: [[lo1, hi1], [lo2, hi2], [lo3, hi3]] (lo < hi is the key's own check)
inline std::vector<Eigen::Vector2d> ReadRanges(detail::TableReader& r, const std::string& name,
                                               const std::string& unit) {
  std::vector<Eigen::Vector2d> ranges;
  const toml::node* n = r.Node(name);
  if (!n) return ranges;
  const toml::array* a = n->as_array();
  const std::string key = r.Path(name);
  if (!a || a->size() != 3)
    r.Fail(
        n->source(), key,
        fmt::format("expected 3 [lo, hi] pairs in {}, one per joint (MCP, PIP, DIP), got {}", unit,
                    a ? fmt::format("{} element{}", a->size(), a->size() == 1 ? "" : "s")
                      : detail::DescribeNode(*n)));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::array* pr = (*a)[i].as_array();
    if (!pr || pr->size() != 2 || !(*pr)[0].is_number() || !(*pr)[1].is_number())
      r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i),
             fmt::format("expected a pair [lo, hi] in {}", unit));
    const double lo = detail::NumberValue((*pr)[0]), hi = detail::NumberValue((*pr)[1]);
    if (!std::isfinite(lo) || !std::isfinite(hi))
      r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i), "expected finite numbers");
    ranges.emplace_back(lo, hi);
  }
  return ranges;
}

// table points: [[t (s), value (unit)], ...], t strictly increasing
// `x_what` names the pair's first element ("t (s)": a time)
inline std::vector<Eigen::Vector2d> ReadPoints(detail::TableReader& r, const std::string& name,
                                               const std::string& unit,
                                               const std::string& x_what = "t (s)") {
  std::vector<Eigen::Vector2d> points;
  const toml::node* n = r.Node(name);
  if (!n) return points;
  const toml::array* a = n->as_array();
  const std::string key = r.Path(name);
  if (!a || a->empty())
    r.Fail(n->source(), key,
           x_what == "t (s)"
               ? std::string("expected a non-empty array of [t, value] pairs")
               : fmt::format("expected a non-empty array of [{}, value] pairs", x_what));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::array* pt = (*a)[i].as_array();
    if (!pt || pt->size() != 2 || !(*pt)[0].is_number() || !(*pt)[1].is_number())
      r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i),
             fmt::format("expected a pair [{}, value ({})]", x_what, unit));
    const double t = detail::NumberValue((*pt)[0]), u = detail::NumberValue((*pt)[1]);
    if (!std::isfinite(t) || !std::isfinite(u))
      r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i), "expected finite numbers");
    if (!points.empty() && !(t > points.back()[0])) {
      const bool time = x_what == "t (s)";
      r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i),
             time ? fmt::format("time must increase: {} s follows {} s", FormatNumber(t),
                                FormatNumber(points.back()[0]))
                  : fmt::format("{} must increase strictly: {} follows {}", x_what, FormatNumber(t),
                                FormatNumber(points.back()[0])));
    }
    points.emplace_back(t, u);
  }
  return points;
}

template <class Owner>
void ReadKey(const Key<Owner>& k, Owner& o, detail::TableReader& r,
             const std::filesystem::path& base, const Context& ctx = {}) {
  const std::string unit = UnitOf(k, o);
  if (!k.missing_message.empty() && (k.required || k.min_elements > 0) && !r.Has(k.name))
    r.Fail(r.table().source(), r.Path(k.name), k.missing_message);
  if (k.required && !r.Has(k.name) && k.type != KeyType::kChoice)
    r.Missing(k.name, RequiredWhat(k.type, unit, k.required_what));
  if (IsNested(k.type)) {
    if (!r.Has(k.name)) return;
    const toml::array* a = r.table().get(k.name)->as_array();
    if (a && a->size() < k.min_elements)
      r.FailKey(k.name, k.missing_message.empty() ? "expected " + k.empty_what : k.missing_message);
    k.nested->read(o, r, ctx, base);
    return;
  }
  const Value def = k.default_of ? k.default_of(o) : k.get(o);
  switch (k.type) {
    case KeyType::kNumber:
      if (k.points_form && r.Has(k.name) && !r.table().get(k.name)->is_number()) {
        if (!r.table().get(k.name)->is_array())
          r.FailKey(
              k.name,
              fmt::format("expected a number in {} or a table [[{}, value ({})], ...], got {}",
                          unit, k.points_form_x, k.points_form_unit,
                          detail::DescribeNode(*r.table().get(k.name))));
        k.points_form(o) = ReadPoints(r, k.name, k.points_form_unit, k.points_form_x);
        if (k.points_form(o).size() < 2)
          r.FailKey(k.name, fmt::format("expected a number or a table of at least 2 [{}, value] "
                                        "pairs",
                                        k.points_form_x));
        break;
      }
      k.set(o, r.Number(k.name, std::get<double>(def), unit));
      break;
    case KeyType::kVector2: {
      bool present = false;
      const auto v = r.Numbers(k.name, 2, 2, unit, &present);
      k.set(o, present ? Value(Eigen::Vector2d(v[0], v[1])) : def);
      break;
    }
    case KeyType::kVector3: {
      bool present = false;
      const auto v = r.Numbers(k.name, 3, 3, unit, &present);
      k.set(o, present ? Value(Eigen::Vector3d(v[0], v[1], v[2])) : def);
      break;
    }
    case KeyType::kBool:
      k.set(o, r.Bool(k.name, std::get<bool>(def)));
      break;
    case KeyType::kChoice: {
      const std::string& d = std::get<std::string>(def);
      if (k.optional_choice && !r.Has(k.name)) {
        k.set(o, def);
        break;
      }
      const bool known = std::find(k.choices.begin(), k.choices.end(), d) != k.choices.end();
      k.set(o, r.Choice(k.name, known ? d : k.choices.front(), k.choices, k.required));
      break;
    }
    case KeyType::kString:
      k.set(o, r.String(k.name, std::get<std::string>(def)));
      break;
    case KeyType::kFile: {
      const std::string written = r.String(k.name, std::get<std::string>(def));
      k.set(o, written);
      if (written.empty()) {  // none
        k.resolved(o).clear();
        break;
      }
      std::filesystem::path f(written);
      if (f.is_relative()) f = base / f;
      k.resolved(o) = std::filesystem::absolute(f).lexically_normal().string();
      break;
    }
    case KeyType::kNumbers:
      if (k.max_size == 0) {  // any number of elements, at least min_elements
        std::vector<double> v = r.Numbers(k.name, unit);
        if (r.Has(k.name) && v.size() < k.min_elements)
          r.FailKey(k.name, "expected " + k.empty_what);
        k.set(o, std::move(v));
        break;
      }
      k.set(o, r.Numbers(k.name, k.min_size, k.max_size, unit));
      break;
    case KeyType::kPoints:
      if (r.Has(k.name)) k.set(o, ReadPoints(r, k.name, unit));
      break;
    case KeyType::kRanges:
      if (r.Has(k.name)) k.set(o, ReadRanges(r, k.name, unit));
      break;
    case KeyType::kInteger:
      k.set(o, r.Integer64(k.name, std::get<std::int64_t>(def), k.integer_what));
      break;
    case KeyType::kStrings: {
      if (!r.Has(k.name)) break;
      std::vector<std::string> v = r.Strings(k.name);
      if (v.size() < k.min_elements)
        r.FailKey(k.name,
                  k.missing_message.empty() ? "expected " + k.empty_what : k.missing_message);
      k.set(o, std::move(v));
      break;
    }
    case KeyType::kNumberMap:
      if (r.Has(k.name)) k.set(o, r.NumberMap(k.name, k.entry_what));
      break;
    case KeyType::kStringMap:
      if (r.Has(k.name)) k.set(o, r.StringMap(k.name, k.entry_what));
      break;
    case KeyType::kTables:
    case KeyType::kTable:
      break;
  }
}

// the values of a numeric key, element by element (one for a number)
inline std::vector<double> Elements(KeyType type, const Value& v) {
  switch (type) {
    case KeyType::kNumber:
      return {std::get<double>(v)};
    case KeyType::kVector2: {
      const auto& x = std::get<Eigen::Vector2d>(v);
      return {x[0], x[1]};
    }
    case KeyType::kVector3: {
      const auto& x = std::get<Eigen::Vector3d>(v);
      return {x[0], x[1], x[2]};
    }
    case KeyType::kNumbers:
      return std::get<std::vector<double>>(v);
    case KeyType::kRanges: {
      std::vector<double> out;
      for (const auto& p : std::get<std::vector<Eigen::Vector2d>>(v))
        out.insert(out.end(), {p[0], p[1]});
      return out;
    }
    case KeyType::kInteger:
      return {static_cast<double>(std::get<std::int64_t>(v))};
    default:
      return {};
  }
}

}  // namespace engine

template <class Owner>
void ReadGroup(const Group<Owner>& group, Owner& owner, const Context& ctx, detail::TableReader& r,
               const std::filesystem::path& base) {
  std::map<std::string, std::string> not_applicable;
  for (const Key<Owner>& k : group.keys) {
    if (auto na = engine::Refused(k, owner, ctx)) {
      if (r.Has(k.name)) not_applicable.emplace(k.name, na->refuse);
      continue;
    }
    engine::ReadKey(k, owner, r, base, ctx);
  }
  if (group.after_read) group.after_read(owner, r, base);
  std::set<std::string> names;
  for (const Key<Owner>& k : group.keys) names.insert(k.name);
  r.SetKnownKeys(std::move(names));
  r.FinishWith(not_applicable);
}

template <class Owner>
std::optional<Violation> ValidateGroup(const Group<Owner>& group, const Owner& owner,
                                       const Context& ctx, const std::string& prefix) {
  // ranges first, in key order, then the checks that look at other keys, then the tables of
  // the arrays of tables
  for (const Key<Owner>& k : group.keys) {
    if (!k.range || engine::Refused(k, owner, ctx)) continue;
    if (k.type == KeyType::kInteger) {
      const std::int64_t v = std::get<std::int64_t>(k.get(owner));
      if (!k.range->Contains(static_cast<double>(v)))
        return Violation{prefix + k.name, fmt::format("expected {}, got {}", k.range->what, v)};
      continue;
    }
    if (k.type == KeyType::kNumberMap) {
      const Value all = k.get(owner);
      for (const auto& [name, v] : std::get<std::map<std::string, double>>(all))
        if (!k.range->Contains(v))
          return Violation{detail::MapEntryPath(prefix + k.name, name),
                           fmt::format("expected {}, got {}", k.range->what, FormatNumber(v))};
      continue;
    }
    const std::vector<double> v = engine::Elements(k.type, k.get(owner));
    const bool scalar = k.type == KeyType::kNumber;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!k.range->Contains(v[i]))
        return Violation{scalar ? prefix + k.name : fmt::format("{}{}[{}]", prefix, k.name, i),
                         fmt::format("expected {}, got {}", k.range->what, FormatNumber(v[i]))};
  }
  for (const Key<Owner>& k : group.keys) {
    if (!k.check || engine::Refused(k, owner, ctx)) continue;
    if (auto v = k.check(owner, ctx, prefix + k.name)) return v;
  }
  for (const Key<Owner>& k : group.keys) {
    if (!engine::IsNested(k.type) || engine::Refused(k, owner, ctx)) continue;
    if (auto v = k.nested->validate(owner, ctx, prefix + k.name)) return v;
  }
  if (group.check) return group.check(owner, ctx);
  return std::nullopt;
}

// "[50, 30, 22]" or "50", with `digits` significant digits (0: shortest round trip)
inline std::string ListText(const std::vector<double>& v, bool scalar, int digits = 0) {
  auto num = [&](double x) {
    return digits > 0 ? fmt::format("{:.{}g}", x, digits) : FormatNumber(x);
  };
  if (scalar && v.size() == 1) return num(v[0]);
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

template <class Owner>
std::vector<std::string> ImplausibleGroup(const Group<Owner>& group, const Owner& owner,
                                          const Context& ctx, const std::string& prefix) {
  std::vector<std::string> out;
  for (const Key<Owner>& k : group.keys) {
    if (!k.plausible || engine::IsNested(k.type) || engine::Refused(k, owner, ctx)) continue;
    // given as its table form: there is no number to judge
    if (k.points_form && !k.points_form(const_cast<Owner&>(owner)).empty()) continue;
    const std::optional<Plausibility> p = k.plausible(owner);
    if (!p) continue;
    const Value v = k.get(owner);
    std::vector<double> x;
    if (k.type == KeyType::kPoints) {
      for (const auto& pt : std::get<std::vector<Eigen::Vector2d>>(v)) x.push_back(pt[1]);
    } else {
      x = engine::Elements(k.type, v);
    }
    const auto bad = [&](double e) { return !(e >= p->lo && e <= p->hi); };
    if (std::none_of(x.begin(), x.end(), bad)) continue;
    const bool scalar = k.type == KeyType::kNumber;
    const std::string unit = engine::UnitOf(k, owner);
    std::string line = fmt::format("{}{}: {} {} ", prefix, k.name, ListText(x, scalar), unit);
    if (p->what) {
      line += p->what(x);
    } else {
      line += fmt::format("is outside the plausible range [{}, {}] {}", FormatNumber(p->lo),
                          FormatNumber(p->hi), unit);
    }
    // the likely unit mistake, when it makes every value plausible
    if (p->mistake.factor != 0.0) {
      std::vector<double> si;
      for (double e : x) si.push_back(e * p->mistake.factor + p->mistake.offset);
      if (std::none_of(si.begin(), si.end(), bad))
        line += fmt::format("; {}? use {}", p->mistake.unit, ListText(si, scalar, 4));
    }
    out.push_back(line);
  }
  return out;
}

template <class Owner>
std::string WriteGroup(const Group<Owner>& group, const Owner& owner, const Context& ctx,
                       bool file_paths, const std::string& header = "") {
  std::string out = header.empty() ? fmt::format("[{}]\n", group.table) : header + "\n";
  for (const Key<Owner>& k : group.keys) {
    if (engine::Refused(k, owner, ctx) || (!file_paths && k.type == KeyType::kFile)) continue;
    if (engine::IsNested(k.type)) continue;  // its tables after the table's own keys
    if (k.type == KeyType::kFile && k.omit_empty && engine::IsEmpty(k.type, k.get(owner))) continue;
    Value v = k.get(owner);
    if (k.type == KeyType::kFile) v = k.resolved(const_cast<Owner&>(owner));
    if (k.points_form && !k.points_form(const_cast<Owner&>(owner)).empty()) {
      out += k.name + " = " +
             FormatValue(KeyType::kPoints, k.points_form(const_cast<Owner&>(owner))) + "\n";
      continue;
    }
    if (k.omit_nonfinite && !std::isfinite(std::get<double>(v))) continue;
    if (k.omit_empty && engine::IsEmpty(k.type, v)) continue;
    if (k.omit_default && FormatValue(k.type, v) == FormatValue(k.type, k.get(Owner{}))) continue;
    if (k.optional_choice && engine::IsEmpty(k.type, v)) continue;
    out += k.name + " = " + FormatValue(k.type, v) + "\n";
  }
  for (const Key<Owner>& k : group.keys) {
    if (!engine::IsNested(k.type) || engine::Refused(k, owner, ctx)) continue;
    if (k.nested->empty(owner)) continue;
    out += k.nested->write(owner, ctx, file_paths, group.table + "." + k.name);
  }
  return out;
}

template <class Owner>
TableDescription DescribeGroup(const Group<Owner>& group) {
  TableDescription t{group.table, group.summary, {}};
  const Owner defaults{};
  for (const Key<Owner>& k : group.keys) {
    KeyDescription d;
    d.table = group.table;
    d.name = k.name;
    d.path = group.table + "." + k.name;
    d.type = k.type;
    d.unit = k.unit_of ? k.unit : (k.unit.empty() ? "-" : k.unit);
    if (k.required) {
      d.default_text = "required";
    } else if (!k.default_doc.empty()) {
      d.default_text = k.default_doc;
    } else if (engine::IsNested(k.type)) {
      d.default_text = "-";
    } else {
      const Value v = k.get(defaults);
      const bool none = (k.type == KeyType::kNumber && !std::isfinite(std::get<double>(v))) ||
                        ((k.omit_empty || k.optional_choice) && engine::IsEmpty(k.type, v));
      d.default_text = none ? "-" : "`" + FormatValue(k.type, v) + "`";
    }
    d.source = k.source;
    if (k.range) d.range = k.range->Words();
    if (k.plausible) {
      if (const auto p = k.plausible(defaults))
        d.plausible = fmt::format("[{}, {}]", FormatNumber(p->lo), FormatNumber(p->hi));
      if (k.unit_of) d.plausible = "by quantity";
    }
    d.applies = k.applies_doc;
    d.meaning = k.meaning;
    if (!k.choices.empty()) {
      std::string list;
      for (std::size_t i = 0; i < k.choices.size(); ++i) {
        list += (i ? "; " : "") + fmt::format("`\"{}\"`", k.choices[i]);
        if (i < k.choice_docs.size() && !k.choice_docs[i].empty()) list += ": " + k.choice_docs[i];
      }
      d.meaning += (d.meaning.empty() ? "" : ": ") + list;
    }
    d.settable = !group.analysis && (k.type == KeyType::kNumber || k.type == KeyType::kVector2 ||
                                     k.type == KeyType::kVector3);
    t.keys.push_back(std::move(d));
  }
  return t;
}

/// The docs' tables of `group`'s arrays of tables (and theirs), each named by its path.
template <class Owner>
std::vector<TableDescription> DescribeNested(const Group<Owner>& group) {
  std::vector<TableDescription> out;
  for (const Key<Owner>& k : group.keys)
    if (k.type == KeyType::kTables)
      for (auto& t : k.nested->describe(group.table + "." + k.name)) out.push_back(std::move(t));
  return out;
}

/// The group as a table of the whole Config.
template <class Owner>
BoundGroup Bind(const Group<Owner>& group) {
  BoundGroup b;
  b.table = group.table;
  b.analysis = group.analysis;
  b.page = group.page;
  b.required = group.required;
  b.required_what = group.required_what;
  auto owner = group.owner;
  auto context = group.context;
  auto present = group.present ? group.present : [](const Config&) { return true; };
  b.read = [group, owner, context](Config& c, detail::TableReader& r,
                                   const std::filesystem::path& base) {
    ReadGroup(group, owner(c), context(c), r, base);
  };
  b.on_absent = group.on_absent;
  b.write = [group, owner, context, present](const Config& c, bool file_paths) -> std::string {
    if (!present(c)) return "";
    return WriteGroup(group, owner(const_cast<Config&>(c)), context(c), file_paths);
  };
  b.validate = [group, owner, context, present](const Config& c) -> std::optional<Violation> {
    if (!present(c)) return std::nullopt;
    return ValidateGroup(group, owner(const_cast<Config&>(c)), context(c), group.table + ".");
  };
  b.describe = [group]() { return DescribeGroup(group); };
  b.describe_nested = [group]() { return DescribeNested(group); };
  b.implausible = [group, owner, context, present](const Config& c) -> std::vector<std::string> {
    if (!present(c)) return {};
    return ImplausibleGroup(group, owner(const_cast<Config&>(c)), context(c), group.table + ".");
  };
  for (const Key<Owner>& k : group.keys) {
    if (engine::IsNested(k.type)) {
      // its elements' keys by path ("sweep.parameters[i].min"), where the table is present
      if (!k.nested->bind) continue;
      for (BoundKey& bk : k.nested->bind(owner, context, group.table + "." + k.name)) {
        bk.present = present;
        bk.absent_why = group.absent_why;
        bk.analysis = group.analysis;
        b.keys.push_back(std::move(bk));
      }
      continue;
    }
    BoundKey bk;
    bk.table = group.table;
    bk.name = k.name;
    bk.path = group.table + "." + k.name;
    bk.type = k.type;
    bk.choices = k.choices;
    bk.analysis = group.analysis;
    bk.get = [k, owner](const Config& c) { return k.get(owner(const_cast<Config&>(c))); };
    // a number set by path replaces the key's table form (thermal_strain = a number again)
    bk.set = [k, owner](Config& c, const Value& v) {
      k.set(owner(c), v);
      if (k.points_form && std::isfinite(std::get<double>(v))) k.points_form(owner(c)).clear();
    };
    bk.refused = [k, owner, context](const Config& c) {
      return engine::Refused(k, owner(const_cast<Config&>(c)), context(c));
    };
    bk.unused = [k, owner, context](const Config& c) -> std::optional<std::string> {
      return k.unused ? k.unused(owner(const_cast<Config&>(c)), context(c)) : std::nullopt;
    };
    bk.present = present;
    bk.absent_why = group.absent_why;
    b.keys.push_back(std::move(bk));
  }
  return b;
}

/// An array of tables as a table of the whole Config: element i is read from `[[table]]` number
/// i with the keys' prefix `table[i]`, checked and written likewise. Its keys are not settable by
/// path (--set, sweep, fit name the tables' keys only).
template <class Element>
BoundGroup BindArray(const ArrayGroup<Element>& ag) {
  BoundGroup b;
  const Group<Element>& group = ag.element;
  const std::string table = group.table;
  auto elements = ag.elements;
  const std::size_t max = ag.max_elements;
  auto context = [](const Config& c) { return Context{&c, nullptr}; };
  auto prefix = [table](std::size_t i) { return fmt::format("{}[{}]", table, i); };
  b.table = table;
  b.array = true;
  b.read_array = [group, elements, max, context, prefix](Config& c, detail::TableReader& top,
                                                         const std::filesystem::path& base) {
    const toml::node* n = top.Node(group.table);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables())
      top.Fail(*n, group.table,
               fmt::format("expected [[{}]] tables (an array of tables), got {}", group.table,
                           detail::DescribeNode(*n)));
    if (a->size() > max)
      top.Fail(
          *n, group.table,
          fmt::format("expected at most {} [[{}]] tables, got {}", max, group.table, a->size()));
    std::vector<Element>& v = elements(c);
    v.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      Element e{};
      detail::TableReader r = top.Sub(*(*a)[i].as_table(), prefix(i));
      ReadGroup(group, e, context(c), r, base);
      v.push_back(std::move(e));
    }
  };
  b.write = [group, elements, context](const Config& c, bool file_paths) -> std::string {
    std::string out;
    const std::string header = fmt::format("[[{}]]", group.table);
    for (const Element& e : elements(const_cast<Config&>(c))) {
      if (!out.empty()) out += '\n';
      out += WriteGroup(group, e, context(c), file_paths, header);
    }
    return out;
  };
  b.validate = [group, elements, context, prefix](const Config& c) -> std::optional<Violation> {
    const std::vector<Element>& v = elements(const_cast<Config&>(c));
    for (std::size_t i = 0; i < v.size(); ++i)
      if (auto viol = ValidateGroup(group, v[i], context(c), prefix(i) + ".")) return viol;
    return std::nullopt;
  };
  b.implausible = [group, elements, context, prefix](const Config& c) -> std::vector<std::string> {
    std::vector<std::string> out;
    const std::vector<Element>& v = elements(const_cast<Config&>(c));
    for (std::size_t i = 0; i < v.size(); ++i)
      for (auto& line : ImplausibleGroup(group, v[i], context(c), prefix(i) + "."))
        out.push_back(std::move(line));
    return out;
  };
  b.describe = [group, table]() {
    TableDescription t = DescribeGroup(group);
    for (auto& k : t.keys) {
      k.path = table + "[i]." + k.name;
      k.settable = false;
    }
    return t;
  };
  for (const Key<Element>& k : group.keys) {
    BoundKey bk;
    bk.table = table;
    bk.name = k.name;
    bk.path = table + "[i]." + k.name;
    bk.type = k.type;
    bk.choices = k.choices;
    bk.element = true;
    bk.present = [](const Config&) { return true; };
    bk.get_at = [elements, get = k.get](const Config& c, std::size_t i) {
      return get(elements(const_cast<Config&>(c)).at(i));
    };
    bk.set_at = [elements, set = k.set](Config& c, std::size_t i, const Value& v) {
      set(elements(c).at(i), v);
    };
    bk.count = [elements](const Config& c) { return elements(const_cast<Config&>(c)).size(); };
    b.keys.push_back(std::move(bk));
  }
  return b;
}

}  // namespace tcpfinger::schema
