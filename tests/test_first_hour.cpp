// The mistakes a person makes in the first hour (tests/data/first_hour): values in the wrong
// unit run with a warning naming the key, the value and the likely mistake, and --strict makes
// each an error (exit code 2, no output); typos name the closest valid name.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;

const fs::path kFirstHour = fs::path(TCPFINGER_SOURCE_DIR) / "tests/data/first_hour";

// the text after "# <tag>: " on the file's first lines
std::string Tagged(const fs::path& file, const std::string& tag) {
  const std::string text = ReadFile(file), t = "# " + tag + ": ";
  const auto p = text.find(t);
  if (p == std::string::npos) return {};
  return text.substr(p + t.size(), text.find('\n', p) - p - t.size());
}

std::vector<fs::path> Cases() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kFirstHour))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(FirstHour, EachMistakeIsNamedAndStrictRefusesIt) {
  const fs::path dir = TempDir("first_hour");
  int warned = 0, refused = 0;
  for (const fs::path& f : Cases()) {
    SCOPED_TRACE(f.filename().string());
    const std::string warn = Tagged(f, "warn"), error = Tagged(f, "error");
    ASSERT_NE(warn.empty(), error.empty()) << "each case has one '# warn:' or '# error:' line";
    const fs::path out = dir / (f.stem().string() + ".csv");
    // without --strict: a warning runs, an error does not
    auto r = RunCli("simulate '" + f.string() + "' -o '" + out.string() + "'", dir);
    if (!warn.empty()) {
      EXPECT_EQ(r.exit_code, 0) << r.err;
      EXPECT_NE(r.err.find("warning: " + f.string() + ": " + warn + "\n"), std::string::npos)
          << "expected the warning '" << warn << "' in:\n" << r.err;
      EXPECT_TRUE(fs::exists(out));
      ++warned;
    } else {
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_NE(r.err.find(error), std::string::npos) << "expected '" << error << "' in: " << r.err;
    }
    fs::remove(out);
    // with --strict: exit code 2, one line with the same words, no output
    r = RunCli("simulate --strict '" + f.string() + "' -o '" + out.string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(warn.empty() ? error : warn + " (--strict)"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    ++refused;
  }
  EXPECT_GE(warned, 7);
  EXPECT_EQ(refused, static_cast<int>(Cases().size()));
}

// the bundled examples are plausible: no warning
TEST(FirstHour, TheExamplesRaiseNoWarning) {
  for (const char* name : {"reference_finger_fis.toml", "power_0.5W.toml", "power_1.0W.toml", "power_1.5W.toml",
                           "sweep.toml", "sensitivity.toml", "fit/truth.toml", "fit/fit_power.toml"}) {
    const Config c = LoadConfig(fs::path(TCPFINGER_SOURCE_DIR) / "examples" / name);
    EXPECT_TRUE(PlausibilityWarnings(c).empty()) << name << ": " << PlausibilityWarnings(c).front();
  }
}

// a default that follows from a wrong value is not blamed: only the keys given are checked
TEST(FirstHour, OnlyTheKeysGivenAreBlamed) {
  const Config c = LoadConfig(kFirstHour / "lengths_in_mm.toml");
  const std::vector<std::string> w = PlausibilityWarnings(c);
  ASSERT_EQ(w.size(), 1u);  // not finger.com (lengths / 2) nor finger.inertias (m l^2 / 12)
  EXPECT_EQ(w[0].rfind("finger.lengths: ", 0), 0u);
  // a config built in code has every key checked
  Config code;
  code.finger.com = {25, 15, 11};
  EXPECT_EQ(PlausibilityWarnings(code).size(), 1u);
}

// --set values are checked too
TEST(FirstHour, ASetInTheWrongUnitIsNamed) {
  const fs::path dir = TempDir("first_hour_set");
  const auto r = RunCli("simulate '" + (kFirstHour / "../../../examples/reference_finger_fis.toml").string() +
                            "' --set tendon.offset=4.5 --set simulation.duration=0.01 -o x.csv",
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("tendon.offset: 4.5 m is outside the plausible range [0.0002, 0.03] m; mm? use 0.0045"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace tcpfinger
