// tcpfinger fit: identify config parameters from measured experiments (docs/fit.md).
#include <fmt/format.h>

#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/mat_outputs.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::cli {

namespace {

struct FitArgs {
  ConfigArgs config;
  std::string output;
  std::string report;
  std::string residuals;
  std::string mat_format = "5";
  int starts = 0;    // 0 = from the [fit] table
  int threads = -1;  // -1 = from the [fit] table
  std::uint64_t seed = 0;
  CLI::Option* seed_option = nullptr;
  bool quiet = false;
};

// why a --set cannot reach the fit's simulations: replaced by [fit] rtol/atol, by a fitted
// parameter's start, by every experiment's own input or `set`, or without effect in every
// experiment's config
std::optional<std::string> UnseenByFit(const analysis::FitProblem& pb, const std::string& key,
                                       double value) {
  // a key of the [fit] table itself (fit.max_iterations) sets the fit, not its models
  if (IsAnalysisPath(key))
    return key.rfind("fit", 0) == 0 && (key.size() == 3 || key[3] == '.' || key[3] == '[')
               ? std::nullopt
               : std::optional<std::string>("the fit does not read that table");
  if (key == "simulation.rtol" || key == "simulation.atol")
    return "the fit's simulations use [fit] rtol and atol";
  if (!IsNumericConfigPath(key)) return UnusedConfigValue(pb.base, key);  // a choice, flag, name
  for (const auto& p : pb.parameters)
    if (ConfigPathsOverlap(p.name, key) && p.start != value)
      return fmt::format("it is the fitted parameter {}, which starts at {}", p.name,
                         FormatNumber(p.start));
  bool replaced = true, unused_everywhere = true;
  std::optional<std::string> unused;
  for (const auto& e : pb.experiments) {
    if (GetConfigValue(e.config, key) == value) replaced = false;
    const auto u = UnusedConfigValue(e.config, key);
    if (!u)
      unused_everywhere = false;
    else if (!unused)
      unused = u;
  }
  if (replaced) return "every [[fit.experiment]] replaces it (its own input or set)";
  if (unused_everywhere) return unused;
  return std::nullopt;
}

}  // namespace

void AddFit(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "fit",
      "Fit config parameters to measured experiments (the config's [fit] table; docs/fit.md)");
  auto a = std::make_shared<FitArgs>();
  a->config.Add(cmd);
  cmd->add_option("-o,--output", a->output,
                  "Write the fitted config (a complete TOML that simulate runs)");
  cmd->add_option("--report", a->report,
                  "Write a JSON report: values, standard errors, intervals, "
                  "covariance, correlations, costs, warnings (a MATLAB MAT-file if it "
                  "ends in .mat)");
  cmd->add_option("--mat-format", a->mat_format,
                  "MAT-file version of a .mat report: 5 (default) or 7.3 (HDF5)");
  cmd->add_option("--residuals", a->residuals,
                  "Write measured vs simulated signals as CSV "
                  "(experiment,signal,unit,t,measured,simulated,residual)");
  cmd->add_option(
         "--starts", a->starts,
         fmt::format("Number of starts, 1 to {} (overrides fit.starts)", analysis::kMaxStarts))
      ->check(IntegerIn(1, analysis::kMaxStarts));
  AddThreadsOption(cmd, a->threads, "fit.threads");
  a->seed_option =
      cmd->add_option("--seed", a->seed,
                      "Seed of the random starts (overrides fit.seed), as sweep's --seed")
          ->check(IntegerIn(0, std::numeric_limits<long>::max()));
  cmd->add_flag("-q,--quiet", a->quiet, "Print no summary table");
  cmd->callback([&action, a]() {
    action = [a]() {
      CheckInputFile(a->config.path, "config file");
      const MatFormat mat_format = ParseMatFormat(a->mat_format, "--mat-format");
      analysis::FitProblem problem =
          analysis::LoadFitProblem(a->config.path, a->config.Overrides());
      a->config.CheckPlausible(problem.base);
      WarnMeasured(problem.warnings, a->config.strict);
      // no output may overwrite an input (the config, an experiment's measured CSV, an input
      // CSV) or another output: checked before the fit
      std::vector<FileUse> inputs;
      analysis::AddFitInputs(inputs, a->config.path, problem);
      CheckOutputs("fit", inputs,
                   {{a->output, "-o"}, {a->report, "--report"}, {a->residuals, "--residuals"}});
      a->config.WarnUnused(
          [&](const std::string& key, double value) { return UnseenByFit(problem, key, value); });
      if (a->starts > 0) problem.options.starts = a->starts;
      if (a->threads >= 0) problem.options.threads = a->threads;
      if (a->seed_option->count() > 0) problem.options.seed = static_cast<unsigned long>(a->seed);
      const bool tty = StderrIsTerminal();
      analysis::FitCallback progress;
      if (tty) {
        progress = [](const analysis::FitIteration& it) {
          std::fprintf(stderr, "\rfit: start %d/%d, iteration %3d: cost %.6e, |gradient| %.3e   ",
                       it.start + 1, it.starts, it.iteration, it.cost, it.gradient_max_norm);
          std::fflush(stderr);
        };
      }
      const analysis::FitResult result = analysis::Fit(problem, progress);
      if (tty) std::fprintf(stderr, "\n");
      const std::string command = CommandLine();
      // -o, --report and --residuals: all new or all as they were (docs/output.md)
      OutputSet outputs;
      if (!a->output.empty())
        outputs.Add(a->output, analysis::FittedConfigToml(problem, result, command));
      if (!a->report.empty()) {
        if (IsMatPath(a->report))
          analysis::WriteFitReportMat(outputs, a->report, problem, result, command, mat_format);
        else
          outputs.Add(a->report, analysis::FitReportJson(problem, result, command));
      }
      if (!a->residuals.empty())
        outputs.Add(a->residuals, analysis::FitResidualsCsv(problem, result));
      outputs.Commit();
      if (!a->quiet) WriteStdout(analysis::FitSummary(problem, result));
      for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
