// What simulate and batch share (run_outputs.hpp).
#include "run_outputs.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <optional>
#include <string_view>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger::cli {

RunOutput RunConfig(const Config& config) {
  FingerSystem system(config);
  RunOutput out;
  out.result = Simulate(system, config);
  out.table = MakeTable(system, out.result);
  out.csv = ToCsv(out.table);
  return out;
}

void Report(const std::string& what, const SimulationResult& r, bool stats) {
  for (const auto& w : r.warnings)
    std::fprintf(stderr, "warning: %s: %s\n", what.c_str(), w.c_str());
  if (stats)
    std::fprintf(stderr, "%s: %ld steps, %ld rhs evaluations, %ld rejected, %ld segments\n",
                 what.c_str(), r.stats.steps, r.stats.rhs_evals, r.stats.rejected,
                 r.stats.segments);
}

void WriteOutputs(const std::filesystem::path& out, const Config& config, const RunOutput& r,
                  MatFormat mat_format) {
  const bool in_place = IsInPlaceOutput(out);
  const bool csv_beside = !IsMatPath(out) && out.extension() == ".csv";
  const std::string record = RunRecord(
      config, CommandLine(), csv_beside ? std::optional<std::string_view>(r.csv) : std::nullopt,
      r.result.warnings);
  OutputSet outputs;
  if (IsMatPath(out))
    WriteMatTable(outputs, out, r.table, record, mat_format);
  else
    outputs.Add(out, r.csv);
  if (!in_place) outputs.Add(RunRecordPath(out), record);
  outputs.Commit();
}

void CheckRecordCsv(const std::string& config_path, bool strict) {
  std::optional<std::string> mismatch = RecordCsvMismatch(config_path);
  if (!mismatch) return;
  *mismatch += ": running this record does not reproduce that CSV";
  if (strict) throw InputError(*mismatch + " (--strict)");
  std::fprintf(stderr, "warning: %s\n", EscapeControl(*mismatch).c_str());
}

int StopCode(const SimulationResult& r, const std::string& what) {
  if (!r.stopped_early) return 0;
  std::fprintf(stderr, "error: %s: run stopped: %s\n", what.c_str(), r.stop_reason.c_str());
  return 3;
}

}  // namespace tcpfinger::cli
