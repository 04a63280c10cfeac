#pragma once
/// @file tools.hpp
/// Running the external programs of the visualisation outputs (gnuplot, ffmpeg, chromium):
/// found on PATH first, so that a missing one is a ToolError naming its Debian package.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "../io/files_internal.hpp"  // WriteAll

namespace tcpfinger {

/// The full path of `program` on PATH. Throws ToolError "<program> not found on PATH: install
/// the Debian package <package> (apt-get install <package>)" when it is not there.
std::filesystem::path FindTool(const std::string& program, const std::string& package);

struct ToolRun {
  int exit_code = -1;  ///< the program's exit status, or -1 if it was killed by a signal
  std::string err;     ///< what it wrote on stderr (and stdout)
};

/// Runs argv (argv[0] a path, e.g. from FindTool) in `cwd`, without a shell. stdin is
/// /dev/null, or a pipe that `feed` writes into (feed returns false to stop early: a write
/// failed because the program exited). stdout and stderr are captured together.
ToolRun RunTool(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                const std::function<bool(int fd)>& feed = {});

/// A tool's messages as one line for an error message: its lines trimmed and joined with " | ",
/// empty ones dropped, at most `max_chars` characters (the rest cut with "...").
std::string OneLine(const std::string& messages, std::size_t max_chars = 600);

}  // namespace tcpfinger
