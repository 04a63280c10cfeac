// The visualisation outputs (issue 5), through the CLI: figures (gnuplot), the finger animation
// (cairo + ffmpeg, animated SVG), the HTML report, and missing or failing tools. Every check is
// against independent truth: the result CSV, forward kinematics, the PNG/GIF/XML formats, and
// what ffprobe, ffmpeg and xmllint read back. test_report_browser.cpp opens the report in
// Chromium.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../src/io/text.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/output/animate.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"
#include "viz_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using namespace tcpfinger::testing;

constexpr double kDeg = 180.0 / std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// readers for the files written for gnuplot and by gnuplot

// one `index` block of a gnuplot data file: the column names (last comment line) and the rows
struct DatBlock {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::vector<double> Column(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << "no column " << name;
    std::vector<double> v;
    if (it == names.end()) return v;
    const auto c = static_cast<std::size_t>(it - names.begin());
    for (const auto& r : rows) v.push_back(r.at(c));
    return v;
  }
};

// blocks are separated by two blank lines (gnuplot's `index`)
std::vector<DatBlock> ReadDat(const fs::path& p) {
  std::vector<DatBlock> blocks(1);
  int blank = 0;
  std::string last_comment;
  for (const std::string& line : Lines(ReadFile(p))) {
    if (line.empty()) {
      if (++blank == 2 && !blocks.back().rows.empty()) blocks.emplace_back();
      continue;
    }
    blank = 0;
    if (line[0] == '#') {
      last_comment = line;
      continue;
    }
    DatBlock& b = blocks.back();
    if (b.rows.empty()) {
      std::istringstream names(last_comment.substr(1));
      for (std::string n; names >> n;) b.names.push_back(n);
    }
    std::istringstream in(line);
    std::vector<double> row;
    for (std::string f; in >> f;) {
      double v = 0;
      EXPECT_TRUE(ParseDouble(f, v)) << p << ": " << line;
      row.push_back(v);
    }
    EXPECT_EQ(row.size(), b.names.size()) << p << ": " << line;
    b.rows.push_back(row);
  }
  if (blocks.back().rows.empty()) blocks.pop_back();
  return blocks;
}

// the .ranges file gnuplot prints: axis -> data min, data max, axis min, axis max
std::map<std::string, std::array<double, 4>> ReadRanges(const fs::path& p) {
  std::map<std::string, std::array<double, 4>> out;
  for (const std::string& line : Lines(ReadFile(p))) {
    std::istringstream in(line);
    std::string axis;
    std::array<double, 4> v{};
    in >> axis >> v[0] >> v[1] >> v[2] >> v[3];
    EXPECT_TRUE(static_cast<bool>(in)) << p << ": " << line;
    out[axis] = v;
  }
  return out;
}

// one curve as gnuplot drew it in an SVG: <g id="gnuplot_plot_N"><title>...</title> with the
// line's path (its first M segment is the legend sample) or point markers (the last is the
// legend sample)
struct SvgCurve {
  std::string title;
  std::vector<Pt> line, points;
};

std::vector<SvgCurve> ReadSvgCurves(const std::string& svg) {
  std::vector<SvgCurve> out;
  const std::string tag = "<g id=\"gnuplot_plot_";
  std::size_t at = svg.find(tag);
  while (at != std::string::npos) {
    // the group up to its matching </g>
    std::size_t end = at, depth = 0;
    do {
      const std::size_t open = svg.find("<g", end), close = svg.find("</g>", end);
      if (close == std::string::npos) break;
      if (open < close && (svg[open + 2] == ' ' || svg[open + 2] == '>')) {
        ++depth;
        end = open + 2;
      } else if (open < close) {
        end = open + 2;
      } else {
        --depth;
        end = close + 4;
      }
    } while (depth > 0);
    const std::string g = svg.substr(at, end - at);
    const std::size_t next = svg.find(tag, end);
    SvgCurve c;
    const auto t0 = g.find("<title>"), t1 = g.find("</title>");
    if (t0 != std::string::npos && t1 != std::string::npos)
      c.title = XmlUnescape(g.substr(t0 + 7, t1 - t0 - 7));
    // lines: every M segment of the group's paths but the first (the legend sample)
    std::size_t d = g.find(" d='");
    int segments = 0;
    while (d != std::string::npos) {
      const std::size_t e = g.find('\'', d + 4);
      const std::string path = g.substr(d + 4, e - d - 4);
      static const std::regex point(R"(([ML])\s*(-?[0-9.]+),(-?[0-9.]+))");
      for (auto it = std::sregex_iterator(path.begin(), path.end(), point);
           it != std::sregex_iterator(); ++it) {
        if ((*it)[1] == "M") ++segments;
        if (segments >= 2) c.line.push_back({std::stod((*it)[2]), std::stod((*it)[3])});
      }
      d = g.find(" d='", e);
    }
    static const std::regex marker(
        R"(<use xlink:href='#gpPt[0-9]+' transform='translate\((-?[0-9.]+),(-?[0-9.]+)\))");
    for (auto it = std::sregex_iterator(g.begin(), g.end(), marker); it != std::sregex_iterator();
         ++it)
      c.points.push_back({std::stod((*it)[1]), std::stod((*it)[2])});
    if (!c.points.empty()) c.points.pop_back();  // the legend sample
    out.push_back(c);
    at = next;
  }
  return out;
}

// a straight-line fit px = a + b v over all points; the largest residual, px
struct LineFit {
  double a = 0, b = 0, worst = 0;
};
LineFit FitLine(const std::vector<double>& v, const std::vector<double>& px) {
  LineFit f;
  const double n = static_cast<double>(v.size());
  double sv = 0, sp = 0, svv = 0, svp = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sv += v[i];
    sp += px[i];
    svv += v[i] * v[i];
    svp += v[i] * px[i];
  }
  const double den = n * svv - sv * sv;
  f.b = std::abs(den) > 1e-300 ? (n * svp - sv * sp) / den : 0.0;
  f.a = (sp - f.b * sv) / n;
  for (std::size_t i = 0; i < v.size(); ++i)
    f.worst = std::max(f.worst, std::abs(f.a + f.b * v[i] - px[i]));
  return f;
}

// the <svg ...> start tag's attribute
std::string SvgAttribute(const std::string& svg, const std::string& name) {
  const auto open = svg.find("<svg");
  const auto end = svg.find('>', open);
  const std::string tag = svg.substr(open, end - open);
  const std::regex re("\\s" + name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : std::string();
}

std::string SvgMetadata(const std::string& svg) {
  const std::string open = "<metadata id=\"tcpfinger-provenance\">";
  const auto a = svg.find(open);
  if (a == std::string::npos) return {};
  const auto b = svg.find("</metadata>", a);
  return XmlUnescape(svg.substr(a + open.size(), b - a - open.size()));
}

std::set<std::string> FilesWithExtension(const fs::path& dir, const std::string& ext) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) out.insert(e.path().stem().string());
  return out;
}

// the names of hidden temporaries (".NAME.tmp.PID" files and scratch folders) in `dir`
std::vector<std::string> HiddenTemporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n[0] == '.' && n.find(".tmp.") != std::string::npos) out.push_back(n);
  }
  return out;
}

// the series of each time figure: CSV column and the factor to the plotted unit
struct Series {
  std::string column;
  double scale;
  bool y2;
};
const std::map<std::string, std::vector<Series>>& TimeFigures() {
  static const std::map<std::string, std::vector<Series>> m = {
      {"angles", {{"q1", kDeg, false}, {"q2", kDeg, false}, {"q3", kDeg, false}}},
      {"velocities", {{"dq1", kDeg, false}, {"dq2", kDeg, false}, {"dq3", kDeg, false}}},
      {"torques",
       {{"tau1", 1e3, false}, {"tau2", 1e3, false}, {"tau3", 1e3, false}, {"F", 1.0, true}}},
      {"energy",
       {{"E_kin", 1e3, false},
        {"E_pot", 1e3, false},
        {"E_mech", 1e3, false},
        {"W_tendon", 1e3, false},
        {"E_damp", 1e3, false}}},
      {"muscle", {{"T", 1.0, false}, {"P", 1.0, true}}},
  };
  return m;
}

void ExpectClose(double got, double want, double rel, const std::string& what) {
  EXPECT_NEAR(got, want, rel * std::max(1.0, std::abs(want))) << what;
}

// data [lo, hi] padded by 5 % of the span on each side (plot.hpp)
void ExpectAxis(const std::array<double, 4>& r, double lo, double hi, bool padded,
                const std::string& what) {
  const double span = hi - lo, tol = 1e-9 * std::max({1.0, std::abs(lo), std::abs(hi)});
  EXPECT_NEAR(r[0], lo, tol) << what << " data min";
  EXPECT_NEAR(r[1], hi, tol) << what << " data max";
  const double pad = padded ? 0.05 * span : 0.0;
  EXPECT_NEAR(r[2], lo - pad, tol) << what << " axis min";
  EXPECT_NEAR(r[3], hi + pad, tol) << what << " axis max";
}

// ---------------------------------------------------------------------------------------------
// plot

// the one XML escaping of the SVG figures, the animation, the report and the MJCF export: the
// five characters XML reserves as their entities (XML 1.0, section 4.6), every other byte (UTF-8
// too) as it is
TEST(VizText, XmlEscapeWritesTheFiveReservedCharactersAsEntities) {
  EXPECT_EQ(XmlEscape("a<b>&\"c'd \xc3\xa9\t"), "a&lt;b&gt;&amp;&quot;c&#39;d \xc3\xa9\t");
  EXPECT_EQ(XmlEscape("&amp;"), "&amp;amp;");
  EXPECT_EQ(XmlEscape(""), "");
}

TEST(VizPlot, FiguresAreWellFormedPngAndSvgOfTheDefaultSizeAndRecordTheirRun) {
  const fs::path dir = TempDir("viz_plot_default");
  MakeResult(dir, "fis", kFisConfig);
  const auto r = RunCli("plot fis.csv -o figs", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string version = VersionLine(dir);
  const std::string record = ReadFile(dir / "fis.config.toml");
  ASSERT_NE(record.find("duration = 0.5"), std::string::npos);
  // the figures that apply to a force-input result (no muscle temperature or power)
  const std::set<std::string> expected = {"angles", "velocities", "torques", "path", "energy"};
  EXPECT_EQ(FilesWithExtension(dir / "figs", ".png"), expected);
  EXPECT_EQ(FilesWithExtension(dir / "figs", ".svg"), expected);
  EXPECT_EQ(FilesWithExtension(dir / "figs", ".gp"), expected);
  EXPECT_EQ(FilesWithExtension(dir / "figs", ".dat"), expected);
  for (const std::string& name : expected) {
    SCOPED_TRACE(name);
    const fs::path base = dir / "figs" / name;
    // PNG: every chunk's CRC right, IHDR first, the default size
    PngInfo png = ReadPngInfo(ReadFile(base.string() + ".png"));
    EXPECT_TRUE(png.ok) << png.problem;
    EXPECT_EQ(png.width, 1000u);
    EXPECT_EQ(png.height, 650u);
    // ... and libpng (through cairo) decodes it to a picture that is not blank
    const Image im = ReadPng(base.string() + ".png");
    ASSERT_EQ(im.width, 1000);
    ASSERT_EQ(im.height, 650);
    std::size_t ink = 0;
    for (std::size_t i = 0; i < im.rgb.size(); i += 3)
      ink += (im.rgb[i] < 200 || im.rgb[i + 1] < 200 || im.rgb[i + 2] < 200);
    EXPECT_GT(ink, 5000u);
    // the run record and the version in the PNG's text chunks
    EXPECT_EQ(png.text["Software"], version);
    EXPECT_NE(png.text["Comment"].find(version), std::string::npos);
    EXPECT_NE(png.text["Comment"].find(record), std::string::npos) << png.text["Comment"];
    // SVG: well-formed XML, the default size, the run record in its metadata
    EXPECT_TRUE(XmlWellFormed(base.string() + ".svg"));
    const std::string svg = ReadFile(base.string() + ".svg");
    EXPECT_EQ(SvgAttribute(svg, "width"), "1000");
    EXPECT_EQ(SvgAttribute(svg, "height"), "650");
    const std::string meta = SvgMetadata(svg);
    EXPECT_NE(meta.find(version), std::string::npos);
    EXPECT_NE(meta.find(record), std::string::npos) << meta;
    // the data file and the editable script name the version too
    EXPECT_NE(ReadFile(base.string() + ".dat").find(version), std::string::npos);
    EXPECT_NE(ReadFile(base.string() + ".gp").find(version), std::string::npos);
  }
  EXPECT_NE(r.err.find("5 figures"), std::string::npos) << r.err;
}

TEST(VizPlot, SizeAndFormatOptionsAreHonoured) {
  const fs::path dir = TempDir("viz_plot_size");
  MakeResult(dir, "fis", kFisConfig);
  auto r =
      RunCli("plot fis.csv -o png --width 640 --height 400 --only angles,path --format png", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(FilesWithExtension(dir / "png", ".png"), (std::set<std::string>{"angles", "path"}));
  EXPECT_TRUE(FilesWithExtension(dir / "png", ".svg").empty());
  for (const char* name : {"angles", "path"}) {
    const PngInfo png = ReadPngInfo(ReadFile(dir / "png" / (std::string(name) + ".png")));
    EXPECT_TRUE(png.ok) << name << ": " << png.problem;
    EXPECT_EQ(png.width, 640u) << name;
    EXPECT_EQ(png.height, 400u) << name;
  }
  r = RunCli("plot fis.csv -o svg --width 500 --height 320 --only torques --format svg", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(FilesWithExtension(dir / "svg", ".png").empty());
  EXPECT_TRUE(XmlWellFormed(dir / "svg/torques.svg"));
  const std::string svg = ReadFile(dir / "svg/torques.svg");
  EXPECT_EQ(SvgAttribute(svg, "width"), "500");
  EXPECT_EQ(SvgAttribute(svg, "height"), "320");
  // the message names only the formats that were made
  EXPECT_EQ(r.err.find("png"), std::string::npos) << r.err;
  // a bad option is one clear line and exit code 2
  r = RunCli("plot fis.csv -o bad --only angles,nosuch", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("nosuch"), std::string::npos) << r.err;
}

// a result whose time does not increase (a hand-edited or concatenated CSV) and a negative
// --max-points (it wrapped to 2^64 - 1) are bad input for plot, animate and report
TEST(VizPlot, NonIncreasingTimeAndNegativeCountsAreBadInput) {
  const fs::path dir = TempDir("viz_bad_time");
  MakeResult(dir, "fis", kFisConfig);
  const std::vector<std::string> lines = Lines(ReadFile(dir / "fis.csv"));
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text += lines[i] + "\n";
    if (i == 5) text += lines[i] + "\n";  // data row 5 twice: t stands still at line 7
  }
  WriteFile(dir / "twice.csv", text);
  for (const std::string cmd : {"plot twice.csv -o figs", "animate twice.csv -o a.svg",
                                "report twice.csv -o r.html --no-figures"}) {
    SCOPED_TRACE(cmd);
    const auto r = RunCli(cmd, dir);
    EXPECT_EQ(r.exit_code, 2);
    ASSERT_EQ(Lines(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find("twice.csv:7: column 't': time must increase"), std::string::npos)
        << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "a.svg"));
  EXPECT_FALSE(fs::exists(dir / "r.html"));
  for (const std::string cmd :
       {"plot fis.csv -o figs --max-points -1", "report fis.csv -o r.html --max-samples -1"}) {
    SCOPED_TRACE(cmd);
    const auto r = RunCli(cmd, dir);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find("expected an integer from"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("got '-1'"), std::string::npos) << r.err;
  }
}

// every curve of every figure: its data in the .dat file equals the CSV's column in plotting
// units, and gnuplot drew it (one SVG plot group per curve, whose points are the data under one
// linear map per axis)
// a run with a [controller]: the control figure draws ref and y (left axis) and u (right axis)
// as the CSV has them; a run without one has no control figure
TEST(VizPlot, ControlFigureDrawsReferenceMeasuredAndOutput) {
  const fs::path dir = TempDir("viz_plot_control");
  WriteFile(dir / "ctrl.toml", std::string(kVizFingerToml) + R"([initial]
equilibrium = true
[muscle]
model = "thermal"
heat_capacity = 0.055
heat_loss = 0.016
stiffness = 150.0
damping = 0.5
thermal_coefficient = 0.02
pretension = 0.5
[controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 20.0
ki = 5.0
sample_time = 0.02
output_max = 1.5
[controller.reference]
type = "constant"
value = -0.2
)" + std::string(kVizSimulationToml));
  auto r = RunCli("simulate ctrl.toml -o ctrl.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("plot ctrl.csv -o figs --format svg", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable csv = CsvTable::Read(dir / "ctrl.csv");
  const auto blocks = ReadDat(dir / "figs/control.dat");
  ASSERT_EQ(blocks.size(), 1u);
  EXPECT_EQ(blocks[0].names, (std::vector<std::string>{"t", "ref", "y", "u"}));
  for (const char* c : {"t", "ref", "y", "u"}) EXPECT_EQ(blocks[0].Column(c), csv.Numbers(c)) << c;
  const std::vector<SvgCurve> drawn = ReadSvgCurves(ReadFile(dir / "figs/control.svg"));
  ASSERT_EQ(drawn.size(), 3u);
  for (const auto& d : drawn) EXPECT_EQ(d.line.size(), csv.rows()) << d.title;
  const std::string gp = ReadFile(dir / "figs/control.gp");
  EXPECT_NE(gp.find("using 1:4"), std::string::npos);
  EXPECT_NE(gp.find("x1y2"), std::string::npos) << "u on the right axis";
  // an open-loop run: no control figure
  MakeResult(dir, "pis", kPisConfig);
  r = RunCli("plot pis.csv -o open --format svg", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "open/control.svg"));
  r = RunCli("plot pis.csv -o open2 --format svg --only control", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("figure control needs columns"), std::string::npos) << r.err;
  // the report shows the control metrics, the numbers `metrics` gives (time saturated from the
  // record's bounds); an open-loop run's report has none
  r = RunCli("report ctrl.csv -o ctrl.html --no-figures", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("metrics ctrl.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(dir / "ctrl.html"), text = r.out;
  const auto table = html.find("<table id=\"control-metrics\">");
  ASSERT_NE(table, std::string::npos);
  auto after = [&](const std::string& s, const std::string& label) {
    const auto at = s.find(label, table);
    EXPECT_NE(at, std::string::npos) << label;
    return std::stod(s.substr(s.find_first_of("-0123456789", at + label.size())));
  };
  auto text_after = [&](const std::string& label) {
    const auto at = text.find(label);
    EXPECT_NE(at, std::string::npos) << label;
    return std::stod(text.substr(text.find_first_of("-0123456789", at + label.size())));
  };
  const double iae = after(html, "IAE, ISE, ITAE</td><td>");
  EXPECT_NEAR(iae, text_after("IAE, ISE, ITAE"), 1e-3 * iae);
  const double sat = after(html, "time saturated (s)</td><td>");
  EXPECT_NEAR(sat, text_after("time saturated"), 1e-3 * std::max(sat, 1e-3));
  EXPECT_GT(sat, 0.0);  // kp = 20 from rest: the heater starts at its limit
  r = RunCli("report pis.csv -o pis.html --no-figures", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "pis.html").find("control-metrics"), std::string::npos);
}

TEST(VizPlot, EveryCurveIsTheCsvDataInPlottingUnitsAndIsDrawn) {
  const fs::path dir = TempDir("viz_plot_data");
  MakeResult(dir, "pis", kPisConfig);  // the power input has every figure, muscle included
  const auto r = RunCli("plot pis.csv -o figs --format svg", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable csv = CsvTable::Read(dir / "pis.csv");
  ASSERT_EQ(csv.rows(), 101u);
  const std::vector<double> t = csv.Numbers("t");
  for (const auto& [name, series] : TimeFigures()) {
    SCOPED_TRACE(name);
    const auto blocks = ReadDat(dir / "figs" / (name + ".dat"));
    ASSERT_EQ(blocks.size(), 1u);  // no measured data
    const DatBlock& b = blocks[0];
    std::vector<std::string> names{"t"};
    for (const auto& s : series) names.push_back(s.column);
    if (name == "energy")
      for (const char* c : {"E_elec", "E_loss", "E_stored", "W_active"}) names.push_back(c);
    ASSERT_EQ(b.names, names);
    ASSERT_EQ(b.rows.size(), csv.rows());
    EXPECT_EQ(b.Column("t"), t);
    std::vector<Series> all = series;
    if (name == "energy")
      for (const char* c : {"E_elec", "E_loss", "E_stored", "W_active"})
        all.push_back({c, 1.0, true});
    const std::vector<SvgCurve> drawn = ReadSvgCurves(ReadFile(dir / "figs" / (name + ".svg")));
    ASSERT_EQ(drawn.size(), all.size());
    // (time, x px) of every curve, (value, y px) of every curve on the left and on the right axis
    std::vector<double> xs, xpx, left, left_px, right, right_px;
    for (std::size_t k = 0; k < all.size(); ++k) {
      SCOPED_TRACE(all[k].column);
      const std::vector<double> want = csv.Numbers(all[k].column), got = b.Column(all[k].column);
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t i = 0; i < want.size(); ++i)
        ExpectClose(got[i], all[k].scale * want[i], 1e-12, "row " + std::to_string(i));
      // the script plots this column of the data file
      EXPECT_NE(
          ReadFile(dir / "figs" / (name + ".gp")).find(fmt::format("index 0 using 1:{}", k + 2)),
          std::string::npos);
      // the drawn line has a point for every row
      const auto& line = drawn[k].line;
      ASSERT_EQ(line.size(), want.size()) << drawn[k].title;
      for (std::size_t i = 0; i < line.size(); ++i) {
        xs.push_back(t[i]);
        xpx.push_back(line[i].x);
        (all[k].y2 ? right : left).push_back(got[i]);
        (all[k].y2 ? right_px : left_px).push_back(line[i].y);
      }
    }
    // ... and every point is where one linear map per axis puts its data (SVG: 0.01 px)
    const LineFit fx = FitLine(xs, xpx);
    EXPECT_LT(fx.worst, 0.03);
    EXPECT_GT(fx.b, 0.0);                                  // time to the right
    EXPECT_GT(fx.b * (t.back() - t.front()), 0.5 * 1000);  // over most of the width
    for (const auto* axis : {&left, &right}) {
      if (axis->empty()) continue;
      const LineFit fy = FitLine(*axis, axis == &left ? left_px : right_px);
      EXPECT_LT(fy.worst, 0.03) << (axis == &left ? "left axis" : "right axis");
      if (MaxOf(*axis) > MinOf(*axis)) {
        EXPECT_LT(fy.b, 0.0);  // up (SVG y is down)
      }
    }
  }
  // the path figure: joint paths in mm, then the first and last poses from forward kinematics
  const auto blocks = ReadDat(dir / "figs/path.dat");
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_EQ(blocks[0].names,
            (std::vector<std::string>{"t", "pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"}));
  for (const char* c : {"pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"}) {
    const auto want = csv.Numbers(c), got = blocks[0].Column(c);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) ExpectClose(got[i], 1e3 * want[i], 1e-12, c);
  }
  const auto q1 = csv.Numbers("q1"), q2 = csv.Numbers("q2"), q3 = csv.Numbers("q3");
  for (int k = 0; k < 2; ++k) {
    const std::size_t row = k == 0 ? 0 : csv.rows() - 1;
    const auto fk = ForwardKinematics(q1[row], q2[row], q3[row]);
    const DatBlock& pose = blocks[static_cast<std::size_t>(1 + k)];
    ASSERT_EQ(pose.rows.size(), 4u);
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_NEAR(pose.rows[j][0], 1e3 * fk[j].x, 1e-6) << "pose " << k << " joint " << j;
      EXPECT_NEAR(pose.rows[j][1], 1e3 * fk[j].y, 1e-6) << "pose " << k << " joint " << j;
    }
  }
  const std::vector<SvgCurve> path = ReadSvgCurves(ReadFile(dir / "figs/path.svg"));
  ASSERT_EQ(path.size(), 5u);  // fingertip, DIP, PIP paths, then the two poses
  // the poses' markers: the forward kinematics under one map with equal scales on x and y
  std::vector<double> mx, mpx, my, mpy;
  for (std::size_t k = 3; k < 5; ++k) {
    ASSERT_EQ(path[k].points.size(), 4u) << path[k].title;
    for (std::size_t j = 0; j < 4; ++j) {
      mx.push_back(blocks[k - 2].rows[j][0]);
      my.push_back(blocks[k - 2].rows[j][1]);
      mpx.push_back(path[k].points[j].x);
      mpy.push_back(path[k].points[j].y);
    }
  }
  const LineFit px = FitLine(mx, mpx), py = FitLine(my, mpy);
  EXPECT_LT(px.worst, 0.03);
  EXPECT_LT(py.worst, 0.03);
  EXPECT_NEAR(px.b, -py.b, 1e-3 * px.b);  // `set size ratio -1`
  // the joint paths run from the first to the last row under that map (gnuplot leaves out
  // points that fall on the previous pixel, so a few may be missing)
  const char* xy[3][2] = {{"tip_x", "tip_y"}, {"dip_x", "dip_y"}, {"pip_x", "pip_y"}};
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(path[k].title);
    const auto x = blocks[0].Column(xy[k][0]), y = blocks[0].Column(xy[k][1]);
    const auto& line = path[k].line;
    ASSERT_GE(line.size(), csv.rows() - 5);
    ASSERT_LE(line.size(), csv.rows());
    for (const std::size_t i : {std::size_t{0}, line.size() - 1}) {
      const std::size_t row = i == 0 ? 0 : csv.rows() - 1;
      EXPECT_NEAR(line[i].x, px.a + px.b * x[row], 0.03);
      EXPECT_NEAR(line[i].y, py.a + py.b * y[row], 0.03);
    }
    // every drawn point is on the data
    for (const Pt& p : line) {
      double best = HUGE_VAL;
      for (std::size_t row = 0; row < x.size(); ++row)
        best =
            std::min(best, std::hypot(p.x - (px.a + px.b * x[row]), p.y - (py.a + py.b * y[row])));
      EXPECT_LT(best, 0.03);
    }
  }
}

TEST(VizPlot, AxisRangesMatchTheData) {
  const fs::path dir = TempDir("viz_plot_ranges");
  MakeResult(dir, "pis", kPisConfig);
  const auto r = RunCli("plot pis.csv -o figs --format svg", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable csv = CsvTable::Read(dir / "pis.csv");
  const std::vector<double> t = csv.Numbers("t");
  for (const auto& [name, series0] : TimeFigures()) {
    SCOPED_TRACE(name);
    std::vector<Series> series = series0;
    if (name == "energy")
      for (const char* c : {"E_elec", "E_loss", "E_stored", "W_active"})
        series.push_back({c, 1.0, true});
    double lo = HUGE_VAL, hi = -HUGE_VAL, lo2 = HUGE_VAL, hi2 = -HUGE_VAL;
    for (const auto& s : series) {
      const auto v = csv.Numbers(s.column);
      (s.y2 ? lo2 : lo) = std::min(s.y2 ? lo2 : lo, s.scale * MinOf(v));
      (s.y2 ? hi2 : hi) = std::max(s.y2 ? hi2 : hi, s.scale * MaxOf(v));
    }
    const auto ranges = ReadRanges(dir / "figs" / (name + ".ranges"));
    ASSERT_TRUE(ranges.count("x") && ranges.count("y"));
    ExpectAxis(ranges.at("x"), t.front(), t.back(), false, "x");  // the time axis spans the run
    if (hi - lo > 1e-9) ExpectAxis(ranges.at("y"), lo, hi, true, "y");
    const bool has_y2 = lo2 <= hi2;
    ASSERT_EQ(ranges.count("y2"), has_y2 ? 1u : 0u);
    if (has_y2) {
      if (hi2 - lo2 > 1e-12) {
        ExpectAxis(ranges.at("y2"), lo2, hi2, true, "y2");
      } else {  // a flat curve (the constant power): +-5 % of its value
        EXPECT_NEAR(ranges.at("y2")[0], lo2, 1e-12);
        EXPECT_NEAR(ranges.at("y2")[2], lo2 - 0.05 * std::abs(lo2), 1e-12);
        EXPECT_NEAR(ranges.at("y2")[3], hi2 + 0.05 * std::abs(hi2), 1e-12);
      }
    }
  }
  // path: mm, the MCP joint (origin) included, both axes padded
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  for (const char* c : {"pip_x", "dip_x", "tip_x"}) {
    xlo = std::min(xlo, 1e3 * MinOf(csv.Numbers(c)));
    xhi = std::max(xhi, 1e3 * MaxOf(csv.Numbers(c)));
  }
  for (const char* c : {"pip_y", "dip_y", "tip_y"}) {
    ylo = std::min(ylo, 1e3 * MinOf(csv.Numbers(c)));
    yhi = std::max(yhi, 1e3 * MaxOf(csv.Numbers(c)));
  }
  const auto ranges = ReadRanges(dir / "figs/path.ranges");
  ExpectAxis(ranges.at("x"), xlo, xhi, true, "path x");
  ExpectAxis(ranges.at("y"), ylo, yhi, true, "path y");
}

TEST(VizPlot, MeasuredDataIsOverlaidAndWidensTheAxes) {
  const fs::path dir = TempDir("viz_plot_experiment");
  MakeResult(dir, "fis", kFisConfig);
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const double sim_min = kDeg * std::min({MinOf(csv.Numbers("q1")), MinOf(csv.Numbers("q2")),
                                          MinOf(csv.Numbers("q3"))});
  const double sim_max = kDeg * std::max({MaxOf(csv.Numbers("q1")), MaxOf(csv.Numbers("q2")),
                                          MaxOf(csv.Numbers("q3"))});
  // measured MCP angle in degrees under another name, DIP by its own name; one sample below the
  // simulated range and one after its end
  WriteFile(dir / "exp_deg.csv",
            "time,mcp_deg,q3\n0,18,6\n0.1,-40,3\n0.25,-20,12\n0.4,-15,20\n0.6,-14,27.5\n");
  auto r = RunCli(
      "plot fis.csv -o deg --only angles --format svg --experiment exp_deg.csv --exp-time time "
      "--exp-column q1=mcp_deg --angle-unit deg",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // the spelling of compare's options (--time-column, --column) gives the same figure: the former
  // --exp-time and --exp-column are its aliases
  {
    const auto same = RunCli(
        "plot fis.csv -o deg2 --only angles --format svg --experiment exp_deg.csv --time-column "
        "time --column q1=mcp_deg --angle-unit deg",
        dir);
    ASSERT_EQ(same.exit_code, 0) << same.err;
    EXPECT_EQ(ReadFile(dir / "deg2/angles.dat"), ReadFile(dir / "deg/angles.dat"));
  }
  auto blocks = ReadDat(dir / "deg/angles.dat");
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[1].names, (std::vector<std::string>{"time", "mcp_deg", "q3"}));
  EXPECT_EQ(blocks[1].Column("time"), (std::vector<double>{0, 0.1, 0.25, 0.4, 0.6}));
  EXPECT_EQ(blocks[1].Column("mcp_deg"), (std::vector<double>{18, -40, -20, -15, -14}));
  EXPECT_EQ(blocks[1].Column("q3"), (std::vector<double>{6, 3, 12, 20, 27.5}));
  const std::string gp = ReadFile(dir / "deg/angles.gp");
  EXPECT_NE(gp.find("index 1 using 1:2 with points"), std::string::npos) << gp;
  EXPECT_NE(gp.find("index 1 using 1:3 with points"), std::string::npos) << gp;
  // the measured points are drawn first, hollow (pt 6) and small, the model lines on top of them
  const auto first_points = gp.find("with points"),
             first_line = gp.find("index 0 using 1:2 with lines");
  ASSERT_NE(first_line, std::string::npos) << gp;
  EXPECT_LT(first_points, first_line) << gp;
  EXPECT_EQ(gp.find("with points", first_line), std::string::npos) << gp;
  EXPECT_NE(gp.find("set style line 41 lc rgb '"), std::string::npos) << gp;
  {
    const auto at = gp.find("set style line 41 ");
    const std::string style = gp.substr(at, gp.find('\n', at) - at);
    EXPECT_NE(style.find(" pt 6 "), std::string::npos) << style;  // a hollow circle
    const double ps = std::stod(style.substr(style.find(" ps ") + 4));
    EXPECT_LT(ps, 1.0) << style;
  }
  auto drawn = ReadSvgCurves(ReadFile(dir / "deg/angles.svg"));
  ASSERT_EQ(drawn.size(), 5u);  // two measured point sets, then three model lines
  EXPECT_EQ(drawn[0].title, "measured q1 (MCP)");
  EXPECT_EQ(drawn[0].points.size(), 5u);
  EXPECT_EQ(drawn[1].points.size(), 5u);
  EXPECT_EQ(drawn[1].title, "measured q3 (DIP)");
  EXPECT_EQ(drawn[2].title, "model q1 (MCP)");
  EXPECT_EQ(drawn[4].title, "model q3 (DIP)");
  // the measured points sit on the same axes as the simulated lines
  {
    std::vector<double> t = csv.Numbers("t"), px, py, v = blocks[0].Column("q1");
    for (const Pt& p : drawn[2].line) {
      px.push_back(p.x);
      py.push_back(p.y);
    }
    const LineFit fx = FitLine(t, px), fy = FitLine(v, py);
    const std::vector<double> et = blocks[1].Column("time"), ev = blocks[1].Column("mcp_deg");
    for (std::size_t i = 0; i < et.size(); ++i) {
      EXPECT_NEAR(drawn[0].points[i].x, fx.a + fx.b * et[i], 0.05) << i;
      EXPECT_NEAR(drawn[0].points[i].y, fy.a + fy.b * ev[i], 0.05) << i;
    }
  }
  // the axes cover the measured data too
  auto ranges = ReadRanges(dir / "deg/angles.ranges");
  ExpectAxis(ranges.at("x"), 0.0, 0.6, false, "x");
  ExpectAxis(ranges.at("y"), -40.0, std::max(sim_max, 27.5), true, "y");
  EXPECT_LT(-40.0, sim_min);

  // angles in radians are converted to degrees
  WriteFile(dir / "exp_rad.csv", "t,q2\n0,0.2\n0.5,0.1\n");
  r = RunCli("plot fis.csv -o rad --only angles --format svg --experiment exp_rad.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  blocks = ReadDat(dir / "rad/angles.dat");
  ASSERT_EQ(blocks.size(), 2u);
  const auto q2 = blocks[1].Column("q2");
  ASSERT_EQ(q2.size(), 2u);
  EXPECT_NEAR(q2[0], 0.2 * kDeg, 1e-12);
  EXPECT_NEAR(q2[1], 0.1 * kDeg, 1e-12);
  EXPECT_EQ(ReadSvgCurves(ReadFile(dir / "rad/angles.svg")).size(), 4u);
  // a mapped column that the experiment lacks is bad input
  r = RunCli("plot fis.csv -o bad --experiment exp_rad.csv --exp-column q1=nosuch", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nosuch"), std::string::npos) << r.err;
}

TEST(VizPlot, ThinningKeepsEveryCurvesExtremes) {
  const fs::path dir = TempDir("viz_plot_thin");
  MakeResult(dir, "fis", kFisConfig);
  const auto r = RunCli("plot fis.csv -o figs --only angles --format svg --max-points 30", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const auto blocks = ReadDat(dir / "figs/angles.dat");
  ASSERT_EQ(blocks.size(), 1u);
  EXPECT_LE(blocks[0].rows.size(), 30u);
  EXPECT_GE(blocks[0].rows.size(), 10u);
  const auto t = blocks[0].Column("t");
  EXPECT_EQ(t.front(), csv.Numbers("t").front());
  EXPECT_EQ(t.back(), csv.Numbers("t").back());
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
  for (const char* c : {"q1", "q2", "q3"}) {
    const auto got = blocks[0].Column(c), want = csv.Numbers(c);
    EXPECT_NEAR(MaxOf(got), kDeg * MaxOf(want), 1e-12) << c;
    EXPECT_NEAR(MinOf(got), kDeg * MinOf(want), 1e-12) << c;
  }
}

// ---------------------------------------------------------------------------------------------
// animate

struct SvgFrame {
  int index = 0;
  double t = 0;
  std::string stamp;
  std::array<Pt, 4> joints{};
  int circles = 0;
};

std::vector<SvgFrame> ReadSvgFrames(const std::string& svg) {
  std::vector<SvgFrame> out;
  static const std::regex frame(
      R"re(<g class="frame" id="frame([0-9]+)" data-t="([^"]+)"[^>]*>(.*?)</g>)re");
  static const std::regex circle(R"re(<circle cx="(-?[0-9.]+)" cy="(-?[0-9.]+)")re");
  static const std::regex stamp(R"re(>(t = [0-9.]+ s)[^<]*<)re");
  for (const std::string& line : Lines(svg)) {
    std::smatch m;
    if (!std::regex_search(line, m, frame)) continue;
    SvgFrame f;
    f.index = std::stoi(m[1]);
    f.t = std::stod(m[2]);
    const std::string body = m[3];
    for (auto it = std::sregex_iterator(body.begin(), body.end(), circle);
         it != std::sregex_iterator(); ++it) {
      if (f.circles < 4)
        f.joints[static_cast<std::size_t>(f.circles)] = {std::stod((*it)[1]), std::stod((*it)[2])};
      ++f.circles;
    }
    std::smatch s;
    if (std::regex_search(body, s, stamp)) f.stamp = s[1];
    out.push_back(f);
  }
  return out;
}

// ffprobe's view of a video's first stream: key=value
std::map<std::string, std::string> Probe(const fs::path& file, const fs::path& dir) {
  const auto r = Shell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=width,height,nb_read_frames,r_frame_rate:format_tags=comment -of default=nw=1 '" +
          file.string() + "'",
      dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, std::string> out;
  for (const std::string& line : Lines(r.out)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos && !out.count(line.substr(0, eq)))
      out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

// every frame of a video decoded by ffmpeg to RGB, 3 bytes a pixel
std::vector<std::string> DecodeFrames(const fs::path& file, int width, int height,
                                      const fs::path& dir) {
  const fs::path raw = dir / (file.filename().string() + ".rgb");
  const auto r =
      Shell("ffmpeg -v error -i '" + file.string() +
                "' -fps_mode passthrough -f rawvideo -pix_fmt rgb24 -y '" + raw.string() + "'",
            dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = ReadFile(raw);
  const std::size_t size = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
  EXPECT_EQ(bytes.size() % size, 0u);
  std::vector<std::string> frames;
  for (std::size_t at = 0; at + size <= bytes.size(); at += size)
    frames.push_back(bytes.substr(at, size));
  return frames;
}

// the centre of the pixels of `colour` (within `tol` per channel) between the top band (time
// stamp) and the bottom band (force bar, footer) of a frame
struct Blob {
  Pt centre;
  std::size_t pixels = 0;
};
Blob FindColour(const std::string& rgb, int width, int height, std::uint32_t colour, int tol) {
  Blob b;
  double sx = 0, sy = 0;
  const int r0 = static_cast<int>((colour >> 16) & 0xFF),
            g0 = static_cast<int>((colour >> 8) & 0xFF), b0 = static_cast<int>(colour & 0xFF);
  for (int y = 40; y < height - 64; ++y)
    for (int x = 0; x < width; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(x)) *
                            3;
      const int r = static_cast<unsigned char>(rgb[i]), g = static_cast<unsigned char>(rgb[i + 1]),
                bl = static_cast<unsigned char>(rgb[i + 2]);
      if (std::abs(r - r0) <= tol && std::abs(g - g0) <= tol && std::abs(bl - b0) <= tol) {
        sx += x + 0.5;
        sy += y + 0.5;
        ++b.pixels;
      }
    }
  if (b.pixels) b.centre = {sx / static_cast<double>(b.pixels), sy / static_cast<double>(b.pixels)};
  return b;
}

// the documented frame count: ceil(D fps / speed) + 1, both ends included
TEST(VizAnimate, SvgFrameCountAndTimesFollowDurationFrameRateAndSpeed) {
  const fs::path dir = TempDir("viz_anim_count");
  MakeResult(dir, "fis", kFisConfig);
  struct Case {
    double fps, speed;
    std::size_t frames;  // D = 0.5 s
  };
  for (const Case c : {Case{10, 1, 6}, Case{25, 1, 14}, Case{10, 0.5, 11}, Case{4, 2, 2}}) {
    SCOPED_TRACE(fmt::format("fps {} speed {}", c.fps, c.speed));
    const std::string out = fmt::format("a_{}_{}.svg", c.fps, c.speed);
    const auto r =
        RunCli(fmt::format("animate fis.csv -o {} --fps {} --speed {} --width 400 --height 300",
                           out, c.fps, c.speed),
               dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(XmlWellFormed(dir / out));
    const std::string svg = ReadFile(dir / out);
    EXPECT_EQ(SvgAttribute(svg, "width"), "400");
    EXPECT_EQ(SvgAttribute(svg, "height"), "300");
    const auto frames = ReadSvgFrames(svg);
    ASSERT_EQ(frames.size(), c.frames);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      EXPECT_EQ(frames[k].index, static_cast<int>(k));
      EXPECT_EQ(frames[k].circles, 4);
      const double want = std::min(0.5, static_cast<double>(k) * c.speed / c.fps);
      EXPECT_NEAR(frames[k].t, want, 1e-12) << k;
      EXPECT_EQ(frames[k].stamp, fmt::format("t = {:.3f} s", want)) << k;
    }
    EXPECT_EQ(frames.back().t, 0.5);  // the last frame is the last row
    EXPECT_NE(r.err.find(fmt::format("{} frames", c.frames)), std::string::npos) << r.err;
  }
}

TEST(VizAnimate, SvgFirstAndLastFramesAreTheFirstAndLastPoses) {
  const fs::path dir = TempDir("viz_anim_svg_pose");
  MakeResult(dir, "fis", kFisConfig);
  const auto r = RunCli("animate fis.csv -o a.svg --fps 10 --width 400 --height 300", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = ReadFile(dir / "a.svg");
  const auto frames = ReadSvgFrames(svg);
  ASSERT_EQ(frames.size(), 6u);
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const auto q1 = csv.Numbers("q1"), q2 = csv.Numbers("q2"), q3 = csv.Numbers("q3");
  const std::size_t last = csv.rows() - 1;
  const PoseFit a = FitPose(frames.front().joints, q1[0], q2[0], q3[0]);
  const PoseFit b = FitPose(frames.back().joints, q1[last], q2[last], q3[last]);
  EXPECT_LT(a.worst_px, 0.01);  // the SVG has 3 decimals
  EXPECT_LT(b.worst_px, 0.01);
  // one map for the whole animation: the MCP joint fixed, one scale
  EXPECT_NEAR(a.origin.x, b.origin.x, 1e-3);
  EXPECT_NEAR(a.origin.y, b.origin.y, 1e-3);
  EXPECT_NEAR(a.scale, b.scale, 1e-4 * a.scale);
  EXPECT_GT(a.scale, 500.0);  // the finger is not drawn tiny: 0.09 m spans > 45 px
  // the poses differ (the finger moved), and every joint of every frame is inside the picture
  EXPECT_GT(std::hypot(frames.front().joints[3].x - frames.back().joints[3].x,
                       frames.front().joints[3].y - frames.back().joints[3].y),
            10.0);
  for (const auto& f : frames)
    for (const Pt& p : f.joints) {
      EXPECT_GT(p.x, 0.0);
      EXPECT_LT(p.x, 400.0);
      EXPECT_GT(p.y, 40.0);          // below the time stamp band
      EXPECT_LT(p.y, 300.0 - 64.0);  // above the force bar
    }
  // the run record and the version
  const std::string meta = SvgMetadata(svg);
  EXPECT_NE(meta.find(VersionLine(dir)), std::string::npos);
  EXPECT_NE(meta.find(ReadFile(dir / "fis.config.toml")), std::string::npos);
}

// the colour map as docs/visualisation.md documents it: five stops at 0, 1/4, 1/2, 3/4, 1,
// linear in RGB between them, channels rounded
std::array<int, 3> DocumentedColour(double f) {
  const int stops[5][3] = {
      {59, 76, 192}, {124, 159, 249}, {221, 221, 221}, {245, 156, 125}, {180, 4, 38}};
  f = std::clamp(f, 0.0, 1.0);
  const int i = std::min(3, static_cast<int>(4 * f));
  const double w = 4 * f - i;
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] =
        static_cast<int>(std::lround(stops[i][k] + w * (stops[i + 1][k] - stops[i][k])));
  return c;
}

std::array<int, 3> FromHex(const std::string& hex) {
  EXPECT_EQ(hex.size(), 7u) << hex;
  const unsigned v = static_cast<unsigned>(std::stoul(hex.substr(1), nullptr, 16));
  return {static_cast<int>(v >> 16), static_cast<int>((v >> 8) & 0xFF), static_cast<int>(v & 0xFF)};
}

// the CSV's column at time t, linear between rows
double AtTime(const std::vector<double>& t, const std::vector<double>& v, double at) {
  const auto hi = std::upper_bound(t.begin(), t.end(), at);
  if (hi == t.begin()) return v.front();
  if (hi == t.end()) return v.back();
  const std::size_t i = static_cast<std::size_t>(hi - t.begin()) - 1;
  return v[i] + (at - t[i]) / (t[i + 1] - t[i]) * (v[i + 1] - v[i]);
}

// each frame's muscle colour, temperature marker and readout against the CSV's T and P
TEST(VizAnimate, SvgMuscleColourAndReadoutsFollowTheTemperatureAndPowerColumns) {
  const fs::path dir = TempDir("viz_anim_temperature");
  MakeResult(dir, "pis", kPisConfig);
  const auto r = RunCli("animate pis.csv -o a.svg --fps 20 --width 400 --height 300", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(XmlWellFormed(dir / "a.svg"));
  const std::string svg = ReadFile(dir / "a.svg");
  const CsvTable csv = CsvTable::Read(dir / "pis.csv");
  const auto t = csv.Numbers("t"), T = csv.Numbers("T"), P = csv.Numbers("P");
  const double lo = *std::min_element(T.begin(), T.end()),
               hi = *std::max_element(T.begin(), T.end());
  ASSERT_GT(hi - lo, 5.0);  // the muscle heats up: the colours differ
  // the colour bar's labels: the smallest and largest temperature of the run
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex(R"(class="colourbar-hi"[^>]*>([^<]+)<)")));
  EXPECT_EQ(m[1].str(), fmt::format("{:.1f}", hi));
  ASSERT_TRUE(std::regex_search(svg, m, std::regex(R"(class="colourbar-lo"[^>]*>([^<]+)<)")));
  EXPECT_EQ(m[1].str(), fmt::format("{:.1f}", lo));
  ASSERT_TRUE(
      std::regex_search(svg, m, std::regex(R"re(fill="url\(#tcpfinger-temperature\)"[^>]*)re")));
  ASSERT_TRUE(std::regex_search(
      svg, m,
      std::regex(
          R"re(x="([0-9.]+)" y="([0-9.]+)" width="([0-9.]+)" height="([0-9.]+)" fill="url)re")));
  const double bar_y0 = std::stod(m[2]), bar_h = std::stod(m[4]);
  // per frame
  static const std::regex frame(
      R"re(<g class="frame" id="frame([0-9]+)" data-t="([^"]+)"[^>]*>(.*?)</g>)re");
  static const std::regex muscle(R"re(class="muscle" fill="none" stroke="(#[0-9a-f]{6})")re");
  static const std::regex marker(R"re(class="marker" x1="[^"]+" y1="([^"]+)")re");
  static const std::regex readout(
      R"re(class="readout"[^>]*>T = ([0-9.]+) °C   P = ([0-9.]+) W<)re");
  int frames = 0;
  std::set<std::string> colours;
  for (const std::string& line : Lines(svg)) {
    if (!std::regex_search(line, m, frame)) continue;
    ++frames;
    const double at = std::stod(m[2]);
    const std::string body = m[3];
    SCOPED_TRACE(fmt::format("frame at t = {}", at));
    const double Tf = AtTime(t, T, at), Pf = AtTime(t, P, at);
    const double frac = (Tf - lo) / (hi - lo);
    std::smatch b;
    ASSERT_TRUE(std::regex_search(body, b, muscle)) << body;
    const auto seen = FromHex(b[1]), want = DocumentedColour(frac);
    colours.insert(b[1]);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(seen[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)], 1) << k;
    ASSERT_TRUE(std::regex_search(body, b, marker));
    EXPECT_NEAR(std::stod(b[1]), bar_y0 + (1 - frac) * bar_h, 0.006);
    ASSERT_TRUE(std::regex_search(body, b, readout)) << body;
    EXPECT_NEAR(std::stod(b[1]), Tf, 0.051);
    EXPECT_NEAR(std::stod(b[2]), Pf, 0.00051);
  }
  EXPECT_EQ(frames, 11);  // 0.5 s at 20 fps
  EXPECT_GT(colours.size(), 5u);
  // the first frame is the cold end of the map, the last the hot end (T rises throughout)
  EXPECT_EQ(T.front(), lo);
  EXPECT_EQ(T.back(), hi);
}

// a force-input run has no temperature: the muscle drawn grey, no colour bar, no readout
TEST(VizAnimate, SvgWithoutTemperatureHasNoColourBar) {
  const fs::path dir = TempDir("viz_anim_no_temperature");
  MakeResult(dir, "fis", kFisConfig);
  const auto r = RunCli("animate fis.csv -o a.svg --fps 10 --width 400 --height 300", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = ReadFile(dir / "a.svg");
  EXPECT_EQ(svg.find("colourbar"), std::string::npos);
  EXPECT_EQ(svg.find("class=\"readout\""), std::string::npos);
  EXPECT_EQ(svg.find("class=\"marker\""), std::string::npos);
  std::size_t muscles = 0;
  for (std::size_t at = svg.find("class=\"muscle\""); at != std::string::npos;
       at = svg.find("class=\"muscle\"", at + 1)) {
    ++muscles;
    const std::string grey = "class=\"muscle\" fill=\"none\" stroke=\"#aaaaaa\"";
    EXPECT_EQ(svg.substr(at, grey.size()), grey);
  }
  EXPECT_EQ(muscles, 6u);
}

// several actuators ([[actuator]]): one coil per muscle, each in the colour of its own
// temperature on the shared colour bar, one force bar per actuator with its value; every figure
// of `plot` and the report's peaks name each actuator
TEST(VizAnimate, EveryActuatorsMuscleAndForceAreDrawn) {
  const fs::path dir = TempDir("viz_anim_actuators");
  std::string cfg = ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/antagonist_pair.toml");
  cfg.replace(cfg.find("duration = 20.0"), 15, "duration = 12.0");
  WriteFile(dir / "pair.toml", cfg);
  ASSERT_EQ(RunCli("simulate pair.toml -o pair.csv", dir).exit_code, 0);
  const auto r = RunCli("animate pair.csv -o a.svg --fps 2 --speed 2", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(XmlWellFormed(dir / "a.svg"));
  const std::string svg = ReadFile(dir / "a.svg");
  const CsvTable csv = CsvTable::Read(dir / "pair.csv");
  const auto t = csv.Numbers("t");
  const std::array<std::vector<double>, 2> T = {csv.Numbers("T_flexor"), csv.Numbers("T_extensor")};
  const std::array<std::vector<double>, 2> F = {csv.Numbers("F_flexor"), csv.Numbers("F_extensor")};
  double lo = 1e300, hi = -1e300;
  for (const auto& v : T) {
    lo = std::min(lo, *std::min_element(v.begin(), v.end()));
    hi = std::max(hi, *std::max_element(v.begin(), v.end()));
  }
  static const std::regex frame(
      R"re(<g class="frame" id="frame([0-9]+)" data-t="([^"]+)"[^>]*>(.*?)</g>)re");
  static const std::regex muscle(R"re(class="muscle" fill="none" stroke="(#[0-9a-f]{6})")re");
  static const std::regex force(R"re(font-size="14">([0-9.]+) N</text>)re");
  int frames = 0, differ = 0;
  for (const std::string& line : Lines(svg)) {
    std::smatch m;
    if (!std::regex_search(line, m, frame)) continue;
    ++frames;
    const double at = std::stod(m[2]);
    const std::string body = m[3];
    SCOPED_TRACE(fmt::format("frame at t = {}", at));
    std::vector<std::string> strokes, forces;
    for (auto it = std::sregex_iterator(body.begin(), body.end(), muscle);
         it != std::sregex_iterator(); ++it)
      strokes.push_back((*it)[1]);
    for (auto it = std::sregex_iterator(body.begin(), body.end(), force);
         it != std::sregex_iterator(); ++it)
      forces.push_back((*it)[1]);
    ASSERT_EQ(strokes.size(), 2u);
    ASSERT_EQ(forces.size(), 2u);
    for (std::size_t a = 0; a < 2; ++a) {
      const auto want = DocumentedColour((AtTime(t, T[a], at) - lo) / (hi - lo));
      const auto seen = FromHex(strokes[a]);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(seen[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)], 1);
      EXPECT_NEAR(std::stod(forces[a]), AtTime(t, F[a], at), 0.00051);
    }
    differ += strokes[0] != strokes[1];
  }
  EXPECT_EQ(frames, 13);  // 12 s at 2 fps and 2x speed: 12 intervals
  EXPECT_GE(differ, 4);   // the flexor hot while the extensor is cold, and back
  EXPECT_NE(svg.find(">flexor</text>"), std::string::npos);
  EXPECT_NE(svg.find(">extensor</text>"), std::string::npos);
  // plot: both forces and both temperatures in their figures
  ASSERT_EQ(RunCli("plot pair.csv -o figs --format svg", dir).exit_code, 0);
  const std::string gp =
      ReadFile(dir / "figs" / "muscle.gp") + ReadFile(dir / "figs" / "torques.gp");
  for (const char* title : {"T flexor", "T extensor", "F flexor", "F extensor"})
    EXPECT_NE(gp.find(title), std::string::npos) << title;
  // report: each actuator's peak force
  ASSERT_EQ(RunCli("report pair.csv -o r.html", dir).exit_code, 0);
  const std::string html = ReadFile(dir / "r.html");
  for (std::size_t a = 0; a < 2; ++a) {
    const std::string name = a == 0 ? "flexor" : "extensor";
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        html, m, std::regex("peak tendon force F_" + name + " \\(N\\)</td><td>([0-9.e-]+)<")))
        << name;
    const double peak = *std::max_element(F[a].begin(), F[a].end());
    EXPECT_NEAR(std::stod(m[1]), peak, 1e-3 * peak);  // the report's 4 significant digits
    // each muscle's thermal audit: E_elec = E_loss + E_stored + W_active
    ASSERT_TRUE(std::regex_search(
        html, m, std::regex("relative residual \\(thermal_" + name + "\\)</td><td>([0-9.e+-]+)<")))
        << name;
    EXPECT_LT(std::stod(m[1]), 1e-9);
  }
}

// the drawn pixels: the muscle in the colour of its temperature, the colour bar's ends
TEST(VizAnimate, RenderedFramesShowTheMuscleInItsTemperatureColour) {
  const fs::path dir = TempDir("viz_anim_temperature_png");
  MakeResult(dir, "pis", kPisConfig);
  const CsvTable csv = CsvTable::Read(dir / "pis.csv");
  AnimateOptions o;
  o.width = 400;
  o.height = 300;
  o.fps = 10;
  const AnimationPlan plan = PlanAnimation(csv, o);
  const auto T = csv.Numbers("T");
  const double lo = *std::min_element(T.begin(), T.end()),
               hi = *std::max_element(T.begin(), T.end());
  const PixelRect bar = TemperatureBar(plan);
  Provenance pr;
  pr.version = "test";
  pr.result = "pis.csv";
  // pixels of a colour (within 2 per channel) left of the colour bar
  auto count = [&](const Image& im, const std::array<int, 3>& c) {
    std::size_t n = 0;
    for (int y = 40; y < im.height - 64; ++y)
      for (int x = 0; x < static_cast<int>(bar.x0) - 12; ++x) {
        const std::uint32_t v = im.At(x, y);
        if (std::abs(static_cast<int>(v >> 16) - c[0]) <= 2 &&
            std::abs(static_cast<int>((v >> 8) & 0xFF) - c[1]) <= 2 &&
            std::abs(static_cast<int>(v & 0xFF) - c[2]) <= 2)
          ++n;
      }
    return n;
  };
  const Image first = RenderFrame(plan, 0, pr),
              last = RenderFrame(plan, plan.frames.size() - 1, pr);
  const auto cold = DocumentedColour(0.0), hot = DocumentedColour(1.0);
  EXPECT_EQ(T.front(), lo);
  EXPECT_EQ(T.back(), hi);
  EXPECT_GT(count(first, cold), 100u);
  EXPECT_EQ(count(first, hot), 0u);
  EXPECT_GT(count(last, hot), 100u);
  EXPECT_EQ(count(last, cold), 0u);
  // the bar: hot at the top, cold at the bottom, the middle at the middle
  const int xc = static_cast<int>(bar.x0 + bar.w / 2);
  for (const double f : {0.02, 0.5, 0.98}) {
    const int y = static_cast<int>(bar.y0 + (1 - f) * bar.h);
    const std::uint32_t v = first.At(xc, y);
    const auto want = DocumentedColour(1 - (y + 0.5 - bar.y0) / bar.h);
    EXPECT_NEAR(static_cast<int>(v >> 16), want[0], 2) << f;
    EXPECT_NEAR(static_cast<int>((v >> 8) & 0xFF), want[1], 2) << f;
    EXPECT_NEAR(static_cast<int>(v & 0xFF), want[2], 2) << f;
  }
}

// the run's objects: a circle drawn where it is (its outline at the radius, in the frame) and a
// plane's solid side; the CLI takes them from the run record
TEST(VizAnimate, ObjectsAreDrawnWhereTheRunHasThem) {
  const fs::path dir = TempDir("viz_anim_objects");
  MakeResult(dir, "fis", kFisConfig);
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  AnimateOptions o;
  o.width = 400;
  o.height = 300;
  o.fps = 10;
  AnimationObject circle;
  circle.circle = true;
  circle.center = {0.06, -0.05};
  circle.radius = 0.012;
  AnimationObject plane;
  plane.point = {0.0, -0.075};
  plane.normal = {0.0, 1.0};
  o.objects = {circle, plane};
  const AnimationPlan plan = PlanAnimation(csv, o);
  Provenance pr;
  pr.version = "test";
  pr.result = "fis.csv";
  const std::string svg = AnimationSvg(plan, pr);
  static const std::regex poly(
      R"re(<polygon class="object" fill="#[0-9a-f]{6}" points="([^"]+)")re");
  std::vector<std::vector<Pt>> shapes;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), poly); it != std::sregex_iterator();
       ++it) {
    std::vector<Pt> pts;
    std::istringstream in((*it)[1].str());
    for (std::string xy; in >> xy;) {
      const auto comma = xy.find(',');
      pts.push_back({std::stod(xy.substr(0, comma)), std::stod(xy.substr(comma + 1))});
    }
    shapes.push_back(pts);
  }
  ASSERT_EQ(shapes.size(), 2u);
  const Point c = plan.ToPixel(circle.center);
  for (const Pt& q : shapes[0]) {
    EXPECT_NEAR(std::hypot(q.x - c.x, q.y - c.y), circle.radius * plan.scale, 0.01);
    EXPECT_GT(q.x, 0.0);  // the whole circle in the frame
    EXPECT_LT(q.x, 400.0);
    EXPECT_GT(q.y, 0.0);
    EXPECT_LT(q.y, 300.0);
  }
  // the plane's side: below y = -0.075 m, down to the frame's bottom
  const double y_surface = plan.ToPixel(plane.point).y;
  double deepest = 0;
  for (const Pt& q : shapes[1]) {
    EXPECT_GE(q.y, y_surface - 0.01);
    deepest = std::max(deepest, q.y);
  }
  EXPECT_NEAR(deepest, 300.0, 1e-9);
  // the grasp example through the CLI: its cylinder from the run record
  const std::string example =
      std::string(TCPFINGER_SOURCE_DIR) + "/examples/grasp_cylinder_1W.toml";
  auto r = RunCli("simulate '" + example + "' -o grasp.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("animate grasp.csv -o grasp.svg --fps 2 --width 320 --height 240", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir / "grasp.svg").find("<polygon class=\"object\""), std::string::npos);
}

TEST(VizAnimate, GifHasFrameCountSizeRateAndShowsTheFirstAndLastPoses) {
  const fs::path dir = TempDir("viz_anim_gif");
  MakeResult(dir, "fis", kFisConfig);
  constexpr int W = 320, H = 240;
  auto r =
      RunCli(fmt::format("animate fis.csv -o a.gif --fps 10 --width {} --height {}", W, H), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // the same plan as an SVG, for the drawn joint positions
  r = RunCli(fmt::format("animate fis.csv -o a.svg --fps 10 --width {} --height {}", W, H), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto plan = ReadSvgFrames(ReadFile(dir / "a.svg"));
  ASSERT_EQ(plan.size(), 6u);
  // GIF header: logical screen size (little-endian), and what ffprobe reads
  const std::string gif = ReadFile(dir / "a.gif");
  ASSERT_GT(gif.size(), 13u);
  EXPECT_EQ(gif.substr(0, 6), "GIF89a");
  EXPECT_EQ(static_cast<unsigned char>(gif[6]) | (static_cast<unsigned char>(gif[7]) << 8), W);
  EXPECT_EQ(static_cast<unsigned char>(gif[8]) | (static_cast<unsigned char>(gif[9]) << 8), H);
  auto probe = Probe(dir / "a.gif", dir);
  EXPECT_EQ(probe["width"], std::to_string(W));
  EXPECT_EQ(probe["height"], std::to_string(H));
  EXPECT_EQ(probe["nb_read_frames"], "6");  // 0.5 s x 10 fps + 1
  EXPECT_EQ(probe["r_frame_rate"], "10/1");
  // the run record in a GIF comment
  EXPECT_NE(gif.find(VersionLine(dir)), std::string::npos);
  EXPECT_NE(gif.find("duration = 0.5"), std::string::npos);
  // decoded frames: the joints where forward kinematics of the first and last q puts them
  const auto frames = DecodeFrames(dir / "a.gif", W, H, dir);
  ASSERT_EQ(frames.size(), 6u);
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const auto q1 = csv.Numbers("q1"), q2 = csv.Numbers("q2"), q3 = csv.Numbers("q3");
  const std::size_t last = csv.rows() - 1;
  std::array<PoseFit, 2> fits{};
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE(k == 0 ? "first frame" : "last frame");
    const std::string& rgb = k == 0 ? frames.front() : frames.back();
    const SvgFrame& want = k == 0 ? plan.front() : plan.back();
    std::array<Pt, 4> seen{};
    for (std::size_t j = 0; j < 4; ++j) {
      const Blob b = FindColour(rgb, W, H, kJointColours[j], 12);
      EXPECT_GT(b.pixels, 20u) << "joint " << j;
      seen[j] = b.centre;
      EXPECT_NEAR(b.centre.x, want.joints[j].x, 1.0) << "joint " << j;
      EXPECT_NEAR(b.centre.y, want.joints[j].y, 1.0) << "joint " << j;
    }
    const std::size_t row = k == 0 ? 0 : last;
    fits[static_cast<std::size_t>(k)] = FitPose(seen, q1[row], q2[row], q3[row]);
    EXPECT_LT(fits[static_cast<std::size_t>(k)].worst_px, 1.5);
  }
  EXPECT_NEAR(fits[0].scale, fits[1].scale, 0.03 * fits[0].scale);
}

TEST(VizAnimate, Mp4HasFrameCountSizeRateAndTheRunRecord) {
  const fs::path dir = TempDir("viz_anim_mp4");
  MakeResult(dir, "fis", kFisConfig);
  auto r = RunCli("animate fis.csv -o a.mp4 --fps 12 --width 320 --height 240", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto probe = Probe(dir / "a.mp4", dir);
  EXPECT_EQ(probe["width"], "320");
  EXPECT_EQ(probe["height"], "240");
  EXPECT_EQ(probe["nb_read_frames"], "7");  // 0.5 s x 12 fps + 1
  EXPECT_EQ(probe["r_frame_rate"], "12/1");
  EXPECT_NE(probe["TAG:comment"].find(VersionLine(dir)), std::string::npos) << probe["TAG:comment"];
  // the last frame shows the last pose (lossy video: a looser colour match)
  const auto frames = DecodeFrames(dir / "a.mp4", 320, 240, dir);
  ASSERT_EQ(frames.size(), 7u);
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const std::size_t last = csv.rows() - 1;
  std::array<Pt, 4> seen{};
  for (std::size_t j = 0; j < 4; ++j)
    seen[j] = FindColour(frames.back(), 320, 240, kJointColours[j], 40).centre;
  EXPECT_LT(FitPose(seen, csv.Numbers("q1")[last], csv.Numbers("q2")[last], csv.Numbers("q3")[last])
                .worst_px,
            2.0);
  // H.264 in yuv420p needs an even size: bad input, nothing written
  r = RunCli("animate fis.csv -o odd.mp4 --width 321 --height 240", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_FALSE(fs::exists(dir / "odd.mp4"));
}

// ---------------------------------------------------------------------------------------------
// report

// the cells of the table row whose first cell starts with `name`
std::vector<double> RowNumbers(const std::string& html, const std::string& table_id,
                               const std::string& name) {
  const auto a = html.find("<table id=\"" + table_id + "\">");
  EXPECT_NE(a, std::string::npos) << table_id;
  if (a == std::string::npos) return {};
  const std::string table = html.substr(a, html.find("</table>", a) - a);
  const auto row = table.find("<tr><td class=\"name\">" + name);
  EXPECT_NE(row, std::string::npos) << table_id << ": " << name;
  if (row == std::string::npos) return {};
  const std::string tr = table.substr(row, table.find("</tr>", row) - row);
  static const std::regex cell(R"(<td>([^<]*)</td>)");
  std::vector<double> v;
  for (auto it = std::sregex_iterator(tr.begin(), tr.end(), cell); it != std::sregex_iterator();
       ++it) {
    double x = 0;
    if (ParseDouble((*it)[1], x)) v.push_back(x);
  }
  return v;
}

// n significant digits
void ExpectSig(double shown, double want, const std::string& what, int digits = 4) {
  EXPECT_NEAR(shown, want,
              0.51 * std::pow(10.0, 1 - digits) * std::max(std::abs(want), 1e-300) + 1e-15)
      << what;
}

// the HTML has no reference to anything outside itself
void ExpectSelfContained(const std::string& html) {
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("//www."), std::string::npos);
  for (const char* tag :
       {"<link", "<iframe", "<object", "<embed", "<audio", "<video", "@import", "url("})
    EXPECT_EQ(html.find(tag), std::string::npos) << tag;
  // (a scan, not std::regex: the inlined figures are long)
  int refs = 0;
  for (const std::string name : {"src", "href", "action", "poster"}) {
    for (std::size_t at = html.find(name + "="); at != std::string::npos;
         at = html.find(name + "=", at + 1)) {
      if (at == 0 || !std::isspace(static_cast<unsigned char>(html[at - 1]))) continue;
      std::string value = html.substr(at + name.size() + 1, 64);
      if (!value.empty() && (value[0] == '"' || value[0] == '\'')) value.erase(0, 1);
      EXPECT_TRUE(value.rfind("data:", 0) == 0 || value.rfind("#", 0) == 0) << name << "=" << value;
      ++refs;
    }
  }
  EXPECT_GT(refs, 0);
  EXPECT_NE(html.find("default-src 'none'"), std::string::npos);  // and the browser enforces it
}

TEST(VizReport, SelfContainedWithConfigVersionFiguresAndSummary) {
  const fs::path dir = TempDir("viz_report");
  MakeResult(dir, "fis", kFisConfig);
  const auto r = RunCli("report fis.csv -o report.html", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // one file: nothing else written beside it
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"fis.toml", "fis.csv", "fis.config.toml", "report.html",
                                          "cli_stdout.txt", "cli_stderr.txt"}));
  const std::string html = ReadFile(dir / "report.html");
  ExpectSelfContained(html);
  const std::string version = VersionLine(dir);
  const std::string record = ReadFile(dir / "fis.config.toml");
  // the program version and the config
  EXPECT_NE(html.find("<span id=\"version\">" + version + "</span>"), std::string::npos);
  EXPECT_NE(html.find("<meta name=\"generator\" content=\"" + version + "\">"), std::string::npos);
  const std::string pre = "<pre id=\"config-text\">";
  const auto c0 = html.find(pre);
  ASSERT_NE(c0, std::string::npos);
  EXPECT_EQ(XmlUnescape(html.substr(c0 + pre.size(), html.find("</pre>", c0) - c0 - pre.size())),
            record);
  // the figures, inlined as SVG data, each well formed and carrying the run record
  const std::string fig_open = "<figure id=\"fig-", data_open = "src=\"data:image/svg+xml;base64,";
  std::set<std::string> names;
  for (std::size_t at = html.find(fig_open); at != std::string::npos;
       at = html.find(fig_open, at + 1)) {
    const std::size_t name_end = html.find('"', at + fig_open.size());
    const std::size_t data = html.find(data_open, at);
    ASSERT_NE(data, std::string::npos);
    EXPECT_LT(data, html.find("</figure>", at));
    const std::size_t data_end = html.find('"', data + data_open.size());
    const std::string name = html.substr(at + fig_open.size(), name_end - at - fig_open.size());
    SCOPED_TRACE(name);
    names.insert(name);
    const std::string b64 =
        html.substr(data + data_open.size(), data_end - data - data_open.size());
    EXPECT_EQ(
        b64.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="),
        std::string::npos);
    const std::string svg = DecodeBase64(b64);
    const fs::path f = dir / ("decoded_" + name + ".svg");
    WriteFile(f, svg);
    EXPECT_TRUE(XmlWellFormed(f));
    EXPECT_EQ(SvgAttribute(svg, "width"), "1000");
    EXPECT_NE(SvgMetadata(svg).find(record), std::string::npos);
    EXPECT_NE(SvgMetadata(svg).find(version), std::string::npos);
    EXPECT_GE(ReadSvgCurves(svg).size(), 3u);
    static const std::regex href(R"re(href=['"]([^'"]*))re");
    for (auto h = std::sregex_iterator(svg.begin(), svg.end(), href); h != std::sregex_iterator();
         ++h)
      EXPECT_EQ((*h)[1].str().rfind('#', 0), 0u) << (*h)[0];
  }
  EXPECT_EQ(names, (std::set<std::string>{"angles", "velocities", "torques", "path", "energy"}));
  // the summary numbers, from the CSV
  const CsvTable csv = CsvTable::Read(dir / "fis.csv");
  const auto t = csv.Numbers("t");
  const std::size_t last = t.size() - 1;
  const char* joints[] = {"q1 (MCP)", "q2 (PIP)", "q3 (DIP)"};
  for (int j = 0; j < 3; ++j) {
    SCOPED_TRACE(joints[j]);
    const auto q = csv.Numbers(fmt::format("q{}", j + 1));
    const auto imax = static_cast<std::size_t>(std::max_element(q.begin(), q.end()) - q.begin());
    const auto imin = static_cast<std::size_t>(std::min_element(q.begin(), q.end()) - q.begin());
    const auto row = RowNumbers(html, "joint-summary", joints[j]);
    ASSERT_EQ(row.size(), 5u);
    ExpectSig(row[0], kDeg * q[imax], "peak angle");
    ExpectSig(row[1], t[imax], "time to peak");
    ExpectSig(row[2], kDeg * q[imin], "smallest angle");
    ExpectSig(row[3], t[imin], "time of the smallest angle");
    ExpectSig(row[4], kDeg * q[last], "final angle");
  }
  const auto F = csv.Numbers("F");
  const auto fmax = RowNumbers(html, "run-summary", "peak tendon force");
  ASSERT_EQ(fmax.size(), 2u);
  ExpectSig(fmax[0], MaxOf(F), "peak force");
  ExpectSig(fmax[1], t[static_cast<std::size_t>(std::max_element(F.begin(), F.end()) - F.begin())],
            "time of peak force");
  // energy audit, mJ: W_tendon = dE_mech + E_damp
  auto delta = [&](const char* c) {
    const auto v = csv.Numbers(c);
    return 1e3 * (v[last] - v[0]);
  };
  const double w = delta("W_tendon"), de = delta("E_mech"), ed = delta("E_damp");
  ExpectSig(RowNumbers(html, "energy-audit", "tendon work").at(0), w, "W_tendon", 6);
  ExpectSig(RowNumbers(html, "energy-audit", "change of mechanical energy").at(0), de, "dE_mech",
            6);
  ExpectSig(RowNumbers(html, "energy-audit", "damping loss").at(0), ed, "E_damp", 6);
  EXPECT_LT(std::abs(RowNumbers(html, "energy-audit", "residual").at(0)), 1e-6 * std::abs(w));
  EXPECT_LT(std::abs(w - de - ed), 1e-6 * std::abs(w));  // and the CSV itself balances
  EXPECT_LT(RowNumbers(html, "energy-audit", "relative residual").at(0), 1e-6);
  // the finger data for the slider: every row's joint positions, the first and the last exact
  EXPECT_NE(html.find("\"rows\":101"), std::string::npos);
}

TEST(VizReport, PowerInputShowsMaximumTemperatureAndTheThermalAudit) {
  const fs::path dir = TempDir("viz_report_pis");
  MakeResult(dir, "pis", kPisConfig);
  const auto r = RunCli("report pis.csv -o report.html --no-figures", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(dir / "report.html");
  ExpectSelfContained(html);
  EXPECT_EQ(html.find("<img"), std::string::npos);  // --no-figures
  const CsvTable csv = CsvTable::Read(dir / "pis.csv");
  const auto t = csv.Numbers("t"), T = csv.Numbers("T");
  const std::size_t last = t.size() - 1;
  const auto tmax = RowNumbers(html, "run-summary", "maximum muscle temperature");
  ASSERT_EQ(tmax.size(), 2u);
  ExpectSig(tmax[0], MaxOf(T), "max temperature");
  ExpectSig(tmax[1], t[static_cast<std::size_t>(std::max_element(T.begin(), T.end()) - T.begin())],
            "time of max T");
  EXPECT_GT(MaxOf(T), 25.5);  // the 1 W heated the muscle
  const auto P = RowNumbers(html, "run-summary", "peak electrical power");
  ASSERT_FALSE(P.empty());
  ExpectSig(P[0], 1.0, "peak power");
  auto delta = [&](const char* c) {
    const auto v = csv.Numbers(c);
    return 1e3 * (v[last] - v[0]);
  };
  // E_elec = E_loss + E_stored + W_active (work drawn from the heat)
  const double e = delta("E_elec"), l = delta("E_loss"), s = delta("E_stored"),
               wa = delta("W_active");
  ExpectSig(RowNumbers(html, "energy-audit", "electrical energy").at(0), e, "E_elec", 6);
  ExpectSig(RowNumbers(html, "energy-audit", "heat lost").at(0), l, "E_loss", 6);
  ExpectSig(RowNumbers(html, "energy-audit", "heat stored").at(0), s, "E_stored", 6);
  ExpectSig(RowNumbers(html, "energy-audit", "active work").at(0), wa, "W_active", 6);
  EXPECT_NEAR(e, 500.0, 1e-3);  // 1 W for 0.5 s
  EXPECT_LT(std::abs(e - l - s - wa), 1e-4 * e);
  EXPECT_LT(RowNumbers(html, "energy-audit", "relative residual (thermal)").at(0), 1e-4);
}

// ---------------------------------------------------------------------------------------------
// missing and failing tools: one clear line naming the Debian package, exit code 2, no output
// file, and `simulate --plot` keeps its CSV

void ExpectOneLineNaming(const CliResult& r, const std::string& package) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(lines[0].find("Debian package " + package), std::string::npos) << r.err;
  EXPECT_NE(lines[0].find("apt-get install " + package), std::string::npos) << r.err;
}

TEST(VizTools, MissingGnuplotNamesItsPackageAndSimulatePlotKeepsTheCsv) {
  const fs::path dir = TempDir("viz_no_gnuplot");
  MakeResult(dir, "fis", kFisConfig);  // with the normal PATH: the reference CSV
  const std::string reference = ReadFile(dir / "fis.csv");
  ASSERT_FALSE(reference.empty());
  const fs::path bin = BinDirWith(dir / "bin", {"ffmpeg", "ffprobe"});
  ScopedPath path(bin.string() + ":/nonexistent-dir");
  // plot
  auto r = RunCli("plot fis.csv -o figs", dir);
  ExpectOneLineNaming(r, "gnuplot-nox");
  EXPECT_NE(r.err.find("gnuplot not found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "figs"));
  // report (figures need gnuplot); without figures it works
  r = RunCli("report fis.csv -o report.html", dir);
  ExpectOneLineNaming(r, "gnuplot-nox");
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  r = RunCli("report fis.csv -o report.html --no-figures", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  // simulate --plot: the CSV and its run record are written whole, then the plot fails
  r = RunCli("simulate fis.toml -o again.csv --plot figs", dir);
  ExpectOneLineNaming(r, "gnuplot-nox");
  EXPECT_NE(r.err.find("again.csv"), std::string::npos)
      << "the message says the CSV was written: " << r.err;
  EXPECT_EQ(ReadFile(dir / "again.csv"), reference);
  EXPECT_TRUE(fs::exists(dir / "again.config.toml"));
  EXPECT_FALSE(fs::exists(dir / "figs"));
  // to standard output: the whole CSV still comes out
  r = RunCli("simulate fis.toml --plot figs", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, reference);
}

TEST(VizTools, MissingFfmpegNamesItsPackageAndSvgNeedsNoTool) {
  const fs::path dir = TempDir("viz_no_ffmpeg");
  MakeResult(dir, "fis", kFisConfig);
  const fs::path bin = BinDirWith(dir / "bin", {"gnuplot"});
  ScopedPath path(bin.string() + ":/nonexistent-dir");
  for (const char* out : {"a.gif", "a.mp4"}) {
    SCOPED_TRACE(out);
    const auto r =
        RunCli(std::string("animate fis.csv -o ") + out + " --width 320 --height 240", dir);
    ExpectOneLineNaming(r, "ffmpeg");
    EXPECT_NE(r.err.find("ffmpeg not found"), std::string::npos) << r.err;
  }
  const auto r = RunCli("animate fis.csv -o a.svg --width 320 --height 240", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // nothing else was left behind: no GIF, MP4, partial file or palette
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"bin", "fis.toml", "fis.csv", "fis.config.toml", "a.svg",
                                          "cli_stdout.txt", "cli_stderr.txt"}));
}

TEST(VizTools, AFailingToolIsOneLineAndExitCode2) {
  const fs::path dir = TempDir("viz_failing_tool");
  MakeResult(dir, "fis", kFisConfig);
  const std::string reference = ReadFile(dir / "fis.csv");
  // a gnuplot and an ffmpeg that print several lines and fail
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  for (const char* tool : {"gnuplot", "ffmpeg"}) {
    WriteFile(bin / tool,
              "#!/bin/sh\n/bin/cat > /dev/null\necho \"first line of the failure\"\necho \"second "
              "line\" >&2\nexit 3\n");
    fs::permissions(bin / tool, fs::perms::owner_all);
  }
  ScopedPath path(bin.string());
  auto r = RunCli("plot fis.csv -o figs", dir);
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("gnuplot failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("second line"), std::string::npos)
      << "the tool's own message is kept: " << r.err;
  // a failed plot leaves none of its figure files (data and scripts included) behind, and
  // creates no folder
  EXPECT_FALSE(fs::exists(dir / "figs"));
  EXPECT_EQ(HiddenTemporaries(dir), std::vector<std::string>{});
  r = RunCli("simulate fis.toml -o again.csv --plot figs", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_EQ(ReadFile(dir / "again.csv"), reference);
  for (const char* out : {"a.gif", "a.mp4"}) {
    SCOPED_TRACE(out);
    r = RunCli(std::string("animate fis.csv -o ") + out + " --width 320 --height 240", dir);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find("ffmpeg failed"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / out));
    EXPECT_FALSE(fs::exists(dir / (std::string(out) + ".partial")));
    EXPECT_FALSE(fs::exists(dir / (std::string(out) + ".palette.png")));
  }
}

// plot --experiment checks an experiment as compare and fit do (one reader, one check): no
// rows, a time that stands still or goes back are refused with the same message, and no
// folder is made
TEST(VizPlot, AnExperimentIsCheckedAsCompareChecksIt) {
  const fs::path dir = TempDir("viz_exp_checks");
  MakeResult(dir, "fis", kFisConfig);
  WriteFile(dir / "none.csv", "t,q1\n");
  WriteFile(dir / "back.csv", "t,q1\n0,0\n0.2,1\n0.1,2\n");
  WriteFile(dir / "still.csv", "t,q1\n0,0\n0.1,1\n0.1,2\n");
  for (const std::string e : {"none.csv", "back.csv", "still.csv"}) {
    SCOPED_TRACE(e);
    const auto p = RunCli("plot fis.csv -o figs --experiment " + e, dir);
    const auto c = RunCli("compare fis.csv " + e, dir);
    EXPECT_EQ(p.exit_code, 2) << p.err;
    EXPECT_EQ(c.exit_code, 2) << c.err;
    EXPECT_EQ(p.err, c.err);
    EXPECT_EQ(Lines(p.err).size(), 1u) << p.err;
  }
  EXPECT_FALSE(fs::exists(dir / "figs"));
}

// finite but huge values: a clear refusal naming file, line and column (gnuplot's own
// arithmetic overflows near 1e308: "undefined variable: inf"), or, below the limit, a figure
TEST(VizPlot, HugeValuesAreRefusedClearlyOrPlotted) {
  const fs::path dir = TempDir("viz_huge");
  WriteFile(dir / "huge.csv", "t,q1,q2,q3\n0,0,0,0\n1,1e308,1,-1e308\n");
  auto r = RunCli("plot huge.csv -o figs --only angles", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err,
            "error: huge.csv:3: column 'q1': 1e+308 is too large to plot (a figure draws values up "
            "to 1e300 deg "
            "in magnitude)\n");
  EXPECT_FALSE(fs::exists(dir / "figs"));
  WriteFile(dir / "big.csv", "t,q1,q2,q3\n0,0,0,0\n1,1e295,1,-1e295\n");
  r = RunCli("plot big.csv -o figs --only angles", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto ranges = ReadRanges(dir / "figs/angles.ranges");
  EXPECT_NEAR(ranges.at("y")[1], 1e295 * kDeg, 1e285);
}

// ---------------------------------------------------------------------------------------------
// signals while a tool runs: tcpfinger stops and reaps the tool first, then removes its partial
// files, then dies by the signal. Every wait is on an observable condition (a file, a process),
// with a generous deadline; nothing sleeps for a guessed time.

// starts the CLI with `args` in `dir` (stdout to /dev/null, stderr to dir/spawn_stderr.txt), with
// PATH set to `path` unless it is empty
pid_t SpawnCli(const std::vector<std::string>& args, const fs::path& dir,
               const std::string& path = "") {
  std::vector<std::string> argv{TCPFINGER_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> c;
  for (auto& a : argv) c.push_back(a.data());
  c.push_back(nullptr);
  const std::string err = (dir / "spawn_stderr.txt").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDWR);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || fd < 0 || ::chdir(dir.c_str()) != 0 || ::dup2(in, 0) < 0 || ::dup2(in, 1) < 0 ||
        ::dup2(fd, 2) < 0)
      ::_exit(126);
    if (!path.empty()) ::setenv("PATH", path.c_str(), 1);
    ::execv(c[0], c.data());
    ::_exit(127);
  }
  return pid;
}

// the children of `parent` with their command names (from /proc/PID/stat: "pid (comm) state ppid
// ...")
std::vector<std::pair<pid_t, std::string>> ChildrenOf(pid_t parent) {
  std::vector<std::pair<pid_t, std::string>> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");  // /proc files have no size: read as a stream
    std::string stat;
    std::getline(in, stat);
    const auto open = stat.find('('), close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 1));
    std::string state;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) out.emplace_back(std::stoi(name), stat.substr(open + 1, close - open - 1));
  }
  return out;
}

// polls `ready` every 10 ms until it holds (true) or `process` has exited or 120 s have passed
// (false); the deadline is only a safety net
template <class F>
bool WaitWhileRunning(pid_t process, F&& ready) {
  for (int i = 0; i < 12000; ++i) {
    if (ready()) return true;
    int status = 0;
    if (::waitpid(process, &status, WNOHANG) == process) return false;
    ::usleep(10000);
  }
  return false;
}

bool Alive(pid_t pid) { return ::kill(pid, 0) == 0; }

// SIGTERM to `cli`, then its exit status; true if it died by SIGTERM
bool TerminateAndReap(pid_t cli) {
  EXPECT_EQ(::kill(cli, SIGTERM), 0);
  int status = 0;
  EXPECT_EQ(::waitpid(cli, &status, 0), cli);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM;
}

// every file of a folder with its bytes
std::map<std::string, std::string> FolderContents(const fs::path& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    out[e.path().filename().string()] = ReadFile(e.path());
  return out;
}

// The tools are stand-ins that create their output, then say their pid (in a file that appears
// whole) and wait: the test signals tcpfinger only once the tool has written, so there is no
// race; a tool that outlived tcpfinger would still be alive (and would have written after the
// cleanup). An earlier plot's figures in the folder stay as they were.
TEST(VizTools, SigtermLeavesNoPartialFiles) {
  const fs::path dir = TempDir("viz_sigterm");
  MakeResult(dir, "fis", kFisConfig);
  ASSERT_EQ(RunCli("plot fis.csv -o figs --only angles", dir).exit_code,
            0);  // the previous figures
  const auto previous = FolderContents(dir / "figs");
  ASSERT_EQ(previous.size(), 5u);
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  const std::string pid_file = (dir / "tool.pid").string();
  const std::string slow = "#!/bin/sh\nfor a; do last=$a; done\n: > \"$last\"\necho $$ > '" +
                           pid_file + ".new' && /bin/mv '" + pid_file + ".new' '" + pid_file +
                           "'\nexec /bin/sleep 600\n";
  for (const char* tool : {"gnuplot", "ffmpeg"}) {
    WriteFile(bin / tool, slow);
    fs::permissions(bin / tool, fs::perms::owner_all);
  }
  const std::set<std::string> before = {
      "bin", "fis.toml", "fis.csv", "fis.config.toml", "figs", "cli_stdout.txt", "cli_stderr.txt"};
  struct Case {
    std::vector<std::string> args;
  };
  for (const Case& c :
       {Case{{"animate", "fis.csv", "-o", "a.mp4", "--width", "320", "--height", "240"}},
        Case{{"animate", "fis.csv", "-o", "a.gif", "--width", "320", "--height", "240"}},
        Case{{"plot", "fis.csv", "-o", "figs", "--only", "angles"}},
        Case{{"plot", "fis.csv", "-o", "new_figs"}}}) {
    SCOPED_TRACE(c.args[0] + " " + c.args[3]);
    fs::remove(pid_file);
    const pid_t cli = SpawnCli(c.args, dir, bin.string());
    ASSERT_TRUE(WaitWhileRunning(cli, [&] { return fs::exists(pid_file); }))
        << "the tool did not start: " << ReadFile(dir / "spawn_stderr.txt");
    const pid_t tool = std::stoi(ReadFile(pid_file));
    EXPECT_TRUE(TerminateAndReap(cli));
    EXPECT_FALSE(Alive(tool)) << "the tool " << tool << " is still running";
    if (Alive(tool)) ::kill(tool, SIGKILL);
    fs::remove(pid_file);
    fs::remove(dir / "spawn_stderr.txt");
    std::set<std::string> files;
    for (const auto& e : fs::directory_iterator(dir)) files.insert(e.path().filename().string());
    EXPECT_EQ(
        files,
        before);  // no a.mp4(.partial), a.gif(.partial, .palette.png), new_figs, .figs.tmp.PID
    EXPECT_EQ(FolderContents(dir / "figs"), previous);
  }
}

// The same with the real gnuplot and ffmpeg: once the tool runs (for ffmpeg: once it has
// created the partial video), it is stopped (SIGSTOP, so that it cannot finish on its own
// meanwhile) and tcpfinger gets SIGTERM. The tool is gone afterwards (killed and reaped by
// tcpfinger, not left to the init process), and so are its files.
TEST(VizTools, SigtermStopsTheRealGnuplotAndFfmpeg) {
  const fs::path dir = TempDir("viz_sigterm_real");
  MakeResult(dir, "fis", kFisConfig);
  // enough rows that gnuplot draws for seconds
  std::string big = "t,q1,q2,q3\n";
  for (int i = 0; i < 100000; ++i)
    big += fmt::format("{},{},{},{}\n", i * 1e-4, std::sin(i * 1e-3), std::cos(i * 1e-3),
                       std::sin(2e-3 * i));
  WriteFile(dir / "big.csv", big);
  const std::set<std::string> before = {"fis.toml", "fis.csv",        "fis.config.toml",
                                        "big.csv",  "cli_stdout.txt", "cli_stderr.txt"};
  struct Case {
    std::vector<std::string> args;
    std::string tool, partial;
  };
  const std::vector<Case> cases = {
      {{"plot", "big.csv", "-o", "figs", "--only", "angles", "--max-points", "0"}, "gnuplot", ""},
      // 0.5 s at 240 fps and 1 % speed: 12,001 frames, many seconds of encoding
      {{"animate", "fis.csv", "-o", "a.mp4", "--width", "320", "--height", "240", "--fps", "240",
        "--speed", "0.01"},
       "ffmpeg",
       "a.mp4.partial"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.tool);
    const pid_t cli = SpawnCli(c.args, dir);
    pid_t tool = 0;
    ASSERT_TRUE(WaitWhileRunning(cli,
                                 [&] {
                                   for (const auto& [pid, comm] : ChildrenOf(cli))
                                     if (comm.rfind(c.tool, 0) == 0)
                                       tool = pid;  // gnuplot is gnuplot-nox on Debian
                                   return tool > 0 &&
                                          (c.partial.empty() || fs::exists(dir / c.partial));
                                 }))
        << c.tool << " was not seen running: " << ReadFile(dir / "spawn_stderr.txt");
    ASSERT_EQ(::kill(tool, SIGSTOP), 0);
    EXPECT_TRUE(TerminateAndReap(cli));
    EXPECT_FALSE(Alive(tool)) << c.tool << " (pid " << tool << ") is still there";
    if (Alive(tool)) ::kill(tool, SIGKILL);
    fs::remove(dir / "spawn_stderr.txt");
    std::set<std::string> files;
    for (const auto& e : fs::directory_iterator(dir)) files.insert(e.path().filename().string());
    EXPECT_EQ(files, before);
  }
}

// A plot that fails (gnuplot fails on the third figure) keeps the previous plot's figures in
// the folder byte for byte, and leaves no scratch folder; a plot into a new folder that fails
// creates no folder.
TEST(VizTools, AFailedPlotKeepsThePreviousFigures) {
  const fs::path dir = TempDir("viz_keep_previous");
  MakeResult(dir, "fis", kFisConfig);
  ASSERT_EQ(RunCli("plot fis.csv -o figs", dir).exit_code, 0);
  const auto previous = FolderContents(dir / "figs");
  ASSERT_GE(previous.size(), 20u);
  // a gnuplot that draws two figures, then fails
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  WriteFile(bin / "gnuplot",
            "#!/bin/sh\n"
            "case \"$1\" in torques.gp) echo 'broken' >&2; exit 1;; esac\nexec /usr/bin/gnuplot "
            "\"$@\"\n");
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  {
    ScopedPath path(bin.string() + ":/usr/bin:/bin");
    const auto r = RunCli("plot fis.csv -o figs", dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("gnuplot failed on figs/torques.gp"), std::string::npos) << r.err;
    const auto r2 = RunCli("plot fis.csv -o new/figs", dir);
    EXPECT_EQ(r2.exit_code, 2) << r2.err;
  }
  EXPECT_EQ(FolderContents(dir / "figs"), previous);
  EXPECT_FALSE(fs::exists(dir / "new")) << "a failed plot created its folder";
  EXPECT_EQ(HiddenTemporaries(dir), std::vector<std::string>{});
  // a plot that succeeds replaces the set: the new figures record the new result
  ASSERT_EQ(RunCli("simulate fis.toml -o fis.csv --set simulation.duration=0.3", dir).exit_code, 0);
  ASSERT_EQ(RunCli("plot fis.csv -o figs", dir).exit_code, 0);
  EXPECT_NE(FolderContents(dir / "figs"), previous);
  EXPECT_NE(ReadFile(dir / "figs/angles.dat").find("of 61 rows"), std::string::npos);
  EXPECT_EQ(HiddenTemporaries(dir), std::vector<std::string>{});
}

}  // namespace
}  // namespace tcpfinger
