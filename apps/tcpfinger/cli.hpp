#pragma once
// The tcpfinger command line: each command registers itself on the CLI11 app and returns an
// action to run after parsing. Errors are thrown (tcpfinger::InputError -> exit 2).

#include <CLI/CLI.hpp>
#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/io/files.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/config_files.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

using Action = std::function<int()>;

/// Common config-loading options: the config path and --set overrides.
struct ConfigArgs {
  std::string path;
  std::vector<std::string> sets;
  bool strict = false;  ///< --strict: implausible values are errors, not warnings
  /// the analysis table the command reads ("sweep", "sensitivity", "tune"; "" for none): a --set
  /// of another analysis table's key has no effect (WarnUnused says so)
  std::string reads_table;
  void Add(CLI::App* cmd);
  /// The --set overrides as (path, value text); throws InputError for one that is not
  /// key=value, or whose key is numeric and value not a number.
  std::vector<std::pair<std::string, std::string>> Overrides() const;
  /// Loads the file (a regular file: files.hpp), applies "--set key=value" overrides, validates,
  /// checks plausibility.
  Config Load() const;
  /// One warning line on stderr per implausible value of `config` (PlausibilityWarnings), or
  /// with --strict an InputError for the first.
  void CheckPlausible(const Config& config) const;
  /// One warning line on stderr for each --set that cannot change a run of `final_config` (the
  /// config after every override), e.g. a muscle value with a force input.
  void WarnUnused(const Config& final_config) const;
  /// The same with another judge: `why(path, value)` says why that --set has no effect, or
  /// nullopt (value: NaN for a choice, flag or string key, whose text is not a number).
  void WarnUnused(
      const std::function<std::optional<std::string>(const std::string&, double)>& why) const;
};

/// Warnings about measured data (io/measured.hpp: angles that look like degrees), one line each
/// on stderr, or with `strict` an InputError for the first.
void WarnMeasured(const std::vector<std::string>& warnings, bool strict);

/// The warnings (or with `strict` the error) of PlausibilityWarnings for a config read from `file`.
void WarnImplausible(const std::string& file, const Config& config, bool strict);

// The commands, one file each: Add<Name> in cmd_<name>.cpp (docs/architecture.md, "A command").
void AddSimulate(CLI::App& app, Action& action);
void AddBatch(CLI::App& app, Action& action);
void AddPlot(CLI::App& app, Action& action);
void AddAnimate(CLI::App& app, Action& action);
void AddReport(CLI::App& app, Action& action);
/// simulate --plot DIR, after the CSV was written (csv_path empty: it went to stdout). Prints
/// any error (the CSV stays) and returns 2 then, else 0 (figures.cpp).
int PlotAfterSimulate(const std::string& csv_text, const std::string& csv_path,
                      const std::string& record_text, const std::string& dir);
void AddModelDiff(CLI::App& app, Action& action);
/// muscle: the thermal muscle's lumped values, derived or given
void AddMuscle(CLI::App& app, Action& action);
void AddFit(CLI::App& app, Action& action);
/// export-mjcf: the finger as a MuJoCo model
void AddExportMjcf(CLI::App& app, Action& action);
void AddCompare(CLI::App& app, Action& action);
void AddSensitivity(CLI::App& app, Action& action);
void AddSweep(CLI::App& app, Action& action);
void AddMergeShards(CLI::App& app, Action& action);
/// metrics: the control metrics of a [controller] run (analysis/control_metrics.hpp)
void AddMetrics(CLI::App& app, Action& action);
/// tune: SIMC gains for a [controller] from an open-loop step test (analysis/tune.hpp)
void AddTune(CLI::App& app, Action& action);

/// A CLI11 check of an integer option: "expected an integer from <min> to <max><meaning>, got
/// '<value>'" (the value quoted shortened), never a clamp to the type's range.
CLI::Validator IntegerIn(long long min, unsigned long long max, const std::string& meaning = "");

/// --threads N (sensitivity, sweep, fit, tune): 0 to analysis::kMaxThreads, 0 every core (or
/// OMP_NUM_THREADS); `key` names the config key it overrides ("fit.threads"), if any.
CLI::Option* AddThreadsOption(CLI::App* cmd, int& threads, const std::string& key = "");

/// A CLI11 check of a number option: a finite double, or NumberProblem's message ("expected a
/// finite number, got '1e-400', which is below the smallest double ...").
CLI::Validator FiniteNumber();

/// Writes `s` to standard output; main() turns a failed write into exit code 2.
void WriteStdout(const std::string& s);

/// True when stderr is a terminal (progress bars are shown only then).
bool StderrIsTerminal();

/// A progress bar with ETA on stderr when it is a terminal; silent otherwise. Thread-safe.
class Progress {
 public:
  Progress(std::string label, long total);
  ~Progress();
  void Tick(long n = 1);
  void Done();

 private:
  struct Impl;
  Impl* impl_;
};

/// The config of the run record beside `csv` (RunRecordPath), or nullopt: no record, or one that
/// does not read (a warning on stderr naming `command` and what it goes `without`).
std::optional<Config> RecordedConfig(const std::string& csv, const char* command,
                                     const char* without);

/// A controlled run's output bounds {output_min, output_max} from the run record beside `csv`
/// (for the time saturated), or nullopt: no record, no controller, or a record that does not
/// read (a warning on stderr naming `command`).
std::optional<std::array<double, 2>> RecordedOutputBounds(const std::string& csv,
                                                          const char* command);

/// The declared units of the columns of the run whose run record is beside `csv`
/// (results/columns.hpp: ColumnUnits), or {}: no record, or one that does not read (a warning on
/// stderr naming `command`).
std::map<std::string, std::string> RecordedColumnUnits(const std::string& csv, const char* command);

/// Reconstructs the command line for run records.
std::string CommandLine();
void SetCommandLine(int argc, char** argv);

}  // namespace tcpfinger::cli
