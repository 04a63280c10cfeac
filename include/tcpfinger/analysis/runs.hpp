#pragma once
/// @file runs.hpp
/// The engine under `tcpfinger sensitivity` and `tcpfinger sweep`: scalar outputs of a run
/// (peak angle, final angle, time to 90 % of peak, RMSE against an experiment, ...), many runs
/// in parallel with OpenMP, shards of a run plan, and the run-table CSV that shards write and
/// merge-shards joins (docs/analysis.md).
///
/// Determinism: run i of a plan depends only on its index (the caller's make_config(i) must be
/// a pure function of i), every run builds its own FingerSystem, and results are stored by
/// index, so the table is the same bit for bit whatever the thread count or the sharding.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger::analysis {

/// Unit of the angle columns q1..q3 (and angular velocities dq1..dq3) in a measured CSV.
enum class AngleUnit { kRad, kDeg };
/// "rad" or "deg"; throws InputError naming `what` otherwise.
AngleUnit ParseAngleUnit(const std::string& text, const std::string& what);
/// True for q1..q3 and dq1..dq3 (the columns that --angle-unit deg converts).
bool IsAngleColumn(const std::string& column);

/// A measured experiment for the rmse_/nrmse_/r2_ outputs, in SI units (angles in rad).
struct Experiment {
  std::string source;
  std::vector<double> t;                               ///< s, strictly increasing
  std::map<std::string, std::vector<double>> columns;  ///< every numeric column but time
};
/// Reads a CSV with a time column; q1..q3 / dq1..dq3 are converted from `unit` to rad (rad/s).
/// Throws InputError naming the file, line and column for a bad table (too few rows, time not
/// increasing, a field that is not a number).
Experiment LoadExperiment(const std::filesystem::path& path, const std::string& time_column,
                          AngleUnit unit);

/// What one output measures about a column of the run (docs/analysis.md).
enum class OutputKind {
  kPeak,       ///< peak_<col>: value at the largest excursion from the initial value
  kTimeToPeak, ///< tpeak_<col>: time of that peak, s
  kT90,        ///< t90_<col>: first time 90 % of the way from the initial value to the peak, s
  kFinal,      ///< final_<col>: value at the last sample
  kMax,        ///< max_<col>: largest value
  kMin,        ///< min_<col>: smallest value
  kRmse,       ///< rmse_<col>: RMSE against the experiment on the measured times (column unit)
  kNrmse,      ///< nrmse_<col>: RMSE / (max - min of the measured column)
  kR2,         ///< r2_<col>: 1 - SS_res / SS_tot against the experiment
};
struct OutputSpec {
  std::string name;    ///< as written, e.g. "peak_q1"
  OutputKind kind;
  std::string column;  ///< output column of the run, e.g. "q1" (docs/output.md)
};
/// Parses "<metric>_<column>", metric one of peak, tpeak, t90, final, max, min, rmse, nrmse, r2.
/// The column is checked later (OutputEvaluator). Throws InputError without a location.
OutputSpec ParseOutput(const std::string& name);
bool NeedsExperiment(const OutputSpec& spec);

/// How a run ended.
enum class RunStatus { kOk, kStopped, kFailed };
const char* RunStatusName(RunStatus s);  ///< "ok", "stopped" (temperature limit), "failed"

struct RunOutcome {
  RunStatus status = RunStatus::kOk;
  std::vector<double> values;  ///< one per output; NaN when failed
  std::string message;         ///< why it stopped or failed
  SimulationError::Reason failure = SimulationError::Reason::kOther;  ///< what a failed run hit
};

/// Computes the outputs of runs. Immutable after construction; Run() is thread-safe.
class OutputEvaluator {
 public:
  /// Checks every output's column against the columns a run of `base` has, and that an
  /// experiment with the column is given for rmse/nrmse/r2. Throws InputError naming the output.
  OutputEvaluator(const Config& base, std::vector<OutputSpec> outputs,
                  std::shared_ptr<const Experiment> experiment);
  const std::vector<OutputSpec>& outputs() const { return outputs_; }
  std::vector<std::string> names() const;
  /// Builds a FingerSystem for `config` (which must be valid), simulates it and evaluates the
  /// outputs. A SimulationError gives status kFailed with NaN outputs; other errors propagate.
  RunOutcome Run(const Config& config) const;

 private:
  std::vector<OutputSpec> outputs_;
  std::shared_ptr<const Experiment> experiment_;
  bool needs_table_ = false;  // an output reads a column that is not q or dq
};

/// The K-th of N slices of a run plan (1-based K).
struct Shard {
  long k = 1;
  long n = 1;
  bool whole() const { return n == 1; }
};
/// Parses "K/N" with 1 <= K <= N; throws InputError naming `what` otherwise.
Shard ParseShard(const std::string& text, const std::string& what = "--shard");
/// The contiguous run indices [first, last) of a shard: first = floor((K-1) T / N),
/// last = floor(K T / N), so the N slices cover 0 .. T-1 exactly once.
std::pair<long, long> ShardRange(long total, Shard shard);

/// A table of runs: one row per run, with the varied parameter values and the outputs.
struct RunTable {
  std::string kind;                          ///< "sweep" or "sensitivity"
  std::string metadata;                      ///< key=value words that identify the plan
  long total_runs = 0;                       ///< runs in the whole plan (all shards)
  Shard shard;
  std::vector<std::string> parameter_names;  ///< config paths
  std::vector<std::string> output_names;
  std::vector<long> run;                     ///< run index of each row
  std::vector<std::vector<double>> parameters;
  std::vector<RunOutcome> outcomes;
  std::size_t rows() const { return run.size(); }
};

struct ParallelOptions {
  int threads = 0;                  ///< 0 = every core (omp_get_num_procs)
  Shard shard;
  std::function<void()> on_run;     ///< called after each run, from worker threads
};

/// The number of threads `threads` stands for (0 = every core).
int ResolveThreads(int threads);

/// Runs the plan's runs in the shard: make_config(i) builds run i's config (must be thread-safe
/// and a pure function of i) and params(i) the values recorded in its row. First every config
/// of the shard is checked with ValidateConfig; the lowest bad run is an InputError
/// "<context> run <i> (<param> = <value>, ...): <key>: <what>". Then the runs go in parallel.
/// Each run's simulation.max_steps is lowered to max(1e5, steps_per_second x its duration)
/// (steps_per_second 0: no change), so that a non-physical corner of a plan fails in a
/// fraction of a second, not after 2e7 steps; a run that fails so says it in its message.
RunTable RunPlan(const std::string& kind, const std::string& metadata, long total_runs,
                 const std::vector<std::string>& parameter_names,
                 const std::function<Config(long)>& make_config,
                 const std::function<std::vector<double>(long)>& params,
                 const OutputEvaluator& evaluator, const std::string& context,
                 const ParallelOptions& options, double steps_per_second = 0.0);

/// The step rate budget of a plan's runs: `factor` times the solver steps per simulated second
/// of the nominal config `base`; 0 if factor is 0 or the nominal run itself fails.
double PlanStepBudget(const Config& base, double factor);
/// PlanStepBudget for a plan that is nothing without its nominal run (sensitivity: every
/// sensitivity is a difference against it): the nominal run always runs (also for factor 0) and
/// its failure is a SimulationError "<context>: the nominal run (the config as given) failed, so
/// no perturbed run is tried: <why>", after one run instead of after every run of the plan.
double NominalStepBudget(const Config& base, double factor, const std::string& context);

/// The run table as CSV: a line "# tcpfinger <kind>: total_runs=<T> <metadata>", for a shard
/// a line "# shard K/N: runs <first> to <last - 1>", then the header
/// run,<parameters...>,<outputs...>,status and one row per run (numbers in shortest
/// round-trip form, NaN as "nan"). A merged set of shards is byte-identical to the whole run.
std::string RunTableCsv(const RunTable& table);

/// Reads a run-table CSV back (a whole run or a merge); throws InputError naming file and line.
RunTable ReadRunTable(const std::filesystem::path& path);

/// Joins shard CSVs: checks the first comment line (kind, total runs, plan) and the header are
/// the same in every file, that no run index appears twice and none of 0 .. T-1 is missing,
/// and returns the merged CSV (rows sorted by run index, no shard line). Throws InputError
/// naming the file and line of the problem.
std::string MergeShards(const std::vector<std::filesystem::path>& shards);

}  // namespace tcpfinger::analysis
