// The files a config reads (params/config_files.hpp).
#include "tcpfinger/params/config_files.hpp"

namespace tcpfinger {

void AddConfigInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                     const Config& config, const std::string& role) {
  inputs.push_back({config_path, role});
  auto csv = [&](const Profile& p, const char* what) {
    if (p.kind == ProfileKind::kCsv && !p.file_resolved.empty())
      inputs.push_back({p.file_resolved, what, "(of " + config_path.string() + ")"});
  };
  for (int a = 0; a < config.num_actuators(); ++a) {
    csv(config.actuators[static_cast<std::size_t>(a)].input.profile,
        a == 0 ? "the input CSV" : "an actuator's input CSV");
  }
  if (config.controller.enabled()) {
    csv(config.controller.reference.profile, "the controller's reference CSV");
    if (config.controller.has_feedforward)
      csv(config.controller.feedforward.profile, "the controller's feedforward CSV");
  }
}

}  // namespace tcpfinger
