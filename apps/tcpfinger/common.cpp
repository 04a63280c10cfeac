#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <limits>
#include <mutex>

#include "cli.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/results/columns.hpp"

namespace tcpfinger::cli {

namespace {
std::string g_command_line;
}

void SetCommandLine(int argc, char** argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) g_command_line += (i ? " " : "") + std::string(argv[i]);
}
std::string CommandLine() { return g_command_line; }

void ConfigArgs::Add(CLI::App* cmd) {
  cmd->add_option("config", path, "Config file (TOML; docs/config.md)")->required();
  cmd->add_option(
      "--set", sets,
      "Override a config value: a number (--set finger.stiffness[0]=0.02), a choice "
      "(--set simulation.solver=bdf), true/false or a name (repeatable; docs/config.md)");
  cmd->add_flag("--strict", strict,
                "Refuse implausible values (likely unit mistakes: mm for m, g for kg, deg for rad) "
                "instead of "
                "warning (exit code 2)");
}

void WarnImplausible(const std::string& file, const Config& config, bool strict) {
  for (const std::string& w : PlausibilityWarnings(config)) {
    if (strict) throw InputError(fmt::format("{}: {} (--strict)", file, w));
    std::fprintf(stderr, "warning: %s: %s\n", EscapeControl(file).c_str(), w.c_str());
  }
}

void WarnMeasured(const std::vector<std::string>& warnings, bool strict) {
  for (const std::string& w : warnings) {
    if (strict) throw InputError(fmt::format("{} (--strict)", w));
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
}

void ConfigArgs::CheckPlausible(const Config& config) const {
  WarnImplausible(path, config, strict);
}

std::vector<std::pair<std::string, std::string>> ConfigArgs::Overrides() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    double v = 0;
    if (eq == std::string::npos || eq == 0)
      throw InputError(fmt::format(
          "--set {}: expected key=value, e.g. finger.damping[0]=1e-4 or simulation.solver=bdf",
          QuoteValue(s)));
    const std::string key = s.substr(0, eq), text = s.substr(eq + 1);
    if (IsNumericConfigPath(key) && !ParseDouble(text, v))
      throw InputError(fmt::format("--set {}: {}", ShortenValue(key), NumberProblem(text)));
    out.emplace_back(key, text);
  }
  return out;
}

Config ConfigArgs::Load() const {
  CheckInputFile(path, "config file");  // a device or FIFO would be read forever
  Config c = LoadConfig(path);
  for (const auto& [key, text] : Overrides()) {
    SetConfigText(c, key, text);
    c.keys_given.insert(ConfigKeyOf(key));
  }
  if (!sets.empty()) ValidateConfig(c, path + " (after --set)");
  CheckPlausible(c);
  return c;
}

void ConfigArgs::WarnUnused(const Config& final_config) const {
  WarnUnused([&](const std::string& key, double) -> std::optional<std::string> {
    if (IsAnalysisPath(key)) {
      const std::string table = key.substr(0, key.find_first_of(".["));
      if (table != reads_table)
        return fmt::format("this command does not read the [{}] table", table);
    }
    return UnusedConfigValue(final_config, key);
  });
}

void ConfigArgs::WarnUnused(
    const std::function<std::optional<std::string>(const std::string&, double)>& why) const {
  const auto overrides = Overrides();
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const auto& [key, text] = overrides[i];
    double value = std::numeric_limits<double>::quiet_NaN();
    if (IsNumericConfigPath(key)) ParseDouble(text, value);
    if (const auto reason = why(key, value))
      std::fprintf(stderr, "warning: --set %s has no effect: %s\n", EscapeControl(sets[i]).c_str(),
                   reason->c_str());
  }
}

CLI::Validator IntegerIn(long long min, unsigned long long max, const std::string& meaning) {
  const std::string expected =
      fmt::format("expected an integer from {} to {}{}", min, max, meaning);
  return CLI::Validator(
      [min, max, expected](std::string& value) -> std::string {
        const char* b = value.data();
        const char* e = b + value.size();
        bool ok = false;
        if (!value.empty() && value[0] == '-') {
          long long v = 0;
          const auto [p, ec] = std::from_chars(b, e, v);
          ok = ec == std::errc() && p == e && v >= min;
        } else {
          unsigned long long v = 0;
          const auto [p, ec] = std::from_chars(b + (value.rfind('+', 0) == 0 ? 1 : 0), e, v);
          ok = ec == std::errc() && p == e && v <= max &&
               (min <= 0 || v >= static_cast<unsigned long long>(min));
        }
        return ok ? std::string() : expected + ", got " + QuoteValue(value);
      },
      fmt::format("INT in [{}, {}]", min, max));
}

CLI::Option* AddThreadsOption(CLI::App* cmd, int& threads, const std::string& key) {
  return cmd
      ->add_option("--threads", threads,
                   key.empty() ? fmt::format("Worker threads, 1 to {}; 0 (the default): every "
                                             "core, or OMP_NUM_THREADS",
                                             analysis::kMaxThreads)
                               : fmt::format("Worker threads, 1 to {}; 0: every core, or "
                                             "OMP_NUM_THREADS (overrides {})",
                                             analysis::kMaxThreads, key))
      ->check(IntegerIn(0, analysis::kMaxThreads, " (0: every core)"));
}

CLI::Validator FiniteNumber() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        double v = 0;
        return ParseDouble(value, v) ? std::string() : NumberProblem(value);
      },
      "NUMBER");
}

std::optional<Config> RecordedConfig(const std::string& csv, const char* command,
                                     const char* without) {
  const std::filesystem::path record = RunRecordPath(csv);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(record, ec)) return std::nullopt;
  try {
    return LoadConfig(record);
  } catch (const InputError& e) {
    std::fprintf(stderr, "warning: %s: the run record cannot be read (%s): %s\n", command, e.what(),
                 without);
  }
  return std::nullopt;
}

std::optional<std::array<double, 2>> RecordedOutputBounds(const std::string& csv,
                                                          const char* command) {
  const std::optional<Config> c = RecordedConfig(csv, command, "no time saturated");
  if (c && c->controller.enabled())
    return std::array<double, 2>{c->controller.output_min, c->controller.output_max};
  return std::nullopt;
}

std::map<std::string, std::string> RecordedColumnUnits(const std::string& csv,
                                                       const char* command) {
  if (const auto c = RecordedConfig(csv, command, "the units are those of the usual runs' columns"))
    return ColumnUnits(FingerSystem(*c));
  return {};
}

void WriteStdout(const std::string& s) { std::fwrite(s.data(), 1, s.size(), stdout); }

bool StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

struct Progress::Impl {
  std::string label;
  long total;
  std::atomic<long> done{0};
  std::mutex mu;
  bool tty;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last{};
  bool finished = false;
  void Draw(bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last < std::chrono::milliseconds(100)) return;
    last = now;
    const long d = done.load();
    const double frac = total > 0 ? static_cast<double>(d) / static_cast<double>(total) : 1.0;
    const double el = std::chrono::duration<double>(now - start).count();
    const double eta = frac > 0 ? el * (1.0 - frac) / frac : 0.0;
    const int width = 30;
    const int fill = static_cast<int>(frac * width);
    std::fprintf(stderr, "\r%s [%s%s] %ld/%ld %3.0f%%  %.1fs elapsed, ETA %.1fs ", label.c_str(),
                 std::string(static_cast<std::size_t>(fill), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - fill), '.').c_str(), d, total,
                 100.0 * frac, el, eta);
    std::fflush(stderr);
  }
};

Progress::Progress(std::string label, long total) : impl_(new Impl) {
  impl_->label = std::move(label);
  impl_->total = total;
  impl_->tty = StderrIsTerminal();
}

Progress::~Progress() {
  Done();
  delete impl_;
}

void Progress::Tick(long n) {
  impl_->done += n;
  if (!impl_->tty) return;
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->Draw(false);
}

void Progress::Done() {
  if (!impl_->tty || impl_->finished) return;
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->finished = true;
  impl_->Draw(true);
  std::fprintf(stderr, "\n");
}

}  // namespace tcpfinger::cli
