#include "tcpfinger/io/scratch_file.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstring>
#include <system_error>

namespace tcpfinger {

namespace {

// The registry the signal handler reads: fixed storage, a slot is published (state 2) only
// after its path is written, and the handler only calls unlink (async-signal-safe).
constexpr int kSlots = 256;
constexpr std::size_t kPathMax = 4096;
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being written, 2 live
  char path[kPathMax];
};
std::array<Slot, kSlots> g_slots;

int Register(const std::filesystem::path& p) {
  const std::string s = p.string();
  if (s.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[static_cast<std::size_t>(i)].state.compare_exchange_strong(expected, 1)) {
      Slot& slot = g_slots[static_cast<std::size_t>(i)];
      std::memcpy(slot.path, s.c_str(), s.size() + 1);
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
  // files first, then (second pass) the scratch folders they emptied
  for (int pass = 0; pass < 2; ++pass)
    for (auto& slot : g_slots)
      if (slot.state.load() == 2 && ::unlink(slot.path) != 0 && pass == 1) ::rmdir(slot.path);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

// registered as an absolute path: a forked child that changed its folder, or a later chdir,
// must not make the handler remove another file
ScratchFile::ScratchFile(std::filesystem::path path)
    : path_(std::move(path)), slot_(Register(std::filesystem::absolute(path_))) {}

ScratchFile::~ScratchFile() {
  // remove, then forget: a signal in between unlinks a path that is already gone
  if (!keep_) {
    std::error_code ignored;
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
    sigemptyset(&sa.sa_mask);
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

}  // namespace tcpfinger
