// tcpfinger sensitivity: the [sensitivity] table of a config (docs/analysis.md).
#include <fmt/format.h>

#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "plan_runs.hpp"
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
      "One-at-a-time sensitivity of outputs to parameters ([sensitivity] table of the config)");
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
  cmd->callback([&action, args, run, o]() {
    action = [args, run, o]() {
      const MatFormat mat_format = ParseMatFormat(run->mat_format, "--mat-format");
      const Config base = args->Load();
      args->WarnUnused(base);
      const SensitivitySpec spec = MakeSensitivitySpec(base);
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
        if (!o->from_runs.empty() || !run->shard.empty() || !o->runs_out.empty())
          throw InputError(
              "sensitivity.derivatives = \"sensitivities\": one run, no run table: --from-runs, "
              "--shard and --runs-output go with derivatives = \"differences\"");
        s = ExactSensitivities(base, spec);
        percent = 0.0;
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
