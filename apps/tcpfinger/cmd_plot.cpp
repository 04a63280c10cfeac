// tcpfinger plot: figures of a result CSV, made headless with gnuplot
// (docs/visualisation.md).
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "figures.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/output/provenance.hpp"

namespace tcpfinger::cli {

void AddPlot(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("plot",
                                 "Figures of a result CSV (PNG and SVG via gnuplot, headless), "
                                 "with their data and editable scripts");
  auto csv = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto fig = std::make_shared<FigureArgs>();
  auto format = std::make_shared<std::string>("png,svg");
  cmd->add_option("result", *csv, "Result CSV (from tcpfinger simulate)")->required();
  cmd->add_option("-o,--output", *dir, "Output folder (created if missing)")->required();
  cmd->add_option("--format", *format, "png, svg or png,svg")
      ->check(CLI::Validator(
          [](std::string& v) {
            return v == "png" || v == "svg" || v == "png,svg" || v == "svg,png"
                       ? std::string()
                       : "expected png, svg or png,svg, got '" + v + "'";
          },
          "png|svg|png,svg"))
      ->capture_default_str();
  fig->Add(cmd);
  cmd->callback([&action, csv, dir, fig, format]() {
    action = [csv, dir, fig, format]() {
      PlotOptions o;
      o.only = fig->only;
      std::vector<FileUse> outputs;
      for (const auto& f : PlotFiles(*dir, o)) outputs.push_back({f, "-o"});
      CheckOutputs("plot", ResultInputs(*csv, fig->experiment), outputs);
      WarnRecordMismatch(*csv, "the figures name");
      o = fig->Options();
      o.png = format->find("png") != std::string::npos;
      o.svg = format->find("svg") != std::string::npos;
      const CsvTable table = CsvTable::Read(*csv);
      const auto figures = WritePlots(table, LoadProvenance(*csv), *dir, o);
      PrintFigures(figures, *dir, o);
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
