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
  auto output = std::make_shared<std::string>();
  cmd->add_option("files", *files,
                  "SHARD1.csv SHARD2.csv ... with -o OUT.csv; without -o the first file is the "
                  "output: OUT.csv SHARD1.csv ...")
      ->required();
  // the output as every command names it; the first file as the output stays, its former form
  CLI::Option* output_option =
      cmd->add_option("-o,--output", *output, "Output CSV (as sweep's -o)");
  cmd->callback([&action, files, output, output_option]() {
    action = [files, output, output_option]() {
      const bool named = output_option->count() > 0;
      if (files->size() < (named ? 1u : 2u))
        throw InputError(
            named ? "merge-shards: expected at least one SHARD.csv"
                  : "merge-shards: expected OUT.csv and at least one SHARD.csv (the first file "
                    "is the output), or -o OUT.csv SHARD.csv ...");
      const std::filesystem::path out = named ? *output : files->front();
      std::vector<std::filesystem::path> shards(files->begin() + (named ? 0 : 1), files->end());
      std::vector<FileUse> inputs;
      for (const auto& s : shards) {
        CheckInputFile(s, "shard (CSV)");
        inputs.push_back({s, "the shard", named ? "" : "(the first file is the output)"});
      }
      CheckOutputs("merge-shards", inputs, {{out, named ? "-o" : "the output"}});
      WriteFileAtomic(out, MergeShards(shards));
      if (StderrIsTerminal())
        std::fprintf(stderr, "merged %zu shard(s) into %s\n", shards.size(), out.c_str());
      return 0;
    };
  });
}

}  // namespace tcpfinger::cli
