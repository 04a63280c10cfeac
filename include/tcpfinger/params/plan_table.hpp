#pragma once
/// @file plan_table.hpp
/// The [sweep] and [sensitivity] tables of a config as written (docs/analysis.md): plain
/// structs whose keys the config schema declares (src/params/schema_plan.cpp), read, checked,
/// settable by --set and described with the rest of the config. What needs a model (the
/// parameter paths, the outputs, the experiment's data) is checked by analysis, which builds
/// its SweepSpec and SensitivitySpec from these (analysis/sweep.hpp, analysis/sensitivity.hpp).

#include <cstdint>
#include <string>
#include <vector>

namespace tcpfinger {

/// The most worker threads a sweep, sensitivity, fit or tune may be given (--threads,
/// fit.threads, tune.threads, Python's threads=): OMP_NUM_THREADS=100000 crashed the OpenMP
/// runtime, and analysis' ResolveThreads never gives more.
inline constexpr int kMaxThreads = 4096;

/// The keys [sweep] and [sensitivity] share: what each run outputs, the measured experiment
/// they may be compared with, and the runs' step budget.
struct PlanOutputs {
  std::vector<std::string> outputs;  ///< "peak_q1", "rmse_q1", ... (analysis/metrics.hpp)
  std::string experiment;            ///< the measured CSV as written; "" = none
  std::string experiment_resolved;   ///< ... as an absolute path
  std::string experiment_time_column = "t";
  /// "rad", "deg", or "" (not given: as the experiment's header says, else rad)
  std::string experiment_angle_unit;
  double step_budget = 100.0;  ///< x the nominal run's steps per simulated second; 0 = off
};

enum class SweepMethod { kGrid, kRandom, kLhs };
/// The largest [sensitivity] samples N of method "sobol" (analysis/gsa.hpp's
/// kMaxSobolSamples: 2^24).
inline constexpr long kMaxSensitivitySamples = 1L << 24;
/// [sensitivity] method: one-at-a-time differences, Sobol indices, Morris elementary effects
enum class SensitivityMethod { kOat, kSobol, kMorris };
enum class Spacing { kLinear, kLog };

/// One [[sweep.parameters]] table.
struct SweepParameter {
  std::string path;                    ///< config path, e.g. "finger.stiffness[0]"
  double min = 0.0, max = 0.0;         ///< range (in the parameter's unit)
  long levels = 0;                     ///< grid: evenly spaced levels from min to max (>= 2)
  std::vector<double> values;          ///< grid: explicit levels instead of min/max/levels
  Spacing spacing = Spacing::kLinear;  ///< log: even in log(value) (min > 0)
};

/// The [sweep] table.
struct SweepTable {
  bool given = false;  ///< the config has a [sweep] table
  SweepMethod method = SweepMethod::kLhs;
  long samples = 0;        ///< random / lhs: number of runs
  std::uint64_t seed = 1;  ///< random / lhs
  std::vector<SweepParameter> parameters;
  PlanOutputs plan;
};

/// The [sensitivity] table.
struct SensitivityTable {
  bool given = false;                   ///< the config has a [sensitivity] table
  std::vector<std::string> parameters;  ///< config paths
  SensitivityMethod method = SensitivityMethod::kOat;
  /// sobol, morris: each parameter's range [low[i], high[i]] (in the parameter's unit)
  std::vector<double> low, high;
  long samples = 0;           ///< sobol: base samples N (a power of 2)
  bool second_order = false;  ///< sobol: also S_ij (N (2D + 2) runs instead of N (D + 2))
  long trajectories = 0;      ///< morris: r
  long levels = 4;            ///< morris: grid levels p (even)
  std::uint64_t seed = 1;     ///< sobol, morris: the design's and the bootstrap's seed
  long bootstrap = 1000;      ///< sobol, morris: resamples for the 95 % intervals
  /// derivatives = "sensitivities": exact local derivatives instead of +/- percent differences
  bool exact = false;
  double percent = 5.0;  ///< relative perturbation, %
  PlanOutputs plan;
};

}  // namespace tcpfinger
