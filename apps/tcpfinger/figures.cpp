// What plot and report share (figures.hpp), and simulate --plot.
#include "figures.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <optional>

#include "../../src/output/tools.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/measured.hpp"
#include "tcpfinger/output/provenance.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::cli {

void FigureArgs::Add(CLI::App* cmd) {
  cmd->add_option("--experiment", experiment,
                  "Measured data CSV to overlay as points (columns by name, like the result's)");
  // the spelling of compare's options; --exp-time and --exp-column, their former names, stay
  cmd->add_option("--time-column,--exp-time", time_column,
                  "Time column of the experiment file, s (as compare's --time-column; "
                  "--exp-time: its former name)")
      ->capture_default_str();
  cmd->add_option("--column,--exp-column", columns,
                  "Map a result column to an experiment column, e.g. --column q1=mcp_angle "
                  "(repeatable; unlisted columns match by name; as compare's --column; "
                  "--exp-column: its former name)");
  cmd->add_flag(
      "--strict", strict,
      "Refuse experiment angles that look like degrees when no unit is given (exit code 2)");
  angle_unit_option =
      cmd->add_option("--angle-unit", angle_unit,
                      "Unit of the experiment's angles (and angular velocities): rad | deg "
                      "(default: the header's unit, 'q1 [deg]', else rad), as compare's")
          ->check(CLI::IsMember({"rad", "deg"}));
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

PlotOptions FigureArgs::Options() const {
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
    for (const auto& m : columns) {
      const auto eq = m.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
        throw InputError(fmt::format(
            "--column {}: expected RESULT_COLUMN=EXPERIMENT_COLUMN, e.g. q1=mcp", QuoteValue(m)));
      e.columns[m.substr(0, eq)] = m.substr(eq + 1);
    }
    // the degrees check looks at the mapped columns too (--column q1=mcp_deg)
    Experiment loaded =
        LoadExperiment(experiment, time_column, unit, "--angle-unit deg", e.columns);
    WarnMeasured(loaded.warnings, strict);
    e.table = std::move(loaded.table);
    e.time_column = time_column;
    e.angle_unit = loaded.angle_unit;
    o.experiment = std::move(e);
  } else if (!columns.empty()) {
    throw InputError("--column needs --experiment FILE");
  }
  return o;
}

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

std::vector<FileUse> ResultInputs(const std::string& csv, const std::string& experiment) {
  std::vector<FileUse> in{{csv, "the result CSV"}};
  in.push_back({RunRecordPath(csv), "its run record"});
  in.push_back({experiment, "the experiment file"});
  return in;
}

void WarnRecordMismatch(const std::string& csv, const std::string& what) {
  if (std::filesystem::path(csv).extension() != ".csv") return;  // REC.csv would be another file
  if (const auto m = RecordCsvMismatch(RunRecordPath(csv)))
    std::fprintf(stderr, "warning: %s: %s a config that did not make that CSV\n",
                 EscapeControl(*m).c_str(), what.c_str());
}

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

}  // namespace tcpfinger::cli
