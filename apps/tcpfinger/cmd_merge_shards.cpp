// tcpfinger merge-shards: the shards of a sweep or sensitivity joined (docs/analysis.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "tcpfinger/analysis/run_table.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"

namespace tcpfinger::cli {

using namespace tcpfinger::analysis;

void AddMergeShards(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "merge-shards",
      "Join the CSVs of sweep --shard (or sensitivity --shard --runs-output) runs into one, "
      "checking that every run is there once");
  auto files = std::make_shared<std::vector<std::string>>();
  cmd->add_option("files", *files,
                  "OUT.csv SHARD1.csv SHARD2.csv ... (the first file is the output)")
      ->required();
  cmd->callback([&action, files]() {
    action = [files]() {
      if (files->size() < 2)
        throw InputError(
            "merge-shards: expected OUT.csv and at least one SHARD.csv (the first file is the "
            "output)");
      const std::filesystem::path out = files->front();
      std::vector<std::filesystem::path> shards(files->begin() + 1, files->end());
      std::vector<FileUse> inputs;
      for (const auto& s : shards) {
        CheckInputFile(s, "shard (CSV)");
        inputs.push_back({s, "the shard", "(the first file is the output)"});
      }
      CheckOutputs("merge-shards", inputs, {{out, "the output"}});
      WriteFileAtomic(out, MergeShards(shards));
      if (StderrIsTerminal())
        std::fprintf(stderr, "merged %zu shard(s) into %s\n", shards.size(), out.c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
