#pragma once
/// @file scratch_file.hpp
/// Files that must not outlive the operation that writes them: a temporary file before its
/// rename, a partial video, a palette, figure files of a plot that has not finished.

#include <filesystem>

namespace tcpfinger {

/// Removes its file (or scratch folder, with what is in it) when it is destroyed (an error
/// unwinds past it) and when SIGINT, SIGTERM or SIGHUP ends the program (after
/// InstallScratchFileCleanup), unless Keep() was called once the file was renamed into place or
/// is wanted. At most 256 live at a time (more are only removed by the destructor).
class ScratchFile {
 public:
  explicit ScratchFile(std::filesystem::path path);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::filesystem::path& path() const { return path_; }
  /// The file stays: neither the destructor nor a signal removes it.
  void Keep();

 private:
  std::filesystem::path path_;
  int slot_ = -1;
  bool keep_ = false;
};

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove every live ScratchFile's file,
/// then end the program by the same signal (exit status 128 + signal, as without them).
/// A signal the program was started with ignored (nohup) stays ignored.
void InstallScratchFileCleanup();

/// In a forked child before exec: the default action again for the signals that
/// InstallScratchFileCleanup took (the child must not remove the parent's files).
/// Async-signal-safe.
void ResetScratchFileSignals();

}  // namespace tcpfinger
