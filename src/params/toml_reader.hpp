#pragma once
// Private to params (not installed; tests/test_architecture.cpp keeps every other file out):
// strict reading of TOML tables with toml++, under the config schema's engine (every table of
// a config, the analysis tables [fit], [sweep], [sensitivity] and [tune] too). Every error is
// an InputError "file:line:col: key: what was expected". Keeps toml++ out of the public headers.

#include <toml++/toml.h>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tcpfinger/params/input.hpp"

namespace tcpfinger::detail {

/// A value as messages show it: "text" (quoted), 12, 0.5, true, "an array", "a table", ...
std::string DescribeNode(const toml::node& n);
/// The value of a number node (is_number() must hold) as a double. Unlike
/// node::value<double>(), an integer too large to be exact in a double (> 2^53) is rounded,
/// not refused.
double NumberValue(const toml::node& n);

/// "file:line:col".
std::string Where(const std::string& file, const toml::source_position& at);
std::string Where(const std::string& file, const toml::node& n);

/// Parses a whole TOML text; a syntax error is InputError
/// "<source>:<line>:<col>: TOML syntax error: ...".
toml::table ParseToml(const std::string& text, const std::string& source);

/// The text of a config file; InputError "<path>: cannot open config file" if it cannot be read.
std::string ReadText(const std::filesystem::path& path);

/// Where each key path was written ("finger.damping[1]" -> line, column), for messages about
/// values checked after reading.
using Positions = std::map<std::string, toml::source_position>;

/// Reads one TOML table strictly: typed getters whose errors name the file, position and key
/// path (`prefix`.key), and Finish(), which makes every key not read an error.
class TableReader {
 public:
  /// `positions`, if given, records where each key read (and each array element) was written.
  TableReader(const toml::table& t, std::string prefix, std::string file,
              Positions* positions = nullptr);
  /// A reader of a sub-table with the same file and positions.
  TableReader Sub(const toml::table& t, std::string prefix) const;

  const std::string& file() const { return file_; }
  const toml::table& table() const { return t_; }
  std::string Path(const std::string& key) const;
  bool Has(const std::string& key) const { return t_.contains(key); }
  /// "file:line:col" of a node, or of this table.
  std::string At(const toml::node& n) const { return Where(file_, n); }
  std::string At() const { return Where(file_, t_); }

  [[noreturn]] void Fail(const toml::source_region& where, const std::string& key,
                         const std::string& what) const;
  [[noreturn]] void Fail(const toml::node& n, const std::string& key,
                         const std::string& what) const {
    Fail(n.source(), key, what);
  }
  /// Fails at the key's value (or at the table if the key is absent).
  [[noreturn]] void FailKey(const std::string& key, const std::string& what) const;
  /// "missing required key: expected <what>", at the table.
  [[noreturn]] void Missing(const std::string& key, const std::string& what) const;

  /// The key's node (nullptr if absent); the key counts as read.
  const toml::node* Node(const std::string& key);
  void MarkUsed(const std::string& key) { used_.insert(key); }

  double Number(const std::string& key, double def, const std::string& unit,
                bool* present = nullptr);
  double RequiredNumber(const std::string& key, const std::string& unit);
  /// An array of any number of numbers (empty if absent).
  std::vector<double> Numbers(const std::string& key, const std::string& unit);
  /// An array of n_min to n_max numbers (empty if absent).
  std::vector<double> Numbers(const std::string& key, std::size_t n_min, std::size_t n_max,
                              const std::string& unit, bool* present = nullptr);
  /// An integer in [min, max]; `what` names it in messages ("a number of runs").
  long Integer(const std::string& key, long def, long min, long max, const std::string& what);
  /// An integer >= min ("expected an integer >= min, got ...").
  long IntegerAtLeast(const std::string& key, long def, long min);
  /// Any integer; `what` names it in messages ("expected a number of runs (an integer), got
  /// 8.5").
  std::int64_t Integer64(const std::string& key, std::int64_t def, const std::string& what);
  bool Bool(const std::string& key, bool def);
  std::string String(const std::string& key, const std::string& def);
  std::string RequiredString(const std::string& key, const std::string& what);
  /// One of `options` (the default must be one of them unless `required`).
  std::string Choice(const std::string& key, const std::string& def,
                     const std::vector<std::string>& options, bool required = false);
  /// An array of strings; `where` receives each element's position.
  std::vector<std::string> Strings(const std::string& key,
                                   std::vector<toml::source_region>* where = nullptr);
  /// A table of names and finite numbers, or of names and strings; `what` is the value's
  /// expectation in messages ("expected <what>, got ..."). Each entry's position is recorded
  /// at MapEntryPath(Path(key), name).
  std::map<std::string, double> NumberMap(const std::string& key, const std::string& what);
  std::map<std::string, std::string> StringMap(const std::string& key, const std::string& what);
  /// Records where `path` (a key path, "sweep.parameters[1]") was written.
  void Record(const std::string& path, const toml::node& n) {
    if (positions_) (*positions_)[path] = n.source().begin;
  }
  /// A sub-table (nullptr if absent).
  const toml::table* Table(const std::string& key);
  /// An array (nullptr if absent); `what` names the expected value in messages.
  const toml::array* Array(const std::string& key, const std::string& what);

  /// Every key not read is an error (`unknown`); keys in `not_applicable` get
  /// "does not apply <why>".
  void Finish(const std::set<std::string>& not_applicable = {}, const std::string& why = "",
              const std::string& unknown = "unknown key") const;
  /// The same with a reason per key that does not apply: "does not apply <why>". An unknown
  /// key's message names the closest known one ("unknown key; did you mean heat_loss?").
  void FinishWith(const std::map<std::string, std::string>& not_applicable,
                  const std::string& unknown = "unknown key") const;
  /// Names this table knows besides the ones read (for "did you mean" on unknown keys).
  void SetKnownKeys(std::set<std::string> names) { known_ = std::move(names); }

 private:
  double AsNumber(const toml::node& n, const std::string& path, const std::string& unit) const;
  std::vector<double> Elements(const toml::array& a, const std::string& path,
                               const std::string& unit);

  const toml::table& t_;
  std::string prefix_;
  std::string file_;
  Positions* positions_;
  std::set<std::string> used_;
  std::set<std::string> known_;
};

/// The path of an entry of a table of names (`weights.q1`; a name that is no bare TOML key in
/// quotes: `set."finger.damping[0]"`).
std::string MapEntryPath(const std::string& path, const std::string& name);

/// The names a choice takes, as messages write them: "a" | "b" | "c".
std::string ChoiceList(const std::vector<std::string>& options);

/// Edit distance (insertions, deletions, substitutions, swapped neighbours) of two names.
std::size_t EditDistance(const std::string& a, const std::string& b);
/// The candidate closest to `name` if it is close enough to be a typo of it (at most 1 edit
/// for short names, up to 3 for long ones), else "".
std::string Closest(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace tcpfinger::detail
