// Fuzz target: the --set parser of every config command (cli::ConfigArgs::Overrides, the CLI's
// own code) and what ConfigArgs::Load does with its pairs: SetConfigValue on a loaded config,
// then ValidateConfig and PlausibilityWarnings. Input: the first byte picks the base config (an
// example), the rest is one --set value per line. Either InputError, or a valid config whose
// last --set reads back, and whose record loads again to the same record: a config that
// --set made valid must write a record that runs.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli.hpp"
#include "fuzz_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/config.hpp"

using namespace tcpfinger;

namespace {
std::vector<Config> g_bases;
}

// the bases: the force and power examples, and small configs with the other muscle model, the
// electric inputs and the periodic profiles (so that every key has a config it applies to)
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::filesystem::path ex = std::filesystem::path(TCPFINGER_SOURCE_DIR) / "examples";
  for (const char* name : {"reference_finger_fis.toml", "power_1.0W.toml"})
    g_bases.push_back(LoadConfig(ex / name));
  const char* const extra[] = {
      "[muscle]\nmodel = \"transfer_function\"\n[input]\nquantity = \"power\"\ntype = "
      "\"sine\"\namplitude = 0.5\n"
      "frequency = 1.0\noffset = 0.5\n[simulation]\nduration = 1.0\n",
      "[muscle]\nmodel = \"thermal\"\nresistance = 25.0\n[input]\nquantity = \"voltage\"\ntype = "
      "\"pwm\"\n"
      "amplitude = 5.0\nperiod = 0.2\n[simulation]\nduration = 1.0\nsolver = \"bdf\"\n",
      "[muscle]\nmodel = \"thermal\"\nresistance = 25.0\n[input]\nquantity = \"current\"\ntype = "
      "\"chirp\"\n"
      "amplitude = 0.1\nfrequency = 0.5\nfrequency_end = 2.0\nt1 = 1.0\n[simulation]\nduration = "
      "1.0\nsolver = \"rk4\"\n",
      "[input]\nquantity = \"temperature\"\ntype = \"table\"\npoints = [[0.0, 25.0], [1.0, "
      "80.0]]\n[initial]\n"
      "equilibrium = true\n[simulation]\nduration = 1.0\nsolver = \"rosenbrock\"\n",
  };
  for (const char* text : extra)
    g_bases.push_back(ParseConfig(text, fuzz::ScratchFolder::Get() / "base.toml"));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Config& base = g_bases[data[0] % g_bases.size()];
  const std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  cli::ConfigArgs args;
  args.path = base.source.string();
  for (std::size_t a = 0; a <= rest.size();) {
    std::size_t b = rest.find('\n', a);
    if (b == std::string_view::npos) b = rest.size();
    args.sets.emplace_back(rest.substr(a, b - a));
    a = b + 1;
  }
  std::vector<std::pair<std::string, std::string>> overrides;
  try {
    overrides = args.Overrides();
  } catch (const InputError&) {
    return 0;
  }
  fuzz::Check(overrides.size() == args.sets.size(), "a --set lost");
  // as ConfigArgs::Load, without reading the file again
  Config c = base;
  try {
    for (const auto& [key, value] : overrides) {
      SetConfigText(c, key, value);
      c.keys_given.insert(key.substr(0, key.find('[')));
    }
    ValidateConfig(c, args.path + " (after --set)");
  } catch (const InputError&) {
    return 0;
  }
  (void)PlausibilityWarnings(c);
  for (const auto& [key, value] : overrides) (void)UnusedConfigValue(c, key);
  const auto& [last_key, last_text] = overrides.back();
  double last_value = 0;
  if (IsNumericConfigPath(last_key) && ParseDouble(last_text, last_value))
    fuzz::Check(GetConfigValue(c, last_key) == last_value,
                "the last --set " + last_key + " does not read back");
  const std::string record = ToToml(c);
  Config again;
  try {
    again = ParseConfig(record, base.source);
  } catch (const InputError& e) {
    fuzz::Broken(std::string("a config made valid by --set writes a record that does not load: ") +
                 e.what() + "\n--- record:\n" + record);
  }
  fuzz::Check(ToToml(again) == record, "the record's record differs from the record:\n" + record);
  return 0;
}
