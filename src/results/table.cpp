#include "tcpfinger/results/table.hpp"

#include <fmt/format.h>

#include <cmath>

#include "tcpfinger/errors.hpp"

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/model/muscle_geometry.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger {

const Column* Table::Find(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

Table MakeTable(const FingerSystem& sys, const SimulationResult& r) {
  const std::size_t n = r.t.size();
  const std::vector<ColumnSpec> specs = OutputColumns(sys);
  Table tab;
  for (const auto& spec : specs) tab.columns.push_back({spec.name, spec.unit, std::vector<double>(n)});
  Signals signals;
  for (std::size_t i = 0; i < n; ++i) {
    const Sample sample = MakeSample(sys, r.t[i], r.x[i], signals);
    for (std::size_t c = 0; c < specs.size(); ++c) tab.columns[c].values[i] = specs[c].value(sample);
  }
  // the states are checked during the run; a derived value (a position, an energy) can still
  // overflow for non-physical parameters: no NaN or inf reaches an output
  for (const auto& c : tab.columns)
    for (std::size_t i = 0; i < c.values.size(); ++i)
      if (!std::isfinite(c.values[i]))
        throw SimulationError(fmt::format("t = {:.6g} s: output column '{}' is not finite ({}): the parameters "
                                          "are not physical (check lengths, masses and the input)",
                                          r.t[i], c.name, c.values[i]));
  return tab;
}

std::string ToCsv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    out += (c ? "," : "") + table.columns[c].name;
  out += '\n';
  const std::size_t n = table.rows();
  out.reserve(out.size() + n * table.columns.size() * 14);
  fmt::memory_buffer buf;
  for (std::size_t i = 0; i < n; ++i) {
    buf.clear();
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      if (c) buf.push_back(',');
      fmt::format_to(std::back_inserter(buf), "{}", table.columns[c].values[i]);
    }
    buf.push_back('\n');
    out.append(buf.data(), buf.size());
  }
  return out;
}

std::string RunRecord(const Config& config, const std::string& command) {
  std::string record = fmt::format("# written by tcpfinger {}\n# command: {}\n# source config: {}\n\n{}", kVersion,
                                   EscapeControl(command), EscapeControl(config.source.string()), ToToml(config));
  // the values a thermal muscle ran on, derived or given (comments: the record reads back as is)
  if (config.muscle.model == MuscleKind::kThermal)
    record += "# the thermal muscle's lumped values (docs/muscle.md; tcpfinger muscle prints them):\n" +
              DescribeDerivedMuscle(config.muscle, "#   ");
  return record;
}

}  // namespace tcpfinger
