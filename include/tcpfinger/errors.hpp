#pragma once
/// @file errors.hpp
/// The one small exception hierarchy of tcpfinger. The library throws; the CLI catches once in
/// main and maps InputError to exit code 2 and SimulationError to exit code 3.

#include <stdexcept>
#include <string>

namespace tcpfinger {

/// Base of every tcpfinger error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: a config, CSV or command-line value that is missing, malformed or non-physical.
/// The message is one line naming the file, the key or line, and what was expected.
class InputError : public Error {
 public:
  using Error::Error;
};

/// A run that cannot go on: non-finite state, step size underflow. The message says when.
class SimulationError : public Error {
 public:
  using Error::Error;
};

/// A missing external tool (gnuplot, ffmpeg, ...): the message names the Debian package.
class ToolError : public Error {
 public:
  using Error::Error;
};

}  // namespace tcpfinger
