// tcpfinger model-diff: a config run with the full and the paper model, and how far apart.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger::cli {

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

}  // namespace tcpfinger::cli
