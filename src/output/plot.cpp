#include "tcpfinger/output/plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tools.hpp"

namespace tcpfinger {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
constexpr int kNumColours = 10;

struct SeriesSpec {
  std::string column;
  std::string title;  // gnuplot enhanced text
  std::string unit;   // of the .dat value
  double scale;       // .dat value = scale * CSV value
  bool y2 = false;
  bool angle = false;    // measured values follow ExperimentOverlay::angle_unit
  bool required = true;  // the figure needs it; otherwise drawn when present
};

struct FigureSpec {
  std::string name, title, xlabel, ylabel, y2label;
  std::vector<SeriesSpec> series;
};

// the figures; with several actuators each one's force, temperature, power and energies
std::vector<FigureSpec> Specs(const std::vector<std::string>& actuators) {
  std::vector<FigureSpec> s;
  const char* joint[] = {"MCP", "PIP", "DIP"};
  FigureSpec a{"angles", "Joint angles", "time t (s)", "joint angle (deg)", "", {}};
  FigureSpec v{"velocities", "Joint velocities", "time t (s)", "joint velocity (deg/s)", "", {}};
  FigureSpec tq{"torques",
                "Joint torques and tendon force",
                "time t (s)",
                "joint torque (mN m)",
                "tendon force F (N)",
                {}};
  for (int i = 1; i <= 3; ++i) {
    a.series.push_back({fmt::format("q{}", i), fmt::format("q_{} ({})", i, joint[i - 1]), "deg",
                        kDeg, false, true});
    v.series.push_back({fmt::format("dq{}", i), fmt::format("dq_{}/dt ({})", i, joint[i - 1]),
                        "deg/s", kDeg, false, true});
    tq.series.push_back({fmt::format("tau{}", i),
                         fmt::format("{}_{} ({})", "{/Symbol t}", i, joint[i - 1]), "mN m", 1e3});
  }
  if (actuators.empty()) tq.series.push_back({"F", "tendon force F (right axis)", "N", 1.0, true});
  for (const std::string& n : actuators)
    tq.series.push_back({"F_" + n, "F " + n + " (right axis)", "N", 1.0, true, false, false});
  FigureSpec m{"muscle",
               "Muscle temperature and electrical power",
               "time t (s)",
               "muscle temperature T (°C)",
               "electrical power P (W)",
               {}};
  if (actuators.empty()) {
    m.series.push_back({"T", "temperature T", "deg C", 1.0, false, false, false});
    m.series.push_back({"P", "power P (right axis)", "W", 1.0, true, false, false});
  }
  for (const std::string& n : actuators)
    m.series.push_back({"T_" + n, "T " + n, "deg C", 1.0, false, false, false});
  for (const std::string& n : actuators)
    m.series.push_back({"P_" + n, "P " + n + " (right axis)", "W", 1.0, true, false, false});
  FigureSpec c{"control",
               "Controller: reference, measured signal and output",
               "time t (s)",
               "r and y (controller.measure's unit)",
               "controller output u (its quantity's unit)",
               {}};
  c.series.push_back({"ref", "reference r", "as measured", 1.0});
  c.series.push_back({"y", "measured y", "as measured", 1.0});
  c.series.push_back({"u", "output u (right axis)", "as its quantity", 1.0, true});
  FigureSpec ct{"contact", "Contact with objects", "time t (s)", "contact force (N)", "", {}};
  ct.series.push_back({"contact_fn", "normal force f_n", "N", 1.0, false, false, false});
  ct.series.push_back({"contact_ft", "tangential force f_t", "N", 1.0, false, false, false});
  FigureSpec e{"energy",
               "Energy",
               "time t (s)",
               "mechanical energy and work (mJ)",
               "electrical and thermal energy (J)",
               {}};
  e.series.push_back({"E_kin", "kinetic", "mJ", 1e3});
  e.series.push_back({"E_pot", "potential (springs, gravity)", "mJ", 1e3});
  e.series.push_back({"E_mech", "mechanical", "mJ", 1e3});
  e.series.push_back({"W_tendon", "tendon work", "mJ", 1e3});
  e.series.push_back({"E_damp", "damping loss", "mJ", 1e3});
  std::vector<std::string> suffixes;
  for (const std::string& n : actuators) suffixes.push_back("_" + n);
  if (suffixes.empty()) suffixes.push_back("");
  for (const std::string& x : suffixes) {
    const std::string who = x.empty() ? "" : " " + x.substr(1);
    e.series.push_back(
        {"E_elec" + x, "electrical" + who + " (right axis)", "J", 1.0, true, false, false});
    e.series.push_back(
        {"E_loss" + x, "heat lost" + who + " (right axis)", "J", 1.0, true, false, false});
    e.series.push_back(
        {"E_stored" + x, "heat stored" + who + " (right axis)", "J", 1.0, true, false, false});
    e.series.push_back(
        {"W_active" + x, "active work" + who + " (right axis)", "J", 1.0, true, false, false});
  }
  s = {a, v, tq, m, c, ct, e};
  return s;
}

// a gnuplot single-quoted string
std::string Q(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

void MinMax(const std::vector<double>& v, double& lo, double& hi) {
  for (double x : v) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

// data range [lo, hi] -> axis range with 5 % each side (a flat curve gets +-5 % of its value,
// or +-1 at zero)
void PadRange(double lo, double hi, double& a, double& b) {
  const double span = hi - lo;
  if (span > 1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)})) {
    a = lo - 0.05 * span;
    b = hi + 0.05 * span;
  } else {
    const double h = hi != 0.0 ? 0.05 * std::abs(hi) : 1.0;
    a = lo - h;
    b = hi + h;
  }
}

std::string N(double x) { return FormatNumber(x); }

// gnuplot's own range and tic arithmetic overflows beyond about 1e307: larger values are refused
constexpr double kMaxPlotted = 1e300;

// a column in plotting units (CSV value x scale), each value checked to be plottable
std::vector<double> Plotted(const CsvTable& t, const std::string& column, double scale,
                            const std::string& unit) {
  std::vector<double> v = t.Numbers(column);
  for (std::size_t r = 0; r < v.size(); ++r) {
    const double x = v[r] * scale;
    if (!(std::abs(x) <= kMaxPlotted))
      throw InputError(
          fmt::format("{}:{}: column '{}': {} is too large to plot (a figure draws values up to "
                      "1e300 {} in magnitude)",
                      t.source(), t.LineOf(r), column, FormatNumber(v[r]), unit));
    v[r] = x;
  }
  return v;
}

// one block of the .dat file: header comment, column names, rows
void AppendBlock(std::string& out, const std::string& comment,
                 const std::vector<std::string>& names,
                 const std::vector<std::vector<double>>& cols,
                 const std::vector<std::size_t>& rows) {
  out += "# " + comment + "\n#";
  for (const auto& n : names) out += " " + n;
  out += "\n";
  for (std::size_t r : rows) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) out += ' ';
      out += N(cols[c][r]);
    }
    out += '\n';
  }
}

struct ScriptParts {
  std::string header;  // comments, styles, labels, ranges
  std::string plot;    // the plot command
};

std::string Terminals(const PlotFigure& f, const PlotOptions& o, const std::string& plot) {
  std::string s;
  bool first = true;
  if (o.png) {
    s += fmt::format(
        "set terminal pngcairo size {},{} enhanced font 'DejaVu Sans,11' "
        "background rgb 'white'\nset output {}\n{}",
        o.width, o.height, Q(f.png.filename().string()), plot);
    first = false;
  }
  if (o.svg) {
    s += fmt::format(
        "set terminal svg size {},{} fixed enhanced font 'DejaVu Sans,11' "
        "background rgb 'white'\nset output {}\n{}",
        o.width, o.height, Q(f.svg.filename().string()), first ? plot : "replot\n");
  }
  s += "unset output\n";
  // what gnuplot saw: data ranges and axis ranges, for checks
  s +=
      fmt::format("\n# the data and axis ranges gnuplot saw (tests read this file)\nset print {}\n",
                  Q(f.ranges.filename().string()));
  s +=
      "print sprintf('x %.17g %.17g %.17g %.17g', GPVAL_DATA_X_MIN, GPVAL_DATA_X_MAX, GPVAL_X_MIN, "
      "GPVAL_X_MAX)\n";
  s +=
      "print sprintf('y %.17g %.17g %.17g %.17g', GPVAL_DATA_Y_MIN, GPVAL_DATA_Y_MAX, GPVAL_Y_MIN, "
      "GPVAL_Y_MAX)\n";
  if (f.has_y2)
    s += "print sprintf('y2 %.17g %.17g %.17g %.17g', GPVAL_DATA_Y2_MIN, GPVAL_DATA_Y2_MAX, "
         "GPVAL_Y2_MIN, GPVAL_Y2_MAX)\n";
  s += "set print\n";
  return s;
}

std::string Header(const PlotFigure& f, const Provenance& p, const std::string& what) {
  std::string s;
  s += fmt::format("# {}: {}\n", f.gp.filename().string(), what);
  s += fmt::format("# {}\n", p.Line());
  s += fmt::format(
      "# Restyle: edit this script (styles, labels, terminal size) and run\n"
      "#   gnuplot {}\n# in this folder. It reads {} and writes the figures and {}.\n",
      f.gp.filename().string(), f.dat.filename().string(), f.ranges.filename().string());
  s += "reset session\nset encoding utf8\n\n# --- style ---\n";
  for (int i = 0; i < kNumColours; ++i) {
    s += fmt::format("set style line {} lc rgb '{}' lw 2\n", i + 1, kColours[i]);
    s += fmt::format("set style line {} lc rgb '{}' dt 2 lw 2\n", i + 21, kColours[i]);
    s += fmt::format("set style line {} lc rgb '{}' pt 6 ps 0.5\n", i + 41, kColours[i]);  // hollow
  }
  // the key below the plot; the provenance line on top, above the title
  s += "set grid lc rgb '#dddddd'\nset key bmargin center horizontal samplen 3 width 1\nset "
       "tmargin 4\n";
  s += fmt::format("set title {} font ',14'\nset xlabel {}\nset ylabel {}\n", Q(f.title),
                   Q(f.xlabel), Q(f.ylabel));
  if (f.has_y2) s += fmt::format("set y2label {}\nset ytics nomirror\nset y2tics\n", Q(f.y2label));
  s += fmt::format(
      "set label 100 {} at screen 0.01, screen 0.975 font ',8' tc rgb '#666666' "
      "noenhanced\n",
      Q(p.Line()));
  return s;
}

std::string Ranges(const PlotFigure& f, const std::string& note) {
  std::string s = fmt::format("\n# --- axes ({}) ---\n", note);
  s += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", N(f.x_min), N(f.x_max), N(f.y_min),
                   N(f.y_max));
  if (f.has_y2) s += fmt::format("set y2range [{}:{}]\n", N(f.y2_min), N(f.y2_max));
  return s;
}

// runs gnuplot on f's script in `work` (the staged folder); `dir` names it in messages
void RunGnuplot(const std::filesystem::path& gnuplot, PlotFigure& f,
                const std::filesystem::path& work, const std::filesystem::path& dir) {
  const ToolRun run = RunTool({gnuplot.string(), f.gp.filename().string()}, work);
  if (run.exit_code != 0)
    throw ToolError(fmt::format("gnuplot failed on {} (exit code {}): {}",
                                (dir / f.gp.filename()).string(), run.exit_code, OneLine(run.err)));
  f.messages = run.err;
}

const CsvTable* ExpTable(const PlotOptions& o) {
  return o.experiment ? &o.experiment->table : nullptr;
}

std::string ExpColumn(const ExperimentOverlay& e, const std::string& sim) {
  const auto it = e.columns.find(sim);
  if (it != e.columns.end()) return it->second;
  return e.table.Has(sim) ? sim : std::string();
}

PlotFigure TimeFigure(const FigureSpec& spec0, const CsvTable& res, const Provenance& prov,
                      const std::filesystem::path& dir, const PlotOptions& o) {
  FigureSpec spec = spec0;
  // series present in the result
  std::vector<SeriesSpec> series;
  for (const auto& s : spec.series)
    if (res.Has(s.column)) series.push_back(s);
  // no left-axis curve: the right-axis ones move to the left axis
  if (std::none_of(series.begin(), series.end(), [](const SeriesSpec& s) { return !s.y2; })) {
    for (auto& s : series) {
      s.y2 = false;
      const auto at = s.title.find(" (right axis)");
      if (at != std::string::npos) s.title.erase(at);
    }
    spec.ylabel = spec.y2label;
  }
  PlotFigure f;
  f.name = spec.name;
  f.title = spec.title;
  f.xlabel = spec.xlabel;
  f.ylabel = spec.ylabel;
  f.y2label = spec.y2label;
  f.has_y2 = std::any_of(series.begin(), series.end(), [](const SeriesSpec& s) { return s.y2; });
  f.dat = dir / (f.name + ".dat");
  f.gp = dir / (f.name + ".gp");
  f.png = dir / (f.name + ".png");
  f.svg = dir / (f.name + ".svg");
  f.ranges = dir / (f.name + ".ranges");

  // simulation block
  const std::vector<double> t = Plotted(res, "t", 1.0, "s");
  std::vector<std::vector<double>> cols{t};
  std::vector<std::string> names{"t"};
  std::string units = "t (s)";
  double y_lo = HUGE_VAL, y_hi = -HUGE_VAL, y2_lo = HUGE_VAL, y2_hi = -HUGE_VAL;
  double x_lo = t.front(), x_hi = t.back();
  for (const auto& s : series) {
    std::vector<double> v = Plotted(res, s.column, s.scale, s.unit);
    if (s.y2)
      MinMax(v, y2_lo, y2_hi);
    else
      MinMax(v, y_lo, y_hi);
    cols.push_back(std::move(v));
    names.push_back(s.column);
    units += fmt::format(", {} ({})", s.column, s.unit);
    PlotCurve c;
    c.column = s.column;
    c.title = s.title;
    c.block = 0;
    c.x_column = 1;
    c.y_column = static_cast<int>(cols.size());
    c.y2 = s.y2;
    c.scale = s.scale;
    f.curves.push_back(c);
  }
  const std::vector<std::size_t> rows = ThinRows(
      std::vector<std::vector<double>>(cols.begin() + 1, cols.end()), t.size(), o.max_points);
  f.rows_kept = rows.size();
  std::string dat =
      fmt::format("# {}: {} -- {}\n", f.dat.filename().string(), f.title, prov.Line());
  AppendBlock(
      dat,
      fmt::format("index 0: simulation, {} of {} rows{}; columns: {}", rows.size(), t.size(),
                  rows.size() < t.size() ? " (thinned, each bucket's extremes kept)" : "", units),
      names, cols, rows);

  // measured block
  std::vector<PlotCurve> measured;
  std::vector<int> measured_series;
  if (const CsvTable* et = ExpTable(o)) {
    const ExperimentOverlay& e = *o.experiment;
    std::vector<std::vector<double>> ecols;
    std::vector<std::string> enames{e.time_column};
    std::string eunits = fmt::format("{} (s)", e.time_column);
    for (std::size_t i = 0; i < series.size(); ++i) {
      const auto& s = series[i];
      const std::string ec = ExpColumn(e, s.column);
      if (ec.empty()) continue;
      if (ecols.empty()) ecols.push_back(Plotted(*et, e.time_column, 1.0, "s"));
      const double k = s.angle ? (e.angle_unit == AngleUnit::kDeg ? 1.0 : kDeg) : s.scale;
      std::vector<double> v = Plotted(*et, ec, k, s.unit);
      if (s.y2)
        MinMax(v, y2_lo, y2_hi);
      else
        MinMax(v, y_lo, y_hi);
      ecols.push_back(std::move(v));
      enames.push_back(ec);
      eunits += fmt::format(", {} ({})", ec, s.unit);
      PlotCurve c;
      c.column = ec;
      c.title = s.title;
      const auto at = c.title.find(" (right axis)");
      if (at != std::string::npos) c.title.erase(at);
      c.title = "measured " + c.title;
      c.measured = true;
      c.block = 1;
      c.x_column = 1;
      c.y_column = static_cast<int>(ecols.size());
      c.y2 = s.y2;
      c.scale = k;
      measured.push_back(c);
      measured_series.push_back(static_cast<int>(i));  // drawn in its simulated curve's colour
    }
    if (!ecols.empty()) {
      MinMax(ecols[0], x_lo, x_hi);
      const std::vector<std::size_t> erows =
          ThinRows(std::vector<std::vector<double>>(ecols.begin() + 1, ecols.end()),
                   ecols[0].size(), o.max_points);
      dat += "\n\n";
      AppendBlock(dat,
                  fmt::format("index 1: measured, {}, {} of {} rows; columns: {}", et->source(),
                              erows.size(), ecols[0].size(), eunits),
                  enames, ecols, erows);
    }
  }

  // axes
  f.x_min = x_lo;
  f.x_max = x_hi;
  if (!(f.x_max > f.x_min)) {
    f.x_min -= 0.5;
    f.x_max += 0.5;
  }
  if (y_lo > y_hi) y_lo = y_hi = 0.0;
  PadRange(y_lo, y_hi, f.y_min, f.y_max);
  if (f.has_y2) PadRange(y2_lo, y2_hi, f.y2_min, f.y2_max);

  // the script
  std::string plot = "plot \\\n";
  std::vector<std::string> items;
  // with measured points: they go first (hollow, small), the model lines on top of them, and
  // the key says which is which ("measured ...", "model ...")
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < f.curves.size(); ++i) {
    auto& c = f.curves[i];
    if (!measured.empty()) c.title = "model " + c.title;
    const int ls = static_cast<int>(i % kNumColours) + (c.y2 ? 21 : 1);
    lines.push_back(fmt::format("  {} index 0 using {}:{}{} with lines ls {} title {}",
                                Q(f.dat.filename().string()), c.x_column, c.y_column,
                                c.y2 ? " axes x1y2" : "", ls, Q(c.title)));
  }
  for (std::size_t i = 0; i < measured.size(); ++i) {
    const PlotCurve& c = measured[i];
    const int si = measured_series[i];
    items.push_back(fmt::format("  {} index 1 using 1:{}{} with points ls {} title {}",
                                Q(f.dat.filename().string()), c.y_column, c.y2 ? " axes x1y2" : "",
                                41 + si % kNumColours, Q(c.title)));
    f.curves.push_back(c);
  }
  items.insert(items.end(), lines.begin(), lines.end());
  for (std::size_t i = 0; i < items.size(); ++i)
    plot += items[i] + (i + 1 < items.size() ? ", \\\n" : "\n");

  std::string gp = Header(f, prov, f.title + " vs time");
  gp += Ranges(
      f, fmt::format("from the data: t in [{}, {}], left axis data in [{}, {}]{}", N(x_lo), N(x_hi),
                     N(y_lo), N(y_hi),
                     f.has_y2 ? fmt::format(", right axis data in [{}, {}]", N(y2_lo), N(y2_hi))
                              : std::string()));
  gp += "\n# --- the figures ---\n" + Terminals(f, o, plot);
  WriteFileAtomic(f.dat, dat);
  WriteFileAtomic(f.gp, gp);
  return f;
}

PlotFigure PathFigure(const CsvTable& res, const Provenance& prov, const std::filesystem::path& dir,
                      const PlotOptions& o) {
  PlotFigure f;
  f.name = "path";
  f.title = "Joint and fingertip paths in the plane";
  f.xlabel = "x (mm)";
  f.ylabel = "y (mm)";
  f.dat = dir / "path.dat";
  f.gp = dir / "path.gp";
  f.png = dir / "path.png";
  f.svg = dir / "path.svg";
  f.ranges = dir / "path.ranges";
  const std::vector<double> t = Plotted(res, "t", 1.0, "s");
  const char* cn[] = {"pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"};
  std::vector<std::vector<double>> cols{t};
  std::vector<std::string> names{"t"};
  double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;  // the MCP joint at the origin
  for (int i = 0; i < 6; ++i) {
    std::vector<double> v = Plotted(res, cn[i], 1e3, "mm");
    if (i % 2 == 0)
      MinMax(v, x_lo, x_hi);
    else
      MinMax(v, y_lo, y_hi);
    cols.push_back(std::move(v));
    names.push_back(cn[i]);
  }
  const std::vector<std::size_t> rows = ThinRows(
      std::vector<std::vector<double>>(cols.begin() + 1, cols.end()), t.size(), o.max_points);
  f.rows_kept = rows.size();
  std::string dat = fmt::format("# path.dat: {} -- {}\n", f.title, prov.Line());
  AppendBlock(
      dat,
      fmt::format("index 0: simulation, {} of {} rows; columns: t (s), pip_x, pip_y, dip_x, "
                  "dip_y, tip_x, tip_y (mm)",
                  rows.size(), t.size()),
      names, cols, rows);
  const std::size_t last = t.size() - 1;
  for (int k = 0; k < 2; ++k) {
    const std::size_t r = k == 0 ? 0 : last;
    dat += fmt::format(
        "\n\n# index {}: the finger at t = {} s (row {}), MCP to tip; columns: x y (mm)\n"
        "# x y\n0 0\n",
        k + 1, N(t[r]), r);
    for (int j = 0; j < 3; ++j)
      dat += fmt::format("{} {}\n", N(cols[1 + 2 * j][r]), N(cols[2 + 2 * j][r]));
  }
  const char* joint[] = {"PIP", "DIP", "fingertip"};
  for (int j = 2; j >= 0; --j) {
    PlotCurve c;
    c.column = cn[2 * j + 1];
    c.title = fmt::format("{} path", joint[j]);
    c.x_column = 2 + 2 * j;
    c.y_column = 3 + 2 * j;
    c.scale = 1e3;
    f.curves.push_back(c);
  }
  for (int k = 0; k < 2; ++k) {
    PlotCurve c;
    c.column = "pose";
    c.title = fmt::format("finger at t = {:.4g} s", k == 0 ? t.front() : t.back());
    c.block = 1 + k;
    c.x_column = 1;
    c.y_column = 2;
    c.scale = 1e3;
    f.curves.push_back(c);
  }
  f.x_min = x_lo;
  f.x_max = x_hi;
  PadRange(x_lo, x_hi, f.x_min, f.x_max);
  PadRange(y_lo, y_hi, f.y_min, f.y_max);
  std::string plot = "plot \\\n";
  const std::string d = Q(f.dat.filename().string());
  plot +=
      fmt::format("  {} index 0 using 6:7 with lines ls 3 title {}, \\\n", d, Q(f.curves[0].title));
  plot +=
      fmt::format("  {} index 0 using 4:5 with lines ls 5 title {}, \\\n", d, Q(f.curves[1].title));
  plot +=
      fmt::format("  {} index 0 using 2:3 with lines ls 2 title {}, \\\n", d, Q(f.curves[2].title));
  plot +=
      fmt::format("  {} index 1 using 1:2 with linespoints ls 9 lw 4 pt 7 ps 1.2 title {}, \\\n", d,
                  Q(f.curves[3].title));
  plot += fmt::format("  {} index 2 using 1:2 with linespoints ls 1 lw 4 pt 7 ps 1.2 title {}\n", d,
                      Q(f.curves[4].title));
  std::string gp = Header(f, prov, f.title);
  gp += "set size ratio -1  # equal scales on x and y\n";
  gp += Ranges(
      f, fmt::format("from the data, MCP joint at the origin: x in [{}, {}] mm, y in [{}, {}] mm",
                     N(x_lo), N(x_hi), N(y_lo), N(y_hi)));
  gp += "\n# --- the figures ---\n" + Terminals(f, o, plot);
  WriteFileAtomic(f.dat, dat);
  WriteFileAtomic(f.gp, gp);
  return f;
}

bool Wanted(const PlotOptions& o, const std::string& name) {
  return o.only.empty() || std::find(o.only.begin(), o.only.end(), name) != o.only.end();
}

}  // namespace

std::vector<std::string> ActuatorNames(const CsvTable& t) { return ActuatorNames(t.columns()); }

std::string FirstActuatorColumn(const CsvTable& t, const std::string& base) {
  return FirstActuatorColumn(t.columns(), base);
}

const std::vector<std::string>& PlotFigureNames() {
  static const std::vector<std::string> names{"angles",  "velocities", "torques", "muscle",
                                              "control", "contact",    "path",    "energy"};
  return names;
}

std::vector<std::filesystem::path> PlotFiles(const std::filesystem::path& dir,
                                             const PlotOptions& options) {
  std::vector<std::filesystem::path> out;
  for (const std::string& name : PlotFigureNames())
    if (Wanted(options, name))
      for (const char* ext : {".dat", ".gp", ".png", ".svg", ".ranges"})
        out.push_back(dir / (name + ext));
  return out;
}

std::vector<std::size_t> ThinRows(const std::vector<std::vector<double>>& columns, std::size_t n,
                                  std::size_t max_points) {
  std::vector<std::size_t> rows;
  if (n == 0) return rows;
  if (max_points == 0 || n <= max_points) {
    rows.resize(n);
    for (std::size_t i = 0; i < n; ++i) rows[i] = i;
    return rows;
  }
  const std::size_t per_bucket = 1 + 2 * columns.size();
  const std::size_t buckets = std::max<std::size_t>(1, (max_points - 1) / per_bucket);
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t a = b * n / buckets, e = (b + 1) * n / buckets;
    if (a >= e) continue;
    rows.push_back(a);
    for (const auto& c : columns) {
      std::size_t lo = a, hi = a;
      for (std::size_t i = a; i < e; ++i) {
        if (c[i] < c[lo]) lo = i;
        if (c[i] > c[hi]) hi = i;
      }
      rows.push_back(lo);
      rows.push_back(hi);
    }
  }
  rows.push_back(n - 1);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  return rows;
}

std::vector<PlotFigure> WritePlots(const CsvTable& result, const Provenance& provenance,
                                   const std::filesystem::path& dir, const PlotOptions& options) {
  const auto& known = PlotFigureNames();
  for (const auto& n : options.only)
    if (std::find(known.begin(), known.end(), n) == known.end())
      throw InputError(fmt::format("figure '{}': expected one of {}", n, fmt::join(known, ", ")));
  if (!options.png && !options.svg) throw InputError("plot: no output format (png, svg) selected");
  if (options.width < 100 || options.height < 100 || options.width > 10000 ||
      options.height > 10000)
    throw InputError(fmt::format("plot size {}x{}: expected 100 to 10000 pixels each way",
                                 options.width, options.height));
  if (!result.Has("t") || result.rows() == 0)
    throw InputError(
        fmt::format("{}: no column t or no rows: not a tcpfinger result", result.source()));
  (void)result.Times("t");
  if (options.experiment) {
    const ExperimentOverlay& e = *options.experiment;
    if (!e.table.Has(e.time_column))
      throw InputError(fmt::format("{}: experiment has no time column '{}' (columns: {})",
                                   e.table.source(), e.time_column,
                                   fmt::join(e.table.columns(), ", ")));
    for (const auto& [sim, col] : e.columns) {
      if (!result.Has(sim))
        throw InputError(fmt::format("experiment column map {}={}: the result has no column '{}'",
                                     sim, col, sim));
      if (!e.table.Has(col))
        throw InputError(fmt::format("{}: experiment has no column '{}' (columns: {})",
                                     e.table.source(), col, fmt::join(e.table.columns(), ", ")));
    }
  }
  const std::filesystem::path gnuplot = FindTool("gnuplot", "gnuplot-nox");

  // the new figures are made aside and swapped in only when all are done: a failed or
  // interrupted (SIGINT, SIGTERM) plot leaves the folder as it was (the previous figures, or no
  // folder at all)
  StagedFolder staged(dir);
  const std::filesystem::path& work = staged.scratch();
  std::vector<PlotFigure> figures;
  const std::vector<FigureSpec> specs = Specs(ActuatorNames(result));
  for (const std::string& name : known) {
    if (!Wanted(options, name)) continue;
    for (const char* ext : {".dat", ".gp", ".png", ".svg", ".ranges"}) staged.Track(name + ext);
    if (name == "path") {
      bool ok = true;
      for (const char* c : {"pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"})
        ok = ok && result.Has(c);
      if (ok)
        figures.push_back(PathFigure(result, provenance, work, options));
      else if (!options.only.empty())
        throw InputError(
            fmt::format("{}: figure path needs the joint position columns", result.source()));
      continue;
    }
    const FigureSpec& spec = *std::find_if(specs.begin(), specs.end(),
                                           [&](const FigureSpec& s) { return s.name == name; });
    bool ok = true, any = false;
    for (const auto& s : spec.series) {
      if (s.required && !result.Has(s.column)) ok = false;
      if (result.Has(s.column)) any = true;
    }
    if (ok && any)
      figures.push_back(TimeFigure(spec, result, provenance, work, options));
    else if (!options.only.empty())
      throw InputError(fmt::format("{}: figure {} needs columns the result does not have",
                                   result.source(), name));
  }
  if (figures.empty())
    throw InputError(fmt::format("{}: no figure applies to its columns", result.source()));
  for (auto& f : figures) {
    RunGnuplot(gnuplot, f, work, dir);
    if (options.png) StampPng(f.png, provenance);
    if (options.svg) StampSvg(f.svg, provenance);
  }
  staged.Commit();
  for (auto& f : figures)
    for (std::filesystem::path* p : {&f.dat, &f.gp, &f.png, &f.svg, &f.ranges})
      *p = dir / p->filename();
  return figures;
}

}  // namespace tcpfinger
