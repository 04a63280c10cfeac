#include "tcpfinger/io/files.hpp"

#include "files_internal.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <set>

#include "scratch_file.hpp"
#include "tcpfinger/errors.hpp"

namespace tcpfinger {

namespace fs = std::filesystem;

namespace {

std::string Reason(int err) { return std::strerror(err); }

// closes a file descriptor when it goes
struct Fd {
  int fd = -1;
  explicit Fd(int f) : fd(f) {}
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  // closes now; false (errno set) if close reports an error (a deferred write error)
  bool Close() {
    const int f = fd;
    fd = -1;
    return ::close(f) == 0;
  }
};

// a write lock on the whole file: it tells RemoveStaleTemporaries (of this or another machine
// sharing the folder) that the file is in use; where locks are not supported it is not taken
bool LockWhole(int fd) {
  struct flock lk {};
  lk.l_type = F_WRLCK;
  lk.l_whence = SEEK_SET;
  return ::fcntl(fd, F_SETLK, &lk) == 0;
}

std::string Pid() { return std::to_string(static_cast<long>(::getpid())); }

fs::path FolderOf(const fs::path& file) {
  return file.has_parent_path() ? file.parent_path() : fs::path(".");
}

// the pid of a temporary's name ".NAME.tmp.PID", or 0
long TemporaryPid(const std::string& name) {
  if (name.size() < 7 || name[0] != '.') return 0;
  const auto at = name.rfind(".tmp.");
  if (at == std::string::npos || at < 1 || at + 5 >= name.size()) return 0;
  const std::string digits = name.substr(at + 5);
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
  return std::stol(digits);
}

bool ProcessAlive(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

// true if nobody holds `path` locked (a regular file); the lock is taken and released
bool NobodyHoldsLock(const fs::path& path) {
  Fd f(::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK));
  if (f.fd < 0) return false;
  return LockWhole(f.fd);
}

// a path with its symlinks resolved where it exists, for comparing names of files that do not
// exist yet
std::string ResolvedName(const fs::path& p) {
  std::error_code ec;
  fs::path target = p;
  try {
    target = ResolveOutput(p).target;
  } catch (const InputError&) {
  }
  const fs::path abs = fs::absolute(target, ec);
  const fs::path parent = fs::weakly_canonical(abs.parent_path(), ec);
  return ec ? abs.lexically_normal().string()
            : (parent / abs.filename()).lexically_normal().string();
}

struct Identity {
  bool exists = false, device = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string name;
};

Identity IdentityOf(const fs::path& p) {
  Identity id;
  struct stat st {};
  if (::stat(p.c_str(), &st) == 0) {
    id.exists = true;
    id.device = S_ISCHR(st.st_mode);
    id.dev = st.st_dev;
    id.ino = st.st_ino;
  }
  id.name = ResolvedName(p);
  return id;
}

bool SameFile(const Identity& a, const Identity& b) {
  if (a.exists != b.exists) return false;
  if (a.exists) return a.dev == b.dev && a.ino == b.ino;
  return a.name == b.name;
}

std::string Describe(const FileUse& u) {
  std::string s = u.role + " " + u.path.string();
  if (!u.note.empty()) s += " " + u.note;
  return s;
}

}  // namespace

std::filesystem::path RunRecordPath(const std::filesystem::path& out) {
  std::filesystem::path rec = out;
  rec.replace_extension(kRunRecordExtension);
  return rec;
}

bool WriteAll(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t w = ::write(fd, p, size);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    size -= static_cast<std::size_t>(w);
  }
  return true;
}

std::string FileKindName(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file";
}

namespace {

void CheckInputStat(const fs::path& path, const std::string& what, const struct stat& st) {
  if (!S_ISREG(st.st_mode))
    throw InputError(fmt::format("{}: is {}, not a regular file: expected a {}", path.string(),
                                 FileKindName(st.st_mode), what));
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxInputFileBytes)
    throw InputError(fmt::format("{}: {} bytes is more than the 2 GiB limit of a {}", path.string(),
                                 static_cast<std::uintmax_t>(st.st_size), what));
}

}  // namespace

std::string ReadInputFile(const fs::path& path, const std::string& what) {
  // O_NONBLOCK: opening a FIFO that has no writer returns at once (then it is refused)
  Fd f(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK));
  if (f.fd < 0)
    throw InputError(fmt::format("{}: cannot open {}: {}", path.string(), what, Reason(errno)));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0)
    throw InputError(fmt::format("{}: cannot open {}: {}", path.string(), what, Reason(errno)));
  CheckInputStat(path, what, st);
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(fmt::format("{}: cannot read {}: {}", path.string(), what, Reason(errno)));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxInputFileBytes)  // it grew while being read
      throw InputError(fmt::format("{}: more than the 2 GiB limit of a {}", path.string(), what));
  }
  return text;
}

void CheckInputFile(const fs::path& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;  // the reader says why it cannot open it
  CheckInputStat(path, what, st);
}

void CheckOutputs(const std::string& command, const std::vector<FileUse>& inputs,
                  const std::vector<FileUse>& outputs) {
  std::vector<Identity> in(inputs.size()), out(outputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i)
    if (!inputs[i].path.empty()) in[i] = IdentityOf(inputs[i].path);
  for (std::size_t i = 0; i < outputs.size(); ++i)
    if (!outputs[i].path.empty()) out[i] = IdentityOf(outputs[i].path);
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    if (outputs[o].path.empty()) continue;
    for (std::size_t i = 0; i < inputs.size(); ++i)
      if (!inputs[i].path.empty() && in[i].exists && SameFile(out[o], in[i]))
        throw InputError(fmt::format("{}: {} would overwrite {}: write the output to another file",
                                     command, Describe(outputs[o]), Describe(inputs[i])));
  }
  for (std::size_t a = 0; a < outputs.size(); ++a)
    for (std::size_t b = a + 1; b < outputs.size(); ++b)
      if (!outputs[a].path.empty() && !outputs[b].path.empty() && !out[a].device &&
          SameFile(out[a], out[b]))
        throw InputError(
            fmt::format("{}: {} and {} are the same file: give each output its own name", command,
                        Describe(outputs[a]), Describe(outputs[b])));
}

OutputTarget ResolveOutput(const fs::path& path) {
  if (path.empty()) throw InputError("output file: expected a file name, got ''");
  OutputTarget t;
  t.path = path;
  fs::path p = path;
  for (int hops = 0;; ++hops) {
    if (hops > 40)
      throw InputError(fmt::format("{}: too many levels of symbolic links", path.string()));
    struct stat lst {};
    if (::lstat(p.c_str(), &lst) != 0) {  // nothing there (or unreachable: the write says why)
      t.target = p;
      t.kind = OutputTarget::Kind::kNew;
      return t;
    }
    if (S_ISLNK(lst.st_mode)) {
      // a link to a device or FIFO is opened as it is (/dev/stdout -> /proc/self/fd/1 -> pipe:[..]
      // is not a path, but the kernel follows it)
      struct stat st {};
      if (::stat(p.c_str(), &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
        t.target = p;
        t.kind = OutputTarget::Kind::kInPlace;
        return t;
      }
      std::error_code ec;
      const fs::path link = fs::read_symlink(p, ec);
      if (ec)
        throw InputError(
            fmt::format("{}: cannot read the symbolic link: {}", path.string(), ec.message()));
      p = link.is_absolute() ? link : p.parent_path() / link;
      continue;
    }
    t.target = p;
    if (S_ISREG(lst.st_mode)) {
      t.kind = OutputTarget::Kind::kRegular;
      t.mode = lst.st_mode & 07777;
      return t;
    }
    if (S_ISCHR(lst.st_mode) || S_ISFIFO(lst.st_mode)) {
      t.kind = OutputTarget::Kind::kInPlace;
      return t;
    }
    throw InputError(fmt::format("{}: is {}, not a file: expected an output file name",
                                 path.string(), FileKindName(lst.st_mode)));
  }
}

bool IsInPlaceOutput(const fs::path& path) {
  struct stat st {};
  return !path.empty() && ::stat(path.c_str(), &st) == 0 &&
         (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode));
}

namespace {

void WriteInPlace(const OutputTarget& t, const char* data, std::size_t size) {
  // a FIFO waits here for its reader, as a shell redirection does
  Fd f(::open(t.target.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY));
  if (f.fd < 0)
    throw InputError(
        fmt::format("{}: cannot write output file: {}", t.path.string(), Reason(errno)));
  if (!WriteAll(f.fd, data, size) || !f.Close())
    throw InputError(fmt::format("{}: write failed ({})", t.path.string(), Reason(errno)));
}

}  // namespace

namespace {

// names of this process's temporaries in use (two threads writing the same output get two)
std::mutex g_temp_names_mu;
std::set<std::string> g_temp_names;

// a temporary ".NAME.tmp.PID" (".NAME.K.tmp.PID" when this process uses that name already)
// beside `target`, released when it goes
class TempName {
 public:
  TempName(const fs::path& target, const std::string& tag = "") {
    const fs::path dir = FolderOf(target);
    const std::string name = target.filename().string() + tag;
    const std::lock_guard<std::mutex> lock(g_temp_names_mu);
    for (int k = 0;; ++k) {
      path_ = dir / (k == 0 ? fmt::format(".{}.tmp.{}", name, Pid())
                            : fmt::format(".{}.{}.tmp.{}", name, k, Pid()));
      std::error_code ec;
      key_ = fs::absolute(path_, ec).lexically_normal().string();
      if (g_temp_names.insert(key_).second) break;
    }
  }
  ~TempName() {
    const std::lock_guard<std::mutex> lock(g_temp_names_mu);
    g_temp_names.erase(key_);
  }
  TempName(const TempName&) = delete;
  TempName& operator=(const TempName&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::string key_;
};

// flocks on the folders of a set's outputs, taken in (device, inode) order so that two sets
// sharing folders cannot wait for each other; released when this goes. Where a folder cannot
// be opened or locked (NFS without flock on folders), it is not locked.
class FolderLocks {
 public:
  explicit FolderLocks(const std::vector<fs::path>& folders) {
    struct Held {
      dev_t dev;
      ino_t ino;
      int fd;
    };
    std::vector<Held> held;
    for (const fs::path& f : folders) {
      const int fd = ::open(f.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (fd < 0) continue;
      struct stat st {};
      if (::fstat(fd, &st) != 0 || std::any_of(held.begin(), held.end(), [&](const Held& h) {
            return h.dev == st.st_dev && h.ino == st.st_ino;
          })) {
        ::close(fd);
        continue;
      }
      held.push_back({st.st_dev, st.st_ino, fd});
    }
    std::sort(held.begin(), held.end(), [](const Held& a, const Held& b) {
      return a.dev != b.dev ? a.dev < b.dev : a.ino < b.ino;
    });
    for (const Held& h : held) {
      fds_.push_back(h.fd);
      if (::flock(h.fd, LOCK_EX | LOCK_NB) == 0 || errno != EWOULDBLOCK) continue;
      TestPause("lock-busy");
      while (::flock(h.fd, LOCK_EX) != 0 && errno == EINTR) {
      }
    }
  }
  ~FolderLocks() {
    for (const int fd : fds_) ::close(fd);  // closing releases the lock
  }
  FolderLocks(const FolderLocks&) = delete;
  FolderLocks& operator=(const FolderLocks&) = delete;

 private:
  std::vector<int> fds_;
};

bool SameName(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::absolute(a, ec).lexically_normal() == fs::absolute(b, ec).lexically_normal();
}

}  // namespace

struct OutputSet::Entry {
  OutputTarget target;
  std::unique_ptr<TempName> name;
  std::unique_ptr<ScratchFile> temp_folder;  // a reserved device or FIFO output's
  std::unique_ptr<ScratchFile> temp;         // removed on an error or a signal
  bool reserved = false;
  bool complete = false;  // the temporary is whole (or a device already written)
};

OutputSet::OutputSet() = default;
OutputSet::~OutputSet() = default;

void OutputSet::Add(const fs::path& path, std::string_view content) {
  auto e = std::make_unique<Entry>();
  e->target = ResolveOutput(path);
  const OutputTarget& t = e->target;
  if (t.in_place()) {
    WriteInPlace(t, content.data(), content.size());
    e->complete = true;
    entries_.push_back(std::move(e));
    return;
  }
  RemoveStaleTemporaries(FolderOf(t.target));
  e->name = std::make_unique<TempName>(t.target);
  // removed on an error and on SIGINT/SIGTERM/SIGHUP; after the rename it names nothing
  e->temp = std::make_unique<ScratchFile>(e->name->path());
  const fs::path& tmp = e->temp->path();
  ::unlink(tmp.c_str());  // a leftover of a dead process that had this pid
  Fd f(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666));
  if (f.fd < 0)
    throw InputError(fmt::format("{}: cannot write output file: {}", path.string(), Reason(errno)));
  LockWhole(f.fd);
  if (!WriteAll(f.fd, content.data(), content.size()))
    throw InputError(fmt::format("{}: write failed ({})", path.string(), Reason(errno)));
  if (t.kind == OutputTarget::Kind::kRegular)
    (void)::fchmod(f.fd, t.mode);  // the replaced file's permissions
  if (!f.Close())
    throw InputError(fmt::format("{}: write failed ({})", path.string(), Reason(errno)));
  e->complete = true;
  entries_.push_back(std::move(e));
}

fs::path OutputSet::Reserve(const fs::path& path) {
  auto e = std::make_unique<Entry>();
  e->target = ResolveOutput(path);
  e->reserved = true;
  const OutputTarget& t = e->target;
  if (t.in_place()) {
    std::string folder = (fs::temp_directory_path() / "tcpfinger_out_XXXXXX").string();
    if (!::mkdtemp(folder.data()))
      throw InputError(fmt::format("{}: cannot create a temporary folder for it: {}", path.string(),
                                   Reason(errno)));
    e->temp_folder = std::make_unique<ScratchFile>(folder);
    e->temp = std::make_unique<ScratchFile>(fs::path(folder) / t.target.filename());
  } else {
    RemoveStaleTemporaries(FolderOf(t.target));
    e->name = std::make_unique<TempName>(t.target);
    e->temp = std::make_unique<ScratchFile>(e->name->path());
    ::unlink(e->temp->path().c_str());  // a leftover of a dead process that had this pid
  }
  entries_.push_back(std::move(e));
  return entries_.back()->temp->path();
}

void OutputSet::Written(const fs::path& scratch) {
  for (auto& e : entries_)
    if (e->reserved && SameName(e->temp->path(), scratch)) e->complete = true;
}

void OutputSet::Commit() {
  for (const auto& e : entries_)
    if (!e->complete)
      throw InputError(
          fmt::format("{}: write failed (the output was not completed)", e->target.path.string()));
  TestPause("before-commit");
  // a reserved device or FIFO output: its bytes copied in (before the folders are locked: a
  // FIFO waits for its reader)
  std::vector<Entry*> files;
  for (auto& e : entries_) {
    if (!e->target.in_place()) {
      files.push_back(e.get());
      continue;
    }
    if (!e->reserved) continue;  // written in place by Add
    const std::string bytes = ReadInputFile(e->temp->path(), "temporary output file");
    WriteInPlace(e->target, bytes.data(), bytes.size());
  }
  if (files.empty()) return;
  std::vector<fs::path> folders;
  for (const Entry* e : files) folders.push_back(FolderOf(e->target.target));
  const FolderLocks locks(folders);
  const CleanupSignalsBlocked hold;
  // the old files of a set of several, hard-linked aside: a rename that fails puts the ones
  // before it back (a file that was not there goes again)
  std::vector<std::unique_ptr<TempName>> backup_names(files.size());
  std::vector<std::unique_ptr<ScratchFile>> backups(files.size());
  if (files.size() > 1)
    for (std::size_t i = 0; i < files.size(); ++i) {
      const fs::path& target = files[i]->target.target;
      struct stat st {};
      if (::lstat(target.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
      backup_names[i] = std::make_unique<TempName>(target, ".old");
      const fs::path& b = backup_names[i]->path();
      ::unlink(b.c_str());
      if (::link(target.c_str(), b.c_str()) == 0) backups[i] = std::make_unique<ScratchFile>(b);
    }
  for (std::size_t i = 0; i < files.size(); ++i) {
    Entry& e = *files[i];
    if (e.reserved && e.target.kind == OutputTarget::Kind::kRegular)
      (void)::chmod(e.temp->path().c_str(), e.target.mode);
    if (::rename(e.temp->path().c_str(), e.target.target.c_str()) != 0) {
      const int err = errno;
      for (std::size_t j = i; j-- > 0;) {
        const fs::path& target = files[j]->target.target;
        if (backups[j]) {
          if (::rename(backups[j]->path().c_str(), target.c_str()) == 0) backups[j]->Keep();
        } else if (!backup_names[j]) {
          ::unlink(target.c_str());  // it was not there before this set
        }
      }
      throw InputError(
          fmt::format("{}: cannot write output file: {}", e.target.path.string(), Reason(err)));
    }
    e.temp->Keep();  // in place now: nothing to remove any more
    if (i == 0 && files.size() > 1) TestPause("mid-commit");
  }
}

void WriteFileAtomic(const fs::path& path, std::string_view content) {
  OutputSet set;
  set.Add(path, content);
  set.Commit();
}

void TestPause(const char* point) {
  static const std::string spec = [] {
    const char* v = std::getenv("TCPFINGER_TEST_PAUSE");
    return v ? std::string(v) : std::string();
  }();
  const auto colon = spec.find(':');
  if (colon == std::string::npos || spec.compare(0, colon, point) != 0) return;
  const std::string fifo = spec.substr(colon + 1);
  const std::string said = fmt::format("{} {}\n", point, Pid());
  {
    Fd f(::open(fifo.c_str(), O_WRONLY | O_CLOEXEC));
    if (f.fd < 0 || !WriteAll(f.fd, said.data(), said.size())) return;
  }
  Fd f(::open(fifo.c_str(), O_RDONLY | O_CLOEXEC));
  if (f.fd < 0) return;
  char buf[256];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n == 0 || (n < 0 && errno != EINTR)) break;
  }
}

OutputFile::OutputFile(const fs::path& path, const std::string& suffix)
    : target_(ResolveOutput(path)) {
  const std::string name = target_.target.filename().string() + suffix;
  if (target_.in_place()) {
    std::string folder = (fs::temp_directory_path() / "tcpfinger_out_XXXXXX").string();
    if (!::mkdtemp(folder.data()))
      throw InputError(fmt::format("{}: cannot create a temporary folder for it: {}", path.string(),
                                   Reason(errno)));
    temp_folder_ = std::make_unique<ScratchFile>(folder);
    scratch_ = std::make_unique<ScratchFile>(fs::path(folder) / name);
  } else {
    const fs::path dir = FolderOf(target_.target);
    RemoveStaleTemporaries(dir);
    scratch_ = std::make_unique<ScratchFile>(dir / name);
  }
}

OutputFile::~OutputFile() = default;

const fs::path& OutputFile::scratch() const { return scratch_->path(); }

void OutputFile::Commit() {
  const fs::path& from = scratch_->path();
  if (target_.in_place()) {
    Fd in(::open(from.c_str(), O_RDONLY | O_CLOEXEC));
    if (in.fd < 0)
      throw InputError(fmt::format("{}: cannot read {}: {}", target_.path.string(), from.string(),
                                   Reason(errno)));
    Fd out(::open(target_.target.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY));
    if (out.fd < 0)
      throw InputError(
          fmt::format("{}: cannot write output file: {}", target_.path.string(), Reason(errno)));
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::read(in.fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0)
        throw InputError(fmt::format("{}: cannot read {}: {}", target_.path.string(), from.string(),
                                     Reason(errno)));
      if (n == 0) break;
      if (!WriteAll(out.fd, buf, static_cast<std::size_t>(n)))
        throw InputError(
            fmt::format("{}: write failed ({})", target_.path.string(), Reason(errno)));
    }
    if (!out.Close())
      throw InputError(fmt::format("{}: write failed ({})", target_.path.string(), Reason(errno)));
    return;  // the scratch file goes with this object
  }
  if (target_.kind == OutputTarget::Kind::kRegular) (void)::chmod(from.c_str(), target_.mode);
  if (::rename(from.c_str(), target_.target.c_str()) != 0)
    throw InputError(
        fmt::format("{}: cannot write output file: {}", target_.path.string(), Reason(errno)));
  scratch_->Keep();
}

void RemoveStaleTemporaries(const fs::path& folder) {
  // once per folder and process: a temporary of a process that dies later is for the next run
  static std::mutex mu;
  static std::set<std::string> done;
  std::error_code ec;
  const fs::path key = fs::absolute(folder, ec).lexically_normal();
  {
    const std::lock_guard<std::mutex> lock(mu);
    if (!done.insert(key.string()).second) return;
  }
  // not in a shared sticky folder (/tmp): other programs' files are there, and the system
  // cleans it
  struct stat fst {};
  if (::stat(folder.c_str(), &fst) != 0 || (fst.st_mode & S_ISVTX)) return;
  DIR* d = ::opendir(folder.c_str());
  if (!d) return;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const long pid = TemporaryPid(name);
    if (pid <= 0 || pid == static_cast<long>(::getpid()) || ProcessAlive(pid)) continue;
    stale.push_back(name);
  }
  ::closedir(d);
  for (const std::string& name : stale) {
    const fs::path p = folder / name;
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || st.st_uid != ::geteuid()) continue;  // only our own user's
    if (S_ISREG(st.st_mode)) {
      // unlinked while locked by us: a writer elsewhere holds its lock until its rename
      Fd f(::open(p.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK));
      if (f.fd >= 0 && LockWhole(f.fd)) ::unlink(p.c_str());
    } else if (S_ISDIR(st.st_mode)) {
      // a StagedFolder's scratch folder: its .lock is held while it is in use
      struct stat lst {};
      const fs::path lock = p / ".lock";
      if (::lstat(lock.c_str(), &lst) != 0 || NobodyHoldsLock(lock)) fs::remove_all(p, ec);
    }
  }
}

void CheckFolderCanBeCreated(const fs::path& folder, const std::string& what) {
  if (folder.empty()) throw InputError(fmt::format("the {}: expected a folder name, got ''", what));
  // walked up as given (a relative name stays relative in the message)
  fs::path p = folder.lexically_normal();
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();
  for (fs::path q = p; !q.empty(); q = q.parent_path()) {
    struct stat st {};
    if (::stat(q.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode)) return;
      if (q == p)
        throw InputError(fmt::format("{}: is {}, not a folder: expected a name for the {}",
                                     folder.string(), FileKindName(st.st_mode), what));
      throw InputError(fmt::format("{}: cannot create the {}: {} is {}", folder.string(), what,
                                   q.string(), FileKindName(st.st_mode)));
    }
    if (q == q.parent_path()) return;
  }
}

CreatedFolders::CreatedFolders() = default;

CreatedFolders::~CreatedFolders() {
  while (!created_.empty()) created_.pop_back();  // innermost first
}

void CreatedFolders::Create(const fs::path& folder, const std::string& what) {
  if (folder.empty()) throw InputError(fmt::format("the {}: expected a folder name, got ''", what));
  std::error_code ec;
  fs::path p = fs::absolute(folder, ec).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  std::vector<fs::path> missing;
  for (fs::path q = p; !q.empty(); q = q.parent_path()) {
    struct stat st {};
    if (::lstat(q.c_str(), &st) == 0) break;
    missing.push_back(q);
    if (q == q.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    auto made = std::make_unique<ScratchFile>(*it, ScratchFile::Kind::kEmptyFolder);
    if (::mkdir(it->c_str(), 0777) != 0) {
      const int err = errno;
      made->Keep();  // not ours
      if (err == EEXIST) continue;
      throw InputError(
          fmt::format("{}: cannot create the {}: {}", folder.string(), what, Reason(err)));
    }
    created_.push_back(std::move(made));
  }
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0)
    throw InputError(
        fmt::format("{}: cannot create the {}: {}", folder.string(), what, Reason(errno)));
  if (!S_ISDIR(st.st_mode))
    throw InputError(fmt::format("{}: is {}, not a folder: expected a name for the {}",
                                 folder.string(), FileKindName(st.st_mode), what));
}

void CreatedFolders::Keep() {
  for (auto& f : created_) f->Keep();
  created_.clear();
}

namespace {

// a new scratch folder (a leftover of the same name, of a dead process with our pid, goes)
bool MakeScratchFolder(const fs::path& p, int& err) {
  std::error_code ec;
  struct stat st {};
  if (::lstat(p.c_str(), &st) == 0) fs::remove_all(p, ec);
  if (::mkdir(p.c_str(), 0777) == 0) return true;
  err = errno;
  return false;
}

}  // namespace

StagedFolder::StagedFolder(const fs::path& folder) : folder_(folder) {
  if (folder.empty()) throw InputError("output folder: expected a folder name, got ''");
  std::error_code ec;
  fs::path p = fs::absolute(folder, ec).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  // a symlink to a folder: the folder it names
  for (int hops = 0; fs::is_symlink(fs::symlink_status(p, ec)); ++hops) {
    if (hops > 40)
      throw InputError(fmt::format("{}: too many levels of symbolic links", folder.string()));
    const fs::path link = fs::read_symlink(p, ec);
    if (ec) break;
    p = (link.is_absolute() ? link : p.parent_path() / link).lexically_normal();
    if (!p.has_filename()) p = p.parent_path();
  }
  target_ = p;
  struct stat st {};
  if (::stat(target_.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode))
      throw InputError(fmt::format("{}: is {}, not a folder: expected an output folder",
                                   folder.string(), FileKindName(st.st_mode)));
    target_existed_ = true;
  }
  const std::string name = target_.filename().string();
  const bool has_name =
      !name.empty() && name != "." && name != ".." && target_ != target_.parent_path();
  const fs::path parent = target_.parent_path();
  int err = 0;
  bool made = false;
  // an empty folder (a report's temporary one) has no figures to keep: made inside it
  const bool empty = target_existed_ && fs::is_empty(target_, ec) && !ec;
  if (has_name && !empty) {
    if (!target_existed_) parents_.Create(parent, "output folder");
    RemoveStaleTemporaries(parent);
    scratch_ = parent / ("." + name + ".tmp." + Pid());
    scratch_folder_ = std::make_unique<ScratchFile>(scratch_);
    made = MakeScratchFolder(scratch_, err);
    // on another file system than the folder (a mount point), the files could not be moved in
    struct stat sst {};
    if (made && target_existed_ && ::stat(scratch_.c_str(), &sst) == 0 && sst.st_dev != st.st_dev) {
      scratch_folder_.reset();
      made = false;
    }
  }
  if (!made) {
    // inside the folder itself (its parent is not writable, or another file system)
    if (!target_existed_)
      throw InputError(
          fmt::format("{}: cannot create the output folder: {}", folder.string(), Reason(err)));
    RemoveStaleTemporaries(target_);
    scratch_ = target_ / ("." + (has_name ? name : std::string("tcpfinger")) + ".tmp." + Pid());
    scratch_folder_ = std::make_unique<ScratchFile>(scratch_);
    if (!MakeScratchFolder(scratch_, err))
      throw InputError(
          fmt::format("{}: cannot write into the output folder: {}", folder.string(), Reason(err)));
    inside_ = true;
  }
  // held while the scratch folder is in use: RemoveStaleTemporaries elsewhere leaves it alone
  Track(".lock");
  lock_fd_ = ::open((scratch_ / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (lock_fd_ >= 0) LockWhole(lock_fd_);
}

StagedFolder::~StagedFolder() {
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void StagedFolder::Track(const std::string& name) {
  files_.push_back(std::make_unique<ScratchFile>(scratch_ / name));
}

void StagedFolder::Commit() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(scratch_)) {
    const std::string n = e.path().filename().string();
    if (n != ".lock") names.push_back(n);
  }
  const bool into = target_existed_ || inside_;
  // nothing in the folder may be in the way (a folder named like a figure file): checked first,
  // so that the previous set is either kept whole or replaced whole
  if (into)
    for (const auto& n : names) {
      struct stat st {};
      if (::lstat((target_ / n).c_str(), &st) == 0 && S_ISDIR(st.st_mode))
        throw InputError(fmt::format("{}: is a folder: the file {} cannot be put there",
                                     (folder_ / n).string(), n));
    }
  {
    const CleanupSignalsBlocked hold;
    ::unlink((scratch_ / ".lock").c_str());
    bool moved = false;
    if (!into) {
      if (::rename(scratch_.c_str(), target_.c_str()) == 0) {
        moved = true;
      } else if (errno != EEXIST && errno != ENOTEMPTY) {
        throw InputError(fmt::format("{}: cannot create the output folder: {}", folder_.string(),
                                     Reason(errno)));
      }
    }
    if (!moved) {
      for (const auto& n : names)
        if (::rename((scratch_ / n).c_str(), (target_ / n).c_str()) != 0)
          throw InputError(fmt::format("{}: cannot write output file: {}", (folder_ / n).string(),
                                       Reason(errno)));
      ::rmdir(scratch_.c_str());
    }
    // everything is in place: nothing to remove any more, not even on a signal now
    for (auto& f : files_) f->Keep();
    scratch_folder_->Keep();
    parents_.Keep();
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
  lock_fd_ = -1;
}

}  // namespace tcpfinger
