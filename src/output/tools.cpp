#include "tools.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "../io/scratch_file.hpp"
#include "tcpfinger/errors.hpp"

namespace tcpfinger {

std::filesystem::path FindTool(const std::string& program, const std::string& package) {
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "/usr/local/bin:/usr/bin:/bin";
  std::size_t a = 0;
  while (a <= path.size()) {
    std::size_t b = path.find(':', a);
    if (b == std::string::npos) b = path.size();
    const std::string dir = path.substr(a, b - a);
    a = b + 1;
    if (dir.empty()) continue;  // an empty entry would mean the current folder: not searched
    const std::filesystem::path candidate = std::filesystem::path(dir) / program;
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  throw ToolError(
      fmt::format("{} not found on PATH: install the Debian package {} "
                  "(apt-get install {})",
                  program, package, package));
}

std::string OneLine(const std::string& messages, std::size_t max_chars) {
  std::string out;
  std::istringstream in(messages);
  for (std::string line; std::getline(in, line);) {
    const auto a = line.find_first_not_of(" \t\r");
    if (a == std::string::npos) continue;
    const auto b = line.find_last_not_of(" \t\r");
    if (!out.empty()) out += " | ";
    out += line.substr(a, b - a + 1);
  }
  if (out.empty()) return "(no message)";
  if (out.size() > max_chars) out = out.substr(0, max_chars) + "...";
  return out;
}

namespace {

// waits for the child to end and reaps it; it is forgotten by the signal cleanup in between (while
// it is still our zombie, so a signal then kills nothing else), never after its pid is free
int WaitForTool(pid_t pid) {
  siginfo_t info{};
  while (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT) < 0 && errno == EINTR) {
  }
  UnregisterToolChild(pid);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

}  // namespace

ToolRun RunTool(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                const std::function<bool(int fd)>& feed) {
  if (argv.empty()) throw Error("RunTool: empty command");
  // everything the child needs is prepared before fork (only async-signal-safe calls after it)
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string dir = cwd.empty() ? std::string(".") : cwd.string();
  std::string log_template =
      (std::filesystem::temp_directory_path() / "tcpfinger_tool_XXXXXX").string();
  const int log_fd = ::mkostemp(log_template.data(), O_CLOEXEC);
  if (log_fd < 0) throw Error("RunTool: cannot create a temporary file for the tool's messages");
  ::unlink(log_template.c_str());
  int pipe_fd[2] = {-1, -1};
  if (feed && ::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    ::close(log_fd);
    throw Error("RunTool: cannot create a pipe");
  }
  pid_t pid = -1;
  {
    // a signal between fork and the registration would leave the child running after the
    // cleanup: held back until the child is registered (the child restores the mask)
    const CleanupSignalsBlocked hold;
    pid = ::fork();
    if (pid == 0) {
      ResetScratchFileSignals();  // the tool must not remove tcpfinger's scratch files
      ::pthread_sigmask(SIG_SETMASK, &hold.previous(), nullptr);
      int in = -1;
      if (feed) {
        in = pipe_fd[0];
      } else {
        in = ::open("/dev/null", O_RDONLY);
      }
      if (in < 0 || ::dup2(in, STDIN_FILENO) < 0 || ::dup2(log_fd, STDOUT_FILENO) < 0 ||
          ::dup2(log_fd, STDERR_FILENO) < 0 || ::chdir(dir.c_str()) != 0)
        ::_exit(127);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (pid > 0) RegisterToolChild(pid);
  }
  if (pid < 0) {
    ::close(log_fd);
    if (feed) {
      ::close(pipe_fd[0]);
      ::close(pipe_fd[1]);
    }
    throw Error("RunTool: fork failed");
  }
  bool fed = true;
  if (feed) {
    ::close(pipe_fd[0]);
    // a tool that exits early must not kill us with SIGPIPE
    struct sigaction ignore {
    }, old{};
    ignore.sa_handler = SIG_IGN;
    ::sigemptyset(&ignore.sa_mask);
    ::sigaction(SIGPIPE, &ignore, &old);
    try {
      fed = feed(pipe_fd[1]);
    } catch (...) {
      ::close(pipe_fd[1]);
      ::sigaction(SIGPIPE, &old, nullptr);
      WaitForTool(pid);
      ::close(log_fd);
      throw;
    }
    ::close(pipe_fd[1]);
    ::sigaction(SIGPIPE, &old, nullptr);
  }
  const int status = WaitForTool(pid);
  ToolRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (!fed && run.exit_code == 0) run.exit_code = -1;
  // read back the messages
  ::lseek(log_fd, 0, SEEK_SET);
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(log_fd, buf, sizeof buf);
    if (n <= 0) break;
    run.err.append(buf, static_cast<std::size_t>(n));
  }
  ::close(log_fd);
  return run;
}

}  // namespace tcpfinger
