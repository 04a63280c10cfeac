#pragma once
// Internal: what the [sweep] and [sensitivity] plans share once the config schema has read and
// checked their tables (params/plan_table.hpp): the checks that need the model (parameter
// paths, outputs, the experiment's data), the plan's identity. Errors are InputError
// "file:line:col: key: what was expected", at the key the config's file gave (WhereGiven).

#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::analysis::detail {

/// InputError "<where the config gave key>: <key>: <what>".
[[noreturn]] inline void FailAt(const Config& c, const std::string& key, const std::string& what) {
  throw InputError(fmt::format("{}: {}: {}", WhereGiven(c, key), key, what));
}

/// InputError "<file>: missing [name] table: expected <expected> (docs/analysis.md)" unless the
/// config has the table.
inline void NeedTable(const Config& c, bool given, const std::string& name,
                      const std::string& expected) {
  if (!given)
    throw InputError(fmt::format("{}: missing [{}] table: expected {} (docs/analysis.md)",
                                 c.source.string(), name, expected));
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

/// The outputs of `table` (sweep or sensitivity), each checked against the columns of a run of
/// `base` and the experiment.
inline void CheckOutputs(const Config& base, const std::string& table,
                         const std::vector<std::string>& names,
                         const std::shared_ptr<const Experiment>& experiment) {
  std::vector<OutputSpec> all;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string key = fmt::format("{}.outputs[{}]", table, i);
    try {
      all.push_back(ParseOutput(names[i]));
      const OutputEvaluator check(base, {all.back()}, experiment);
      for (std::size_t j = 0; j < i; ++j)
        if (names[j] == names[i])
          throw InputError(fmt::format("output '{}' is listed twice", names[i]));
    } catch (const InputError& e) {
      FailAt(base, key, e.what());
    }
  }
}

/// The keys experiment, experiment_time_column, experiment_angle_unit, outputs and step_budget of
/// a [sweep] or [sensitivity] table into `spec`. The experiment is loaded here so that a bad
/// file is reported now.
template <class Spec>
void ExperimentAndOutputs(const Config& base, const std::string& table, const PlanOutputs& t,
                          Spec& spec) {
  std::shared_ptr<const Experiment> experiment;
  spec.experiment_time_column = t.experiment_time_column;
  if (!t.experiment.empty()) {
    // none: as the header says, else rad (with a warning for degrees)
    std::optional<AngleUnit> unit;
    if (!t.experiment_angle_unit.empty())
      unit = t.experiment_angle_unit == "deg" ? AngleUnit::kDeg : AngleUnit::kRad;
    spec.experiment = std::filesystem::path(t.experiment_resolved);
    try {
      Experiment e = LoadExperiment(spec.experiment, spec.experiment_time_column, unit,
                                    fmt::format("{}.experiment_angle_unit = \"deg\"", table));
      spec.experiment_angle_unit = e.angle_unit;
      spec.warnings.insert(spec.warnings.end(), e.warnings.begin(), e.warnings.end());
      experiment = std::make_shared<const Experiment>(std::move(e));
      spec.experiment_data = experiment;
    } catch (const InputError& e) {
      FailAt(base, table + ".experiment", e.what());
    }
  }
  CheckOutputs(base, table, t.outputs, experiment);
  spec.outputs = t.outputs;
  spec.step_budget = t.step_budget;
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
  for (const ActuatorParams& a : c.actuators) {
    const Profile& p = a.input.profile;
    if (p.kind == ProfileKind::kCsv)
      for (const auto& pt : p.points) s += FormatNumber(pt[0]) + ":" + FormatNumber(pt[1]) + ";";
  }
  return s;
}

/// Checks that the parameter path `path`, given at `key`, names a value of the model of `base`.
inline void CheckParameterPath(const Config& base, const std::string& key,
                               const std::string& path) {
  if (IsAnalysisPath(path))
    FailAt(base, key,
           fmt::format("parameter '{}': a value of the [{}] table, not of the model (parameter "
                       "paths name the model's values: finger.stiffness[0], muscle.heat_loss, "
                       "...)",
                       path, path.substr(0, path.find_first_of(".["))));
  try {
    (void)GetConfigValue(base, path);
  } catch (const InputError& e) {
    FailAt(base, key, e.what());
  }
}

}  // namespace tcpfinger::analysis::detail
