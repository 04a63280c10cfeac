// The config schema: docs/config.md's key tables are the schema's (regenerate them with
// TCPFINGER_UPDATE_DOCS=1 build/tests/test_schema), and every key the schema declares reads,
// writes and resolves the way the schema says.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/params/schema.hpp"

namespace tcpfinger {
namespace {

const std::string kDocs = std::string(TCPFINGER_SOURCE_DIR) + "/docs/config.md";
const std::string kDocsDir = std::string(TCPFINGER_SOURCE_DIR) + "/docs/";

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// the text between <!-- keys:TABLE --> and <!-- /keys --> (npos positions if absent)
std::pair<std::size_t, std::size_t> Section(const std::string& doc, const std::string& table) {
  const std::string open = "<!-- keys:" + table + " -->\n";
  const std::size_t a = doc.find(open);
  if (a == std::string::npos) return {std::string::npos, std::string::npos};
  const std::size_t b = doc.find("<!-- /keys -->", a);
  return {a + open.size(), b};
}

// every table's key table, on its docs page: the run config's in docs/config.md, the analysis
// tables' ([fit], [sweep], [sensitivity], [tune] and their arrays of tables) on their commands'
// pages
TEST(ConfigDocs, KeyTablesAreTheSchemas) {
  std::map<std::string, std::string> pages;
  const bool update = std::getenv("TCPFINGER_UPDATE_DOCS") != nullptr;
  for (const TableDescription& t : DescribeConfig()) {
    if (!pages.count(t.page)) pages[t.page] = ReadFile(kDocsDir + t.page);
    std::string& doc = pages[t.page];
    ASSERT_FALSE(doc.empty()) << "docs/" << t.page;
    const auto [a, b] = Section(doc, t.name);
    ASSERT_NE(a, std::string::npos)
        << "docs/" << t.page << " has no <!-- keys:" << t.name << " --> section";
    ASSERT_NE(b, std::string::npos)
        << "docs/" << t.page << ": the keys:" << t.name << " section is not closed";
    const std::string want = KeyTableMarkdown(t.name);
    if (update) {
      doc.replace(a, b - a, want);
    } else {
      EXPECT_EQ(doc.substr(a, b - a), want)
          << "docs/" << t.page << "'s [" << t.name << "] table differs from the schema; "
          << "regenerate it with TCPFINGER_UPDATE_DOCS=1 build/tests/test_schema";
    }
  }
  if (update)
    for (const auto& [page, doc] : pages) std::ofstream(kDocsDir + page) << doc;
}

// the generated docs cover the analysis tables: each of [fit], [sweep], [sensitivity] and
// [tune] and their arrays of tables, every key with its meaning, on the command's page
TEST(ConfigDocs, TheAnalysisTablesAreDescribed) {
  const std::map<std::string, std::string> want = {{"fit", "fit.md"},
                                                   {"fit.parameters", "fit.md"},
                                                   {"fit.experiment", "fit.md"},
                                                   {"sweep", "analysis.md"},
                                                   {"sweep.parameters", "analysis.md"},
                                                   {"sensitivity", "analysis.md"},
                                                   {"tune", "control.md"},
                                                   {"tune.parameters", "control.md"},
                                                   {"tune.reference", "control.md"}};
  std::map<std::string, const TableDescription*> got;
  const std::vector<TableDescription> all = DescribeConfig();
  for (const auto& t : all) got[t.name] = &t;
  for (const auto& [name, page] : want) {
    ASSERT_TRUE(got.count(name)) << name;
    EXPECT_EQ(got[name]->page, page) << name;
    EXPECT_FALSE(got[name]->keys.empty()) << name;
    for (const auto& k : got[name]->keys) {
      EXPECT_EQ(k.path.rfind(name, 0), 0u) << k.path;
      EXPECT_FALSE(k.settable) << k.path << ": an analysis key is no model parameter";
    }
  }
  // a few keys as the users know them
  auto key = [&](const std::string& table, const std::string& name) -> const KeyDescription* {
    for (const auto& k : got.at(table)->keys)
      if (k.name == name) return &k;
    return nullptr;
  };
  ASSERT_NE(key("fit", "max_iterations"), nullptr);
  EXPECT_EQ(key("fit", "max_iterations")->default_text, "`100`");
  EXPECT_EQ(key("fit", "max_iterations")->range, "in [1, 1000000]");
  ASSERT_NE(key("sweep", "samples"), nullptr);
  EXPECT_EQ(key("sweep", "samples")->applies, "method = random, lhs");
  ASSERT_NE(key("sweep.parameters", "levels"), nullptr);
  EXPECT_EQ(key("sweep.parameters", "levels")->path, "sweep.parameters[i].levels");
  ASSERT_NE(key("sensitivity", "percent"), nullptr);
  EXPECT_EQ(key("sensitivity", "percent")->unit, "%");
  ASSERT_NE(key("tune.reference", "type"), nullptr);  // the [controller.reference] keys
  ASSERT_NE(key("tune", "max_evaluations"), nullptr);
}

TEST(ConfigDocs, EveryKeyHasAMeaningAndAUnit) {
  for (const auto& t : DescribeConfig())
    for (const auto& k : t.keys) {
      EXPECT_FALSE(k.meaning.empty()) << k.path;
      EXPECT_FALSE(k.unit.empty()) << k.path;
      EXPECT_FALSE(k.default_text.empty()) << k.path;
      if (k.settable) {
        EXPECT_NE(k.unit, "-") << k.path << ": a numeric key needs its unit";
      }
    }
}

// every --set path names a key the docs list, and every numeric key the docs list is a path
TEST(Schema, SettablePathsAreTheNumericKeys) {
  std::vector<std::string> numeric;
  for (const auto& t : DescribeConfig())
    for (const auto& k : t.keys)
      if (k.settable) numeric.push_back(k.path);
  const std::vector<std::string> paths = ConfigValuePaths();
  for (const auto& p : numeric)
    EXPECT_NE(std::find(paths.begin(), paths.end(), p), paths.end()) << p;
  for (const auto& p : paths) {
    const std::string base = p.substr(0, p.find('['));
    EXPECT_NE(std::find(numeric.begin(), numeric.end(), base), numeric.end()) << p;
  }
  // a vector key has its elements: finger.lengths[0..2], finger.gravity[0..1]
  EXPECT_NE(std::find(paths.begin(), paths.end(), "finger.lengths[2]"), paths.end());
  EXPECT_NE(std::find(paths.begin(), paths.end(), "finger.gravity[1]"), paths.end());
  EXPECT_EQ(std::find(paths.begin(), paths.end(), "finger.gravity[2]"), paths.end());
}

const char* kBase = R"(
[input]
quantity = "power"
type = "sine"
amplitude = 0.5
offset = 0.6
frequency = 0.2
t0 = 1
[muscle]
model = "thermal"
heat_loss = 0.02
[simulation]
duration = 2
solver = "bdf"
)";

// the run record reads back to the same record, and every numeric value set through its path
// is read back through the record
TEST(Schema, TheRecordReadsBackToItself) {
  Config c = ParseConfig(kBase, "base.toml");
  const std::string record = ToToml(c);
  const Config again = ParseConfig(record, "record.toml");
  EXPECT_EQ(ToToml(again), record);
  for (const std::string& path : ConfigValuePaths()) {
    if (path.find('[') != std::string::npos) continue;
    if (UnusedConfigValue(c, path)) continue;  // a key that does not apply is not written
    Config changed = c;
    const double v = GetConfigValue(changed, path);
    if (!std::isfinite(v)) continue;
    const double nv = v == 0.0 ? 0.125 : v * 1.0625;
    SetConfigValue(changed, path, nv);
    if (FindViolation(changed)) continue;
    const Config back = ParseConfig(ToToml(changed), "record.toml");
    EXPECT_EQ(GetConfigValue(back, path), nv) << path;
  }
}

// each analysis table of the examples as resolved reads back to itself, a value set by path is
// in it, and the run record (ToToml) of the config leaves the analysis tables out
TEST(Schema, EachAnalysisTableReadsBackThroughItsRecord) {
  const std::string ex = std::string(TCPFINGER_SOURCE_DIR) + "/examples/";
  struct Case {
    std::string file, table, path;
  };
  for (const Case& c :
       std::vector<Case>{{"sweep.toml", "sweep", "sweep.samples"},
                         {"sensitivity.toml", "sensitivity", "sensitivity.percent"},
                         {"sensitivity_sobol.toml", "sensitivity", "sensitivity.bootstrap"},
                         {"fit/fit_power.toml", "fit", "fit.max_iterations"},
                         {"control_tune.toml", "tune", "tune.max_evaluations"}}) {
    Config config = LoadConfig(ex + c.file);
    const std::string table = AnalysisTableToml(config, c.table);
    ASSERT_EQ(table.rfind("[" + c.table + "]\n", 0), 0u) << table;
    EXPECT_EQ(ToToml(config).find("[" + c.table), std::string::npos) << c.table;
    const Config back = WithAnalysisTable(ModelOnly(config), c.table, table, ex + c.file);
    EXPECT_EQ(AnalysisTableToml(back, c.table), table) << c.table;
    EXPECT_EQ(AnalysisTableToml(ModelOnly(config), c.table), "") << c.table;
    SetConfigValue(config, c.path, 7);
    EXPECT_EQ(GetConfigValue(config, c.path), 7);
    const std::string key = c.path.substr(c.path.find('.') + 1);
    EXPECT_NE(AnalysisTableToml(config, c.table).find("\n" + key + " = 7\n"), std::string::npos)
        << c.path;
    EXPECT_FALSE(UnusedConfigValue(config, c.path)) << c.path;
    EXPECT_TRUE(UnusedConfigValue(ModelOnly(config), c.path)) << c.path << ": no table";
    // analysis values are no model parameters
    const std::vector<std::string> model = ConfigValuePaths();
    EXPECT_EQ(std::find(model.begin(), model.end(), c.path), model.end()) << c.path;
    EXPECT_TRUE(IsAnalysisPath(c.path));
  }
  EXPECT_FALSE(IsAnalysisPath("finger.stiffness[0]"));
  EXPECT_TRUE(IsAnalysisPath("sweep.parameters[0].min"));
}

// a negative zero keeps its sign through the record (fuzz/fuzz_config found "value = -0.0"
// written as "-0", which TOML reads as the integer 0; tests/data/fuzz/config holds the input)
TEST(Schema, NegativeZeroKeepsItsSignInTheRecord) {
  const Config c = ParseConfig(
      "[input]\ntype = \"constant\"\nvalue = -0.0\n[simulation]\nduration = 0.1\n", "z.toml");
  ASSERT_EQ(c.actuators[0].input.profile.value, 0.0);
  ASSERT_TRUE(std::signbit(c.actuators[0].input.profile.value));
  const std::string record = ToToml(c);
  EXPECT_NE(record.find("value = -0.0\n"), std::string::npos) << record;
  const Config again = ParseConfig(record, "record.toml");
  EXPECT_TRUE(std::signbit(again.actuators[0].input.profile.value));
  EXPECT_EQ(ToToml(again), record);
}

TEST(Schema, EnumNamesHaveOneSpelling) {
  EXPECT_EQ(NamesOf(kSolverNames), (std::vector<std::string>{"rk45", "rk4", "bdf", "rosenbrock"}));
  EXPECT_EQ(*ValueIn(kQuantityNames, "voltage"), Quantity::kVoltage);
  EXPECT_FALSE(ValueIn(kProfileKindNames, "square").has_value());
  EXPECT_STREQ(QuantityName(Quantity::kCurrent), "current");
  EXPECT_STREQ(ProfileKindName(ProfileKind::kPwm), "pwm");
  // the record spells the solver as the schema does
  Config c = ParseConfig(kBase, "base.toml");
  EXPECT_NE(ToToml(c).find("solver = \"bdf\""), std::string::npos);
}

// a key outside its profile type is refused on reading and has no effect for --set, both said
// by the one declaration
TEST(Schema, WhereAKeyAppliesIsOneDeclaration) {
  Config c = ParseConfig(kBase, "base.toml");
  EXPECT_EQ(UnusedConfigValue(c, "input.period"), "input.type = \"sine\" does not read it");
  std::string text = kBase;
  text.replace(text.find("t0 = 1"), 6, "period = 2");
  try {
    ParseConfig(text, "base.toml");
    FAIL() << "a pwm key in a sine profile was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("input.period: does not apply to input type \"sine\""),
              std::string::npos)
        << e.what();
  }
  // the record leaves out what does not apply
  EXPECT_EQ(ToToml(c).find("period"), std::string::npos);
  EXPECT_NE(ToToml(c).find("frequency = 0.2"), std::string::npos);
}

}  // namespace
}  // namespace tcpfinger
