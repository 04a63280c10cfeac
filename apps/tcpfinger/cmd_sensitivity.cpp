// tcpfinger sensitivity: the [sensitivity] table of a config (docs/analysis.md).
#include <fmt/format.h>

#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "plan_runs.hpp"
#include "slurm.hpp"
#include "tcpfinger/analysis/mat_outputs.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/mat.hpp"

namespace tcpfinger::cli {

using namespace tcpfinger::analysis;

void AddSensitivity(CLI::App& app, Action& action) {
  const auto [cmd, args, run] = AddPlanCommand(
      app, "sensitivity",
      "Sensitivity of outputs to parameters ([sensitivity] table of the config): one at a "
      "time, Sobol indices or Morris effects");
  struct Out {
    std::string out, json, runs_out, from_runs;
  };
  auto o = std::make_shared<Out>();
  cmd->add_option("-o,--output", o->out,
                  "Write the ranked sensitivities as CSV (a MATLAB MAT-file if it ends in .mat)");
  cmd->add_option("--json", o->json, "Write the ranked sensitivities as JSON");
  cmd->add_option("--runs-output", o->runs_out,
                  "Write the table of runs (needed with --shard; merge shards with merge-shards)");
  cmd->add_option("--from-runs", o->from_runs,
                  "Compute the sensitivities from a merged run table instead of running");
  auto seed = std::make_shared<std::uint64_t>(0);
  CLI::Option* seed_option =
      cmd->add_option("--seed", *seed,
                      "Seed for method sobol / morris (overrides sensitivity.seed)")
          ->check(IntegerIn(0, std::numeric_limits<std::uint64_t>::max()));
  auto slurm = std::make_shared<SlurmArgs>();
  slurm->Add(cmd);
  cmd->callback([&action, args, run, o, seed, seed_option, slurm]() {
    action = [args, run, o, seed, seed_option, slurm]() {
      slurm->Check("sensitivity", !run->shard.empty(), o->out, false);
      if (slurm->enabled() && (!o->from_runs.empty() || !o->runs_out.empty()))
        throw InputError(
            "sensitivity: --slurm runs the plan: no --from-runs or --runs-output (the merged run "
            "table is DIR/runs.csv)");
      const MatFormat mat_format = ParseMatFormat(run->mat_format, "--mat-format");
      const Config base = args->Load();
      args->WarnUnused(base);
      SensitivitySpec spec = MakeSensitivitySpec(base);
      const bool global = spec.method != SensitivityMethod::kOat;
      if (seed_option->count() > 0) {
        if (!global)
          throw InputError(
              "--seed: does not apply to sensitivity.method = \"oat\" (it has no random "
              "samples)");
        spec.seed = *seed;
      }
      WarnMeasured(spec.warnings, args->strict);
      WarnUnusedParameters("sensitivity", base, spec.parameters);
      std::vector<FileUse> inputs;
      AddSensitivityInputs(inputs, args->path, base, spec);
      inputs.push_back({o->from_runs, "--from-runs"});
      CheckOutputs("sensitivity", inputs,
                   {{o->out, "-o"}, {o->json, "--json"}, {o->runs_out, "--runs-output"}});
      const ParallelOptions options = run->Options();
      if (!o->from_runs.empty() && (!run->shard.empty() || !o->runs_out.empty()))
        throw InputError(
            "--from-runs: does not go with --shard or --runs-output (it runs nothing)");
      std::vector<SensitivityEntry> s;
      double percent = spec.percent;  // 0 in the outputs: exact derivatives
      if (spec.exact) {
        if (!o->from_runs.empty() || !run->shard.empty() || !o->runs_out.empty() ||
            slurm->enabled())
          throw InputError(
              "sensitivity.derivatives = \"sensitivities\": one run, no run table: --from-runs, "
              "--shard, --runs-output and --slurm go with derivatives = \"differences\"");
        s = ExactSensitivities(base, spec);
        percent = 0.0;
      }
      if (slurm->enabled()) {
        // each task: this command with the same config, overrides and seed, on one shard; the
        // merge job computes the indices from the merged runs into -o (and --json)
        SlurmPlan plan;
        plan.command = "sensitivity";
        plan.args = {args->path};
        plan.out = o->out;
        plan.runs = SensitivityRunCount(spec);
        plan.threads = run->threads > 0 ? run->threads : 1;
        for (const std::string& x : args->sets) plan.args.insert(plan.args.end(), {"--set", x});
        if (args->strict) plan.args.push_back("--strict");
        if (seed_option->count() > 0)
          plan.args.insert(plan.args.end(), {"--seed", std::to_string(*seed)});
        plan.shard_option = "--runs-output";
        plan.finish = {"-o", o->out};
        if (!o->json.empty()) plan.finish.insert(plan.finish.end(), {"--json", o->json});
        if (IsMatPath(o->out))
          plan.finish.insert(plan.finish.end(), {"--mat-format", run->mat_format});
        WriteSlurmPlan(*slurm, plan);
        return 0;
      }
      RunTable runs;
      OutputSet outputs;  // --runs-output, -o and --json: all new or all as they were
      if (spec.exact) {
      } else if (!o->from_runs.empty()) {
        CheckInputFile(o->from_runs, "run table (CSV)");
        runs = ReadRunTable(o->from_runs);
      } else {
        if (!options.shard.whole() && o->runs_out.empty())
          throw InputError(
              "--shard: needs --runs-output FILE (a shard gives runs, not sensitivities)");
        if (!options.shard.whole() && (!o->out.empty() || !o->json.empty()))
          throw InputError(
              "--shard: -o and --json need every run: merge the shards with merge-shards, then "
              "run sensitivity --from-runs MERGED.csv");
        const auto [first, last] = ShardRange(SensitivityRunCount(spec), options.shard);
        runs = RunWithProgress("sensitivity", last - first, options,
                               ResolveThreads(options.threads), [&](const ParallelOptions& opt) {
                                 return RunSensitivityPlan(base, spec, opt, args->path);
                               });
        if (!o->runs_out.empty()) outputs.Add(o->runs_out, RunTableCsv(runs));
        if (!options.shard.whole()) {
          outputs.Commit();
          return 0;
        }
      }
      if (global) {
        const GlobalSensitivity g = GlobalSensitivities(base, spec, runs);
        for (const std::string& w : g.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
        WriteStdout(GlobalSensitivityText(g));
        if (!o->out.empty()) {
          if (IsMatPath(o->out))
            WriteGlobalSensitivityMat(outputs, o->out, g, mat_format);
          else
            outputs.Add(o->out, GlobalSensitivityCsv(g));
        }
        if (!o->json.empty()) outputs.Add(o->json, GlobalSensitivityJson(g));
        outputs.Commit();
        return 0;
      }
      if (!spec.exact) s = Sensitivities(base, spec, runs);
      WriteStdout(SensitivityText(s, percent));
      if (!o->out.empty()) {
        if (IsMatPath(o->out))
          WriteSensitivityMat(outputs, o->out, s, percent, mat_format);
        else
          outputs.Add(o->out, SensitivityCsv(s, percent));
      }
      if (!o->json.empty()) outputs.Add(o->json, SensitivityJson(s, percent));
      outputs.Commit();
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
