// Run tables, their CSV and merge-shards (analysis/run_table.hpp).
#include "tcpfinger/analysis/run_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool ParseLong(const std::string& s, long& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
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

HotRuns FindHotRuns(const RunTable& table) {
  HotRuns h;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const RunOutcome& o = table.outcomes[r];
    if (o.max_temperature == o.max_temperature) ++h.runs;  // has a limit
    if (!o.over_temperature()) continue;
    if (h.count++ == 0 || o.peak_temperature > h.worst_temperature) {
      h.worst_row = r;
      h.worst_temperature = o.peak_temperature;
      h.limit = o.max_temperature;
    }
  }
  return h;
}

std::string HotRunsWarning(const RunTable& table, const std::string& label) {
  const HotRuns h = FindHotRuns(table);
  if (h.count == 0) return {};
  std::string assign;
  const auto& p = table.parameters[h.worst_row];
  for (std::size_t j = 0; j < table.parameter_names.size() && j < p.size(); ++j)
    assign += fmt::format("{}{} = {}", j ? ", " : "", table.parameter_names[j], FormatNumber(p[j]));
  return fmt::format(
      "{}: {} of {} run{} exceeded muscle.max_temperature; the hottest, run {} ({}), reached "
      "{:.2f} deg C (its limit {} deg C)",
      label, h.count, table.rows(), table.rows() == 1 ? "" : "s", table.run[h.worst_row], assign,
      h.worst_temperature, FormatNumber(h.limit));
}

std::string RunTableCsv(const RunTable& t) {
  std::string out = fmt::format("# tcpfinger {}: total_runs={} parameters={} outputs={}{}{}\n",
                                t.kind, t.total_runs, t.parameter_names.size(),
                                t.output_names.size(), t.metadata.empty() ? "" : " ", t.metadata);
  if (!t.shard.whole()) {
    const auto [first, last] = ShardRange(t.total_runs, t.shard);
    out += last > first ? fmt::format("# shard {}/{}: runs {} to {}\n", t.shard.k, t.shard.n, first,
                                      last - 1)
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

namespace {

// the metadata line of a run table or shard: the first '#' line before the header
Meta ReadMeta(const CsvTable& csv, const char* expected) {
  Meta meta;
  if (csv.comments().empty() || !ParseMeta(csv.comments().front(), meta))
    throw InputError(fmt::format("{}:1: {}", csv.source(), expected));
  return meta;
}

// a row as the run table writes it (numbers in shortest round-trip form, comma-separated)
std::string RowText(const std::vector<std::string>& fields) {
  std::string s;
  for (std::size_t i = 0; i < fields.size(); ++i) s += (i ? "," : "") + fields[i];
  return s;
}

}  // namespace

namespace {

// a run table or shard read from its CSV, every field checked; `expected` says what the first
// line should be
RunTable ParseRunTable(const CsvTable& csv, const char* expected) {
  const std::string& src = csv.source();
  const Meta meta = ReadMeta(csv, expected);
  RunTable t;
  t.kind = meta.kind;
  t.total_runs = meta.total;
  t.metadata = meta.rest;
  for (const std::string& c : csv.comments())
    if (c.rfind("# shard ", 0) == 0)
      t.shard = ParseShard(c.substr(8, c.find(':') - 8), src + ": shard line");
  const std::vector<std::string>& header = csv.header();
  const auto np = static_cast<std::size_t>(meta.parameters),
             no = static_cast<std::size_t>(meta.outputs);
  if (header.size() != np + no + 2 || header.front() != "run" || header.back() != "status")
    throw InputError(
        fmt::format("{}:{}: header: expected run, {} parameters, {} outputs and status", src,
                    csv.header_line(), np, no));
  // the writer joins the names with commas and does not quote: a quoted name holding one
  // (never written by tcpfinger) would come back as two columns
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i].find(',') != std::string::npos)
      throw InputError(fmt::format("{}:{}: header: column {} ({}): expected a name without a comma",
                                   src, csv.header_line(), i + 1, QuoteValue(header[i])));
  if (csv.delimiter() != ',')
    throw InputError(
        fmt::format("{}:{}: header: expected comma-separated columns, as tcpfinger "
                    "writes run tables",
                    src, csv.header_line()));
  t.parameter_names.assign(header.begin() + 1, header.begin() + 1 + static_cast<long>(np));
  t.output_names.assign(header.begin() + 1 + static_cast<long>(np), header.end() - 1);
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    const std::vector<std::string>& f = csv.Row(r);
    const int line = csv.LineOf(r);
    long run = 0;
    if (!ParseLong(f[0], run) || run < 0 || run >= t.total_runs)
      throw InputError(fmt::format("{}:{}: run: expected an index in [0, {}), got {}", src, line,
                                   t.total_runs, QuoteValue(f[0])));
    std::vector<double> p(np);
    RunOutcome o;
    o.values.resize(no);
    for (std::size_t j = 0; j < np + no; ++j) {
      const std::string& v = f[1 + j];
      double x = 0;
      if (v == "nan" || v == "-nan") {
        x = kNaN;
      } else {
        auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
        if (ec != std::errc() || ptr != v.data() + v.size())
          throw InputError(fmt::format("{}:{}: column '{}': expected a number, got {}", src, line,
                                       header[1 + j], QuoteValue(v)));
      }
      (j < np ? p[j] : o.values[j - np]) = x;
    }
    const std::string& st = f.back();
    o.status = st == "ok"        ? RunStatus::kOk
               : st == "stopped" ? RunStatus::kStopped
                                 : RunStatus::kFailed;
    if (st != "ok" && st != "stopped" && st != "failed")
      throw InputError(fmt::format("{}:{}: status: expected ok | stopped | failed, got {}", src,
                                   line, QuoteValue(st)));
    t.run.push_back(run);
    t.parameters.push_back(std::move(p));
    t.outcomes.push_back(std::move(o));
  }
  return t;
}

}  // namespace

RunTable ReadRunTable(const std::filesystem::path& path) {
  return ParseRunTable(CsvTable::Read(path),
                       "not a tcpfinger run table: expected a first line "
                       "'# tcpfinger <kind>: total_runs=... parameters=... outputs=...'");
}

std::string MergeShards(const std::vector<std::filesystem::path>& shards) {
  if (shards.empty()) throw InputError("merge-shards: expected at least one shard CSV");
  RunTable merged;
  std::string meta_line, first_src;
  std::map<long, std::string> where;  // run -> "file:line"
  for (const auto& path : shards) {
    const CsvTable csv = CsvTable::Read(path);
    const std::string src = path.string();
    // every field checked as ReadRunTable does: what is merged reads back and merges again
    RunTable shard = ParseRunTable(csv,
                                   "not a tcpfinger shard: expected a first line "
                                   "'# tcpfinger <kind>: total_runs=...' as sweep --shard writes");
    const std::string& line = csv.comments().front();
    if (meta_line.empty()) {
      meta_line = line;
      first_src = src;
      merged.kind = shard.kind;
      merged.metadata = shard.metadata;
      merged.total_runs = shard.total_runs;
      merged.parameter_names = shard.parameter_names;
      merged.output_names = shard.output_names;
    } else if (shard.kind != merged.kind || shard.metadata != merged.metadata ||
               shard.total_runs != merged.total_runs ||
               shard.parameter_names.size() != merged.parameter_names.size() ||
               shard.output_names.size() != merged.output_names.size()) {
      throw InputError(
          fmt::format("{}:1: this shard is from a different plan: '{}' but {} has '{}'", src, line,
                      first_src, meta_line));
    } else if (shard.parameter_names != merged.parameter_names ||
               shard.output_names != merged.output_names) {
      throw InputError(
          fmt::format("{}:{}: header differs from {}: '{}' vs '{}'", src, csv.header_line(),
                      first_src, RowText(csv.header()),
                      fmt::format("run,{},{},status", fmt::join(merged.parameter_names, ","),
                                  fmt::join(merged.output_names, ","))));
    }
    for (std::size_t r = 0; r < shard.rows(); ++r) {
      const std::string at = fmt::format("{}:{}", src, csv.LineOf(r));
      auto [it, fresh] = where.emplace(shard.run[r], at);
      if (!fresh)
        throw InputError(
            fmt::format("{}: run {} appears twice (also at {})", at, shard.run[r], it->second));
      merged.run.push_back(shard.run[r]);
      merged.parameters.push_back(std::move(shard.parameters[r]));
      merged.outcomes.push_back(std::move(shard.outcomes[r]));
    }
  }
  const long total = merged.total_runs;
  if (static_cast<long>(merged.rows()) != total) {
    std::vector<std::string> missing;
    long n_missing = 0;
    for (long r = 0; r < total; ++r)
      if (!where.count(r)) {
        if (missing.size() < 10) missing.push_back(std::to_string(r));
        ++n_missing;
      }
    throw InputError(fmt::format(
        "merge-shards: {} of {} runs missing (runs {}{}): is a shard missing or incomplete?",
        n_missing, total, fmt::join(missing, ", "), n_missing > 10 ? ", ..." : ""));
  }
  // every index 0 .. T-1 once: row k of the merge is run k
  std::vector<std::vector<double>> parameters(merged.rows());
  std::vector<RunOutcome> outcomes(merged.rows());
  for (std::size_t r = 0; r < merged.rows(); ++r) {
    const auto k = static_cast<std::size_t>(merged.run[r]);
    parameters[k] = std::move(merged.parameters[r]);
    outcomes[k] = std::move(merged.outcomes[r]);
  }
  merged.parameters = std::move(parameters);
  merged.outcomes = std::move(outcomes);
  std::iota(merged.run.begin(), merged.run.end(), 0L);
  return RunTableCsv(merged);
}

}  // namespace tcpfinger::analysis
