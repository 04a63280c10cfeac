// tcpfinger export-mjcf: the configured finger as a MuJoCo model (docs/mujoco.md).
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/export/mjcf.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::cli {

void AddExportMjcf(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("export-mjcf",
                                 "Write the configured finger as a MuJoCo model (MJCF XML); say on "
                                 "stderr what it cannot carry");
  auto args = std::make_shared<ConfigArgs>();
  auto out = std::make_shared<std::string>();
  auto ctrl_csv = std::make_shared<std::string>();
  auto timestep = std::make_shared<double>(0.0);
  auto integrator = std::make_shared<std::string>(MjcfIntegratorName(MjcfOptions().integrator));
  auto no_geoms = std::make_shared<bool>(false);
  args->Add(cmd);
  cmd->add_option("-o,--output", *out, "Output MJCF file (default: standard output)");
  cmd->add_option(
      "--ctrl-csv", *ctrl_csv,
      "Also simulate the config with tcpfinger and write its tendon force as a control sequence "
      "(CSV t,ctrl in s, N) to replay into the motor, e.g. for a thermal muscle");
  CLI::Option* timestep_opt =
      cmd->add_option("--timestep", *timestep,
                      "MuJoCo's timestep, s (default: simulation.step, 1e-4 s unless set)");
  cmd->add_option("--integrator", *integrator,
                  "MuJoCo's integrator (RK4 treats damping as tcpfinger does)")
      ->check(CLI::IsMember(NamesOf(kMjcfIntegratorNames)));
  cmd->add_flag("--no-geoms", *no_geoms, "Leave out the visual capsules and the fingertip site");
  cmd->callback([&action, args, out, ctrl_csv, timestep, timestep_opt, integrator, no_geoms]() {
    const bool timestep_given = timestep_opt->count() > 0;
    action = [args, out, ctrl_csv, timestep, timestep_given, integrator, no_geoms]() {
      if (timestep_given && !(*timestep > 0.0 && std::isfinite(*timestep)))
        throw InputError(fmt::format("--timestep {}: expected a positive number of seconds",
                                     FormatNumber(*timestep)));
      const Config config = args->Load();
      // no output may overwrite an input (the config, its [input] and controller CSVs) or the
      // other output: checked before any work, as every command does (io/files.hpp)
      std::vector<FileUse> inputs;
      AddConfigInputs(inputs, args->path, config);
      CheckOutputs("export-mjcf", inputs, {{*out, "-o"}, {*ctrl_csv, "--ctrl-csv"}});
      // a --set without effect on what is written: the model holds no solver settings, only
      // simulation.step (its timestep unless --timestep); the recorded run uses them all
      const bool recording = !ctrl_csv->empty();
      args->WarnUnused([&](const std::string& key, double) -> std::optional<std::string> {
        if (key == "simulation.step")  // the MuJoCo timestep, whatever the solver
          return timestep_given ? std::optional<std::string>("--timestep sets the MuJoCo timestep")
                                : std::nullopt;
        if (!recording && key.rfind("simulation.", 0) == 0)
          return std::string(
              "the MuJoCo model holds no tcpfinger solver setting (the run of --ctrl-csv does)");
        return UnusedConfigValue(config, key);
      });
      MjcfOptions options;
      options.timestep = *timestep;
      options.integrator = *ValueIn(kMjcfIntegratorNames, *integrator);
      options.visual_geoms = !*no_geoms;
      options.command = CommandLine();
      options.ctrl_csv = *ctrl_csv;
      std::vector<std::string> notes;
      const std::string xml = ExportMjcf(config, options, &notes);
      // the recorded force first: a run that cannot go on (exit code 3) leaves no model behind
      int code = 0;
      if (!ctrl_csv->empty()) {
        const RecordedControl rec = RecordControl(config);
        for (const auto& w : rec.warnings)
          std::fprintf(stderr, "warning: %s: %s\n", args->path.c_str(), w.c_str());
        WriteFileAtomic(*ctrl_csv, rec.Csv());
        if (rec.stopped_early) {
          std::fprintf(stderr, "error: %s: run stopped: %s\n", args->path.c_str(),
                       rec.stop_reason.c_str());
          code = 3;
        }
      }
      for (const std::string& n : notes) std::fprintf(stderr, "%s\n", n.c_str());
      if (out->empty())
        WriteStdout(xml);
      else
        WriteFileAtomic(*out, xml);
      return code;
    };
  });
}

}  // namespace tcpfinger::cli
