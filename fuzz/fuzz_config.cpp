// Fuzz target: the config loader with its checks. Any bytes as a TOML config: ParseConfig either
// throws InputError or gives a config that ValidateConfig accepts, whose plausibility warnings
// can be made, and whose record (ToToml, as the run record holds it) loads again to the same
// record: a config that loads must write a record that loads. Its analysis tables ([fit],
// [sweep], [sensitivity], [tune]) as resolved (AnalysisTableToml, as the commands' records and
// reports hold them) read back to the same tables.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/results/table.hpp"

using namespace tcpfinger;

namespace {
std::filesystem::path g_source;  // the config's name: its [input] CSV files are found beside it
}

// the CSV files that the seed configs name ([input] type = "csv"), beside the fuzzed config
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::filesystem::path src = TCPFINGER_SOURCE_DIR;
  for (const char* f :
       {"fuzz/corpus/experiment/measured_0.5W.csv", "fuzz/corpus/experiment/measured_1.0W.csv",
        "fuzz/corpus/experiment/measured_1.5W.csv", "tests/data/bad/good.csv",
        "tests/data/bad/bad_time.csv", "tests/data/bad/not_numeric.csv"})
    std::filesystem::copy_file(src / f,
                               fuzz::ScratchFolder::Get() / std::filesystem::path(f).filename());
  g_source = fuzz::ScratchFolder::Get() / "fuzz.toml";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)RecordedCsvHash(text);
  Config config;
  try {
    config = ParseConfig(text, g_source);
  } catch (const InputError&) {
    return 0;  // refused, with a message: fine
  }
  try {
    ValidateConfig(config, g_source.string());
  } catch (const InputError& e) {
    fuzz::Broken(std::string("ParseConfig accepted a config that ValidateConfig refuses: ") +
                 e.what());
  }
  for (const std::string& w : PlausibilityWarnings(config))
    fuzz::Check(!w.empty(), "an empty plausibility warning");
  (void)ToToml(config, false);
  const std::string record = ToToml(config);
  Config again;
  try {
    again = ParseConfig(record, g_source);
  } catch (const InputError& e) {
    fuzz::Broken(std::string("the record of a config that loads does not load: ") + e.what() +
                 "\n--- record:\n" + record);
  }
  const std::string record2 = ToToml(again);
  if (record2 != record)
    fuzz::Broken("the record's record differs from the record\n--- record:\n" + record +
                 "\n--- again:\n" + record2);
  // and so does the run record with its comment lines (a hash of some CSV)
  const std::string run_record = RunRecord(config, "fuzz\ncommand", std::string_view(text));
  try {
    again = ParseConfig(run_record, g_source);
  } catch (const InputError& e) {
    fuzz::Broken(std::string("the run record of a config that loads does not load: ") + e.what());
  }
  fuzz::Check(RecordedCsvHash(run_record).has_value(), "the run record's csv_sha256 is not found");
  for (const char* table : {"fit", "sweep", "sensitivity", "tune"}) {
    const std::string written = AnalysisTableToml(config, table);
    if (written.empty()) continue;
    try {
      again = WithAnalysisTable(ModelOnly(config), table, written, g_source);
    } catch (const InputError& e) {
      fuzz::Broken(std::string("the [") + table + "] table as written does not load: " + e.what() +
                   "\n--- table:\n" + written);
    }
    const std::string written2 = AnalysisTableToml(again, table);
    if (written2 != written)
      fuzz::Broken(std::string("the [") + table + "] table's record differs from the record\n" +
                   "--- record:\n" + written + "\n--- again:\n" + written2);
  }
  return 0;
}
