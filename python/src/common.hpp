#pragma once
// The tcpfinger Python module (docs/python.md): shared declarations of its translation units.
// Everything here wraps the public C++ API of tcpfinger::core; nothing is computed twice.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/interrupt.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger::python {

namespace py = pybind11;

/// The current folder, or an empty path if there is none (it was removed).
std::filesystem::path CurrentFolder();

/// The files a result was made from, for the clash checks of its writes: relative paths are
/// relative to `cwd`, the current folder when they were given.
struct InputFiles {
  std::vector<FileUse> uses;
  std::filesystem::path cwd = CurrentFolder();
};

/// Refuses, before anything is written, an output that is the same file as one of `inputs` or
/// as another output (io/files.hpp: CheckOutputs, the command line's rule): InputError
/// "<what>: <role> <path> would overwrite the input config c.toml: ...". Outputs are relative to
/// the current folder, the inputs to theirs.
void CheckWrites(const std::string& what, const InputFiles& inputs,
                 const std::vector<FileUse>& outputs);

/// tcpfinger.Config: a validated config, held as an immutable snapshot that every change
/// replaces (so a run that goes on with the GIL released never sees a change made meanwhile).
/// Its analysis tables ([fit], [sweep], [sensitivity], [tune]) are read with it, into the
/// snapshot's structs: fit(), sweep() and sensitivity() run those.
struct PyConfig {
  std::shared_ptr<const Config> config;
  bool generated = false;  ///< made from a dict or a record here: messages show no line:column
  /// the current folder when it was read: its relative paths (the file, its CSVs) are from there
  std::filesystem::path cwd = CurrentFolder();

  /// The name messages give: the file as passed to load(), or the dict's name.
  std::string name() const { return config->source.string(); }
  /// The model of the current snapshot, built on first use (call with the GIL held).
  std::shared_ptr<const FingerSystem> System();
  /// A new snapshot.
  void Replace(Config c);
  /// The files it reads: its file (if it is one) and CSVs (params/config_files.hpp).
  InputFiles Inputs() const;

 private:
  std::shared_ptr<const FingerSystem> system_;
};
using PyConfigPtr = std::shared_ptr<PyConfig>;

/// A TOML document of a mapping (tables of tables, nested mappings as inline tables, NumPy
/// arrays as arrays); InputError "<name>: <key path>: ..." for a value TOML cannot hold.
std::string TomlDocument(py::handle mapping, const std::string& name);

/// Runs f(); an InputError "<source>:<line>:<col>: rest" from it becomes "<context>: rest"
/// (for TOML text made here, whose line numbers mean nothing to the user).
template <class F>
auto WithoutPosition(const std::string& source, const std::string& context, F&& f) -> decltype(f());
/// The message rewritten as WithoutPosition does.
std::string StripPosition(const std::string& message, const std::string& source,
                          const std::string& context);

/// A Python warning of `category` (NoEffectWarning, SimulationWarning, FitWarning); raises if
/// the warning filters turn it into an error.
void Warn(const std::string& message, const char* category);

/// Raises tcpfinger.SimulationError with exactly `message` (no "simulation stopped: " prefix).
[[noreturn]] void RaiseSimulationError(const std::string& message);

/// A NumPy array that views `n` doubles owned by `owner` (kept alive by it), read-only.
py::array ReadOnlyView(const double* data, std::size_t n, py::handle owner);
/// A copy as a new NumPy array.
py::array_t<double> ToArray(const std::vector<double>& v);

/// A shared copy of a config object (the snapshot is shared, the object is new).
PyConfigPtr CopyConfig(const PyConfig& c);
/// Parses TOML text made here (WithoutPosition with the source as context).
Config ParseGenerated(const std::string& text, const std::filesystem::path& source,
                      const std::string& context);
/// The numbers of a 1-D array: at most `max_count`, finite (unless not `finite`); InputError
/// "<context>: <what>: ..." otherwise (TypeError for None, a string, a mapping).
std::vector<double> Doubles(py::handle a, const std::string& what, const std::string& context,
                            std::size_t max_count = kMaxOutputSamples, bool finite = true);

/// The name of v's type for messages ("str", "None").
std::string TypeName(py::handle v);

/// A real number argument (an int, a float, a NumPy scalar): TypeError for anything else (None,
/// a string, a bool), InputError "<what>: expected a finite number, got ..." for inf, nan or an
/// int too large for a double.
double Number(py::handle v, const std::string& what);

/// An integer argument from `min` to `max`: TypeError for anything that is not an int (a
/// float, a bool, None), InputError "<what> <v>: expected <expected>" out of range.
long Integer(py::handle v, const std::string& what, long min, long max,
             const std::string& expected);

/// A string argument (str, or a path for `path_like`): TypeError otherwise.
std::string Text(py::handle v, const std::string& what);

/// The text of a file (for load()); InputError as LoadConfig gives it if it cannot be read.
std::string ReadConfigText(const std::filesystem::path& path);

/// The tomllib.loads of a TOML text (for to_dict).
py::dict ParseTomlText(const std::string& text);

/// Makes `cls` (a class the module's functions return, with no constructor) refuse to be made
/// from Python, also by cls.__new__(cls): TypeError "<cls>: cannot be created directly: ...". An
/// object without its C++ value would otherwise reach the methods.
void NoPythonConstructor(py::handle cls);

/// Makes `cls` (a class with a constructor) refuse cls.__new__(cls) without __init__: cls(...)
/// makes and initialises objects as before; a bare __new__ is a TypeError "<cls>.__new__: ...:
/// make one with <how>".
void NoBareNew(py::handle cls, const std::string& how);

/// Ctrl-C in a library call: the library's long loops poll the module's interrupt check
/// (io/interrupt.hpp), which runs Python's signal handlers on the main thread (every 50 ms at
/// most); an exception a handler raises (KeyboardInterrupt) stops the computation (Interrupted)
/// and is raised when it returns. This raises it if it is still pending after a call that
/// ended otherwise; call with the GIL after every call that released it.
void RaisePendingInterrupt();
/// Stops the library call going on (the interrupt check says stop from now on, in every thread)
/// and keeps the current Python error to be raised when the call returns (a fit callback's
/// exception). Call with the GIL and an error set.
void StopWithCurrentError();

/// Command names written into run records and reports by the module.
inline constexpr const char* kCommandPrefix = "python3 (tcpfinger module): ";

void BindConfig(py::module_& m);
void BindRun(py::module_& m);
void BindAnalysis(py::module_& m);
void BindGsa(py::module_& m);

template <class F>
auto WithoutPosition(const std::string& source, const std::string& context, F&& f)
    -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw InputError(StripPosition(e.what(), source, context));
  }
}

}  // namespace tcpfinger::python
