#pragma once
/// @file table.hpp
/// From a simulation result to named output columns (docs/output.md lists every column with
/// its unit) and to CSV. The header always starts with t,q1,q2,q3,dq1,dq2,dq3,F.

#include <filesystem>
#include <string>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"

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

/// The resolved config as a runnable TOML file with the program version in a comment.
std::string RunRecord(const Config& config, const std::string& command);

}  // namespace tcpfinger
