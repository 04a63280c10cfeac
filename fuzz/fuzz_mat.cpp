// Fuzz target: the MAT-file writer (results/mat.hpp) of simulate, sweep, sensitivity, fit and
// Python's to_mat, both versions. From the input: a table (column names of any bytes, values of
// any bit pattern, NaN and infinities included) with a run record of any bytes, written with
// WriteMatTable; and a file of every kind of variable (a matrix, a text, a cell of texts) written
// with WriteMatFile. Each is read back with matio independently of the writer's own check: every
// variable name a valid MATLAB identifier, the doubles bit for bit, texts that are well-formed
// UTF-8 as their UTF-16 code units (any other bytes: well-formed UTF-16 of at most as many
// units), the file's names and the original names as written. A set never committed leaves
// nothing. Either that holds, or it is a finding: the disk of the scratch folder is not full,
// so no write may fail.
#include <matio.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/mat.hpp"

using namespace tcpfinger;

namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFree>;

bool ValidName(const std::string& s) {
  static const char* const kKeywords[] = {"break",  "case",   "catch",     "classdef", "continue",
                                          "else",   "elseif", "end",       "for",      "function",
                                          "global", "if",     "otherwise", "parfor",   "persistent",
                                          "return", "spmd",   "switch",    "try",      "while"};
  if (s.empty() || s.size() > 63) return false;
  if (!((s[0] >= 'a' && s[0] <= 'z') || (s[0] >= 'A' && s[0] <= 'Z'))) return false;
  for (const char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
      return false;
  for (const char* k : kKeywords)
    if (s == k) return false;
  return true;
}

// strict UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF) to UTF-16 units;
// false if `s` is not well-formed
bool StrictUtf16(std::string_view s, std::u16string& out) {
  out.clear();
  for (std::size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    std::size_t n = b < 0x80             ? 1
                    : (b & 0xE0) == 0xC0 ? 2
                    : (b & 0xF0) == 0xE0 ? 3
                    : (b & 0xF8) == 0xF0 ? 4
                                         : 0;
    if (n == 0 || i + n > s.size()) return false;
    char32_t cp = n == 1 ? b : n == 2 ? (b & 0x1F) : n == 3 ? (b & 0x0F) : (b & 0x07);
    for (std::size_t k = 1; k < n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if ((c & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (c & 0x3F);
    }
    static const char32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    if (cp < 0x10000) {
      out.push_back(static_cast<char16_t>(cp));
    } else {
      out.push_back(static_cast<char16_t>(0xD800 + ((cp - 0x10000) >> 10)));
      out.push_back(static_cast<char16_t>(0xDC00 + ((cp - 0x10000) & 0x3FF)));
    }
    i += n;
  }
  return true;
}

bool WellFormedUtf16(const std::u16string& u) {
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (u[i] >= 0xD800 && u[i] <= 0xDBFF) {
      if (i + 1 >= u.size() || u[i + 1] < 0xDC00 || u[i + 1] > 0xDFFF) return false;
      ++i;
    } else if (u[i] >= 0xDC00 && u[i] <= 0xDFFF) {
      return false;
    }
  }
  return true;
}

std::u16string Units(const matvar_t* v, const std::string& what) {
  fuzz::Check(v && v->class_type == MAT_C_CHAR && v->rank == 2, what + ": not a char variable");
  const std::size_t n = v->dims[0] * v->dims[1];
  fuzz::Check(n == 0 || v->dims[0] == 1, what + ": not a row of text");
  if (n == 0) return {};
  fuzz::Check(v->data && v->data_type == MAT_T_UINT16 && v->nbytes >= 2 * n,
              what + ": not UTF-16 code units");
  const auto* d = static_cast<const char16_t*>(v->data);
  return std::u16string(d, d + n);
}

// a text read back against the bytes written
void CheckText(const std::u16string& got, std::string_view written, const std::string& what) {
  std::u16string want;
  if (StrictUtf16(written, want)) {
    fuzz::Check(got == want, what + ": the text reads back otherwise");
  } else {
    fuzz::Check(WellFormedUtf16(got) && got.size() <= written.size(),
                what + ": malformed UTF-8 became malformed UTF-16");
  }
}

std::vector<std::u16string> Cells(mat_t* m, const std::string& name) {
  const VarPtr v(Mat_VarRead(m, name.c_str()));
  fuzz::Check(v && v->class_type == MAT_C_CELL && v->rank == 2 && v->dims[1] == 1,
              name + ": not an n x 1 cell");
  std::vector<std::u16string> out;
  for (std::size_t i = 0; i < v->dims[0]; ++i)
    out.push_back(Units(Mat_VarGetCell(v.get(), static_cast<int>(i)), name));
  return out;
}

void CheckDoubles(mat_t* m, const std::string& name, std::size_t rows, std::size_t cols,
                  const double* want) {
  const VarPtr v(Mat_VarRead(m, name.c_str()));
  fuzz::Check(v && v->class_type == MAT_C_DOUBLE && v->rank == 2, name + ": not a double array");
  fuzz::Check(v->dims[0] == rows && v->dims[1] == cols, name + ": another size");
  const std::size_t n = rows * cols;
  if (n == 0) return;
  fuzz::Check(v->data && v->data_type == MAT_T_DOUBLE && v->nbytes >= n * sizeof(double),
              name + ": no doubles");
  fuzz::Check(std::memcmp(v->data, want, n * sizeof(double)) == 0,
              name + ": the values read back otherwise");
}

// every variable of the file has a valid MATLAB name; their number
std::size_t CheckNames(mat_t* m) {
  std::size_t n = 0;
  char* const* dir = Mat_GetDir(m, &n);
  fuzz::Check(dir != nullptr || n == 0, "no directory of variables");
  for (std::size_t i = 0; i < n; ++i)
    fuzz::Check(dir[i] && ValidName(dir[i]),
                std::string("an invalid variable name: ") + (dir[i] ? dir[i] : "(null)"));
  return n;
}

std::vector<std::string> SplitLines(std::string_view s, std::size_t max) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (out.size() < max) {
    const std::size_t b = s.find('\n', a);
    out.emplace_back(s.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
    if (b == std::string_view::npos) break;
    a = b + 1;
  }
  return out;
}

MatPtr Open(const std::filesystem::path& p) {
  MatPtr m(Mat_Open(p.c_str(), MAT_ACC_RDONLY));
  fuzz::Check(m != nullptr, "the file written does not open");
  return m;
}

bool EmptyOfFiles(const std::filesystem::path& dir) { return std::filesystem::is_empty(dir); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view in(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::uint8_t flags = data[0];
  const MatFormat format = (flags & 1) ? MatFormat::kV73 : MatFormat::kV5;
  // names \0 numbers \0 text
  const auto [names_part, rest] = fuzz::SplitAtNul(in);
  const auto [numbers_part, text] = fuzz::SplitAtNul(rest);
  const std::filesystem::path dir = fuzz::ScratchFolder::Get() / "mat";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "f.mat";

  // 1. a table and its run record, as simulate -o OUT.mat writes them
  Table table;
  const std::vector<std::string> names = SplitLines(names_part, 24);
  const std::size_t ncols = names.size();
  const std::size_t nrows = std::min<std::size_t>(numbers_part.size() / 8 / ncols, 2048);
  for (std::size_t c = 0; c < ncols; ++c) {
    Column col{names[c], "u", std::vector<double>(nrows)};
    if (nrows > 0) std::memcpy(col.values.data(), numbers_part.data() + c * nrows * 8, nrows * 8);
    table.columns.push_back(std::move(col));
  }
  const std::string record(text);
  try {
    {
      OutputSet never;  // written, not committed: nothing may stay
      WriteMatTable(never, path, table, record, format, false);
    }
    fuzz::Check(EmptyOfFiles(dir), "an uncommitted MAT-file left a file behind");
    OutputSet outputs;
    WriteMatTable(outputs, path, table, record, format, false);
    outputs.Commit();
  } catch (const InputError& e) {
    fuzz::Broken(std::string("writing a table failed: ") + e.what());
  }
  {
    const MatPtr m = Open(path);
    static const std::vector<std::string> kOwn = {"column_names", "column_units", "variable_names",
                                                  "run_record"};
    std::vector<std::string> vars = MatVariableNames(names, kOwn);
    fuzz::Check(CheckNames(m.get()) == ncols + kOwn.size(), "another number of variables");
    for (std::size_t c = 0; c < ncols; ++c)
      CheckDoubles(m.get(), vars[c], nrows, 1, table.columns[c].values.data());
    const std::vector<std::u16string> got_names = Cells(m.get(), "column_names");
    const std::vector<std::u16string> got_vars = Cells(m.get(), "variable_names");
    fuzz::Check(got_names.size() == ncols && got_vars.size() == ncols,
                "name cells of another size");
    for (std::size_t c = 0; c < ncols; ++c) {
      CheckText(got_names[c], names[c], "column_names");
      CheckText(got_vars[c], vars[c], "variable_names");
    }
    const VarPtr rec(Mat_VarRead(m.get(), "run_record"));
    CheckText(Units(rec.get(), "run_record"), record, "run_record");
  }

  // 2. every kind of variable: a matrix of the numbers, the text, the names as a cell
  std::filesystem::remove(path, ec);
  const std::size_t count = numbers_part.size() / 8;
  const std::size_t rows = count == 0 ? 0 : 1 + static_cast<std::size_t>(flags >> 1) % count;
  const std::size_t cols = rows == 0 ? 0 : count / rows;
  std::vector<double> values(rows * cols);
  if (!values.empty()) std::memcpy(values.data(), numbers_part.data(), values.size() * 8);
  const std::string name = MatVariableName(names.front());
  try {
    OutputSet outputs;
    WriteMatFile(
        outputs, path, format,
        [&](MatWriter& w) {
          Eigen::MatrixXd mat(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
          if (!values.empty()) std::memcpy(mat.data(), values.data(), values.size() * 8);
          w.Matrix(name, mat);
          w.String(name == "text" ? "text_" : "text", record);
          w.Strings(name == "cells" ? "cells_" : "cells", names);
          w.Scalar(name == "count" ? "count_" : "count", static_cast<double>(count));
        },
        false);
    outputs.Commit();
  } catch (const InputError& e) {
    fuzz::Broken(std::string("writing variables failed: ") + e.what());
  }
  {
    const MatPtr m = Open(path);
    fuzz::Check(CheckNames(m.get()) == 4, "another number of variables");
    CheckDoubles(m.get(), name, rows, cols, values.data());
    const VarPtr t(Mat_VarRead(m.get(), name == "text" ? "text_" : "text"));
    CheckText(Units(t.get(), "text"), record, "text");
    const std::vector<std::u16string> cells = Cells(m.get(), name == "cells" ? "cells_" : "cells");
    fuzz::Check(cells.size() == names.size(), "the cell has another size");
    for (std::size_t i = 0; i < names.size(); ++i) CheckText(cells[i], names[i], "cells");
    const double c = static_cast<double>(count);
    CheckDoubles(m.get(), name == "count" ? "count_" : "count", 1, 1, &c);
  }
  std::filesystem::remove_all(dir, ec);
  return 0;
}
