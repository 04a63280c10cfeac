// tcpfinger: the command-line program. Exit codes: 0 ok, 2 bad input (or a missing tool),
// 3 the simulation could not go on, 1 an internal error.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/version.hpp"

int main(int argc, char** argv) {
  using namespace tcpfinger;
  cli::SetCommandLine(argc, argv);
  CLI::App app{"tcpfinger: simulate, fit and analyse robotic fingers driven by TCP (nylon) "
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
  cli::AddFit(app, action);
  cli::AddCompare(app, action);
  cli::AddSensitivity(app, action);
  cli::AddSweep(app, action);
  cli::AddMergeShards(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // a usage error is bad input: one line, exit code 2
    std::fprintf(stderr, "error: %s (see tcpfinger --help)\n", e.what());
    return 2;
  }
  try {
    return action ? action() : 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const ToolError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const SimulationError& e) {
    std::fprintf(stderr, "error: simulation stopped: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    return 1;
  }
}
