#pragma once
/// @file files.hpp
/// File safety shared by every command (docs/output.md states the rules):
/// - inputs are regular files of bounded size, read whole (a device, FIFO or folder named as a
///   config or CSV is refused at once instead of read forever);
/// - no output is the same file as an input of the command, or as another of its outputs;
/// - an output is written whole or not at all: through a symlink to its target, via a
///   temporary file beside the target renamed onto it, or in place into a character device
///   or FIFO (/dev/null); a failed write is an error;
/// - a folder of outputs (a plot's figures) is made aside and swapped in only when complete;
/// - temporary files that a killed process left behind are removed by the next write there.

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace tcpfinger {

class ScratchFile;

/// The largest input file read (2 GiB) and the longest CSV line (1 MiB).
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{2} << 30;
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{1} << 20;

/// The extension of a run record: every output OUT of a run (simulate -o, batch, Python's
/// write) has its record beside it as OUT.config.toml, which plot, animate, report, metrics and
/// compare read back.
inline constexpr std::string_view kRunRecordExtension = ".config.toml";

/// The run record beside an output OUT: OUT with the extension .config.toml (run.csv ->
/// run.config.toml, run.mat -> run.config.toml).
std::filesystem::path RunRecordPath(const std::filesystem::path& out);

/// The whole of the regular file `path`; `what` names it in messages ("CSV file", "config
/// file"). Throws InputError "<path>: cannot open <what>: <reason>" when it cannot be opened,
/// "<path>: is a character device, not a regular file: expected a <what>" (a device, FIFO,
/// socket or folder) and "<path>: <n> bytes is more than the 2 GiB limit of a <what>".
std::string ReadInputFile(const std::filesystem::path& path, const std::string& what);

/// The checks of ReadInputFile without reading, before another reader opens the file: a path
/// that does not exist passes (that reader says it cannot open it).
void CheckInputFile(const std::filesystem::path& path, const std::string& what);

/// A file a command reads or writes, for CheckOutputs.
struct FileUse {
  std::filesystem::path path;  ///< as the user gave it; empty: not used (skipped)
  std::string role;            ///< "-o", "--report", "the input config", "the run record", ...
  std::string note = {};       ///< shown after the path, e.g. "(beside -o out.csv)"
};

/// Refuses, before any work, an output that is the same file as an input or as another output
/// of the command: InputError "<command>: <role> <path> would overwrite <role> <path>: ..." or
/// "<command>: <role> <path> and <role> <path> are the same file: ...". Files that exist are
/// compared by device and inode (symlinks, hard links, "./" and "../" spellings); files that do
/// not by their path with symlinks resolved. Inputs that do not exist are skipped (reading them
/// fails), and character devices (/dev/null) may be named by several outputs.
void CheckOutputs(const std::string& command, const std::vector<FileUse>& inputs,
                  const std::vector<FileUse>& outputs);

/// Where an output named `path` goes: symlinks followed to the file they name.
struct OutputTarget {
  enum class Kind {
    kNew,      ///< nothing there yet: a new regular file
    kRegular,  ///< an existing regular file: replaced whole (it keeps its permissions)
    kInPlace,  ///< a character device or a FIFO (/dev/null, a pipe): written into in place
  };
  std::filesystem::path path;    ///< as given
  std::filesystem::path target;  ///< the file written (kInPlace: the path to open)
  Kind kind = Kind::kNew;
  mode_t mode = 0;  ///< permissions of an existing regular file
  bool in_place() const { return kind == Kind::kInPlace; }
};

/// Resolves `path` for writing. Throws InputError "<path>: is a folder, not a file: expected an
/// output file name" (or a block device, a socket) and for a symlink loop.
OutputTarget ResolveOutput(const std::filesystem::path& path);

/// True when `path` names a character device or FIFO (an output with no run record beside it).
bool IsInPlaceOutput(const std::filesystem::path& path);

/// Writes `content` to `path` whole or not at all (see ResolveOutput): for a file, a temporary
/// `.NAME.tmp.PID` beside the target (locked while it is written, removed on an error or a
/// signal), then renamed onto it; a device or FIFO is written in place. Stale temporaries of
/// dead processes in that folder are removed first. Throws InputError naming the path: "cannot
/// write output file: <reason>" or "write failed (No space left on device)". An OutputSet of
/// one file.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

/// The outputs of one command (a CSV and its run record; a fit's config, report and
/// residuals), put in place as a set (docs/output.md, "File safety"):
/// - Add() writes an output's content at once into its temporary `.NAME.tmp.PID` beside the
///   target (every write and the close checked, the replaced file's permissions kept); a
///   device or FIFO is written in place at once (it has no old content to keep);
/// - Commit() renames every temporary onto its target, in the order added, with SIGINT,
///   SIGTERM and SIGHUP held back, and with every folder of the set locked (flock on the
///   folder) against another tcpfinger committing into it at the same time; a rename that
///   fails puts the files renamed before it back (hard-linked backups) and throws.
/// So a failed write, a signal, or a second tcpfinger writing the same outputs leaves either
/// every old file or every new one of the set. Without Commit() (an error, a signal) every
/// temporary goes and the targets stay as they were. Only SIGKILL or a power cut during the
/// renames (microseconds) can leave a mix; the run record's csv_sha256 detects that for a CSV.
class OutputSet {
 public:
  OutputSet();
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  /// Writes `content` into the temporary of `path` now (see above). Throws InputError naming
  /// `path`, as WriteFileAtomic.
  void Add(const std::filesystem::path& path, std::string_view content);
  /// For an output that another writer makes by its name (a MAT-file): the name of a
  /// temporary file (not yet there) to write instead of `path`, put in place by Commit() (a
  /// rename; for a device or FIFO, its bytes copied into it). Call Written() once that file is
  /// complete; an entry never written is an error at Commit.
  std::filesystem::path Reserve(const std::filesystem::path& path);
  void Written(const std::filesystem::path& scratch);
  /// Puts every output in place (see above). Throws InputError naming the output that failed.
  void Commit();

  struct Entry;

 private:
  std::vector<std::unique_ptr<Entry>> entries_;
};

/// An output that another program writes (ffmpeg's video): it writes scratch(), then Commit()
/// puts that file at the output (a rename onto the target; a copy into a device or FIFO).
/// Until then the scratch file goes on an error (destructor) and on a signal.
class OutputFile {
 public:
  /// The scratch file is the target's name + `suffix` beside the target (for a device or FIFO,
  /// in a new folder in the temporary folder).
  OutputFile(const std::filesystem::path& path, const std::string& suffix);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  const OutputTarget& target() const { return target_; }
  const std::filesystem::path& scratch() const;
  /// The folder of scratch() (for other scratch files of the same output, a tool's folder).
  std::filesystem::path folder() const { return scratch().parent_path(); }
  /// Throws InputError naming the output if it cannot be put in place.
  void Commit();

 private:
  OutputTarget target_;
  std::unique_ptr<ScratchFile> temp_folder_;  // kInPlace only
  std::unique_ptr<ScratchFile> scratch_;
};

/// Refuses at once a folder name that could not be created later (before any work): an empty
/// name, one below a file ("a_file/sub"), or a file's name. A folder that exists passes.
void CheckFolderCanBeCreated(const std::filesystem::path& folder,
                             const std::string& what = "folder");

/// Folders made for outputs: created when needed, removed again (only while empty) when this
/// goes without Keep(), or on a signal. So a command that fails leaves no empty folders.
class CreatedFolders {
 public:
  CreatedFolders();
  ~CreatedFolders();
  CreatedFolders(const CreatedFolders&) = delete;
  CreatedFolders& operator=(const CreatedFolders&) = delete;
  /// Creates `folder` and any missing parents. Throws InputError "<folder>: cannot create the
  /// folder: <reason>" (`what` replaces "folder", e.g. "output folder").
  void Create(const std::filesystem::path& folder, const std::string& what = "folder");
  void Keep();

 private:
  std::vector<std::unique_ptr<ScratchFile>> created_;
};

/// A folder of outputs (a plot's figures) written aside and swapped in whole: the files go into
/// scratch(), a folder `.NAME.tmp.PID` beside the folder (inside it when it is empty, its parent
/// is not writable or on another file system); Commit() moves them into the folder (or renames the
/// scratch folder onto a folder that did not exist), with SIGINT/SIGTERM/SIGHUP held back
/// meanwhile. Without Commit() (an error, a signal) the folder is as it was: the previous figures
/// stay, and a folder that did not exist is not created.
class StagedFolder {
 public:
  /// Throws InputError for an empty name, a path that is a file, or a folder that cannot be made.
  explicit StagedFolder(const std::filesystem::path& folder);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  const std::filesystem::path& scratch() const { return scratch_; }
  /// A file that will be written in scratch() (by name): removed with it on an error or signal.
  void Track(const std::string& name);
  void Commit();

 private:
  std::filesystem::path folder_;  // as given
  std::filesystem::path target_;  // resolved
  std::filesystem::path scratch_;
  bool inside_ = false;  // scratch_ is inside target_
  bool target_existed_ = false;
  int lock_fd_ = -1;
  CreatedFolders parents_;
  std::unique_ptr<ScratchFile> scratch_folder_;
  std::vector<std::unique_ptr<ScratchFile>> files_;
};

}  // namespace tcpfinger
