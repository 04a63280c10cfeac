// The parallel run plan (analysis/plan.hpp).
#include "tcpfinger/analysis/plan.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <exception>
#include <mutex>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/interrupt.hpp"

namespace tcpfinger::analysis {

namespace {
double StepRate(const Config& base, double factor) {
  const SimulationResult r = Simulate(FingerSystem(base), base);
  const double seconds = r.t.empty() ? base.simulation.duration : std::max(r.t.back(), 1e-300);
  return factor * static_cast<double>(r.stats.steps) / seconds;
}
}  // namespace

double PlanStepBudget(const Config& base, double factor) {
  if (!(factor > 0)) return 0.0;
  try {
    return StepRate(base, factor);
  } catch (const SimulationError&) {
    return 0.0;
  }
}

double NominalStepBudget(const Config& base, double factor, const std::string& context) {
  try {
    const double rate = StepRate(base, factor);
    return factor > 0 ? rate : 0.0;
  } catch (const SimulationError& e) {
    throw SimulationError(
        fmt::format("{}: the nominal run (the config as given) failed, so no perturbed run is "
                    "tried: {}",
                    context, e.what()),
        e.reason());
  }
}

// at most kMaxThreads, whatever OMP_NUM_THREADS says (100000 crashed the OpenMP runtime)
int ResolveThreads(int threads) {
  return std::clamp(threads > 0 ? threads : omp_get_max_threads(), 1, kMaxThreads);
}

RunTable RunPlan(const std::string& kind, const std::string& metadata, long total_runs,
                 const std::vector<std::string>& parameter_names,
                 const std::function<Config(long)>& make_config,
                 const std::function<std::vector<double>(long)>& params,
                 const OutputEvaluator& evaluator, const std::string& context,
                 const ParallelOptions& options, double steps_per_second) {
  RunTable table;
  table.kind = kind;
  table.metadata = metadata;
  table.total_runs = total_runs;
  table.shard = options.shard;
  table.parameter_names = parameter_names;
  table.output_names = evaluator.names();
  // not a structured binding: OpenMP loops below use them (clang 14 cannot capture bindings)
  const std::pair<long, long> range = ShardRange(total_runs, options.shard);
  const long first = range.first, last = range.second;
  const long count = last - first;
  const int threads = ResolveThreads(options.threads);

  // 1. every config of the shard is valid (the lowest bad run is reported)
  std::atomic<long> bad{LONG_MAX};
#pragma omp parallel for num_threads(threads) schedule(dynamic, 64)
  for (long i = first; i < last; ++i) {
    if (i > bad.load(std::memory_order_relaxed)) continue;
    bool ok = false;
    try {
      ok = !FindViolation(make_config(i)).has_value();
    } catch (...) {
      ok = false;
    }
    if (!ok) {
      long cur = bad.load();
      while (i < cur && !bad.compare_exchange_weak(cur, i)) {
      }
    }
  }
  if (bad.load() != LONG_MAX) {
    const long i = bad.load();
    const Config c = make_config(i);  // rethrows what make_config threw
    const std::vector<double> p = params(i);
    std::string assign;
    for (std::size_t j = 0; j < parameter_names.size() && j < p.size(); ++j)
      assign += fmt::format("{}{} = {}", j ? ", " : "", parameter_names[j], FormatNumber(p[j]));
    if (auto v = FindViolation(c))
      throw InputError(
          fmt::format("{} run {} ({}): {}: {}", context, i, assign, v->key, v->message));
  }

  // 2. the runs, stored by index
  table.run.resize(static_cast<std::size_t>(count));
  table.parameters.resize(static_cast<std::size_t>(count));
  table.outcomes.resize(static_cast<std::size_t>(count));
  std::mutex mu;
  std::exception_ptr error;
  long error_run = LONG_MAX;
  std::atomic<bool> interrupted{false};  // io/interrupt.hpp: the other runs are skipped
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (long i = first; i < last; ++i) {
    const auto slot = static_cast<std::size_t>(i - first);
    if (interrupted.load(std::memory_order_relaxed)) continue;
    try {
      PollInterrupt();
      table.run[slot] = i;
      table.parameters[slot] = params(i);
      Config c = make_config(i);
      double budget = 0.0;
      if (steps_per_second > 0) {
        budget = std::max(1e5, steps_per_second * c.simulation.duration);
        if (budget < c.simulation.max_steps)
          c.simulation.max_steps = budget;
        else
          budget = 0.0;  // the config's own limit is the lower one
      }
      RunOutcome outcome = evaluator.Run(c);
      if (budget > 0 && outcome.status == RunStatus::kFailed &&
          outcome.failure == SimulationError::Reason::kStepBudget)
        outcome.message += fmt::format(
            " [the plan's step budget: step_budget x the nominal run's steps per "
            "simulated second = {:.3g} steps for this run; raise step_budget or set it to 0]",
            budget);
      table.outcomes[slot] = std::move(outcome);
      if (options.on_run) options.on_run();
    } catch (const Interrupted&) {
      interrupted = true;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (i < error_run) {
        error_run = i;
        error = std::current_exception();
      }
    }
  }
  if (interrupted) throw Interrupted();
  if (error) std::rethrow_exception(error);
  return table;
}

}  // namespace tcpfinger::analysis
