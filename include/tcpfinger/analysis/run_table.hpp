#pragma once
/// @file run_table.hpp
/// A table of runs (one row per run: the varied parameter values and the outputs), its CSV that
/// sweep and sensitivity write and shards of a plan hold, and merge-shards, which joins the
/// shards of a plan into the whole run byte for byte (docs/analysis.md).

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tcpfinger/analysis/metrics.hpp"

namespace tcpfinger::analysis {

/// The K-th of N slices of a run plan (1-based K).
struct Shard {
  long k = 1;
  long n = 1;
  bool whole() const { return n == 1; }
};
/// Parses "K/N" with 1 <= K <= N; throws InputError naming `what` otherwise.
Shard ParseShard(const std::string& text, const std::string& what = "--shard");
/// A table of runs: one row per run, with the varied parameter values and the outputs.
struct RunTable {
  std::string kind;      ///< "sweep" or "sensitivity"
  std::string metadata;  ///< key=value words that identify the plan
  long total_runs = 0;   ///< runs in the whole plan (all shards)
  Shard shard;
  std::vector<std::string> parameter_names;  ///< config paths
  std::vector<std::string> output_names;
  std::vector<long> run;  ///< run index of each row
  std::vector<std::vector<double>> parameters;
  std::vector<RunOutcome> outcomes;
  std::size_t rows() const { return run.size(); }
};

/// The runs of a table whose muscle went above its muscle.max_temperature (RunOutcome).
struct HotRuns {
  long count = 0;             ///< runs above their limit
  long runs = 0;              ///< runs with a temperature limit (the rest cannot be judged)
  std::size_t worst_row = 0;  ///< the row of the hottest of them (valid when count > 0)
  double worst_temperature = std::numeric_limits<double>::quiet_NaN();  ///< its peak, deg C
  double limit = std::numeric_limits<double>::quiet_NaN();              ///< its max_temperature
};
HotRuns FindHotRuns(const RunTable& table);
/// One line for stderr when runs went above the limit, e.g. "sweep: 3 of 6 runs exceeded
/// muscle.max_temperature; the hottest, run 5 (input.value = 1.5), reached 89.39 deg C (its
/// limit 60 deg C)"; empty when none did.
std::string HotRunsWarning(const RunTable& table, const std::string& label);

/// The run table as CSV: a line "# tcpfinger <kind>: total_runs=<T> <metadata>", for a shard
/// a line "# shard K/N: runs <first> to <last - 1>", then the header
/// run,<parameters...>,<outputs...>,status and one row per run (numbers in shortest
/// round-trip form, NaN as "nan"). A merged set of shards is byte-identical to the whole run.
std::string RunTableCsv(const RunTable& table);

/// Reads a run-table CSV back (a whole run or a merge); throws InputError naming file and line.
RunTable ReadRunTable(const std::filesystem::path& path);

/// Joins shard CSVs: reads each as ReadRunTable does (every field checked), checks that the
/// first comment line (kind, total runs, plan) and the header are the same in every file, that
/// no run index appears twice and none of 0 .. T-1 is missing, and returns the merged table as
/// RunTableCsv writes it (rows sorted by run index, no shard line), so a merge merges again to
/// itself. Throws InputError naming the file and line of the problem.
std::string MergeShards(const std::vector<std::filesystem::path>& shards);

}  // namespace tcpfinger::analysis
