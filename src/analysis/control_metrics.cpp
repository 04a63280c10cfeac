#include "tcpfinger/analysis/control_metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../io/json.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::analysis {

namespace {

// the first time after index `from` where f(i) >= level, linear between rows; NaN if never
template <class F>
double FirstCrossing(const std::vector<double>& t, std::size_t from, F f, double level) {
  for (std::size_t i = from; i < t.size(); ++i) {
    if (f(i) < level) continue;
    if (i == from) return t[i];
    const double a = f(i - 1), b = f(i);
    return t[i - 1] + (t[i] - t[i - 1]) * (level - a) / (b - a);
  }
  return ControlMetrics::kNaN;
}

}  // namespace

ControlMetrics ComputeControlMetrics(const CsvTable& r,
                                     std::optional<std::array<double, 2>> bounds) {
  for (const char* c : {"t", "ref", "y", "u", "e"})
    if (!r.Has(c))
      throw InputError(fmt::format(
          "{}: no column {}: not the result of a run with a [controller] (its columns are ref, "
          "y, u, e)",
          r.source(), c));
  if (r.rows() < 2) throw InputError(fmt::format("{}: expected at least 2 rows", r.source()));
  ControlSeries s;
  s.source = r.source();
  s.t = r.Times("t");
  s.ref = r.Numbers("ref");
  s.y = r.Numbers("y");
  s.u = r.Numbers("u");
  s.e = r.Numbers("e");
  // the controller drives the first actuator: its columns with several ([[actuator]])
  const std::string p = FirstActuatorColumn(r.columns(), "P"),
                    temp = FirstActuatorColumn(r.columns(), "T"),
                    e_elec = FirstActuatorColumn(r.columns(), "E_elec");
  if (r.Has(p)) s.power = r.Numbers(p);
  if (r.Has(temp)) s.temperature = r.Numbers(temp);
  if (r.Has(e_elec)) s.electrical_energy = r.Numbers(e_elec);
  return ComputeControlMetrics(s, bounds);
}

ControlSeries ControlSeriesOf(const Table& table, const std::string& source) {
  std::vector<std::string> names;
  for (const Column& c : table.columns) names.push_back(c.name);
  // the controller drives the first actuator: its columns with several ([[actuator]])
  auto column = [&](const char* name) {
    const Column* c = table.Find(FirstActuatorColumn(names, name));
    return c ? c->values : std::vector<double>();
  };
  ControlSeries s;
  s.source = source;
  s.t = column("t");
  s.ref = column("ref");
  s.y = column("y");
  s.u = column("u");
  s.e = column("e");
  s.power = column("P");
  s.temperature = column("T");
  s.electrical_energy = column("E_elec");
  return s;
}

ControlMetrics ComputeControlMetrics(const ControlSeries& s,
                                     std::optional<std::array<double, 2>> bounds) {
  const std::vector<double>&t = s.t, &ref = s.ref, &y = s.y, &u = s.u, &e = s.e;
  for (const auto* v : {&ref, &y, &u, &e, &s.power, &s.temperature, &s.electrical_energy})
    if (!v->empty() && v->size() != t.size())
      throw InputError(fmt::format("{}: the control columns differ in length", s.source));
  if (ref.empty() || y.empty() || u.empty() || e.empty())
    throw InputError(fmt::format("{}: no ref, y, u or e: not a controlled run", s.source));
  if (t.size() < 2) throw InputError(fmt::format("{}: expected at least 2 rows", s.source));
  ControlMetrics m;
  m.source = s.source;
  const std::size_t n = t.size();
  m.duration = t.back() - t.front();
  m.steady_state_error = ref.back() - y.back();
  // integrals: left rectangles (the rows hold the samples)
  m.iae = m.ise = m.itae = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double dt = t[i + 1] - t[i], a = std::abs(e[i]);
    m.iae += a * dt;
    m.ise += e[i] * e[i] * dt;
    m.itae += t[i] * a * dt;
  }
  // the last step of the reference
  // (a profile evaluated at its own breakpoints can be an ulp off: equal within 1e-9 of the
  // reference's scale)
  const double r_end = ref.back();
  double scale = 0.0;
  for (double v : ref) scale = std::max(scale, std::abs(v));
  const double tol = 1e-9 * scale;
  auto same = [tol](double a, double b) { return std::abs(a - b) <= tol; };
  std::size_t first_final = n - 1;
  while (first_final > 0 && same(ref[first_final - 1], r_end)) --first_final;
  // a step: the reference holds its final value over the last 5 % of the run at least (a
  // reference that still changes, such as a sine, has none; the last row repeats the last
  // sample, so two equal rows are not a plateau)
  if (first_final + 2 < n && t.back() - t[first_final] >= 0.05 * m.duration) {
    std::size_t start = first_final;  // back to where the last change began
    if (start > 0) {
      --start;
      while (start > 0 && !same(ref[start - 1], ref[start])) --start;
    }
    const double from = y[start], delta = r_end - from;
    if (delta != 0.0) {
      m.has_step = true;
      m.step_time = t[start];
      m.step_from = from;
      m.step_to = r_end;
      const double sign = delta > 0 ? 1.0 : -1.0, size = std::abs(delta);
      auto progress = [&](std::size_t i) { return sign * (y[i] - from); };
      const double t10 = FirstCrossing(t, start, progress, 0.1 * size);
      const double t90 = FirstCrossing(t, start, progress, 0.9 * size);
      m.rise_time = t90 - t10;
      double over = 0.0;
      for (std::size_t i = start; i < n; ++i) over = std::max(over, sign * (y[i] - r_end));
      m.overshoot = 100.0 * over / size;
      // settled: the last row outside the 2 % band, then the crossing into it
      const double band = 0.02 * size;
      std::size_t last_out = n;
      for (std::size_t i = n; i-- > start;)
        if (std::abs(y[i] - r_end) > band) {
          last_out = i;
          break;
        }
      if (last_out == n) {
        m.settling_time = 0.0;
      } else if (last_out + 1 < n) {
        const double a = std::abs(y[last_out] - r_end) - band,
                     b = std::abs(y[last_out + 1] - r_end) - band;
        const double tc = t[last_out] + (t[last_out + 1] - t[last_out]) * (a / (a - b));
        m.settling_time = tc - m.step_time;
      }
    }
  }
  if (!s.power.empty()) {
    const std::vector<double>& p = s.power;
    m.peak_power = *std::max_element(p.begin(), p.end());
    double w = 0.0;
    for (std::size_t i = 0; i + 1 < n; ++i) w += p[i] * (t[i + 1] - t[i]);
    m.energy = !s.electrical_energy.empty() ? s.electrical_energy.back() : w;
    m.mean_power = m.duration > 0 ? m.energy / m.duration : ControlMetrics::kNaN;
  }
  if (!s.temperature.empty())
    m.peak_temperature = *std::max_element(s.temperature.begin(), s.temperature.end());
  if (bounds) {
    m.saturated_time = 0.0;
    for (std::size_t i = 0; i + 1 < n; ++i)
      if (u[i] <= (*bounds)[0] || u[i] >= (*bounds)[1]) m.saturated_time += t[i + 1] - t[i];
  }
  return m;
}

namespace {
std::string Shown(double v, const char* unit) {
  return std::isfinite(v) ? fmt::format("{:.6g} {}", v, unit) : std::string("-");
}
}  // namespace

std::vector<std::array<std::string, 2>> ControlMetricsRows(const ControlMetrics& m) {
  auto v = [](double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : std::string("-"); };
  std::vector<std::array<std::string, 2>> rows;
  rows.push_back({"last reference step",
                  m.has_step ? fmt::format("at t = {:.6g} s, from {:.6g} to {:.6g}", m.step_time,
                                           m.step_from, m.step_to)
                             : std::string("none (the reference still changes at the end)")});
  rows.push_back({"rise time, 10-90 % (s)", v(m.rise_time)});
  rows.push_back({"overshoot (%)", v(m.overshoot)});
  rows.push_back({"settling time, 2 % (s)", v(m.settling_time)});
  rows.push_back({"steady-state error (ref - y at the end)", v(m.steady_state_error)});
  rows.push_back({"IAE, ISE, ITAE", fmt::format("{}, {}, {}", v(m.iae), v(m.ise), v(m.itae))});
  rows.push_back({"peak, mean power (W)", fmt::format("{}, {}", v(m.peak_power), v(m.mean_power))});
  rows.push_back({"energy (J)", v(m.energy)});
  rows.push_back({"peak temperature (deg C)", v(m.peak_temperature)});
  rows.push_back({"time saturated (s)", v(m.saturated_time)});
  return rows;
}

std::string ControlMetricsText(const ControlMetrics& m) {
  std::string s =
      fmt::format("control metrics of {} ({} s):\n", m.source, FormatNumber(m.duration));
  if (m.has_step)
    s += fmt::format("  last reference step    at t = {:.6g} s, from {:.6g} to {:.6g}\n",
                     m.step_time, m.step_from, m.step_to);
  else
    s += "  last reference step    none (the reference still changes at the end)\n";
  s += fmt::format("  rise time (10-90 %)    {}\n", Shown(m.rise_time, "s"));
  s += fmt::format("  overshoot              {}\n", Shown(m.overshoot, "%"));
  s += fmt::format("  settling time (2 %)    {}\n", Shown(m.settling_time, "s"));
  s += fmt::format("  steady-state error     {:.6g} (ref - y at the end)\n", m.steady_state_error);
  s += fmt::format("  IAE, ISE, ITAE         {:.6g}, {:.6g}, {:.6g}\n", m.iae, m.ise, m.itae);
  s += fmt::format("  peak, mean power       {}, {}\n", Shown(m.peak_power, "W"),
                   Shown(m.mean_power, "W"));
  s += fmt::format("  energy                 {}\n", Shown(m.energy, "J"));
  s += fmt::format("  peak temperature       {}\n", Shown(m.peak_temperature, "deg C"));
  s += fmt::format("  time saturated         {}\n", Shown(m.saturated_time, "s"));
  return s;
}

std::string ControlMetricsJson(const ControlMetrics& m) {
  std::string s = "{\n";
  auto num = [&](const char* k, double v, bool last = false) {
    s += fmt::format("  {}: {}{}\n", JsonString(k), JsonNumber(v), last ? "" : ",");
  };
  s += fmt::format("  \"source\": {},\n", JsonString(m.source));
  num("duration_s", m.duration);
  s += fmt::format("  \"has_step\": {},\n", m.has_step ? "true" : "false");
  num("step_time_s", m.step_time);
  num("step_from", m.step_from);
  num("step_to", m.step_to);
  num("rise_time_s", m.rise_time);
  num("overshoot_percent", m.overshoot);
  num("settling_time_s", m.settling_time);
  num("steady_state_error", m.steady_state_error);
  // the integral metrics under the names of the [tune] costs that are made of them
  num(NameIn(kTuneCostNames, TuneCost::kIae), m.iae);
  num(NameIn(kTuneCostNames, TuneCost::kIse), m.ise);
  num(NameIn(kTuneCostNames, TuneCost::kItae), m.itae);
  num("peak_power_W", m.peak_power);
  num("mean_power_W", m.mean_power);
  num("energy_J", m.energy);
  num("peak_temperature_degC", m.peak_temperature);
  num("saturated_time_s", m.saturated_time, true);
  return s + "}\n";
}

}  // namespace tcpfinger::analysis
