#pragma once
/// @file table.hpp
/// From a simulation result to its output columns (results/columns.hpp declares them;
/// docs/output.md lists every column with its unit), to CSV, and the run record.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/columns.hpp"

namespace tcpfinger {

struct Column {
  std::string name;
  std::string unit;
  std::vector<double> values;
};

struct Table {
  std::vector<Column> columns;
  const Column* Find(const std::string& name) const;
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().values.size(); }
};

/// All output columns of a run.
Table MakeTable(const FingerSystem& system, const SimulationResult& result);

/// CSV text: a header line, then one row per sample.
std::string ToCsv(const Table& table);

/// The resolved config as a runnable TOML file with the program version in a comment. With
/// `csv`, the exact bytes of the CSV written beside the record, also the comment line
/// "# csv_sha256 = <64 hex digits>" (docs/output.md): a CSV and a record of different runs (a
/// SIGKILL between their two renames) can then be told apart (RecordCsvMismatch).
/// `warnings` (the run's SimulationResult::warnings, e.g. when the temperature supervisor acted)
/// are listed in comments at the end.
std::string RunRecord(const Config& config, const std::string& command,
                      std::optional<std::string_view> csv = std::nullopt,
                      const std::vector<std::string>& warnings = {});

/// Appends the output `out` (as `role`, "-o") and, unless it is a device or FIFO (no record is
/// written beside those, io/files.hpp), its run record RunRecordPath(out) as "the run record
/// (beside <role> <out>)", for CheckOutputs: so no write replaces a config by a record.
void AddRunOutputs(std::vector<FileUse>& outputs, const std::filesystem::path& out,
                   const std::string& role);

/// The csv_sha256 that the header comments of a run record's text hold, or nullopt.
std::optional<std::string> RecordedCsvHash(std::string_view record);

/// For a run record `record` (a file named REC.config.toml whose text holds a csv_sha256): if
/// the CSV beside it, REC.csv, exists and its SHA-256 is not the recorded one, the message that
/// says so ("<REC.config.toml>: the CSV beside it, REC.csv, is not the one this run record was
/// written with (...): the two files come from different runs (...)"); else nullopt (not a record,
/// no hash, no regular file REC.csv, or they match). Throws InputError if REC.csv cannot be read.
std::optional<std::string> RecordCsvMismatch(const std::filesystem::path& record);

}  // namespace tcpfinger
