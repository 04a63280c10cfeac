#pragma once
// What the figure commands share (cmd_plot.cpp, cmd_report.cpp, cmd_animate.cpp): the
// measured-data and figure options, the files a figure command reads, the warning about a run
// record that did not make the CSV, and the list of the figures written.
#include <filesystem>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/plot.hpp"

namespace tcpfinger::cli {

// the measured-data and figure options shared by plot and report
struct FigureArgs {
  std::string experiment;
  std::string time_column = "t";     ///< --time-column (alias --exp-time)
  std::vector<std::string> columns;  ///< --column (alias --exp-column)
  std::string angle_unit = "rad";
  CLI::Option* angle_unit_option = nullptr;  // given or not: not given, the header's unit, else rad
  bool strict = false;
  int width = 1000;
  int height = 650;
  std::size_t max_points = 10000;
  std::vector<std::string> only;

  void Add(CLI::App* cmd);
  /// The plot options, with the experiment read and checked (InputError for a bad one).
  PlotOptions Options() const;
};

/// "plot: N figures in DIR: ..." on stderr, and each figure's gnuplot messages as a warning.
void PrintFigures(const std::vector<PlotFigure>& figures, const std::filesystem::path& dir,
                  const PlotOptions& o);

/// The files a figure command reads: the result CSV, its run record and the experiment.
std::vector<FileUse> ResultInputs(const std::string& csv, const std::string& experiment);

/// A run record beside the result that is not the one written with it (docs/output.md): a
/// warning, since the figures, animation or report (`what`) would name a config that did not make
/// the CSV.
void WarnRecordMismatch(const std::string& csv, const std::string& what);

}  // namespace tcpfinger::cli
