// tcpfinger report: one self-contained HTML report of a result (docs/visualisation.md).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "figures.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/output/provenance.hpp"
#include "tcpfinger/output/report.hpp"

namespace tcpfinger::cli {

void AddReport(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "report",
      "One self-contained HTML report of a result: summary, figures, finger animation, config");
  auto csv = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto fig = std::make_shared<FigureArgs>();
  auto keep = std::make_shared<std::string>();
  auto no_figures = std::make_shared<bool>(false);
  auto samples = std::make_shared<std::size_t>(2000);
  cmd->add_option("result", *csv, "Result CSV (from tcpfinger simulate)")->required();
  cmd->add_option("-o,--output", *out, "Output HTML file")->required();
  cmd->add_option("--figures", *keep, "Keep the figure files (PNG, SVG, .dat, .gp) in this folder");
  cmd->add_flag("--no-figures", *no_figures, "No figures (gnuplot not needed)");
  cmd->add_option("--max-samples", *samples, "Rows embedded for the animation slider")
      ->check(IntegerIn(1, 10000000))
      ->capture_default_str();
  fig->Add(cmd);
  cmd->callback([&action, csv, out, fig, keep, no_figures, samples]() {
    action = [csv, out, fig, keep, no_figures, samples]() {
      std::vector<FileUse> outputs{{*out, "-o"}};
      if (!keep->empty() && !*no_figures) {
        PlotOptions po;
        po.only = fig->only;
        for (const auto& f : PlotFiles(*keep, po)) outputs.push_back({f, "--figures"});
      }
      CheckOutputs("report", ResultInputs(*csv, fig->experiment), outputs);
      WarnRecordMismatch(*csv, "the report names");
      ReportOptions o;
      o.plot = fig->Options();
      o.figures = !*no_figures;
      o.figures_dir = *keep;
      o.max_samples = *samples;
      const CsvTable table = CsvTable::Read(*csv);
      // a controlled run: its control metrics (docs/control.md, "Metrics")
      if (table.Has("ref") && table.Has("y") && table.Has("u") && table.Has("e"))
        o.tables.push_back({"control-metrics", "Control",
                            analysis::ControlMetricsRows(analysis::ComputeControlMetrics(
                                table, RecordedOutputBounds(*csv, "report")))});
      WriteReport(table, LoadProvenance(*csv), *out, o);
      std::fprintf(stderr, "report: %s\n", out->c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
