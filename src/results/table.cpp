#include "tcpfinger/results/table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <system_error>

#include "tcpfinger/errors.hpp"

#include "../io/sha256.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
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
  for (const auto& spec : specs)
    tab.columns.push_back({spec.name, spec.unit, std::vector<double>(n)});
  Signals signals;
  for (std::size_t i = 0; i < n; ++i) {
    const Sample sample = r.modes.empty() ? MakeSample(sys, r.t[i], r.x[i], signals)
                                          : MakeSample(sys, r.t[i], r.x[i], r.modes[i], signals);
    for (std::size_t c = 0; c < specs.size(); ++c)
      tab.columns[c].values[i] = specs[c].value(sample);
  }
  // the states are checked during the run; a derived value (a position, an energy) can still
  // overflow for non-physical parameters: no NaN or inf reaches an output
  for (const auto& c : tab.columns)
    for (std::size_t i = 0; i < c.values.size(); ++i)
      if (!std::isfinite(c.values[i]))
        throw SimulationError(
            fmt::format("t = {:.6g} s: output column '{}' is not finite ({}): the parameters "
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

namespace {
constexpr std::string_view kCsvHashKey = "# csv_sha256 = ";
}  // namespace

std::string RunRecord(const Config& config, const std::string& command,
                      std::optional<std::string_view> csv,
                      const std::vector<std::string>& warnings) {
  const std::string hash =
      csv ? fmt::format("{}{}\n", kCsvHashKey, Sha256Hex(*csv)) : std::string();
  std::string record = fmt::format(
      "# written by tcpfinger {}\n# command: {}\n# source config: {}\n{}\n{}", kVersion,
      EscapeControl(command), EscapeControl(config.source.string()), hash, ToToml(config));
  // the values a thermal muscle ran on, derived or given (comments: the record reads back as is)
  for (int a = 0; a < config.num_actuators(); ++a) {
    const ActuatorParams& act = config.actuators[static_cast<std::size_t>(a)];
    if (act.muscle.model != MuscleKind::kThermal) continue;
    record += config.actuator_form()
                  ? fmt::format(
                        "# actuator {}'s thermal muscle, its lumped values (docs/muscle.md; "
                        "tcpfinger muscle prints them):\n",
                        EscapeControl(act.name))
                  : std::string(
                        "# the thermal muscle's lumped values (docs/muscle.md; tcpfinger "
                        "muscle prints them):\n");
    record += DescribeDerivedMuscle(act.muscle, "#   ");
  }
  if (!warnings.empty()) {
    record += "# the run's warnings:\n";
    for (const std::string& w : warnings) record += "#   " + EscapeControl(w) + "\n";
  }
  return record;
}

void AddRunOutputs(std::vector<FileUse>& outputs, const std::filesystem::path& out,
                   const std::string& role) {
  if (out.empty()) return;
  outputs.push_back({out, role});
  if (!IsInPlaceOutput(out))
    outputs.push_back(
        {RunRecordPath(out), "the run record", fmt::format("(beside {} {})", role, out.string())});
}

std::optional<std::string> RecordedCsvHash(std::string_view record) {
  // only the comment block at the top (the one RunRecord writes): a line further down is not ours
  while (!record.empty() && record.front() == '#') {
    const std::size_t end = std::min(record.find('\n'), record.size());
    std::string_view line = record.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.substr(0, kCsvHashKey.size()) == kCsvHashKey) {
      const std::string_view hex = line.substr(kCsvHashKey.size());
      if (hex.size() == 64 && hex.find_first_not_of("0123456789abcdef") == std::string_view::npos)
        return std::string(hex);
      return std::nullopt;
    }
    record.remove_prefix(std::min(end + 1, record.size()));
  }
  return std::nullopt;
}

std::optional<std::string> RecordCsvMismatch(const std::filesystem::path& record) {
  const std::string name = record.filename().string();
  if (name.size() <= kRunRecordExtension.size() ||
      name.compare(name.size() - kRunRecordExtension.size(), kRunRecordExtension.size(),
                   kRunRecordExtension) != 0)
    return std::nullopt;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(record, ec)) return std::nullopt;
  const std::optional<std::string> recorded = RecordedCsvHash(ReadInputFile(record, "config file"));
  if (!recorded) return std::nullopt;
  const std::filesystem::path csv =
      record.parent_path() / (name.substr(0, name.size() - kRunRecordExtension.size()) + ".csv");
  // none there, or not a regular file (a FIFO would be read forever): nothing to compare
  if (!std::filesystem::is_regular_file(csv, ec)) return std::nullopt;
  // streamed: a CSV may be as large as an input may be (files.hpp), more than is worth holding
  std::ifstream in(csv, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("{}: cannot open the CSV beside the run record {}", csv.string(),
                                 record.string()));
  Sha256 sha;
  std::string chunk(std::size_t{1} << 20, '\0');
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    sha.Update(std::string_view(chunk.data(), static_cast<std::size_t>(in.gcount())));
  }
  if (in.bad()) throw InputError(fmt::format("{}: read failed", csv.string()));
  const std::string actual = sha.HexDigest();
  if (actual == *recorded) return std::nullopt;
  return fmt::format(
      "{}: the CSV beside it, {}, is not the one this run record was written with (its SHA-256 "
      "{}... is not the recorded csv_sha256 {}...): the two files come from different runs (a run "
      "killed between writing the CSV and its record?)",
      record.string(), csv.string(), actual.substr(0, 12), recorded->substr(0, 12));
}

}  // namespace tcpfinger
