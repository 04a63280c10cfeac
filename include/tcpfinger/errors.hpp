#pragma once
/// @file errors.hpp
/// The one small exception hierarchy of tcpfinger. The library throws; the CLI catches once in
/// main and maps InputError to exit code 2 and SimulationError to exit code 3.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace tcpfinger {

namespace detail {
/// `s` with each NUL byte written as \u0000 (as EscapeControl writes it): what() is a C string,
/// so a NUL (from a file, or a Python string) would otherwise end the message there.
inline std::string WithoutNul(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '\0')
      out += "\\u0000";
    else
      out += c;
  }
  return out;
}
}  // namespace detail

/// Base of every tcpfinger error.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(detail::WithoutNul(what)) {}
  explicit Error(const char* what) : Error(std::string(what)) {}
};

/// Bad input: a config, CSV or command-line value that is missing, malformed or non-physical.
/// The message is one line naming the file, the key or line, and what was expected.
class InputError : public Error {
 public:
  using Error::Error;
};

/// A run that cannot go on: non-finite state, step size underflow. The message says when;
/// reason() says which kind of failure it is, for callers that act on it (a sweep's step budget).
class SimulationError : public Error {
 public:
  enum class Reason {
    kOther,       ///< non-finite state or output, a model that cannot go on, a failed solver
    kStepBudget,  ///< more steps than simulation.max_steps
    kWorkBudget,  ///< more work than simulation.max_work, or a stall that would need far more
  };
  explicit SimulationError(const std::string& what, Reason reason = Reason::kOther)
      : Error(what), reason_(reason) {}
  Reason reason() const { return reason_; }

 private:
  Reason reason_;
};

/// A missing external tool (gnuplot, ffmpeg, ...): the message names the Debian package.
class ToolError : public Error {
 public:
  using Error::Error;
};

namespace detail {
/// The byte length of the first `max_chars` UTF-8 characters of `s` and the character count of s.
inline std::pair<std::size_t, std::size_t> Utf8Prefix(std::string_view s, std::size_t max_chars) {
  std::size_t chars = 0, cut = s.size();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0U) == 0x80U) continue;  // a continuation byte
    if (chars == max_chars) cut = i;
    ++chars;
  }
  return {cut, chars};
}
}  // namespace detail

/// A value from the user (a CSV field, a command-line value) for a message: whole when it has at
/// most `max_chars` characters (UTF-8 code points), else its first `max_chars` characters, "..."
/// and its length: "123456...... (100000 characters)". Never cuts a UTF-8 sequence.
inline std::string ShortenValue(std::string_view s, std::size_t max_chars = 60) {
  const auto [cut, chars] = detail::Utf8Prefix(s, max_chars);
  std::string out(s.substr(0, cut));
  if (chars > max_chars) out.append("... (").append(std::to_string(chars)).append(" characters)");
  return out;
}

/// The same in single quotes, for "got '...'" in messages: 'abc', or '1234...' (100000 characters).
inline std::string QuoteValue(std::string_view s, std::size_t max_chars = 60) {
  const auto [cut, chars] = detail::Utf8Prefix(s, max_chars);
  std::string out;
  out.reserve(cut + 32);
  out.push_back('\'');
  out.append(s.substr(0, cut));
  if (chars > max_chars)
    out.append("...' (").append(std::to_string(chars)).append(" characters)");
  else
    out.push_back('\'');
  return out;
}

}  // namespace tcpfinger
