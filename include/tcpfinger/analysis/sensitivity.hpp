#pragma once
/// @file sensitivity.hpp
/// One-at-a-time sensitivity: each parameter p is moved to p (1 - h) and p (1 + h),
/// h = percent / 100, the others held at nominal, and each output Y gives the normalised
/// (logarithmic) sensitivity by central difference
///     S = (dY / Y) / (dp / p) ~= (Y+ - Y-) / (2 h Y0),
/// and the plain derivative dY/dp ~= (Y+ - Y-) / (2 h p0). The [sensitivity] TOML table is
/// documented in docs/analysis.md.
///
/// Runs: run 0 is nominal, run 2j+1 is parameter j at -percent, run 2j+2 at +percent; the runs
/// go through RunPlan (parallel, shardable, kind "sensitivity"), and Sensitivities() turns a
/// complete run table (a whole run or merged shards) into the ranked table.
///
/// An array path without an index (e.g. "finger.damping") scales all its elements by the same
/// factor, so S is the sensitivity to a common scale of the array.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/measured.hpp"

namespace tcpfinger::analysis {

struct SensitivitySpec {
  std::vector<std::string> parameters;  ///< config paths
  double percent = 5.0;                 ///< relative perturbation, % (0 < percent < 100)
  /// derivatives = "sensitivities": exact local derivatives dY/dp by forward sensitivities (one
  /// run, ExactSensitivities) instead of the +/- percent differences (2P + 1 runs)
  bool exact = false;
  std::vector<std::string> outputs;
  std::filesystem::path experiment;  ///< resolved; empty if none
  std::string experiment_time_column = "t";
  /// as given, else as the experiment's header writes it ("q1 [deg]"), else rad
  AngleUnit experiment_angle_unit = AngleUnit::kRad;
  /// the experiment as read and checked when the spec was read (shared by copies of the spec);
  /// null with no experiment, or for a spec built by hand (then it is read when the plan runs)
  std::shared_ptr<const Experiment> experiment_data;
  /// what looks wrong in the experiment but was read (angle columns beyond a full turn with no
  /// unit given: degrees?), one line each
  std::vector<std::string> warnings;
  double step_budget = 100.0;  ///< a run may take this many times the nominal run's steps per
                               ///< simulated second; 0 = off
};

/// The plan of a config's [sensitivity] table (read and checked with the config, with any
/// --set): checks what needs the model (every parameter path names a value of it with a
/// nominal number other than 0: a relative perturbation is undefined at 0; the outputs are
/// columns of its runs) and loads the experiment. Throws InputError "file:line:col:
/// sensitivity.<key>: ...", or "<file>: missing [sensitivity] table: ..." without one.
SensitivitySpec MakeSensitivitySpec(const Config& config);
/// MakeSensitivitySpec of `base` with the [sensitivity] table of the config file `config_file`,
/// or of the TOML text `text` (`source` names it and anchors a relative experiment path).
SensitivitySpec ReadSensitivitySpec(const std::filesystem::path& config_file, const Config& base);
SensitivitySpec ParseSensitivitySpec(const std::string& text, const std::filesystem::path& source,
                                     const Config& base);

/// Appends the files a sensitivity plan reads, for CheckOutputs (io/files.hpp): the config and
/// its CSVs (params/config_files.hpp) and the experiment file of `spec`
/// (sensitivity.experiment).
void AddSensitivityInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                          const Config& base, const SensitivitySpec& spec);

/// Config of run i (0 .. 2 P) of the plan.
Config SensitivityConfig(const Config& base, const SensitivitySpec& spec, long run);
long SensitivityRunCount(const SensitivitySpec& spec);

/// Runs the plan (or options.shard of it).
RunTable RunSensitivityPlan(const Config& base, const SensitivitySpec& spec,
                            const ParallelOptions& options, const std::string& context);

struct SensitivityEntry {
  std::string output;
  std::string parameter;
  int rank = 0;          ///< 1 = largest |S| for this output; NaN sensitivities rank last
  double nominal = 0.0;  ///< p0 (element 0 for an array path)
  double y0 = 0.0, y_minus = 0.0, y_plus = 0.0;
  double dy_dp = 0.0;  ///< (Y+ - Y-) / (2 h p0), output unit per parameter unit
  double s = 0.0;      ///< (Y+ - Y-) / (2 h Y0); NaN if Y0 = 0 or a run failed
};

/// The ranked table from a complete run table of this plan: entries grouped by output (in the
/// spec's order), each group sorted by |S| descending. Throws InputError if the table is not
/// this plan (parameter values differ) or runs are missing.
std::vector<SensitivityEntry> Sensitivities(const Config& base, const SensitivitySpec& spec,
                                            const RunTable& runs);

/// The ranked table by exact local derivatives (spec.exact): one run of `base` with the
/// variational equations of every parameter's common scale (integration/sensitivities.hpp),
/// dY/dp = dY/d(scale) / p0 and S = dY/d(scale) / Y0, the metrics differentiated along their
/// own formulas (docs/analysis.md). y_minus and y_plus are NaN. Y0 is the plain run's (as with
/// differences). Throws InputError for what sensitivities do not cover (events, a controller,
/// a parameter that moves an input breakpoint, a column other than q, dq, F, T, P) naming the
/// key, SimulationError if the run fails.
std::vector<SensitivityEntry> ExactSensitivities(const Config& base, const SensitivitySpec& spec);

/// The outputs; `percent` = 0 marks exact derivatives (ExactSensitivities).
std::string SensitivityCsv(const std::vector<SensitivityEntry>& entries, double percent);
std::string SensitivityJson(const std::vector<SensitivityEntry>& entries, double percent);
std::string SensitivityText(const std::vector<SensitivityEntry>& entries, double percent);

}  // namespace tcpfinger::analysis
