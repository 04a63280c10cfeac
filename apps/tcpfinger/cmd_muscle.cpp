// tcpfinger muscle: the thermal muscle's lumped values, derived or given (docs/muscle.md).
#include <fmt/format.h>

#include <memory>
#include <string>

#include "cli.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/muscle_geometry.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::cli {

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
        const ActuatorParams& act = config.actuators[static_cast<std::size_t>(a)];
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
            config.actuators[0].muscle.model == MuscleKind::kNone
                ? std::string("no [muscle] table")
                : fmt::format("\"{}\"", MuscleKindName(config.actuators[0].muscle.model))));
      WriteStdout(out);
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
