#pragma once
/// @file control_metrics.hpp
/// The numbers control people compare controllers by, from a controlled run's CSV (the columns
/// t, ref, y, u, e of a [controller] run; P, E_elec and T when present): docs/control.md,
/// "Metrics". Used by `tcpfinger metrics` and `simulate --stats`.

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::analysis {

struct ControlMetrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string source;
  double duration = kNaN;  ///< s, last t - first t
  /// The last reference step: the reference's last change (from its start to the first row at
  /// its final value), from y at its start to the final reference. None when the reference
  /// does not hold its final value over at least the last 5 % of the run (and 3 rows), or never
  /// differs from y (then the step numbers are NaN).
  bool has_step = false;
  double step_time = kNaN;           ///< s, when the last change of the reference began
  double step_from = kNaN;           ///< y there (measured unit)
  double step_to = kNaN;             ///< the final reference (measured unit)
  double rise_time = kNaN;           ///< s, from 10 % to 90 % of the step (NaN: 90 % not reached)
  double overshoot = kNaN;           ///< %, of the step, beyond the final reference (>= 0)
  double settling_time = kNaN;       ///< s after step_time until y stays within 2 % of the step
  double steady_state_error = kNaN;  ///< ref - y at the last row (measured unit)
  double iae = kNaN;                 ///< integral of |e| dt (measured unit s)
  double ise = kNaN;                 ///< integral of e^2 dt (measured unit^2 s)
  double itae = kNaN;                ///< integral of t |e| dt (measured unit s^2)
  double peak_power = kNaN, mean_power = kNaN;  ///< W (column P)
  double energy = kNaN;                         ///< J (E_elec at the end, else the integral of P)
  double peak_temperature = kNaN;               ///< deg C (column T)
  double saturated_time = kNaN;  ///< s with u at output_min or output_max (needs the bounds)
};

/// A controlled run's columns: t, ref, y, u, e (equal lengths, t increasing), and P, T, E_elec
/// where the run has them (else empty).
struct ControlSeries {
  std::string source;  ///< names the run in messages and in ControlMetrics::source
  std::vector<double> t, ref, y, u, e;
  std::vector<double> power, temperature, electrical_energy;
};

/// The control columns of a run's output table (results/table.hpp), named `source`.
ControlSeries ControlSeriesOf(const Table& table, const std::string& source);

/// The metrics of a controlled run's columns (the CSV overload's rules; at least 2 rows).
ControlMetrics ComputeControlMetrics(const ControlSeries& series,
                                     std::optional<std::array<double, 2>> bounds = std::nullopt);

/// The metrics of a controlled result. The integrals use the rows as the held samples they are
/// (the left-rectangle sum, exact for e held between samples when the rows are the samples).
/// `bounds` = {output_min, output_max} for the time spent saturated (from the run record).
/// Throws InputError naming the file for a result without the controller's columns.
ControlMetrics ComputeControlMetrics(const CsvTable& result,
                                     std::optional<std::array<double, 2>> bounds = std::nullopt);

/// The metrics as (name with unit, value) rows for a table (the report); NaN values as "-".
std::vector<std::array<std::string, 2>> ControlMetricsRows(const ControlMetrics& m);
/// A few lines for a terminal; NaN values shown as "-".
std::string ControlMetricsText(const ControlMetrics& m);
/// One JSON object; NaN values as null.
std::string ControlMetricsJson(const ControlMetrics& m);

}  // namespace tcpfinger::analysis
