#pragma once
// Private to params: what the schema's declarations (schema_<table>.cpp, one file per table of
// the config, next to its struct) share: the builders that declare a key on a struct member,
// the likely unit mistakes, and the groups each file defines. config_schema.cpp mounts the
// groups into the whole config's schema (ConfigSchema).

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "schema_engine.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::schema {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline std::string Num(double x) { return FormatNumber(x); }

// --- declaring keys on a struct's members ---------------------------------------------------

template <class O, class T>
Key<O> Member(const char* name, KeyType type, T O::*m) {
  Key<O> k;
  k.name = name;
  k.type = type;
  k.get = [m](const O& o) { return Value(o.*m); };
  k.set = [m](O& o, const Value& v) { o.*m = std::get<T>(v); };
  return k;
}

// a member of a member (InputSpec::profile.value)
template <class O, class S, class T>
Key<O> Member(const char* name, KeyType type, S O::*outer, T S::*m) {
  Key<O> k;
  k.name = name;
  k.type = type;
  k.get = [outer, m](const O& o) { return Value(o.*outer.*m); };
  k.set = [outer, m](O& o, const Value& v) { o.*outer.*m = std::get<T>(v); };
  return k;
}

template <class O, class E, std::size_t N>
Key<O> Choice(const char* name, E O::*m, const NamedValue<E> (&names)[N]) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kChoice;
  k.get = [m, &names](const O& o) { return Value(std::string(NameIn(names, o.*m))); };
  k.set = [m, &names](O& o, const Value& v) { o.*m = *ValueIn(names, std::get<std::string>(v)); };
  k.choices = NamesOf(names);
  return k;
}

template <class O, class S, class E, std::size_t N>
Key<O> Choice(const char* name, S O::*outer, E S::*m, const NamedValue<E> (&names)[N]) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kChoice;
  k.get = [outer, m, &names](const O& o) { return Value(std::string(NameIn(names, o.*outer.*m))); };
  k.set = [outer, m, &names](O& o, const Value& v) {
    o.*outer.*m = *ValueIn(names, std::get<std::string>(v));
  };
  k.choices = NamesOf(names);
  return k;
}

// an integer member (any integer type), held as std::int64_t; `what` names it in messages
template <class O, class T>
Key<O> Integer(const char* name, T O::*m, const char* what) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kInteger;
  k.get = [m](const O& o) { return Value(static_cast<std::int64_t>(o.*m)); };
  k.set = [m](O& o, const Value& v) { o.*m = static_cast<T>(std::get<std::int64_t>(v)); };
  k.integer_what = what;
  return k;
}

template <class O, class S, class T>
Key<O> Integer(const char* name, S O::*outer, T S::*m, const char* what) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kInteger;
  k.get = [outer, m](const O& o) { return Value(static_cast<std::int64_t>(o.*outer.*m)); };
  k.set = [outer, m](O& o, const Value& v) {
    o.*outer.*m = static_cast<T>(std::get<std::int64_t>(v));
  };
  k.integer_what = what;
  return k;
}

// a choice that may be absent: a string member holding one of `choices` or "" (not given; the
// record leaves it out)
template <class O>
Key<O> OptionalChoice(const char* name, std::string O::*m, std::vector<std::string> choices) {
  Key<O> k = Member(name, KeyType::kChoice, m);
  k.choices = std::move(choices);
  k.optional_choice = true;
  return k;
}

// --- arrays of tables and sub-tables ----------------------------------------------------------

// the path of element i of an array of tables at `path` ("sweep.parameters[1]")
inline std::string ElementPath(const std::string& path, std::size_t i) {
  return fmt::format("{}[{}]", path, i);
}

// An array of tables (`[[sweep.parameters]]`, or an array of inline tables) of E, each read,
// checked and written with `element()`'s keys (whose table name must be the array's TOML name,
// "sweep.parameters"), its elements named "sweep.parameters[1]" in messages. `what` is the
// expectation of the whole value in messages ("[[sweep.parameters]] tables (path = ...)"),
// `element_what` that of one element. `context` gives an element's context from its owner's
// (default: the owner's); `page` the docs page of its table.
template <class O, class E>
Key<O> Tables(const char* name, std::vector<E> O::*m, const Group<E>& (*element)(),
              std::string what, std::string element_what,
              Context (*element_context)(const Context&) = nullptr) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kTables;
  k.unit = "-";
  auto ctx_of = [element_context](const Context& c) {
    return element_context ? element_context(c) : c;
  };
  auto n = std::make_shared<Nested<O>>();
  const std::string key = name;
  n->read = [m, element, what, element_what, ctx_of, key](O& o, detail::TableReader& r,
                                                          const Context& ctx,
                                                          const std::filesystem::path& base) {
    const toml::node* node = r.Node(key);
    const std::string path = r.Path(key);
    const toml::array* a = node->as_array();
    if (!a)
      r.Fail(*node, path, fmt::format("expected {}, got {}", what, detail::DescribeNode(*node)));
    std::vector<E>& v = o.*m;
    v.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = (*a)[i];
      const std::string at = ElementPath(path, i);
      if (!e.is_table())
        r.Fail(e, at, fmt::format("expected {}, got {}", element_what, detail::DescribeNode(e)));
      r.Record(at, e);
      detail::TableReader er = r.Sub(*e.as_table(), at);
      E x{};
      ReadGroup(element(), x, ctx_of(ctx), er, base);
      v.push_back(std::move(x));
    }
  };
  n->validate = [m, element, ctx_of](const O& o, const Context& ctx,
                                     const std::string& path) -> std::optional<Violation> {
    const std::vector<E>& v = o.*m;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (auto viol = ValidateGroup(element(), v[i], ctx_of(ctx), ElementPath(path, i) + "."))
        return viol;
    return std::nullopt;
  };
  n->write = [m, element, ctx_of](const O& o, const Context& ctx, bool file_paths,
                                  const std::string& table) {
    std::string out;
    for (const E& e : o.*m) {
      out += '\n';
      out += WriteGroup(element(), e, ctx_of(ctx), file_paths, fmt::format("[[{}]]", table));
    }
    return out;
  };
  n->describe = [element](const std::string& table) {
    TableDescription t = DescribeGroup(element());
    t.name = table;
    for (auto& d : t.keys) {
      d.table = table;
      d.path = table + "[i]." + d.name;
    }
    std::vector<TableDescription> out = {t};
    for (auto& sub : DescribeNested(element())) out.push_back(std::move(sub));
    return out;
  };
  n->bind = [m, element, ctx_of](std::function<O&(Config&)> owner,
                                 std::function<Context(const Config&)> context,
                                 const std::string& table) {
    std::vector<BoundKey> out;
    for (const Key<E>& ek : element().keys) {
      if (engine::IsNested(ek.type)) continue;
      BoundKey bk;
      bk.table = table;
      bk.name = ek.name;
      bk.path = table + "[i]." + ek.name;
      bk.type = ek.type;
      bk.choices = ek.choices;
      bk.element = true;
      bk.get_at = [owner, m, get = ek.get](const Config& c, std::size_t i) {
        return get((owner(const_cast<Config&>(c)).*m).at(i));
      };
      bk.set_at = [owner, m, set = ek.set](Config& c, std::size_t i, const Value& v) {
        set((owner(c).*m).at(i), v);
      };
      bk.count = [owner, m](const Config& c) { return (owner(const_cast<Config&>(c)).*m).size(); };
      bk.unused_at = [owner, m, context, ctx_of, ek](const Config& c,
                                                     std::size_t i) -> std::optional<std::string> {
        const E& e = (owner(const_cast<Config&>(c)).*m).at(i);
        const Context ctx = ctx_of(context(c));
        if (ek.refused)
          if (auto na = ek.refused(e, ctx)) return na->no_effect;
        return ek.unused ? ek.unused(e, ctx) : std::nullopt;
      };
      out.push_back(std::move(bk));
    }
    return out;
  };
  n->empty = [m](const O& o) { return (o.*m).empty(); };
  k.nested = std::move(n);
  return k;
}

// A sub-table of T holding `group()`'s keys (a fit experiment's `input`, the [input] keys), read
// into `o.*m` with `o.*given` set; its TOML name is the owner's table and the key
// ("fit.experiment.input"), in messages the owner's path and the key ("fit.experiment[0].input").
// It is described as one key (its keys are the other table's); its values are checked by its
// reader (`validate`: false), not here.
template <class O, class T>
Key<O> SubTable(const char* name, T O::*m, bool O::*given, const Group<T>& (*group)(),
                Context (*context)(const O&)) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kTable;
  k.unit = "-";
  auto n = std::make_shared<Nested<O>>();
  const std::string key = name;
  n->read = [m, given, group, context, key](O& o, detail::TableReader& r, const Context&,
                                            const std::filesystem::path& base) {
    const toml::table* t = r.Table(key);
    detail::TableReader sr = r.Sub(*t, r.Path(key));
    o.*given = true;
    try {
      ReadGroup(group(), o.*m, context(o), sr, base);
    } catch (const InputError& e) {
      // a message without the config's position (its CSV file's) gets the table's
      const std::string what = e.what();
      if (what.rfind(r.file() + ":", 0) == 0) throw;
      throw InputError(fmt::format("{}: {}: {}", r.At(*t), r.Path(key), what));
    }
  };
  n->validate = [](const O&, const Context&, const std::string&) -> std::optional<Violation> {
    return std::nullopt;
  };
  n->write = [m, given, group, context](const O& o, const Context&, bool file_paths,
                                        const std::string& table) {
    if (!(o.*given)) return std::string();
    std::string out(1, '\n');
    out += WriteGroup(group(), o.*m, context(o), file_paths, fmt::format("[{}]", table));
    return out;
  };
  n->describe = [](const std::string&) { return std::vector<TableDescription>{}; };
  n->empty = [given](const O& o) { return !(o.*given); };
  k.nested = std::move(n);
  return k;
}

// --- what a real finger and muscle have (PlausibilityWarnings) -----------------------------

inline const UnitMistake kMm{1e-3, 0.0, "mm"};
inline const UnitMistake kGrams{1e-3, 0.0, "g"};
inline const UnitMistake kDegrees{std::numbers::pi / 180.0, 0.0, "deg"};
inline const UnitMistake kKelvin{1.0, -273.15, "K"};
inline const UnitMistake kMs{1e-3, 0.0, "ms"};

inline double Sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}
inline std::string Finger(const std::vector<double>& v, const char* unit) {
  return fmt::format("is a {} {} finger", FormatNumber(Sum(v)), unit);
}
inline std::string Turns(const std::vector<double>&) {
  return "is more than a full turn (2 pi rad)";
}
inline constexpr double kTurn = 2.0 * std::numbers::pi;

// a key of a member struct (the actuator's TendonParams) as a key of the struct that holds it
template <class Outer, class Inner>
Key<Outer> Lift(const Key<Inner>& k, Inner Outer::*m) {
  Key<Outer> o;
  o.name = k.name;
  o.type = k.type;
  o.unit = k.unit;
  if (k.unit_of) o.unit_of = [f = k.unit_of, m](const Outer& x) { return f(x.*m); };
  o.get = [f = k.get, m](const Outer& x) { return f(x.*m); };
  o.set = [f = k.set, m](Outer& x, const Value& v) { f(x.*m, v); };
  if (k.default_of) o.default_of = [f = k.default_of, m](const Outer& x) { return f(x.*m); };
  o.default_doc = k.default_doc;
  o.required = k.required;
  o.required_what = k.required_what;
  o.choices = k.choices;
  o.choice_docs = k.choice_docs;
  o.min_size = k.min_size;
  o.max_size = k.max_size;
  o.range = k.range;
  if (k.plausible) o.plausible = [f = k.plausible, m](const Outer& x) { return f(x.*m); };
  if (k.check)
    o.check = [f = k.check, m](const Outer& x, const Context& c, const std::string& p) {
      return f(x.*m, c, p);
    };
  if (k.refused)
    o.refused = [f = k.refused, m](const Outer& x, const Context& c) { return f(x.*m, c); };
  if (k.unused)
    o.unused = [f = k.unused, m](const Outer& x, const Context& c) { return f(x.*m, c); };
  if (k.resolved) o.resolved = [f = k.resolved, m](Outer& x) -> std::string& { return f(x.*m); };
  if (k.points_form)
    o.points_form = [f = k.points_form, m](Outer& x) -> std::vector<Eigen::Vector2d>& {
      return f(x.*m);
    };
  o.points_form_x = k.points_form_x;
  o.points_form_unit = k.points_form_unit;
  o.omit_nonfinite = k.omit_nonfinite;
  o.omit_empty = k.omit_empty;
  o.omit_default = k.omit_default;
  o.integer_what = k.integer_what;
  o.entry_what = k.entry_what;
  o.min_elements = k.min_elements;
  o.empty_what = k.empty_what;
  o.missing_message = k.missing_message;
  o.optional_choice = k.optional_choice;
  o.source = k.source;
  o.applies_doc = k.applies_doc;
  o.meaning = k.meaning;
  return o;
}

// --- the groups, one file each -------------------------------------------------------------

Group<FingerParams> FingerGroup();           // schema_finger.cpp
Group<TendonParams> TendonGroup();           // schema_finger.cpp
Group<InitialState> InitialGroup();          // schema_simulation.cpp
Group<SimulationOptions> SimulationGroup();  // schema_simulation.cpp
ArrayGroup<ObjectParams> ObjectGroup();      // schema_contact.cpp
Group<ContactParams> ContactGroup();         // schema_contact.cpp
Group<MuscleParams> MuscleGroup();           // schema_muscle.cpp
Group<ControllerParams> ControllerGroup();   // schema_controller.cpp
const Group<InputSpec>& FeedforwardGroup();  // schema_input.cpp (InputGroup, ReferenceGroup:
                                             // schema_impl.hpp)
BoundGroup BindActuators();                  // schema_actuator.cpp
Group<SweepTable> SweepGroup();              // schema_plan.cpp
Group<SensitivityTable> SensitivityGroup();  // schema_plan.cpp
Group<FitTable> FitGroup();                  // schema_fit.cpp
Group<TuneTable> TuneGroup();                // schema_tune.cpp

/// The lowest value a profile takes (force and power inputs must stay >= 0).
double ProfileMin(const Profile& p);  // schema_input.cpp

}  // namespace tcpfinger::schema
