// The house (docs/architecture.md): the rooms of include/tcpfinger and src/ and which rooms each
// may include, so data flows one way (parameters -> model -> integration -> results ->
// analysis / export; the visualisation reads only the CSV format), and the include graph of
// the library's own files has no cycle.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
const fs::path kRoot = TCPFINGER_SOURCE_DIR;

// room -> the rooms its files may include (besides itself and the top-level errors.hpp and
// version.hpp)
const std::map<std::string, std::set<std::string>> kAllowed = {
    {"io", {}},
    {"params", {"io"}},
    {"model", {"io", "params"}},
    {"integration", {"io", "params", "model"}},
    {"results", {"io", "params", "model", "integration"}},
    {"analysis", {"io", "params", "model", "integration", "results"}},
    {"export", {"io", "params", "model", "integration", "results"}},
    {"output", {"io"}},  // plots, animation, report: the CSV format only
};

// the room of a library file: include/tcpfinger/<room>/... or src/<room>/... ("" for a file
// at the top, e.g. include/tcpfinger/errors.hpp)
std::string RoomOf(const fs::path& root, const fs::path& file) {
  const fs::path rel = fs::relative(file, root);
  std::vector<std::string> parts;
  for (const auto& p : rel) parts.push_back(p.string());
  const std::size_t at = parts.size() > 0 && parts[0] == "include" ? 2 : 1;
  return parts.size() > at + 1 ? parts[at] : "";
}

std::vector<fs::path> LibraryFiles(const fs::path& root) {
  std::vector<fs::path> out;
  for (const fs::path& dir : {root / "include" / "tcpfinger", root / "src"})
    if (fs::exists(dir))
      for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file() &&
            (e.path().extension() == ".hpp" || e.path().extension() == ".cpp"))
          out.push_back(fs::weakly_canonical(e.path()));
  return out;
}

// the project files a file includes, resolved ("tcpfinger/x/y.hpp" from include/, a quoted
// relative path from the file's folder); the generated version.hpp is left out
std::vector<fs::path> Includes(const fs::path& root, const fs::path& file) {
  static const std::regex re(R"re(^\s*#\s*include\s+"([^"]+)")re");
  std::vector<fs::path> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    const std::string inc = m[1];
    if (inc == "tcpfinger/version.hpp") continue;
    const fs::path p =
        inc.rfind("tcpfinger/", 0) == 0 ? root / "include" / inc : file.parent_path() / inc;
    out.push_back(fs::weakly_canonical(p));
  }
  return out;
}

// every include that goes to a room it may not, and every include cycle, as messages
std::vector<std::string> Violations(const fs::path& root, int* cross_room = nullptr) {
  std::vector<std::string> out;
  std::map<fs::path, std::vector<fs::path>> graph;
  int cross = 0;
  for (const fs::path& f : LibraryFiles(root)) {
    graph[f] = Includes(root, f);
    const std::string room = RoomOf(root, f);
    if (room.empty()) continue;
    if (!kAllowed.count(room)) {
      out.push_back(fs::relative(f, root).string() +
                    ": a room docs/architecture.md does not list: " + room);
      continue;
    }
    for (const fs::path& inc : graph[f]) {
      const std::string to = RoomOf(root, inc);
      if (!fs::exists(inc))
        out.push_back(fs::relative(f, root).string() + " includes a missing " + inc.string());
      if (to == room || to.empty()) continue;
      ++cross;
      if (!kAllowed.at(room).count(to))
        out.push_back(fs::relative(f, root).string() + " (room " + room + ") includes " +
                      fs::relative(inc, root).string() + " (room " + to + ")");
    }
  }
  std::map<fs::path, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<fs::path> stack;
  std::function<void(const fs::path&)> visit = [&](const fs::path& f) {
    state[f] = 1;
    stack.push_back(f);
    for (const fs::path& g : graph[f]) {
      if (state[g] == 1) {
        std::string cycle = "include cycle: ";
        for (auto it = std::find(stack.begin(), stack.end(), g); it != stack.end(); ++it)
          cycle += fs::relative(*it, root).string() + " -> ";
        out.push_back(cycle + fs::relative(g, root).string());
      } else if (state[g] == 0) {
        visit(g);
      }
    }
    stack.pop_back();
    state[f] = 2;
  };
  for (const auto& [f, _] : graph)
    if (state[f] == 0) visit(f);
  if (cross_room) *cross_room = cross;
  return out;
}

TEST(Architecture, NoRoomIncludesAHigherOneAndNoIncludeCycle) {
  int cross = 0;
  for (const std::string& v : Violations(kRoot, &cross)) ADD_FAILURE() << v;
  EXPECT_GT(cross, 30);  // the scan did find the includes between rooms
}

// negative controls: a small tree with a forbidden include and a cycle is caught
TEST(Architecture, TheCheckerFindsAForbiddenIncludeAndACycle) {
  const fs::path root =
      fs::temp_directory_path() / ("tcpfinger_arch_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "include" / "tcpfinger" / "model");
  fs::create_directories(root / "include" / "tcpfinger" / "integration");
  fs::create_directories(root / "src" / "output");
  std::ofstream(root / "include" / "tcpfinger" / "model" / "a.hpp")
      << "#include \"tcpfinger/integration/b.hpp\"\n";
  std::ofstream(root / "include" / "tcpfinger" / "integration" / "b.hpp")
      << "#include \"tcpfinger/model/a.hpp\"\n";
  std::ofstream(root / "src" / "output" / "c.cpp") << "#include \"tcpfinger/model/a.hpp\"\n";
  const std::vector<std::string> v = Violations(root);
  fs::remove_all(root);
  auto has = [&](const std::string& text) {
    return std::any_of(v.begin(), v.end(),
                       [&](const std::string& s) { return s.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has(
      "include/tcpfinger/model/a.hpp (room model) includes include/tcpfinger/integration/b.hpp"));
  EXPECT_TRUE(has("src/output/c.cpp (room output) includes"));
  EXPECT_TRUE(has("include cycle: "));
  EXPECT_FALSE(
      has("integration/b.hpp (room integration) includes"));  // allowed: integration -> model
}

// every include of a private header of params (src/params/*.hpp: the schema engine, the TOML
// reader) by a file outside src/params, in any of the project's C++ files (the library, the
// CLI, Python, tests, fuzzers, benchmarks), as messages
std::vector<std::string> PrivateParamsIncludes(const fs::path& root) {
  const fs::path params = fs::weakly_canonical(root / "src" / "params");
  auto inside = [&](const fs::path& p) {
    const auto rel = fs::relative(p, params);
    return !rel.empty() && *rel.begin() != "..";
  };
  std::vector<std::string> out;
  for (const char* top : {"include", "src", "apps", "python", "tests", "fuzz", "bench"}) {
    const fs::path start = root / top;
    if (!fs::exists(start)) continue;
    for (const auto& e : fs::recursive_directory_iterator(start)) {
      const fs::path f = fs::weakly_canonical(e.path());
      if (!e.is_regular_file() || (f.extension() != ".hpp" && f.extension() != ".cpp") || inside(f))
        continue;
      for (const fs::path& inc : Includes(root, f))
        if (inside(inc))
          out.push_back(fs::relative(f, root).string() + " includes params' private " +
                        fs::relative(inc, root).string());
    }
  }
  return out;
}

// the analysis tables are in the config schema, which analysis reaches through params' public
// headers (tcpfinger/params/config.hpp): nothing outside params includes its private headers
TEST(Architecture, NoFileOutsideParamsIncludesItsPrivateHeaders) {
  for (const std::string& v : PrivateParamsIncludes(kRoot)) ADD_FAILURE() << v;
  // negative control: an analysis file and a test that include the TOML reader are caught
  const fs::path root =
      fs::temp_directory_path() / ("tcpfinger_private_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "src" / "params");
  fs::create_directories(root / "src" / "analysis");
  fs::create_directories(root / "tests");
  std::ofstream(root / "src" / "params" / "toml_reader.hpp") << "#pragma once\n";
  std::ofstream(root / "src" / "params" / "config.cpp") << "#include \"toml_reader.hpp\"\n";
  std::ofstream(root / "src" / "analysis" / "fit.cpp")
      << "#include \"../params/toml_reader.hpp\"\n";
  std::ofstream(root / "tests" / "t.cpp") << "#include \"../src/params/toml_reader.hpp\"\n";
  const std::vector<std::string> v = PrivateParamsIncludes(root);
  fs::remove_all(root);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_NE(v[0].find("includes params' private src/params/toml_reader.hpp"), std::string::npos)
      << v[0];
  const bool both =
      (v[0].find("src/analysis/fit.cpp") == 0 || v[1].find("src/analysis/fit.cpp") == 0) &&
      (v[0].find("tests/t.cpp") == 0 || v[1].find("tests/t.cpp") == 0);
  EXPECT_TRUE(both) << v[0] << "; " << v[1];
}

// the project's files stand alone: none cites the development notes outside the repository
// (the folder beside it that holds the seed paper and research notes), which users never see
TEST(Architecture, NoFileCitesTheNotesOutsideTheRepository) {
  const std::string folder =
      std::string("sha") + "red/";  // not spelt whole: this file would cite it
  const std::vector<std::string> needles{folder + "docs", folder + "seed", folder + "data",
                                         "../" + folder};
  std::vector<std::string> found;
  std::size_t files = 0;
  for (const char* top : {"README.md", "apps", "bench", "docs", "examples", "fuzz", "include",
                          "python", "scripts", "src", "tests", ".ci", "cmake", "CMakeLists.txt"}) {
    const fs::path start = kRoot / top;
    if (!fs::exists(start)) continue;
    std::vector<fs::path> paths;
    if (fs::is_regular_file(start))
      paths.push_back(start);
    else
      for (const auto& e : fs::recursive_directory_iterator(start))
        if (e.is_regular_file()) paths.push_back(e.path());
    for (const fs::path& f : paths) {
      std::ifstream in(f, std::ios::binary);
      std::ostringstream ss;
      ss << in.rdbuf();
      const std::string text = ss.str();
      ++files;
      std::size_t line = 1, at = 0;
      for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '\n') ++line, at = i + 1;
        for (const auto& n : needles)
          if (text.compare(i, n.size(), n) == 0)
            found.push_back(fs::relative(f, kRoot).string() + ":" + std::to_string(line) + ": " +
                            text.substr(at, std::min<std::size_t>(100, text.find('\n', at) - at)));
      }
    }
  }
  EXPECT_GT(files, 100u);
  EXPECT_TRUE(found.empty()) << found.size() << " citations, first: " << found.front();
}

// Enum names are spelled once, in include/tcpfinger/params/names.hpp (docs/architecture.md):
// no other C++ file of the library, the CLI, the Python module, the fuzz targets or the
// benchmarks holds a string literal that is a name of one of its tables, whole ("rk45") or
// quoted ("\"rk45\""); code that needs a name asks names.hpp (SolverName, NameIn, ValueIn,
// NamesOf). Not counted: comments; raw strings (docstrings); a literal that is a key or
// argument name (Member("step", ...), py::arg("force"), .def("step", ...)); a name quoted
// inside a longer message; the output room (it reads only CSVs and may not include params);
// and the measure names (q1, tip_x, F, ...: they are the output columns' names, declared with
// the columns in src/results/columns.cpp).
struct NameUse {
  std::string where;  // file:line
  std::string name;
};

std::string ReadText(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The installed headers are the API (docs/architecture.md, "The public API"): CMake installs
// include/tcpfinger whole, src/ not at all, so an installed header that includes a file outside
// include/tcpfinger (a private header of src/) does not compile from the installed package; and
// an installed header's own dependencies are the standard library and Eigen only (the
// dependencies tcpfinger::core passes to its users). tests/package_consumer compiles every
// installed header from the install tree.
std::vector<std::string> InstalledHeaderViolations(const fs::path& root) {
  const fs::path api = fs::weakly_canonical(root / "include" / "tcpfinger");
  auto inside = [&](const fs::path& p) {
    const auto rel = fs::relative(p, api);
    return !rel.empty() && *rel.begin() != "..";
  };
  static const std::regex angle(R"re(^\s*#\s*include\s+<([^>]+)>)re");
  std::vector<std::string> out;
  if (!fs::exists(api)) return out;
  for (const auto& e : fs::recursive_directory_iterator(api)) {
    const fs::path f = fs::weakly_canonical(e.path());
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(f, root).generic_string();
    if (f.extension() != ".hpp") {
      out.push_back(rel + ": installed, and not a header");
      continue;
    }
    for (const fs::path& inc : Includes(root, f))
      if (!inside(inc))
        out.push_back(rel + " includes " + fs::relative(inc, root).generic_string() +
                      ", which is not installed");
    std::ifstream in(f);
    std::string line;
    while (std::getline(in, line)) {
      std::smatch m;
      if (!std::regex_search(line, m, angle)) continue;
      const std::string h = m[1];
      const bool standard = h.find('/') == std::string::npos && h.find('.') == std::string::npos;
      if (!standard && h.rfind("Eigen/", 0) != 0 && h != "sys/types.h")
        out.push_back(rel + " includes <" + h + ">: not the standard library or Eigen");
    }
  }
  return out;
}

TEST(Architecture, InstalledHeadersIncludeOnlyInstalledHeadersAndEigen) {
  for (const std::string& v : InstalledHeaderViolations(kRoot)) ADD_FAILURE() << v;
  // the internals issue 27 named, and the private helpers of io and output, live in src/, not
  // in the installed headers
  const std::vector<std::string> internals{"namespace tcpfinger::rosenbrock",
                                           "ResolveHardStops(",
                                           "ContactCandidates(",
                                           "PidSample(",
                                           "SimulateSensitivities(",
                                           "class ScratchFile {",
                                           "class Sha256",
                                           "JsonString(",
                                           "XmlEscape(const",
                                           "FindTool(",
                                           "WriteAll(int",
                                           "TestPause("};
  std::size_t headers = 0;
  for (const auto& e : fs::recursive_directory_iterator(kRoot / "include" / "tcpfinger")) {
    if (!e.is_regular_file()) continue;
    ++headers;
    const std::string text = ReadText(e.path());
    for (const std::string& name : internals)
      EXPECT_EQ(text.find(name), std::string::npos)
          << fs::relative(e.path(), kRoot) << " declares the internal " << name;
  }
  EXPECT_GT(headers, 30u);
  // and they are there, in src/'s private headers (the check above looks for what exists)
  for (const std::string& name : internals) {
    bool found = false;
    for (const auto& e : fs::recursive_directory_iterator(kRoot / "src"))
      found = found || (e.path().extension() == ".hpp" &&
                        ReadText(e.path()).find(name) != std::string::npos);
    EXPECT_TRUE(found) << name << " is declared in no private header of src/";
  }
  // negative control: a public header that includes a private one, one that includes toml++ and
  // a source file in include/ are caught; a header that includes a public one and Eigen is not
  const fs::path root = tcpfinger::testing::TempDir("installed");
  fs::create_directories(root / "include" / "tcpfinger" / "model");
  fs::create_directories(root / "src" / "model");
  std::ofstream(root / "src" / "model" / "limits.hpp") << "#pragma once\n";
  std::ofstream(root / "include" / "tcpfinger" / "model" / "a.hpp")
      << "#include <vector>\n#include <Eigen/Core>\n#include \"tcpfinger/model/b.hpp\"\n";
  std::ofstream(root / "include" / "tcpfinger" / "model" / "b.hpp")
      << "#include \"../../../src/model/limits.hpp\"\n";
  std::ofstream(root / "include" / "tcpfinger" / "model" / "c.hpp")
      << "#include <toml++/toml.hpp>\n";
  std::ofstream(root / "include" / "tcpfinger" / "model" / "d.cpp") << "\n";
  std::vector<std::string> v = InstalledHeaderViolations(root);
  std::sort(v.begin(), v.end());
  EXPECT_EQ(v, (std::vector<std::string>{
                   "include/tcpfinger/model/b.hpp includes src/model/limits.hpp, which is not "
                   "installed",
                   "include/tcpfinger/model/c.hpp includes <toml++/toml.hpp>: not the standard "
                   "library or Eigen",
                   "include/tcpfinger/model/d.cpp: installed, and not a header"}));
}

// the names of names.hpp's tables (kMeasureNames left out, see above)
std::set<std::string> EnumNames(const fs::path& names_hpp) {
  const std::string text = ReadText(names_hpp);
  static const std::regex table(R"re(NamedValue<\w+>\s+(k\w+Names)\[\]\s*=\s*\{([^;]*)\};)re");
  static const std::regex entry(R"re(\{\s*\w+::k\w+\s*,\s*"([^"]+)"\s*\})re");
  std::set<std::string> out;
  for (std::sregex_iterator t(text.begin(), text.end(), table), end; t != end; ++t) {
    if ((*t)[1] == "kMeasureNames") continue;
    const std::string body = (*t)[2];
    for (std::sregex_iterator e(body.begin(), body.end(), entry); e != end; ++e)
      out.insert((*e)[1]);
  }
  return out;
}

// the string literals of a C++ file that spell a name of `names` (comments and raw strings
// skipped), with the code before them on their line
std::vector<NameUse> NameLiterals(const fs::path& root, const fs::path& file,
                                  const std::set<std::string>& names) {
  static const std::regex key_context(R"re((py::arg|\.def\w*|Member)\s*\(\s*$)re");
  const std::string s = ReadText(file);
  std::vector<NameUse> out;
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '/') {
      i = s.find('\n', i);
      if (i == std::string::npos) break;
      --i;
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
      const std::size_t e = s.find("*/", i + 2);
      for (std::size_t k = i; k < std::min(e, s.size()); ++k)
        if (s[k] == '\n') ++line, line_start = k + 1;
      i = e == std::string::npos ? s.size() : e + 1;
    } else if (c == 'R' && i + 1 < s.size() && s[i + 1] == '"' &&
               (i == 0 ||
                !(std::isalnum(static_cast<unsigned char>(s[i - 1])) || s[i - 1] == '_'))) {
      const std::size_t open = s.find('(', i);
      // built by appends: GCC 12's -Wrestrict misjudges ")" + substr + "\"" here when inlined
      std::string close = ")";
      close.append(s, i + 2, open - i - 2);
      close += '"';
      const std::size_t e = s.find(close, open);
      for (std::size_t k = i; k < std::min(e, s.size()); ++k)
        if (s[k] == '\n') ++line, line_start = k + 1;
      i = e == std::string::npos ? s.size() : e + close.size() - 1;
    } else if (c == '\'') {
      std::size_t k = i + 1;
      while (k < s.size() && s[k] != '\'' && s[k] != '\n') k += s[k] == '\\' ? 2 : 1;
      i = k;
    } else if (c == '"') {
      std::size_t k = i + 1;
      while (k < s.size() && s[k] != '"' && s[k] != '\n') k += s[k] == '\\' ? 2 : 1;
      std::string body = s.substr(i + 1, k - i - 1);
      if (body.size() > 4 && body.rfind("\\\"", 0) == 0 &&
          body.compare(body.size() - 2, 2, "\\\"") == 0)
        body = body.substr(2, body.size() - 4);
      std::string before = s.substr(line_start, i - line_start);
      // a literal alone at the start of its line (clang-format's break after "(") belongs to
      // the call the line before opened
      if (before.find_first_not_of(" \t") == std::string::npos && line_start > 0) {
        const std::size_t prev = s.rfind('\n', line_start - 2);
        before = s.substr(prev == std::string::npos ? 0 : prev + 1,
                          line_start - 1 - (prev == std::string::npos ? 0 : prev + 1));
      }
      if (names.count(body) && !std::regex_search(before, key_context))
        out.push_back({fs::relative(file, root).string() + ":" + std::to_string(line), body});
      i = k;
    }
  }
  return out;
}

std::vector<NameUse> NamesSpelledOutsideNamesHpp(const fs::path& root) {
  const fs::path names_hpp = root / "include" / "tcpfinger" / "params" / "names.hpp";
  const std::set<std::string> names = EnumNames(names_hpp);
  std::vector<NameUse> out;
  for (const char* top : {"src", "include", "apps", "python/src", "fuzz", "bench"}) {
    const fs::path start = root / top;
    if (!fs::exists(start)) continue;
    for (const auto& e : fs::recursive_directory_iterator(start)) {
      const fs::path& f = e.path();
      if (!e.is_regular_file() || (f.extension() != ".cpp" && f.extension() != ".hpp")) continue;
      if (fs::equivalent(f, names_hpp)) continue;
      const std::string rel = fs::relative(f, root).generic_string();
      if (rel.rfind("src/output/", 0) == 0 || rel.rfind("include/tcpfinger/output/", 0) == 0)
        continue;
      for (NameUse& u : NameLiterals(root, f, names)) out.push_back(std::move(u));
    }
  }
  return out;
}

TEST(Architecture, EnumNamesAreSpelledOnlyInNamesHpp) {
  const std::set<std::string> names =
      EnumNames(kRoot / "include" / "tcpfinger" / "params" / "names.hpp");
  // the scan read the tables: every solver, muscle model and profile type
  for (const char* n : {"rk45", "rosenbrock", "thermal", "transfer_function", "chirp", "circle"})
    EXPECT_TRUE(names.count(n)) << n;
  EXPECT_FALSE(names.count("tip_x"));  // a measure: a column's name
  for (const NameUse& u : NamesSpelledOutsideNamesHpp(kRoot))
    ADD_FAILURE() << u.where << ": \"" << u.name
                  << "\" spelled outside include/tcpfinger/params/names.hpp (use its tables)";
}

// negative control: a small tree that spells names in code is caught, and the uses that are not
// code spellings are not
TEST(Architecture, TheNameCheckFindsANameSpelledInCode) {
  const fs::path root = tcpfinger::testing::TempDir("names");
  fs::create_directories(root / "include" / "tcpfinger" / "params");
  fs::copy_file(kRoot / "include" / "tcpfinger" / "params" / "names.hpp",
                root / "include" / "tcpfinger" / "params" / "names.hpp");
  fs::create_directories(root / "src" / "integration");
  fs::create_directories(root / "src" / "output");
  fs::create_directories(root / "python" / "src");
  std::ofstream(root / "src" / "integration" / "a.cpp")
      << "// \"bdf\" in a comment\n"
         "/* \"rk4\" in a block\n comment */\n"
         "const char* name() const { return \"rk45\"; }\n"
         "auto doc = R\"doc(\"rosenbrock\")doc\";\n"
         "std::string m = \"finger.model = \\\"paper\\\" is the seed's\";\n"
         "std::string q = \"\\\"transfer_function\\\"\";\n"
         "char c = '\"'; const char* d = \"step x\";\n";
  std::ofstream(root / "python" / "src" / "b.cpp")
      << "m.def(\"step\", &Step, py::arg(\"force\"));\nMember(\"step\", 1);\n"
         "if (solver == \"bdf\") {}\n"
         ".def(\n    \"step\", &Step)\nf(x,\n  \"rk4\");\n";
  std::ofstream(root / "src" / "output" / "c.cpp") << "label = \"force\";\n";
  const std::vector<NameUse> v = NamesSpelledOutsideNamesHpp(root);
  std::vector<std::string> got;
  for (const NameUse& u : v) got.push_back(u.where + " " + u.name);
  EXPECT_EQ(got, (std::vector<std::string>{"src/integration/a.cpp:4 rk45",
                                           "src/integration/a.cpp:7 transfer_function",
                                           "python/src/b.cpp:3 bdf", "python/src/b.cpp:7 rk4"}));
}

// one command, one file (docs/architecture.md, "A command"): every subcommand main.cpp registers
// (cli::Add<Name>) is defined in apps/tcpfinger/cmd_<name>.cpp, which registers that command and
// no other; what two commands share lives in a file that is not a cmd_*.cpp
TEST(Architecture, EveryCommandHasAFileOfItsOwn) {
  const fs::path apps = kRoot / "apps" / "tcpfinger";
  const std::string main_cpp = ReadText(apps / "main.cpp");
  static const std::regex add(R"re(cli::Add(\w+)\(app, action\))re");
  static const std::regex registers(
      R"re((?:add_subcommand|AddPlanCommand)\(\s*(?:app,\s*)?"([a-z0-9-]+)")re");
  std::vector<std::string> commands;
  for (std::sregex_iterator m(main_cpp.begin(), main_cpp.end(), add), end; m != end; ++m) {
    const std::string name = (*m)[1];  // ExportMjcf -> export_mjcf
    std::string file;
    for (char c : name) {
      if (std::isupper(static_cast<unsigned char>(c)) && !file.empty()) file += '_';
      file += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    commands.push_back(file);
    const fs::path f = apps / ("cmd_" + file + ".cpp");
    ASSERT_TRUE(fs::exists(f)) << "cli::Add" << name << ": no " << fs::relative(f, kRoot);
    const std::string text = ReadText(f);
    EXPECT_NE(text.find("void Add" + name + "(CLI::App& app, Action& action)"), std::string::npos)
        << fs::relative(f, kRoot) << " does not define Add" << name;
    std::vector<std::string> registered;
    for (std::sregex_iterator r(text.begin(), text.end(), registers); r != end; ++r)
      registered.push_back((*r)[1]);
    std::string dashed = file;
    std::replace(dashed.begin(), dashed.end(), '_', '-');
    EXPECT_EQ(registered, std::vector<std::string>{dashed}) << fs::relative(f, kRoot);
  }
  EXPECT_GE(commands.size(), 15u);
  // and no other file registers a command (nor is a cmd_*.cpp of no command)
  for (const auto& e : fs::directory_iterator(apps)) {
    const std::string file = e.path().filename().string();
    if (e.path().extension() != ".cpp") continue;
    const bool is_cmd = file.rfind("cmd_", 0) == 0;
    if (is_cmd) {
      const std::string name = file.substr(4, file.size() - 8);
      EXPECT_NE(std::find(commands.begin(), commands.end(), name), commands.end())
          << file << ": a cmd_*.cpp file of no command main.cpp registers";
    } else {
      const std::string text = ReadText(e.path());
      EXPECT_FALSE(std::regex_search(text, registers)) << file << " registers a command";
    }
  }
}

}  // namespace
