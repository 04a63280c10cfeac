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
  o.omit_nonfinite = k.omit_nonfinite;
  o.omit_empty = k.omit_empty;
  o.omit_default = k.omit_default;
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

/// The lowest value a profile takes (force and power inputs must stay >= 0).
double ProfileMin(const Profile& p);  // schema_input.cpp

}  // namespace tcpfinger::schema
