// tcpfinger simulate / batch: run configs, write CSV and a run record.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/output/table.hpp"

namespace tcpfinger::cli {

namespace {

struct RunOutput {
  std::string csv;
  SimulationResult result;
};

RunOutput RunConfig(const Config& config) {
  FingerSystem system(config);
  RunOutput out;
  out.result = Simulate(system);
  out.csv = ToCsv(MakeTable(system, out.result));
  return out;
}

void Report(const std::string& what, const SimulationResult& r, bool stats) {
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s: %s\n", what.c_str(), w.c_str());
  if (stats)
    std::fprintf(stderr, "%s: %ld steps, %ld rhs evaluations, %ld rejected, %ld segments\n",
                 what.c_str(), r.stats.steps, r.stats.rhs_evals, r.stats.rejected, r.stats.segments);
}

// writes OUT and OUT's run record (OUT with .config.toml)
void WriteOutputs(const std::filesystem::path& out, const Config& config, const std::string& csv) {
  WriteFileAtomic(out, csv);
  std::filesystem::path rec = out;
  rec.replace_extension(".config.toml");
  WriteFileAtomic(rec, RunRecord(config, CommandLine()));
}

int StopCode(const SimulationResult& r, const std::string& what) {
  if (!r.stopped_early) return 0;
  std::fprintf(stderr, "error: %s: run stopped: %s\n", what.c_str(), r.stop_reason.c_str());
  return 3;
}

}  // namespace

void AddSimulate(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("simulate", "Run one simulation from a TOML config and write a CSV");
  auto args = std::make_shared<ConfigArgs>();
  auto out = std::make_shared<std::string>();
  auto stats = std::make_shared<bool>(false);
  args->Add(cmd);
  cmd->add_option("-o,--output", *out, "Output CSV (default: standard output); a run record "
                                      "OUT.config.toml is written beside it");
  cmd->add_flag("--stats", *stats, "Print solver statistics to stderr");
  cmd->callback([&action, args, out, stats]() {
    action = [args, out, stats]() {
      const Config config = args->Load();
      RunOutput r = RunConfig(config);
      Report(args->path, r.result, *stats);
      if (out->empty()) {
        std::fwrite(r.csv.data(), 1, r.csv.size(), stdout);
        std::fflush(stdout);
      } else {
        WriteOutputs(*out, config, r.csv);
      }
      return StopCode(r.result, args->path);
    };
  });
}

void AddBatch(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "batch", "Run several configs (e.g. the three power levels) and write DIR/<name>.csv each");
  auto configs = std::make_shared<std::vector<std::string>>();
  auto dir = std::make_shared<std::string>(".");
  cmd->add_option("configs", *configs, "Config files")->required();
  cmd->add_option("-d,--dir", *dir, "Output folder (created if missing)");
  cmd->callback([&action, configs, dir]() {
    action = [configs, dir]() {
      std::filesystem::create_directories(*dir);
      // load everything first: a bad config fails the batch before any run
      std::vector<Config> loaded;
      for (const auto& c : *configs) loaded.push_back(LoadConfig(c));
      Progress progress("batch", static_cast<long>(loaded.size()));
      int code = 0;
      for (std::size_t i = 0; i < loaded.size(); ++i) {
        RunOutput r = RunConfig(loaded[i]);
        Report((*configs)[i], r.result, false);
        const auto out = std::filesystem::path(*dir) /
                         (std::filesystem::path((*configs)[i]).stem().string() + ".csv");
        WriteOutputs(out, loaded[i], r.csv);
        if (!StderrIsTerminal()) std::fprintf(stderr, "%s -> %s\n", (*configs)[i].c_str(), out.c_str());
        code = std::max(code, StopCode(r.result, (*configs)[i]));
        progress.Tick();
      }
      progress.Done();
      return code;
    };
  });
}

}  // namespace tcpfinger::cli
