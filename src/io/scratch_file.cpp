#include "scratch_file.hpp"

#include <pthread.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <system_error>

namespace tcpfinger {

namespace {

// The registry the signal handler reads: fixed storage, a slot is published (state 2) only
// after its path is written, and the handler only calls kill, waitpid, unlink and rmdir
// (async-signal-safe).
constexpr int kSlots = 256;
constexpr std::size_t kPathMax = 4096;
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being written, 2 live
  bool empty_folder = false;  // ScratchFile::Kind::kEmptyFolder: rmdir only, never unlink
  char path[kPathMax];
};
std::array<Slot, kSlots> g_slots;

constexpr int kChildren = 16;
std::array<std::atomic<pid_t>, kChildren> g_children{};

int Register(const std::filesystem::path& p, bool empty_folder) {
  const std::string s = p.string();
  if (s.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[static_cast<std::size_t>(i)].state.compare_exchange_strong(expected, 1)) {
      Slot& slot = g_slots[static_cast<std::size_t>(i)];
      std::memcpy(slot.path, s.c_str(), s.size() + 1);
      slot.empty_folder = empty_folder;
      slot.state.store(2);
      return i;
    }
  }
  return -1;
}

void Unregister(int i) {
  if (i >= 0) g_slots[static_cast<std::size_t>(i)].state.store(0);
}

extern "C" void RemoveScratchFilesAndDie(int sig) {
  const int saved_errno = errno;
  // 1. the tools first: a gnuplot or ffmpeg left running would write its output after the
  // files are gone; SIGKILL cannot be caught, and waitpid returns once it is dead
  for (auto& child : g_children) {
    const pid_t pid = child.load();
    if (pid <= 0) continue;
    ::kill(pid, SIGKILL);
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
    child.store(0);
  }
  // 2. files
  for (auto& slot : g_slots)
    if (slot.state.load() == 2 && !slot.empty_folder) ::unlink(slot.path);
  // 3. folders, innermost first (registered after their parents, so from the last slot down),
  // again while one more goes (a folder registered before its parent)
  for (int pass = 0; pass < 8; ++pass) {
    bool removed = false;
    for (int i = kSlots - 1; i >= 0; --i) {
      Slot& slot = g_slots[static_cast<std::size_t>(i)];
      if (slot.state.load() == 2 && ::rmdir(slot.path) == 0) {
        slot.state.store(0);
        removed = true;
      }
    }
    if (!removed) break;
  }
  errno = saved_errno;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

sigset_t CleanupSignals() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&set, sig);
  return set;
}

}  // namespace

// registered as an absolute path: a forked child that changed its folder, or a later chdir,
// must not make the handler remove another file
ScratchFile::ScratchFile(std::filesystem::path path, Kind kind)
    : path_(std::move(path)),
      kind_(kind),
      slot_(Register(std::filesystem::absolute(path_), kind == Kind::kEmptyFolder)) {}

ScratchFile::~ScratchFile() {
  // remove, then forget: a signal in between unlinks a path that is already gone
  if (!keep_) {
    std::error_code ignored;
    if (kind_ == Kind::kEmptyFolder)
      ::rmdir(path_.c_str());
    else
      std::filesystem::remove_all(path_, ignored);
  }
  Unregister(slot_);
}

void ScratchFile::Keep() {
  keep_ = true;
  Unregister(slot_);
  slot_ = -1;
}

void InstallScratchFileCleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    // a signal the program was started with ignored (nohup, a background job of a script)
    // stays ignored
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = RemoveScratchFilesAndDie;
    // while the handler runs, the other two wait: one cleanup, not two interleaved
    sa.sa_mask = CleanupSignals();
    ::sigaction(sig, &sa, nullptr);
  }
}

void ResetScratchFileSignals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction cur {};
    if (::sigaction(sig, nullptr, &cur) == 0 && cur.sa_handler == RemoveScratchFilesAndDie) {
      struct sigaction sa {};
      sa.sa_handler = SIG_DFL;
      sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, nullptr);
    }
  }
}

void RegisterToolChild(pid_t pid) {
  for (auto& child : g_children) {
    pid_t expected = 0;
    if (child.compare_exchange_strong(expected, pid)) return;
  }
}

void UnregisterToolChild(pid_t pid) {
  for (auto& child : g_children) {
    pid_t expected = pid;
    if (child.compare_exchange_strong(expected, 0)) return;
  }
}

CleanupSignalsBlocked::CleanupSignalsBlocked() {
  const sigset_t set = CleanupSignals();
  ::pthread_sigmask(SIG_BLOCK, &set, &old_);
}

CleanupSignalsBlocked::~CleanupSignalsBlocked() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

}  // namespace tcpfinger
