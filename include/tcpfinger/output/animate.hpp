#pragma once
/// @file animate.hpp
/// The finger's links and joints drawn in the plane over time, headless: frames drawn with
/// cairo and encoded by ffmpeg (GIF, MP4), or an animated SVG (SMIL, no tool needed). Each
/// frame shows the time stamp, the tendon force as a bar and the program version; when the
/// result has a muscle temperature column `T`, the muscle (drawn schematically as a coil behind
/// the palm, pulling the tendon) is coloured by its temperature on a colour bar, and the
/// temperature and (with a `P` column) the electrical power are written under the force bar.
///
/// Frames: with duration D = t_last - t_first of the result, frame rate fps and playback speed
/// s (0.25: four times slower than real time), there are ceil(D fps / s) + 1 frames: frame k
/// shows the finger at t_first + k s / fps, the last one exactly at t_last. So a 5 s run at
/// 25 fps gives 126 frames, the first at t = 0 and the last at t = 5 s. Between two CSV rows
/// the joint positions and the force are interpolated linearly.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/output/provenance.hpp"

namespace tcpfinger {

struct Point {
  double x = 0.0;
  double y = 0.0;
};

/// A rigid object to draw (an [[object]] of the run: the CLI reads them from the run record;
/// the animation itself needs only the CSV): a circle, or a plane's solid side.
struct AnimationObject {
  bool circle = false;
  Point point, normal{0.0, 1.0};  ///< plane: a surface point and the outward normal, m
  Point center;                   ///< circle: m
  double radius = 0.0;            ///< circle: m
};

struct AnimateOptions {
  double fps = 25.0;   ///< frames per second of the animation
  int width = 640;     ///< px
  int height = 480;    ///< px
  double speed = 1.0;  ///< simulated seconds per second of animation (0.25: slow motion)
  std::vector<AnimationObject> objects;  ///< drawn behind the finger; circles fit in the frame
};

struct AnimationFrame {
  double t = 0.0;               ///< simulated time, s
  std::array<Point, 4> joints;  ///< MCP, PIP, DIP, fingertip, m (MCP at the origin)
  std::array<Point, 4> pixels;  ///< the same in image pixels (x to the right, y down)
  /// One muscle at this frame (AnimationPlan::muscles, one per actuator).
  struct Muscle {
    double force = 0.0;                                             ///< tendon force F, N
    double temperature = std::numeric_limits<double>::quiet_NaN();  ///< deg C (if any)
    double power = std::numeric_limits<double>::quiet_NaN();        ///< electrical P, W (if any)
  };
  std::vector<Muscle> muscles;
};

/// A rectangle in image pixels (x right, y down).
struct PixelRect {
  double x0 = 0.0, y0 = 0.0, w = 0.0, h = 0.0;
};

/// Where everything is drawn: one world-to-pixel map for the whole animation.
struct AnimationPlan {
  int width = 0, height = 0;
  double fps = 0.0, speed = 1.0;
  double scale = 0.0;                           ///< px per m (equal on x and y)
  Point origin;                                 ///< pixel position of the MCP joint
  double link_width = 0.0, joint_radius = 0.0;  ///< px
  /// One muscle: one per actuator of the run (its columns F, T, P, or F_<name>, T_<name>,
  /// P_<name> with several), each drawn from its fixed anchor to where its tendon enters the
  /// palm (m; schematic, not to scale), the second below the first, and so on, each with its
  /// own force bar.
  struct Muscle {
    std::string name;  ///< the actuator's name ("" for a result with one actuator)
    Point anchor{-0.070, -0.004}, end{-0.016, -0.004};
    bool has_temperature = false;  ///< the result has its temperature column (deg C)
    bool has_power = false;        ///< the result has its power column (W)
    double force_max = 1.0;        ///< N, its full force bar
  };
  std::vector<Muscle> muscles;
  double muscle_amplitude = 0.0035;      ///< m, half a coil's height
  std::vector<AnimationObject> objects;  ///< as given (AnimateOptions::objects)
  bool has_temperature = false;          ///< some muscle has a temperature: the colour bar
  double bottom_band = 64.0;             ///< px below the drawing: the force bars and footer
  /// deg C, the colour bar's range: the smallest and largest temperature of the result's
  /// muscles (widened about their middle to 1 deg C when closer)
  double temperature_lo = 0.0, temperature_hi = 1.0;
  std::vector<AnimationFrame> frames;
  /// the fingertip's path from the CSV rows (at most 5000, evenly spaced), px, with the times
  std::vector<Point> tip_path;
  std::vector<double> tip_times;
  /// pixel (x right, y down) of a point in the plane (m, y up)
  Point ToPixel(const Point& m) const { return {origin.x + scale * m.x, origin.y - scale * m.y}; }
};

/// Colours (0xRRGGBB) of the joints (MCP, PIP, DIP, fingertip) and links.
inline constexpr std::array<std::uint32_t, 4> kJointColours = {0x333333, 0xd62728, 0xff7f0e,
                                                               0x2ca02c};
inline constexpr std::uint32_t kLinkColour = 0x1f77b4;
inline constexpr std::uint32_t kForceColour = 0x9467bd;
/// The muscle with no temperature column (a force-input run), and the tendon.
inline constexpr std::uint32_t kMuscleColour = 0xaaaaaa;
inline constexpr std::uint32_t kTendonColour = 0x777777;
/// The objects' fill.
inline constexpr std::uint32_t kObjectColour = 0xd9c9a3;

/// The temperature colour map: K. Moreland's diverging "cool to warm" map (2009), as five stops
/// at fractions 0, 0.25, 0.5, 0.75, 1 (0x3b4cc0, 0x7c9ff9, 0xdddddd, 0xf59c7d, 0xb40426)
/// interpolated linearly in RGB, each channel rounded to the nearest integer. `fraction` is
/// (T - lo) / (hi - lo), clamped to [0, 1].
std::uint32_t TemperatureColour(double fraction);
/// The fraction of the colour bar a temperature takes (clamped to [0, 1]).
double TemperatureFraction(const AnimationPlan& plan, double temperature);
/// The colour bar (hot at the top, cold at the bottom), right of the drawing area; drawn when
/// the result has a temperature column.
PixelRect TemperatureBar(const AnimationPlan& plan);

/// Frame times, poses and the pixel map. Needs the columns t, F (or F_<name> of every actuator),
/// pip_x .. tip_y (T and P are used when present). Throws
/// InputError for a bad result or options.
AnimationPlan PlanAnimation(const CsvTable& result, const AnimateOptions& options);

/// An RGB image, 3 bytes a pixel, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  /// 0xRRGGBB at pixel (x, y)
  std::uint32_t At(int x, int y) const;
};

/// Frame k drawn with cairo.
Image RenderFrame(const AnimationPlan& plan, std::size_t k, const Provenance& provenance);
/// Reads a PNG file (cairo). Throws InputError.
Image ReadPng(const std::filesystem::path& png);

/// The animated SVG of a plan: one <g class="frame"> per frame, switched by SMIL animations.
std::string AnimationSvg(const AnimationPlan& plan, const Provenance& provenance);

/// Writes `out`; the format comes from its extension: .gif, .mp4 (ffmpeg, libx264; even width
/// and height) or .svg. GIF and MP4 carry Full() provenance as a comment. Throws ToolError if
/// ffmpeg is missing (Debian package ffmpeg) or fails, InputError for bad input.
AnimationPlan WriteAnimation(const CsvTable& result, const Provenance& provenance,
                             const std::filesystem::path& out, const AnimateOptions& options);

}  // namespace tcpfinger
