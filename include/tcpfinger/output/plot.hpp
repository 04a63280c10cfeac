#pragma once
/// @file plot.hpp
/// Figures of a result CSV made with gnuplot, headless: for each figure DIR/<name>.dat (the
/// data, a subset of the CSV's rows in plotting units), DIR/<name>.gp (an editable gnuplot
/// script: restyle it and run `gnuplot <name>.gp` in DIR), DIR/<name>.png (pngcairo),
/// DIR/<name>.svg and DIR/<name>.ranges (the data and axis ranges gnuplot itself saw).
/// Every PNG and SVG records the program version and the run record (provenance.hpp).

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/measured.hpp"
#include "tcpfinger/output/provenance.hpp"

namespace tcpfinger {

/// Measured data drawn as points over the simulated curves (read and checked by
/// io/measured.hpp's LoadExperiment, as every other command reads measured data).
struct ExperimentOverlay {
  CsvTable table;
  std::string time_column = "t";  ///< s
  /// result column -> experiment column, e.g. {"q1", "mcp_deg"}; a result column that is not
  /// listed is matched by its own name when the experiment has it.
  std::map<std::string, std::string> columns;
  /// unit of the angle columns q1..q3 (and of dq1..dq3, per second); other columns are SI as
  /// in the result CSV (F in N, T in deg C, P in W, ...).
  AngleUnit angle_unit = AngleUnit::kRad;
};

struct PlotOptions {
  int width = 1000;  ///< px (PNG) or user units (SVG)
  int height = 650;
  bool png = true;
  bool svg = true;
  /// Rows kept per figure (0: all). Beyond it the rows are thinned in buckets that keep
  /// each bucket's first row and each curve's minimum and maximum, so no peak is lost.
  std::size_t max_points = 10000;
  std::vector<std::string> only;  ///< figure names to make; empty: every figure that applies
  std::optional<ExperimentOverlay> experiment;
};

/// One curve of a figure: where it is in the .dat file.
struct PlotCurve {
  std::string column;  ///< the result (or experiment) column it comes from
  std::string title;   ///< legend text (gnuplot enhanced text)
  bool measured = false;
  int block = 0;     ///< gnuplot `index` in the .dat: 0 simulation, 1 measured, 2.. poses
  int x_column = 1;  ///< 1-based columns in that block
  int y_column = 2;
  bool y2 = false;     ///< drawn against the right axis
  double scale = 1.0;  ///< .dat value = scale * CSV value
};

struct PlotFigure {
  std::string name;  ///< angles, velocities, torques, muscle, control, path, energy
  std::string title, xlabel, ylabel, y2label;
  std::filesystem::path dat, gp, png, svg, ranges;
  std::vector<PlotCurve> curves;
  std::size_t rows_kept = 0;  ///< simulation rows written to the .dat
  /// Axis ranges set in the script: the time axis spans the data's times exactly; value axes
  /// are the data range plus 5 % of it each side (a flat curve: +-5 % of its value, +-1 at
  /// zero); the path figure's x and y (mm, MCP joint at the origin included) are both padded
  /// and drawn with equal scales.
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0, y2_min = 0, y2_max = 0;
  bool has_y2 = false;
  std::string messages;  ///< anything gnuplot printed (warnings)
};

/// All figure names, in order.
const std::vector<std::string>& PlotFigureNames();

/// The actuators of a result with several ([[actuator]] tables): the names of its
/// slack_<name> columns, in column order; empty for a result with one actuator.
std::vector<std::string> ActuatorNames(const CsvTable& result);

/// The first actuator's column `base` ("F", "T", "P"): `base` itself with one actuator, else
/// base_<first actuator's name>.
std::string FirstActuatorColumn(const CsvTable& result, const std::string& base);

/// Writes the figures that apply to `result` (by its columns) into `dir` and runs gnuplot on
/// each. The set is made in a scratch folder beside `dir` and moved into `dir` (created then)
/// only when every figure is done (StagedFolder): a failure or a signal leaves `dir` as it was.
/// Throws ToolError if gnuplot is missing (package gnuplot-nox) or fails, InputError for bad
/// columns or options, and for a value beyond 1e300 in a figure's unit (gnuplot's own arithmetic
/// overflows near 1e308).
std::vector<PlotFigure> WritePlots(const CsvTable& result, const Provenance& provenance,
                                   const std::filesystem::path& dir, const PlotOptions& options);

/// The files WritePlots(..., dir, options) may write: NAME.dat, .gp, .png, .svg and .ranges of
/// each wanted figure (for the check that no output overwrites an input).
std::vector<std::filesystem::path> PlotFiles(const std::filesystem::path& dir,
                                             const PlotOptions& options);

/// The row indices kept when thinning n rows of `columns` to at most max_points (see
/// PlotOptions::max_points); always includes the first and the last row.
std::vector<std::size_t> ThinRows(const std::vector<std::vector<double>>& columns, std::size_t n,
                                  std::size_t max_points);

}  // namespace tcpfinger
