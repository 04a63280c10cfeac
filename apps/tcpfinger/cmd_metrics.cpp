// tcpfinger metrics: the control metrics of a [controller] run's CSV (docs/control.md).
#include <memory>
#include <string>

#include "cli.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::cli {

void AddMetrics(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "metrics",
      "Control metrics of a [controller] run's CSV: rise time, overshoot, settling time, "
      "steady-state error, IAE/ISE/ITAE, power, energy, peak temperature, time saturated");
  struct Args {
    std::string csv, json;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("result", a->csv, "Result CSV of a run with a [controller]")->required();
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

}  // namespace tcpfinger::cli
