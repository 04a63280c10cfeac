#pragma once
/// @file plan.hpp
/// The parallel run plan under `tcpfinger sensitivity` and `tcpfinger sweep`: many runs in
/// parallel with OpenMP, one shard of them at a time.
///
/// Determinism: run i of a plan depends only on its index (the caller's make_config(i) must be
/// a pure function of i), every run builds its own FingerSystem, and results are stored by
/// index, so the table is the same bit for bit whatever the thread count or the sharding.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "tcpfinger/analysis/metrics.hpp"
#include "tcpfinger/analysis/run_table.hpp"
#include "tcpfinger/params/plan_table.hpp"

namespace tcpfinger::analysis {

/// The contiguous run indices [first, last) of a shard: first = floor((K-1) T / N),
/// last = floor(K T / N), so the N slices cover 0 .. T-1 exactly once.
std::pair<long, long> ShardRange(long total, Shard shard);

// the most worker threads (params/plan_table.hpp, where the [fit] and [tune] tables' threads
// keys are declared)
using tcpfinger::kMaxThreads;

struct ParallelOptions {
  int threads = 0;  ///< 0 = every core (omp_get_num_procs); at most kMaxThreads
  Shard shard;
  std::function<void()> on_run;  ///< called after each run, from worker threads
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

}  // namespace tcpfinger::analysis
