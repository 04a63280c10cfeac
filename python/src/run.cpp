// simulate(), its Result, the dynamics functions and the Simulator (step with an external input).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/integration/stepped_run.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/kinematics.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/mat.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::python {

namespace {

// --- simulate ------------------------------------------------------------------------------

struct PyResult {
  PyConfigPtr config;  // the config of the run (a copy: later changes do not reach it)
  Table table;
  SolverStats stats;
  std::vector<std::string> warnings;
  bool stopped_early = false;
  std::string stop_reason;
  InputFiles inputs;  // the files the run read: no write of the result may replace them

  const Column& At(const std::string& name) const {
    if (const Column* c = table.Find(name)) return *c;
    std::string names;
    for (const auto& col : table.columns) names += (names.empty() ? "" : ", ") + col.name;
    throw py::key_error(fmt::format("'{}': no such column (columns: {})", name, names));
  }
  /// with `csv`, the CSV's SHA-256 (written beside OUT.csv, as simulate -o OUT.csv)
  std::string Record(std::optional<std::string_view> csv = std::nullopt) const {
    return RunRecord(*config->config, std::string(kCommandPrefix) + "tcpfinger.simulate", csv);
  }
};
using PyResultPtr = std::shared_ptr<PyResult>;

// OUT (added to the set by `add`, which returns the CSV text the record's csv_sha256 is of, if
// any) and its run record OUT.config.toml beside it (not beside a device or FIFO), as
// `tcpfinger simulate -o OUT`: after the command line's clash checks (neither may be a file the
// run read, e.g. its config or an [input] CSV, nor the other), and as one output set (both new,
// or both as they were: io/files.hpp OutputSet)
template <class Add>
void WriteWithRecord(const PyResult& r, const char* what, const std::filesystem::path& path,
                     bool record, Add&& add) {
  std::vector<FileUse> uses;
  if (record)
    AddRunOutputs(uses, path, "path");
  else
    uses.push_back({path, "path"});
  CheckWrites(what, r.inputs, uses);
  OutputSet outputs;
  const std::optional<std::string> csv = add(outputs);
  if (record && !IsInPlaceOutput(path))
    outputs.Add(RunRecordPath(path),
                r.Record(csv ? std::optional<std::string_view>(*csv) : std::nullopt));
  outputs.Commit();
}

PyResultPtr RunSimulate(const PyConfigPtr& cfg, py::object times) {
  auto res = std::make_shared<PyResult>();
  res->config = CopyConfig(*cfg);
  res->inputs = cfg->Inputs();
  const std::shared_ptr<const FingerSystem> system = cfg->System();
  const std::shared_ptr<const Config> config = cfg->config;
  std::vector<double> tv;
  const bool sampled = !times.is_none();
  if (sampled) tv = Doubles(times, "times", cfg->name());
  {
    py::gil_scoped_release release;
    const SimulationResult r =
        sampled ? Simulate(*system, StartState(*system, *config), config->simulation, tv)
                : Simulate(*system, *config);
    res->table = MakeTable(*system, r);
    res->stats = r.stats;
    res->warnings = r.warnings;
    res->stopped_early = r.stopped_early;
    res->stop_reason = r.stop_reason;
  }
  RaisePendingInterrupt();
  // as the command line's warning lines
  for (const auto& w : res->warnings) Warn(cfg->name() + ": " + w, "SimulationWarning");
  if (res->stopped_early)
    Warn(cfg->name() + ": run stopped: " + res->stop_reason, "SimulationWarning");
  return res;
}

// --- dynamics ------------------------------------------------------------------------------

using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Batch {
  Rows3 rows;
  bool single = true;  // given as shape (3,)
};

// "(4,)", "(2, 3)": a shape for messages
std::string ShapeText(const py::ssize_t* shape, py::ssize_t ndim) {
  std::string text;
  for (py::ssize_t i = 0; i < ndim; ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  if (ndim == 1) text += ",";
  return "(" + text + ")";
}

bool BatchShape(const py::ssize_t* shape, py::ssize_t ndim) {
  return (ndim == 1 && shape[0] == 3) || (ndim == 2 && shape[1] == 3);
}

Batch ToBatch(py::handle a, const char* fn, const char* what) {
  if (a.is_none() || py::isinstance<py::str>(a) || py::isinstance<py::bytes>(a))
    throw py::type_error(
        fmt::format("{}: {}: expected an array of numbers, got {}", fn, what, TypeName(a)));
  // a NumPy array's shape before it is copied (no copy of a huge array of the wrong shape)
  if (py::isinstance<py::array>(a)) {
    const auto given = py::reinterpret_borrow<py::array>(a);
    if (!BatchShape(given.shape(), given.ndim()))
      throw InputError(fmt::format("{}: {}: expected shape (3,) or (N, 3), got {}", fn, what,
                                   ShapeText(given.shape(), given.ndim())));
  }
  const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!arr) throw InputError(fmt::format("{}: {}: expected an array of numbers", fn, what));
  if (!BatchShape(arr.shape(), arr.ndim()))
    throw InputError(fmt::format("{}: {}: expected shape (3,) or (N, 3), got {}", fn, what,
                                 ShapeText(arr.shape(), arr.ndim())));
  Batch b;
  if (arr.ndim() == 1) {
    b.rows = Eigen::Map<const Rows3>(arr.data(), 1, 3);
  } else {
    b.single = false;
    b.rows = Eigen::Map<const Rows3>(arr.data(), arr.shape(0), 3);
  }
  // a NaN in would be a NaN out: refused, as every input
  for (Eigen::Index i = 0; i < b.rows.rows(); ++i)
    for (int j = 0; j < 3; ++j)
      if (!std::isfinite(b.rows(i, j)))
        throw InputError(
            fmt::format("{}: {}{}: {} is not a finite number", fn, what,
                        b.single ? fmt::format("[{}]", j) : fmt::format("[{}, {}]", i, j),
                        FormatNumber(b.rows(i, j))));
  return b;
}

// rows of several arguments: each (3,) or (N, 3) with one N
Eigen::Index CommonRows(const char* fn, std::initializer_list<const Batch*> batches) {
  Eigen::Index n = 1;
  for (const Batch* b : batches)
    if (!b->single) {
      if (n != 1 && b->rows.rows() != n)
        throw InputError(fmt::format("{}: the (N, 3) arguments have different N: {} and {}", fn, n,
                                     b->rows.rows()));
      n = b->rows.rows();
    }
  return n;
}

bool AllSingle(std::initializer_list<const Batch*> batches) {
  for (const Batch* b : batches)
    if (!b->single) return false;
  return true;
}

Eigen::Vector3d Row(const Batch& b, Eigen::Index i) {
  return b.rows.row(b.single ? 0 : i).transpose();
}

py::array_t<double> Vectors(const Rows3& out, bool single) {
  if (single) {
    py::array_t<double> a(3);
    std::copy(out.data(), out.data() + 3, a.mutable_data());
    return a;
  }
  py::array_t<double> a({out.rows(), Eigen::Index{3}});
  std::copy(out.data(), out.data() + out.size(), a.mutable_data());
  return a;
}

template <class F>
py::array_t<double> MapVectors(const char* fn, const Batch& a, const Batch& b, const Batch& c,
                               F&& f) {
  const Eigen::Index n = CommonRows(fn, {&a, &b, &c});
  Rows3 out(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) out.row(i) = f(Row(a, i), Row(b, i), Row(c, i)).transpose();
  return Vectors(out, AllSingle({&a, &b, &c}));
}

const FingerModel& Model(const PyConfigPtr& cfg, std::shared_ptr<const FingerSystem>& keep) {
  keep = cfg->System();
  return keep->finger();
}

// --- Simulator -----------------------------------------------------------------------------

class PySimulator {
 public:
  explicit PySimulator(const PyConfigPtr& cfg)
      : config_(CopyConfig(*cfg)), run_(*config_->config, config_->name() + " (Simulator.step)") {
    const Config& c = *config_->config;
    const FingerSystem& system = run_.system();
    for (int a = 0; a < system.num_actuators(); ++a)
      if (const double delay = system.actuator(a).delay; delay > 0)
        throw InputError(fmt::format(
            "{}: {}muscle.dead_time = {} s: Simulator.step holds the input for one step only "
            "and cannot delay it; use simulate(), or muscle.dead_time = 0",
            config_->name(), c.actuator_form() ? fmt::format("actuator[{}].", a) : "",
            FormatNumber(delay)));
    for (const auto& spec : OutputColumns(system)) columns_.push_back(spec.name);
    for (int a = 0; a < system.num_actuators(); ++a) actuators_.push_back(system.actuator(a).name);
  }

  void Reset() {
    run_.Reset();
    warned_ = false;
  }

  // u: a number (one actuator), a sequence with one value per actuator (in their order), or a
  // dict {actuator name: value} naming each actuator once
  std::vector<double> Inputs(py::handle u) const {
    const std::string context = config_->name() + " (Simulator.step)";
    const int n = run_.num_actuators();
    if (py::isinstance<py::dict>(u)) {
      const auto d = py::reinterpret_borrow<py::dict>(u);
      std::vector<double> v(static_cast<std::size_t>(n), 0.0);
      std::vector<char> given(v.size(), 0);
      for (auto [key, value] : d) {
        const std::string name = Text(key, context + ": u: a key");
        const auto it = std::find(actuators_.begin(), actuators_.end(), name);
        if (name.empty() || it == actuators_.end())
          throw InputError(fmt::format("{}: u: no actuator named '{}' (the actuators: {})", context,
                                       EscapeControl(name), ActuatorList()));
        const auto a = static_cast<std::size_t>(it - actuators_.begin());
        v[a] = py::cast<double>(value);
        given[a] = 1;
      }
      for (std::size_t a = 0; a < v.size(); ++a)
        if (!given[a])
          throw InputError(
              fmt::format("{}: u: no value for actuator '{}' (expected one for each "
                          "of {})",
                          context, actuators_[a], ActuatorList()));
      return v;
    }
    const bool sequence =
        (py::isinstance<py::sequence>(u) && !py::isinstance<py::str>(u) &&
         !py::isinstance<py::bytes>(u)) ||
        (py::isinstance<py::array>(u) && py::reinterpret_borrow<py::array>(u).ndim() > 0);
    if (sequence) return Doubles(u, "u", context, 4 * kMaxActuators, false);
    if (n > 1)
      throw InputError(fmt::format(
          "{}: u: the config has {} actuators ({}): expected a sequence of {} input values, one "
          "per actuator in that order, or a dict of them by name",
          context, n, ActuatorList(), n));
    return {py::cast<double>(u)};
  }

  py::dict Step(py::handle u, double dt) {
    const std::vector<double> inputs = Inputs(u);
    const double t_begin = run_.t();
    Table table;
    const SimulationResult* step = nullptr;
    {
      py::gil_scoped_release release;
      step = &run_.Step(inputs, dt);
      table = MakeTable(run_.step_system(), *step);
    }
    const SimulationResult& r = *step;
    RaisePendingInterrupt();
    py::dict out;
    for (const auto& col : table.columns) out[py::str(col.name)] = col.values.back();
    out["t"] = run_.t();
    if (!r.warnings.empty() && !warned_) {
      warned_ = true;
      Warn(fmt::format("{}: {} (of the step from t = {:.6g} s)", config_->name(),
                       r.warnings.front(), t_begin),
           "SimulationWarning");
    }
    if (r.stopped_early)
      RaiseSimulationError(fmt::format("{}: run stopped: {} (of the step from t = {:.6g} s)",
                                       config_->name(), r.stop_reason, t_begin));
    return out;
  }

  double t() const { return run_.t(); }
  py::array_t<double> StateArray() const {
    const int size = run_.system().size();
    py::array_t<double> a(size);
    std::copy(run_.state().data(), run_.state().data() + size, a.mutable_data());
    return a;
  }
  py::array_t<double> Segment(int first) const {
    py::array_t<double> a(3);
    std::copy(run_.state().data() + first, run_.state().data() + first + 3, a.mutable_data());
    return a;
  }
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::string>& actuators() const { return actuators_; }
  const PyConfigPtr& config() const { return config_; }

 private:
  std::string ActuatorList() const {
    std::string list;
    for (const auto& a : actuators_) list += (list.empty() ? "" : ", ") + a;
    return list;
  }

  PyConfigPtr config_;
  SteppedRun run_;
  bool warned_ = false;
  std::vector<std::string> columns_;
  std::vector<std::string> actuators_;  // their names, in config order ("" for the single form)
};

}  // namespace

void BindRun(py::module_& m) {
  py::class_<SolverStats>(m, "SolverStats",
                          "Solver statistics of a run (the command line's --stats).")
      .def_readonly("steps", &SolverStats::steps, "accepted steps")
      .def_readonly("rhs_evals", &SolverStats::rhs_evals,
                    "right-hand-side evaluations (with Jacobian estimates)")
      .def_readonly("rejected", &SolverStats::rejected,
                    "error-test failures (rk45, bdf, rosenbrock)")
      .def_readonly("jac_evals", &SolverStats::jac_evals, "Jacobian evaluations (bdf, rosenbrock)")
      .def_readonly("segments", &SolverStats::segments, "smooth segments between input breakpoints")
      .def("__repr__", [](const SolverStats& s) {
        return fmt::format(
            "SolverStats(steps={}, rhs_evals={}, rejected={}, jac_evals={}, segments={})", s.steps,
            s.rhs_evals, s.rejected, s.jac_evals, s.segments);
      });

  py::class_<PyResult, PyResultPtr> res(m, "Result", R"doc(
The output of simulate(): every output column of docs/output.md as a read-only NumPy array under
its CSV name (res["q1"], or res.q1, res.t), the solver statistics, warnings and the run record.
)doc");
  res.def(
      "__getitem__",
      [](py::object self, const std::string& name) {
        const PyResult& r = self.cast<const PyResult&>();
        const Column& c = r.At(name);
        return ReadOnlyView(c.values.data(), c.values.size(), self);
      },
      py::arg("name"), "The column `name` (a CSV column name) as a read-only NumPy array.");
  res.def("__getattr__", [](py::object self, const std::string& name) {
    const PyResult& r = self.cast<const PyResult&>();
    const Column* c = r.table.Find(name);
    if (!c)
      throw py::attribute_error(
          fmt::format("'Result' object has no attribute or column '{}'", name));
    return ReadOnlyView(c->values.data(), c->values.size(), self);
  });
  res.def("__contains__",
          [](const PyResult& r, const std::string& name) { return r.table.Find(name) != nullptr; });
  res.def(
      "__len__", [](const PyResult& r) { return r.table.rows(); }, "The number of samples (rows).");
  res.def("__iter__", [](const PyResult& r) {
    py::list names;
    for (const auto& c : r.table.columns) names.append(c.name);
    return py::iter(names);
  });
  res.def(
      "keys",
      [](const PyResult& r) {
        std::vector<std::string> names;
        for (const auto& c : r.table.columns) names.push_back(c.name);
        return names;
      },
      "The column names, in CSV order.");
  res.def_property_readonly(
      "columns",
      [](const PyResult& r) {
        std::vector<std::string> names;
        for (const auto& c : r.table.columns) names.push_back(c.name);
        return names;
      },
      "The column names, in CSV order.");
  res.def_property_readonly(
      "units",
      [](const PyResult& r) {
        py::dict d;
        for (const auto& c : r.table.columns) d[py::str(c.name)] = c.unit;
        return d;
      },
      "Each column's unit (docs/output.md).");
  res.def_property_readonly(
      "stats", [](const PyResult& r) { return r.stats; }, "SolverStats of the run.");
  res.def_readonly("warnings", &PyResult::warnings,
                   "Warnings of the run (e.g. the temperature limit crossed, when).");
  res.def_readonly(
      "stopped_early", &PyResult::stopped_early,
      "True if the run stopped at the temperature limit (muscle.stop_at_max_temperature).");
  res.def_readonly("stop_reason", &PyResult::stop_reason, "Why it stopped early.");
  res.def_readonly("config", &PyResult::config, "The config of the run (a copy).");
  res.def_property_readonly(
      "run_record", [](const PyResult& r) { return r.Record(); },
      "The run record: the resolved config as TOML with the program version, as OUT.config.toml.");
  res.def(
      "to_numpy",
      [](const PyResult& r) {
        const auto n = static_cast<py::ssize_t>(r.table.rows()),
                   k = static_cast<py::ssize_t>(r.table.columns.size());
        py::array_t<double> a({n, k});
        auto v = a.mutable_unchecked<2>();
        for (py::ssize_t j = 0; j < k; ++j)
          for (py::ssize_t i = 0; i < n; ++i)
            v(i, j) =
                r.table.columns[static_cast<std::size_t>(j)].values[static_cast<std::size_t>(i)];
        return a;
      },
      "All columns as one (rows, columns) array, in CSV order.");
  res.def(
      "to_csv",
      [](const PyResult& r, std::optional<std::filesystem::path> path, bool record) -> py::object {
        const std::string csv = ToCsv(r.table);
        if (!path) return py::str(csv);
        // the record of OUT.csv holds the CSV's SHA-256 (docs/output.md)
        WriteWithRecord(r, "Result.to_csv", *path, record,
                        [&](OutputSet& outputs) -> std::optional<std::string> {
                          outputs.Add(*path, csv);
                          if (path->extension() == ".csv") return csv;
                          return std::nullopt;
                        });
        return py::none();
      },
      py::arg("path") = py::none(), py::arg("record") = true, R"doc(
The CSV text of `tcpfinger simulate` (the same bytes). With a path, writes it there (whole or not
at all) and, unless record=False, the run record beside it (OUT.config.toml), as simulate -o OUT.
)doc");
  res.def(
      "to_mat",
      [](const PyResult& r, const std::filesystem::path& path, const std::string& format,
         bool record) {
        const MatFormat f = ParseMatFormat(format, "format");
        WriteWithRecord(r, "Result.to_mat", path, record,
                        [&](OutputSet& outputs) -> std::optional<std::string> {
                          WriteMatTable(outputs, path, r.table, r.Record(), f);
                          return std::nullopt;
                        });
      },
      py::arg("path"), py::arg("format") = "5", py::arg("record") = true, R"doc(
Writes a MATLAB MAT-file, as `tcpfinger simulate -o OUT.mat`: every column as an n x 1 vector,
column_names, column_units, variable_names and run_record (docs/output.md). format "5" (default;
scipy.io.loadmat reads it) or "7.3" (HDF5). Unless record=False also OUT.config.toml.
)doc");
  res.def("__repr__", [](const PyResult& r) {
    return fmt::format("<tcpfinger.Result {}: {} samples x {} columns, {} steps{}>",
                       r.config->name(), r.table.rows(), r.table.columns.size(), r.stats.steps,
                       r.stopped_early ? ", stopped early" : "");
  });

  m.def("simulate", &RunSimulate, py::arg("config").none(false), py::arg("times") = py::none(),
        R"doc(
Runs `config` as `tcpfinger simulate` does (the same numbers, bit for bit) and returns a Result.
`times` (optional): sample times instead of every output_dt, e.g. a measurement's; from 0 s,
strictly increasing, at most simulation.duration. The GIL is released while it runs. Warnings
(temperature limit) are SimulationWarning; a run that cannot go on raises SimulationError.
)doc");

  // dynamics (model/dynamics.hpp): q, dq, tau as (3,) or (N, 3)
  m.def(
      "dynamics",
      [](const PyConfigPtr& cfg, py::handle q, py::handle dq, py::handle tau) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        return MapVectors(
            "dynamics", ToBatch(q, "dynamics", "q"), ToBatch(dq, "dynamics", "dq"),
            ToBatch(tau, "dynamics", "tau"),
            [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
              return CalcForwardDynamics(model, a, b, c);
            });
      },
      py::arg("config").none(false), py::arg("q"), py::arg("dq"), py::arg("tau"), R"doc(
Joint accelerations q'' (rad/s^2) for joint angles q (rad), velocities dq (rad/s) and joint
torques tau (N m), for the config's finger.model: full: D^-1 (tau - C q' - phi - c_d q');
paper: diag(D)^-1 (tau - phi - c_d q') (docs/equations.md). Each argument (3,) or (N, 3).
The tendon's torques for a force F are tendon_torques(config, F).
)doc");
  m.def(
      "inverse_dynamics",
      [](const PyConfigPtr& cfg, py::handle q, py::handle dq, py::handle ddq) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        return MapVectors(
            "inverse_dynamics", ToBatch(q, "inverse_dynamics", "q"),
            ToBatch(dq, "inverse_dynamics", "dq"), ToBatch(ddq, "inverse_dynamics", "ddq"),
            [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
              return CalcInverseDynamics(model, a, b, c);
            });
      },
      py::arg("config").none(false), py::arg("q"), py::arg("dq"), py::arg("ddq"),
      "Joint torques D q'' + C q' + phi + c_d q' (N m) of the full model; each argument (3,) or "
      "(N, 3).");
  m.def(
      "mass_matrix",
      [](const PyConfigPtr& cfg, py::handle q) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        const Batch b = ToBatch(q, "mass_matrix", "q");
        const Eigen::Index n = b.rows.rows();
        py::array_t<double> out = b.single
                                      ? py::array_t<double>({3, 3})
                                      : py::array_t<double>({n, Eigen::Index{3}, Eigen::Index{3}});
        double* p = out.mutable_data();
        for (Eigen::Index i = 0; i < n; ++i) {
          const Eigen::Matrix3d d = CalcMassMatrix(model, Row(b, i));
          for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) *p++ = d(r, c);
        }
        return out;
      },
      py::arg("config").none(false), py::arg("q"),
      "The inertia matrix D(q) (kg m^2), symmetric positive definite: (3, 3) for q of shape (3,), "
      "(N, 3, 3) for (N, 3).");
  m.def(
      "coriolis_torques",
      [](const PyConfigPtr& cfg, py::handle q, py::handle dq) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        const Batch bq = ToBatch(q, "coriolis_torques", "q"),
                    bd = ToBatch(dq, "coriolis_torques", "dq");
        return MapVectors("coriolis_torques", bq, bd, bq,
                          [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d&) { return CalcCoriolisTorques(model, a, b); });
      },
      py::arg("config").none(false), py::arg("q"), py::arg("dq"),
      "Coriolis and centrifugal torques C(q, q') q' (N m).");
  m.def(
      "potential_gradient",
      [](const PyConfigPtr& cfg, py::handle q) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        const Batch bq = ToBatch(q, "potential_gradient", "q");
        return MapVectors("potential_gradient", bq, bq, bq,
                          [&](const Eigen::Vector3d& a, const Eigen::Vector3d&,
                              const Eigen::Vector3d&) { return CalcPotentialGradient(model, a); });
      },
      py::arg("config").none(false), py::arg("q"), "phi(q) = gravity + spring torques (N m).");
  m.def(
      "tendon_torques",
      [](const PyConfigPtr& cfg, double force) {
        if (!std::isfinite(force))
          throw InputError(fmt::format("tendon_torques: force = {}: expected a finite force in N",
                                       FormatNumber(force)));
        std::shared_ptr<const FingerSystem> keep;
        const Eigen::Vector3d tau = CalcTendonTorques(Model(cfg, keep), force);
        return ToArray({tau[0], tau[1], tau[2]});
      },
      py::arg("config").none(false), py::arg("force"),
      "Joint torques F e [alpha, beta, gamma] (N m) of a tendon force F (N).");
  m.def(
      "joint_positions",
      [](const PyConfigPtr& cfg, py::handle q) {
        std::shared_ptr<const FingerSystem> keep;
        const FingerModel& model = Model(cfg, keep);
        const Batch b = ToBatch(q, "joint_positions", "q");
        if (!b.single) throw InputError("joint_positions: q: expected shape (3,)");
        const Eigen::Matrix<double, 2, 4> p = CalcJointPositions(model, Row(b, 0));
        py::array_t<double> out({4, 2});
        for (int j = 0; j < 4; ++j)
          for (int k = 0; k < 2; ++k) out.mutable_at(j, k) = p(k, j);
        return out;
      },
      py::arg("config").none(false), py::arg("q"),
      "Positions (m) of the MCP (origin), PIP and DIP joints and the fingertip, one (x, y) row "
      "each: shape (4, 2).");

  py::class_<PySimulator>(m, "Simulator", R"doc(
Advances a run step by step with an input computed outside, e.g. by a controller in Python:

    sim = tcpfinger.Simulator(cfg)            # from the config's start state
    while sim.t < 5.0:
        u = controller(sim.q, sim.dq)         # in the config's input quantity (N, W, V, A, deg C)
        out = sim.step(u, 0.01)               # u held for 0.01 s; the outputs at the step's end

With several actuators ([[actuator]] tables) u holds one value per actuator: a sequence in
their order (sim.actuators) or a dict by name, sim.step([1.0, 0.0], 0.01).

The model is built once; each step holds the inputs constant for dt and runs the config's
solver and tolerances for that one segment from the current state. step() returns every output
column (docs/output.md) at the step's end, t absolute. Not for a transfer-function muscle with a
dead time (it would need the input's history).
)doc")
      .def(py::init<const PyConfigPtr&>(), py::arg("config").none(false))
      // methods take the object by reference, never by pointer: an object made by
      // Simulator.__new__ without __init__ is then a TypeError, not a null dereference
      .def(
          "step", [](PySimulator& s, py::handle u, double dt) { return s.Step(u, dt); },
          py::arg("u"), py::arg("dt"),
          "Holds the input at u for dt seconds; returns {column: value} at the end of the step. "
          "u: a number for one actuator; with several, one value per actuator (a sequence in "
          "their order, or a dict by name), each in its input quantity.")
      .def(
          "reset", [](PySimulator& s) { s.Reset(); }, "Back to the start state at t = 0.")
      .def_property_readonly(
          "t", [](const PySimulator& s) { return s.t(); }, "Time, s.")
      .def_property_readonly(
          "q", [](const PySimulator& s) { return s.Segment(idx::kQ); }, "Joint angles, rad.")
      .def_property_readonly(
          "dq", [](const PySimulator& s) { return s.Segment(idx::kQd); },
          "Joint velocities, rad/s.")
      .def_property_readonly(
          "state", [](const PySimulator& s) { return s.StateArray(); },
          "The whole state vector (q, q', energy integrals, muscle states; docs/equations.md).")
      .def_property_readonly(
          "columns", [](const PySimulator& s) { return s.columns(); },
          "The names step() returns, in CSV order.")
      .def_property_readonly(
          "actuators", [](const PySimulator& s) { return s.actuators(); },
          "The actuators' names in config order, the order of step()'s u ([\"\"] for the "
          "single [tendon]/[muscle]/[input] form).")
      .def_property_readonly(
          "config", [](const PySimulator& s) { return s.config(); },
          "The config it runs (a copy).");
  for (const char* name : {"SolverStats", "Result"}) NoPythonConstructor(m.attr(name));
  NoBareNew(m.attr("Simulator"), "Simulator(config)");
}

}  // namespace tcpfinger::python
