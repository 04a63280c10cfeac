// tcpfinger compare: a simulated CSV against a measured one (docs/analysis.md).
#include <fmt/format.h>

#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/analysis/compare.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::cli {

using namespace tcpfinger::analysis;

void AddCompare(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "compare",
      "Compare a simulated CSV with a measured one: RMSE, NRMSE, max error, R^2, Pearson r, "
      "peak and time-to-peak errors per signal on a common time grid");
  struct Args {
    std::string sim, measured, angle_unit, time_column = "t", out, json;
    bool strict = false;
    std::vector<std::string> signals, columns;
    double dt = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("simulated", a->sim, "Simulated CSV (tcpfinger simulate output; time column t)")
      ->required();
  cmd->add_option("measured", a->measured,
                  "Measured CSV with a time column and columns named as the simulated ones")
      ->required();
  cmd->add_option("--signals", a->signals,
                  "Columns to compare, e.g. --signals q1,q2,q3 (default: every "
                  "measured column the simulated CSV also has)")
      ->delimiter(',');
  cmd->add_option("--angle-unit", a->angle_unit,
                  "Unit of q1..q3 (dq1..dq3 per s) in the measured CSV: rad | deg; "
                  "with deg, angle metrics are reported in deg (default: the "
                  "header's unit, 'q1 [deg]', else rad)");
  cmd->add_flag(
      "--strict", a->strict,
      "Refuse measured angles that look like degrees when no unit is given (exit code 2)");
  cmd->add_option("--time-column", a->time_column,
                  "Time column of the measured CSV, s (as plot's and report's --time-column)");
  cmd->add_option(
      "--column", a->columns,
      "Map a simulated column to a measured one, e.g. --column q1=mcp_deg (repeatable; unlisted "
      "columns match by name; as plot's and report's --column)");
  cmd->add_option("--dt", a->dt,
                  "Common grid step in s (default 0: the measured times inside the overlap)")
      ->check(FiniteNumber());
  cmd->add_option("-o,--output", a->out, "Write the metrics as CSV");
  cmd->add_option("--json", a->json, "Write the metrics as JSON");
  cmd->callback([&action, a]() {
    action = [a]() {
      CompareOptions o;
      o.signals = a->signals;
      o.measured_time_column = a->time_column;
      if (!a->angle_unit.empty())
        o.measured_angle_unit = ParseAngleUnit(a->angle_unit, "--angle-unit");
      if (!(a->dt >= 0)) throw InputError(fmt::format("--dt {}: expected a step >= 0 s", a->dt));
      o.dt = a->dt;
      o.units = RecordedColumnUnits(a->sim, "compare");
      for (const auto& m : a->columns) {
        const auto eq = m.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
          throw InputError(fmt::format("--column {}: expected SIMULATED=MEASURED, e.g. q1=mcp_deg",
                                       QuoteValue(m)));
        if (!o.columns.emplace(m.substr(0, eq), m.substr(eq + 1)).second)
          throw InputError(fmt::format("--column {}: column '{}' is mapped twice", QuoteValue(m),
                                       m.substr(0, eq)));
      }
      CheckOutputs("compare", {{a->sim, "the simulated CSV"}, {a->measured, "the measured CSV"}},
                   {{a->out, "-o"}, {a->json, "--json"}});
      const CsvTable sim = CsvTable::Read(a->sim);
      const CsvTable meas = CsvTable::Read(a->measured);
      const Comparison c = Compare(sim, meas, o);
      WarnMeasured(c.warnings, a->strict);
      WriteStdout(ComparisonText(c));
      OutputSet outputs;  // -o and --json: both new or both as they were
      if (!a->out.empty()) outputs.Add(a->out, ComparisonCsv(c));
      if (!a->json.empty()) outputs.Add(a->json, ComparisonJson(c));
      outputs.Commit();
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
