#pragma once
// A plan's runs as a Slurm job array (docs/analysis.md, "On a Slurm cluster"): --slurm DIR writes
// DIR/run.sbatch (K shards of the plan, one per array task, each the command with --shard
// k/K), DIR/merge.sbatch (merge-shards into -o once every task finished) and DIR/submit.sh
// (both submitted, the merge after the array with afterok). Every script also runs by hand
// (SLURM_ARRAY_TASK_ID=3 bash DIR/run.sbatch), so the same plan runs without a scheduler.
#include <string>
#include <vector>

#include "cli.hpp"

namespace tcpfinger::cli {

/// The largest job array: Slurm's default MaxArraySize is 1001 (task ids 0 .. 1000).
inline constexpr int kMaxSlurmTasks = 1000;

struct SlurmArgs {
  std::string dir;                    ///< --slurm DIR: where the scripts, shards and logs go
  int tasks = 0;                      ///< --tasks K (0: min(runs, 100))
  int max_running = 0;                ///< --max-running M (0: no limit)
  std::string partition;              ///< --partition P
  std::string time;                   ///< --time HH:MM:SS (or D-HH:MM:SS)
  bool submit = false;                ///< --submit: sbatch the scripts and print the job ids
  std::vector<CLI::Option*> options;  ///< the options above but --slurm, for "needs --slurm"
  void Add(CLI::App* cmd);
  bool enabled() const { return !dir.empty(); }
  /// InputError for an option given without --slurm, or --slurm with --shard or without -o
  /// (with `csv_only`, the merge writes -o itself: a CSV).
  void Check(const char* command, bool sharded, const std::string& out, bool csv_only = true) const;
};

/// What a task runs: `command` (e.g. "sweep") with `args` (the config, its --set, --strict,
/// --seed ...; no -o, --shard, --threads), the plan's `runs` and `threads` per task.
struct SlurmPlan {
  std::string command;
  std::vector<std::string> args;
  std::string out;  ///< the merged output (-o), a CSV
  long runs = 0;
  int threads = 1;
  /// the option that names a task's shard file (sensitivity: "--runs-output")
  std::string shard_option = "-o";
  /// when not empty: merge-shards writes the run table DIR/runs.csv and the merge job then runs
  /// `command args --from-runs DIR/runs.csv finish` (sensitivity: the indices into -o, --json)
  std::vector<std::string> finish;
};

/// Writes the three scripts (all or none) and, with --submit, submits them; prints what it did
/// (the job ids with --submit) on stdout.
void WriteSlurmPlan(const SlurmArgs& slurm, const SlurmPlan& plan);

/// `s` quoted for bash: 'it'\''s'.
std::string ShellQuote(const std::string& s);

}  // namespace tcpfinger::cli
