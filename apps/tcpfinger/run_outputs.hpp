#pragma once
// What simulate and batch share (cmd_simulate.cpp, cmd_batch.cpp): a config's run, its warnings,
// its outputs (the CSV or MAT-file and the run record beside it) and its exit code.
#include <filesystem>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/mat.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

struct RunOutput {
  std::string csv;
  Table table;
  SimulationResult result;
};

/// Runs `config`: its result, table and CSV text.
RunOutput RunConfig(const Config& config);

/// The run's warnings on stderr, "<what>: ...", and with `stats` its solver statistics.
void Report(const std::string& what, const SimulationResult& r, bool stats);

/// Writes OUT (a CSV, or a MAT-file when it ends in .mat) and OUT's run record (OUT with
/// .config.toml) as one set: both new or both as they were (io/files.hpp OutputSet); a device or
/// FIFO (/dev/null, a pipe) gets no run record beside it. The record of OUT.csv holds the CSV's
/// SHA-256 (docs/output.md): a SIGKILL between the two renames leaves a pair that `simulate
/// OUT.config.toml` tells apart (CheckRecordCsv).
void WriteOutputs(const std::filesystem::path& out, const Config& config, const RunOutput& r,
                  MatFormat mat_format = MatFormat::kV5);

/// A config that is a run record REC.config.toml whose REC.csv is not the CSV it was written
/// with (docs/output.md): a warning, with --strict an error (exit 2), before any work.
void CheckRecordCsv(const std::string& config_path, bool strict);

/// 3 (and an error line) when the run stopped early, else 0.
int StopCode(const SimulationResult& r, const std::string& what);

}  // namespace tcpfinger::cli
