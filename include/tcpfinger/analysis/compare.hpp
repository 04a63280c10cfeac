#pragma once
/// @file compare.hpp
/// `tcpfinger compare SIM.csv MEASURED.csv`: both tables resampled onto a common time grid
/// (stats::CommonGrid: the overlap of the time ranges, on the measured times or every dt), then
/// per signal (column) RMSE, NRMSE, max error, R^2, Pearson r, peak value and time-to-peak errors.
/// docs/analysis.md lists the output columns.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/analysis/stats.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/measured.hpp"

namespace tcpfinger::analysis {

struct CompareOptions {
  /// Columns to compare, by their simulated names; empty = every column of the measured table
  /// (but its time) that the simulated table also has, and every mapped one.
  std::vector<std::string> signals;
  /// simulated column -> measured column (e.g. {"q1", "mcp_deg"}); a column that is not listed
  /// is matched by its own name.
  std::map<std::string, std::string> columns;
  std::string sim_time_column = "t";
  std::string measured_time_column = "t";
  /// Unit of q1..q3 (dq1..dq3 in unit/s) in the measured table; none: as its header writes it
  /// ("q1 [deg]"), else rad, with a warning for angles beyond a full turn (degrees?). With kDeg
  /// the simulated angles (rad) are converted to degrees and those metrics are reported in
  /// degrees.
  std::optional<AngleUnit> measured_angle_unit;
  double dt = 0.0;  ///< s; 0 = the grid is the measured times inside the overlap
  /// The simulated columns' units as their declarations give them (results/columns.hpp:
  /// ColumnUnits of the run that wrote the CSV); empty: StandardColumnUnits(). A column not in
  /// it is reported without a unit.
  std::map<std::string, std::string> units;
};

struct SignalComparison {
  std::string signal;
  std::string unit;  ///< of the values and errors, as the column declares it ("" if unknown)
  stats::Metrics metrics;
};

struct Comparison {
  std::string sim_source, measured_source;
  double t_begin = 0.0, t_end = 0.0;  ///< the common grid's range, s
  std::size_t points = 0;             ///< grid points
  std::vector<SignalComparison> signals;
  /// what looks wrong in the measured data but was compared (angles beyond a full turn with no
  /// unit given: degrees?), one line each
  std::vector<std::string> warnings;
};

/// Compares the tables. Throws InputError naming the file (and line) for a missing column (or a
/// mapped one), a time column that does not increase, fewer than 2 rows, or no overlap in time.
Comparison Compare(const CsvTable& sim, const CsvTable& measured, const CompareOptions& options);

/// A fixed-width table for the terminal.
std::string ComparisonText(const Comparison& c);
/// CSV: signal,unit,n,rmse,nrmse,max_error,r2,pearson_r,peak_sim,peak_measured,peak_error,
/// t_peak_sim,t_peak_measured,t_peak_error (NaN as "nan").
std::string ComparisonCsv(const Comparison& c);
/// JSON object with the grid and one entry per signal (NaN as null).
std::string ComparisonJson(const Comparison& c);

}  // namespace tcpfinger::analysis
