// tcpfinger simulate / batch: run configs, write CSV and a run record.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>

#include "cli.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/model/muscle_geometry.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/mat.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

namespace {

struct RunOutput {
  std::string csv;
  Table table;
  SimulationResult result;
};

RunOutput RunConfig(const Config& config) {
  FingerSystem system(config);
  RunOutput out;
  out.result = Simulate(system, config);
  out.table = MakeTable(system, out.result);
  out.csv = ToCsv(out.table);
  return out;
}

void Report(const std::string& what, const SimulationResult& r, bool stats) {
  for (const auto& w : r.warnings)
    std::fprintf(stderr, "warning: %s: %s\n", what.c_str(), w.c_str());
  if (stats)
    std::fprintf(stderr, "%s: %ld steps, %ld rhs evaluations, %ld rejected, %ld segments\n",
                 what.c_str(), r.stats.steps, r.stats.rhs_evals, r.stats.rejected,
                 r.stats.segments);
}

// writes OUT (a CSV, or a MAT-file when it ends in .mat) and OUT's run record (OUT with
// .config.toml) as one set: both new or both as they were (io/files.hpp OutputSet); a device or
// FIFO (/dev/null, a pipe) gets no run record beside it. The record of OUT.csv holds the CSV's
// SHA-256 (docs/output.md): a SIGKILL between the two renames leaves a pair that `simulate
// OUT.config.toml` tells apart (CheckRecordCsv)
void WriteOutputs(const std::filesystem::path& out, const Config& config, const RunOutput& r,
                  MatFormat mat_format = MatFormat::kV5) {
  const bool in_place = IsInPlaceOutput(out);
  const bool csv_beside = !IsMatPath(out) && out.extension() == ".csv";
  const std::string record = RunRecord(
      config, CommandLine(), csv_beside ? std::optional<std::string_view>(r.csv) : std::nullopt,
      r.result.warnings);
  OutputSet outputs;
  if (IsMatPath(out))
    WriteMatTable(outputs, out, r.table, record, mat_format);
  else
    outputs.Add(out, r.csv);
  if (!in_place) outputs.Add(RunRecordPath(out), record);
  outputs.Commit();
}

// -o OUT and its run record
void AddCsvOutputs(std::vector<FileUse>& outputs, const std::string& out, const std::string& role) {
  if (out.empty()) return;
  outputs.push_back({out, role});
  if (!IsInPlaceOutput(out))
    outputs.push_back(
        {RunRecordPath(out), "the run record", fmt::format("(beside {} {})", role, out)});
}

// a config that is a run record REC.config.toml whose REC.csv is not the CSV it was written with
// (docs/output.md): a warning, with --strict an error (exit 2), before any work
void CheckRecordCsv(const std::string& config_path, bool strict) {
  std::optional<std::string> mismatch = RecordCsvMismatch(config_path);
  if (!mismatch) return;
  *mismatch += ": running this record does not reproduce that CSV";
  if (strict) throw InputError(*mismatch + " (--strict)");
  std::fprintf(stderr, "warning: %s\n", EscapeControl(*mismatch).c_str());
}

int StopCode(const SimulationResult& r, const std::string& what) {
  if (!r.stopped_early) return 0;
  std::fprintf(stderr, "error: %s: run stopped: %s\n", what.c_str(), r.stop_reason.c_str());
  return 3;
}

}  // namespace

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
      AddCsvOutputs(outputs, *out, "-o");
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

void AddMuscle(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("muscle",
                                 "Print the thermal muscle's lumped values (derived from its "
                                 "geometry, or as given) with units "
                                 "and formulas, and its time constant");
  auto args = std::make_shared<ConfigArgs>();
  args->Add(cmd);
  cmd->callback([&action, args]() {
    action = [args]() {
      const Config config = args->Load();
      args->WarnUnused(config);
      // every actuator's thermal muscle ([[actuator]] tables: each by its name)
      std::string out;
      for (int a = 0; a < config.num_actuators(); ++a) {
        const ActuatorParams act = ActuatorOf(config, a);
        if (act.muscle.model != MuscleKind::kThermal) continue;
        const char* how = act.muscle.parameters == MuscleParameters::kGeometry
                              ? "derived from its geometry"
                              : "as given (parameters = \"lumped\")";
        const std::string whose =
            config.actuator_form() ? fmt::format(", actuator {} (actuator[{}])", act.name, a) : "";
        out += fmt::format("{}thermal muscle of {}{}, {}:\n{}", out.empty() ? "" : "\n", args->path,
                           whose, how, DescribeDerivedMuscle(act.muscle, "  "));
      }
      if (out.empty())
        throw InputError(fmt::format(
            "{}: {}muscle.model: expected a thermal muscle (tcpfinger muscle describes it), "
            "got {}",
            args->path, config.actuator_form() ? "actuator[0]." : "",
            config.muscle.model == MuscleKind::kNone
                ? std::string("no [muscle] table")
                : fmt::format("\"{}\"", MuscleKindName(config.muscle.model))));
      WriteStdout(out);
      return 0;
    };
  });
}

void AddModelDiff(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "model-diff",
      "Run a config with the full and the paper model and report how far apart they are");
  auto args = std::make_shared<ConfigArgs>();
  auto out = std::make_shared<std::string>();
  args->Add(cmd);
  cmd->add_option("-o,--output", *out, "CSV with t, q1..q3 of both models and their difference");
  cmd->callback([&action, args, out]() {
    action = [args, out]() {
      Config config = args->Load();
      args->WarnUnused(config);
      std::vector<FileUse> inputs;
      AddConfigInputs(inputs, args->path, config);
      CheckOutputs("model-diff", inputs, {{*out, "-o"}});
      config.finger.model = ModelKind::kFull;
      const FingerSystem full_sys(config);
      const SimulationResult full = Simulate(full_sys, config);
      config.finger.model = ModelKind::kPaper;
      const FingerSystem paper_sys(config);
      const SimulationResult paper = Simulate(paper_sys, config);
      const std::size_t n = std::min(full.t.size(), paper.t.size());
      std::string csv =
          "t,q1_full,q2_full,q3_full,q1_paper,q2_paper,q3_paper,q1_diff,q2_diff,q3_diff\n";
      double worst[3] = {0, 0, 0}, when[3] = {0, 0, 0}, sumsq[3] = {0, 0, 0};
      for (std::size_t i = 0; i < n; ++i) {
        csv += FormatNumber(full.t[i]);
        for (int j = 0; j < 3; ++j) csv += "," + FormatNumber(full.x[i][j]);
        for (int j = 0; j < 3; ++j) csv += "," + FormatNumber(paper.x[i][j]);
        for (int j = 0; j < 3; ++j) {
          const double d = paper.x[i][j] - full.x[i][j];
          csv += "," + FormatNumber(d);
          sumsq[j] += d * d;
          if (std::abs(d) > worst[j]) {
            worst[j] = std::abs(d);
            when[j] = full.t[i];
          }
        }
        csv += "\n";
      }
      std::printf("paper model (diag D, no Coriolis) minus full model, %zu samples:\n", n);
      std::printf("  joint  max |Δq| (rad)  max |Δq| (deg)  at t (s)  RMS Δq (deg)\n");
      const char* names[3] = {"MCP", "PIP", "DIP"};
      for (int j = 0; j < 3; ++j)
        std::printf("  %-5s  %14.6g  %14.6g  %8.4f  %9.4g\n", names[j], worst[j],
                    worst[j] * 180.0 / std::numbers::pi, when[j],
                    std::sqrt(sumsq[j] / static_cast<double>(n)) * 180.0 / std::numbers::pi);
      if (!out->empty()) WriteFileAtomic(*out, csv);
      return 0;
    };
  });
}

void AddBatch(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "batch", "Run several configs (e.g. the three power levels) and write DIR/<name>.csv each");
  auto configs = std::make_shared<std::vector<std::string>>();
  auto dir = std::make_shared<std::string>(".");
  auto strict = std::make_shared<bool>(false);
  cmd->add_option("configs", *configs, "Config files")->required();
  cmd->add_flag("--strict", *strict,
                "Refuse implausible values (likely unit mistakes) and a run record whose CSV "
                "beside it is not the "
                "one it was written with, instead of warning (exit code 2)");
  cmd->add_option("-d,--dir", *dir, "Output folder (created if missing)");
  cmd->callback([&action, configs, dir, strict]() {
    action = [configs, dir, strict]() {
      if (dir->empty())
        throw InputError("batch -d '': expected a folder name (without -d: the current folder)");
      CheckFolderCanBeCreated(*dir, "output folder");
      // load everything first: a bad config fails the batch before any run
      std::vector<Config> loaded;
      std::vector<std::filesystem::path> outputs;
      std::vector<FileUse> inputs, uses;
      for (const auto& c : *configs) {
        CheckInputFile(c, "config file");
        loaded.push_back(LoadConfig(c));
        WarnImplausible(c, loaded.back(), *strict);
        CheckRecordCsv(c, *strict);
        AddConfigInputs(inputs, c, loaded.back());
        outputs.push_back(std::filesystem::path(*dir) /
                          (std::filesystem::path(c).stem().string() + ".csv"));
        for (std::size_t j = 0; j + 1 < outputs.size(); ++j)
          if (outputs[j] == outputs.back())
            throw InputError(fmt::format(
                "batch: {} and {} would both write {}: give the configs different names",
                (*configs)[j], c, outputs.back().string()));
        AddCsvOutputs(uses, outputs.back().string(), "the output of " + c);
      }
      CheckOutputs("batch", inputs, uses);
      // the folder is made when the first run's outputs are written: a batch that fails before
      // leaves none behind
      CreatedFolders folder;
      Progress progress("batch", static_cast<long>(loaded.size()));
      int code = 0;
      for (std::size_t i = 0; i < loaded.size(); ++i) {
        RunOutput r;
        try {
          r = RunConfig(loaded[i]);
        } catch (const SimulationError& e) {
          throw SimulationError(fmt::format("{}: {}", (*configs)[i], e.what()));
        }
        Report((*configs)[i], r.result, false);
        const auto& out = outputs[i];
        if (i == 0) folder.Create(*dir, "output folder");
        WriteOutputs(out, loaded[i], r);
        folder.Keep();
        if (!StderrIsTerminal())
          std::fprintf(stderr, "%s -> %s\n", (*configs)[i].c_str(), out.c_str());
        code = std::max(code, StopCode(r.result, (*configs)[i]));
        progress.Tick();
      }
      progress.Done();
      return code;
    };
  });
}

}  // namespace tcpfinger::cli
