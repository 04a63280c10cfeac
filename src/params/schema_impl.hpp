#pragma once
// Private to the library: the machinery of the config schema. A key is declared once, as a
// Key<Owner> on the struct that holds it (FingerParams, MuscleParams, ...); a table (Group)
// mounts a list of keys at a TOML table name and an accessor into Config. The files
// schema_<table>.cpp hold the declarations, config_schema.cpp mounts them; config.cpp reads,
// checks, writes and resolves paths from them.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/schema.hpp"
#include "toml_reader.hpp"

namespace tcpfinger::schema {

/// A key's value, whatever its type (a choice is held as its name; an array of tables and a
/// sub-table have none: their keys have their own values).
using Value =
    std::variant<double, Eigen::Vector2d, Eigen::Vector3d, bool, std::string, std::vector<double>,
                 std::vector<Eigen::Vector2d>, std::int64_t, std::vector<std::string>,
                 std::map<std::string, double>, std::map<std::string, std::string>>;

/// What a table's conditions may look at besides the table's own struct.
struct Context {
  const Config* config = nullptr;        ///< the whole config (null for a table read on its own)
  const InputSpec* input = nullptr;      ///< the input that drives this table's muscle
  const MuscleParams* muscle = nullptr;  ///< the muscle this table's input drives
};

/// Why a key does not apply where it is: `refuse` completes reading's "does not apply ..."
/// error, `no_effect` is the --set warning.
struct NotApplicable {
  std::string refuse;
  std::string no_effect;
};

/// The values a number (or each element of an array) may take.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::string what;  ///< "a positive length in m": the message is "expected <what>, got <v>"
  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string Words() const;  ///< "> 0", ">= 0", "in (0, 1]", ...
};
inline Range Positive(std::string what) {
  return {0.0, std::numeric_limits<double>::infinity(), true, false, std::move(what)};
}
inline Range NonNegative(std::string what) {
  return {0.0, std::numeric_limits<double>::infinity(), false, false, std::move(what)};
}
inline Range Interval(double lo, double hi, bool lo_open, bool hi_open, std::string what) {
  return {lo, hi, lo_open, hi_open, std::move(what)};
}

/// A likely unit mistake: a value given in `unit` is x * factor + offset in SI (mm: 1e-3;
/// kelvin for deg C: factor 1, offset -273.15).
struct UnitMistake {
  double factor = 0.0;  ///< 0: no guess
  double offset = 0.0;
  std::string unit;
};

/// The values a real finger or muscle has: outside them a value is valid but likely a mistake.
struct Plausibility {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  UnitMistake mistake;
  /// what the value means when it is implausible ("is a 102 m finger"); default: "is outside
  /// the plausible range [lo, hi]"
  std::function<std::string(const std::vector<double>&)> what;
};

/// A key bound to the whole Config, for the engines that do not care about its table's type.
struct BoundKey {
  std::string table, name, path;
  KeyType type;
  std::vector<std::string> choices;  ///< kChoice: the names it takes (--set checks them)
  std::function<Value(const Config&)> get;
  std::function<void(Config&, const Value&)> set;
  std::function<std::optional<NotApplicable>(const Config&)> refused;
  std::function<std::optional<std::string>(const Config&)> unused;
  std::function<bool(const Config&)> present;
  std::string absent_why;
  /// a key of an array of tables (path "object[i].radius"): get, set, refused and unused are
  /// not set; get_at and set_at reach element i ("object[0].radius" by path), count says how
  /// many elements the config has
  bool element = false;
  std::function<Value(const Config&, std::size_t)> get_at;
  std::function<void(Config&, std::size_t, const Value&)> set_at;
  std::function<std::size_t(const Config&)> count;
  /// an element key's "does not apply" or "cannot change the run" reason in element i (the
  /// --set warning), when its table has one ([[actuator]]: the muscle's or input's own rules)
  std::function<std::optional<std::string>(const Config&, std::size_t)> unused_at;
  /// a key of an analysis table ([fit], [sweep], ...): --set reaches it, but fit, sweep and
  /// sensitivity do not vary it (ConfigValuePaths leaves it out)
  bool analysis = false;
  bool settable() const {
    return !element && !analysis &&
           (type == KeyType::kNumber || type == KeyType::kVector2 || type == KeyType::kVector3 ||
            type == KeyType::kInteger);
  }
  int size() const { return type == KeyType::kVector2 ? 2 : type == KeyType::kVector3 ? 3 : 0; }
};

/// What an array of tables or a sub-table key does (Tables, SubTable in schema_declare.hpp): it
/// reads, checks, writes and describes its tables with their own group.
template <class Owner>
struct Nested {
  /// reads the key's tables from the table reader of its owner (the key is present)
  std::function<void(Owner&, detail::TableReader&, const Context&, const std::filesystem::path&)>
      read;
  /// the first violation of its tables; `path` is the key's path ("sweep.parameters")
  std::function<std::optional<Violation>(const Owner&, const Context&, const std::string& path)>
      validate;
  /// its tables for the run record, after the owner's keys; `table` is their TOML name
  /// ("sweep.parameters": [[sweep.parameters]] sections)
  std::function<std::string(const Owner&, const Context&, bool file_paths,
                            const std::string& table)>
      write;
  /// the docs' tables of its elements (and theirs), named `table` ("sweep.parameters")
  std::function<std::vector<TableDescription>(const std::string& table)> describe;
  /// its elements' keys by path ("sweep.parameters[i].min"), reached through `owner`
  std::function<std::vector<BoundKey>(std::function<Owner&(Config&)> owner,
                                      std::function<Context(const Config&)> context,
                                      const std::string& table)>
      bind;
  /// no tables given
  std::function<bool(const Owner&)> empty;
};

/// One key of a table whose values live in an `Owner` struct.
template <class Owner>
struct Key {
  std::string name;
  KeyType type = KeyType::kNumber;
  std::string unit;  ///< in messages and docs; "-" for none
  /// the unit when it depends on the table (an input profile: its quantity's unit)
  std::function<std::string(const Owner&)> unit_of;
  std::function<Value(const Owner&)> get;
  std::function<void(Owner&, const Value&)> set;
  /// kFile: the resolved absolute path that the run record writes
  std::function<std::string&(Owner&)> resolved;
  /// a default computed from keys read before it (com = lengths / 2); else the struct's own
  std::function<Value(const Owner&)> default_of;
  std::string default_doc;  ///< docs text for a computed default ("lengths / 2")
  bool required = false;    ///< where it applies
  /// "missing required key: expected <what>" (else from the type); "{unit}" is replaced by the unit
  std::string required_what;
  std::vector<std::string> choices;
  std::vector<std::string> choice_docs;    ///< docs: the meaning of each choice (may be empty)
  std::size_t min_size = 0, max_size = 0;  ///< kNumbers
  std::optional<Range> range;              ///< checked where the key applies
  /// plausible values (a warning outside, an error with --strict); the unit may depend on the
  /// table (an input's quantity)
  std::function<std::optional<Plausibility>(const Owner&)> plausible;
  /// further checks (other keys, counts): a violation names its own key
  std::function<std::optional<Violation>(const Owner&, const Context&, const std::string& path)>
      check;
  /// the key does not belong here: reading refuses it, the record leaves it out, no checks
  std::function<std::optional<NotApplicable>(const Owner&, const Context&)> refused;
  /// the key belongs but cannot change the run: the --set warning says why
  std::function<std::optional<std::string>(const Owner&, const Context&)> unused;
  /// a number key that may instead be written as a table of [x, y] pairs (muscle.thermal_strain
  /// = [[T, strain], ...]): an array value is read into this vector (x strictly increasing), the
  /// record writes the table when it is not empty, its number is then not judged for
  /// plausibility, and a number set by path clears the table
  std::function<std::vector<Eigen::Vector2d>&(Owner&)> points_form;
  std::string points_form_x = "t (s)";  ///< the pair's first element in messages ("T (deg C)")
  std::string points_form_unit;         ///< the pair's second element's unit ("1")
  bool omit_nonfinite = false;          ///< the record leaves a non-finite value out (t1 = never)
  bool omit_empty = false;              ///< the record leaves an empty array out
  /// the record leaves the struct's default value out (a key added later, so that the records
  /// of configs written before it stay as they were)
  bool omit_default = false;
  std::string source = "-";  ///< seed | lit | derived | est | -
  std::string applies_doc;   ///< docs: when it applies
  std::string meaning;
  /// kInteger: what it counts, for "expected <what> (an integer), got 8.5" ("a number of runs")
  std::string integer_what = "a number";
  /// kNumberMap, kStringMap: what each value must be ("a positive weight in 1/(signal unit)")
  std::string entry_what;
  /// kStrings, kTables: at least this many elements, else "expected <empty_what>"
  std::size_t min_elements = 0;
  std::string empty_what;
  /// the whole message when the key is missing or empty ("no free parameters: list at least
  /// one, e.g. ..."), instead of "missing required key: expected ..."
  std::string missing_message;
  /// kChoice: may be absent (held as ""), then the record leaves it out
  bool optional_choice = false;
  /// kTables, kTable: their reading, checks, record and docs
  std::shared_ptr<const Nested<Owner>> nested;

  // builder: Key<O>(...).Unit("m").Source("est").Means("...")
  Key& Unit(std::string u) {
    unit = std::move(u);
    return *this;
  }
  Key& UnitOf(std::function<std::string(const Owner&)> f, std::string doc) {
    unit_of = std::move(f);
    unit = std::move(doc);
    return *this;
  }
  Key& Source(std::string s) {
    source = std::move(s);
    return *this;
  }
  Key& Means(std::string m) {
    meaning = std::move(m);
    return *this;
  }
  Key& Applies(std::string a) {
    applies_doc = std::move(a);
    return *this;
  }
  Key& In(Range r) {
    range = std::move(r);
    return *this;
  }
  Key& Plausible(double lo, double hi, UnitMistake m = {},
                 std::function<std::string(const std::vector<double>&)> what = {}) {
    Plausibility p{lo, hi, std::move(m), std::move(what)};
    plausible = [p](const Owner&) { return std::optional<Plausibility>(p); };
    return *this;
  }
  Key& PlausibleOf(std::function<std::optional<Plausibility>(const Owner&)> f) {
    plausible = std::move(f);
    return *this;
  }
  Key& OrPoints(std::function<std::vector<Eigen::Vector2d>&(Owner&)> f, std::string x_what,
                std::string y_unit) {
    points_form = std::move(f);
    points_form_x = std::move(x_what);
    points_form_unit = std::move(y_unit);
    return *this;
  }
  Key& Required(std::string what = "") {
    required = true;
    required_what = std::move(what);
    return *this;
  }
  /// the docs' default text of a key whose default is no value of its own (a sub-table: "the
  /// config's [input]")
  Key& DocDefault(std::string doc) {
    default_doc = std::move(doc);
    return *this;
  }
  Key& DefaultOf(std::function<Value(const Owner&)> f, std::string doc) {
    default_of = std::move(f);
    default_doc = std::move(doc);
    return *this;
  }
  Key& Check(
      std::function<std::optional<Violation>(const Owner&, const Context&, const std::string&)> f) {
    check = std::move(f);
    return *this;
  }
  Key& RefusedWhen(std::function<std::optional<NotApplicable>(const Owner&, const Context&)> f) {
    refused = std::move(f);
    return *this;
  }
  Key& UnusedWhen(std::function<std::optional<std::string>(const Owner&, const Context&)> f) {
    unused = std::move(f);
    return *this;
  }
  Key& ChoiceDocs(std::vector<std::string> d) {
    choice_docs = std::move(d);
    return *this;
  }
  Key& Sizes(std::size_t lo, std::size_t hi) {
    min_size = lo;
    max_size = hi;
    return *this;
  }
  Key& ResolvedIn(std::function<std::string&(Owner&)> f) {
    resolved = std::move(f);
    return *this;
  }
  Key& OmitNonFinite() {
    omit_nonfinite = true;
    return *this;
  }
  Key& OmitEmpty() {
    omit_empty = true;
    return *this;
  }
  Key& OmitDefault() {
    omit_default = true;
    return *this;
  }
  Key& AtLeast(std::size_t n, std::string what) {
    min_elements = n;
    empty_what = std::move(what);
    return *this;
  }
  Key& MissingMessage(std::string m) {
    missing_message = std::move(m);
    return *this;
  }
  Key& Entries(std::string what) {
    entry_what = std::move(what);
    return *this;
  }
};

/// A table of the config: its keys, where they live in Config, and how it is read.
template <class Owner>
struct Group {
  std::string table;
  std::string summary;  ///< docs: "optional", "required", ...
  Owner& (*owner)(Config&);
  Context (*context)(const Config&);
  std::vector<Key<Owner>> keys;
  /// the table is part of this config (the record writes it, its keys are checked)
  std::function<bool(const Config&)> present;
  std::string absent_why;  ///< the --set warning for its keys when it is not present
  /// run after the table's keys are read (load a CSV, cross-key "missing" checks)
  std::function<void(Owner&, detail::TableReader&, const std::filesystem::path& base)> after_read;
  /// when the table is absent from the file
  std::function<void(Config&)> on_absent;
  bool required = false;
  std::string required_what;
  /// checks of the whole table after every key's own checks
  std::function<std::optional<Violation>(const Owner&, const Context&)> check;
  /// an analysis table (BoundGroup::analysis) and the docs page of its key tables
  bool analysis = false;
  std::string page = "config.md";
};

/// An array of tables ([[object]]): the keys of one element as a Group (its `table` is the
/// array's name; owner and context are not used), mounted at `table[i]` for element i: paths
/// `object[0].radius` in messages and in the run record's order.
template <class Element>
struct ArrayGroup {
  Group<Element> element;
  std::vector<Element>& (*elements)(Config&);
  std::size_t max_elements = 0;
};

/// A table bound to the whole Config.
struct BoundGroup {
  std::string table;
  /// an analysis table ([fit], [sweep], [sensitivity], [tune]): read with the config, but not
  /// part of its run record (ToToml); AnalysisTableToml writes it
  bool analysis = false;
  std::string page = "config.md";  ///< the docs page of its key tables
  bool required = false;
  std::string required_what;
  /// an array of tables ([[object]]): read by read_array, written as one [[table]] per element
  bool array = false;
  /// reads every element of the array from the top-level reader
  std::function<void(Config&, detail::TableReader& top, const std::filesystem::path& base)>
      read_array;
  /// reads the table (the reader is its sub-table reader) into the config
  std::function<void(Config&, detail::TableReader&, const std::filesystem::path& base)> read;
  std::function<void(Config&)> on_absent;
  /// "[table]\nkey = value\n..." for the run record, or "" when not present; without the
  /// file-path keys when `file_paths` is false
  std::function<std::string(const Config&, bool file_paths)> write;
  std::function<std::optional<Violation>(const Config&)> validate;
  /// the implausible values of the table, one line each ("key: value unit is ...; mm? use ...")
  std::function<std::vector<std::string>(const Config&)> implausible;
  std::function<TableDescription()> describe;
  /// the tables of its arrays of tables (sweep.parameters, ...), for the docs
  std::function<std::vector<TableDescription>()> describe_nested;
  std::vector<BoundKey> keys;
};

/// The whole run config's schema: the tables in the docs' (and the run record's) order.
const std::vector<BoundGroup>& ConfigSchema();
/// The table names in the order a file is read (errors of an earlier table come first).
const std::vector<std::string>& ReadOrder();
/// The [input] table on its own (fit experiments' inline inputs).
const Group<InputSpec>& InputGroup();
/// The [controller.reference] profile on its own (tune's [[tune.reference]] tables).
const Group<InputSpec>& ReferenceGroup();

/// TOML text of a value ("[0.045, 0.025, 0.02]", "\"full\"", "true").
std::string FormatValue(KeyType type, const Value& v);

/// Reads `group`'s keys from `r` into `owner`: type checks, defaults, required keys, keys that
/// do not apply, unknown keys. Range checks come later (Validate).
template <class Owner>
void ReadGroup(const Group<Owner>& group, Owner& owner, const Context& ctx, detail::TableReader& r,
               const std::filesystem::path& base);

/// The first violated range or check of `group`'s keys, then of the table.
template <class Owner>
std::optional<Violation> ValidateGroup(const Group<Owner>& group, const Owner& owner,
                                       const Context& ctx, const std::string& prefix);

}  // namespace tcpfinger::schema
