// tcpfinger batch: several configs, DIR/<name>.csv each.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "run_outputs.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::cli {

void AddBatch(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "batch", "Run several configs (e.g. the three power levels) and write DIR/<name>.csv each");
  auto configs = std::make_shared<std::vector<std::string>>();
  auto dir = std::make_shared<std::string>(".");
  auto strict = std::make_shared<bool>(false);
  cmd->add_option("configs", *configs, "Config files")->required();
  cmd->add_flag("--strict", *strict,
                "Refuse implausible values (likely unit mistakes) and a run record whose CSV "
                "beside it is not the "
                "one it was written with, instead of warning (exit code 2)");
  cmd->add_option("-d,--dir", *dir, "Output folder (created if missing)");
  cmd->callback([&action, configs, dir, strict]() {
    action = [configs, dir, strict]() {
      CheckFolderCanBeCreated(*dir, "output folder");
      // load everything first: a bad config fails the batch before any run
      std::vector<Config> loaded;
      std::vector<std::filesystem::path> outputs;
      std::vector<FileUse> inputs, uses;
      for (const auto& c : *configs) {
        CheckInputFile(c, "config file");
        loaded.push_back(LoadConfig(c));
        WarnImplausible(c, loaded.back(), *strict);
        CheckRecordCsv(c, *strict);
        AddConfigInputs(inputs, c, loaded.back());
        outputs.push_back(std::filesystem::path(*dir) /
                          (std::filesystem::path(c).stem().string() + ".csv"));
        for (std::size_t j = 0; j + 1 < outputs.size(); ++j)
          if (outputs[j] == outputs.back())
            throw InputError(fmt::format(
                "batch: {} and {} would both write {}: give the configs different names",
                (*configs)[j], c, outputs.back().string()));
        AddRunOutputs(uses, outputs.back().string(), "the output of " + c);
      }
      CheckOutputs("batch", inputs, uses);
      // the folder is made when the first run's outputs are written: a batch that fails before
      // leaves none behind
      CreatedFolders folder;
      Progress progress("batch", static_cast<long>(loaded.size()));
      int code = 0;
      for (std::size_t i = 0; i < loaded.size(); ++i) {
        RunOutput r;
        try {
          r = RunConfig(loaded[i]);
        } catch (const SimulationError& e) {
          throw SimulationError(fmt::format("{}: {}", (*configs)[i], e.what()));
        }
        Report((*configs)[i], r.result, false);
        const auto& out = outputs[i];
        if (i == 0) folder.Create(*dir, "output folder");
        WriteOutputs(out, loaded[i], r);
        folder.Keep();
        if (!StderrIsTerminal())
          std::fprintf(stderr, "%s -> %s\n", (*configs)[i].c_str(), out.c_str());
        code = std::max(code, StopCode(r.result, (*configs)[i]));
        progress.Tick();
      }
      progress.Done();
      return code;
    };
  });
}

}  // namespace tcpfinger::cli
