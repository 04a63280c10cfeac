// tcpfinger animate: an animation of the finger (GIF or MP4 via cairo and ffmpeg, or an
// animated SVG), headless (docs/visualisation.md).
#include <cstdio>
#include <memory>
#include <string>

#include "cli.hpp"
#include "figures.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/animate.hpp"
#include "tcpfinger/output/provenance.hpp"

namespace tcpfinger::cli {

void AddAnimate(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "animate",
      "Animation of the finger (GIF or MP4 via cairo and ffmpeg, or an animated SVG), headless");
  auto csv = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto o = std::make_shared<AnimateOptions>();
  cmd->add_option("result", *csv, "Result CSV (from tcpfinger simulate)")->required();
  cmd->add_option("-o,--output", *out, "Output file: .gif, .mp4 or .svg")->required();
  cmd->add_option("--fps", o->fps, "Frames per second")
      ->check(FiniteNumber())
      ->capture_default_str();
  cmd->add_option("--width", o->width, "Frame width, px")->capture_default_str();
  cmd->add_option("--height", o->height, "Frame height, px")->capture_default_str();
  cmd->add_option(
         "--speed", o->speed,
         "Simulated seconds per second of animation (0.25: four times slower than real time)")
      ->check(FiniteNumber())
      ->capture_default_str();
  cmd->callback([&action, csv, out, o]() {
    action = [csv, out, o]() {
      CheckOutputs("animate", ResultInputs(*csv, ""), {{*out, "-o"}});
      WarnRecordMismatch(*csv, "the animation names");
      const CsvTable table = CsvTable::Read(*csv);
      const Provenance provenance = LoadProvenance(*csv);
      // the objects of the run ([[object]]) from its run record, when it has one
      AnimateOptions options = *o;
      if (const auto rec = RecordedConfig(*csv, "animate", "no objects drawn"))
        for (const ObjectParams& ob : rec->objects) {
          AnimationObject a;
          a.circle = ob.type == ObjectKind::kCircle;
          a.point = {ob.point.x(), ob.point.y()};
          a.normal = {ob.normal.x(), ob.normal.y()};
          a.center = {ob.center.x(), ob.center.y()};
          a.radius = ob.radius;
          options.objects.push_back(a);
        }
      const AnimationPlan plan = WriteAnimation(table, provenance, *out, options);
      std::fprintf(stderr, "animate: %s: %zu frames, %dx%d px at %g fps (t = %g to %g s)\n",
                   out->c_str(), plan.frames.size(), plan.width, plan.height, plan.fps,
                   plan.frames.front().t, plan.frames.back().t);
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
