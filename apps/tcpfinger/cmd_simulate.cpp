// tcpfinger simulate: run a config, write its CSV (or MAT-file) and run record.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "run_outputs.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/mat.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

void AddSimulate(CLI::App& app, Action& action) {
  auto* cmd =
      app.add_subcommand("simulate", "Run one simulation from a TOML config and write a CSV");
  auto args = std::make_shared<ConfigArgs>();
  auto out = std::make_shared<std::string>();
  auto stats = std::make_shared<bool>(false);
  args->Add(cmd);
  cmd->get_option("--strict")
      ->description(
          "Refuse implausible values (likely unit mistakes: mm for m, g for kg, deg for rad) and a "
          "run record "
          "whose CSV beside it is not the one it was written with, instead of warning (exit code "
          "2)");
  cmd->add_option("-o,--output", *out,
                  "Output CSV (default: standard output), or a MATLAB MAT-file if it "
                  "ends in .mat; a run record OUT.config.toml is written beside it");
  auto mat_format = std::make_shared<std::string>("5");
  cmd->add_option("--mat-format", *mat_format,
                  "MAT-file version of a .mat output: 5 (default) or 7.3 (HDF5)");
  cmd->add_flag("--stats", *stats, "Print solver statistics to stderr");
  auto model = std::make_shared<std::string>();
  auto solver = std::make_shared<std::string>();
  cmd->add_option("--model", *model, "Override finger.model")
      ->check(CLI::IsMember(NamesOf(kModelKindNames)));
  cmd->add_option("--solver", *solver, "Override simulation.solver")
      ->check(CLI::IsMember(NamesOf(kSolverNames)));
  auto plot_dir = std::make_shared<std::string>();
  cmd->add_option("--plot", *plot_dir,
                  "Also make the figures of `tcpfinger plot` in DIR (after the CSV is "
                  "written; a plot failure keeps the CSV and exits 2)");
  cmd->callback([&action, args, out, stats, model, solver, plot_dir, mat_format]() {
    action = [args, out, stats, model, solver, plot_dir, mat_format]() {
      const MatFormat format = ParseMatFormat(*mat_format, "--mat-format");
      Config config = args->Load();
      CheckRecordCsv(args->path, args->strict);
      if (!model->empty()) config.finger.model = *ValueIn(kModelKindNames, *model);
      if (!solver->empty()) config.simulation.solver = *ValueIn(kSolverNames, *solver);
      // the checks depend on the solver and model (e.g. rk4's step count): check the overridden
      // config
      if (!model->empty() || !solver->empty())
        ValidateConfig(config, args->path + " (after --model/--solver)");
      args->WarnUnused(config);
      // no output may overwrite an input: checked before the run
      std::vector<FileUse> inputs, outputs;
      AddConfigInputs(inputs, args->path, config);
      AddRunOutputs(outputs, *out, "-o");
      if (!plot_dir->empty())
        for (const auto& f : PlotFiles(*plot_dir, PlotOptions())) outputs.push_back({f, "--plot"});
      CheckOutputs("simulate", inputs, outputs);
      RunOutput r = RunConfig(config);
      Report(args->path, r.result, *stats);
      if (*stats && config.controller.enabled())
        std::fputs(analysis::ControlMetricsText(
                       analysis::ComputeControlMetrics(
                           analysis::ControlSeriesOf(r.table, out->empty() ? args->path : *out),
                           {{config.controller.output_min, config.controller.output_max}}))
                       .c_str(),
                   stderr);
      if (out->empty()) {
        WriteStdout(r.csv);
      } else {
        WriteOutputs(*out, config, r, format);
      }
      const int code = StopCode(r.result, args->path);
      if (plot_dir->empty()) return code;
      const int plot_code =
          PlotAfterSimulate(r.csv, *out, RunRecord(config, CommandLine()), *plot_dir);
      return code != 0 ? code : plot_code;
    };
  });
}

}  // namespace tcpfinger::cli
