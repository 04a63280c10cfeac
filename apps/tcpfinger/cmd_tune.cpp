// tcpfinger tune: controller gains by NLopt or by the SIMC / Ziegler-Nichols rules
// (docs/control.md, "Tuning").
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "../../src/io/json.hpp"
#include "cli.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/analysis/tune.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::cli {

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
      "the source, as resolved, is in the comments below, not in this config)\n# command: "
      "{}\n# source config: {}\n",
      kVersion, EscapeControl(CommandLine()), EscapeControl(args.path));
  Config tuning = spec.base;
  tuning.tune = spec;  // the table as it ran: starts and references resolved
  const std::string table = AnalysisTableToml(tuning, "tune");
  OutputSet outputs;  // -o and --report: both new or both as they were
  outputs.Add(out, toml + Commented(text) + "# the [tune] table it ran, as resolved:\n" +
                       Commented(table) + "\n" + ToToml(r.tuned));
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
    j += fmt::format("  \"tune_table\": {},\n", JsonString(table));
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
    int threads = 0;
  };
  auto args = std::make_shared<ConfigArgs>();
  args->reads_table = "tune";
  auto a = std::make_shared<Args>();
  args->Add(cmd);
  cmd->add_option("-o,--output", a->out, "Write the config with the tuned gains (TOML)")
      ->required();
  cmd->add_option("--report,--json", a->report,
                  "Write the model or search, gains and metrics as JSON (--json: the same, as "
                  "compare's, metrics' and sensitivity's)");
  cmd->add_option("--method", a->method,
                  "optimize: minimise the [tune] table's cost (the default when the config has "
                  "one); simc: the SIMC PI rules (the default otherwise); zn: the "
                  "Ziegler-Nichols PID rules")
      ->check(CLI::IsMember({"optimize", "simc", "zn"}));
  AddThreadsOption(cmd, a->threads, "tune.threads; optimize only");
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
      const bool has_tune = config.tune.given;
      const std::string method = a->method.empty() ? (has_tune ? "optimize" : "simc") : a->method;
      if (method == "optimize") {
        for (const char* o : {"--tau-c", "--step", "--step-duration"})
          if (cmd->count(o) > 0)
            throw InputError(
                fmt::format("tune: {} applies to --method simc or zn, not to the "
                            "optimiser",
                            o));
        analysis::TuneSpec spec = analysis::MakeTuneSpec(config);
        if (cmd->count("--threads") > 0) spec.threads = a->threads;
        for (const analysis::TuneReference& ref : spec.references)
          if (ref.reference.profile.kind == ProfileKind::kCsv)
            inputs.push_back({ref.reference.profile.file_resolved, "a [[tune.reference]] CSV",
                              "(of " + args->path + ")"});
        CheckOutputs("tune", inputs, {{a->out, "-o"}, {a->report, "--report"}});
        return TuneByOptimiser(*args, spec, a->out, a->report);
      }
      CheckOutputs("tune", inputs, {{a->out, "-o"}, {a->report, "--report"}});
      if (cmd->count("--threads") > 0)
        throw InputError(
            fmt::format("tune: --threads applies to --method optimize, not {} (one run)", method));
      if (method == "zn" && cmd->count("--tau-c") > 0)
        throw InputError("tune: --tau-c applies to --method simc, not zn");
      std::optional<double> tau_c, step;
      if (cmd->count("--tau-c") > 0) tau_c = a->tau_c;
      if (cmd->count("--step") > 0) step = a->step;
      return TuneByRule(*args, config, method, tau_c, step, a->step_duration, a->out, a->report);
    };
  });
}

}  // namespace tcpfinger::cli
