// tcpfinger compare / sensitivity / sweep / merge-shards (docs/analysis.md).
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "cli.hpp"
#include "tcpfinger/analysis/compare.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/analysis/mat_outputs.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/analysis/sweep.hpp"
#include "tcpfinger/analysis/tune.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/json.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/results/table.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::cli {

namespace {

using namespace tcpfinger::analysis;

// a plan parameter that cannot change a run (all its outputs would be equal) is most likely a
// mistake in the plan: one warning line each
void WarnUnusedParameters(const char* what, const Config& base,
                          const std::vector<std::string>& paths) {
  for (const auto& p : paths)
    if (const auto why = UnusedConfigValue(base, p))
      std::fprintf(stderr, "warning: %s parameter %s has no effect: %s\n", what, p.c_str(),
                   why->c_str());
}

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
  ParallelOptions Options() const {
    ParallelOptions o;
    o.threads = threads;
    if (!shard.empty()) o.shard = ParseShard(shard);
    return o;
  }
};

// a sensitivity or sweep subcommand with its config and run options
struct PlanCommand {
  CLI::App* cmd;
  std::shared_ptr<ConfigArgs> args;
  std::shared_ptr<RunArgs> run;
};

PlanCommand AddPlanCommand(CLI::App& app, const char* name, const char* description) {
  PlanCommand p{app.add_subcommand(name, description), std::make_shared<ConfigArgs>(),
                std::make_shared<RunArgs>()};
  p.args->Add(p.cmd);
  p.run->Add(p.cmd);
  return p;
}

// runs a plan with a progress bar and a summary of failed / stopped runs. A run fails when its
// simulation could not go on (status failed) or when any of its outputs is not a finite number
// (nan: e.g. t90 of a signal that never moves, an rmse of a run that ends before the experiment):
// both are counted and the first 5 named. When no run of the plan (or shard) succeeded there is
// no result: SimulationError (exit code 3) before any output is written (docs/analysis.md).
template <class F>
RunTable RunWithProgress(const char* label, long count, ParallelOptions options, int threads,
                         F&& run) {
  Progress progress(label, count);
  options.on_run = [&progress]() { progress.Tick(); };
  const auto start = std::chrono::steady_clock::now();
  RunTable t = run(options);
  progress.Done();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  long failed = 0, nan_runs = 0, stopped = 0, named = 0;
  std::string first_failure;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const RunOutcome& o = t.outcomes[r];
    std::string nan_outputs;
    for (std::size_t k = 0; k < o.values.size() && k < t.output_names.size(); ++k)
      if (!std::isfinite(o.values[k]))
        nan_outputs += (nan_outputs.empty() ? "" : ", ") + t.output_names[k];
    std::string what;
    if (o.status == RunStatus::kFailed) {
      ++failed;
      what = fmt::format("failed: {}", o.message);
    } else if (!nan_outputs.empty()) {
      ++nan_runs;
      what = fmt::format(
          "failed: output(s) {} not a finite number (nan){}", nan_outputs,
          o.status == RunStatus::kStopped ? " (the run stopped: " + o.message + ")" : "");
    } else if (o.status == RunStatus::kStopped) {
      ++stopped;
      what = fmt::format("stopped: {}", o.message);
    } else {
      continue;
    }
    if (first_failure.empty() && (o.status == RunStatus::kFailed || !nan_outputs.empty()))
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
  if (const std::string hot = HotRunsWarning(t, label); !hot.empty())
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

}  // namespace

void AddCompare(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "compare",
      "Compare a simulated CSV with a measured one: RMSE, NRMSE, max error, R^2, Pearson r, "
      "peak and time-to-peak errors per signal on a common time grid");
  struct Args {
    std::string sim, measured, angle_unit, time_column = "t", out, json;
    bool strict = false;
    std::vector<std::string> signals, columns;
    double dt = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("simulated", a->sim, "Simulated CSV (tcpfinger simulate output; time column t)")
      ->required();
  cmd->add_option("measured", a->measured,
                  "Measured CSV with a time column and columns named as the simulated ones")
      ->required();
  cmd->add_option("--signals", a->signals,
                  "Columns to compare, e.g. --signals q1,q2,q3 (default: every "
                  "measured column the simulated CSV also has)")
      ->delimiter(',');
  cmd->add_option("--angle-unit", a->angle_unit,
                  "Unit of q1..q3 (dq1..dq3 per s) in the measured CSV: rad | deg; "
                  "with deg, angle metrics are reported in deg (default: the "
                  "header's unit, 'q1 [deg]', else rad)");
  cmd->add_flag(
      "--strict", a->strict,
      "Refuse measured angles that look like degrees when no unit is given (exit code 2)");
  cmd->add_option("--time-column", a->time_column, "Time column of the measured CSV (s)");
  cmd->add_option(
      "--column", a->columns,
      "Map a simulated column to a measured one, e.g. --column q1=mcp_deg (repeatable; unlisted "
      "columns match by name)");
  cmd->add_option("--dt", a->dt,
                  "Common grid step in s (default 0: the measured times inside the overlap)")
      ->check(FiniteNumber());
  cmd->add_option("-o,--output", a->out, "Write the metrics as CSV");
  cmd->add_option("--json", a->json, "Write the metrics as JSON");
  cmd->callback([&action, a]() {
    action = [a]() {
      CompareOptions o;
      o.signals = a->signals;
      o.measured_time_column = a->time_column;
      if (!a->angle_unit.empty())
        o.measured_angle_unit = ParseAngleUnit(a->angle_unit, "--angle-unit");
      if (!(a->dt >= 0)) throw InputError(fmt::format("--dt {}: expected a step >= 0 s", a->dt));
      o.dt = a->dt;
      o.units = RecordedColumnUnits(a->sim, "compare");
      for (const auto& m : a->columns) {
        const auto eq = m.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
          throw InputError(fmt::format("--column {}: expected SIMULATED=MEASURED, e.g. q1=mcp_deg",
                                       QuoteValue(m)));
        if (!o.columns.emplace(m.substr(0, eq), m.substr(eq + 1)).second)
          throw InputError(fmt::format("--column {}: column '{}' is mapped twice", QuoteValue(m),
                                       m.substr(0, eq)));
      }
      CheckOutputs("compare", {{a->sim, "the simulated CSV"}, {a->measured, "the measured CSV"}},
                   {{a->out, "-o"}, {a->json, "--json"}});
      const CsvTable sim = CsvTable::Read(a->sim);
      const CsvTable meas = CsvTable::Read(a->measured);
      const Comparison c = Compare(sim, meas, o);
      WarnMeasured(c.warnings, a->strict);
      WriteStdout(ComparisonText(c));
      OutputSet outputs;  // -o and --json: both new or both as they were
      if (!a->out.empty()) outputs.Add(a->out, ComparisonCsv(c));
      if (!a->json.empty()) outputs.Add(a->json, ComparisonJson(c));
      outputs.Commit();
      return 0;
    };
  });
}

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
      const SensitivitySpec spec = ReadSensitivitySpec(args->path, base);
      WarnMeasured(spec.warnings, args->strict);
      WarnUnusedParameters("sensitivity", base, spec.parameters);
      std::vector<FileUse> inputs;
      AddConfigInputs(inputs, args->path, base);
      inputs.push_back({spec.experiment, "the experiment file", "(sensitivity.experiment)"});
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
  cmd->callback([&action, args, run, out, seed, seed_option]() {
    action = [args, run, out, seed, seed_option]() {
      const MatFormat mat_format = ParseMatFormat(run->mat_format, "--mat-format");
      const Config base = args->Load();
      args->WarnUnused(base);
      SweepSpec spec = ReadSweepSpec(args->path, base);
      WarnMeasured(spec.warnings, args->strict);
      std::vector<std::string> paths;
      for (const auto& sp : spec.parameters) paths.push_back(sp.path);
      WarnUnusedParameters("sweep", base, paths);
      std::vector<FileUse> inputs;
      AddConfigInputs(inputs, args->path, base);
      inputs.push_back({spec.experiment, "the experiment file", "(sweep.experiment)"});
      CheckOutputs("sweep", inputs, {{*out, "-o"}});
      if (seed_option->count() > 0) {
        if (spec.method == SweepMethod::kGrid)
          throw InputError(
              "--seed: does not apply to sweep.method = \"grid\" (a grid has no random samples)");
        spec.seed = *seed;
      }
      const ParallelOptions options = run->Options();
      const SweepDesign design(spec);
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

void AddMetrics(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "metrics",
      "Control metrics of a [controller] run's CSV: rise time, overshoot, settling time, "
      "steady-state error, IAE/ISE/ITAE, power, energy, peak temperature, time saturated");
  struct Args {
    std::string csv, json;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("RESULT", a->csv, "The CSV of a run with a [controller]")->required();
  cmd->add_option("--json", a->json, "Write the metrics as JSON");
  cmd->callback([&action, a]() {
    action = [a]() {
      CheckOutputs("metrics", {{a->csv, "the result CSV"}}, {{a->json, "--json"}});
      const CsvTable r = CsvTable::Read(a->csv);
      const auto bounds = RecordedOutputBounds(a->csv, "metrics");
      const analysis::ControlMetrics m = analysis::ComputeControlMetrics(r, bounds);
      WriteStdout(analysis::ControlMetricsText(m));
      if (!a->json.empty()) WriteFileAtomic(a->json, analysis::ControlMetricsJson(m));
      return 0;
    };
  });
}

namespace {

std::string MetricsLine(const analysis::ControlMetrics& m) {
  auto v = [](double x) { return std::isfinite(x) ? fmt::format("{:.4g}", x) : std::string("-"); };
  return fmt::format("IAE {}, ISE {}, overshoot {} %, settling {} s, peak T {} deg C", v(m.iae),
                     v(m.ise), v(m.overshoot), v(m.settling_time), v(m.peak_temperature));
}

// "# " before every line of `text`
std::string Commented(const std::string& text) {
  std::string out;
  for (std::size_t at = 0; at < text.size();) {
    const auto nl = text.find('\n', at);
    out += "# " + text.substr(at, nl == std::string::npos ? std::string::npos : nl - at) + "\n";
    at = nl == std::string::npos ? text.size() : nl + 1;
  }
  return out;
}

std::string MetricsJsonField(const analysis::ControlMetrics& m) {
  std::string j = analysis::ControlMetricsJson(m);
  j.pop_back();  // the final newline
  return j;
}

// the rules: simc or zn, from an open-loop step test
int TuneByRule(const ConfigArgs& args, const Config& config, const std::string& method,
               std::optional<double> tau_c, std::optional<double> step, double step_duration,
               const std::string& out, const std::string& report) {
  const analysis::RuleTuning s = method == "zn"
                                     ? analysis::TuneZieglerNichols(config, step, step_duration)
                                     : analysis::TuneSimc(config, tau_c, step, step_duration);
  Config tuned = config;
  tuned.controller.kp = s.kp;
  tuned.controller.ki = s.ki;
  tuned.controller.kd = s.kd;
  tuned.controller.derivative_filter = s.derivative_filter;
  ValidateConfig(tuned, args.path + " (tuned)");
  const analysis::ControlMetrics before = analysis::ClosedLoopMetrics(config, args.path);
  const analysis::ControlMetrics after = analysis::ClosedLoopMetrics(tuned, out);
  std::string text = s.summary;
  text += fmt::format("  closed loop with the config's gains: {}\n", MetricsLine(before));
  text += fmt::format("  closed loop with the tuned gains:    {}\n", MetricsLine(after));
  WriteStdout(text);
  const std::string toml = fmt::format(
      "# written by tcpfinger {}: controller gains from `tcpfinger tune --method {}`\n"
      "# command: {}\n# source config: {}\n",
      kVersion, method, EscapeControl(CommandLine()), EscapeControl(args.path));
  OutputSet outputs;  // -o and --report: both new or both as they were
  outputs.Add(out, toml + Commented(s.summary) + "\n" + ToToml(tuned));
  if (!report.empty()) {
    const analysis::StepModel& m = s.model;
    std::string j = "{\n";
    j += fmt::format("  \"method\": {},\n  \"source\": {},\n", JsonString(method),
                     JsonString(args.path));
    j += fmt::format(
        "  \"model\": {{\"u_step\": {}, \"gain\": {}, \"time_constant_s\": {}, "
        "\"dead_time_s\": {}, \"t28_s\": {}, \"t63_s\": {}}},\n",
        JsonNumber(m.u_step), JsonNumber(m.gain), JsonNumber(m.time_constant),
        JsonNumber(m.dead_time), JsonNumber(m.t28), JsonNumber(m.t63));
    j += fmt::format(
        "  \"tau_c_s\": {},\n  \"kp\": {},\n  \"ki\": {},\n  \"kd\": {},\n  "
        "\"derivative_filter_s\": {},\n",
        JsonNumber(s.tau_c), JsonNumber(s.kp), JsonNumber(s.ki), JsonNumber(s.kd),
        JsonNumber(s.derivative_filter));
    j += "  \"before\": " + MetricsJsonField(before);
    j += ",\n  \"after\": " + MetricsJsonField(after);
    j += "\n}\n";
    outputs.Add(report, j);
  }
  outputs.Commit();
  return 0;
}

// the optimiser of the [tune] table
int TuneByOptimiser(const ConfigArgs& args, const analysis::TuneSpec& spec, const std::string& out,
                    const std::string& report) {
  const auto t0 = std::chrono::steady_clock::now();
  analysis::TuneResult r;
  {
    Progress progress("tune", spec.max_evaluations);
    r = analysis::TuneOptimize(spec, [&](int, double, double) { progress.Tick(); });
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const char* cost_name = spec.cost == analysis::TuneCost::kIse    ? "ISE"
                          : spec.cost == analysis::TuneCost::kItae ? "ITAE"
                                                                   : "IAE";
  // (the seconds only on the terminal: the written config is the same for the same spec)
  std::string text =
      fmt::format("tune: NLopt {} on the {} over {} reference(s), {} evaluations ({})\n",
                  spec.algorithm, cost_name, spec.references.size(), r.evaluations, r.stop_reason);
  text += fmt::format("  cost: {:.6g} at the start, {:.6g} tuned (1 = the start's {}", r.start.cost,
                      r.best.cost, cost_name);
  if (std::isfinite(spec.overshoot_limit) || std::isfinite(spec.temperature_limit) ||
      spec.energy_weight > 0)
    text += ", plus penalties";
  text += ")\n";
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const analysis::TuneParameter& p = spec.parameters[i];
    const double v = r.best.values[i];
    text += fmt::format("  {:<18} {:.6g} -> {:.6g}   (bounds [{}, {}]{})\n", p.name, p.start, v,
                        FormatNumber(p.min), FormatNumber(p.max),
                        v == p.min || v == p.max ? "; at its bound" : "");
  }
  bool limits_met = true;
  for (std::size_t i = 0; i < spec.references.size(); ++i) {
    const analysis::ControlMetrics& a = r.start.metrics[i];
    const analysis::ControlMetrics& b = r.best.metrics[i];
    text += fmt::format("  {}:\n    start: {}\n    tuned: {}\n", spec.references[i].name,
                        MetricsLine(a), MetricsLine(b));
    if (std::isfinite(spec.overshoot_limit) && std::isfinite(b.overshoot) &&
        b.overshoot > spec.overshoot_limit) {
      limits_met = false;
      text += fmt::format("    overshoot {:.4g} % is above tune.overshoot_limit = {} %\n",
                          b.overshoot, FormatNumber(spec.overshoot_limit));
    }
    if (std::isfinite(spec.temperature_limit) && std::isfinite(b.peak_temperature) &&
        b.peak_temperature > spec.temperature_limit) {
      limits_met = false;
      text += fmt::format(
          "    peak temperature {:.4g} deg C is above tune.temperature_limit = "
          "{} deg C\n",
          b.peak_temperature, FormatNumber(spec.temperature_limit));
    }
  }
  for (const std::string& note : r.notes) std::fprintf(stderr, "warning: %s\n", note.c_str());
  WriteStdout(text + fmt::format("  ({:.1f} s)\n", seconds));
  const std::string toml = fmt::format(
      "# written by tcpfinger {}: controller gains from `tcpfinger tune` (the [tune] table of "
      "the source, which is not copied here)\n# command: {}\n# source config: {}\n",
      kVersion, EscapeControl(CommandLine()), EscapeControl(args.path));
  OutputSet outputs;  // -o and --report: both new or both as they were
  outputs.Add(out, toml + Commented(text) + "\n" + ToToml(r.tuned));
  if (!report.empty()) {
    std::string j = "{\n";
    j += fmt::format(
        "  \"method\": \"optimize\",\n  \"source\": {},\n  \"algorithm\": {},\n  \"cost\": {},\n",
        JsonString(args.path), JsonString(spec.algorithm), JsonString(cost_name));
    j += fmt::format(
        "  \"evaluations\": {},\n  \"seconds\": {},\n  \"stop_reason\": {},\n  "
        "\"limits_met\": {},\n",
        r.evaluations, JsonNumber(seconds), JsonString(r.stop_reason),
        limits_met ? "true" : "false");
    j += fmt::format("  \"cost_start\": {},\n  \"cost_tuned\": {},\n", JsonNumber(r.start.cost),
                     JsonNumber(r.best.cost));
    j += "  \"notes\": [";
    for (std::size_t i = 0; i < r.notes.size(); ++i) j += (i ? ", " : "") + JsonString(r.notes[i]);
    j += "],\n";
    j += "  \"parameters\": [";
    for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
      const analysis::TuneParameter& p = spec.parameters[i];
      j += fmt::format(
          "{}\n    {{\"name\": {}, \"start\": {}, \"min\": {}, \"max\": {}, \"tuned\": {}}}",
          i ? "," : "", JsonString(p.name), JsonNumber(p.start), JsonNumber(p.min),
          JsonNumber(p.max), JsonNumber(r.best.values[i]));
    }
    j += "\n  ],\n  \"references\": [";
    for (std::size_t i = 0; i < spec.references.size(); ++i) {
      j +=
          fmt::format("{}\n    {{\"name\": {}, \"duration_s\": {},\n     \"start\": ", i ? "," : "",
                      JsonString(spec.references[i].name), JsonNumber(spec.references[i].duration));
      j += MetricsJsonField(r.start.metrics[i]);
      j += ",\n     \"tuned\": " + MetricsJsonField(r.best.metrics[i]) + "}";
    }
    j += "\n  ],\n  \"history\": [";
    for (std::size_t i = 0; i < r.history.size(); ++i)
      j += (i ? ", " : "") + JsonNumber(r.history[i]);
    j += "]\n}\n";
    outputs.Add(report, j);
  }
  outputs.Commit();
  return 0;
}

}  // namespace

void AddTune(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "tune",
      "Gains for a [controller] from the model: NLopt minimising the closed-loop cost of the "
      "[tune] table, or the SIMC or Ziegler-Nichols rules from an open-loop step test "
      "(docs/control.md, \"Tuning\")");
  struct Args {
    std::string method, out, report;
    double tau_c = 0.0, step = 0.0, step_duration = 60.0;
  };
  auto args = std::make_shared<ConfigArgs>();
  auto a = std::make_shared<Args>();
  args->Add(cmd);
  cmd->add_option("-o,--output", a->out, "Write the config with the tuned gains (TOML)")
      ->required();
  cmd->add_option("--report", a->report, "Write the model or search, gains and metrics as JSON");
  cmd->add_option("--method", a->method,
                  "optimize: minimise the [tune] table's cost (the default when the config has "
                  "one); simc: the SIMC PI rules (the default otherwise); zn: the "
                  "Ziegler-Nichols PID rules")
      ->check(CLI::IsMember({"optimize", "simc", "zn"}));
  cmd->add_option("--tau-c", a->tau_c,
                  "simc: the closed-loop time constant tau_c, s (default: theta, at least tau / 4)")
      ->check(FiniteNumber());
  cmd->add_option("--step", a->step,
                  "simc, zn: the open-loop test's step of the output (default: the middle of "
                  "[output_min, output_max])")
      ->check(FiniteNumber());
  cmd->add_option("--step-duration", a->step_duration,
                  "simc, zn: how long the open-loop test runs, s (it must settle)")
      ->check(FiniteNumber());
  cmd->callback([&action, args, a, cmd]() {
    action = [args, a, cmd]() {
      const Config config = args->Load();
      args->WarnUnused(config);
      std::vector<FileUse> inputs;
      AddConfigInputs(inputs, args->path, config);
      const bool has_tune = analysis::HasTuneTable(args->path);
      const std::string method = a->method.empty() ? (has_tune ? "optimize" : "simc") : a->method;
      if (method == "optimize") {
        for (const char* o : {"--tau-c", "--step", "--step-duration"})
          if (cmd->count(o) > 0)
            throw InputError(
                fmt::format("tune: {} applies to --method simc or zn, not to the "
                            "optimiser",
                            o));
        const analysis::TuneSpec spec = analysis::LoadTuneSpec(args->path, config);
        for (const analysis::TuneReference& ref : spec.references)
          if (ref.reference.profile.kind == ProfileKind::kCsv)
            inputs.push_back({ref.reference.profile.file_resolved, "a [[tune.reference]] CSV",
                              "(of " + args->path + ")"});
        CheckOutputs("tune", inputs, {{a->out, "-o"}, {a->report, "--report"}});
        return TuneByOptimiser(*args, spec, a->out, a->report);
      }
      CheckOutputs("tune", inputs, {{a->out, "-o"}, {a->report, "--report"}});
      if (method == "zn" && cmd->count("--tau-c") > 0)
        throw InputError("tune: --tau-c applies to --method simc, not zn");
      std::optional<double> tau_c, step;
      if (cmd->count("--tau-c") > 0) tau_c = a->tau_c;
      if (cmd->count("--step") > 0) step = a->step;
      return TuneByRule(*args, config, method, tau_c, step, a->step_duration, a->out, a->report);
    };
  });
}

void AddMergeShards(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "merge-shards",
      "Join the CSVs of sweep --shard (or sensitivity --shard --runs-output) runs into one, "
      "checking that every run is there once");
  auto files = std::make_shared<std::vector<std::string>>();
  cmd->add_option("files", *files,
                  "OUT.csv SHARD1.csv SHARD2.csv ... (the first file is the output)")
      ->required();
  cmd->callback([&action, files]() {
    action = [files]() {
      if (files->size() < 2)
        throw InputError(
            "merge-shards: expected OUT.csv and at least one SHARD.csv (the first file is the "
            "output)");
      const std::filesystem::path out = files->front();
      std::vector<std::filesystem::path> shards(files->begin() + 1, files->end());
      std::vector<FileUse> inputs;
      for (const auto& s : shards) {
        CheckInputFile(s, "shard (CSV)");
        inputs.push_back({s, "the shard", "(the first file is the output)"});
      }
      CheckOutputs("merge-shards", inputs, {{out, "the output"}});
      WriteFileAtomic(out, MergeShards(shards));
      if (StderrIsTerminal())
        std::fprintf(stderr, "merged %zu shard(s) into %s\n", shards.size(), out.c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
