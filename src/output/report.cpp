#include "tcpfinger/output/report.hpp"

#include <fmt/format.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>

#include "../io/json.hpp"
#include "../io/scratch_file.hpp"
#include "../io/text.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/output/animate.hpp"
#include "tcpfinger/output/plot.hpp"

namespace tcpfinger {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

const char* const kStyle = R"CSS(
body { font-family: "DejaVu Sans", Arial, sans-serif; margin: 0 auto; max-width: 1100px; padding: 0 16px 40px; color: #222; }
header { border-bottom: 2px solid #1f77b4; margin-bottom: 8px; }
h1 { margin: 16px 0 4px; font-size: 26px; }
h2 { margin-top: 28px; border-bottom: 1px solid #ddd; padding-bottom: 4px; }
.meta { color: #555; font-size: 14px; margin: 4px 0 10px; }
nav a { margin-right: 14px; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 14px; }
th, td { border: 1px solid #ccc; padding: 4px 10px; text-align: right; }
th { background: #f3f6fa; }
td.name, th.name { text-align: left; }
canvas { border: 1px solid #ccc; max-width: 100%; height: auto; display: block; }
.controls { display: flex; align-items: center; gap: 12px; margin: 8px 0; max-width: 722px; }
.controls input[type=range] { flex: 1; }
#time { font-family: "DejaVu Sans Mono", monospace; min-width: 11ch; }
figure { margin: 16px 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #555; font-size: 13px; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 10px; overflow-x: auto; font-size: 13px; }
.note { color: #8a4b00; }
)CSS";

// error capture first, so that anything later is recorded for the self-test
const char* const kErrorCapture = R"JS(
window.tcpfingerErrors = [];
window.addEventListener('error', function (e) {
  window.tcpfingerErrors.push('error: ' + (e.message || (e.target && e.target.tagName) || 'unknown'));
}, true);
window.addEventListener('unhandledrejection', function (e) {
  window.tcpfingerErrors.push('unhandled rejection: ' + e.reason);
});
document.addEventListener('securitypolicyviolation', function (e) {
  window.tcpfingerErrors.push('blocked by the content security policy: ' + e.blockedURI);
});
(function () {
  var original = console.error;
  console.error = function () {
    window.tcpfingerErrors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    return original.apply(console, arguments);
  };
})();
)JS";

const char* const kScript = R"JS(
(function () {
  'use strict';
  var D = JSON.parse(document.getElementById('finger-data').textContent);
  var canvas = document.getElementById('finger');
  // the self-test reads pixels back: a canvas kept for reading (no console warning about it)
  var ctx = canvas.getContext('2d', { willReadFrequently: true });
  var slider = document.getElementById('slider');
  var timeText = document.getElementById('time');
  var playButton = document.getElementById('play');
  var speedSelect = document.getElementById('speed');
  var n = D.t.length;
  var W = canvas.width, H = canvas.height;
  var COLOURS = D.colours;
  // the pixel map, as in the GIF/MP4 frames: every sample's joints and the palm fit, equal scales
  var xlo = -0.012, xhi = 0, ylo = -0.009, yhi = 0.009;
  for (var i = 0; i < n; i++) {
    for (var j = 0; j < 3; j++) {
      var x = D.pos[6 * i + 2 * j], y = D.pos[6 * i + 2 * j + 1];
      xlo = Math.min(xlo, x); xhi = Math.max(xhi, x); ylo = Math.min(ylo, y); yhi = Math.max(yhi, y);
    }
  }
  var TOP = 40, BOTTOM = 64, MARGIN = 16;
  var lw = Math.max(3, Math.round(Math.min(W, H) / 60)), radius = 0.9 * lw + 1, pad = MARGIN + radius;
  var aw = W - 2 * pad, ah = H - TOP - BOTTOM - 2 * pad;
  var s = Math.min(aw / (xhi - xlo), ah / (yhi - ylo));
  var ox = W / 2 - s * (xlo + xhi) / 2, oy = TOP + pad + ah / 2 + s * (ylo + yhi) / 2;
  function px(x, y) { return [ox + s * x, oy - s * y]; }
  function joints(i) {
    var b = 6 * i;
    return [[0, 0], [D.pos[b], D.pos[b + 1]], [D.pos[b + 2], D.pos[b + 3]], [D.pos[b + 4], D.pos[b + 5]]];
  }
  var drawn = null;
  function draw(i) {
    i = Math.max(0, Math.min(n - 1, i | 0));
    var m = joints(i), p = m.map(function (q) { return px(q[0], q[1]); });
    ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, W, H);
    var a = px(-0.012, 0.009), b = px(0, -0.009);
    ctx.fillStyle = '#cccccc'; ctx.fillRect(a[0], a[1], b[0] - a[0], b[1] - a[1]);
    // fingertip trace so far
    ctx.strokeStyle = '#a6cee3'; ctx.lineWidth = 2; ctx.lineJoin = 'round'; ctx.beginPath();
    for (var k = 0; k <= i; k++) {
      var tp = px(D.pos[6 * k + 4], D.pos[6 * k + 5]);
      if (k === 0) ctx.moveTo(tp[0], tp[1]); else ctx.lineTo(tp[0], tp[1]);
    }
    ctx.stroke();
    // links, joints
    ctx.strokeStyle = D.link; ctx.lineWidth = lw; ctx.lineCap = 'round'; ctx.beginPath();
    ctx.moveTo(p[0][0], p[0][1]);
    for (var j = 1; j < 4; j++) ctx.lineTo(p[j][0], p[j][1]);
    ctx.stroke();
    for (j = 0; j < 4; j++) {
      ctx.fillStyle = COLOURS[j]; ctx.beginPath(); ctx.arc(p[j][0], p[j][1], radius, 0, 2 * Math.PI); ctx.fill();
    }
    // time stamp, force bar, version
    ctx.fillStyle = '#000000'; ctx.font = 'bold 18px "DejaVu Sans", sans-serif';
    var label = 't = ' + D.t[i].toFixed(3) + ' s';
    ctx.fillText(label, 14, 27);
    var bx = 70, bw = Math.max(40, W - bx - 110), by = H - BOTTOM + 12, bh = 16;
    var frac = Math.max(0, Math.min(1, D.F[i] / D.Fmax));
    ctx.font = '14px "DejaVu Sans", sans-serif'; ctx.fillText('force', 14, by + 13);
    ctx.fillStyle = D.force; ctx.fillRect(bx, by, bw * frac, bh);
    ctx.strokeStyle = '#4d4d4d'; ctx.lineWidth = 1; ctx.strokeRect(bx + 0.5, by + 0.5, bw - 1, bh - 1);
    ctx.fillStyle = '#000000'; ctx.fillText(D.F[i].toFixed(3) + ' N', bx + bw + 8, by + 13);
    ctx.font = '11px "DejaVu Sans", sans-serif'; ctx.fillStyle = '#666666';
    ctx.fillText(D.footer, 14, H - 10);
    timeText.textContent = label;
    drawn = { index: i, pixels: p, metres: m };
    return drawn;
  }
  slider.max = String(n - 1);
  slider.addEventListener('input', function () { draw(Number(slider.value)); });
  // playback in (scaled) real time
  var playing = false, startWall = 0, startT = 0;
  function indexAt(t) {
    var lo = 0, hi = n - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (D.t[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function step(now) {
    if (!playing) return;
    var t = startT + (now - startWall) / 1000 * Number(speedSelect.value);
    var i = indexAt(t);
    slider.value = String(i); draw(i);
    if (i >= n - 1) { playing = false; playButton.textContent = 'Play'; return; }
    requestAnimationFrame(step);
  }
  playButton.addEventListener('click', function () {
    if (playing) { playing = false; playButton.textContent = 'Play'; return; }
    var i = Number(slider.value);
    if (i >= n - 1) i = 0;
    playing = true; playButton.textContent = 'Pause';
    startT = D.t[i]; startWall = performance.now();
    requestAnimationFrame(step);
  });
  draw(0);

  function selftest() {
    var out = [];
    function hex(c) { return '#' + [c[0], c[1], c[2]].map(function (v) { return ('0' + v.toString(16)).slice(-2); }).join(''); }
    function colourOk(pixels) {
      var ok = 1;
      for (var j = 0; j < 4; j++) {
        var d = ctx.getImageData(Math.round(pixels[j][0]), Math.round(pixels[j][1]), 1, 1).data;
        out.push('colour' + j + '=' + hex(d));
        if (hex(d) !== COLOURS[j]) ok = 0;
      }
      return ok;
    }
    function fmt(p) { return p.map(function (q) { return q[0] + ',' + q[1]; }).join(';'); }
    slider.value = '0'; slider.dispatchEvent(new Event('input'));
    var a = drawn, aText = timeText.textContent, aOk = colourOk(a.pixels);
    slider.value = slider.max; slider.dispatchEvent(new Event('input'));
    var b = drawn, bText = timeText.textContent, bOk = colourOk(b.pixels);
    var moved = 0;
    for (var j = 0; j < 4; j++) moved = Math.max(moved, Math.hypot(a.pixels[j][0] - b.pixels[j][0], a.pixels[j][1] - b.pixels[j][1]));
    var imgs = Array.prototype.slice.call(document.querySelectorAll('#figures img'));
    var loaded = imgs.filter(function (im) { return im.complete && im.naturalWidth > 0; }).length;
    out.push('samples=' + n, 'slider_max=' + slider.max,
             'first_index=' + a.index, 'first_time=' + aText, 'first_px=' + fmt(a.pixels), 'first_m=' + fmt(a.metres), 'first_colours_ok=' + aOk,
             'last_index=' + b.index, 'last_time=' + bText, 'last_px=' + fmt(b.pixels), 'last_m=' + fmt(b.metres), 'last_colours_ok=' + bOk,
             'moved_px=' + moved, 'figures=' + imgs.length, 'figures_loaded=' + loaded,
             'version=' + D.version);
    var errors = window.tcpfingerErrors;
    out.push('errors=' + errors.length);
    errors.forEach(function (e) { out.push('error=' + e); });
    out.push('status=done');
    var el = document.getElementById('selftest');
    el.textContent = out.join('\n');
    el.hidden = false;
  }
  if (location.hash === '#selftest') {
    if (document.readyState === 'complete') selftest(); else window.addEventListener('load', selftest);
  }
})();
)JS";

std::string H(const std::string& s) { return XmlEscape(s); }

std::string Num(double x, int sig = 4) { return fmt::format("{:.{}g}", x, sig); }

std::size_t ArgMax(const std::vector<double>& v) {
  return static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
}
std::size_t ArgMin(const std::vector<double>& v) {
  return static_cast<std::size_t>(std::min_element(v.begin(), v.end()) - v.begin());
}

std::string SummaryHtml(const ReportSummary& s) {
  std::string h;
  h += fmt::format("<p>{} rows from t = {} s to {} s.</p>\n", s.rows, Num(s.t_first, 6),
                   Num(s.t_last, 6));
  h += "<table id=\"joint-summary\"><tr><th class=\"name\">joint</th><th>peak angle (deg)</th>"
       "<th>time to peak (s)</th><th>smallest angle (deg)</th><th>at (s)</th><th>final angle "
       "(deg)</th></tr>\n";
  const char* names[] = {"q1 (MCP)", "q2 (PIP)", "q3 (DIP)"};
  for (int i = 0; i < 3; ++i) {
    const JointSummary& j = s.joints[static_cast<std::size_t>(i)];
    h += fmt::format(
        "<tr><td "
        "class=\"name\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        names[i], Num(j.max_deg), Num(j.t_max), Num(j.min_deg), Num(j.t_min), Num(j.final_deg));
  }
  h += "</table>\n<table id=\"run-summary\"><tr><th "
       "class=\"name\">quantity</th><th>value</th><th>at (s)</th></tr>\n";
  std::vector<ReportSummary::ActuatorSummary> peaks = s.actuators;
  if (peaks.empty())
    peaks.push_back({"", s.force_max, s.t_force_max, s.has_temperature, s.temperature_max,
                     s.t_temperature_max, s.has_power, s.power_max});
  for (const ReportSummary::ActuatorSummary& a : peaks) {
    std::string x;
    if (!a.name.empty()) x.append("_").append(H(a.name));
    h += fmt::format(
        "<tr><td class=\"name\">peak tendon force F{} (N)</td><td>{}</td><td>{}</td></tr>\n", x,
        Num(a.force_max), Num(a.t_force_max));
    if (a.has_temperature)
      h += fmt::format(
          "<tr><td class=\"name\">maximum muscle temperature T{} "
          "(&deg;C)</td><td>{}</td><td>{}</td></tr>\n",
          x, Num(a.temperature_max), Num(a.t_temperature_max));
    if (a.has_power)
      h += fmt::format(
          "<tr><td class=\"name\">peak electrical power P{} (W)</td><td>{}</td><td></td></tr>\n", x,
          Num(a.power_max));
  }
  h += "</table>\n<h3>Energy audit</h3>\n<table id=\"energy-audit\"><tr><th class=\"name\">term "
       "(first to last row)</th>"
       "<th>value (mJ)</th></tr>\n";
  auto row = [&](const std::string& name, double j) {
    h += fmt::format("<tr><td class=\"name\">{}</td><td>{}</td></tr>\n", name, Num(1e3 * j, 6));
  };
  row("tendon work W_tendon", s.w_tendon);
  row("change of mechanical energy &Delta;E_mech (kinetic + springs + gravity)", s.de_mech);
  row("damping loss E_damp", s.e_damp);
  if (s.has_impact) {
    row("loss at the hard stops' impacts E_impact", s.e_impact);
    row("residual W_tendon &minus; &Delta;E_mech &minus; E_damp &minus; E_impact", s.mech_residual);
  } else {
    row("residual W_tendon &minus; &Delta;E_mech &minus; E_damp", s.mech_residual);
  }
  h += fmt::format("<tr><td class=\"name\">relative residual</td><td>{}</td></tr>\n",
                   Num(s.mech_relative, 3));
  if (s.has_thermal_audit) {
    row("electrical energy E_elec", s.e_elec);
    row("heat lost to the air E_loss", s.e_loss);
    row("heat stored E_stored", s.e_stored);
    row(s.work_coupling ? "active work W_active (drawn from the heat)"
                        : "active work W_active (not drawn from the heat)",
        s.w_active);
    row(s.work_coupling ? "residual E_elec &minus; E_loss &minus; E_stored &minus; W_active"
                        : "residual E_elec &minus; E_loss &minus; E_stored",
        s.thermal_residual);
    h += fmt::format("<tr><td class=\"name\">relative residual (thermal)</td><td>{}</td></tr>\n",
                     Num(s.thermal_relative, 3));
  } else if (s.has_e_elec) {
    row("electrical energy E_elec", s.e_elec);
  }
  for (const ReportSummary::ActuatorSummary& a : s.actuators) {
    if (!a.has_thermal_audit) continue;
    std::string x;
    x.append("_").append(H(a.name));
    row("electrical energy E_elec" + x, a.e_elec);
    row("heat lost to the air E_loss" + x, a.e_loss);
    row("heat stored E_stored" + x, a.e_stored);
    row((a.work_coupling ? "active work (drawn from the heat) W_active"
                         : "active work (not drawn from the heat) W_active") +
            x,
        a.w_active);
    row("residual of the thermal audit" + x, a.thermal_residual);
    h += fmt::format("<tr><td class=\"name\">relative residual (thermal{})</td><td>{}</td></tr>\n",
                     x, Num(a.thermal_relative, 3));
  }
  h += "</table>\n";
  return h;
}

std::string JsonArray(const std::vector<double>& v, const std::vector<std::size_t>& rows,
                      double scale = 1.0) {
  std::string s = "[";
  for (std::size_t i = 0; i < rows.size(); ++i)
    s += fmt::format("{}{:.9g}", i ? "," : "", scale * v[rows[i]]);
  return s + "]";
}

struct EmbeddedFigure {
  std::string name, title, svg_base64;
  std::filesystem::path kept;  // the folder, when kept
};

}  // namespace

std::vector<std::size_t> SliderRows(std::size_t rows, std::size_t max_samples) {
  std::vector<std::size_t> out;
  if (rows == 0) return out;
  max_samples = std::max<std::size_t>(2, max_samples);
  const std::size_t stride =
      rows <= max_samples ? 1 : (rows - 1 + max_samples - 2) / (max_samples - 1);
  for (std::size_t i = 0; i < rows; i += stride) out.push_back(i);
  if (out.back() != rows - 1) out.push_back(rows - 1);
  return out;
}

ReportSummary Summarise(const CsvTable& r, const Provenance& p) {
  const std::string f_col = FirstActuatorColumn(r, "F");
  for (const std::string& c :
       {std::string("t"), std::string("q1"), std::string("q2"), std::string("q3"), f_col,
        std::string("E_mech"), std::string("W_tendon"), std::string("E_damp")})
    if (!r.Has(c))
      throw InputError(fmt::format("{}: no column {}: not a tcpfinger result", r.source(), c));
  if (r.rows() == 0) throw InputError(fmt::format("{}: no rows", r.source()));
  ReportSummary s;
  const std::vector<double> t = r.Times("t");
  const std::size_t last = t.size() - 1;
  s.rows = t.size();
  s.t_first = t.front();
  s.t_last = t.back();
  for (int i = 0; i < 3; ++i) {
    const std::vector<double> q = r.Numbers(fmt::format("q{}", i + 1));
    JointSummary& j = s.joints[static_cast<std::size_t>(i)];
    const std::size_t a = ArgMax(q), b = ArgMin(q);
    j.max_deg = kDeg * q[a];
    j.t_max = t[a] - t.front();
    j.min_deg = kDeg * q[b];
    j.t_min = t[b] - t.front();
    j.final_deg = kDeg * q[last];
  }
  // each actuator's peaks (one with the unsuffixed columns)
  auto peaks = [&](const std::string& suffix) {
    ReportSummary::ActuatorSummary a;
    if (!suffix.empty()) a.name = suffix.substr(1);
    const std::vector<double> F = r.Numbers("F" + suffix);
    const std::size_t fm = ArgMax(F);
    a.force_max = F[fm];
    a.t_force_max = t[fm] - t.front();
    if (r.Has("T" + suffix)) {
      const std::vector<double> T = r.Numbers("T" + suffix);
      const std::size_t k = ArgMax(T);
      a.has_temperature = true;
      a.temperature_max = T[k];
      a.t_temperature_max = t[k] - t.front();
    }
    if (r.Has("P" + suffix)) {
      const std::vector<double> P = r.Numbers("P" + suffix);
      a.has_power = true;
      a.power_max = P[ArgMax(P)];
    }
    return a;
  };
  const std::vector<std::string> names = ActuatorNames(r);
  for (const std::string& n : names) s.actuators.push_back(peaks("_" + n));
  const ReportSummary::ActuatorSummary first = names.empty() ? peaks("") : s.actuators.front();
  s.force_max = first.force_max;
  s.t_force_max = first.t_force_max;
  s.has_temperature = first.has_temperature;
  s.temperature_max = first.temperature_max;
  s.t_temperature_max = first.t_temperature_max;
  s.has_power = first.has_power;
  s.power_max = first.power_max;
  auto delta = [&](const char* c) {
    const std::vector<double> v = r.Numbers(c);
    return v[last] - v.front();
  };
  s.w_tendon = delta("W_tendon");
  s.de_mech = delta("E_mech");
  s.e_damp = delta("E_damp");
  s.mech_residual = s.w_tendon - s.de_mech - s.e_damp;
  if (r.Has("E_impact")) {
    s.has_impact = true;
    s.e_impact = delta("E_impact");
    s.mech_residual -= s.e_impact;
  }
  const double mech_scale = std::max({std::abs(s.w_tendon), std::abs(s.de_mech), std::abs(s.e_damp),
                                      std::abs(s.e_impact), 1e-300});
  s.mech_relative = std::abs(s.mech_residual) / mech_scale;
  if (r.Has("E_elec")) {
    s.has_e_elec = true;
    s.e_elec = delta("E_elec");
  }
  if (r.Has("E_elec") && r.Has("E_loss") && r.Has("E_stored")) {
    s.has_thermal_audit = true;
    s.work_coupling = p.config_text.find("work_coupling = false") == std::string::npos;
    s.e_loss = delta("E_loss");
    s.e_stored = delta("E_stored");
    s.w_active = r.Has("W_active") ? delta("W_active") : 0.0;
    s.thermal_residual = s.e_elec - s.e_loss - s.e_stored - (s.work_coupling ? s.w_active : 0.0);
    const double th_scale =
        std::max({std::abs(s.e_elec), std::abs(s.e_loss), std::abs(s.e_stored), 1e-300});
    s.thermal_relative = std::abs(s.thermal_residual) / th_scale;
  }
  // several actuators: each muscle's own audit; its work_coupling from its [[actuator]] table
  // of the run record (blocks in file order)
  std::vector<std::string> blocks;
  for (std::size_t at = p.config_text.find("[[actuator]]"); at != std::string::npos;) {
    const std::size_t next = p.config_text.find("[[actuator]]", at + 1);
    blocks.push_back(p.config_text.substr(at, next == std::string::npos ? next : next - at));
    at = next;
  }
  for (std::size_t i = 0; i < s.actuators.size(); ++i) {
    ReportSummary::ActuatorSummary& a = s.actuators[i];
    const std::string x = "_" + a.name;
    if (!(r.Has("E_elec" + x) && r.Has("E_loss" + x) && r.Has("E_stored" + x))) continue;
    a.has_thermal_audit = true;
    a.work_coupling =
        i >= blocks.size() || blocks[i].find("work_coupling = false") == std::string::npos;
    a.e_elec = delta(("E_elec" + x).c_str());
    a.e_loss = delta(("E_loss" + x).c_str());
    a.e_stored = delta(("E_stored" + x).c_str());
    a.w_active = r.Has("W_active" + x) ? delta(("W_active" + x).c_str()) : 0.0;
    a.thermal_residual = a.e_elec - a.e_loss - a.e_stored - (a.work_coupling ? a.w_active : 0.0);
    a.thermal_relative =
        std::abs(a.thermal_residual) /
        std::max({std::abs(a.e_elec), std::abs(a.e_loss), std::abs(a.e_stored), 1e-300});
  }
  return s;
}

namespace {

std::string TablesHtml(const std::vector<ReportTable>& tables) {
  std::string h;
  for (const ReportTable& t : tables) {
    h += fmt::format(
        "<h3>{}</h3>\n<table id=\"{}\"><tr><th class=\"name\">quantity</th><th>value</th>"
        "</tr>\n",
        H(t.title), H(t.id));
    for (const auto& [name, value] : t.rows)
      h += fmt::format("<tr><td class=\"name\">{}</td><td>{}</td></tr>\n", H(name), H(value));
    h += "</table>\n";
  }
  return h;
}

}  // namespace

void WriteReport(const CsvTable& result, const Provenance& prov, const std::filesystem::path& out,
                 const ReportOptions& options) {
  const ReportSummary summary = Summarise(result, prov);
  // figures
  std::vector<EmbeddedFigure> figures;
  if (options.figures) {
    std::filesystem::path dir = options.figures_dir;
    std::string tmp;
    std::optional<ScratchFile>
        tmp_dir;  // removed with its figures when done, on an error or a signal
    if (dir.empty()) {
      tmp = (std::filesystem::temp_directory_path() / "tcpfinger_report_XXXXXX").string();
      if (!::mkdtemp(tmp.data()))
        throw InputError("report: cannot create a temporary folder for the figures");
      tmp_dir.emplace(tmp);
      dir = tmp;
    }
    PlotOptions po = options.plot;
    po.svg = true;
    if (!tmp.empty()) po.png = false;  // only the SVG is embedded
    const std::vector<PlotFigure> written = WritePlots(result, prov, dir, po);
    // the figures in the scratch folder stay scratch files until they are embedded (a signal
    // removes them, then the emptied folder)
    std::vector<std::unique_ptr<ScratchFile>> scratch_figures;
    if (tmp_dir)
      for (const auto& entry : std::filesystem::directory_iterator(dir))
        scratch_figures.push_back(std::make_unique<ScratchFile>(entry.path()));
    for (const PlotFigure& f : written)
      figures.push_back({f.name, f.title, Base64(ReadTextFile(f.svg)),
                         tmp.empty() ? dir : std::filesystem::path()});
  }

  // embedded finger data for the slider
  const std::vector<std::size_t> rows = SliderRows(result.rows(), options.max_samples);
  const std::vector<double> t = result.Numbers("t"),
                            F = result.Numbers(FirstActuatorColumn(result, "F"));
  const double f_max = std::max(*std::max_element(F.begin(), F.end()), 0.0);
  std::string pos = "[";
  {
    const char* cn[] = {"pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"};
    std::array<std::vector<double>, 6> c;
    for (std::size_t j = 0; j < 6; ++j) c[j] = result.Numbers(cn[j]);
    bool first = true;
    for (std::size_t r : rows)
      for (std::size_t j = 0; j < 6; ++j) {
        pos += fmt::format("{}{:.9g}", first ? "" : ",", c[j][r]);
        first = false;
      }
    pos += "]";
  }
  std::string colours = "[";
  for (std::size_t j = 0; j < 4; ++j)
    colours += fmt::format("{}\"#{:06x}\"", j ? "," : "", kJointColours[j]);
  colours += "]";
  const std::string res_name = std::filesystem::path(prov.result).filename().string();
  const std::string footer =
      prov.has_record
          ? fmt::format("tcpfinger {} | {} | config {}", prov.version, res_name,
                        std::filesystem::path(prov.record_path).filename().string())
          : fmt::format("tcpfinger {} | {} | config not recorded", prov.version, res_name);
  const std::string data = fmt::format(
      "{{\"version\":{},\"rows\":{},\"t\":{},\"F\":{},\"Fmax\":{:.9g},\"pos\":{},\"colours\":{},"
      "\"link\":\"#{:06x}\",\"force\":\"#{:06x}\",\"footer\":{}}}",
      JsonString(prov.version), result.rows(), JsonArray(t, rows), JsonArray(F, rows),
      f_max > 0.0 ? f_max : 1.0, pos, colours, kLinkColour, kForceColour, JsonString(footer));

  // the page
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
       "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += fmt::format("<meta name=\"generator\" content=\"tcpfinger {}\">\n", H(prov.version));
  h += fmt::format("<title>tcpfinger report: {}</title>\n", H(res_name));
  h += fmt::format("<script>{}</script>\n<style>{}</style>\n</head>\n<body>\n", kErrorCapture,
                   kStyle);
  h += fmt::format(
      "<header>\n<h1>tcpfinger report</h1>\n<p class=\"meta\">result <code>{}</code> &middot; "
      "made by <span id=\"version\">tcpfinger {}</span> &middot; config {}</p>\n",
      H(prov.result), H(prov.version),
      prov.has_record ? fmt::format("<code>{}</code>", H(prov.record_path))
                      : fmt::format("<span class=\"note\">not recorded ({} absent)</span>",
                                    H(prov.record_path)));
  h += "<nav><a href=\"#summary\">Summary</a><a href=\"#animation\">Finger motion</a>"
       "<a href=\"#figures\">Figures</a><a href=\"#config\">Config</a></nav>\n</header>\n";
  h += "<section id=\"summary\">\n<h2>Summary</h2>\n" + SummaryHtml(summary) +
       TablesHtml(options.tables) + "</section>\n";
  h += fmt::format(
      "<section id=\"animation\">\n<h2>Finger motion</h2>\n"
      "<p>The finger in its plane (MCP joint fixed; PIP red, DIP orange, fingertip green), the "
      "fingertip's path so far and the tendon force. Drag the slider or press Play. {} of {} rows "
      "embedded.</p>\n"
      "<canvas id=\"finger\" width=\"{}\" height=\"{}\"></canvas>\n"
      "<div class=\"controls\"><button id=\"play\" type=\"button\">Play</button>"
      "<input type=\"range\" id=\"slider\" min=\"0\" max=\"{}\" value=\"0\" step=\"1\" "
      "aria-label=\"time\">"
      "<span id=\"time\">t = {:.3f} s</span>"
      "<label>speed <select id=\"speed\"><option value=\"0.1\">0.1x</option><option "
      "value=\"0.25\">0.25x"
      "</option><option value=\"1\" selected>1x</option><option "
      "value=\"2\">2x</option></select></label></div>\n"
      "</section>\n",
      rows.size(), result.rows(), 720, 480, rows.size() - 1, t.front());
  h += "<section id=\"figures\">\n<h2>Figures</h2>\n";
  if (figures.empty()) {
    h += "<p class=\"note\">No figures: the report was made with --no-figures.</p>\n";
  } else {
    h += fmt::format(
        "<p>Made with gnuplot{}.</p>\n",
        options.figures_dir.empty()
            ? ""
            : fmt::format("; the data, the editable scripts and PNG copies are in <code>{}</code>",
                          H(options.figures_dir.string())));
    for (const auto& f : figures)
      h += fmt::format(
          "<figure id=\"fig-{0}\"><img alt=\"{1}\" src=\"data:image/svg+xml;base64,{2}\">"
          "<figcaption>{1} ({0}.svg)</figcaption></figure>\n",
          f.name, H(f.title), f.svg_base64);
  }
  h += "</section>\n<section id=\"config\">\n<h2>Config</h2>\n";
  if (prov.has_record)
    h += fmt::format(
        "<p>The run record <code>{}</code>: the resolved config, runnable with "
        "<code>tcpfinger simulate</code>.</p>\n<pre id=\"config-text\">{}</pre>\n",
        H(prov.record_path), H(prov.config_text));
  else
    h += fmt::format(
        "<p class=\"note\" id=\"config-text\">No run record: {} is absent, so the config that "
        "made this result is unknown. <code>tcpfinger simulate -o OUT.csv</code> writes "
        "OUT.config.toml beside the CSV.</p>\n",
        H(prov.record_path));
  h += "</section>\n";
  h += fmt::format("<p class=\"meta\">Report by tcpfinger {}.</p>\n", H(prov.version));
  h += "<pre id=\"selftest\" hidden></pre>\n";
  h += "<script type=\"application/json\" id=\"finger-data\">" + data + "</script>\n";
  h += fmt::format("<script>{}</script>\n</body>\n</html>\n", kScript);
  WriteFileAtomic(out, h);
}

}  // namespace tcpfinger
