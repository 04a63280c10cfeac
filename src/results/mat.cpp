#include "tcpfinger/results/mat.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <matio.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <set>
#include <stdexcept>

#include "../io/scratch_file.hpp"
#include "../io/sha256.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger {

namespace {

constexpr std::size_t kMaxNameLength = 63;  // MATLAB's namelengthmax

// matio (and HDF5 under it) keep global state: one writer call at a time in the process
std::mutex& MatioMutex() {
  static std::mutex m;
  return m;
}

// matio reports through a log function; the last message goes into the error we throw
thread_local std::string g_last_message;
// the errno of the first failure matio (HDF5) logged since it was reset, or 0
thread_local int g_logged_errno = 0;
void LogToString(int, char* message) {
  // the errno of the failed call that made the library log (HDF5 logs right after it)
  if (g_logged_errno == 0) g_logged_errno = errno;
  g_last_message = message ? message : "";
}

void InstallLogger() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("tcpfinger", LogToString); });
}

bool IsKeyword(const std::string& s) {
  static const std::set<std::string> kKeywords = {
      "break",      "case",   "catch",    "classdef", "continue", "else",      "elseif",
      "end",        "for",    "function", "global",   "if",       "otherwise", "parfor",
      "persistent", "return", "spmd",     "switch",   "try",      "while"};
  return kKeywords.count(s) > 0;
}

bool IsAsciiAlpha(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool IsAsciiAlnum(char c) { return IsAsciiAlpha(c) || (c >= '0' && c <= '9'); }

bool IsValidName(const std::string& s) {
  if (s.empty() || s.size() > kMaxNameLength || !IsAsciiAlpha(s[0]) || IsKeyword(s)) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return IsAsciiAlnum(c) || c == '_'; });
}

// UTF-8 to UTF-16 code units; a malformed byte becomes U+FFFD
std::vector<std::uint16_t> Utf16(const std::string& s) {
  std::vector<std::uint16_t> out;
  out.reserve(s.size());
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    int extra = 0;
    char32_t cp = 0;
    if (b < 0x80)
      cp = b;
    else if ((b & 0xE0) == 0xC0) {
      cp = b & 0x1F;
      extra = 1;
    } else if ((b & 0xF0) == 0xE0) {
      cp = b & 0x0F;
      extra = 2;
    } else if ((b & 0xF8) == 0xF0) {
      cp = b & 0x07;
      extra = 3;
    } else {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    bool ok = i + static_cast<std::size_t>(extra) < s.size();
    for (int k = 1; ok && k <= extra; ++k) {
      const auto c = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((c & 0xC0) != 0x80)
        ok = false;
      else
        cp = (cp << 6) | (c & 0x3F);
    }
    if (!ok || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    i += static_cast<std::size_t>(extra) + 1;
    if (cp < 0x10000) {
      out.push_back(static_cast<std::uint16_t>(cp));
    } else {
      cp -= 0x10000;
      out.push_back(static_cast<std::uint16_t>(0xD800 + (cp >> 10)));
      out.push_back(static_cast<std::uint16_t>(0xDC00 + (cp & 0x3FF)));
    }
  }
  return out;
}

struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using VarPtr = std::unique_ptr<matvar_t, VarDeleter>;

// a char row vector (matio copies the data)
VarPtr CharVar(const char* name, std::vector<std::uint16_t>& units) {
  static std::uint16_t empty = 0;
  std::size_t dims[2] = {1, units.size()};
  return VarPtr(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims,
                              units.empty() ? &empty : units.data(), 0));
}

}  // namespace

MatFormat ParseMatFormat(const std::string& text, const std::string& what) {
  if (text == "5") return MatFormat::kV5;
  if (text == "7.3") return MatFormat::kV73;
  throw InputError(fmt::format("{} {}: expected 5 or 7.3 (the MAT-file version)", what, text));
}

const char* MatFormatName(MatFormat format) { return format == MatFormat::kV5 ? "5" : "7.3"; }

bool IsMatPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  });
  return ext == ".mat";
}

std::string MatVariableName(const std::string& name) {
  std::string out;
  for (const char c : name) {
    if (IsAsciiAlnum(c) || c == '_')
      out += c;
    else if (out.empty() || out.back() != '_')
      out += '_';
  }
  // a run of other characters at the end leaves a '_' that was not in the name
  if (!out.empty() && out.back() == '_' && (name.empty() || name.back() != '_')) out.pop_back();
  if (out.empty() || !IsAsciiAlpha(out[0])) out = "x" + out;
  if (out.size() > kMaxNameLength) out.resize(kMaxNameLength);
  if (IsKeyword(out)) out += '_';
  return out;
}

std::vector<std::string> MatVariableNames(const std::vector<std::string>& names,
                                          const std::vector<std::string>& taken) {
  std::set<std::string> used(taken.begin(), taken.end());
  std::vector<std::string> out;
  for (const auto& n : names) {
    const std::string base = MatVariableName(n);
    std::string v = base;
    for (int k = 2; used.count(v); ++k) {
      const std::string suffix = fmt::format("_{}", k);
      v = base.substr(0, std::min(base.size(), kMaxNameLength - suffix.size())) + suffix;
    }
    used.insert(v);
    out.push_back(v);
  }
  return out;
}

namespace {

// what a variable written should read back as: its name, class, size and the SHA-256 of its
// values in a canonical form (doubles as they are; text as UTF-16 code units; a cell's texts
// each after its length)
struct ExpectedVar {
  std::string name;
  matio_classes cls;
  std::size_t rows, cols;
  std::array<std::uint8_t, 32> digest;
};

std::string_view Bytes(const void* p, std::size_t n) {
  return n == 0 ? std::string_view() : std::string_view(static_cast<const char*>(p), n);
}

void HashText(Sha256& h, const std::vector<std::uint16_t>& units) {
  const std::uint64_t n = units.size();
  h.Update(Bytes(&n, sizeof n));
  h.Update(Bytes(units.data(), units.size() * sizeof(std::uint16_t)));
}

// a char variable's code units as read back (matio gives UTF-16 units, or bytes for 8-bit text)
bool ReadUnits(const matvar_t* v, std::vector<std::uint16_t>& out) {
  out.clear();
  if (v->class_type != MAT_C_CHAR || v->rank != 2) return false;
  const std::size_t n = v->dims[0] * v->dims[1];
  if (n == 0) return true;
  if (!v->data) return false;
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    if (v->nbytes < n * 2) return false;
    const auto* d = static_cast<const std::uint16_t*>(v->data);
    out.assign(d, d + n);
    return true;
  }
  if (v->data_type == MAT_T_UINT8 || v->data_type == MAT_T_INT8) {
    if (v->nbytes < n) return false;
    const auto* d = static_cast<const std::uint8_t*>(v->data);
    out.assign(d, d + n);
    return true;
  }
  return false;
}

// "" if `v` is what `e` says, else what differs
std::string Compare(const matvar_t* v, const ExpectedVar& e) {
  if (!v) return fmt::format("variable {} is missing", e.name);
  if (v->class_type != e.cls || v->rank != 2 || v->dims[0] != e.rows || v->dims[1] != e.cols)
    return fmt::format("variable {} has another class or size", e.name);
  Sha256 h;
  const std::size_t n = e.rows * e.cols;
  std::vector<std::uint16_t> units;
  if (e.cls == MAT_C_DOUBLE) {
    if (n > 0 && (!v->data || v->data_type != MAT_T_DOUBLE || v->nbytes < n * sizeof(double)))
      return fmt::format("variable {} does not read back", e.name);
    h.Update(Bytes(v->data, n * sizeof(double)));
  } else if (e.cls == MAT_C_CHAR) {
    if (!ReadUnits(v, units)) return fmt::format("variable {} does not read back", e.name);
    h.Update(Bytes(units.data(), units.size() * sizeof(std::uint16_t)));
  } else {
    auto* const* cells = static_cast<matvar_t* const*>(v->data);
    if (n > 0 && !cells) return fmt::format("variable {} does not read back", e.name);
    for (std::size_t i = 0; i < n; ++i) {
      if (!cells[i] || !ReadUnits(cells[i], units))
        return fmt::format("variable {} does not read back", e.name);
      HashText(h, units);
    }
  }
  if (h.Digest() != e.digest) return fmt::format("variable {} reads back other values", e.name);
  return "";
}

// reads the MAT-file `file` back and compares it with what was written: "" or what is wrong
std::string Verify(const std::string& file, MatFormat format,
                   const std::vector<ExpectedVar>& expected) {
  struct Closer {
    void operator()(mat_t* m) const { Mat_Close(m); }
  };
  const std::unique_ptr<mat_t, Closer> m(Mat_Open(file.c_str(), MAT_ACC_RDONLY));
  if (!m) return "it does not open as a MAT-file";
  if (Mat_GetVersion(m.get()) != (format == MatFormat::kV5 ? MAT_FT_MAT5 : MAT_FT_MAT73))
    return "it is not of the version written";
  if (format == MatFormat::kV5) {
    // in the order written, then nothing more
    for (const ExpectedVar& e : expected) {
      const VarPtr v(Mat_VarReadNext(m.get()));
      if (v && (!v->name || e.name != v->name))
        return fmt::format("variable {} is missing", e.name);
      if (const std::string why = Compare(v.get(), e); !why.empty()) return why;
    }
    if (const VarPtr extra{Mat_VarReadNextInfo(m.get())}) return "it has a variable too many";
    return "";
  }
  for (const ExpectedVar& e : expected) {
    const VarPtr v(Mat_VarRead(m.get(), e.name.c_str()));
    if (const std::string why = Compare(v.get(), e); !why.empty()) return why;
  }
  std::size_t n = 0;
  if (!Mat_GetDir(m.get(), &n) || n != expected.size()) return "it has another number of variables";
  return "";
}

// why a write failed, for "write failed (...)": the reason of an I/O error the library met, or
// a full file system
std::string FailureReason(const std::filesystem::path& target, const std::string& detail) {
  switch (g_logged_errno) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:
    case EIO:
    case EROFS:
      return std::strerror(g_logged_errno);
    default:
      break;
  }
  struct statvfs st {};
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  if (::statvfs(dir.c_str(), &st) == 0 && st.f_bavail == 0) return std::strerror(ENOSPC);
  // a file size limit (ulimit -f, with SIGXFSZ ignored) cuts the library's writes short too,
  // its file in memory included
  struct rlimit rl {};
  if (::getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
    return std::strerror(EFBIG);
  return detail;
}

}  // namespace

struct MatWriter::Impl {
  std::filesystem::path path;  // the output, for messages
  MatFormat format;
  mat_t* mat = nullptr;
  std::set<std::string> names;
  std::vector<ExpectedVar> expected;

  [[noreturn]] void Fail(const std::string& what) const {
    std::string why = g_last_message.empty() ? "" : fmt::format(" ({})", g_last_message);
    throw InputError(fmt::format("{}: {}{}", path.string(), what, why));
  }

  void CheckName(const std::string& name) {
    if (!IsValidName(name))
      throw std::invalid_argument(
          fmt::format("MatWriter: '{}' is not a valid MATLAB variable name", name));
    if (!names.insert(name).second)
      throw std::invalid_argument(fmt::format("MatWriter: variable '{}' written twice", name));
  }

  void Write(matvar_t* var, bool compress, ExpectedVar e) {
    if (!var) Fail("cannot create a MAT variable");
    const VarPtr owned(var);
    // v7.3 compresses nothing here: HDF5 chunking for small variables costs more than it saves
    const auto c =
        compress && format == MatFormat::kV5 ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
    if (Mat_VarWrite(mat, var, c) != 0)
      throw InputError(fmt::format("{}: write failed ({})", path.string(),
                                   FailureReason(path, "the MAT library refused a variable")));
    expected.push_back(std::move(e));
  }

  void Doubles(const std::string& name, std::size_t rows, std::size_t cols, const double* data) {
    CheckName(name);
    static double empty = 0.0;
    std::size_t dims[2] = {rows, cols};
    Sha256 h;
    h.Update(Bytes(data, rows * cols * sizeof(double)));
    void* p = rows * cols == 0 ? &empty : const_cast<double*>(data);
    Write(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, p, MAT_F_DONT_COPY_DATA),
          true, {name, MAT_C_DOUBLE, rows, cols, h.Digest()});
  }
};

MatWriter::MatWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MatWriter::~MatWriter() {
  if (impl_->mat) Mat_Close(impl_->mat);
}

void MatWriter::Vector(const std::string& name, std::span<const double> values) {
  impl_->Doubles(name, values.size(), 1, values.data());
}

void MatWriter::Matrix(const std::string& name, const Eigen::MatrixXd& m) {
  // Eigen's default storage is column-major, as MATLAB's
  impl_->Doubles(name, static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols()),
                 m.data());
}

void MatWriter::Scalar(const std::string& name, double value) {
  impl_->Doubles(name, 1, 1, &value);
}

void MatWriter::String(const std::string& name, const std::string& text) {
  impl_->CheckName(name);
  std::vector<std::uint16_t> units = Utf16(text);
  Sha256 h;
  h.Update(Bytes(units.data(), units.size() * sizeof(std::uint16_t)));
  const std::size_t n = units.size();
  VarPtr v = CharVar(name.c_str(), units);
  impl_->Write(v.release(), text.size() > 256, {name, MAT_C_CHAR, 1, n, h.Digest()});
}

void MatWriter::Strings(const std::string& name, const std::vector<std::string>& texts) {
  impl_->CheckName(name);
  std::vector<std::vector<std::uint16_t>> units;
  units.reserve(texts.size());
  Sha256 h;
  for (const auto& t : texts) {
    units.push_back(Utf16(t));
    HashText(h, units.back());
  }
  std::size_t dims[2] = {texts.size(), 1};
  matvar_t* cell = Mat_VarCreate(name.c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
  if (!cell) impl_->Fail("cannot create a MAT variable");
  VarPtr owned(cell);
  for (std::size_t i = 0; i < units.size(); ++i) {
    VarPtr element = CharVar(nullptr, units[i]);
    if (!element) impl_->Fail("cannot create a MAT variable");
    Mat_VarSetCell(cell, static_cast<int>(i), element.release());  // the cell owns it now
  }
  impl_->Write(owned.release(), true, {name, MAT_C_CELL, texts.size(), 1, h.Digest()});
}

// WriteMatFile's steps (a friend of MatWriter)
struct MatFileWriting {
  // writes `fill`'s variables into the file `file` (a name matio opens), closes it and reads it
  // back: "" or why it failed (InputError and the other exceptions of `fill` pass through)
  static std::string WriteAndVerify(const std::string& file, const std::filesystem::path& path,
                                    MatFormat format, const std::function<void(MatWriter&)>& fill) {
    InstallLogger();
    g_last_message.clear();
    g_logged_errno = 0;
    errno = 0;
    auto impl = std::make_unique<MatWriter::Impl>();
    impl->path = path;
    impl->format = format;
    const std::string header = fmt::format("MATLAB {} MAT-file, written by tcpfinger {}",
                                           format == MatFormat::kV5 ? "5.0" : "7.3", kVersion);
    impl->mat = Mat_CreateVer(file.c_str(), header.c_str(),
                              format == MatFormat::kV5 ? MAT_FT_MAT5 : MAT_FT_MAT73);
    if (!impl->mat) {
      const int err = g_logged_errno ? g_logged_errno : errno;
      return fmt::format("cannot write output file: {}",
                         err ? std::strerror(err) : "the MAT library cannot create it");
    }
    MatWriter w(std::move(impl));
    fill(w);
    const int rc = Mat_Close(w.impl_->mat);
    w.impl_->mat = nullptr;
    if (rc != 0)
      return fmt::format("write failed ({})",
                         FailureReason(path, "the MAT library could not close the file"));
    const std::string wrong = Verify(file, format, w.impl_->expected);
    if (!wrong.empty())
      return fmt::format(
          "write failed ({})",
          FailureReason(path, "the file written does not read back as written: " + wrong));
    return "";
  }
};

namespace {

[[noreturn]] void Rethrow(const std::filesystem::path& path, const std::string& msg) {
  throw InputError(fmt::format("{}: {}", path.string(), msg));
}

// a memfd holding a MAT v5 file image, or -1 where memfds or /proc are missing
int MemoryFile() {
  const int fd = ::memfd_create("tcpfinger-mat", MFD_CLOEXEC);
  if (fd < 0) return -1;
  struct stat st {};
  if (::stat(fmt::format("/proc/self/fd/{}", fd).c_str(), &st) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// the v5 file, written and read back in memory, then added to `outputs` (its writes checked)
bool WriteInMemory(OutputSet& outputs, const std::filesystem::path& path,
                   const std::function<void(MatWriter&)>& fill) {
  const int fd = MemoryFile();
  if (fd < 0) return false;
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  {
    std::lock_guard<std::mutex> lock(MatioMutex());
    const std::string why = MatFileWriting::WriteAndVerify(fmt::format("/proc/self/fd/{}", fd),
                                                           path, MatFormat::kV5, fill);
    if (!why.empty()) Rethrow(path, why);
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) Rethrow(path, "write failed (the file in memory cannot be read)");
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    outputs.Add(path, {});
    return true;
  }
  void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  if (p == MAP_FAILED) Rethrow(path, "write failed (the file in memory cannot be read)");
  struct Unmap {
    void* p;
    std::size_t n;
    ~Unmap() { ::munmap(p, n); }
  } unmap{p, size};
  outputs.Add(path, std::string_view(static_cast<const char*>(p), size));
  return true;
}

// `work` in a child process: what it returns (or throws) comes back through a pipe, and its
// library state after a failure (or a crash) ends with it. The child is stopped and reaped by
// the signal cleanup like a tool (io/scratch_file.hpp).
std::string InChild(const std::filesystem::path& path, const std::function<std::string()>& work) {
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0)
    Rethrow(path,
            fmt::format("write failed (cannot start the MAT writer: {})", std::strerror(errno)));
  pid_t pid = -1;
  {
    const CleanupSignalsBlocked hold;
    pid = ::fork();
    if (pid == 0) {
      ResetScratchFileSignals();  // the parent removes the temporary, not the child
      ::pthread_sigmask(SIG_SETMASK, &hold.previous(), nullptr);
      ::close(p[0]);
      // the kind of the outcome (O ok, I InputError, A std::invalid_argument, E another), then
      // its text
      std::string said(1, 'O');
      try {
        said.append(work());
      } catch (const InputError& e) {
        said.assign(1, 'I').append(e.what());
      } catch (const std::invalid_argument& e) {
        said.assign(1, 'A').append(e.what());
      } catch (const std::exception& e) {
        said.assign(1, 'E').append(e.what());
      } catch (...) {
        said.assign("Eunknown exception");
      }
      const char* d = said.data();
      std::size_t n = said.size();
      while (n > 0) {
        const ssize_t w = ::write(p[1], d, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) break;
        d += w;
        n -= static_cast<std::size_t>(w);
      }
      ::_exit(0);  // no destructors, no atexit: the parent's files and HDF5's exit are not ours
    }
    if (pid > 0) RegisterToolChild(pid);
  }
  ::close(p[1]);
  if (pid < 0) {
    ::close(p[0]);
    Rethrow(path, "write failed (cannot start the MAT writer: fork failed)");
  }
  std::string said;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(p[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    said.append(buf, static_cast<std::size_t>(n));
  }
  ::close(p[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  UnregisterToolChild(pid);
  if (WIFSIGNALED(status))
    Rethrow(path,
            fmt::format("write failed (the MAT writer ended by signal {})", WTERMSIG(status)));
  if (said.empty()) Rethrow(path, "write failed (the MAT writer ended without a word)");
  const std::string rest = said.substr(1);
  switch (said[0]) {
    case 'O':
      return rest;
    case 'I':
      throw InputError(rest);
    case 'A':
      throw std::invalid_argument(rest);
    default:
      throw std::runtime_error(rest);
  }
}

}  // namespace

void WriteMatFile(OutputSet& outputs, const std::filesystem::path& path, MatFormat format,
                  const std::function<void(MatWriter&)>& fill, bool hdf5_in_child) {
  if (format == MatFormat::kV5 && WriteInMemory(outputs, path, fill)) return;
  // into the temporary beside the output, by name
  const std::filesystem::path scratch = outputs.Reserve(path);
  std::string why;
  {
    // no other thread in matio or HDF5 while the child is forked from this one
    std::lock_guard<std::mutex> lock(MatioMutex());
    auto work = [&] {
      return MatFileWriting::WriteAndVerify(scratch.string(), path, format, fill);
    };
    why = hdf5_in_child ? InChild(path, work) : work();
  }
  if (!why.empty()) Rethrow(path, why);
  outputs.Written(scratch);
}

void WriteMatFile(const std::filesystem::path& path, MatFormat format,
                  const std::function<void(MatWriter&)>& fill) {
  OutputSet outputs;
  WriteMatFile(outputs, path, format, fill);
  outputs.Commit();
}

void WriteMatTable(OutputSet& outputs, const std::filesystem::path& path, const Table& table,
                   const std::string& run_record, MatFormat format, bool hdf5_in_child) {
  static const std::vector<std::string> kOwn = {"column_names", "column_units", "variable_names",
                                                "run_record"};
  std::vector<std::string> names, units;
  for (const auto& c : table.columns) {
    names.push_back(c.name);
    units.push_back(c.unit);
  }
  const std::vector<std::string> vars = MatVariableNames(names, kOwn);
  WriteMatFile(
      outputs, path, format,
      [&](MatWriter& w) {
        for (std::size_t i = 0; i < vars.size(); ++i) w.Vector(vars[i], table.columns[i].values);
        w.Strings("column_names", names);
        w.Strings("column_units", units);
        w.Strings("variable_names", vars);
        w.String("run_record", run_record);
      },
      hdf5_in_child);
}

void WriteMatTable(const std::filesystem::path& path, const Table& table,
                   const std::string& run_record, MatFormat format) {
  OutputSet outputs;
  WriteMatTable(outputs, path, table, run_record, format);
  outputs.Commit();
}

}  // namespace tcpfinger
