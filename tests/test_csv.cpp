// The CSV reader every command uses, on the dialects lab files come in (docs/output.md, "CSV
// files that are read"): ',' ';' or tab separated, decimal commas, units in the header, CR-only
// line ends; what it cannot read is refused naming the dialect it found and what to do. And
// compare's column mapping on such a file, and messages that quote a bad value shortened.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "../src/io/json.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

// the InputError message of `f`, or "" if it does not throw one
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvDialects, SemicolonSeparatedWithDecimalCommasAndUnitsInTheHeader) {
  const CsvTable t = CsvTable::Parse("time [s];q1 (deg);F\n0;0,5;1\n0,25;-1,5e-1;2,0\n", "lab.csv");
  EXPECT_EQ(t.delimiter(), ';');
  EXPECT_EQ(t.Dialect(), "semicolon-separated");
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"time", "q1", "F"}));
  EXPECT_EQ(t.header(), (std::vector<std::string>{"time [s]", "q1 (deg)", "F"}));
  EXPECT_EQ(t.Unit("time"), "s");
  EXPECT_EQ(t.Unit("q1"), "deg");
  EXPECT_EQ(t.Unit("F"), "");
  EXPECT_TRUE(t.Has("time [s]"));  // as written, too
  EXPECT_EQ(t.Times("time"), (std::vector<double>{0.0, 0.25}));
  EXPECT_EQ(t.Numbers("q1"), (std::vector<double>{0.5, -0.15}));
  EXPECT_EQ(t.Numbers("F"), (std::vector<double>{1.0, 2.0}));
}

TEST(CsvDialects, TabSeparatedWithDecimalCommasAndAnEmptyLastField) {
  const CsvTable t = CsvTable::Parse("t\tq1\tnote\n0\t0,5\t\n1\t1.5\tx\n", "lab.tsv");
  EXPECT_EQ(t.Dialect(), "tab-separated");
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"t", "q1", "note"}));
  EXPECT_EQ(t.Numbers("q1"), (std::vector<double>{0.5, 1.5}));
  EXPECT_EQ(t.rows(), 2u);
}

TEST(CsvDialects, CommaSeparatedKeepsBracketsThatArePartOfAName) {
  const CsvTable t = CsvTable::Parse("run,finger.stiffness[0],q1 [rad]\n0,0.01,0.2\n", "sweep.csv");
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"run", "finger.stiffness[0]", "q1"}));
  EXPECT_EQ(t.Unit("q1"), "rad");
  EXPECT_EQ(t.Numbers("finger.stiffness[0]"), (std::vector<double>{0.01}));
}

TEST(CsvDialects, LineEndsLfCrlfAndCrOnlyReadAlike) {
  for (const std::string end : {"\n", "\r\n", "\r"}) {
    SCOPED_TRACE(end == "\r" ? "CR" : end == "\n" ? "LF" : "CRLF");
    const CsvTable t =
        CsvTable::Parse("t,F" + end + "0,0" + end + "0.5,1" + end + end + "1,2" + end, "ends.csv");
    EXPECT_EQ(t.Numbers("F"), (std::vector<double>{0.0, 1.0, 2.0}));
    EXPECT_EQ(t.LineOf(2), 5);
  }
}

TEST(CsvDialects, WhatCannotBeReadIsRefusedNamingTheDialectAndWhatToDo) {
  // decimal commas in a comma-separated file: the fields do not add up
  std::string e = ErrorOf([] { CsvTable::Parse("t,q1\n0,0\n0,5,1,5\n", "comma.csv"); });
  EXPECT_NE(e.find("comma.csv:3: expected 2 fields as in the header, got 4: decimal commas in a "
                   "comma-separated file? "
                   "Save it with ';' or tab as the field separator"),
            std::string::npos)
      << e;
  // a quoted decimal comma in a comma-separated file is not read either
  e = ErrorOf([] { CsvTable::Parse("t,q1\n0,\"0,5\"\n", "quoted.csv").Numbers("q1"); });
  EXPECT_NE(e.find("quoted.csv:2: column 'q1': expected a finite number, got '0,5': a decimal "
                   "comma is read only in a "
                   "file separated by ';' or tabs"),
            std::string::npos)
      << e;
  // a row in another dialect than the header
  e = ErrorOf([] { CsvTable::Parse("t,q1\n0;1\n", "mixed.csv"); });
  EXPECT_NE(e.find("mixed.csv:2: expected 2 fields as in the header, got 1: the header is "
                   "comma-separated but this line "
                   "is semicolon-separated"),
            std::string::npos)
      << e;
  // thousands separators
  e = ErrorOf([] { CsvTable::Parse("t;q1\n0;1.234,5\n", "thousands.csv").Numbers("q1"); });
  EXPECT_NE(e.find("got '1.234,5' (one decimal comma or point, no thousands separators)"),
            std::string::npos)
      << e;
  // two columns that differ only in their units
  e = ErrorOf([] { CsvTable::Parse("t [s],t (ms)\n0,0\n", "twice.csv"); });
  EXPECT_NE(e.find("twice.csv:1: header: column 't' appears twice"), std::string::npos) << e;
}

// a quote left open on its line was read as if it were closed there (`t,"F` as the column F,
// `0.1,"1` as 1): refused naming the file, line and field (issue 26); closed quotes still read
TEST(CsvDialects, AnUnclosedQuoteIsRefusedNamingTheLineAndField) {
  std::string e = ErrorOf([] { CsvTable::Parse("t,\"F\n0,1\n", "head.csv"); });
  EXPECT_EQ(e,
            "head.csv:1: header: field 2 opens a quote (\") that is not closed on its line: "
            "expected a quoted field to end with a quote (a field cannot span lines)");
  e = ErrorOf([] { CsvTable::Parse("t,F\n0,0\n0.1,\"1\n", "row.csv"); });
  EXPECT_EQ(e.rfind("row.csv:3: field 2 opens a quote (\") that is not closed on its line", 0), 0u)
      << e;
  e = ErrorOf([] { CsvTable::Parse("# c\nt;F\n\n\"0;1\n", "semi.csv"); });
  EXPECT_EQ(e.rfind("semi.csv:4: field 1 opens a quote", 0), 0u) << e;
  // a line break inside quotes: the first line's quote is open
  e = ErrorOf([] { CsvTable::Parse("t,note\n0,\"a\nb\"\n", "span.csv"); });
  EXPECT_EQ(e.rfind("span.csv:2: field 2 opens a quote", 0), 0u) << e;
  const CsvTable t = CsvTable::Parse("\"t\",\"F, in N\"\n0,\" 1.5 \"\n", "ok.csv");
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"t", "F, in N"}));
  EXPECT_EQ(t.Numbers("F, in N"), std::vector<double>{1.5});
  EXPECT_EQ(t.Row(0), (std::vector<std::string>{"0", "1.5"}));
  EXPECT_EQ(t.Field(0, 1), "1.5");
}

// bytes the program holds on the heap (every arena, and the blocks malloc maps of their own)
std::size_t HeapInUse() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

// A table of many short rows holds little more than the file's own bytes (issue 26: a 139 MB
// CSV took 1.5 GB, each field a string of its own in a vector per row, about 100 bytes for a
// row `t,q1`): besides the text, at most 32 bytes a row of two fields (4 bytes of offset a
// field and 4 for the row's line, vectors grown at most 2x). The numbers read back exactly.
TEST(CsvMemory, ATableOfShortRowsHoldsLittleMoreThanItsText) {
  constexpr std::size_t kRows = 200000;
  std::string text = "t,q1\n";
  for (std::size_t i = 0; i < kRows; ++i) text += fmt::format("{},{}\n", i, i % 7);
  const std::size_t before = HeapInUse();
  std::size_t held = 0;
  {
    const CsvTable t = CsvTable::Parse(std::move(text), "short.csv");
    held = HeapInUse() - before;
    ASSERT_EQ(t.rows(), kRows);
    const std::vector<double> q = t.Numbers("q1"), time = t.Numbers("t");
    for (std::size_t i = 0; i < kRows; i += 9973) {
      EXPECT_EQ(time[i], static_cast<double>(i));
      EXPECT_EQ(q[i], static_cast<double>(i % 7));
    }
  }
  EXPECT_LE(held, 32 * kRows) << held / kRows << " bytes a row besides the text";
}

TEST(CsvDialects, UnderflowOverflowAndHugeCellsGetOneShortClearLine) {
  std::string e = ErrorOf([] { CsvTable::Parse("t,F\n0,1e-400\n", "u.csv").Numbers("F"); });
  EXPECT_EQ(e,
            "u.csv:2: column 'F': expected a finite number, got '1e-400', which is below the "
            "smallest double (about "
            "4.9e-324): write 0 if zero is meant");
  e = ErrorOf([] { CsvTable::Parse("t,F\n0,-1e400\n", "o.csv").Numbers("F"); });
  EXPECT_NE(e.find("got '-1e400', which is beyond the largest double"), std::string::npos) << e;
  e = ErrorOf([] { CsvTable::Parse("t,F\n0,inf\n", "i.csv").Numbers("F"); });
  EXPECT_EQ(e, "i.csv:2: column 'F': expected a finite number, got 'inf'");
  // a 100,000-digit cell: its first 60 characters and its length, not the whole cell
  const std::string digits(100000, '7');
  e = ErrorOf([&] { CsvTable::Parse("t,F\n0,x" + digits + "\n", "h.csv").Numbers("F"); });
  EXPECT_EQ(e, std::string("h.csv:2: column 'F': expected a finite number, got 'x")
                   .append(digits.substr(0, 59))
                   .append("...' (100001 characters)"));
  EXPECT_LT(e.size(), 200u);
}

// "'" + s + "'" + tail, built by append (GCC 12 warns falsely about operator+ here)
std::string Q(const std::string& s, const std::string& tail = "'") {
  std::string out(1, '\'');
  return out.append(s).append(tail);
}

TEST(Messages, QuoteValueKeepsShortValuesAndShortensLongOnesWithoutCuttingACharacter) {
  EXPECT_EQ(QuoteValue("abc"), "'abc'");
  EXPECT_EQ(QuoteValue(std::string(60, 'a')), Q(std::string(60, 'a')));
  EXPECT_EQ(QuoteValue(std::string(61, 'a')), Q(std::string(60, 'a'), "...' (61 characters)"));
  // 61 two-byte characters: cut after the 60th character, not in the middle of one
  std::string umlauts;
  for (int i = 0; i < 61; ++i) umlauts += "\xC3\xA4";
  EXPECT_EQ(QuoteValue(umlauts), Q(umlauts.substr(0, 120), "...' (61 characters)"));
  EXPECT_EQ(ShortenValue(std::string(100, 'x'), 10),
            std::string(10, 'x').append("... (100 characters)"));
}

// compare on a lab file: semicolons, decimal commas, units in brackets, its own column names
// (--column q1=mcp, --time-column time): the same metrics as on the plain file
TEST(CsvDialects, CompareReadsALabFileWithItsColumnMapping) {
  const auto dir = TempDir("csv_compare_lab");
  WriteFile(dir / "c.toml", testing::ReferenceToml("0.3"));
  ASSERT_EQ(RunCli("simulate c.toml -o sim.csv", dir).exit_code, 0);
  const CsvTable sim = CsvTable::Read(dir / "sim.csv");
  const auto t = sim.Numbers("t"), q1 = sim.Numbers("q1"), q2 = sim.Numbers("q2");
  std::string plain = "t,q1,q2\n", lab = "time [s];mcp (rad);q2 (rad)\n";
  auto comma = [](double v) {
    std::string s = FormatNumber(v);
    for (char& c : s)
      if (c == '.') c = ',';
    return s;
  };
  for (std::size_t i = 0; i < t.size(); i += 7) {
    plain +=
        FormatNumber(t[i]) + "," + FormatNumber(q1[i] + 0.01) + "," + FormatNumber(q2[i]) + "\n";
    lab += comma(t[i]) + ";" + comma(q1[i] + 0.01) + ";" + comma(q2[i]) + "\n";
  }
  WriteFile(dir / "plain.csv", plain);
  WriteFile(dir / "lab.csv", lab);
  auto r = RunCli("compare sim.csv plain.csv -o plain_m.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("compare sim.csv lab.csv --time-column time --column q1=mcp -o lab_m.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "lab_m.csv"), ReadFile(dir / "plain_m.csv"));
  const CsvTable m = CsvTable::Read(dir / "lab_m.csv");
  ASSERT_EQ(m.rows(), 2u);
  EXPECT_NEAR(m.Numbers("rmse")[0], 0.01, 1e-12);  // q1, shifted by 0.01 rad
  // a mapping to a column that is not there, or malformed
  r = RunCli("compare sim.csv lab.csv --time-column time --column q1=wrist", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--column q1=wrist: lab.csv has no column 'wrist' (columns: time, mcp, q2)"),
            std::string::npos)
      << r.err;
  r = RunCli("compare sim.csv lab.csv --column q1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--column 'q1': expected SIMULATED=MEASURED"), std::string::npos) << r.err;
}

// every JSON output's strings and numbers, read back by an independent JSON reader (Python's
// json module): every byte below 0x80, quotes, backslashes, HTML's '<' and UTF-8 text survive
TEST(Json, StringsAndNumbersReadBackInAnotherReader) {
  const auto dir = TempDir("json_roundtrip");
  std::vector<std::string> texts{"", "plain", "a \"quoted\" \\ path", "</script><b>",
                                 "dC: \xc2\xb0, mu: \xce\xbc"};
  std::string all;
  for (int c = 1; c < 0x80; ++c) all += static_cast<char>(c);
  texts.push_back(all);
  std::string doc = "{\"strings\": [";
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const std::string j = JsonString(texts[i]);
    EXPECT_EQ(j.find('<'), std::string::npos) << j;
    for (char ch : j) EXPECT_GE(static_cast<unsigned char>(ch), 0x20u) << j;
    doc += (i ? ", " : "") + j;
  }
  doc += "], \"numbers\": [" + JsonNumber(0.1) + ", " + JsonNumber(-1e-300) + ", " +
         JsonNumber(NAN) + ", " + JsonNumber(INFINITY) + "]}";
  WriteFile(dir / "doc.json", doc);
  // Python writes each string back as hex of its UTF-8 bytes, and the numbers with repr
  const std::string cmd = "cd '" + dir.string() +
                          "' && /usr/bin/python3 -c 'import json; d = json.load(open(\"doc.json\", "
                          "encoding=\"utf-8\")); "
                          "open(\"back.txt\", \"w\").write(\"\\n\".join([s.encode(\"utf-8\").hex() "
                          "for s in d[\"strings\"]] + "
                          "[repr(x) for x in d[\"numbers\"]]))'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << doc;
  std::string expect;
  for (const auto& t : texts) {
    for (unsigned char ch : t) expect += fmt::format("{:02x}", ch);
    expect += "\n";
  }
  expect += "0.1\n-1e-300\nNone\nNone";
  EXPECT_EQ(ReadFile(dir / "back.txt"), expect);
}

}  // namespace
}  // namespace tcpfinger
