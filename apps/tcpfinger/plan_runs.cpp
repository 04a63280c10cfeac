// What sensitivity and sweep share (plan_runs.hpp).
#include "plan_runs.hpp"

namespace tcpfinger::cli {

// a plan parameter that cannot change a run (all its outputs would be equal) is most likely a
// mistake in the plan: one warning line each
void WarnUnusedParameters(const char* what, const Config& base,
                          const std::vector<std::string>& paths) {
  for (const auto& p : paths)
    if (const auto why = UnusedConfigValue(base, p))
      std::fprintf(stderr, "warning: %s parameter %s has no effect: %s\n", what, p.c_str(),
                   why->c_str());
}

PlanCommand AddPlanCommand(CLI::App& app, const char* name, const char* description) {
  PlanCommand p{app.add_subcommand(name, description), std::make_shared<ConfigArgs>(),
                std::make_shared<RunArgs>()};
  p.args->reads_table = name;  // [sweep] or [sensitivity]
  p.args->Add(p.cmd);
  p.run->Add(p.cmd);
  return p;
}

}  // namespace tcpfinger::cli
