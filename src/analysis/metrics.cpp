// Scalar outputs of a run (analysis/metrics.hpp).
#include "tcpfinger/analysis/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "tcpfinger/analysis/stats.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

OutputSpec ParseOutput(const std::string& name) {
  static const std::pair<const char*, OutputKind> kinds[] = {
      {"peak", OutputKind::kPeak},   {"tpeak", OutputKind::kTimeToPeak}, {"t90", OutputKind::kT90},
      {"final", OutputKind::kFinal}, {"max", OutputKind::kMax},          {"min", OutputKind::kMin},
      {"rmse", OutputKind::kRmse},   {"nrmse", OutputKind::kNrmse},      {"r2", OutputKind::kR2}};
  const auto us = name.find('_');
  if (us != std::string::npos && us + 1 < name.size()) {
    const std::string metric = name.substr(0, us);
    for (const auto& [k, kind] : kinds)
      if (metric == k) return {name, kind, name.substr(us + 1)};
  }
  throw InputError(
      fmt::format("output '{}': expected <metric>_<column> with metric peak | tpeak | t90 | final "
                  "| max | min | "
                  "rmse | nrmse | r2 and an output column, e.g. peak_q1, t90_q2, rmse_q3",
                  name));
}

bool NeedsExperiment(const OutputSpec& s) {
  return s.kind == OutputKind::kRmse || s.kind == OutputKind::kNrmse || s.kind == OutputKind::kR2;
}

const char* RunStatusName(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kStopped:
      return "stopped";
    case RunStatus::kFailed:
      return "failed";
  }
  return "?";
}

OutputEvaluator::OutputEvaluator(const Config& base, std::vector<OutputSpec> outputs,
                                 std::shared_ptr<const Experiment> experiment)
    : outputs_(std::move(outputs)), experiment_(std::move(experiment)) {
  if (outputs_.empty()) throw InputError("expected at least one output");
  // the columns a run of this config has
  std::vector<std::string> names;
  for (const auto& c : OutputColumns(FingerSystem(base)))
    if (c.name != "t") names.push_back(c.name);
  std::set<std::string> seen;
  for (const auto& o : outputs_) {
    if (!seen.insert(o.name).second)
      throw InputError(fmt::format("output '{}' is listed twice", o.name));
    if (std::find(names.begin(), names.end(), o.column) == names.end())
      throw InputError(fmt::format("output '{}': no column '{}' in this run's output (columns: {})",
                                   o.name, o.column, fmt::join(names, ", ")));
    if (AngleColumnIndex(o.column) < 0) needs_table_ = true;
    if (NeedsExperiment(o)) {
      if (!experiment_)
        throw InputError(
            fmt::format("output '{}': needs an experiment CSV (key experiment)", o.name));
      if (!experiment_->columns.count(o.column))
        throw InputError(fmt::format("output '{}': the experiment {} has no column '{}'", o.name,
                                     experiment_->source, o.column));
    }
  }
  if (experiment_) {
    const std::vector<double> t = OutputTimes(base.simulation.duration, base.simulation.output_dt);
    try {
      (void)stats::CommonGrid(t, experiment_->t);
    } catch (const InputError& e) {
      throw InputError(fmt::format("experiment {}: {}", experiment_->source, e.what()));
    }
  }
}

std::vector<std::string> OutputEvaluator::names() const {
  std::vector<std::string> n;
  for (const auto& o : outputs_) n.push_back(o.name);
  return n;
}

RunOutcome OutputEvaluator::Run(const Config& config) const {
  RunOutcome out;
  const FingerSystem sys(config);
  // one result buffer per thread, reused run after run (its samples are about 200 KB: allocated
  // and freed per run, glibc returned them to the kernel each time)
  thread_local SimulationResult r;
  try {
    SimulateInto(sys, config, r);
  } catch (const SimulationError& e) {
    out.status = RunStatus::kFailed;
    out.failure = e.reason();
    out.message = e.what();
    out.values.assign(outputs_.size(), kNaN);
    return out;
  }
  if (r.stopped_early) {
    out.status = RunStatus::kStopped;
    out.message = r.stop_reason;
  }
  // checked on the samples, as Simulate does; with several muscles, the one that comes closest
  // to (or furthest past) its own limit
  double worst_margin = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < sys.num_actuators(); ++a) {
    const auto limit = sys.actuator(a).muscle->temperature_limit();
    if (!limit || r.t.empty()) continue;
    double peak = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < r.t.size(); ++i)
      peak = std::max(peak, sys.Temperature(r.t[i], r.x[i], a));
    if (peak - limit->max > worst_margin) {
      worst_margin = peak - limit->max;
      out.max_temperature = limit->max;
      out.peak_temperature = peak;
    }
  }
  Table table;
  if (needs_table_) table = MakeTable(sys, r);
  const std::size_t n = r.t.size();
  std::vector<std::pair<std::string, std::vector<double>>> cache;
  auto column = [&](const std::string& name) -> const std::vector<double>& {
    for (const auto& [k, v] : cache)
      if (k == name) return v;
    std::vector<double> y;
    const int si = AngleColumnIndex(name);
    if (si >= 0) {
      y.resize(n);
      for (std::size_t i = 0; i < n; ++i) y[i] = r.x[i][si];
    } else {
      y = table.Find(name)->values;
    }
    cache.emplace_back(name, std::move(y));
    return cache.back().second;
  };
  out.values.reserve(outputs_.size());
  for (const auto& o : outputs_) {
    const std::vector<double>& y = column(o.column);
    double v = kNaN;
    switch (o.kind) {
      case OutputKind::kPeak:
        v = stats::FindPeak(r.t, y).value;
        break;
      case OutputKind::kTimeToPeak:
        v = stats::FindPeak(r.t, y).time;
        break;
      case OutputKind::kT90:
        v = stats::TimeToFraction(r.t, y, 0.9);
        break;
      case OutputKind::kFinal:
        v = y.back();
        break;
      case OutputKind::kMax:
        v = *std::max_element(y.begin(), y.end());
        break;
      case OutputKind::kMin:
        v = *std::min_element(y.begin(), y.end());
        break;
      case OutputKind::kRmse:
      case OutputKind::kNrmse:
      case OutputKind::kR2: {
        const std::vector<double>& ym = experiment_->columns.at(o.column);
        try {
          const std::vector<double> grid = stats::CommonGrid(r.t, experiment_->t);
          const std::vector<double> a = stats::Interpolate(r.t, y, grid);
          const std::vector<double> b = stats::Interpolate(experiment_->t, ym, grid);
          v = o.kind == OutputKind::kRmse    ? stats::Rmse(a, b)
              : o.kind == OutputKind::kNrmse ? stats::Nrmse(a, b)
                                             : stats::RSquared(a, b);
        } catch (const InputError&) {
          v = kNaN;  // a run stopped too early to overlap the experiment
        }
        break;
      }
    }
    out.values.push_back(v);
  }
  return out;
}

}  // namespace tcpfinger::analysis
