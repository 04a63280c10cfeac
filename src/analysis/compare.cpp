#include "tcpfinger/analysis/compare.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "../io/json.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/results/columns.hpp"

namespace tcpfinger::analysis {

namespace {

// the unit of simulated column c as its declaration gives it ("" for a column not declared);
// with measured angles in degrees an angle column's values are compared in deg (deg/s)
std::string UnitOf(const std::map<std::string, std::string>& units, const std::string& c,
                   bool deg) {
  const auto it = units.find(c);
  if (it == units.end()) return "";
  if (deg && IsAngleColumn(c)) {
    if (it->second == "rad") return "deg";
    if (it->second == "rad/s") return "deg/s";
  }
  return it->second;
}

std::string Columns(const CsvTable& t) {
  std::string s;
  for (const auto& c : t.columns()) s += (s.empty() ? "" : ", ") + c;
  return s;
}

std::vector<double> Times(const CsvTable& t, const std::string& column) {
  if (!t.Has(column))
    throw InputError(
        fmt::format("{}: no time column '{}' (columns: {})", t.source(), column, Columns(t)));
  if (t.rows() < 2)
    throw InputError(
        fmt::format("{}: expected at least 2 data rows, got {}", t.source(), t.rows()));
  return t.Times(column);
}

}  // namespace

Comparison Compare(const CsvTable& sim, const CsvTable& meas, const CompareOptions& o) {
  Comparison c;
  c.sim_source = sim.source();
  c.measured_source = meas.source();
  const std::vector<double> ts = Times(sim, o.sim_time_column);
  const std::vector<double> tm = Times(meas, o.measured_time_column);
  // the measured column of a simulated one
  auto measured = [&](const std::string& sim_column) {
    const auto it = o.columns.find(sim_column);
    return it == o.columns.end() ? sim_column : it->second;
  };
  for (const auto& [s, m] : o.columns) {
    if (!sim.Has(s))
      throw InputError(fmt::format("--column {}={}: {} has no column '{}' (columns: {})", s, m,
                                   sim.source(), s, Columns(sim)));
    if (!meas.Has(m))
      throw InputError(fmt::format("--column {}={}: {} has no column '{}' (columns: {})", s, m,
                                   meas.source(), m, Columns(meas)));
  }
  std::vector<std::string> signals = o.signals;
  if (signals.empty()) {
    for (const auto& col : meas.columns()) {
      if (col == o.measured_time_column) continue;
      std::string mapped;  // a mapped measured column stands for its simulated one
      for (const auto& [s, m] : o.columns)
        if (meas.Index(m) == meas.Index(col)) mapped = s;
      if (!mapped.empty())
        signals.push_back(mapped);
      else if (col != o.sim_time_column && sim.Has(col) && !o.columns.count(col))
        signals.push_back(col);
    }
    if (signals.empty())
      throw InputError(
          fmt::format("{}: no column in common with {} (measured columns: {}; simulated: {})",
                      meas.source(), sim.source(), Columns(meas), Columns(sim)));
  }
  for (std::size_t i = 0; i < signals.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j)
      if (signals[j] == signals[i])
        throw InputError(fmt::format("signal '{}' is listed twice", signals[i]));
    if (!sim.Has(signals[i]))
      throw InputError(
          fmt::format("{}: no column '{}' (columns: {})", sim.source(), signals[i], Columns(sim)));
    if (!meas.Has(measured(signals[i])))
      throw InputError(fmt::format("{}: no column '{}' (columns: {})", meas.source(),
                                   measured(signals[i]), Columns(meas)));
  }
  std::vector<double> grid;
  try {
    grid = stats::CommonGrid(ts, tm, o.dt);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} vs {}: {}", sim.source(), meas.source(), e.what()));
  }
  c.t_begin = grid.front();
  c.t_end = grid.back();
  c.points = grid.size();
  AngleUnit unit = AngleUnit::kRad;
  if (o.measured_angle_unit)
    unit = *o.measured_angle_unit;
  else if (const auto h = HeaderAngleUnit(meas))
    unit = *h;
  else
    c.warnings = DegreeWarnings(meas, o.columns, "--angle-unit deg");
  const bool deg = unit == AngleUnit::kDeg;
  const std::map<std::string, std::string>& units =
      o.units.empty() ? StandardColumnUnits() : o.units;
  for (const auto& name : signals) {
    std::vector<double> ys = sim.Numbers(name);
    const std::vector<double> ym = meas.Numbers(measured(name));
    if (deg && IsAngleColumn(name))
      for (double& v : ys) v *= 180.0 / std::numbers::pi;
    const std::vector<double> a = stats::Interpolate(ts, ys, grid);
    const std::vector<double> b = stats::Interpolate(tm, ym, grid);
    c.signals.push_back({name, UnitOf(units, name, deg), stats::ComputeMetrics(grid, a, b)});
  }
  return c;
}

std::string ComparisonText(const Comparison& c) {
  std::string o = fmt::format(
      "{} (simulated) vs {} (measured): {} points on [{}, {}] s; errors are sim - measured\n",
      c.sim_source, c.measured_source, c.points, FormatNumber(c.t_begin), FormatNumber(c.t_end));
  std::size_t w = 6;
  for (const auto& s : c.signals) w = std::max(w, s.signal.size());
  o += fmt::format("{:<{}}  {:<6} {:>11} {:>8} {:>11} {:>8} {:>8} {:>11} {:>11} {:>11} {:>9}\n",
                   "signal", w, "unit", "RMSE", "NRMSE", "max err", "R^2", "r", "peak sim",
                   "peak meas", "peak err", "t_pk err");
  for (const auto& s : c.signals) {
    const auto& m = s.metrics;
    o += fmt::format(
        "{:<{}}  {:<6} {:>11.4g} {:>7.2f}% {:>11.4g} {:>8.4f} {:>8.4f} {:>11.4g} {:>11.4g} "
        "{:>11.4g} {:>8.4f}s\n",
        s.signal, w, s.unit, m.rmse, 100 * m.nrmse, m.max_error, m.r2, m.pearson_r, m.peak_sim,
        m.peak_meas, m.peak_error, m.t_peak_error);
  }
  return o;
}

std::string ComparisonCsv(const Comparison& c) {
  std::string o =
      "signal,unit,n,rmse,nrmse,max_error,r2,pearson_r,peak_sim,peak_measured,peak_error,"
      "t_peak_sim,t_peak_measured,t_peak_error\n";
  for (const auto& s : c.signals) {
    const auto& m = s.metrics;
    // an undefined statistic (R^2 or r of a constant signal, NRMSE of a zero range) is an empty
    // field, as it is null in the JSON: no NaN in an output
    auto f = [](double v) { return std::isfinite(v) ? FormatNumber(v) : std::string(); };
    o += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.signal, s.unit, m.n,
                     f(m.rmse), f(m.nrmse), f(m.max_error), f(m.r2), f(m.pearson_r), f(m.peak_sim),
                     f(m.peak_meas), f(m.peak_error), f(m.t_peak_sim), f(m.t_peak_meas),
                     f(m.t_peak_error));
  }
  return o;
}

std::string ComparisonJson(const Comparison& c) {
  std::string o = fmt::format(
      "{{\n  \"simulated\": {},\n  \"measured\": {},\n  \"grid\": {{\"t_begin\": {}, "
      "\"t_end\": {}, \"points\": {}}},\n  \"signals\": [",
      JsonString(c.sim_source), JsonString(c.measured_source), JsonNumber(c.t_begin),
      JsonNumber(c.t_end), c.points);
  for (std::size_t i = 0; i < c.signals.size(); ++i) {
    const auto& s = c.signals[i];
    const auto& m = s.metrics;
    o += fmt::format(
        "{}\n    {{\"signal\": {}, \"unit\": {}, \"n\": {}, \"rmse\": {}, \"nrmse\": {}, "
        "\"max_error\": {}, \"r2\": {}, \"pearson_r\": {}, \"peak_sim\": {}, \"peak_measured\": "
        "{}, "
        "\"peak_error\": {}, \"t_peak_sim\": {}, \"t_peak_measured\": {}, \"t_peak_error\": {}}}",
        i ? "," : "", JsonString(s.signal), JsonString(s.unit), m.n, JsonNumber(m.rmse),
        JsonNumber(m.nrmse), JsonNumber(m.max_error), JsonNumber(m.r2), JsonNumber(m.pearson_r),
        JsonNumber(m.peak_sim), JsonNumber(m.peak_meas), JsonNumber(m.peak_error),
        JsonNumber(m.t_peak_sim), JsonNumber(m.t_peak_meas), JsonNumber(m.t_peak_error));
  }
  return o + "\n  ]\n}\n";
}

}  // namespace tcpfinger::analysis
