#pragma once
/// @file schema.hpp
/// The config schema as data: every key of a run config, declared once (src/params/
/// schema_<table>.cpp, mounted by config_schema.cpp) with its type, unit, default and the
/// default's source, admissible range, when it applies, and its meaning. Reading, range checks,
/// the run record, path rewriting, the --set paths, the "has no effect" check and the
/// docs/config.md tables are all derived from those declarations. This header is the read-only
/// view for tools and docs.

#include <string>
#include <vector>

namespace tcpfinger {

/// How a key is written in TOML.
enum class KeyType {
  kNumber,   ///< a number
  kVector2,  ///< an array of 2 numbers
  kVector3,  ///< an array of 3 numbers (one per joint or link, MCP/proximal first)
  kBool,     ///< true or false
  kChoice,   ///< one of a few names
  kString,   ///< a string
  kFile,     ///< a file path, relative to the config file (the run record holds it absolute)
  kNumbers,  ///< an array of numbers of variable length
  kPoints,   ///< an array of [t, value] pairs
  kRanges,   ///< an array of 3 [lo, hi] pairs, one per joint (MCP first)
  kInteger,  ///< an integer (a count, a seed)
  kStrings,  ///< an array of strings (output names, config paths)
  kTables,   ///< an array of tables (`[[sweep.parameters]]`), each described as a table of its own
  kTable,    ///< a sub-table holding the keys of another table (a fit experiment's `input`)
  kNumberMap,  ///< a table of names and numbers (`weights = { q1 = 1.0 }`)
  kStringMap,  ///< a table of names and strings (`columns = { q1 = "mcp" }`)
};

/// One key as the docs describe it.
struct KeyDescription {
  std::string table;  ///< "finger", "muscle", ...
  std::string name;   ///< "lengths"
  std::string path;   ///< "finger.lengths"
  KeyType type = KeyType::kNumber;
  std::string unit;          ///< "m", "N m/rad", "1", "-" (none)
  std::string default_text;  ///< "`[0.045, 0.025, 0.02]`", "`lengths / 2`", "required"
  std::string source;        ///< where the default comes from: seed, lit, derived, est or -
  std::string range;         ///< the admissible values in words ("> 0", "in (0, 1]"), or empty
  std::string plausible;  ///< what a real finger or muscle has ("[0.002, 0.3]"); outside: a warning
  std::string applies;    ///< when the key is read ("muscle.model = thermal"), empty = always
  std::string meaning;
  /// a numeric value of the model that --set, fit, sweep and sensitivity can name (the analysis
  /// tables' numbers are reachable by --set too, but they are no model parameters)
  bool settable = false;
};

/// One table of a run config in the order the docs list them.
struct TableDescription {
  std::string name;     ///< "finger", or an array's elements: "sweep.parameters"
  std::string summary;  ///< "optional", "required", ...
  std::vector<KeyDescription> keys;
  /// the docs page that holds its key table: "config.md" for the run config's tables, the
  /// analysis commands' pages for theirs ("analysis.md", "fit.md", "control.md")
  std::string page = "config.md";
};

/// Every table and key of a config: the run config's (the TOML file of `tcpfinger simulate`),
/// then the analysis tables ([fit], [sweep], [sensitivity], [tune]) with their arrays of tables
/// (sweep.parameters, ...), each after the table that holds it.
std::vector<TableDescription> DescribeConfig();

/// The Markdown table of one config table's keys, as its docs page (TableDescription::page)
/// holds it between `<!-- keys:NAME -->` and `<!-- /keys -->`. Throws std::out_of_range for an
/// unknown table.
std::string KeyTableMarkdown(const std::string& table);

/// Names of the tables of DescribeConfig, in the docs' order.
std::vector<std::string> ConfigTableNames();

}  // namespace tcpfinger
