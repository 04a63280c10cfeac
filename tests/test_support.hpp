#pragma once
// Shared helpers for the tests: the reference finger and a CLI runner.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "tcpfinger/params/config.hpp"

namespace tcpfinger::testing {

/// The reference finger of docs/parameters.md with a constant force input.
inline Config ReferenceConfig(double duration = 1.0) {
  Config c;
  c.simulation.duration = duration;
  c.actuators[0].input.quantity = Quantity::kForce;
  c.actuators[0].input.profile.kind = ProfileKind::kConstant;
  c.actuators[0].input.profile.value = 1.0;
  return c;
}

struct CliResult {
  int exit_code;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  if (!in) return {};
  const auto n = static_cast<std::size_t>(in.tellg());
  std::string s(n, '\0');
  in.seekg(0);
  in.read(s.data(), static_cast<std::streamsize>(n));
  return s;
}

inline void WriteFile(const std::filesystem::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

/// examples/reference_finger_fis.toml with its "duration = 5.0" replaced by
/// "duration = <duration>".
inline std::string ReferenceToml(const std::string& duration) {
  std::string s =
      ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/reference_finger_fis.toml");
  const std::string from = "duration = 5.0";
  s.replace(s.find(from), from.size(), "duration = " + duration);
  return s;
}

/// Runs the tcpfinger CLI with `args` (a shell-quoted string) in the folder `dir`, capturing
/// stdout and stderr.
inline CliResult RunCli(const std::string& args, const std::filesystem::path& dir) {
  const auto out = dir / "cli_stdout.txt", err = dir / "cli_stderr.txt";
  const std::string cmd = "cd '" + dir.string() + "' && '" + TCPFINGER_CLI + "' " + args + " > '" +
                          out.string() + "' 2> '" + err.string() + "' < /dev/null";
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return {code, ReadFile(out), ReadFile(err)};
}

}  // namespace tcpfinger::testing
