// tcpfinger plot / animate / report: figures, a finger animation and an HTML report of a result
// CSV, all made headless (gnuplot, cairo + ffmpeg). docs/visualisation.md describes them.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli.hpp"
#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/output/animate.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/output/report.hpp"
#include "tcpfinger/output/tools.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

namespace {

// the measured-data and figure options shared by plot and report
struct FigureArgs {
  std::string experiment;
  std::string exp_time = "t";
  std::vector<std::string> exp_columns;
  std::string angle_unit = "rad";
  CLI::Option* angle_unit_option = nullptr;  // given or not: not given, the header's unit, else rad
  bool strict = false;
  int width = 1000;
  int height = 650;
  std::size_t max_points = 10000;
  std::vector<std::string> only;

  void Add(CLI::App* cmd) {
    cmd->add_option("--experiment", experiment,
                    "Measured data CSV to overlay as points (columns by name, like the result's)");
    cmd->add_option("--exp-time", exp_time, "Time column of the experiment file, s")
        ->capture_default_str();
    cmd->add_option("--exp-column", exp_columns,
                    "Map a result column to an experiment column, e.g. q1=mcp_angle (repeatable; "
                    "unlisted columns match by name)");
    cmd->add_flag(
        "--strict", strict,
        "Refuse experiment angles that look like degrees when no unit is given (exit code 2)");
    angle_unit_option = cmd->add_option("--angle-unit", angle_unit,
                                        "Unit of the experiment's angles (and angular velocities)")
                            ->check(CLI::IsMember({"rad", "deg"}))
                            ->capture_default_str();
    cmd->add_option("--width", width, "Figure width, px")->capture_default_str();
    cmd->add_option("--height", height, "Figure height, px")->capture_default_str();
    cmd->add_option("--max-points", max_points,
                    "Rows per figure before thinning (extremes kept); 0 keeps every row")
        ->check(IntegerIn(0, 1000000000))
        ->capture_default_str();
    cmd->add_option("--only", only,
                    "Make only these figures: angles, velocities, torques, muscle, control, "
                    "contact, path, energy")
        ->delimiter(',');
  }

  PlotOptions Options() const {
    PlotOptions o;
    o.width = width;
    o.height = height;
    o.max_points = max_points;
    o.only = only;
    if (!experiment.empty()) {
      // read and checked as compare, fit, sweep and sensitivity read measured data
      // (io/measured.hpp: at least 2 rows, strictly increasing times, every column a number)
      std::optional<AngleUnit> unit;
      if (angle_unit_option->count() > 0) unit = ParseAngleUnit(angle_unit, "--angle-unit");
      ExperimentOverlay e;
      for (const auto& m : exp_columns) {
        const auto eq = m.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
          throw InputError(
              fmt::format("--exp-column {}: expected RESULT_COLUMN=EXPERIMENT_COLUMN, e.g. q1=mcp",
                          QuoteValue(m)));
        e.columns[m.substr(0, eq)] = m.substr(eq + 1);
      }
      // the degrees check looks at the mapped columns too (--exp-column q1=mcp_deg)
      Experiment loaded = LoadExperiment(experiment, exp_time, unit, "--angle-unit deg", e.columns);
      WarnMeasured(loaded.warnings, strict);
      e.table = std::move(loaded.table);
      e.time_column = exp_time;
      e.angle_unit = loaded.angle_unit;
      o.experiment = std::move(e);
    } else if (!exp_columns.empty()) {
      throw InputError("--exp-column needs --experiment FILE");
    }
    return o;
  }
};

void PrintFigures(const std::vector<PlotFigure>& figures, const std::filesystem::path& dir,
                  const PlotOptions& o) {
  std::string names;
  for (const auto& f : figures) {
    names += (names.empty() ? "" : ", ") + f.name;
    if (!f.messages.empty())
      std::fprintf(stderr, "warning: gnuplot on %s: %s\n", f.gp.c_str(),
                   OneLine(f.messages).c_str());
  }
  const std::string formats = o.png && o.svg ? ".png, .svg" : o.png ? ".png" : ".svg";
  std::fprintf(stderr, "plot: %zu figures in %s: %s (each %s, .dat and an editable .gp)\n",
               figures.size(), dir.c_str(), names.c_str(), formats.c_str());
}

// the files a figure command reads: the result CSV, its run record and the experiment
std::vector<FileUse> ResultInputs(const std::string& csv, const std::string& experiment) {
  std::vector<FileUse> in{{csv, "the result CSV"}};
  in.push_back({RunRecordPath(csv), "its run record"});
  in.push_back({experiment, "the experiment file"});
  return in;
}

// a run record beside the result that is not the one written with it (docs/output.md): the
// figures, animation or report would name a config that did not make the CSV
void WarnRecordMismatch(const std::string& csv, const std::string& what) {
  if (std::filesystem::path(csv).extension() != ".csv") return;  // REC.csv would be another file
  if (const auto m = RecordCsvMismatch(RunRecordPath(csv)))
    std::fprintf(stderr, "warning: %s: %s a config that did not make that CSV\n",
                 EscapeControl(*m).c_str(), what.c_str());
}

}  // namespace

int PlotAfterSimulate(const std::string& csv_text, const std::string& csv_path,
                      const std::string& record_text, const std::string& dir) {
  try {
    const std::string source = csv_path.empty() ? std::string("<stdout>") : csv_path;
    const CsvTable table = CsvTable::Parse(csv_text, source);
    Provenance prov;
    if (csv_path.empty()) {
      prov = MakeProvenance(source, "(none: the CSV went to standard output)", record_text);
    } else {
      prov = LoadProvenance(csv_path);
    }
    const PlotOptions options;
    const auto figures = WritePlots(table, prov, dir, options);
    PrintFigures(figures, dir, options);
    return 0;
  } catch (const Error& e) {
    // one line, as every error; it says that the CSV is safe
    if (csv_path.empty())
      std::fprintf(stderr, "error: --plot: %s\n", e.what());
    else
      std::fprintf(stderr, "error: --plot: %s (the CSV was written whole: %s)\n", e.what(),
                   csv_path.c_str());
    return 2;
  }
}

void AddPlot(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("plot",
                                 "Figures of a result CSV (PNG and SVG via gnuplot, headless), "
                                 "with their data and editable scripts");
  auto csv = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  auto fig = std::make_shared<FigureArgs>();
  auto format = std::make_shared<std::string>("png,svg");
  cmd->add_option("result", *csv, "Result CSV (from tcpfinger simulate)")->required();
  cmd->add_option("-o,--output", *dir, "Output folder (created if missing)")->required();
  cmd->add_option("--format", *format, "png, svg or png,svg")
      ->check(CLI::Validator(
          [](std::string& v) {
            return v == "png" || v == "svg" || v == "png,svg" || v == "svg,png"
                       ? std::string()
                       : "expected png, svg or png,svg, got '" + v + "'";
          },
          "png|svg|png,svg"))
      ->capture_default_str();
  fig->Add(cmd);
  cmd->callback([&action, csv, dir, fig, format]() {
    action = [csv, dir, fig, format]() {
      PlotOptions o;
      o.only = fig->only;
      std::vector<FileUse> outputs;
      for (const auto& f : PlotFiles(*dir, o)) outputs.push_back({f, "-o"});
      CheckOutputs("plot", ResultInputs(*csv, fig->experiment), outputs);
      WarnRecordMismatch(*csv, "the figures name");
      o = fig->Options();
      o.png = format->find("png") != std::string::npos;
      o.svg = format->find("svg") != std::string::npos;
      const CsvTable table = CsvTable::Read(*csv);
      const auto figures = WritePlots(table, LoadProvenance(*csv), *dir, o);
      PrintFigures(figures, *dir, o);
      return 0;
    };
  });
}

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
      if (provenance.has_record) {
        try {
          const Config rec = LoadConfig(provenance.record_path);
          for (const ObjectParams& ob : rec.objects) {
            AnimationObject a;
            a.circle = ob.type == ObjectKind::kCircle;
            a.point = {ob.point.x(), ob.point.y()};
            a.normal = {ob.normal.x(), ob.normal.y()};
            a.center = {ob.center.x(), ob.center.y()};
            a.radius = ob.radius;
            options.objects.push_back(a);
          }
        } catch (const InputError& e) {
          std::fprintf(stderr,
                       "warning: animate: the run record cannot be read (%s): no objects "
                       "drawn\n",
                       e.what());
        }
      }
      const AnimationPlan plan = WriteAnimation(table, provenance, *out, options);
      std::fprintf(stderr, "animate: %s: %zu frames, %dx%d px at %g fps (t = %g to %g s)\n",
                   out->c_str(), plan.frames.size(), plan.width, plan.height, plan.fps,
                   plan.frames.front().t, plan.frames.back().t);
      return 0;
    };
  });
}

void AddReport(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "report",
      "One self-contained HTML report of a result: summary, figures, finger animation, config");
  auto csv = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto fig = std::make_shared<FigureArgs>();
  auto keep = std::make_shared<std::string>();
  auto no_figures = std::make_shared<bool>(false);
  auto samples = std::make_shared<std::size_t>(2000);
  cmd->add_option("result", *csv, "Result CSV (from tcpfinger simulate)")->required();
  cmd->add_option("-o,--output", *out, "Output HTML file")->required();
  cmd->add_option("--figures", *keep, "Keep the figure files (PNG, SVG, .dat, .gp) in this folder");
  cmd->add_flag("--no-figures", *no_figures, "No figures (gnuplot not needed)");
  cmd->add_option("--max-samples", *samples, "Rows embedded for the animation slider")
      ->check(IntegerIn(1, 10000000))
      ->capture_default_str();
  fig->Add(cmd);
  cmd->callback([&action, csv, out, fig, keep, no_figures, samples]() {
    action = [csv, out, fig, keep, no_figures, samples]() {
      std::vector<FileUse> outputs{{*out, "-o"}};
      if (!keep->empty() && !*no_figures) {
        PlotOptions po;
        po.only = fig->only;
        for (const auto& f : PlotFiles(*keep, po)) outputs.push_back({f, "--figures"});
      }
      CheckOutputs("report", ResultInputs(*csv, fig->experiment), outputs);
      WarnRecordMismatch(*csv, "the report names");
      ReportOptions o;
      o.plot = fig->Options();
      o.figures = !*no_figures;
      o.figures_dir = *keep;
      o.max_samples = *samples;
      const CsvTable table = CsvTable::Read(*csv);
      // a controlled run: its control metrics (docs/control.md, "Metrics")
      if (table.Has("ref") && table.Has("y") && table.Has("u") && table.Has("e"))
        o.tables.push_back({"control-metrics", "Control",
                            analysis::ControlMetricsRows(analysis::ComputeControlMetrics(
                                table, RecordedOutputBounds(*csv, "report")))});
      WriteReport(table, LoadProvenance(*csv), *out, o);
      std::fprintf(stderr, "report: %s\n", out->c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
