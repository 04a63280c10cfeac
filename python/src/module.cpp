// The tcpfinger Python module: exceptions, warnings, NumPy helpers, and the module itself.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>

#include "common.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::python {

namespace {

// exception and warning classes: created once, alive as long as the process (never released,
// so nothing is decremented after the interpreter is gone)
PyObject* g_error = nullptr;
PyObject* g_input_error = nullptr;
PyObject* g_simulation_error = nullptr;
std::map<std::string, PyObject*>& WarningClasses() {
  static std::map<std::string, PyObject*> m;
  return m;
}

PyObject* NewClass(const char* name, const char* doc, PyObject* bases) {
  PyObject* c = PyErr_NewExceptionWithDoc(name, doc, bases, nullptr);
  if (!c) throw py::error_already_set();
  return c;
}

PyObject* Bases(PyObject* a, PyObject* b) {
  PyObject* t = PyTuple_Pack(2, a, b);
  if (!t) throw py::error_already_set();
  return t;
}

void AddClass(py::module_& m, const char* name, PyObject* cls) {
  m.add_object(name, py::reinterpret_borrow<py::object>(cls));
}

void SetError(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
}

// --- Ctrl-C: the interrupt check of the library's long loops -------------------------------

unsigned long g_main_thread = 0;  // PyThread_get_thread_ident of the main thread
std::atomic<bool> g_interrupt_pending{false};
// what a signal handler raised (KeyboardInterrupt), until raised again (with the GIL)
PyObject* g_interrupt_type = nullptr;
PyObject* g_interrupt_value = nullptr;
PyObject* g_interrupt_traceback = nullptr;

}  // namespace

void StopWithCurrentError() {
  if (!g_interrupt_type)
    PyErr_Fetch(&g_interrupt_type, &g_interrupt_value, &g_interrupt_traceback);
  else
    PyErr_Clear();  // the first one is raised
  g_interrupt_pending = true;
}

namespace {

// io/interrupt.hpp: runs Python's signal handlers (PyErr_CheckSignals, with the GIL) on the main
// thread, at most every 50 ms; once one raised, every thread's computation stops
bool PythonInterruptCheck() {
  if (g_interrupt_pending.load(std::memory_order_relaxed)) return true;
  if (PyThread_get_thread_ident() != g_main_thread) return false;  // signals go to the main thread
  static std::chrono::steady_clock::time_point next{};             // the main thread's only
  const auto now = std::chrono::steady_clock::now();
  if (now < next) return false;
  next = now + std::chrono::milliseconds(50);
  if (!Py_IsInitialized()) return false;
  const PyGILState_STATE gil = PyGILState_Ensure();
  bool stop = false;
  if (PyErr_CheckSignals() != 0) {
    stop = true;
    StopWithCurrentError();
  }
  PyGILState_Release(gil);
  return stop;
}

// sets the pending interrupt's exception (or KeyboardInterrupt) as the Python error; false if
// none is pending
bool RestoreInterrupt(bool always) {
  if (!g_interrupt_pending.load() && !always) return false;
  g_interrupt_pending = false;
  if (g_interrupt_type) {
    PyErr_Restore(g_interrupt_type, g_interrupt_value, g_interrupt_traceback);
    g_interrupt_type = g_interrupt_value = g_interrupt_traceback = nullptr;
  } else {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
  }
  return true;
}

void TranslateExceptions(std::exception_ptr p) {
  // a Ctrl-C during the call wins over whatever else ended it
  if (RestoreInterrupt(false)) return;
  // the messages are the command line's error lines without "error: " (apps/tcpfinger/main.cpp)
  try {
    if (p) std::rethrow_exception(p);
  } catch (const Interrupted&) {
    RestoreInterrupt(true);
  } catch (const py::reference_cast_error&) {
    // a method called on an object that __init__ did not make (Config.__new__(Config))
    SetError(PyExc_TypeError,
             "a tcpfinger object that was not initialised (made by __new__ without __init__)");
  } catch (const py::cast_error& e) {
    const std::string what = e.what();
    SetError(PyExc_TypeError,
             what.find("non-held") != std::string::npos
                 ? "a tcpfinger object that was not initialised (made by __new__ without __init__)"
                 : what);
  } catch (const InputError& e) {
    SetError(g_input_error, EscapeControl(e.what()));
  } catch (const SimulationError& e) {
    SetError(g_simulation_error, "simulation stopped: " + EscapeControl(e.what()));
  } catch (const ToolError& e) {
    SetError(g_error, EscapeControl(e.what()));
  } catch (const Error& e) {
    SetError(g_error, EscapeControl(e.what()));
  } catch (const std::filesystem::filesystem_error& e) {
    // a path that cannot be created or written: bad input, as on the command line
    SetError(g_input_error, EscapeControl(e.what()));
  }
}

}  // namespace

namespace {
// "tcpfinger.Result" (the name the package exports it under)
std::string PublicName(py::handle cls) {
  return "tcpfinger." + py::str(cls.attr("__name__")).cast<std::string>();
}

std::string NoConstructorMessage(py::handle cls) {
  return PublicName(cls) +
         ": cannot be created directly: simulate(), sweep(), sensitivity() and fit() return "
         "these objects";
}

PyObject* RefuseNew(PyTypeObject* type, PyObject*, PyObject*) {
  PyErr_SetString(PyExc_TypeError, NoConstructorMessage(reinterpret_cast<PyObject*>(type)).c_str());
  return nullptr;
}

// pybind11's allocation of an object; its failure (a type that no pybind11 class is a base of,
// e.g. type(obj).__mro__[1](), which copyreg's __reduce__ calls) is a TypeError, not an
// exception through Python's C code (which ends the process)
PyObject* ObjectNew(PyTypeObject* type, PyObject* args, PyObject* kwargs) {
  try {
    return py::detail::pybind11_object_new(type, args, kwargs);
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_TypeError, e.what());
    return nullptr;
  }
}

// the allocation of cls(...) under another name than the base class's: Python then refuses
// object.__new__(cls) as unsafe
PyObject* NewForInit(PyTypeObject* type, PyObject* args, PyObject* kwargs) {
  return ObjectNew(type, args, kwargs);
}

// cls.__new__ (looked up in the class, not the tp_new slot that cls(...) calls): a TypeError.
// Put into the class's dict directly: an attribute set the usual way would make the slot call it
void RefuseBareNew(py::handle cls, const std::string& message) {
  const py::cpp_function refuse([message](const py::args&, const py::kwargs&) -> py::object {
    throw py::type_error(message);
  });
  auto* type = reinterpret_cast<PyTypeObject*>(cls.ptr());
  const py::object method = py::reinterpret_steal<py::object>(PyStaticMethod_New(refuse.ptr()));
  if (!method || PyDict_SetItemString(type->tp_dict, "__new__", method.ptr()) != 0)
    throw py::error_already_set();
  PyType_Modified(type);
}
}  // namespace

void NoPythonConstructor(py::handle cls) {
  auto* type = reinterpret_cast<PyTypeObject*>(cls.ptr());
  type->tp_new = &RefuseNew;
  RefuseBareNew(cls, NoConstructorMessage(cls));
}

void NoBareNew(py::handle cls, const std::string& how) {
  auto* type = reinterpret_cast<PyTypeObject*>(cls.ptr());
  type->tp_new = &NewForInit;  // so object.__new__(cls) is refused as unsafe too
  RefuseBareNew(cls, PublicName(cls) +
                         ".__new__: an object without __init__ would be empty: "
                         "make one with " +
                         how);
}

void RaisePendingInterrupt() {
  if (RestoreInterrupt(false)) throw py::error_already_set();
}

std::filesystem::path CurrentFolder() {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::current_path(ec);
  return ec ? std::filesystem::path() : p;
}

void CheckWrites(const std::string& what, const InputFiles& inputs,
                 const std::vector<FileUse>& outputs) {
  // the inputs' relative paths from their folder, if the current one is another now
  std::vector<FileUse> uses = inputs.uses;
  const std::filesystem::path now = CurrentFolder();
  if (!inputs.cwd.empty() && now != inputs.cwd)
    for (FileUse& u : uses)
      if (!u.path.empty() && u.path.is_relative()) u.path = inputs.cwd / u.path;
  CheckOutputs(what, uses, outputs);
}

std::string TypeName(py::handle v) {
  if (v.is_none()) return "None";
  return py::str(py::type::of(v).attr("__name__")).cast<std::string>();
}

double Number(py::handle v, const std::string& what) {
  if (v.is_none() || py::isinstance<py::bool_>(v) || py::isinstance<py::str>(v) ||
      py::isinstance<py::bytes>(v) || !PyNumber_Check(v.ptr()) || PyComplex_Check(v.ptr()))
    throw py::type_error(fmt::format("{}: expected a number, got {}", what, TypeName(v)));
  const double x = PyFloat_AsDouble(v.ptr());
  if (x == -1.0 && PyErr_Occurred()) {
    if (PyErr_ExceptionMatches(PyExc_OverflowError)) {
      PyErr_Clear();
      throw InputError(fmt::format("{}: expected a finite number, got {}", what,
                                   ShortenValue(py::str(v).cast<std::string>())));
    }
    if (PyErr_ExceptionMatches(PyExc_TypeError)) throw py::error_already_set();
    PyErr_Clear();
    throw py::type_error(fmt::format("{}: expected a number, got {}", what, TypeName(v)));
  }
  if (!std::isfinite(x))
    throw InputError(fmt::format("{}: expected a finite number, got {}", what, FormatNumber(x)));
  return x;
}

long Integer(py::handle v, const std::string& what, long min, long max,
             const std::string& expected) {
  // an int or a NumPy integer (__index__), not a bool or a float
  if (v.is_none() || py::isinstance<py::bool_>(v) || !PyIndex_Check(v.ptr()))
    throw py::type_error(fmt::format("{}: expected an integer, got {}", what, TypeName(v)));
  const py::object i = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long n = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (n == -1 && PyErr_Occurred()) throw py::error_already_set();
  if (overflow != 0 || n < min || n > max)
    throw InputError(fmt::format("{} {}: expected {}", what,
                                 ShortenValue(py::str(i).cast<std::string>()), expected));
  return static_cast<long>(n);
}

std::string Text(py::handle v, const std::string& what) {
  if (!py::isinstance<py::str>(v))
    throw py::type_error(fmt::format("{}: expected a string, got {}", what, TypeName(v)));
  return v.cast<std::string>();
}

void RaiseSimulationError(const std::string& message) {
  PyErr_SetString(g_simulation_error, message.c_str());
  throw py::error_already_set();
}

void Warn(const std::string& message, const char* category) {
  PyObject* cls = WarningClasses().at(category);
  if (PyErr_WarnEx(cls, message.c_str(), 1) != 0) throw py::error_already_set();
}

py::array ReadOnlyView(const double* data, std::size_t n, py::handle owner) {
  py::array a(py::dtype::of<double>(), {static_cast<py::ssize_t>(n)},
              {static_cast<py::ssize_t>(sizeof(double))}, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array_t<double> ToArray(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

std::string ReadConfigText(const std::filesystem::path& path) {
  // the command line's reader: a regular file of at most 2 GiB (a device or a FIFO is refused
  // at once, not read forever)
  return ReadInputFile(path, "config file");
}

py::dict ParseTomlText(const std::string& text) {
  return py::module_::import("tomllib").attr("loads")(text).cast<py::dict>();
}

}  // namespace tcpfinger::python

PYBIND11_MODULE(_tcpfinger, m) {
  using namespace tcpfinger::python;
  m.doc() =
      "tcpfinger: simulate, fit and analyse robotic fingers driven by TCP (nylon) artificial "
      "muscles.\n\n"
      "The Python interface of the tcpfinger C++ library (docs/python.md).";
  m.attr("__version__") = tcpfinger::kVersion;

  g_error = NewClass("tcpfinger.Error", "Base of every tcpfinger error.", PyExc_Exception);
  g_input_error =
      NewClass("tcpfinger.InputError",
               "Bad input: a config, CSV or argument value that is missing, malformed or not "
               "physical. The message is the command line's one error line (without 'error: ').",
               Bases(g_error, PyExc_ValueError));
  g_simulation_error =
      NewClass("tcpfinger.SimulationError",
               "A run that cannot go on (non-finite state, solver failure, the temperature "
               "limit with stop_at_max_temperature); the message says when and why.",
               Bases(g_error, PyExc_RuntimeError));
  AddClass(m, "Error", g_error);
  AddClass(m, "InputError", g_input_error);
  AddClass(m, "SimulationError", g_simulation_error);
  const struct {
    const char* name;
    const char* qualified;
    PyObject* base;
    const char* doc;
  } warnings[] = {
      {"NoEffectWarning", "tcpfinger.NoEffectWarning", PyExc_UserWarning,
       "A value that cannot change a run of the config (a muscle value with a force input, ...)."},
      {"SimulationWarning", "tcpfinger.SimulationWarning", PyExc_RuntimeWarning,
       "A run crossed the temperature limit, stopped there, or some runs of a plan failed."},
      {"FitWarning", "tcpfinger.FitWarning", PyExc_UserWarning,
       "A fit warning: not converged, at a bound, not identifiable, strongly correlated, ..."},
  };
  for (const auto& w : warnings) {
    PyObject* cls = NewClass(w.qualified, w.doc, w.base);
    WarningClasses()[w.name] = cls;
    AddClass(m, w.name, cls);
  }
  py::register_exception_translator(&TranslateExceptions);
  // pybind11's base of every class: its allocation (reached by copyreg, see ObjectNew) safe
  reinterpret_cast<PyTypeObject*>(py::detail::get_internals().instance_base)->tp_new = &ObjectNew;
  g_main_thread =
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  tcpfinger::SetInterruptCheck(&PythonInterruptCheck);

  BindConfig(m);
  BindRun(m);
  BindAnalysis(m);
  BindGsa(m);
}
