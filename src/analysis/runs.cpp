#include "tcpfinger/analysis/runs.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <climits>
#include <cmath>
#include <exception>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>

#include "tcpfinger/analysis/stats.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// q1..q3 -> state index 0..2, dq1..dq3 -> 3..5, else -1
int StateIndex(const std::string& column) {
  if (column.size() == 2 && column[0] == 'q' && column[1] >= '1' && column[1] <= '3') return column[1] - '1';
  if (column.size() == 3 && column[0] == 'd' && column[1] == 'q' && column[2] >= '1' && column[2] <= '3')
    return 3 + (column[2] - '1');
  return -1;
}

bool ParseLong(const std::string& s, long& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

std::string Join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> out;
  std::string f;
  for (char c : line) {
    if (c == ',') {
      out.push_back(f);
      f.clear();
    } else {
      f += c;
    }
  }
  out.push_back(f);
  return out;
}

std::string StripCr(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  return s;
}

std::vector<std::string> ReadLines(const std::filesystem::path& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open {}", path.string(), what));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(StripCr(line));
  return lines;
}

// "# tcpfinger <kind>: total_runs=T parameters=P outputs=O ..." -> fields; false if not one
struct Meta {
  std::string kind;
  long total = -1, parameters = -1, outputs = -1;
  std::string rest;
};
bool ParseMeta(const std::string& line, Meta& m) {
  const std::string prefix = "# tcpfinger ";
  if (line.rfind(prefix, 0) != 0) return false;
  const auto colon = line.find(':', prefix.size());
  if (colon == std::string::npos) return false;
  m.kind = line.substr(prefix.size(), colon - prefix.size());
  std::istringstream words(line.substr(colon + 1));
  std::string w;
  while (words >> w) {
    const auto eq = w.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = w.substr(0, eq), v = w.substr(eq + 1);
    long n = 0;
    if (k == "total_runs" && ParseLong(v, n)) {
      m.total = n;
    } else if (k == "parameters" && ParseLong(v, n)) {
      m.parameters = n;
    } else if (k == "outputs" && ParseLong(v, n)) {
      m.outputs = n;
    } else {  // the plan's own words (RunTable::metadata), in order
      m.rest += (m.rest.empty() ? "" : " ") + w;
    }
  }
  return m.total >= 0 && m.parameters >= 0 && m.outputs >= 0;
}

}  // namespace

AngleUnit ParseAngleUnit(const std::string& text, const std::string& what) {
  if (text == "rad") return AngleUnit::kRad;
  if (text == "deg") return AngleUnit::kDeg;
  throw InputError(fmt::format("{}: expected \"rad\" | \"deg\", got \"{}\"", what, text));
}

bool IsAngleColumn(const std::string& column) { return StateIndex(column) >= 0; }

Experiment LoadExperiment(const std::filesystem::path& path, const std::string& time_column,
                          AngleUnit unit) {
  const CsvTable csv = CsvTable::Read(path);
  Experiment e;
  e.source = path.string();
  if (!csv.Has(time_column))
    throw InputError(fmt::format("{}: no time column '{}' (columns: {})", e.source, time_column, Join(csv.columns())));
  if (csv.rows() < 2)
    throw InputError(fmt::format("{}: expected at least 2 data rows, got {}", e.source, csv.rows()));
  e.t = csv.Times(time_column);
  for (const auto& c : csv.columns()) {
    if (c == time_column) continue;
    std::vector<double> v = csv.Numbers(c);
    if (unit == AngleUnit::kDeg && IsAngleColumn(c))
      for (double& x : v) x *= kPi / 180.0;
    e.columns.emplace(c, std::move(v));
  }
  return e;
}

OutputSpec ParseOutput(const std::string& name) {
  static const std::pair<const char*, OutputKind> kinds[] = {
      {"peak", OutputKind::kPeak}, {"tpeak", OutputKind::kTimeToPeak}, {"t90", OutputKind::kT90},
      {"final", OutputKind::kFinal}, {"max", OutputKind::kMax}, {"min", OutputKind::kMin}, {"rmse", OutputKind::kRmse}, {"nrmse", OutputKind::kNrmse},
      {"r2", OutputKind::kR2}};
  const auto us = name.find('_');
  if (us != std::string::npos && us + 1 < name.size()) {
    const std::string metric = name.substr(0, us);
    for (const auto& [k, kind] : kinds)
      if (metric == k) return {name, kind, name.substr(us + 1)};
  }
  throw InputError(fmt::format(
      "output '{}': expected <metric>_<column> with metric peak | tpeak | t90 | final | max | min | "
      "rmse | nrmse | r2 and an output column, e.g. peak_q1, t90_q2, rmse_q3",
      name));
}

bool NeedsExperiment(const OutputSpec& s) {
  return s.kind == OutputKind::kRmse || s.kind == OutputKind::kNrmse || s.kind == OutputKind::kR2;
}

const char* RunStatusName(RunStatus s) {
  switch (s) {
    case RunStatus::kOk: return "ok";
    case RunStatus::kStopped: return "stopped";
    case RunStatus::kFailed: return "failed";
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
    if (!seen.insert(o.name).second) throw InputError(fmt::format("output '{}' is listed twice", o.name));
    if (std::find(names.begin(), names.end(), o.column) == names.end())
      throw InputError(fmt::format("output '{}': no column '{}' in this run's output (columns: {})",
                                   o.name, o.column, Join(names)));
    if (StateIndex(o.column) < 0) needs_table_ = true;
    if (NeedsExperiment(o)) {
      if (!experiment_)
        throw InputError(fmt::format("output '{}': needs an experiment CSV (key experiment)", o.name));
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
  SimulationResult r;
  try {
    r = Simulate(sys, config);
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
  Table table;
  if (needs_table_) table = MakeTable(sys, r);
  const std::size_t n = r.t.size();
  std::vector<std::pair<std::string, std::vector<double>>> cache;
  auto column = [&](const std::string& name) -> const std::vector<double>& {
    for (const auto& [k, v] : cache)
      if (k == name) return v;
    std::vector<double> y;
    const int si = StateIndex(name);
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
      case OutputKind::kPeak: v = stats::FindPeak(r.t, y).value; break;
      case OutputKind::kTimeToPeak: v = stats::FindPeak(r.t, y).time; break;
      case OutputKind::kT90: v = stats::TimeToFraction(r.t, y, 0.9); break;
      case OutputKind::kFinal: v = y.back(); break;
      case OutputKind::kMax: v = *std::max_element(y.begin(), y.end()); break;
      case OutputKind::kMin: v = *std::min_element(y.begin(), y.end()); break;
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

Shard ParseShard(const std::string& text, const std::string& what) {
  const auto slash = text.find('/');
  long k = 0, n = 0;
  if (slash == std::string::npos || !ParseLong(text.substr(0, slash), k) ||
      !ParseLong(text.substr(slash + 1), n) || n < 1 || k < 1 || k > n)
    throw InputError(fmt::format("{} {}: expected K/N with 1 <= K <= N, e.g. 2/8", what, text));
  return {k, n};
}

std::pair<long, long> ShardRange(long total, Shard s) {
  // floor(total * j / n) without overflow: total = q n + r, so it is q j + floor(r j / n)
  const long q = total / s.n, r = total % s.n;
  auto at = [&](long j) { return q * j + r * j / s.n; };
  return {at(s.k - 1), at(s.k)};
}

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
    throw SimulationError(fmt::format("{}: the nominal run (the config as given) failed, so no perturbed run is "
                                      "tried: {}",
                                      context, e.what()),
                          e.reason());
  }
}

// at most 4096 threads, whatever OMP_NUM_THREADS says (100000 crashed the OpenMP runtime)
int ResolveThreads(int threads) { return std::clamp(threads > 0 ? threads : omp_get_max_threads(), 1, 4096); }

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
      throw InputError(fmt::format("{} run {} ({}): {}: {}", context, i, assign, v->key, v->message));
  }

  // 2. the runs, stored by index
  table.run.resize(static_cast<std::size_t>(count));
  table.parameters.resize(static_cast<std::size_t>(count));
  table.outcomes.resize(static_cast<std::size_t>(count));
  std::mutex mu;
  std::exception_ptr error;
  long error_run = LONG_MAX;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (long i = first; i < last; ++i) {
    const auto slot = static_cast<std::size_t>(i - first);
    try {
      table.run[slot] = i;
      table.parameters[slot] = params(i);
      Config c = make_config(i);
      double budget = 0.0;
      if (steps_per_second > 0) {
        budget = std::max(1e5, steps_per_second * c.simulation.duration);
        if (budget < c.simulation.max_steps) c.simulation.max_steps = budget;
        else budget = 0.0;  // the config's own limit is the lower one
      }
      RunOutcome outcome = evaluator.Run(c);
      if (budget > 0 && outcome.status == RunStatus::kFailed &&
          outcome.failure == SimulationError::Reason::kStepBudget)
        outcome.message += fmt::format(" [the plan's step budget: step_budget x the nominal run's steps per "
                                       "simulated second = {:.3g} steps for this run; raise step_budget or set it to 0]",
                                       budget);
      table.outcomes[slot] = std::move(outcome);
      if (options.on_run) options.on_run();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (i < error_run) {
        error_run = i;
        error = std::current_exception();
      }
    }
  }
  if (error) std::rethrow_exception(error);
  return table;
}

std::string RunTableCsv(const RunTable& t) {
  std::string out = fmt::format("# tcpfinger {}: total_runs={} parameters={} outputs={}{}{}\n", t.kind,
                                t.total_runs, t.parameter_names.size(), t.output_names.size(),
                                t.metadata.empty() ? "" : " ", t.metadata);
  if (!t.shard.whole()) {
    const auto [first, last] = ShardRange(t.total_runs, t.shard);
    out += last > first ? fmt::format("# shard {}/{}: runs {} to {}\n", t.shard.k, t.shard.n, first, last - 1)
                        : fmt::format("# shard {}/{}: no runs\n", t.shard.k, t.shard.n);
  }
  out += "run";
  for (const auto& p : t.parameter_names) {
    out += ',';
    out += p;
  }
  for (const auto& o : t.output_names) {
    out += ',';
    out += o;
  }
  out += ",status\n";
  fmt::memory_buffer buf;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    buf.clear();
    fmt::format_to(std::back_inserter(buf), "{}", t.run[r]);
    for (double v : t.parameters[r]) fmt::format_to(std::back_inserter(buf), ",{}", v);
    for (double v : t.outcomes[r].values) fmt::format_to(std::back_inserter(buf), ",{}", v);
    fmt::format_to(std::back_inserter(buf), ",{}\n", RunStatusName(t.outcomes[r].status));
    out.append(buf.data(), buf.size());
  }
  return out;
}

RunTable ReadRunTable(const std::filesystem::path& path) {
  const std::string src = path.string();
  const std::vector<std::string> lines = ReadLines(path, "run table");
  RunTable t;
  Meta meta;
  std::size_t i = 0;
  while (i < lines.size() && lines[i].empty()) ++i;
  if (i >= lines.size() || !ParseMeta(lines[i], meta))
    throw InputError(fmt::format("{}:{}: not a tcpfinger run table: expected a first line "
                                 "'# tcpfinger <kind>: total_runs=... parameters=... outputs=...'",
                                 src, i + 1));
  t.kind = meta.kind;
  t.total_runs = meta.total;
  t.metadata = meta.rest;
  ++i;
  for (; i < lines.size() && (lines[i].empty() || lines[i][0] == '#'); ++i) {
    if (lines[i].rfind("# shard ", 0) == 0) {
      const std::string s = lines[i].substr(8, lines[i].find(':') - 8);
      t.shard = ParseShard(s, src + ": shard line");
    }
  }
  if (i >= lines.size()) throw InputError(fmt::format("{}: no header line", src));
  const std::vector<std::string> header = SplitComma(lines[i]);
  const auto np = static_cast<std::size_t>(meta.parameters), no = static_cast<std::size_t>(meta.outputs);
  if (header.size() != np + no + 2 || header.front() != "run" || header.back() != "status")
    throw InputError(fmt::format("{}:{}: header: expected run, {} parameters, {} outputs and status", src, i + 1, np, no));
  t.parameter_names.assign(header.begin() + 1, header.begin() + 1 + static_cast<long>(np));
  t.output_names.assign(header.begin() + 1 + static_cast<long>(np), header.end() - 1);
  for (++i; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = SplitComma(lines[i]);
    if (f.size() != header.size())
      throw InputError(fmt::format("{}:{}: expected {} fields as in the header, got {}", src, i + 1, header.size(), f.size()));
    long run = 0;
    if (!ParseLong(f[0], run) || run < 0 || run >= t.total_runs)
      throw InputError(fmt::format("{}:{}: run: expected an index in [0, {}), got '{}'", src, i + 1, t.total_runs, f[0]));
    std::vector<double> p(np);
    RunOutcome o;
    o.values.resize(no);
    for (std::size_t j = 0; j < np + no; ++j) {
      const std::string& s = f[1 + j];
      double v = 0;
      if (s == "nan" || s == "-nan") {
        v = kNaN;
      } else {
        auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec != std::errc() || ptr != s.data() + s.size())
          throw InputError(fmt::format("{}:{}: column '{}': expected a number, got '{}'", src, i + 1, header[1 + j], s));
      }
      (j < np ? p[j] : o.values[j - np]) = v;
    }
    const std::string& st = f.back();
    o.status = st == "ok" ? RunStatus::kOk : st == "stopped" ? RunStatus::kStopped : RunStatus::kFailed;
    if (st != "ok" && st != "stopped" && st != "failed")
      throw InputError(fmt::format("{}:{}: status: expected ok | stopped | failed, got '{}'", src, i + 1, st));
    t.run.push_back(run);
    t.parameters.push_back(std::move(p));
    t.outcomes.push_back(std::move(o));
  }
  return t;
}

std::string MergeShards(const std::vector<std::filesystem::path>& shards) {
  if (shards.empty()) throw InputError("merge-shards: expected at least one shard CSV");
  std::string meta_line, header_line, first_src;
  long total = -1;
  std::size_t fields = 0;
  struct Row {
    long run;
    std::string text;
  };
  std::vector<Row> rows;
  std::map<long, std::string> where;  // run -> "file:line"
  for (const auto& path : shards) {
    const std::string src = path.string();
    const std::vector<std::string> lines = ReadLines(path, "shard CSV");
    std::size_t i = 0;
    while (i < lines.size() && lines[i].empty()) ++i;
    Meta meta;
    if (i >= lines.size() || !ParseMeta(lines[i], meta))
      throw InputError(fmt::format("{}:{}: not a tcpfinger shard: expected a first line "
                                   "'# tcpfinger <kind>: total_runs=...' as sweep --shard writes",
                                   src, i + 1));
    if (meta_line.empty()) {
      meta_line = lines[i];
      first_src = src;
      total = meta.total;
    } else if (lines[i] != meta_line) {
      throw InputError(fmt::format("{}:{}: this shard is from a different plan: '{}' but {} has '{}'",
                                   src, i + 1, lines[i], first_src, meta_line));
    }
    for (++i; i < lines.size() && (lines[i].empty() || lines[i][0] == '#'); ++i) {
    }
    if (i >= lines.size()) throw InputError(fmt::format("{}: no header line", src));
    if (header_line.empty()) {
      header_line = lines[i];
      fields = SplitComma(header_line).size();
    } else if (lines[i] != header_line) {
      throw InputError(fmt::format("{}:{}: header differs from {}: '{}' vs '{}'", src, i + 1,
                                   first_src, lines[i], header_line));
    }
    for (++i; i < lines.size(); ++i) {
      if (lines[i].empty()) continue;
      const std::string at = fmt::format("{}:{}", src, i + 1);
      const std::vector<std::string> f = SplitComma(lines[i]);
      if (f.size() != fields)
        throw InputError(fmt::format("{}: expected {} fields as in the header, got {}", at, fields, f.size()));
      long run = 0;
      if (!ParseLong(f[0], run) || run < 0 || run >= total)
        throw InputError(fmt::format("{}: run: expected an index in [0, {}), got '{}'", at, total, f[0]));
      auto [it, fresh] = where.emplace(run, at);
      if (!fresh) throw InputError(fmt::format("{}: run {} appears twice (also at {})", at, run, it->second));
      rows.push_back({run, lines[i]});
    }
  }
  if (static_cast<long>(rows.size()) != total) {
    std::vector<std::string> missing;
    long n_missing = 0;
    for (long r = 0; r < total; ++r)
      if (!where.count(r)) {
        if (missing.size() < 10) missing.push_back(std::to_string(r));
        ++n_missing;
      }
    throw InputError(fmt::format("merge-shards: {} of {} runs missing (runs {}{}): is a shard missing or incomplete?",
                                 n_missing, total, Join(missing), n_missing > 10 ? ", ..." : ""));
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.run < b.run; });
  std::string out = meta_line + "\n" + header_line + "\n";
  for (const auto& r : rows) out += r.text + "\n";
  return out;
}

}  // namespace tcpfinger::analysis
