#include "tcpfinger/io/csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "tcpfinger/errors.hpp"

namespace tcpfinger {

namespace {

bool IsSpace(char c, bool tab) { return c == ' ' || c == '\r' || (tab && c == '\t'); }

std::string_view TrimView(std::string_view s, bool tab = true) {
  std::size_t a = 0, b = s.size();
  while (a < b && IsSpace(s[a], tab)) ++a;
  while (b > a && IsSpace(s[b - 1], tab)) --b;
  return s.substr(a, b - a);
}

std::string Trim(std::string_view s, bool tab = true) { return std::string(TrimView(s, tab)); }

// The fields of `line` at `delimiter`, each passed to emit(std::string_view) trimmed: a quote
// character opens or closes a quoted part (a delimiter inside it belongs to the field; the quote
// characters are not part of the field). `scratch` holds a field while it is read. Returns 0,
// or the 1-based number of the field whose quote is not closed by the end of the line.
template <class Emit>
std::size_t ForEachField(std::string_view line, char delimiter, std::string& scratch, Emit&& emit) {
  scratch.clear();
  bool quoted = false;
  std::size_t field = 1, opened = 0;
  for (const char c : line) {
    if (c == '"') {
      quoted = !quoted;
      if (quoted) opened = field;
    } else if (c == delimiter && !quoted) {
      emit(TrimView(scratch));
      scratch.clear();
      ++field;
    } else {
      scratch += c;
    }
  }
  if (quoted) return opened;
  emit(TrimView(scratch));
  return 0;
}

std::vector<std::string> SplitFields(std::string_view line, char delimiter) {
  std::vector<std::string> out;
  std::string scratch;
  ForEachField(line, delimiter, scratch, [&](std::string_view f) { out.emplace_back(f); });
  return out;
}

std::string UnclosedQuote(const std::string& source, int line, std::size_t field,
                          const char* where) {
  return fmt::format(
      "{}:{}: {}field {} opens a quote (\") that is not closed on its line: expected a quoted "
      "field to end with a quote (a field cannot span lines)",
      source, line, where, field);
}

// ',' ';' or tab: the one the header uses most outside quotes (',' first on a tie)
char DetectDelimiter(std::string_view header) {
  std::size_t comma = 0, semicolon = 0, tab = 0;
  bool quoted = false;
  for (char c : header) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == ',') ++comma;
    if (c == ';') ++semicolon;
    if (c == '\t') ++tab;
  }
  if (semicolon > comma && semicolon >= tab) return ';';
  if (tab > comma && tab > semicolon) return '\t';
  return ',';
}

const char* DialectName(char d) {
  return d == ';' ? "semicolon-separated" : d == '\t' ? "tab-separated" : "comma-separated";
}

// "time [s]" -> ("time", "s"), "q1 (deg)" -> ("q1", "deg"); a bracket right after a name
// ("finger.stiffness[0]") is part of the name
void SplitUnit(const std::string& field, std::string& name, std::string& unit) {
  name = field;
  unit.clear();
  if (field.size() < 3) return;
  const char close = field.back();
  const char open = close == ']' ? '[' : close == ')' ? '(' : '\0';
  if (!open) return;
  const auto at = field.rfind(open);
  if (at == std::string::npos || at == 0 || (field[at - 1] != ' ' && field[at - 1] != '\t')) return;
  const std::string n = Trim(std::string_view(field).substr(0, at));
  if (n.empty()) return;
  name = n;
  unit = Trim(std::string_view(field).substr(at + 1, field.size() - at - 2));
}

// text split at LF, CRLF or a lone CR: fn(line, its 1-based number) for each, one at a time
// (no list of every line: a CSV of millions of short lines would need more for it than for
// the fields)
struct Line {
  std::string_view text;
  int number;
};
template <class Fn>
void ForEachLine(std::string_view text, const std::string& source, Fn&& fn) {
  int number = 0;
  std::size_t a = 0;
  while (a < text.size()) {
    std::size_t b = a;
    while (b < text.size() && text[b] != '\n' && text[b] != '\r') ++b;
    ++number;
    if (b - a > kMaxCsvLineBytes)
      throw InputError(
          fmt::format("{}:{}: a line of {} bytes is longer than the 1 MiB limit of a CSV line "
                      "(is it a CSV file?)",
                      source, number, b - a));
    fn(Line{text.substr(a, b - a), number});
    if (b < text.size() && text[b] == '\r' && b + 1 < text.size() && text[b + 1] == '\n') ++b;
    a = b + 1;
  }
}

bool AllNumberChars(std::string_view s) {
  return s.find_first_not_of("0123456789+-.,eE \t") == std::string_view::npos;
}

}  // namespace

bool ParseDouble(std::string_view field, double& out, bool decimal_comma) {
  std::string_view f = TrimView(field);
  if (f.empty()) return false;
  std::string with_point;  // a decimal comma read as a point
  if (decimal_comma && f.find(',') != std::string_view::npos) {
    if (f.find('.') != std::string_view::npos || f.find(',') != f.rfind(',')) return false;
    with_point.assign(f);
    with_point[with_point.find(',')] = '.';
    f = with_point;
  }
  const char* b = f.data();
  const char* e = f.data() + f.size();
  if (*b == '+') ++b;
  double v = 0;
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e || !std::isfinite(v)) return false;
  out = v;
  return true;
}

std::string NumberProblem(std::string_view field, bool decimal_comma) {
  const std::string got = "expected a finite number, got " + QuoteValue(field);
  std::string f = Trim(field);
  if (!decimal_comma && f.find(',') != std::string::npos && AllNumberChars(f))
    return got + ": a decimal comma is read only in a file separated by ';' or tabs";
  if (decimal_comma && f.find(',') != std::string::npos) {
    if (f.find('.') != std::string::npos || f.find(',') != f.rfind(','))
      return got + " (one decimal comma or point, no thousands separators)";
    f[f.find(',')] = '.';
  }
  const char* b = f.data();
  const char* e = f.data() + f.size();
  if (!f.empty() && *b == '+') ++b;
  double v = 0;
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec == std::errc::result_out_of_range && ptr == e) {
    const double s =
        std::strtod(f.c_str(), nullptr);  // tells an underflow (0) from an overflow (inf)
    if (std::isinf(s)) return got + ", which is beyond the largest double (about 1.8e308)";
    return got + ", which is below the smallest double (about 4.9e-324): write 0 if zero is meant";
  }
  return got;
}

CsvTable CsvTable::Read(const std::filesystem::path& path) {
  return Parse(ReadInputFile(path, "CSV file"), path.string());
}

CsvTable CsvTable::Parse(std::string text, const std::string& source) {
  CsvTable t;
  t.source_ = source;
  // a UTF-8 byte-order mark (a CSV saved by a spreadsheet) is not part of the first column name
  std::string_view body(text);
  if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);
  // the data fields go into `text` itself, one after another from its start: a field is never
  // longer than the bytes read for it, so what is written never reaches what is still to read
  char* const cells = text.data();
  std::size_t written = 0;
  std::string scratch;
  bool have_header = false;
  ForEachLine(body, source, [&](const Line& line) {
    if (TrimView(line.text).empty()) return;  // blank (spaces and tabs only)
    if (!have_header) {
      if (TrimView(line.text)[0] == '#') {
        t.comments_.emplace_back(Trim(line.text));
        return;
      }
      t.header_line_ = line.number;
      t.delimiter_ = DetectDelimiter(line.text);
      if (const std::size_t open =
              ForEachField(TrimView(line.text, t.delimiter_ != '\t'), t.delimiter_, scratch,
                           [&](std::string_view f) { t.header_.emplace_back(f); }))
        throw InputError(UnclosedQuote(source, line.number, open, "header: "));
      for (std::size_t i = 0; i < t.header_.size(); ++i) {
        std::string name, unit;
        SplitUnit(t.header_[i], name, unit);
        if (name.empty())
          throw InputError(
              fmt::format("{}:{}: header: column {} has no name", source, line.number, i + 1));
        for (std::size_t j = 0; j < i; ++j)
          if (t.columns_[j] == name)
            throw InputError(fmt::format("{}:{}: header: column {} appears twice", source,
                                         line.number, QuoteValue(name)));
        t.columns_.push_back(name);
        t.units_.push_back(unit);
      }
      have_header = true;
      return;
    }
    const std::size_t first = t.ends_.size();
    if (const std::size_t open =
            ForEachField(TrimView(line.text, t.delimiter_ != '\t'), t.delimiter_, scratch,
                         [&](std::string_view f) {
                           std::memmove(cells + written, f.data(), f.size());
                           written += f.size();
                           t.ends_.push_back(static_cast<std::uint32_t>(written));
                         }))
      throw InputError(UnclosedQuote(source, line.number, open, ""));
    const std::size_t got = t.ends_.size() - first;
    if (got != t.header_.size()) {
      std::string hint;
      // a row in another dialect than the header: say which, and what to do
      for (char d : {',', ';', '\t'})
        if (d != t.delimiter_ && t.header_.size() > 1 &&
            SplitFields(line.text, d).size() == t.header_.size()) {
          hint = fmt::format(": the header is {} but this line is {}", DialectName(t.delimiter_),
                             DialectName(d));
          break;
        }
      if (hint.empty() && t.delimiter_ == ',' && got > t.header_.size() &&
          AllNumberChars(line.text))
        hint =
            ": decimal commas in a comma-separated file? Save it with ';' or tab as the field "
            "separator "
            "(decimal commas are read then)";
      throw InputError(fmt::format("{}:{}: expected {} fields as in the header, got {}{}", source,
                                   line.number, t.header_.size(), got, hint));
    }
    t.lines_.push_back(line.number);
  });
  if (!have_header)
    throw InputError(fmt::format("{}: empty CSV file: expected a header line", source));
  text.resize(written);
  t.cells_ = std::move(text);
  return t;
}

std::string_view CsvTable::Field(std::size_t row, std::size_t col) const {
  const std::size_t k = row * header_.size() + col;
  const std::size_t begin = k == 0 ? 0 : ends_[k - 1];
  return std::string_view(cells_).substr(begin, ends_[k] - begin);
}

std::vector<std::string> CsvTable::Row(std::size_t row) const {
  std::vector<std::string> out;
  out.reserve(header_.size());
  for (std::size_t c = 0; c < header_.size(); ++c) out.emplace_back(Field(row, c));
  return out;
}

int CsvTable::Index(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return static_cast<int>(i);
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

std::string CsvTable::Unit(const std::string& name) const {
  const int c = Index(name);
  return c < 0 ? std::string() : units_[static_cast<std::size_t>(c)];
}

std::string CsvTable::Dialect() const { return DialectName(delimiter_); }

std::vector<double> CsvTable::Numbers(const std::string& name) const {
  const int c = Index(name);
  if (c < 0) {
    std::string have;
    for (const auto& col : columns_) have += (have.empty() ? "" : ", ") + col;
    throw InputError(fmt::format("{}: no column {} (columns: {})", source_, QuoteValue(name),
                                 ShortenValue(have, 200)));
  }
  const bool comma = delimiter_ != ',';
  std::vector<double> out(rows());
  for (std::size_t r = 0; r < out.size(); ++r) {
    const std::string_view field = Field(r, static_cast<std::size_t>(c));
    if (!ParseDouble(field, out[r], comma))
      throw InputError(fmt::format("{}:{}: column {}: {}", source_, lines_[r], QuoteValue(name),
                                   NumberProblem(field, comma)));
  }
  return out;
}

std::vector<double> CsvTable::Times(const std::string& name) const {
  std::vector<double> t = Numbers(name);
  for (std::size_t r = 1; r < t.size(); ++r)
    if (!(t[r] > t[r - 1]))
      throw InputError(fmt::format("{}:{}: column {}: time must increase: {} s follows {} s",
                                   source_, lines_[r], QuoteValue(name), FormatNumber(t[r]),
                                   FormatNumber(t[r - 1])));
  return t;
}

std::string FormatNumber(double x) { return fmt::format("{}", x); }

std::vector<std::string> ActuatorNames(const std::vector<std::string>& columns) {
  std::vector<std::string> names;
  for (const std::string& c : columns)
    if (c.rfind("slack_", 0) == 0 && c.size() > 6) names.push_back(c.substr(6));
  return names;
}

std::string FirstActuatorColumn(const std::vector<std::string>& columns, const std::string& base) {
  if (std::find(columns.begin(), columns.end(), base) != columns.end()) return base;
  const std::vector<std::string> names = ActuatorNames(columns);
  return names.empty() ? base : base + "_" + names.front();
}

}  // namespace tcpfinger
