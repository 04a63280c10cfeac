#include "tcpfinger/output/animate.hpp"
#include "tcpfinger/output/plot.hpp"

#include <cairo.h>
#include <fmt/format.h>
#include <fontconfig/fontconfig.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <numbers>

#include "../io/files_internal.hpp"
#include "../io/scratch_file.hpp"
#include "../io/text.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tools.hpp"

namespace tcpfinger {

namespace {

// layout, px: a band on top for the time stamp, one below for the force bar and the footer
constexpr double kTopBand = 40.0, kBottomBand = 64.0, kMargin = 16.0;
constexpr std::size_t kMaxFrames = 100000;
// px right of the drawing area for the temperature colour bar and its labels
constexpr double kBarBand = 72.0;
constexpr int kCoils = 10;                                     // turns of the muscle's coil
constexpr std::uint32_t kWallColour = 0x888888;                // where the muscle is anchored
constexpr double kWallWidth = 0.003, kWallHalfHeight = 0.008;  // m

struct Rgb {
  double r, g, b;
};
Rgb ToRgb(std::uint32_t c) {
  return {static_cast<double>((c >> 16) & 0xFFU) / 255.0,
          static_cast<double>((c >> 8) & 0xFFU) / 255.0, static_cast<double>(c & 0xFFU) / 255.0};
}
void SetColour(cairo_t* cr, std::uint32_t c) {
  const Rgb k = ToRgb(c);
  cairo_set_source_rgb(cr, k.r, k.g, k.b);
}

std::string Hex(std::uint32_t c) { return fmt::format("#{:06x}", c); }

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

// cairo's text (the time stamp, the labels) loads fontconfig's configuration and font cache once
// and keeps them, with cairo's own font caches, for the life of the process: a fixed amount, but
// LeakSanitizer reports it at exit (scripts/sanitize.sh). Both are released at exit instead, in
// this order (cairo holds fontconfig patterns), once a frame has been drawn; no frame is drawn
// after exit.
void ReleaseFontCaches() {
  cairo_debug_reset_static_data();
  FcFini();
}
void ReleaseFontCachesAtExit() {
  static std::once_flag once;
  std::call_once(once, [] { std::atexit(ReleaseFontCaches); });
}

// the palm: a block behind the MCP joint, in m
void PalmCorners(const AnimationPlan& p, Point& a, Point& b) {
  (void)p;
  a = {-0.012, -0.009};
  b = {0.0, 0.009};
}

// a muscle's coil from its anchor to its end, m
std::vector<Point> MuscleCoil(const AnimationPlan& p, const AnimationPlan::Muscle& m) {
  std::vector<Point> v;
  const Point a = m.anchor, b = m.end;
  const int n = 2 * kCoils;
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double side = (i == 0 || i == n) ? 0.0 : (i % 2 == 1 ? 1.0 : -1.0);
    v.push_back({a.x + u * (b.x - a.x), a.y + u * (b.y - a.y) + side * p.muscle_amplitude});
  }
  return v;
}

// the anchors' wall, m: behind every muscle's anchor
void WallCorners(const AnimationPlan& p, Point& a, Point& b) {
  const Point& first = p.muscles.front().anchor;
  const Point& last = p.muscles.back().anchor;
  a = {first.x - kWallWidth, last.y - kWallHalfHeight};
  b = {first.x, first.y + kWallHalfHeight};
}

// an object's outline in pixels: a circle's, or the plane's solid side clipped to the frame
std::vector<Point> ObjectOutline(const AnimationPlan& p, const AnimationObject& o) {
  std::vector<Point> v;
  if (o.circle) {
    for (int i = 0; i < 96; ++i) {
      const double a = 2.0 * std::numbers::pi * i / 96.0;
      v.push_back(
          p.ToPixel({o.center.x + o.radius * std::cos(a), o.center.y + o.radius * std::sin(a)}));
    }
    return v;
  }
  // the frame's corners in metres, clipped by the half-plane n . (x - point) <= 0
  const double w = p.width, h = p.height;
  const Point corners[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  auto inside = [&](const Point& px) {
    const double x = (px.x - p.origin.x) / p.scale, y = (p.origin.y - px.y) / p.scale;
    return o.normal.x * (x - o.point.x) + o.normal.y * (y - o.point.y);
  };
  for (int i = 0; i < 4; ++i) {
    const Point a = corners[i], b = corners[(i + 1) % 4];
    const double da = inside(a), db = inside(b);
    if (da <= 0) v.push_back(a);
    if ((da < 0) != (db < 0) && da != db) {
      const double u = da / (da - db);
      v.push_back({a.x + u * (b.x - a.x), a.y + u * (b.y - a.y)});
    }
  }
  return v;
}

double CoilWidth(const AnimationPlan& p) { return std::max(3.0, 0.7 * p.link_width); }

std::uint32_t MuscleColour(const AnimationPlan& p, std::size_t i, const AnimationFrame& f) {
  return p.muscles[i].has_temperature
             ? TemperatureColour(TemperatureFraction(p, f.muscles[i].temperature))
             : kMuscleColour;
}

// "T = 45.2 °C   P = 1.000 W" (what the result has), empty for neither; with several muscles
// "flexor 45.2 °C, 1.00 W   extensor 25.0 °C, 0.00 W"
std::string ReadoutText(const AnimationPlan& p, const AnimationFrame& f) {
  std::string s;
  if (p.muscles.size() == 1) {
    const AnimationPlan::Muscle& m = p.muscles.front();
    const AnimationFrame::Muscle& v = f.muscles.front();
    if (m.has_temperature) s += fmt::format("T = {:.1f} \u00b0C", v.temperature);
    if (m.has_power) s += fmt::format("{}P = {:.3f} W", s.empty() ? "" : "   ", v.power);
    return s;
  }
  for (std::size_t i = 0; i < p.muscles.size(); ++i) {
    const AnimationPlan::Muscle& m = p.muscles[i];
    const AnimationFrame::Muscle& v = f.muscles[i];
    if (!m.has_temperature && !m.has_power) continue;
    if (!s.empty()) s += "   ";
    s += m.name;
    if (m.has_temperature) s += fmt::format(" {:.1f} \u00b0C", v.temperature);
    if (m.has_power) s += fmt::format("{} {:.2f} W", m.has_temperature ? "," : "", v.power);
  }
  return s;
}

std::string TimeText(const AnimationPlan& p, const AnimationFrame& f) {
  std::string s = fmt::format("t = {:.3f} s", f.t);
  if (p.speed != 1.0) s += fmt::format("   ({:g}x speed)", p.speed);
  return s;
}

std::string ShortProvenance(const Provenance& pr) {
  const std::string res = std::filesystem::path(pr.result).filename().string();
  if (pr.has_record)
    return fmt::format("tcpfinger {} | {} | config {}", pr.version, res,
                       std::filesystem::path(pr.record_path).filename().string());
  return fmt::format("tcpfinger {} | {} | config not recorded", pr.version, res);
}

// bar geometry, px
struct Bar {
  double x0, y0, w, h;
};
// with several muscles each actuator's tendon and force bar have a colour of their own (the
// first keeps the one-muscle colours)
constexpr std::array<std::uint32_t, 4> kActuatorColours = {kForceColour, 0x2ca02c, 0x8c564b,
                                                           0xe377c2};
std::uint32_t TendonColour(const AnimationPlan& p, std::size_t i) {
  return p.muscles.size() == 1 ? kTendonColour : kActuatorColours[i % kActuatorColours.size()];
}
std::uint32_t BarColour(const AnimationPlan& p, std::size_t i) {
  return p.muscles.size() == 1 ? kForceColour : kActuatorColours[i % kActuatorColours.size()];
}

// muscle i's force bar: one row each, the first at the top of the bottom band
constexpr double kBarRow = 22.0;
Bar ForceBar(const AnimationPlan& p, std::size_t i) {
  // room for "force", or for an actuator's name of up to 8 characters
  const double x0 = p.muscles.size() > 1 ? 92.0 : 70.0, w = std::max(40.0, p.width - x0 - 110.0);
  return {x0, p.height - p.bottom_band + 12.0 + kBarRow * static_cast<double>(i), w, 16.0};
}

// a force bar's label: "force", or the actuator's name (at most 8 characters)
std::string BarLabel(const AnimationPlan::Muscle& m) {
  return m.name.empty() ? std::string("force") : m.name.substr(0, 8);
}

void Draw(cairo_t* cr, const AnimationPlan& p, std::size_t k, const Provenance& pr) {
  const AnimationFrame& f = p.frames[k];
  // background
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // the objects, behind everything else
  for (const AnimationObject& ob : p.objects) {
    const std::vector<Point> outline = ObjectOutline(p, ob);
    if (outline.size() < 3) continue;
    cairo_move_to(cr, outline[0].x, outline[0].y);
    for (std::size_t i = 1; i < outline.size(); ++i) cairo_line_to(cr, outline[i].x, outline[i].y);
    cairo_close_path(cr);
    SetColour(cr, kObjectColour);
    cairo_fill(cr);
  }
  // palm
  Point a, b;
  PalmCorners(p, a, b);
  const Point pa = p.ToPixel(a), pb = p.ToPixel(b);
  SetColour(cr, 0xcccccc);
  cairo_rectangle(cr, std::min(pa.x, pb.x), std::min(pa.y, pb.y), std::abs(pb.x - pa.x),
                  std::abs(pb.y - pa.y));
  cairo_fill(cr);
  // the muscle's anchor, the tendon from the muscle to the MCP joint, and the muscle's coil
  Point wa, wb;
  WallCorners(p, wa, wb);
  const Point qa = p.ToPixel(wa), qb = p.ToPixel(wb);
  SetColour(cr, kWallColour);
  cairo_rectangle(cr, std::min(qa.x, qb.x), std::min(qa.y, qb.y), std::abs(qb.x - qa.x),
                  std::abs(qb.y - qa.y));
  cairo_fill(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  for (std::size_t m = 0; m < p.muscles.size(); ++m) {
    const AnimationPlan::Muscle& mu = p.muscles[m];
    SetColour(cr, TendonColour(p, m));
    cairo_set_line_width(cr, p.muscles.size() == 1 ? 1.5 : 2.5);
    const Point te = p.ToPixel(mu.end), tm = p.ToPixel({0.0, mu.end.y});
    cairo_move_to(cr, te.x, te.y);
    cairo_line_to(cr, tm.x, tm.y);
    cairo_stroke(cr);
    SetColour(cr, MuscleColour(p, m, f));
    cairo_set_line_width(cr, CoilWidth(p));
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    const std::vector<Point> coil = MuscleCoil(p, mu);
    for (std::size_t i = 0; i < coil.size(); ++i) {
      const Point c = p.ToPixel(coil[i]);
      if (i == 0)
        cairo_move_to(cr, c.x, c.y);
      else
        cairo_line_to(cr, c.x, c.y);
    }
    cairo_stroke(cr);
  }
  // fingertip trace so far
  if (k > 0 && !p.tip_path.empty()) {
    SetColour(cr, 0xa6cee3);
    cairo_set_line_width(cr, 2.0);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_move_to(cr, p.tip_path[0].x, p.tip_path[0].y);
    for (std::size_t i = 1; i < p.tip_path.size() && p.tip_times[i] <= f.t; ++i)
      cairo_line_to(cr, p.tip_path[i].x, p.tip_path[i].y);
    cairo_line_to(cr, f.pixels[3].x, f.pixels[3].y);
    cairo_stroke(cr);
  }
  // links
  SetColour(cr, kLinkColour);
  cairo_set_line_width(cr, p.link_width);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_move_to(cr, f.pixels[0].x, f.pixels[0].y);
  for (int j = 1; j < 4; ++j) cairo_line_to(cr, f.pixels[j].x, f.pixels[j].y);
  cairo_stroke(cr);
  // joints
  for (int j = 0; j < 4; ++j) {
    SetColour(cr, kJointColours[j]);
    cairo_arc(cr, f.pixels[j].x, f.pixels[j].y, p.joint_radius, 0, 2 * std::numbers::pi);
    cairo_fill(cr);
  }
  // time stamp and version
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 18);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, 14, 27);
  cairo_show_text(cr, TimeText(p, f).c_str());
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  // force bars, one per muscle
  for (std::size_t m = 0; m < p.muscles.size(); ++m) {
    const Bar bar = ForceBar(p, m);
    const double force = f.muscles[m].force;
    cairo_set_font_size(cr, 14);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, 14, bar.y0 + 13);
    cairo_show_text(cr, BarLabel(p.muscles[m]).c_str());
    const double frac = std::clamp(force / p.muscles[m].force_max, 0.0, 1.0);
    SetColour(cr, BarColour(p, m));
    cairo_rectangle(cr, bar.x0, bar.y0, bar.w * frac, bar.h);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, bar.x0 + 0.5, bar.y0 + 0.5, bar.w - 1, bar.h - 1);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, bar.x0 + bar.w + 8, bar.y0 + 13);
    cairo_show_text(cr, fmt::format("{:.3f} N", force).c_str());
  }
  // the muscle's temperature and power, and the colour bar with the frame's temperature marked
  if (const std::string r = ReadoutText(p, f); !r.empty()) {
    cairo_set_font_size(cr, 12);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, 14, p.height - 24);
    cairo_show_text(cr, r.c_str());
  }
  if (p.has_temperature) {
    const PixelRect tb = TemperatureBar(p);
    const int rows = static_cast<int>(std::ceil(tb.h));
    for (int i = 0; i < rows; ++i) {
      const double y = tb.y0 + i, y1 = std::min(tb.y0 + tb.h, y + 1.0);
      SetColour(cr, TemperatureColour(1.0 - (y + 0.5 - tb.y0) / tb.h));
      cairo_rectangle(cr, tb.x0, y, tb.w, y1 - y);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, tb.x0 - 0.5, tb.y0 - 0.5, tb.w + 1, tb.h + 1);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_font_size(cr, 11);
    cairo_move_to(cr, tb.x0 - 4, tb.y0 - 7);
    cairo_show_text(cr, "T, \u00b0C");
    cairo_move_to(cr, tb.x0 + tb.w + 4, tb.y0 + 9);
    cairo_show_text(cr, fmt::format("{:.1f}", p.temperature_hi).c_str());
    cairo_move_to(cr, tb.x0 + tb.w + 4, tb.y0 + tb.h);
    cairo_show_text(cr, fmt::format("{:.1f}", p.temperature_lo).c_str());
    cairo_set_line_width(cr, 2.0);
    for (std::size_t m = 0; m < p.muscles.size(); ++m) {
      if (!p.muscles[m].has_temperature) continue;
      const double ym = tb.y0 + (1.0 - TemperatureFraction(p, f.muscles[m].temperature)) * tb.h;
      cairo_move_to(cr, tb.x0 - 5, ym);
      cairo_line_to(cr, tb.x0 + tb.w + 2, ym);
      cairo_stroke(cr);
    }
  }
  // footer
  cairo_set_font_size(cr, 11);
  cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
  cairo_move_to(cr, 14, p.height - 10);
  cairo_show_text(cr, ShortProvenance(pr).c_str());
}

Surface DrawSurface(const AnimationPlan& p, std::size_t k, const Provenance& pr) {
  Surface s(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, p.width, p.height));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw Error("cairo: cannot create a frame");
  ReleaseFontCachesAtExit();
  Context cr(cairo_create(s.get()));
  Draw(cr.get(), p, k, pr);
  cairo_surface_flush(s.get());
  return s;
}

// the frame as tightly packed BGRA (cairo's ARGB32 on a little-endian machine), for ffmpeg
void FrameBytes(const AnimationPlan& p, std::size_t k, const Provenance& pr,
                std::vector<unsigned char>& out) {
  Surface s = DrawSurface(p, k, pr);
  const int stride = cairo_image_surface_get_stride(s.get());
  const unsigned char* data = cairo_image_surface_get_data(s.get());
  const std::size_t row = static_cast<std::size_t>(p.width) * 4;
  out.resize(row * static_cast<std::size_t>(p.height));
  for (int y = 0; y < p.height; ++y)
    std::copy_n(data + static_cast<std::ptrdiff_t>(y) * stride, row,
                out.data() + static_cast<std::size_t>(y) * row);
}

Image ToImage(cairo_surface_t* s) {
  Image im;
  im.width = cairo_image_surface_get_width(s);
  im.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const cairo_format_t fmt_ = cairo_image_surface_get_format(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  im.rgb.resize(static_cast<std::size_t>(im.width) * static_cast<std::size_t>(im.height) * 3);
  for (int y = 0; y < im.height; ++y) {
    for (int x = 0; x < im.width; ++x) {
      std::uint32_t v = 0;
      if (fmt_ == CAIRO_FORMAT_ARGB32 || fmt_ == CAIRO_FORMAT_RGB24) {
        const unsigned char* px = data + static_cast<std::ptrdiff_t>(y) * stride + 4 * x;
        // native-endian 32-bit words: 0xAARRGGBB
        v = static_cast<std::uint32_t>(px[0]) | (static_cast<std::uint32_t>(px[1]) << 8) |
            (static_cast<std::uint32_t>(px[2]) << 16) | (static_cast<std::uint32_t>(px[3]) << 24);
        if (fmt_ == CAIRO_FORMAT_RGB24) v |= 0xFF000000U;
      }
      const std::uint32_t alpha = v >> 24;
      auto chan = [&](int shift) {
        const std::uint32_t c = (v >> shift) & 0xFFU;
        // un-premultiply over white
        return static_cast<std::uint8_t>(std::min<std::uint32_t>(255, c + (255 - alpha)));
      };
      std::uint8_t* o =
          im.rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(im.width) +
                           static_cast<std::size_t>(x)) *
                              3;
      o[0] = chan(16);
      o[1] = chan(8);
      o[2] = chan(0);
    }
  }
  return im;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// a GIF comment extension with `text`, inserted after the header and the global colour table
void AddGifComment(std::string& gif, const std::string& text) {
  if (gif.size() < 13 || gif.compare(0, 3, "GIF") != 0) throw ToolError("ffmpeg wrote no GIF file");
  const auto packed = static_cast<unsigned char>(gif[10]);
  std::size_t at = 13;
  if (packed & 0x80U) at += 3U * (1U << ((packed & 0x07U) + 1U));
  std::string ext = "\x21\xFE";
  for (std::size_t i = 0; i < text.size(); i += 255) {
    const std::string part = text.substr(i, 255);
    ext += static_cast<char>(part.size());
    ext += part;
  }
  ext += '\0';
  gif.insert(at, ext);
}

std::string AsciiOnly(const std::string& s) {
  std::string o;
  for (char c : s) o += (static_cast<unsigned char>(c) < 128) ? c : '?';
  return o;
}

void Encode(const AnimationPlan& p, const Provenance& pr, const std::filesystem::path& out,
            bool gif) {
  const std::filesystem::path ffmpeg = FindTool("ffmpeg", "ffmpeg");
  const std::string size = fmt::format("{}x{}", p.width, p.height);
  const std::string rate = FormatNumber(p.fps);
  const std::vector<std::string> input = {"-f",          "rawvideo", "-pixel_format", "bgra",
                                          "-video_size", size,       "-framerate",    rate,
                                          "-i",          "pipe:0"};
  // ffmpeg writes NAME.partial beside the output's target (through a symlink; for a device or
  // FIFO in a temporary folder), removed on any error and on a signal
  OutputFile partial_file(out, ".partial");
  // absolute: ffmpeg runs in the scratch file's folder
  const std::filesystem::path partial = std::filesystem::absolute(partial_file.scratch());
  std::vector<unsigned char> buf;
  auto feed_all = [&](const std::vector<std::size_t>& which) {
    return [&, which](int fd) {
      for (std::size_t k : which) {
        FrameBytes(p, k, pr, buf);
        if (!WriteAll(fd, buf.data(), buf.size())) return false;
      }
      return true;
    };
  };
  std::vector<std::size_t> all(p.frames.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  auto fail = [&](const ToolRun& r, const std::string& what) {
    throw ToolError(fmt::format("ffmpeg failed ({}, exit code {}) writing {}: {}", what,
                                r.exit_code, out.string(), OneLine(r.err)));
  };
  const std::filesystem::path dir = partial.parent_path();
  if (gif) {
    // pass 1: a palette from frames spread over the run (they share their colours)
    std::vector<std::size_t> sample;
    const std::size_t n = p.frames.size(), m = std::min<std::size_t>(n, 24);
    for (std::size_t i = 0; i < m; ++i) sample.push_back(m == 1 ? 0 : i * (n - 1) / (m - 1));
    const ScratchFile palette_file(
        dir / (partial_file.target().target.filename().string() + ".palette.png"));
    const std::filesystem::path& palette = palette_file.path();
    std::vector<std::string> a1 = {ffmpeg.string(), "-hide_banner", "-loglevel", "error", "-y"};
    a1.insert(a1.end(), input.begin(), input.end());
    a1.insert(a1.end(), {"-vf", "palettegen=stats_mode=full", "-frames:v", "1", "-update", "1",
                         "-f", "image2", palette.string()});
    const ToolRun r1 = RunTool(a1, dir, feed_all(sample));
    if (r1.exit_code != 0) fail(r1, "palette");
    // pass 2: every frame through the palette
    std::vector<std::string> a2 = {ffmpeg.string(), "-hide_banner", "-loglevel", "error", "-y"};
    a2.insert(a2.end(), input.begin(), input.end());
    a2.insert(a2.end(), {"-i", palette.string(), "-lavfi", "[0:v][1:v]paletteuse=dither=none",
                         "-loop", "0", "-f", "gif", partial.string()});
    const ToolRun r2 = RunTool(a2, dir, feed_all(all));
    if (r2.exit_code != 0) fail(r2, "gif");
    std::string bytes = ReadTextFile(partial);
    AddGifComment(bytes, AsciiOnly(pr.Full()));
    WriteFileAtomic(out, bytes);
  } else {
    std::vector<std::string> a = {ffmpeg.string(), "-hide_banner", "-loglevel", "error", "-y"};
    a.insert(a.end(), input.begin(), input.end());
    a.insert(a.end(),
             {"-c:v", "libx264", "-preset", "veryfast", "-crf", "18", "-pix_fmt", "yuv420p",
              "-movflags", "+faststart", "-metadata", "comment=" + pr.Full(), "-metadata",
              "encoder=tcpfinger " + pr.version, "-f", "mp4", partial.string()});
    const ToolRun r = RunTool(a, dir, feed_all(all));
    if (r.exit_code != 0) fail(r, "mp4");
    partial_file.Commit();
  }
}

}  // namespace

std::uint32_t Image::At(int x, int y) const {
  const std::uint8_t* p =
      rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(x)) *
                       3;
  return (static_cast<std::uint32_t>(p[0]) << 16) | (static_cast<std::uint32_t>(p[1]) << 8) | p[2];
}

std::uint32_t TemperatureColour(double fraction) {
  static constexpr std::array<std::uint32_t, 5> kStops = {0x3b4cc0, 0x7c9ff9, 0xdddddd, 0xf59c7d,
                                                          0xb40426};
  const double f = fraction > 0.0 ? std::min(fraction, 1.0) : 0.0;  // NaN -> 0
  const double x = 4.0 * f;
  const int i = std::min(3, static_cast<int>(x));
  const double w = x - i;
  std::uint32_t out = 0;
  for (int shift : {16, 8, 0}) {
    const double a = static_cast<double>((kStops[static_cast<std::size_t>(i)] >> shift) & 0xFFU);
    const double b =
        static_cast<double>((kStops[static_cast<std::size_t>(i + 1)] >> shift) & 0xFFU);
    out |= static_cast<std::uint32_t>(std::lround(a + w * (b - a))) << shift;
  }
  return out;
}

double TemperatureFraction(const AnimationPlan& p, double temperature) {
  const double f = (temperature - p.temperature_lo) / (p.temperature_hi - p.temperature_lo);
  return f > 0.0 ? std::min(f, 1.0) : 0.0;
}

PixelRect TemperatureBar(const AnimationPlan& p) {
  const double y0 = kTopBand + kMargin;
  return {p.width - kBarBand + 10.0, y0, 12.0, p.height - p.bottom_band - kMargin - y0};
}

AnimationPlan PlanAnimation(const CsvTable& res, const AnimateOptions& o) {
  if (!(o.fps > 0.0 && o.fps <= 240.0))
    throw InputError(fmt::format("--fps {}: expected a frame rate in (0, 240]", o.fps));
  if (!(o.speed > 0.0 && std::isfinite(o.speed)))
    throw InputError(fmt::format("--speed {}: expected a positive playback speed", o.speed));
  if (o.width < 160 || o.height < 120 || o.width > 8192 || o.height > 8192)
    throw InputError(fmt::format("animation size {}x{}: expected 160x120 to 8192x8192 pixels",
                                 o.width, o.height));
  // one muscle per actuator: F, T, P, or with several ([[actuator]]) F_<name>, T_<name>, ...
  std::vector<std::string> suffixes;
  for (const std::string& n : ActuatorNames(res)) suffixes.push_back("_" + n);
  if (suffixes.empty()) suffixes.push_back("");
  const std::string need[] = {"t", "pip_x", "pip_y", "dip_x", "dip_y", "tip_x", "tip_y"};
  for (const std::string& c : need)
    if (!res.Has(c))
      throw InputError(
          fmt::format("{}: no column {}: not a tcpfinger result (animate needs t, F and the "
                      "joint positions)",
                      res.source(), c));
  for (const std::string& x : suffixes)
    if (!res.Has("F" + x))
      throw InputError(
          fmt::format("{}: no column F{}: not a tcpfinger result (animate needs t, F and the "
                      "joint positions)",
                      res.source(), x));
  if (res.rows() == 0) throw InputError(fmt::format("{}: no rows", res.source()));
  const std::vector<double> t = res.Times("t");
  std::array<std::vector<double>, 6> xy;
  for (int i = 0; i < 6; ++i) xy[static_cast<std::size_t>(i)] = res.Numbers(need[1 + i]);

  AnimationPlan p;
  p.objects = o.objects;
  // each muscle's columns, anchor and force scale
  std::vector<std::vector<double>> F, T, P;
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (std::size_t i = 0; i < suffixes.size(); ++i) {
    const std::string& x = suffixes[i];
    AnimationPlan::Muscle m;
    if (!x.empty()) m.name = x.substr(1);
    const double dy = -0.008 * static_cast<double>(i);  // each muscle below the one before
    m.anchor.y += dy;
    m.end.y += dy;
    m.has_temperature = res.Has("T" + x);
    m.has_power = res.Has("P" + x);
    F.push_back(res.Numbers("F" + x));
    T.push_back(m.has_temperature ? res.Numbers("T" + x) : std::vector<double>{});
    P.push_back(m.has_power ? res.Numbers("P" + x) : std::vector<double>{});
    double fmax = 0.0;
    for (double v : F.back()) fmax = std::max(fmax, v);
    m.force_max = fmax > 0.0 ? fmax : 1.0;
    if (m.has_temperature) {
      const auto [lo, hi] = std::minmax_element(T.back().begin(), T.back().end());
      t_lo = std::min(t_lo, *lo);
      t_hi = std::max(t_hi, *hi);
      p.has_temperature = true;
    }
    p.muscles.push_back(m);
  }
  p.bottom_band = kBottomBand + kBarRow * static_cast<double>(p.muscles.size() - 1);
  if (p.has_temperature) {
    p.temperature_lo = t_lo;
    p.temperature_hi = t_hi;
    if (p.temperature_hi - p.temperature_lo < 1.0) {
      const double mid = 0.5 * (p.temperature_lo + p.temperature_hi);
      p.temperature_lo = mid - 0.5;
      p.temperature_hi = mid + 0.5;
    }
  }
  p.width = o.width;
  p.height = o.height;
  p.fps = o.fps;
  p.speed = o.speed;
  // frame times
  const double t0 = t.front(), t1 = t.back(), duration = t1 - t0;
  const double intervals = std::ceil(duration * o.fps / o.speed - 1e-9);
  if (intervals + 1 > static_cast<double>(kMaxFrames))
    throw InputError(
        fmt::format("animation of {} s at {} fps and speed {} would have {} frames (at most {}): "
                    "lower --fps or raise --speed",
                    duration, o.fps, o.speed, intervals + 1, kMaxFrames));
  const std::size_t n = static_cast<std::size_t>(std::max(0.0, intervals));
  p.frames.resize(n + 1);
  std::size_t row = 0;
  for (std::size_t k = 0; k <= n; ++k) {
    AnimationFrame& f = p.frames[k];
    f.t = k == n ? t1 : t0 + static_cast<double>(k) * o.speed / o.fps;
    while (row + 1 < t.size() && t[row + 1] <= f.t) ++row;
    const std::size_t r1 = std::min(row + 1, t.size() - 1);
    const double w = r1 == row ? 0.0 : (f.t - t[row]) / (t[r1] - t[row]);
    auto lerp = [&](const std::vector<double>& v) { return v[row] + w * (v[r1] - v[row]); };
    f.joints[0] = {0.0, 0.0};
    for (int j = 0; j < 3; ++j)
      f.joints[static_cast<std::size_t>(j + 1)] = {lerp(xy[static_cast<std::size_t>(2 * j)]),
                                                   lerp(xy[static_cast<std::size_t>(2 * j + 1)])};
    f.muscles.resize(p.muscles.size());
    for (std::size_t m = 0; m < p.muscles.size(); ++m) {
      f.muscles[m].force = lerp(F[m]);
      if (p.muscles[m].has_temperature) f.muscles[m].temperature = lerp(T[m]);
      if (p.muscles[m].has_power) f.muscles[m].power = lerp(P[m]);
    }
  }
  // the pixel map: every row's joints (and the palm) fit in the drawing area with equal scales
  Point a, b;
  PalmCorners(p, a, b);
  double x_lo = a.x, x_hi = b.x, y_lo = a.y, y_hi = b.y;
  Point wa, wb;  // and the muscle with its anchor
  WallCorners(p, wa, wb);
  x_lo = std::min(x_lo, wa.x);
  y_lo = std::min({y_lo, wa.y, p.muscles.back().anchor.y - p.muscle_amplitude});
  y_hi = std::max({y_hi, wb.y, p.muscles.front().anchor.y + p.muscle_amplitude});
  for (const AnimationObject& ob : o.objects)  // circles in full; planes extend to the frame
    if (ob.circle) {
      x_lo = std::min(x_lo, ob.center.x - ob.radius);
      x_hi = std::max(x_hi, ob.center.x + ob.radius);
      y_lo = std::min(y_lo, ob.center.y - ob.radius);
      y_hi = std::max(y_hi, ob.center.y + ob.radius);
    }
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int j = 0; j < 3; ++j) {
      x_lo = std::min(x_lo, xy[static_cast<std::size_t>(2 * j)][i]);
      x_hi = std::max(x_hi, xy[static_cast<std::size_t>(2 * j)][i]);
      y_lo = std::min(y_lo, xy[static_cast<std::size_t>(2 * j + 1)][i]);
      y_hi = std::max(y_hi, xy[static_cast<std::size_t>(2 * j + 1)][i]);
    }
  p.link_width = std::max(3.0, std::round(std::min(o.width, o.height) / 60.0));
  p.joint_radius = 0.9 * p.link_width + 1.0;
  const double pad = kMargin + p.joint_radius;
  const double bar_band = p.has_temperature ? kBarBand : 0.0;
  const double area_w = o.width - bar_band - 2 * pad,
               area_h = o.height - kTopBand - p.bottom_band - 2 * pad;
  if (!(area_w > 10 && area_h > 10))
    throw InputError("animation size too small to draw the finger");
  p.scale = std::min(area_w / (x_hi - x_lo), area_h / (y_hi - y_lo));
  const double cx = 0.5 * (x_lo + x_hi), cy = 0.5 * (y_lo + y_hi);
  p.origin = {(o.width - bar_band) / 2.0 - p.scale * cx,
              kTopBand + pad + area_h / 2.0 + p.scale * cy};
  for (auto& f : p.frames)
    for (int j = 0; j < 4; ++j)
      f.pixels[static_cast<std::size_t>(j)] = p.ToPixel(f.joints[static_cast<std::size_t>(j)]);
  const std::size_t stride = (t.size() + 4999) / 5000;
  for (std::size_t i = 0; i < t.size(); i += stride) {
    p.tip_path.push_back(p.ToPixel({xy[4][i], xy[5][i]}));
    p.tip_times.push_back(t[i]);
  }
  return p;
}

Image RenderFrame(const AnimationPlan& plan, std::size_t k, const Provenance& provenance) {
  if (k >= plan.frames.size())
    throw InputError(fmt::format("frame {} of {}", k, plan.frames.size()));
  Surface s = DrawSurface(plan, k, provenance);
  return ToImage(s.get());
}

Image ReadPng(const std::filesystem::path& png) {
  Surface s(cairo_image_surface_create_from_png(png.c_str()));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw InputError(fmt::format("{}: cannot read PNG: {}", png.string(),
                                 cairo_status_to_string(cairo_surface_status(s.get()))));
  cairo_surface_flush(s.get());
  return ToImage(s.get());
}

std::string AnimationSvg(const AnimationPlan& p, const Provenance& pr) {
  const std::size_t n = p.frames.size();
  const double total = static_cast<double>(n) / p.fps;  // s, each frame shown 1/fps
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"DejaVu Sans, sans-serif\">\n",
      p.width, p.height);
  s += fmt::format("<title>tcpfinger animation: {}</title>\n", XmlEscape(pr.result));
  s += fmt::format("<metadata id=\"tcpfinger-provenance\">{}</metadata>\n", XmlEscape(pr.Full()));
  s += fmt::format("<desc>{} frames at {} fps, {} s of simulated time per s</desc>\n", n,
                   FormatNumber(p.fps), FormatNumber(p.speed));
  s += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  for (const AnimationObject& ob : p.objects) {
    const std::vector<Point> outline = ObjectOutline(p, ob);
    if (outline.size() < 3) continue;
    s += fmt::format("<polygon class=\"object\" fill=\"{}\" points=\"", Hex(kObjectColour));
    for (std::size_t i = 0; i < outline.size(); ++i)
      s += fmt::format("{}{:.2f},{:.2f}", i ? " " : "", outline[i].x, outline[i].y);
    s += "\"/>\n";
  }
  Point a, b;
  PalmCorners(p, a, b);
  const Point pa = p.ToPixel(a), pb = p.ToPixel(b);
  s += fmt::format(
      "<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"#cccccc\"/>\n",
      std::min(pa.x, pb.x), std::min(pa.y, pb.y), std::abs(pb.x - pa.x), std::abs(pb.y - pa.y));
  // the muscle's anchor and the tendon
  Point wa, wb;
  WallCorners(p, wa, wb);
  const Point qa = p.ToPixel(wa), qb = p.ToPixel(wb);
  s += fmt::format(
      "<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"/>\n",
      std::min(qa.x, qb.x), std::min(qa.y, qb.y), std::abs(qb.x - qa.x), std::abs(qb.y - qa.y),
      Hex(kWallColour));
  std::vector<std::string> coils;
  for (std::size_t m = 0; m < p.muscles.size(); ++m) {
    const AnimationPlan::Muscle& mu = p.muscles[m];
    const Point te = p.ToPixel(mu.end), tm = p.ToPixel({0.0, mu.end.y});
    s += fmt::format(
        "<line class=\"tendon\" x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" "
        "stroke=\"{}\" stroke-width=\"{}\"/>\n",
        te.x, te.y, tm.x, tm.y, Hex(TendonColour(p, m)), p.muscles.size() == 1 ? "1.5" : "2.5");
    std::string coil;
    for (const Point& c : MuscleCoil(p, mu)) {
      const Point q = p.ToPixel(c);
      coil += fmt::format("{}{:.2f},{:.2f}", coil.empty() ? "" : " ", q.x, q.y);
    }
    coils.push_back(std::move(coil));
  }
  // the colour bar: the map's stops as a vertical gradient, hot at the top
  const PixelRect tb = TemperatureBar(p);
  if (p.has_temperature) {
    s += "<g class=\"colourbar\"><defs><linearGradient id=\"tcpfinger-temperature\" x1=\"0\" "
         "y1=\"1\" x2=\"0\" y2=\"0\">";
    for (int i = 0; i <= 4; ++i)
      s += fmt::format("<stop offset=\"{}\" stop-color=\"{}\"/>", FormatNumber(i / 4.0),
                       Hex(TemperatureColour(i / 4.0)));
    s += "</linearGradient></defs>";
    s += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
        "fill=\"url(#tcpfinger-temperature)\" stroke=\"#4d4d4d\"/>",
        tb.x0, tb.y0, tb.w, tb.h);
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">T, \u00b0C</text>",
                     tb.x0 - 4, tb.y0 - 7);
    s += fmt::format(
        "<text class=\"colourbar-hi\" x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{:.1f}</text>",
        tb.x0 + tb.w + 4, tb.y0 + 9, p.temperature_hi);
    s += fmt::format(
        "<text class=\"colourbar-lo\" x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{:.1f}</text>",
        tb.x0 + tb.w + 4, tb.y0 + tb.h, p.temperature_lo);
    s += "</g>\n";
  }
  // the whole fingertip path, faint
  s += "<polyline fill=\"none\" stroke=\"#a6cee3\" stroke-width=\"2\" points=\"";
  for (std::size_t k = 0; k < p.tip_path.size(); ++k)
    s += fmt::format("{}{:.2f},{:.2f}", k ? " " : "", p.tip_path[k].x, p.tip_path[k].y);
  s += "\"/>\n";
  for (std::size_t m = 0; m < p.muscles.size(); ++m) {
    const Bar bar = ForceBar(p, m);
    s += fmt::format("<text x=\"14\" y=\"{:.1f}\" font-size=\"14\">{}</text>\n", bar.y0 + 13,
                     XmlEscape(BarLabel(p.muscles[m])));
    s += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
        "stroke=\"#4d4d4d\"/>\n",
        bar.x0 + 0.5, bar.y0 + 0.5, bar.w - 1, bar.h - 1);
  }
  s += fmt::format("<text x=\"14\" y=\"{}\" font-size=\"11\" fill=\"#666666\">{}</text>\n",
                   p.height - 10, XmlEscape(ShortProvenance(pr)));
  for (std::size_t k = 0; k < n; ++k) {
    const AnimationFrame& f = p.frames[k];
    s += fmt::format("<g class=\"frame\" id=\"frame{}\" data-t=\"{}\" display=\"{}\">", k,
                     FormatNumber(f.t), k == 0 ? "inline" : "none");
    // switch this frame on during [k, k+1) / n of the loop
    const double on = static_cast<double>(k) / static_cast<double>(n);
    const double off = static_cast<double>(k + 1) / static_cast<double>(n);
    std::string values, times;
    if (k == 0 && n == 1) {
      values = "inline";
      times = "0";
    } else if (k == 0) {
      values = "inline;none";
      times = fmt::format("0;{:.6f}", off);
    } else if (k + 1 == n) {
      values = "none;inline";
      times = fmt::format("0;{:.6f}", on);
    } else {
      values = "none;inline;none";
      times = fmt::format("0;{:.6f};{:.6f}", on, off);
    }
    s += fmt::format(
        "<animate attributeName=\"display\" values=\"{}\" keyTimes=\"{}\" dur=\"{}s\" "
        "calcMode=\"discrete\" repeatCount=\"indefinite\"/>",
        values, times, FormatNumber(total));
    for (std::size_t m = 0; m < p.muscles.size(); ++m) {
      s += fmt::format(
          "<polyline class=\"muscle\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" "
          "stroke-linejoin=\"round\" points=\"{}\"/>",
          Hex(MuscleColour(p, m, f)), FormatNumber(CoilWidth(p)), coils[m]);
      if (p.muscles[m].has_temperature) {
        const double ym = tb.y0 + (1.0 - TemperatureFraction(p, f.muscles[m].temperature)) * tb.h;
        s += fmt::format(
            "<line class=\"marker\" x1=\"{:.1f}\" y1=\"{:.2f}\" x2=\"{:.1f}\" y2=\"{:.2f}\" "
            "stroke=\"#000000\" stroke-width=\"2\"/>",
            tb.x0 - 5, ym, tb.x0 + tb.w + 2, ym);
      }
    }
    if (const std::string r = ReadoutText(p, f); !r.empty())
      s += fmt::format("<text class=\"readout\" x=\"14\" y=\"{}\" font-size=\"12\">{}</text>",
                       p.height - 24, XmlEscape(r));
    s += fmt::format(
        "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linecap=\"round\" "
        "stroke-linejoin=\"round\" points=\"",
        Hex(kLinkColour), FormatNumber(p.link_width));
    for (int j = 0; j < 4; ++j)
      s += fmt::format("{}{:.3f},{:.3f}", j ? " " : "", f.pixels[j].x, f.pixels[j].y);
    s += "\"/>";
    for (int j = 0; j < 4; ++j)
      s += fmt::format("<circle cx=\"{:.3f}\" cy=\"{:.3f}\" r=\"{}\" fill=\"{}\"/>", f.pixels[j].x,
                       f.pixels[j].y, FormatNumber(p.joint_radius), Hex(kJointColours[j]));
    s += fmt::format("<text x=\"14\" y=\"27\" font-size=\"18\" font-weight=\"bold\">{}</text>",
                     XmlEscape(TimeText(p, f)));
    for (std::size_t m = 0; m < p.muscles.size(); ++m) {
      const Bar bar = ForceBar(p, m);
      const double force = f.muscles[m].force;
      const double frac = std::clamp(force / p.muscles[m].force_max, 0.0, 1.0);
      s += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.2f}\" height=\"{:.1f}\" fill=\"{}\"/>",
          bar.x0, bar.y0, bar.w * frac, bar.h, Hex(BarColour(p, m)));
      s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"14\">{:.3f} N</text>",
                       bar.x0 + bar.w + 8, bar.y0 + 13, force);
    }
    s += "</g>\n";
  }
  s += "</svg>\n";
  return s;
}

AnimationPlan WriteAnimation(const CsvTable& result, const Provenance& provenance,
                             const std::filesystem::path& out, const AnimateOptions& options) {
  const std::string ext = Lower(out.extension().string());
  if (ext != ".gif" && ext != ".mp4" && ext != ".svg")
    throw InputError(fmt::format("{}: unknown animation format '{}': expected .gif, .mp4 or .svg",
                                 out.string(), ext));
  if (ext == ".mp4" && (options.width % 2 != 0 || options.height % 2 != 0))
    throw InputError(
        fmt::format("{}: MP4 (H.264, yuv420p) needs an even width and height, not {}x{}",
                    out.string(), options.width, options.height));
  AnimationPlan plan = PlanAnimation(result, options);
  if (ext == ".svg") {
    WriteFileAtomic(out, AnimationSvg(plan, provenance));
  } else {
    Encode(plan, provenance, out, ext == ".gif");
  }
  return plan;
}

}  // namespace tcpfinger
