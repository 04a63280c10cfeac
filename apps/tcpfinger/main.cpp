// tcpfinger: the command-line program. Exit codes: 0 ok, 2 bad input (or a missing tool),
// 3 the simulation could not go on, 1 an internal error. A failed write to standard output is
// exit code 2.
#include <glog/logging.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <string_view>

#include "../../src/io/scratch_file.hpp"
#include "cli.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/version.hpp"

namespace {

// an error message as one readable line: control characters from user text (a string value or a
// file name with a newline, a CSV with CR line ends) shown escaped, and any word of more than 200
// characters (a 100,000-digit value echoed by CLI11 or a message that did not quote it
// shortened) cut to its first 60 characters and its length
std::string OneLine(const std::string& what) {
  std::string shown;
  for (std::size_t a = 0; a <= what.size();) {
    std::size_t b = what.find(' ', a);
    if (b == std::string::npos) b = what.size();
    const std::string_view word = std::string_view(what).substr(a, b - a);
    shown += word.size() > 200 ? tcpfinger::ShortenValue(word, 60) : std::string(word);
    if (b < what.size()) shown += ' ';
    a = b + 1;
  }
  return tcpfinger::EscapeControl(shown);
}

// an empty argument names no file or folder: `simulate -o ''` used to write standard output
// and `--plot ''` nothing at all. "<command> <option> '': expected ..." for the first, or "".
std::string EmptyArgument(const CLI::App& app) {
  static const std::set<std::string> kFolders = {"--plot", "--dir", "--figures"};
  static const std::set<std::string> kFiles = {
      "--output",      "--experiment", "--report",   "--residuals", "--json",
      "--runs-output", "--from-runs",  "--ctrl-csv", "config",      "configs",
      "result",        "simulated",    "measured",   "files"};
  for (const CLI::App* sub : app.get_subcommands())
    for (const CLI::Option* opt : sub->get_options()) {
      const auto& results = opt->results();
      if (std::find(results.begin(), results.end(), std::string()) == results.end()) continue;
      const std::string lname = opt->get_lnames().empty() ? "" : "--" + opt->get_lnames().front();
      const std::string key = !lname.empty() ? lname : opt->get_name();
      const std::string shown =
          !opt->get_snames().empty() ? "-" + opt->get_snames().front() : opt->get_name();
      // plot -o is its figures' folder
      const bool folder = kFolders.count(key) || (sub->get_name() == "plot" && key == "--output");
      const char* what = folder ? "a folder name" : kFiles.count(key) ? "a file name" : "a value";
      return tcpfinger::EscapeControl(sub->get_name()) + " " + shown + " '': expected " + what +
             ", got an empty argument";
    }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tcpfinger;
  cli::SetCommandLine(argc, argv);
  // Ceres (fit) reports a failed evaluation through glog besides its summary, as "W1214 ..."
  // lines on stderr; the summary and our one-line errors say it: keep only fatal glog lines
  FLAGS_minloglevel = google::GLOG_FATAL;
  InstallScratchFileCleanup();  // SIGINT/SIGTERM/SIGHUP leave no temporary or partial files
  CLI::App app{
      "tcpfinger: simulate, fit and analyse robotic fingers driven by TCP (nylon) "
      "artificial muscles"};
  app.set_version_flag("--version", std::string("tcpfinger ") + kVersion);
  app.require_subcommand(1);
  cli::Action action;
  cli::AddSimulate(app, action);
  cli::AddBatch(app, action);
  cli::AddPlot(app, action);
  cli::AddAnimate(app, action);
  cli::AddReport(app, action);
  cli::AddModelDiff(app, action);
  cli::AddMuscle(app, action);
  cli::AddFit(app, action);
  cli::AddCompare(app, action);
  cli::AddSensitivity(app, action);
  cli::AddSweep(app, action);
  cli::AddMergeShards(app, action);
  cli::AddMetrics(app, action);
  cli::AddTune(app, action);
  cli::AddExportMjcf(app, action);
  // every error is one line: control characters from user text (a string value or a file name
  // with a newline, a CSV with CR line ends) are shown escaped
  auto report = [](const char* prefix, const char* what) {
    std::fprintf(stderr, "error: %s%s\n", prefix, OneLine(what).c_str());
  };
  // what went to standard output did not arrive (a full disk, /dev/full): exit code 2, not a
  // silent loss (a closed pipe reader ends the program by SIGPIPE first, as usual); errno still
  // holds the failed write's reason
  auto stdout_failed = [&report]() {
    std::cout.flush();
    if (std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout.good()) return false;
    report("", (std::string("standard output: write failed (") +
                (errno ? std::strerror(errno) : "I/O error") + ")")
                   .c_str());
    return true;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help, --version
      const int code = app.exit(e);
      return stdout_failed() ? 2 : code;
    }
    // a usage error is bad input: one line, exit code 2
    std::fprintf(stderr, "error: %s (see tcpfinger --help)\n", OneLine(e.what()).c_str());
    return 2;
  }
  if (const std::string empty = EmptyArgument(app); !empty.empty()) {
    report("", empty.c_str());
    return 2;
  }
  try {
    const int code = action ? action() : 0;
    // a CSV or report on standard output that did not arrive (a full disk) is a failed run
    return stdout_failed() ? 2 : code;
  } catch (const InputError& e) {
    report("", e.what());
    return 2;
  } catch (const ToolError& e) {
    report("", e.what());
    return 2;
  } catch (const SimulationError& e) {
    report("simulation stopped: ", e.what());
    return 3;
  } catch (const std::filesystem::filesystem_error& e) {
    // a path the user gave cannot be created or written (a read-only or missing folder)
    report("", e.what());
    return 2;
  } catch (const std::exception& e) {
    report("internal: ", e.what());
    return 1;
  }
}
