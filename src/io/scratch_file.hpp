#pragma once
/// @file scratch_file.hpp
/// Files that must not outlive the operation that writes them: a temporary file before its
/// rename, a partial video, a palette, figure files of a plot that has not finished; and the
/// tool children (gnuplot, ffmpeg) that write them.

#include <sys/types.h>

#include <csignal>
#include <filesystem>

namespace tcpfinger {

/// Removes its file (or scratch folder, with what is in it) when it is destroyed (an error
/// unwinds past it) and when SIGINT, SIGTERM or SIGHUP ends the program (after
/// InstallScratchFileCleanup), unless Keep() was called once the file was renamed into place or
/// is wanted. At most 256 live at a time (more are only removed by the destructor).
class ScratchFile {
 public:
  enum class Kind {
    kFile,         ///< a file, or a folder removed with everything in it
    kEmptyFolder,  ///< a folder made for outputs: removed only while it is empty
  };
  explicit ScratchFile(std::filesystem::path path, Kind kind = Kind::kFile);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::filesystem::path& path() const { return path_; }
  /// The file stays: neither the destructor nor a signal removes it.
  void Keep();

 private:
  std::filesystem::path path_;
  Kind kind_;
  int slot_ = -1;
  bool keep_ = false;
};

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that first stop (SIGKILL) and reap every
/// registered tool child, then remove every live ScratchFile's file, then end the program by
/// the same signal (exit status 128 + signal, as without them). A signal the program was
/// started with ignored (nohup) stays ignored.
void InstallScratchFileCleanup();

/// In a forked child before exec: the default action again for the signals that
/// InstallScratchFileCleanup took (the child must not remove the parent's files).
/// Async-signal-safe.
void ResetScratchFileSignals();

/// A running tool child that the signal cleanup must stop and reap before it removes the
/// scratch files (a tool left running would write its output after the cleanup). At most 16.
void RegisterToolChild(pid_t pid);
void UnregisterToolChild(pid_t pid);

/// Holds SIGINT, SIGTERM and SIGHUP back while it lives (a step that must not be cut in two,
/// such as swapping a finished set of figures into place, or a fork and the registration of
/// its child); a signal that arrives meanwhile is handled when it is destroyed.
class CleanupSignalsBlocked {
 public:
  CleanupSignalsBlocked();
  ~CleanupSignalsBlocked();
  CleanupSignalsBlocked(const CleanupSignalsBlocked&) = delete;
  CleanupSignalsBlocked& operator=(const CleanupSignalsBlocked&) = delete;
  /// The signal mask before the block (a forked child restores it before exec).
  const sigset_t& previous() const { return old_; }

 private:
  sigset_t old_;
};

}  // namespace tcpfinger
