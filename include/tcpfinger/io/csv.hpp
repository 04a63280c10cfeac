#pragma once
/// @file csv.hpp
/// The CSV reader every command uses (header by name, numbers parsed with std::from_chars,
/// errors naming file, line and column), with the dialects of lab files: ',' ';' or tab
/// separated (found from the header line), a decimal comma in ';' and tab files, units in the
/// header ("time [s]", "q1 (deg)"), a byte-order mark, LF, CRLF or CR line ends. Files are
/// regular files of at most 2 GiB with lines of at most 1 MiB (files.hpp).

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tcpfinger/io/files.hpp"

namespace tcpfinger {

/// A CSV file held as text fields; numeric columns are parsed on request.
class CsvTable {
 public:
  /// Reads `path` (ReadInputFile: a device, FIFO or folder is refused). Lines starting with '#'
  /// before the header are skipped; blank lines are skipped. Every row must have as many fields
  /// as the header. Throws InputError.
  static CsvTable Read(const std::filesystem::path& path);
  /// Parses CSV text; `source` names it in messages. A field may be quoted ("a,b"); a quote
  /// not closed on its line is an error naming the line and the field. The table keeps the
  /// fields in the text's own buffer (about the file's size, plus 4 bytes a field and a row).
  static CsvTable Parse(std::string text, const std::string& source);

  /// The column names, without a unit in brackets at their end: "time" for "time [s]".
  const std::vector<std::string>& columns() const { return columns_; }
  /// The header fields as written ("time [s]").
  const std::vector<std::string>& header() const { return header_; }
  /// A column by its name or by its header field as written.
  bool Has(const std::string& name) const { return Index(name) >= 0; }
  int Index(const std::string& name) const;
  /// The unit the header gives a column ("s" for "time [s]", "deg" for "q1 (deg)"), or "".
  std::string Unit(const std::string& name) const;
  /// The field separator: ',', ';' or '\t' (the one the header line uses most).
  char delimiter() const { return delimiter_; }
  /// "comma-separated", "semicolon-separated" or "tab-separated".
  std::string Dialect() const;
  std::size_t rows() const { return lines_.size(); }
  const std::string& source() const { return source_; }
  /// The named column as numbers (a decimal comma is read in ';' and tab files); throws
  /// InputError naming file, column and line if the column is absent or a field is not a
  /// finite number.
  std::vector<double> Numbers(const std::string& name) const;
  /// Numbers(name), which must also increase strictly (a time column): throws InputError
  /// "<file>:<line>: column '<name>': time must increase: <t> s follows <t0> s".
  std::vector<double> Times(const std::string& name) const;
  /// Line number (1-based) of data row i in the source.
  int LineOf(std::size_t row) const { return lines_[row]; }
  /// Line number (1-based) of the header.
  int header_line() const { return header_line_; }
  /// The fields of data row i, as written (without their quotes, trimmed).
  std::vector<std::string> Row(std::size_t row) const;
  /// The field of data row `row` in column `col` (0-based), as Row gives it.
  std::string_view Field(std::size_t row, std::size_t col) const;
  /// The '#' lines before the header (a file's own metadata), as written.
  const std::vector<std::string>& comments() const { return comments_; }

 private:
  std::string source_;
  char delimiter_ = ',';
  std::vector<std::string> header_, columns_, units_, comments_;
  int header_line_ = 0;
  std::string cells_;                // every data field, one after another
  std::vector<std::uint32_t> ends_;  // field k (row * columns + col) ends at ends_[k] in cells_
  std::vector<int> lines_;           // the line of each data row
};

/// Parses a whole field as a finite double (leading/trailing spaces allowed); false if it is
/// not one. With `decimal_comma`, "0,5" is 0.5 (a field with both ',' and '.' is not a number).
bool ParseDouble(std::string_view field, double& out, bool decimal_comma = false);
inline bool ParseDouble(const std::string& field, double& out, bool decimal_comma = false) {
  return ParseDouble(std::string_view(field), out, decimal_comma);
}
inline bool ParseDouble(const char* field, double& out, bool decimal_comma = false) {
  return ParseDouble(std::string_view(field), out, decimal_comma);
}

/// Why `field` is not a finite number, for a message: "expected a finite number, got 'abc'",
/// with the reason when there is a clearer one (below the smallest or beyond the largest
/// double, a decimal comma where it is not read). The field is quoted shortened (QuoteValue).
std::string NumberProblem(std::string_view field, bool decimal_comma = false);
inline std::string NumberProblem(const std::string& field, bool decimal_comma = false) {
  return NumberProblem(std::string_view(field), decimal_comma);
}
inline std::string NumberProblem(const char* field, bool decimal_comma = false) {
  return NumberProblem(std::string_view(field), decimal_comma);
}

/// Shortest text that reads back to the same double.
std::string FormatNumber(double x);

/// The actuators of a result with several ([[actuator]] tables, docs/actuators.md): the names
/// of its slack_<name> columns, in column order; empty for a result with one actuator.
std::vector<std::string> ActuatorNames(const std::vector<std::string>& columns);

/// The first actuator's column `base` ("F", "T", "P", "E_elec"): `base` itself when `columns`
/// has it (one actuator), else base_<the first actuator's name>.
std::string FirstActuatorColumn(const std::vector<std::string>& columns, const std::string& base);

}  // namespace tcpfinger
