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

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/analysis/gsa.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/measured.hpp"

namespace tcpfinger::analysis {

struct SensitivitySpec {
  std::vector<std::string> parameters;  ///< config paths
  /// oat: the one-at-a-time plan below; sobol, morris: a global design over [low, high]
  /// (GlobalSensitivities)
  SensitivityMethod method = SensitivityMethod::kOat;
  std::vector<double> low, high;  ///< sobol, morris: each parameter's range
  long samples = 0;               ///< sobol: base samples N (a power of 2)
  bool second_order = false;      ///< sobol
  int trajectories = 0;           ///< morris: r
  int levels = 4;                 ///< morris: p
  std::uint64_t seed = 1;         ///< sobol, morris: the design's seed (and the bootstrap's)
  int bootstrap = 1000;           ///< sobol, morris: resamples of the 95 % intervals
  double percent = 5.0;           ///< relative perturbation, % (0 < percent < 100)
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

/// Config of run i of the plan (0 .. 2 P for oat; a row of GlobalSensitivityDesign for sobol
/// and morris, which this recomputes: use the design's rows for many runs).
Config SensitivityConfig(const Config& base, const SensitivitySpec& spec, long run);
/// 2 P + 1 (oat), N (D + 2) or N (2 D + 2) (sobol), r (D + 1) (morris).
long SensitivityRunCount(const SensitivitySpec& spec);

/// The design of a sobol or morris plan: `unit` in the unit cube (gsa::SaltelliSample or
/// gsa::MorrisSample of the spec's seed) and `values`, the same rows scaled to [low, high]:
/// run i sets parameter j to values.at(i, j).
struct GlobalDesign {
  gsa::Design unit, values;
};
GlobalDesign GlobalSensitivityDesign(const SensitivitySpec& spec);
/// `base` with the parameters of run `run` of `design` (an array path: every element).
Config GlobalSensitivityConfig(const Config& base, const SensitivitySpec& spec,
                               const GlobalDesign& design, long run);

/// Runs the plan (or options.shard of it); sobol and morris: RunGlobalSensitivityPlan.
RunTable RunSensitivityPlan(const Config& base, const SensitivitySpec& spec,
                            const ParallelOptions& options, const std::string& context);
/// The runs of a sobol or morris plan: run i is row i of GlobalSensitivityDesign, its parameter
/// values recorded as set; the step budget is spec.step_budget times the nominal config's.
RunTable RunGlobalSensitivityPlan(const Config& base, const SensitivitySpec& spec,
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

/// One parameter's global indices for one output, with 95 % bootstrap intervals: Sobol's first
/// and total (sobol), Morris's mu, mu* and sigma per unit of the parameter's range (morris).
struct GlobalEntry {
  std::string output;
  std::string parameter;
  int rank = 0;  ///< 1 = largest total index (sobol) or mu* (morris) for this output; NaN last
  double low = 0.0, high = 0.0;      ///< the parameter's range
  gsa::Estimate first, total;        ///< sobol: S_i, ST_i
  gsa::Estimate mu, mu_star, sigma;  ///< morris
};
/// S_ij of one output (sobol with second_order), i < j in the order of the parameters.
struct SecondOrderEntry {
  std::string output;
  std::string parameter_i, parameter_j;
  gsa::Estimate s;
};
struct GlobalSensitivity {
  SensitivityMethod method = SensitivityMethod::kSobol;
  long samples = 0;
  bool second_order = false;
  int trajectories = 0, levels = 0;
  std::uint64_t seed = 0;
  int bootstrap = 0;
  long runs = 0;
  /// grouped by output (in the spec's order), each group ranked
  std::vector<GlobalEntry> entries;
  std::vector<SecondOrderEntry> second;
  /// per output: the mean and variance of its values over the runs (sobol: over A and B)
  std::vector<double> mean, variance;
  /// outputs without indices (a run failed or gave a non-finite value), one line each
  std::vector<std::string> warnings;
};

/// The indices of a sobol or morris plan from its complete run table (a whole run or merged
/// shards), with spec.bootstrap resamples drawn from gsa::BootstrapSeed(spec.seed). Throws
/// InputError if the table is not this plan (kind, counts, names, metadata, or a run's
/// parameter values differ) or runs are missing. An output that a run failed to give (status
/// failed, or a value that is not finite) has NaN indices, ranked in parameter order, and a
/// warning; a constant output (variance 0) has NaN Sobol indices.
GlobalSensitivity GlobalSensitivities(const Config& base, const SensitivitySpec& spec,
                                      const RunTable& runs);

/// The global table: CSV (one row per entry), JSON (with the plan and second order), the
/// terminal text.
std::string GlobalSensitivityCsv(const GlobalSensitivity& g);
std::string GlobalSensitivityJson(const GlobalSensitivity& g);
std::string GlobalSensitivityText(const GlobalSensitivity& g);

/// The outputs; `percent` = 0 marks exact derivatives (ExactSensitivities).
std::string SensitivityCsv(const std::vector<SensitivityEntry>& entries, double percent);
std::string SensitivityJson(const std::vector<SensitivityEntry>& entries, double percent);
std::string SensitivityText(const std::vector<SensitivityEntry>& entries, double percent);

}  // namespace tcpfinger::analysis
