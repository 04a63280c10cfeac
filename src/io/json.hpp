#pragma once
/// @file json.hpp
/// JSON values as text, the one way every JSON output (compare, sensitivity, fit report, the
/// HTML report's embedded data) writes them.

#include <string>
#include <string_view>

namespace tcpfinger {

/// A number in the shortest form that reads back to the same double (FormatNumber), or null
/// when it is not finite (JSON has no NaN or infinity).
std::string JsonNumber(double value);

/// A quoted JSON string: `"` and `\` escaped, \n \t \r as such, other control characters as
/// \u00XX, and `<` as \u003c so that the text can also sit inside an HTML <script> element.
/// Bytes from 0x80 up are copied as they are (UTF-8 stays UTF-8).
std::string JsonString(std::string_view text);

}  // namespace tcpfinger
