#pragma once
// Internal: the parts the [sweep] and [sensitivity] tables share (experiment and outputs keys,
// parameter paths, plan identity), on top of the strict TOML reading of
// src/params/toml_reader.hpp. Errors are InputError "file:line:col: key: what was expected".

#include <fmt/format.h>

#include <toml++/toml.h>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../params/toml_reader.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::analysis::detail {

using tcpfinger::detail::DescribeNode;
using tcpfinger::detail::ParseToml;
using tcpfinger::detail::ReadText;
using tcpfinger::detail::TableReader;

/// The [name] table of a parsed config; InputError "<file>: missing [name] table: expected
/// <expected> (docs/analysis.md)" if there is none, "file:line:col: name: expected a table, ..."
/// if it is not a table.
inline const toml::table& PlanTable(const toml::table& root, const std::string& name,
                                    const std::string& file, const std::string& expected) {
  const toml::table* t = TableReader(root, "", file).Table(name);
  if (!t)
    throw InputError(fmt::format("{}: missing [{}] table: expected {} (docs/analysis.md)", file,
                                 name, expected));
  return *t;
}

/// 64-bit FNV-1a of a text (identifies a plan in run-table metadata).
inline std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// outputs: a non-empty array of output names, each checked against the columns of a run of
/// `base` and the experiment.
inline std::vector<std::string> ReadOutputs(TableReader& r, const Config& base,
                                            const std::shared_ptr<const Experiment>& experiment) {
  if (!r.Has("outputs"))
    r.Missing("outputs", "an array of output names such as [\"peak_q1\", \"t90_q1\"]");
  std::vector<toml::source_region> where;
  std::vector<std::string> names = r.Strings("outputs", &where);
  if (names.empty()) r.FailKey("outputs", "expected at least one output name such as \"peak_q1\"");
  std::vector<OutputSpec> all;
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      all.push_back(ParseOutput(names[i]));
      const OutputEvaluator check(base, {all.back()}, experiment);
      for (std::size_t j = 0; j < i; ++j)
        if (names[j] == names[i])
          throw InputError(fmt::format("output '{}' is listed twice", names[i]));
    } catch (const InputError& e) {
      r.Fail(where[i], fmt::format("{}[{}]", r.Path("outputs"), i), e.what());
    }
  }
  return names;
}

/// The keys experiment, experiment_time_column, experiment_angle_unit and outputs of a [sweep]
/// or [sensitivity] table into `spec`. The experiment path is relative to the config file's
/// folder; the file is loaded here so that a bad table is reported now.
template <class Spec>
void ReadExperimentAndOutputs(TableReader& r, const std::filesystem::path& source,
                              const Config& base, Spec& spec) {
  std::shared_ptr<const Experiment> experiment;
  const std::string file = r.String("experiment", "");
  spec.experiment_time_column = r.String("experiment_time_column", "t");
  std::optional<AngleUnit> unit;  // none: as the header says, else rad (with a warning for degrees)
  if (r.Has("experiment_angle_unit"))
    unit = r.Choice("experiment_angle_unit", "rad", {"rad", "deg"}) == "deg" ? AngleUnit::kDeg
                                                                             : AngleUnit::kRad;
  if (file.empty()) {
    if (r.Has("experiment")) r.FailKey("experiment", "expected a CSV file path, got \"\"");
    for (const char* key : {"experiment_time_column", "experiment_angle_unit"})
      if (r.Has(key)) r.FailKey(key, "does not apply without experiment (a measured CSV)");
  } else {
    std::filesystem::path f(file);
    if (f.is_relative())
      f = (source.has_parent_path() ? source.parent_path() : std::filesystem::path(".")) / f;
    spec.experiment = f.lexically_normal();
    try {
      Experiment e = LoadExperiment(spec.experiment, spec.experiment_time_column, unit,
                                    fmt::format("{} = \"deg\"", r.Path("experiment_angle_unit")));
      spec.experiment_angle_unit = e.angle_unit;
      spec.warnings.insert(spec.warnings.end(), e.warnings.begin(), e.warnings.end());
      experiment = std::make_shared<const Experiment>(std::move(e));
      spec.experiment_data = experiment;
    } catch (const InputError& e) {
      r.FailKey("experiment", e.what());
    }
  }
  spec.outputs = ReadOutputs(r, base, experiment);
  spec.step_budget =
      r.Number("step_budget", spec.step_budget, "x the nominal run's steps per simulated second");
  if (!(spec.step_budget == 0 || (spec.step_budget >= 1 && spec.step_budget <= 1e6)))
    r.FailKey("step_budget", fmt::format("expected 0 (off) or a factor in [1, 1e6], got {}",
                                         FormatNumber(spec.step_budget)));
}

/// The evaluator of a plan's outputs, with the plan's experiment (if any) loaded.
template <class Spec>
OutputEvaluator MakeEvaluator(const Config& base, const Spec& spec) {
  std::shared_ptr<const Experiment> experiment = spec.experiment_data;
  if (!experiment && !spec.experiment.empty())
    experiment = std::make_shared<const Experiment>(
        LoadExperiment(spec.experiment, spec.experiment_time_column, spec.experiment_angle_unit));
  std::vector<OutputSpec> outputs;
  for (const auto& o : spec.outputs) outputs.push_back(ParseOutput(o));
  return OutputEvaluator(base, outputs, experiment);
}

/// Identifies the base config for run-table metadata, so that shards of different configs are
/// not merged: every value of the run record (which the config schema writes, so a new key is
/// covered by its declaration) without the file paths, which differ between machines, but with
/// the data a CSV input holds; and the program version (other samples, other numerics).
inline std::string ConfigFingerprint(const Config& c) {
  std::string s = std::string("tcpfinger ") + kVersion + ";" + ToToml(c, false);
  for (int a = 0; a < c.num_actuators(); ++a) {
    const Profile& p = a == 0 ? c.input.profile : c.more_actuators[a - 1].input.profile;
    if (p.kind == ProfileKind::kCsv)
      for (const auto& pt : p.points) s += FormatNumber(pt[0]) + ":" + FormatNumber(pt[1]) + ";";
  }
  return s;
}

/// Checks a parameter path against `base`; fails at `where` with the reason.
inline void CheckParameterPath(const TableReader& r, const toml::source_region& where,
                               const std::string& key, const std::string& path,
                               const Config& base) {
  try {
    (void)GetConfigValue(base, path);
  } catch (const InputError& e) {
    r.Fail(where, key, e.what());
  }
}

}  // namespace tcpfinger::analysis::detail
