// The run record holds the SHA-256 of the CSV written beside it, so that a CSV and a record of
// different runs (a SIGKILL between their two renames) are told apart when the record is run
// again (docs/output.md, "The run record and its CSV"); and the SHA-256 itself (FIPS 180-4).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "../src/io/sha256.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/results/table.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace tcpfinger;
using namespace tcpfinger::testing;

namespace {

const fs::path kExample = fs::path(TCPFINGER_SOURCE_DIR) / "examples" / "reference_finger_fis.toml";

// the examples of FIPS 180-4 (NIST's "SHA256.pdf" example values) and the million 'a's of its
// long message test
TEST(Sha256, FipsExampleVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklm"
                      "nopqklmnopqrlmnopqrsmnopq"
                      "rstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// fed in pieces of any size, the digest is the one of the whole
TEST(Sha256, IncrementalEqualsWhole) {
  std::string m;
  for (int i = 0; i < 1000; ++i) m += static_cast<char>((i * 37) & 0xff);
  for (std::size_t piece : {1u, 3u, 63u, 64u, 65u, 200u}) {
    Sha256 s;
    for (std::size_t a = 0; a < m.size(); a += piece)
      s.Update(std::string_view(m).substr(a, piece));
    EXPECT_EQ(s.HexDigest(), Sha256Hex(m)) << piece;
  }
}

TEST(RecordHash, RecordedCsvHashReadsOnlyTheHeaderComments) {
  const std::string h(64, 'a');
  EXPECT_EQ(RecordedCsvHash("# written by tcpfinger x\n# csv_sha256 = " + h + "\n\n[finger]\n"), h);
  EXPECT_EQ(RecordedCsvHash("# a\r\n# csv_sha256 = " + h + "\r\n"), h);  // CRLF
  EXPECT_EQ(RecordedCsvHash("# written by tcpfinger x\n\n[finger]\n"), std::nullopt);
  EXPECT_EQ(RecordedCsvHash("[finger]\n# csv_sha256 = " + h + "\n"),
            std::nullopt);  // not in the header
  EXPECT_EQ(RecordedCsvHash("# csv_sha256 = " + h.substr(1) + "\n"), std::nullopt);  // 63 digits
  EXPECT_EQ(RecordedCsvHash("# csv_sha256 = " + std::string(64, 'G') + "\n"), std::nullopt);
  EXPECT_EQ(RecordedCsvHash(""), std::nullopt);
}

// simulate -o OUT.csv: the record's hash is the SHA-256 of the exact bytes of OUT.csv; the record
// still runs as a config and reproduces the CSV without a warning
TEST(RecordHash, SimulateRecordsTheCsvHashAndARerunMatches) {
  const fs::path dir = TempDir("record_hash");
  auto r = RunCli("simulate '" + kExample.string() + "' -o run.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string record = ReadFile(dir / "run.config.toml");
  // independent truth: coreutils' sha256sum of the file on disk
  ASSERT_EQ(std::system(("cd '" + dir.string() + "' && sha256sum run.csv > sum.txt").c_str()), 0);
  const std::string sum = ReadFile(dir / "sum.txt");
  ASSERT_GE(sum.size(), 64u);
  EXPECT_EQ(RecordedCsvHash(record), sum.substr(0, 64));
  EXPECT_EQ(RecordCsvMismatch(dir / "run.config.toml"), std::nullopt);
  r = RunCli("simulate run.config.toml -o again.csv --strict", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(dir / "again.csv"), ReadFile(dir / "run.csv"));
  // batch writes the same records
  WriteFile(dir / "b.toml", ReadFile(kExample));
  r = RunCli("batch b.toml -d out", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(RecordedCsvHash(ReadFile(dir / "out/b.config.toml")),
            Sha256Hex(ReadFile(dir / "out/b.csv")));
}

// what a SIGKILL between the two renames of `simulate other.toml -o run.csv` leaves (the CSV is
// renamed into place first): the new CSV beside the old record. Running the record again says
// that it will not reproduce that CSV; with --strict it is refused (exit 2) before any output.
TEST(RecordHash, AMismatchedPairIsReportedWhenTheRecordRunsAgain) {
  const fs::path dir = TempDir("record_mismatch");
  WriteFile(dir / "short.toml", ReferenceToml("0.5"));
  ASSERT_EQ(RunCli("simulate '" + kExample.string() + "' -o run.csv", dir).exit_code, 0);
  ASSERT_EQ(RunCli("simulate short.toml -o other.csv", dir).exit_code, 0);
  fs::copy_file(dir / "other.csv", dir / "run.csv", fs::copy_options::overwrite_existing);
  const auto mismatch = RecordCsvMismatch(dir / "run.config.toml");
  ASSERT_TRUE(mismatch.has_value());
  EXPECT_NE(mismatch->find("run.csv, is not the one this run record was written with"),
            std::string::npos)
      << *mismatch;
  auto r = RunCli("simulate run.config.toml -o again.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: run.config.toml: the CSV beside it, run.csv, is not the one"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("different runs (a run killed between writing the CSV and its record?): "
                       "running this record "
                       "does not reproduce that CSV"),
            std::string::npos)
      << r.err;
  fs::remove(dir / "again.csv");
  fs::remove(dir / "again.config.toml");
  r = RunCli("simulate run.config.toml -o again.csv --strict", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("error: run.config.toml: the CSV beside it"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(--strict)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "again.csv"));
  r = RunCli("batch run.config.toml -d b --strict", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir / "b"));
  // a report of that CSV would embed the record's config: it says so (the report is made)
  r = RunCli("report run.csv -o r.html --no-figures", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: run.config.toml: the CSV beside it, run.csv, is not the one"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("the report names a config that did not make that CSV"), std::string::npos)
      << r.err;
  // the matching pair: no warning
  r = RunCli("report other.csv -o o.html --no-figures", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  // a changed byte is enough
  std::string csv = ReadFile(dir / "other.csv");
  fs::copy_file(dir / "other.config.toml", dir / "x.config.toml");
  csv[csv.size() - 2] = csv[csv.size() - 2] == '0' ? '1' : '0';
  WriteFile(dir / "x.csv", csv);
  EXPECT_TRUE(RecordCsvMismatch(dir / "x.config.toml").has_value());
}

// no hash, no check: a record of a .mat output (the MAT-file holds its own record), a record of
// an older version, a config that is not a record, a record whose CSV is gone or not a file
TEST(RecordHash, NothingToCompareIsNoWarning) {
  const fs::path dir = TempDir("record_nothing");
  ASSERT_EQ(RunCli("simulate '" + kExample.string() + "' -o run.mat", dir).exit_code, 0);
  EXPECT_EQ(RecordedCsvHash(ReadFile(dir / "run.config.toml")), std::nullopt);
  WriteFile(dir / "run.csv", "t\n0\n");
  EXPECT_EQ(RecordCsvMismatch(dir / "run.config.toml"), std::nullopt);
  ASSERT_EQ(RunCli("simulate '" + kExample.string() + "' -o a.csv", dir).exit_code, 0);
  fs::remove(dir / "a.csv");
  EXPECT_EQ(RecordCsvMismatch(dir / "a.config.toml"), std::nullopt);
  fs::create_directory(dir / "a.csv");
  EXPECT_EQ(RecordCsvMismatch(dir / "a.config.toml"), std::nullopt);
  EXPECT_EQ(RecordCsvMismatch(kExample), std::nullopt);  // not named *.config.toml
  EXPECT_EQ(RecordCsvMismatch(dir / "missing.config.toml"), std::nullopt);
  // an output that is not *.csv: its record names no CSV (REC.csv would be another file)
  ASSERT_EQ(RunCli("simulate '" + kExample.string() + "' -o plain.txt", dir).exit_code, 0);
  EXPECT_EQ(RecordedCsvHash(ReadFile(dir / "plain.config.toml")), std::nullopt);
}

}  // namespace
