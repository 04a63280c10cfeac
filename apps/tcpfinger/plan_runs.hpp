#pragma once
// What sensitivity and sweep share (cmd_sensitivity.cpp, cmd_sweep.cpp): their run options
// (--mat-format, --threads, --shard), the subcommand with its config arguments, a plan run with a
// progress bar and a summary of its failed and stopped runs, and the warning about plan
// parameters that cannot change a run.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/analysis/run_table.hpp"
#include "tcpfinger/errors.hpp"

namespace tcpfinger::cli {

// a plan parameter that cannot change a run (all its outputs would be equal) is most likely a
// mistake in the plan: one warning line each
void WarnUnusedParameters(const char* what, const Config& base,
                          const std::vector<std::string>& paths);

// options shared by sensitivity and sweep
struct RunArgs {
  int threads = 0;
  std::string shard;
  std::string mat_format = "5";
  void Add(CLI::App* cmd) {
    cmd->add_option("--mat-format", mat_format,
                    "MAT-file version of a .mat output: 5 (default) or 7.3 (HDF5)");
    AddThreadsOption(cmd, threads);
    cmd->add_option(
        "--shard", shard,
        "Run only the K-th of N contiguous slices of the runs, e.g. 3/8 (1-based); join the "
        "shard outputs with merge-shards");
  }
  analysis::ParallelOptions Options() const {
    analysis::ParallelOptions o;
    o.threads = threads;
    if (!shard.empty()) o.shard = analysis::ParseShard(shard);
    return o;
  }
};

// a sensitivity or sweep subcommand with its config and run options
struct PlanCommand {
  CLI::App* cmd;
  std::shared_ptr<ConfigArgs> args;
  std::shared_ptr<RunArgs> run;
};

PlanCommand AddPlanCommand(CLI::App& app, const char* name, const char* description);

// runs a plan with a progress bar and a summary of failed / stopped runs. A run fails when its
// simulation could not go on (status failed) or when any of its outputs is not a finite number
// (nan: e.g. t90 of a signal that never moves, an rmse of a run that ends before the experiment):
// both are counted and the first 5 named. When no run of the plan (or shard) succeeded there is
// no result: SimulationError (exit code 3) before any output is written (docs/analysis.md).
template <class F>
analysis::RunTable RunWithProgress(const char* label, long count, analysis::ParallelOptions options,
                                   int threads, F&& run) {
  Progress progress(label, count);
  options.on_run = [&progress]() { progress.Tick(); };
  const auto start = std::chrono::steady_clock::now();
  analysis::RunTable t = run(options);
  progress.Done();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  long failed = 0, nan_runs = 0, stopped = 0, named = 0;
  std::string first_failure;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const analysis::RunOutcome& o = t.outcomes[r];
    std::string nan_outputs;
    for (std::size_t k = 0; k < o.values.size() && k < t.output_names.size(); ++k)
      if (!std::isfinite(o.values[k]))
        nan_outputs += (nan_outputs.empty() ? "" : ", ") + t.output_names[k];
    std::string what;
    if (o.status == analysis::RunStatus::kFailed) {
      ++failed;
      what = fmt::format("failed: {}", o.message);
    } else if (!nan_outputs.empty()) {
      ++nan_runs;
      what = fmt::format(
          "failed: output(s) {} not a finite number (nan){}", nan_outputs,
          o.status == analysis::RunStatus::kStopped ? " (the run stopped: " + o.message + ")" : "");
    } else if (o.status == analysis::RunStatus::kStopped) {
      ++stopped;
      what = fmt::format("stopped: {}", o.message);
    } else {
      continue;
    }
    if (first_failure.empty() && (o.status == analysis::RunStatus::kFailed || !nan_outputs.empty()))
      first_failure = fmt::format("run {} {}", t.run[r], what);
    if (++named <= 5)
      std::fprintf(stderr, "warning: %s run %ld %s\n", label, t.run[r], what.c_str());
  }
  if (failed + nan_runs + stopped > 0)
    std::fprintf(stderr,
                 "warning: %s: %ld of %zu run(s) failed (%ld could not finish, %ld gave nan "
                 "outputs), %ld stopped "
                 "at the temperature limit\n",
                 label, failed + nan_runs, t.rows(), failed, nan_runs, stopped);
  if (const std::string hot = analysis::HotRunsWarning(t, label); !hot.empty())
    std::fprintf(stderr, "warning: %s\n", hot.c_str());
  if (t.rows() > 0 && failed + nan_runs == static_cast<long>(t.rows()))
    throw SimulationError(
        fmt::format("{}: none of the {} run(s) succeeded, so nothing is written (the first: {})",
                    label, t.rows(), first_failure));
  if (StderrIsTerminal())
    std::fprintf(stderr, "%s: %zu runs in %.2f s (%.0f runs/s) on %d threads\n", label, t.rows(), s,
                 s > 0 ? static_cast<double>(t.rows()) / s : 0.0, threads);
  return t;
}

}  // namespace tcpfinger::cli
