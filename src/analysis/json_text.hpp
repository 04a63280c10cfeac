#pragma once
// Internal: the JSON values of the compare and sensitivity reports.

#include <cmath>
#include <string>

#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::analysis::detail {

/// A number, or null if it is not finite.
inline std::string Json(double v) { return std::isfinite(v) ? FormatNumber(v) : "null"; }

/// A quoted string with " and \ escaped.
inline std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

}  // namespace tcpfinger::analysis::detail
