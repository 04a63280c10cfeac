#pragma once
/// @file files_internal.hpp
/// The private helpers of io's file safety (include/tcpfinger/io/files.hpp): writes to a file
/// descriptor, the kind of a file for messages, the removal of stale temporaries, and the test
/// seam of OutputSet::Commit. Not installed.

#include <sys/types.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace tcpfinger {

/// Writes all of `data` to the file descriptor `fd` (again after EINTR and short writes); false
/// (errno set) on an error, e.g. EPIPE when a pipe's reader has gone.
bool WriteAll(int fd, const void* data, std::size_t size);

/// "a character device", "a FIFO", "a folder", "a socket", "a block device" or "a regular file":
/// the kind of file `mode` (st_mode) is, for messages.
std::string FileKindName(mode_t mode);

/// In `folder`: removes every `.NAME.tmp.PID` file or folder (the temporaries of WriteFileAtomic
/// and StagedFolder) of this user, of a process PID that is not alive on this machine, that no
/// live process holds locked (so a writer on another machine of a shared folder keeps its file).
/// A sticky folder shared by everyone (/tmp) is left alone. Once per folder and process.
void RemoveStaleTemporaries(const std::filesystem::path& folder);

/// Test seam (docs/robustness.md): with TCPFINGER_TEST_PAUSE=<point>:<fifo> in the
/// environment, a process reaching <point> ("before-commit": every temporary of an OutputSet
/// complete, nothing renamed; "mid-commit": the first file of a set of two or more renamed,
/// the folders locked and the signals held; "lock-busy": another process holds a folder's
/// lock, before waiting for it) opens <fifo> for writing and writes "<point> <pid>\n", then
/// opens it for reading and waits for its end (the test opening and closing it for writing).
/// Without the variable: nothing.
void TestPause(const char* point);

}  // namespace tcpfinger
