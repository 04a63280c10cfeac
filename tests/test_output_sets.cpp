// Outputs that are written whole or not at all, on every path (docs/output.md, "File safety"):
// MAT-files of both versions on a full file system (a real 64 KiB tmpfs where the test may mount
// one, and a file size limit, RLIMIT_FSIZE, which needs no privilege), the outputs of one command
// as a set (a signal at each step of the commit), and two processes writing the same outputs at
// once. The processes are paused at fixed points through the TCPFINGER_TEST_PAUSE seam
// (io/files.hpp), so nothing here depends on timing.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "../src/io/sha256.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

const std::string kExamples = std::string(TCPFINGER_SOURCE_DIR) + "/examples/";

// every file of a folder with the SHA-256 of its bytes (the CLI's captured output left out)
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "cli_stdout.txt" &&
        e.path().filename() != "cli_stderr.txt")
      out[e.path().filename().string()] = Sha256Hex(ReadFile(e.path()));
  return out;
}

std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp.") != std::string::npos) out.push_back(n);
  }
  return out;
}

// a folder with small configs: c.toml (0.05 s), c2.toml (0.1 s), and the analysis configs of
// the file-safety tests (fit, sweep, sensitivity against a measurement of c.toml's run)
fs::path Bench(const std::string& name) {
  const fs::path dir = TempDir(name);
  const std::string base = testing::ReferenceToml("0.2");
  WriteFile(dir / "c.toml", testing::ReferenceToml("0.05"));
  WriteFile(dir / "c2.toml", testing::ReferenceToml("0.1"));
  WriteFile(dir / "base.toml", base);
  EXPECT_EQ(RunCli("simulate base.toml -o sim.csv", dir).exit_code, 0);
  const std::string sim = ReadFile(dir / "sim.csv");
  // every 10th row: t and q1 (the first two columns)
  std::string m = "t,q1\n";
  std::size_t at = sim.find('\n') + 1;
  for (int row = 0; at < sim.size(); ++row) {
    const std::size_t end = sim.find('\n', at);
    const std::string line = sim.substr(at, end - at);
    if (row % 10 == 0) {
      const std::size_t c1 = line.find(','), c2 = line.find(',', c1 + 1);
      m += line.substr(0, c2) + "\n";
    }
    at = end + 1;
  }
  WriteFile(dir / "measured.csv", m);
  WriteFile(
      dir / "fit.toml",
      base +
          "\n[fit]\nparameters = [{ name = \"finger.stiffness[0]\", start = 0.01, min = 1e-3, "
          "max = 0.1 }]\n[[fit.experiment]]\nfile = \"measured.csv\"\nsignals = [\"q1\"]\n");
  WriteFile(dir / "fit2.toml",
            base +
                "\n[fit]\nparameters = [{ name = \"finger.stiffness[0]\", start = 0.02, min = "
                "1e-3, max = 0.1 }]\n[[fit.experiment]]\nfile = \"measured.csv\"\nsignals = "
                "[\"q1\"]\n");
  WriteFile(dir / "sweep.toml",
            base +
                "\n[sweep]\nmethod = \"grid\"\noutputs = [\"peak_q1\", \"rmse_q1\"]\n"
                "experiment = \"measured.csv\"\n[[sweep.parameters]]\npath = "
                "\"finger.stiffness[0]\"\nmin = 0.008\nmax = 0.012\nlevels = 2\n");
  WriteFile(dir / "sens.toml", base +
                                   "\n[sensitivity]\nparameters = [\"finger.stiffness[0]\"]\n"
                                   "outputs = [\"peak_q1\"]\n");
  return dir;
}

// ---------------------------------------------------------------------------------------------
// processes of the CLI started and stopped by the test

struct Spawned {
  pid_t pid = -1;
  int err = -1;  // its stderr (a pipe)
};

struct Ended {
  int exit_code = -1;  // -1 when ended by a signal
  int signal = 0;
  std::string err;
};

// the CLI with `args` in `dir` (stdout to /dev/null, stderr to a pipe), with `pause` as
// TCPFINGER_TEST_PAUSE (if not empty) and a file size limit of `fsize` bytes (if >= 0, with
// SIGXFSZ ignored, so that a write past it fails with EFBIG as on a full disk)
Spawned Spawn(const fs::path& dir, const std::vector<std::string>& args,
              const std::string& pause = "", long fsize = -1) {
  int p[2];
  if (::pipe(p) != 0) {
    ADD_FAILURE() << "pipe: " << std::strerror(errno);
    return {};
  }
  std::vector<std::string> argv_s = {TCPFINGER_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(p[0]);
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::dup2(p[1], 2);
    if (pause.empty())
      ::unsetenv("TCPFINGER_TEST_PAUSE");
    else
      ::setenv("TCPFINGER_TEST_PAUSE", pause.c_str(), 1);
    if (fsize >= 0) {
      ::signal(SIGXFSZ, SIG_IGN);
      struct rlimit rl {};
      rl.rlim_cur = rl.rlim_max = static_cast<rlim_t>(fsize);
      if (::setrlimit(RLIMIT_FSIZE, &rl) != 0) ::_exit(126);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(p[1]);
  return {pid, p[0]};
}

Ended Wait(Spawned& s) {
  Ended e;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(s.err, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    e.err.append(buf, static_cast<std::size_t>(n));
  }
  ::close(s.err);
  int status = 0;
  while (::waitpid(s.pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) e.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
  return e;
}

Ended RunArgs(const fs::path& dir, const std::vector<std::string>& args, long fsize = -1) {
  Spawned s = Spawn(dir, args, "", fsize);
  return Wait(s);
}

bool OneErrorLine(const Ended& r) {
  return std::count(r.err.begin(), r.err.end(), '\n') == 1 && r.err.rfind("error: ", 0) == 0;
}

// true while `pid` has not ended (it is not reaped here)
bool Alive(pid_t pid) {
  siginfo_t info{};
  return ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
         info.si_pid == 0;
}

// a FIFO for TCPFINGER_TEST_PAUSE=<point>:<fifo> (src/io/files_internal.hpp TestPause): the process
// says when it has reached the point and waits there until Release(). The loops below only wait
// (for at most 10 minutes, against a hang); what the test checks never depends on how long.
class Pause {
 public:
  Pause(const fs::path& dir, const std::string& name, std::string point)
      : fifo_(dir / (name + ".fifo")), point_(std::move(point)) {
    EXPECT_EQ(::mkfifo(fifo_.c_str(), 0600), 0) << std::strerror(errno);
  }
  std::string env() const { return point_ + ":" + fifo_.string(); }
  // true once `pid` has reached the point, false if it ended first
  bool Reached(pid_t pid) {
    const int fd = ::open(fifo_.c_str(), O_RDONLY | O_NONBLOCK);
    if (fd < 0) return false;
    std::string said;
    for (int i = 0; i < 60000 && said.find('\n') == std::string::npos; ++i) {
      char buf[256];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n > 0) {
        said.append(buf, static_cast<std::size_t>(n));
        continue;
      }
      if (!Alive(pid)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::close(fd);
    return said.rfind(point_ + " " + std::to_string(pid) + "\n", 0) == 0;
  }
  // lets `pid` go on from the point
  void Release(pid_t pid) {
    for (int i = 0; i < 60000 && Alive(pid); ++i) {
      const int fd = ::open(fifo_.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) {
        ::close(fd);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

 private:
  fs::path fifo_;
  std::string point_;
};

// the csv_sha256 a run record names ("" if none)
std::string RecordedHash(const std::string& record) {
  const std::string key = "# csv_sha256 = ";
  const auto at = record.find(key);
  return at == std::string::npos ? "" : record.substr(at + key.size(), 64);
}

// ---------------------------------------------------------------------------------------------
// MAT-files on a full file system

// a tmpfs of 64 KiB mounted at `dir` (root only), unmounted when it goes
class Tmpfs {
 public:
  explicit Tmpfs(const fs::path& dir) : dir_(dir) {
    fs::create_directories(dir);
    mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=64k") == 0;
    if (!mounted_) why_ = std::strerror(errno);
  }
  ~Tmpfs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& why() const { return why_; }

 private:
  fs::path dir_;
  bool mounted_ = false;
  std::string why_;
};

// fills the file system of `dir` to the last byte, with the file `dir/fill`
void FillUp(const fs::path& dir) {
  const int fd = ::open((dir / "fill").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  const std::string block(4096, 'x');
  for (std::size_t n = block.size(); n >= 1; n /= 2)
    while (::write(fd, block.data(), n) > 0) {
    }
  ::close(fd);
}

void ExpectWriteFailed(const Ended& r, const std::string& output, const std::string& reason) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(OneErrorLine(r)) << r.err;
  EXPECT_NE(r.err.find("error: " + output + ": write failed (" + reason + ")"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("HDF5"), std::string::npos) << r.err;  // no library chatter
}

// The reproducers of the issue, in the folder S of `dir` that has no space (a tmpfs, fsize < 0)
// or under a file size limit of 64 KiB (fsize = 65536; 0 for the small analysis outputs): a good
// small run, then a large one over it, then the same into an empty S, then sensitivity, fit
// --report and sweep with no space at all. Each failure: exit code 2, one line naming the
// output and the reason, no HDF5 text, the folder as it was (the previous good pair kept,
// nothing half-written, no temporary).
void CheckFullFileSystem(const fs::path& dir, const std::string& format, long fsize,
                         const std::string& reason) {
  const fs::path s = dir / "S";
  const std::vector<std::string> mat = {"--mat-format", format};
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), mat.begin(), mat.end());
    return a;
  };
  const auto good = RunArgs(dir, with({"simulate", "c.toml", "-o", "S/a.mat"}), fsize);
  ASSERT_EQ(good.exit_code, 0) << good.err;
  const auto kept = Snapshot(s);
  ASSERT_EQ(kept.count("a.mat"), 1u);
  ASSERT_EQ(kept.count("a.config.toml"), 1u);
  const std::vector<std::string> big =
      with({"simulate", kExamples + "power_1.0W.toml", "-o", "S/a.mat"});
  {
    SCOPED_TRACE("simulate power_1.0W.toml over a good a.mat");
    ExpectWriteFailed(RunArgs(dir, big, fsize), "S/a.mat", reason);
    EXPECT_EQ(Snapshot(s), kept) << "the previous good pair changed";
    EXPECT_TRUE(Temporaries(s).empty());
  }
  fs::remove(s / "a.mat");
  fs::remove(s / "a.config.toml");
  {
    SCOPED_TRACE("simulate power_1.0W.toml into an empty folder");
    ExpectWriteFailed(RunArgs(dir, big, fsize), "S/a.mat", reason);
    EXPECT_TRUE(fs::is_empty(s));
  }
  // no space at all: the small outputs of the analysis commands (0 bytes, not 0-byte files)
  if (fsize < 0) FillUp(s);
  const long none = fsize < 0 ? -1 : 0;
  const auto before = Snapshot(s);
  for (const auto& [args, output] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {with({"sensitivity", "sens.toml", "-o", "S/se.mat"}), "S/se.mat"},
           {with({"fit", "fit.toml", "-q", "--report", "S/f.mat"}), "S/f.mat"},
           {with({"sweep", "sweep.toml", "-o", "S/sw.mat"}), "S/sw.mat"},
           {{"sweep", "sweep.toml", "-o", "S/sw.csv"}, "S/sw.csv"}}) {
    SCOPED_TRACE(output);
    ExpectWriteFailed(RunArgs(dir, args, none), output, reason);
    EXPECT_EQ(Snapshot(s), before);
    EXPECT_TRUE(Temporaries(s).empty());
  }
}

class FullDisk : public ::testing::TestWithParam<std::string> {};

// a real full file system: a 64 KiB tmpfs (mounting one needs root, as in CI; elsewhere the test
// says it is skipped, and FileSizeLimit below checks the same writes unprivileged)
TEST_P(FullDisk, MatOutputsOnAFullTmpfs) {
  const fs::path dir = Bench("full_tmpfs_" + std::string(GetParam() == "5" ? "v5" : "v73"));
  const Tmpfs tmpfs(dir / "S");
  if (!tmpfs.mounted())
    GTEST_SKIP() << "skipped: cannot mount a tmpfs here (" << tmpfs.why()
                 << "; it needs root); FullDisk.MatOutputsUnderAFileSizeLimit checks the same "
                    "writes without privileges";
  CheckFullFileSystem(dir, GetParam(), -1, "No space left on device");
}

// the same under RLIMIT_FSIZE (no privilege needed): a write past the limit fails with EFBIG,
// in the MAT library's own writes too (its file in memory is cut short: the read-back check
// finds it)
TEST_P(FullDisk, MatOutputsUnderAFileSizeLimit) {
  const fs::path dir = Bench("full_fsize_" + std::string(GetParam() == "5" ? "v5" : "v73"));
  fs::create_directories(dir / "S");
  CheckFullFileSystem(dir, GetParam(), 65536, "File too large");
}

INSTANTIATE_TEST_SUITE_P(Versions, FullDisk, ::testing::Values("5", "7.3"),
                         [](const auto& p) { return p.param == "5" ? "v5" : "v73"; });

// ---------------------------------------------------------------------------------------------
// the outputs of one command are a set

// simulate's CSV and run record under SIGTERM: before the renames, both stay old; during them
// (the signal held back), both are new and the process still dies by the signal; SIGKILL
// between the two renames leaves a new CSV beside the old record, which the record's
// csv_sha256 tells apart (exit 2 with --strict), and its temporaries go at the next write there
TEST(OutputSets, SimulateCsvAndRecordUnderSignals) {
  const fs::path dir = Bench("sets_simulate");
  ASSERT_EQ(RunArgs(dir, {"simulate", "c2.toml", "-o", "ref.csv"}).exit_code, 0);
  const std::string new_csv = ReadFile(dir / "ref.csv");
  ASSERT_EQ(RunArgs(dir, {"simulate", "c.toml", "-o", "a.csv"}).exit_code, 0);
  const std::string old_csv = ReadFile(dir / "a.csv"), old_rec = ReadFile(dir / "a.config.toml");
  ASSERT_NE(old_csv, new_csv);
  const std::vector<std::string> second = {"simulate", "c2.toml", "-o", "a.csv"};
  {
    SCOPED_TRACE("SIGTERM before the renames");
    Pause pause(dir, "before", "before-commit");
    Spawned p = Spawn(dir, second, pause.env());
    ASSERT_TRUE(pause.Reached(p.pid));
    ::kill(p.pid, SIGTERM);
    const Ended e = Wait(p);
    EXPECT_EQ(e.signal, SIGTERM) << e.err;
    EXPECT_EQ(ReadFile(dir / "a.csv"), old_csv);
    EXPECT_EQ(ReadFile(dir / "a.config.toml"), old_rec);
    EXPECT_TRUE(Temporaries(dir).empty());
  }
  {
    SCOPED_TRACE("SIGTERM between the renames");
    Pause pause(dir, "mid", "mid-commit");
    Spawned p = Spawn(dir, second, pause.env());
    ASSERT_TRUE(pause.Reached(p.pid));
    // the CSV is in place, the record not yet: the signal waits for the second rename
    EXPECT_EQ(ReadFile(dir / "a.csv"), new_csv);
    EXPECT_EQ(ReadFile(dir / "a.config.toml"), old_rec);
    ::kill(p.pid, SIGTERM);
    pause.Release(p.pid);
    const Ended e = Wait(p);
    EXPECT_EQ(e.signal, SIGTERM) << e.err;
    EXPECT_EQ(ReadFile(dir / "a.csv"), new_csv);
    const std::string rec = ReadFile(dir / "a.config.toml");
    EXPECT_EQ(RecordedHash(rec), Sha256Hex(new_csv));
    EXPECT_NE(rec.find("# source config: c2.toml"), std::string::npos) << rec;
    EXPECT_TRUE(Temporaries(dir).empty());
  }
  ASSERT_EQ(RunArgs(dir, {"simulate", "c.toml", "-o", "a.csv"}).exit_code, 0);  // old again
  {
    SCOPED_TRACE("SIGKILL between the renames");
    Pause pause(dir, "kill", "mid-commit");
    Spawned p = Spawn(dir, second, pause.env());
    ASSERT_TRUE(pause.Reached(p.pid));
    ::kill(p.pid, SIGKILL);
    EXPECT_EQ(Wait(p).signal, SIGKILL);
    EXPECT_EQ(ReadFile(dir / "a.csv"), new_csv);
    EXPECT_EQ(ReadFile(dir / "a.config.toml"), old_rec);
    EXPECT_FALSE(Temporaries(dir).empty());  // nothing could clean up
    const Ended strict = RunArgs(dir, {"simulate", "a.config.toml", "--strict", "-o", "b.csv"});
    EXPECT_EQ(strict.exit_code, 2) << strict.err;
    EXPECT_NE(strict.err.find("is not the one this run record was written with"), std::string::npos)
        << strict.err;
    EXPECT_FALSE(fs::exists(dir / "b.csv"));
    ASSERT_EQ(RunArgs(dir, {"simulate", "c.toml", "-o", "a.csv"}).exit_code, 0);
    EXPECT_TRUE(Temporaries(dir).empty());  // the dead process's temporaries went
  }
}

// fit's three outputs under SIGTERM: all old (before the renames) or all new (during them)
TEST(OutputSets, FitOutputsUnderSignals) {
  const fs::path dir = Bench("sets_fit");
  const std::vector<std::string> first = {"fit",      "fit.toml", "-q",          "-o",   "f.toml",
                                          "--report", "f.json",   "--residuals", "f.csv"};
  std::vector<std::string> second = first;
  second[1] = "fit2.toml";
  ASSERT_EQ(RunArgs(dir, first).exit_code, 0);
  const auto old_files = Snapshot(dir);
  {
    SCOPED_TRACE("SIGTERM before the renames");
    Pause pause(dir, "before", "before-commit");
    Spawned p = Spawn(dir, second, pause.env());
    ASSERT_TRUE(pause.Reached(p.pid));
    ::kill(p.pid, SIGTERM);
    EXPECT_EQ(Wait(p).signal, SIGTERM);
    EXPECT_EQ(Snapshot(dir), old_files);
    EXPECT_TRUE(Temporaries(dir).empty());
  }
  {
    SCOPED_TRACE("SIGTERM between the renames");
    Pause pause(dir, "mid", "mid-commit");
    Spawned p = Spawn(dir, second, pause.env());
    ASSERT_TRUE(pause.Reached(p.pid));
    ::kill(p.pid, SIGTERM);
    pause.Release(p.pid);
    EXPECT_EQ(Wait(p).signal, SIGTERM);
    // every output of the second fit: each names fit2.toml (the residuals may read the same)
    for (const char* f : {"f.toml", "f.json"}) {
      const std::string text = ReadFile(dir / f);
      EXPECT_NE(Sha256Hex(text), old_files.at(f)) << f;
      EXPECT_NE(text.find("fit2.toml"), std::string::npos) << f;
    }
    EXPECT_TRUE(fs::exists(dir / "f.csv"));
    EXPECT_TRUE(Temporaries(dir).empty());
  }
}

// a rename that fails half way (the record's name became a folder after the files were
// written) puts the CSV renamed before it back: exit code 2 naming the record, both old
TEST(OutputSets, AFailedRenamePutsTheEarlierFilesBack) {
  const fs::path dir = Bench("sets_rollback");
  ASSERT_EQ(RunArgs(dir, {"simulate", "c.toml", "-o", "a.csv"}).exit_code, 0);
  const std::string old_csv = ReadFile(dir / "a.csv");
  Pause pause(dir, "before", "before-commit");
  Spawned p = Spawn(dir, {"simulate", "c2.toml", "-o", "a.csv"}, pause.env());
  ASSERT_TRUE(pause.Reached(p.pid));
  fs::remove(dir / "a.config.toml");
  fs::create_directories(dir / "a.config.toml" / "in_the_way");
  pause.Release(p.pid);
  const Ended e = Wait(p);
  EXPECT_EQ(e.exit_code, 2) << e.err;
  EXPECT_TRUE(OneErrorLine(e)) << e.err;
  EXPECT_NE(e.err.find("error: a.config.toml: cannot write output file"), std::string::npos)
      << e.err;
  EXPECT_EQ(ReadFile(dir / "a.csv"), old_csv);
  EXPECT_TRUE(Temporaries(dir).empty());
}

// ---------------------------------------------------------------------------------------------
// two processes writing the same outputs

// Two `simulate -o a.csv` at once: the second finds the folder locked while the first is between
// its two renames, waits for it, then puts its own pair in place. Both exit 0 and the CSV and
// the record are of one run (the second's). Without the lock the second would have renamed
// both files while the first was paused, and the first's record would have ended beside the
// second's CSV.
TEST(OutputSets, TwoWritersOfTheSameOutputsTakeTurns) {
  const fs::path dir = Bench("sets_concurrent");
  ASSERT_EQ(RunArgs(dir, {"simulate", "c2.toml", "-o", "ref.csv"}).exit_code, 0);
  const std::string second_csv = ReadFile(dir / "ref.csv");
  Pause first_pause(dir, "first", "mid-commit"), second_pause(dir, "second", "lock-busy");
  Spawned first = Spawn(dir, {"simulate", "c.toml", "-o", "a.csv"}, first_pause.env());
  ASSERT_TRUE(first_pause.Reached(first.pid));
  Spawned second = Spawn(dir, {"simulate", "c2.toml", "-o", "a.csv"}, second_pause.env());
  const bool waited = second_pause.Reached(second.pid);
  EXPECT_TRUE(waited) << "the second writer did not find the folder locked";
  second_pause.Release(second.pid);  // it waits for the lock now
  first_pause.Release(first.pid);
  const Ended a = Wait(first), b = Wait(second);
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(b.exit_code, 0) << b.err;
  const std::string csv = ReadFile(dir / "a.csv"), rec = ReadFile(dir / "a.config.toml");
  EXPECT_EQ(csv, second_csv);
  EXPECT_EQ(RecordedHash(rec), Sha256Hex(csv));
  EXPECT_NE(rec.find("# source config: c2.toml"), std::string::npos) << rec;
  EXPECT_TRUE(Temporaries(dir).empty());
}

// ---------------------------------------------------------------------------------------------
// outputs that name nothing, and standard output that is full

// An empty argument names no file: `simulate -o ''` and `sweep -o ''` wrote standard output and
// exited 0, `--plot ''` made nothing silently. Every command, every file or folder option and
// argument: exit code 2, one line, nothing written (not to standard output either).
TEST(EmptyPaths, AreRefusedForEveryPathOption) {
  const fs::path dir = Bench("empty_paths");
  const auto before = Snapshot(dir);
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"simulate", "c.toml", "-o", ""}, "simulate -o '': expected a file name"},
      {{"sweep", "sweep.toml", "-o", ""}, "sweep -o '': expected a file name"},
      {{"simulate", "c.toml", "-o", "x.csv", "--plot", ""},
       "simulate --plot '': expected a folder name"},
      {{"simulate", ""}, "simulate config '': expected a file name"},
      {{"batch", "c.toml", "-d", ""}, "batch -d '': expected a folder name"},
      {{"plot", "sim.csv", "-o", ""}, "plot -o '': expected a folder name"},
      {{"report", "sim.csv", "-o", "r.html", "--figures", ""},
       "report --figures '': expected a folder name"},
      {{"animate", "sim.csv", "-o", ""}, "animate -o '': expected a file name"},
      {{"fit", "fit.toml", "--report", ""}, "fit --report '': expected a file name"},
      {{"fit", "fit.toml", "--residuals", ""}, "fit --residuals '': expected a file name"},
      {{"compare", "sim.csv", "measured.csv", "--json", ""},
       "compare --json '': expected a file name"},
      {{"compare", "sim.csv", ""}, "compare measured '': expected a file name"},
      {{"sensitivity", "sens.toml", "--runs-output", ""},
       "sensitivity --runs-output '': expected a file name"},
      {{"sensitivity", "sens.toml", "--from-runs", ""},
       "sensitivity --from-runs '': expected a file name"},
      {{"merge-shards", "out.csv", ""}, "merge-shards files '': expected a file name"},
      {{"export-mjcf", "c.toml", "--ctrl-csv", ""},
       "export-mjcf --ctrl-csv '': expected a file name"},
      {{"plot", "sim.csv", "-o", "figs", "--experiment", ""},
       "plot --experiment '': expected a file name"},
      {{"simulate", "c.toml", "--set", ""}, "simulate --set '': expected a value"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    std::vector<std::string> args = c.args;
    const Ended r = RunArgs(dir, args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(OneErrorLine(r)) << r.err;
    EXPECT_EQ(r.err, "error: " + c.message + ", got an empty argument\n");
    EXPECT_EQ(Snapshot(dir), before);
  }
  // standard output stays empty too
  const auto out = testing::RunCli("simulate c.toml -o ''", dir);
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_TRUE(out.out.empty()) << out.out.size() << " bytes on standard output";
}

// --help and --version into a full device: exit code 2 naming standard output, not 0
TEST(FullStdout, HelpAndVersionIntoAFullDeviceFail) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "skipped: no /dev/full on this system";
  const fs::path dir = TempDir("help_full");
  for (const std::string args : {"--help", "--version", "simulate --help", "fit --help"}) {
    SCOPED_TRACE(args);
    const std::string cmd =
        "cd '" + dir.string() + "' && '" + TCPFINGER_CLI + "' " + args + " > /dev/full 2> err.txt";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_EQ(ReadFile(dir / "err.txt"),
              "error: standard output: write failed (No space left on device)\n");
    // to a device that takes it: exit code 0, as before
    const std::string ok =
        "cd '" + dir.string() + "' && '" + TCPFINGER_CLI + "' " + args + " > /dev/null 2> err.txt";
    EXPECT_EQ(std::system(ok.c_str()), 0);
  }
}

}  // namespace
}  // namespace tcpfinger
