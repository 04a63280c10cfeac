// tcpfinger sweep: the [sweep] table of a config (docs/analysis.md).
#include <fmt/format.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "plan_runs.hpp"
#include "slurm.hpp"
#include "tcpfinger/analysis/mat_outputs.hpp"
#include "tcpfinger/analysis/sweep.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/mat.hpp"

namespace tcpfinger::cli {

using namespace tcpfinger::analysis;

void AddSweep(CLI::App& app, Action& action) {
  const auto [cmd, args, run] =
      AddPlanCommand(app, "sweep",
                     "Run a grid, random or Latin-hypercube sweep ([sweep] table of the config); "
                     "one CSV row per run");
  auto out = std::make_shared<std::string>();
  auto seed = std::make_shared<std::uint64_t>(0);
  cmd->add_option("-o,--output", *out,
                  "Output CSV (default: standard output), or a MATLAB MAT-file if it ends in .mat");
  CLI::Option* seed_option =
      cmd->add_option("--seed", *seed, "Seed for method random / lhs (overrides sweep.seed)")
          ->check(IntegerIn(0, std::numeric_limits<std::uint64_t>::max()));
  auto slurm = std::make_shared<SlurmArgs>();
  slurm->Add(cmd);
  cmd->callback([&action, args, run, out, seed, seed_option, slurm]() {
    action = [args, run, out, seed, seed_option, slurm]() {
      slurm->Check("sweep", !run->shard.empty(), *out);
      const MatFormat mat_format = ParseMatFormat(run->mat_format, "--mat-format");
      const Config base = args->Load();
      args->WarnUnused(base);
      SweepSpec spec = MakeSweepSpec(base);
      WarnMeasured(spec.warnings, args->strict);
      std::vector<std::string> paths;
      for (const auto& sp : spec.parameters) paths.push_back(sp.path);
      WarnUnusedParameters("sweep", base, paths);
      std::vector<FileUse> inputs;
      AddSweepInputs(inputs, args->path, base, spec);
      CheckOutputs("sweep", inputs, {{*out, "-o"}});
      if (seed_option->count() > 0) {
        if (spec.method == SweepMethod::kGrid)
          throw InputError(
              "--seed: does not apply to sweep.method = \"grid\" (a grid has no random samples)");
        spec.seed = *seed;
      }
      const ParallelOptions options = run->Options();
      const SweepDesign design(spec);
      if (slurm->enabled()) {
        // each task: this command with the same config, overrides and seed, on one shard
        SlurmPlan plan;
        plan.command = "sweep";
        plan.args = {args->path};
        plan.out = *out;
        plan.runs = static_cast<long>(design.size());
        plan.threads = run->threads > 0 ? run->threads : 1;
        for (const std::string& s : args->sets) plan.args.insert(plan.args.end(), {"--set", s});
        if (args->strict) plan.args.push_back("--strict");
        if (seed_option->count() > 0)
          plan.args.insert(plan.args.end(), {"--seed", std::to_string(*seed)});
        WriteSlurmPlan(*slurm, plan);
        return 0;
      }
      const auto [first, last] = ShardRange(design.size(), options.shard);
      const RunTable t = RunWithProgress(
          "sweep", last - first, options, ResolveThreads(options.threads),
          [&](const ParallelOptions& opt) { return RunSweep(base, spec, opt, args->path); });
      if (out->empty())
        WriteStdout(RunTableCsv(t));
      else if (IsMatPath(*out))
        WriteRunTableMat(*out, t, mat_format);
      else
        WriteFileAtomic(*out, RunTableCsv(t));
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
