// fit(), sweep(), sensitivity() and their results: the library's analysis, as the command line
// runs it, with the GIL released and the C++ threads (OpenMP) doing the runs.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <optional>

#include "common.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/mat_outputs.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/analysis/sweep.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::python {

namespace {

using namespace tcpfinger::analysis;

// --- the table of an analysis: the config's own, or a dict ---------------------------------

// The config whose [<name>] table an analysis runs, and whether that table's text was made here
// (messages then show no line:column): the config as it is (its table read with it, with its
// set() values), or, with `table` given (a dict), that table in its place.
std::pair<Config, bool> TableConfig(const PyConfig& cfg, const char* name, py::object table) {
  if (table.is_none()) return {*cfg.config, cfg.generated};
  py::dict doc;
  doc[name] = table;
  const std::string text = TomlDocument(doc, cfg.name());
  return {WithoutPosition(
              cfg.name(), cfg.name(),
              [&] { return WithAnalysisTable(*cfg.config, name, text, cfg.config->source); }),
          true};
}

template <class F>
auto Parse(const PyConfig& cfg, bool generated, F&& f) -> decltype(f()) {
  if (!generated) return f();
  return WithoutPosition(cfg.name(), cfg.name(), f);
}

// threads= of a sweep, sensitivity or fit: 0 (every core) to kMaxThreads, as --threads
int Threads(py::handle threads) {
  return static_cast<int>(Integer(threads, "threads", 0, kMaxThreads,
                                  fmt::format("0 (every core) to {}", kMaxThreads)));
}

ParallelOptions Options(py::object threads, py::object shard) {
  ParallelOptions o;
  if (!threads.is_none()) o.threads = Threads(threads);
  if (!shard.is_none()) o.shard = ParseShard(Text(shard, "shard"), "shard");
  return o;
}

void WarnUnusedParameters(const char* what, const Config& base,
                          const std::vector<std::string>& paths) {
  for (const auto& p : paths)
    if (const auto why = UnusedConfigValue(base, p))
      Warn(fmt::format("{} parameter {} has no effect: {}", what, p, *why), "NoEffectWarning");
}

void WarnFailedRuns(const char* what, const RunTable& t) {
  long failed = 0, stopped = 0;
  for (const auto& o : t.outcomes)
    if (o.status == RunStatus::kFailed)
      ++failed;
    else if (o.status == RunStatus::kStopped)
      ++stopped;
  if (failed + stopped > 0)
    Warn(fmt::format("{}: {} run(s) failed (outputs nan), {} stopped at the temperature limit",
                     what, failed, stopped),
         "SimulationWarning");
}

// `text`, written to `path` if given, after the command line's clash checks (no input of the
// computation, e.g. its config, is replaced)
std::string Slurp(const char* what, const InputFiles& inputs,
                  const std::optional<std::filesystem::path>& path, const std::string& text) {
  if (path) {
    CheckWrites(what, inputs, {{*path, "path"}});
    WriteFileAtomic(*path, text);
  }
  return text;
}

// --- Runs -------------------------------------------------------------------------------------

struct PyRuns {
  RunTable table;
  InputFiles inputs;  // the files the plan read: no write replaces them

  py::array_t<double> Column(std::size_t index, bool output) const {
    py::array_t<double> a(static_cast<py::ssize_t>(table.rows()));
    for (std::size_t r = 0; r < table.rows(); ++r)
      a.mutable_at(static_cast<py::ssize_t>(r)) =
          output ? table.outcomes[r].values[index] : table.parameters[r][index];
    return a;
  }
  py::object Get(const std::string& name) const {
    if (name == "run") {
      py::array_t<long> a(static_cast<py::ssize_t>(table.rows()));
      for (std::size_t r = 0; r < table.rows(); ++r)
        a.mutable_at(static_cast<py::ssize_t>(r)) = table.run[r];
      return a;
    }
    if (name == "status") return py::cast(Statuses());
    for (std::size_t j = 0; j < table.parameter_names.size(); ++j)
      if (table.parameter_names[j] == name) return Column(j, false);
    for (std::size_t j = 0; j < table.output_names.size(); ++j)
      if (table.output_names[j] == name) return Column(j, true);
    throw py::key_error(
        fmt::format("'{}': no such column (columns: {})", name, fmt::join(Columns(), ", ")));
  }
  std::vector<std::string> Columns() const {
    std::vector<std::string> c = {"run"};
    c.insert(c.end(), table.parameter_names.begin(), table.parameter_names.end());
    c.insert(c.end(), table.output_names.begin(), table.output_names.end());
    c.push_back("status");
    return c;
  }
  std::vector<std::string> Statuses() const {
    std::vector<std::string> s;
    for (const auto& o : table.outcomes) s.push_back(RunStatusName(o.status));
    return s;
  }
};

// --- Sensitivity ------------------------------------------------------------------------------

struct PySensitivity {
  std::vector<SensitivityEntry> entries;
  double percent = 0.0;
  std::shared_ptr<PyRuns> runs;
  InputFiles inputs;

  template <class F>
  py::array_t<double> Numbers(F&& f) const {
    py::array_t<double> a(static_cast<py::ssize_t>(entries.size()));
    for (std::size_t i = 0; i < entries.size(); ++i)
      a.mutable_at(static_cast<py::ssize_t>(i)) = f(entries[i]);
    return a;
  }
};

// --- Fit --------------------------------------------------------------------------------------

struct PyFit {
  FitProblem problem;
  FitResult result;
  std::string command;
  InputFiles inputs;  // the config, the measured CSVs, the input CSVs: no write replaces them
};

py::array_t<double> Vec(const Eigen::VectorXd& v) {
  return ToArray(std::vector<double>(v.data(), v.data() + v.size()));
}

py::array_t<double> Mat(const Eigen::MatrixXd& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}

std::shared_ptr<PyFit> RunFit(const PyConfigPtr& cfg, py::object table, py::object starts,
                              py::object threads, py::object callback) {
  auto out = std::make_shared<PyFit>();
  out->command = std::string(kCommandPrefix) + "tcpfinger.fit";
  // as `tcpfinger fit FILE --set ...`: the config with its set() values and its [fit] table
  const auto with = TableConfig(*cfg, "fit", table);
  out->problem = Parse(*cfg, with.second, [&] { return MakeFitProblem(with.first); });
  out->inputs.cwd = cfg->cwd;
  AddFitInputs(out->inputs.uses, cfg->config->source, out->problem);
  if (!starts.is_none())
    out->problem.options.starts = static_cast<int>(
        Integer(starts, "starts", 1, kMaxStarts, fmt::format("1 to {}", kMaxStarts)));
  if (!threads.is_none()) out->problem.options.threads = Threads(threads);
  if (!callback.is_none() && !PyCallable_Check(callback.ptr()))
    throw py::type_error(
        fmt::format("fit: callback: expected a function, got {}", TypeName(callback)));
  // a Python callback is called with the GIL; an exception in it (KeyboardInterrupt too) stops
  // the fit, as Ctrl-C does, and is raised
  FitCallback progress;
  bool failed = false;
  if (!callback.is_none()) {
    progress = [&callback, &failed](const FitIteration& it) {
      py::gil_scoped_acquire gil;
      if (failed) return;
      try {
        py::dict d;
        d["start"] = it.start;
        d["starts"] = it.starts;
        d["iteration"] = it.iteration;
        d["cost"] = it.cost;
        d["gradient_max_norm"] = it.gradient_max_norm;
        d["step_norm"] = it.step_norm;
        d["step_successful"] = it.step_successful;
        callback(d);
      } catch (py::error_already_set& e) {
        failed = true;
        e.restore();
        StopWithCurrentError();
      }
    };
  }
  {
    py::gil_scoped_release release;
    out->result = Fit(out->problem, progress);
  }
  RaisePendingInterrupt();
  for (const auto& w : out->result.warnings) Warn(w, "FitWarning");
  return out;
}

}  // namespace

void BindAnalysis(py::module_& m) {
  py::class_<PyRuns, std::shared_ptr<PyRuns>>(m, "Runs", R"doc(
The table of runs of a sweep (or of a sensitivity plan), as the command line's CSV: one row per
run with its parameter values, outputs and status. runs["peak_q1"], runs["finger.stiffness[0]"],
runs["run"] and runs["status"] give columns.
)doc")
      .def("__getitem__", &PyRuns::Get, py::arg("name"), "A column by its CSV name.")
      .def("__len__", [](const PyRuns& r) { return r.table.rows(); })
      .def_property_readonly("columns", &PyRuns::Columns, "The CSV header's names.")
      .def_property_readonly(
          "kind", [](const PyRuns& r) { return r.table.kind; }, "\"sweep\" or \"sensitivity\".")
      .def_property_readonly(
          "metadata", [](const PyRuns& r) { return r.table.metadata; },
          "Words that identify the plan.")
      .def_property_readonly(
          "total_runs", [](const PyRuns& r) { return r.table.total_runs; },
          "Runs of the whole plan.")
      .def_property_readonly(
          "shard",
          [](const PyRuns& r) { return fmt::format("{}/{}", r.table.shard.k, r.table.shard.n); },
          "The slice of the plan these runs are, \"K/N\".")
      .def_property_readonly("parameter_names",
                             [](const PyRuns& r) { return r.table.parameter_names; })
      .def_property_readonly("output_names", [](const PyRuns& r) { return r.table.output_names; })
      .def_property_readonly(
          "parameters",
          [](const PyRuns& r) {
            py::dict d;
            for (std::size_t j = 0; j < r.table.parameter_names.size(); ++j)
              d[py::str(r.table.parameter_names[j])] = r.Column(j, false);
            return d;
          },
          "{parameter path: values}.")
      .def_property_readonly(
          "outputs",
          [](const PyRuns& r) {
            py::dict d;
            for (std::size_t j = 0; j < r.table.output_names.size(); ++j)
              d[py::str(r.table.output_names[j])] = r.Column(j, true);
            return d;
          },
          "{output: values} (NaN for a failed run).")
      .def_property_readonly("status", &PyRuns::Statuses,
                             "\"ok\", \"stopped\" or \"failed\" per run.")
      .def_property_readonly(
          "messages",
          [](const PyRuns& r) {
            std::vector<std::string> s;
            for (const auto& o : r.table.outcomes) s.push_back(o.message);
            return s;
          },
          "Why each run stopped or failed (empty if ok).")
      .def(
          "to_csv",
          [](const PyRuns& r, std::optional<std::filesystem::path> path) {
            return Slurp("Runs.to_csv", r.inputs, path, RunTableCsv(r.table));
          },
          py::arg("path") = py::none(),
          "The CSV of `tcpfinger sweep -o` (the same bytes); written to `path` if given. Returns "
          "the text.")
      .def(
          "to_mat",
          [](const PyRuns& r, const std::filesystem::path& path, const std::string& format) {
            const MatFormat f = ParseMatFormat(format, "format");
            CheckWrites("Runs.to_mat", r.inputs, {{path, "path"}});
            WriteRunTableMat(path, r.table, f);
          },
          py::arg("path"), py::arg("format") = "5",
          "A MAT-file as `tcpfinger sweep -o OUT.mat` (docs/output.md).")
      .def("__repr__", [](const PyRuns& r) {
        return fmt::format("<tcpfinger.Runs {}: {} runs x {} parameters, {} outputs>", r.table.kind,
                           r.table.rows(), r.table.parameter_names.size(),
                           r.table.output_names.size());
      });

  m.def(
      "sweep",
      [](const PyConfigPtr& cfg, py::object table, py::object seed, py::object threads,
         py::object shard) {
        const auto with = TableConfig(*cfg, "sweep", table);
        const Config& base = *cfg->config;
        SweepSpec spec = Parse(*cfg, with.second, [&] { return MakeSweepSpec(with.first); });
        std::vector<std::string> paths;
        for (const auto& p : spec.parameters) paths.push_back(p.path);
        WarnUnusedParameters("sweep", base, paths);
        if (!seed.is_none()) {
          if (spec.method == SweepMethod::kGrid)
            throw InputError(
                "seed: does not apply to sweep.method = \"grid\" (a grid has no random samples)");
          spec.seed = static_cast<std::uint64_t>(
              Integer(seed, "seed", 0, std::numeric_limits<long>::max(), "an integer >= 0"));
        }
        const ParallelOptions options = Options(threads, shard);
        auto runs = std::make_shared<PyRuns>();
        runs->inputs.cwd = cfg->cwd;
        AddSweepInputs(runs->inputs.uses, base.source, base, spec);
        const std::shared_ptr<const Config> keep = cfg->config;
        const std::string context = cfg->name();
        {
          py::gil_scoped_release release;
          runs->table = RunSweep(*keep, spec, options, context);
        }
        RaisePendingInterrupt();
        WarnFailedRuns("sweep", runs->table);
        return runs;
      },
      py::arg("config").none(false), py::arg("sweep") = py::none(), py::kw_only(),
      py::arg("seed") = py::none(), py::arg("threads") = py::none(), py::arg("shard") = py::none(),
      R"doc(
Runs the config's [sweep] table (docs/analysis.md), or `sweep`, a dict with the same keys, as
`tcpfinger sweep` does: the same runs and numbers, in parallel on the C++ threads (`threads`: 0 =
every core) with the GIL released. `seed` overrides sweep.seed; `shard` ("K/N") runs one slice.
Returns the Runs table.
)doc");

  py::class_<PySensitivity, std::shared_ptr<PySensitivity>>(m, "Sensitivity", R"doc(
The ranked one-at-a-time sensitivities of `tcpfinger sensitivity`: one entry per output and
parameter, grouped by output, sorted by |S| within each (columns as in its CSV).
)doc")
      .def("__len__", [](const PySensitivity& s) { return s.entries.size(); })
      .def_readonly("percent", &PySensitivity::percent,
                    "The relative perturbation, %; 0 for exact derivatives (derivatives = "
                    "\"sensitivities\").")
      .def_readonly("runs", &PySensitivity::runs, "The table of runs behind it.")
      .def_property_readonly("output",
                             [](const PySensitivity& s) {
                               std::vector<std::string> v;
                               for (const auto& e : s.entries) v.push_back(e.output);
                               return v;
                             })
      .def_property_readonly("parameter",
                             [](const PySensitivity& s) {
                               std::vector<std::string> v;
                               for (const auto& e : s.entries) v.push_back(e.parameter);
                               return v;
                             })
      .def_property_readonly(
          "rank",
          [](const PySensitivity& s) {
            py::array_t<long> a(static_cast<py::ssize_t>(s.entries.size()));
            for (std::size_t i = 0; i < s.entries.size(); ++i)
              a.mutable_at(static_cast<py::ssize_t>(i)) = s.entries[i].rank;
            return a;
          },
          "1 = largest |S| for its output.")
      .def_property_readonly(
          "nominal",
          [](const PySensitivity& s) {
            return s.Numbers([](const SensitivityEntry& e) { return e.nominal; });
          })
      .def_property_readonly("y_nominal",
                             [](const PySensitivity& s) {
                               return s.Numbers([](const SensitivityEntry& e) { return e.y0; });
                             })
      .def_property_readonly(
          "y_minus",
          [](const PySensitivity& s) {
            return s.Numbers([](const SensitivityEntry& e) { return e.y_minus; });
          })
      .def_property_readonly("y_plus",
                             [](const PySensitivity& s) {
                               return s.Numbers([](const SensitivityEntry& e) { return e.y_plus; });
                             })
      .def_property_readonly("dy_dp",
                             [](const PySensitivity& s) {
                               return s.Numbers([](const SensitivityEntry& e) { return e.dy_dp; });
                             })
      .def_property_readonly(
          "sensitivity",
          [](const PySensitivity& s) {
            return s.Numbers([](const SensitivityEntry& e) { return e.s; });
          },
          "S = (dY/Y) / (dp/p) (NaN if Y0 = 0 or a run failed).")
      .def(
          "records",
          [](const PySensitivity& s) {
            py::list out;
            for (const auto& e : s.entries) {
              py::dict d;
              d["output"] = e.output;
              d["rank"] = e.rank;
              d["parameter"] = e.parameter;
              d["nominal"] = e.nominal;
              d["y_nominal"] = e.y0;
              d["y_minus"] = e.y_minus;
              d["y_plus"] = e.y_plus;
              d["dy_dp"] = e.dy_dp;
              d["sensitivity"] = e.s;
              out.append(d);
            }
            return out;
          },
          "One dict per entry (e.g. for pandas.DataFrame).")
      .def(
          "to_csv",
          [](const PySensitivity& s, std::optional<std::filesystem::path> path) {
            return Slurp("Sensitivity.to_csv", s.inputs, path,
                         SensitivityCsv(s.entries, s.percent));
          },
          py::arg("path") = py::none(),
          "The CSV of `tcpfinger sensitivity -o` (the same bytes); written to `path` if given.")
      .def(
          "to_json",
          [](const PySensitivity& s, std::optional<std::filesystem::path> path) {
            return Slurp("Sensitivity.to_json", s.inputs, path,
                         SensitivityJson(s.entries, s.percent));
          },
          py::arg("path") = py::none(),
          "The JSON of `tcpfinger sensitivity --json`; written to `path` if given.")
      .def(
          "to_mat",
          [](const PySensitivity& s, const std::filesystem::path& path, const std::string& format) {
            const MatFormat f = ParseMatFormat(format, "format");
            CheckWrites("Sensitivity.to_mat", s.inputs, {{path, "path"}});
            WriteSensitivityMat(path, s.entries, s.percent, f);
          },
          py::arg("path"), py::arg("format") = "5",
          "A MAT-file as `tcpfinger sensitivity -o OUT.mat`.")
      .def("__str__", [](const PySensitivity& s) { return SensitivityText(s.entries, s.percent); })
      .def("__repr__", [](const PySensitivity& s) {
        return fmt::format("<tcpfinger.Sensitivity: {} entries, +-{} %>", s.entries.size(),
                           FormatNumber(s.percent));
      });

  m.def(
      "sensitivity",
      [](const PyConfigPtr& cfg, py::object table, py::object threads) {
        const auto with = TableConfig(*cfg, "sensitivity", table);
        const Config& base = *cfg->config;
        const SensitivitySpec spec =
            Parse(*cfg, with.second, [&] { return MakeSensitivitySpec(with.first); });
        if (spec.method != SensitivityMethod::kOat)
          throw InputError(
              "tcpfinger.sensitivity: method = \"sobol\" and \"morris\" run from the command "
              "line (tcpfinger sensitivity CONFIG -o OUT.csv); in Python, tcpfinger.sobol and "
              "tcpfinger.morris take any function");
        WarnUnusedParameters("sensitivity", base, spec.parameters);
        const ParallelOptions options = Options(threads, py::none());
        auto out = std::make_shared<PySensitivity>();
        out->percent = spec.exact ? 0.0 : spec.percent;  // 0: exact derivatives
        out->runs = std::make_shared<PyRuns>();
        out->inputs.cwd = cfg->cwd;
        AddSensitivityInputs(out->inputs.uses, base.source, base, spec);
        out->runs->inputs = out->inputs;
        const std::shared_ptr<const Config> keep = cfg->config;
        const std::string context = cfg->name();
        if (spec.exact) {  // one run, no run table (an empty one)
          out->runs->table.kind = "sensitivity";
          {
            py::gil_scoped_release release;
            out->entries = ExactSensitivities(*keep, spec);
          }
          RaisePendingInterrupt();
          return out;
        }
        {
          py::gil_scoped_release release;
          out->runs->table = RunSensitivityPlan(*keep, spec, options, context);
          out->entries = Sensitivities(*keep, spec, out->runs->table);
        }
        RaisePendingInterrupt();
        WarnFailedRuns("sensitivity", out->runs->table);
        return out;
      },
      py::arg("config").none(false), py::arg("sensitivity") = py::none(), py::kw_only(),
      py::arg("threads") = py::none(), R"doc(
Runs the config's [sensitivity] table (docs/analysis.md), or `sensitivity`, a dict with the same
keys, as `tcpfinger sensitivity` does, in parallel on the C++ threads with the GIL released.
With derivatives = "sensitivities": the exact local derivatives from one run (percent 0, an
empty runs table). Returns the ranked Sensitivity.
)doc");

  py::class_<PyFit, std::shared_ptr<PyFit>>(m, "FitResult", R"doc(
The result of fit(): the fitted values with standard errors, intervals, covariance and
correlations, costs, per-experiment RMSE and R^2, warnings (docs/fit.md), and the outputs of
`tcpfinger fit` (fitted config, JSON or MAT report, residuals CSV).
)doc")
      .def_property_readonly(
          "names", [](const PyFit& f) { return f.result.names; }, "The fitted config paths.")
      .def_property_readonly(
          "values", [](const PyFit& f) { return Vec(f.result.values); },
          "Fitted values (best start).")
      .def_property_readonly(
          "params",
          [](const PyFit& f) {
            py::dict d;
            for (std::size_t j = 0; j < f.result.names.size(); ++j)
              d[py::str(f.result.names[j])] = f.result.values[static_cast<Eigen::Index>(j)];
            return d;
          },
          "{path: fitted value}.")
      .def_property_readonly("start", [](const PyFit& f) { return Vec(f.result.start); })
      .def_property_readonly(
          "standard_errors", [](const PyFit& f) { return Vec(f.result.standard_errors); },
          "inf for a parameter that is not identifiable.")
      .def_property_readonly(
          "lower", [](const PyFit& f) { return Vec(f.result.lower); },
          "Lower ends of the intervals.")
      .def_property_readonly(
          "upper", [](const PyFit& f) { return Vec(f.result.upper); },
          "Upper ends of the intervals.")
      .def_property_readonly("covariance", [](const PyFit& f) { return Mat(f.result.covariance); })
      .def_property_readonly("correlation",
                             [](const PyFit& f) { return Mat(f.result.correlation); })
      .def_property_readonly("confidence", [](const PyFit& f) { return f.result.confidence; })
      .def_property_readonly("quantile", [](const PyFit& f) { return f.result.quantile; })
      .def_property_readonly(
          "dof", [](const PyFit& f) { return f.result.dof; }, "Degrees of freedom m - n.")
      .def_property_readonly("num_residuals", [](const PyFit& f) { return f.result.num_residuals; })
      .def_property_readonly("initial_cost", [](const PyFit& f) { return f.result.initial_cost; })
      .def_property_readonly("final_cost", [](const PyFit& f) { return f.result.final_cost; })
      .def_property_readonly("residual_variance",
                             [](const PyFit& f) { return f.result.residual_variance; })
      .def_property_readonly("iterations", [](const PyFit& f) { return f.result.iterations; })
      .def_property_readonly("termination", [](const PyFit& f) { return f.result.termination; })
      .def_property_readonly("converged", [](const PyFit& f) { return f.result.converged; })
      .def_property_readonly("condition_number",
                             [](const PyFit& f) { return f.result.condition_number; })
      .def_property_readonly("at_bound", [](const PyFit& f) { return f.result.at_bound; })
      .def_property_readonly("identifiable", [](const PyFit& f) { return f.result.identifiable; })
      .def_property_readonly("start_sensitivity",
                             [](const PyFit& f) { return Vec(f.result.start_sensitivity); })
      .def_property_readonly("best_start", [](const PyFit& f) { return f.result.best_start; })
      .def_property_readonly("warnings", [](const PyFit& f) { return f.result.warnings; })
      .def_property_readonly("simulations", [](const PyFit& f) { return f.result.simulations; })
      .def_property_readonly("seconds", [](const PyFit& f) { return f.result.seconds; })
      .def_property_readonly(
          "experiments",
          [](const PyFit& f) {
            py::list out;
            for (std::size_t e = 0; e < f.problem.experiments.size(); ++e) {
              const FitExperiment& x = f.problem.experiments[e];
              const FitExperimentResult* r =
                  e < f.result.experiments.size() ? &f.result.experiments[e] : nullptr;
              py::dict signals;
              for (std::size_t s = 0; s < x.signals.size(); ++s) {
                py::dict d;
                d["column"] = x.signals[s].column;
                d["unit"] = x.signals[s].unit;
                d["measured"] = ToArray(x.signals[s].measured);
                if (r) {
                  d["simulated"] = ToArray(r->simulated[s]);
                  d["rmse"] = r->rmse[s];
                  d["r2"] = r->r2[s];
                }
                signals[py::str(x.signals[s].name)] = d;
              }
              py::dict d;
              d["name"] = x.name;
              d["file"] = x.file;
              d["t"] = ToArray(x.times);
              d["signals"] = signals;
              d["cost"] = r ? r->cost : std::nan("");
              out.append(d);
            }
            return out;
          },
          R"doc(
Per experiment: {"name", "file", "t" (s), "cost", "signals": {signal: {"column", "unit" (of the
file), "measured", "simulated" (SI units and rad, at the measured times), "rmse" (file unit), "r2"}}}.
)doc")
      .def_property_readonly(
          "fitted",
          [](const PyFit& f) {
            auto c = std::make_shared<PyConfig>();
            const std::string text = FittedConfigToml(f.problem, f.result, f.command);
            const std::filesystem::path name = f.problem.source.string() + " (fitted)";
            c->Replace(ParseGenerated(text, name, name.string()));
            return c;
          },
          "The fitted config, as `fit -o` writes it (the first experiment's input and duration): "
          "simulate() runs it.")
      .def(
          "fitted_toml",
          [](const PyFit& f) { return FittedConfigToml(f.problem, f.result, f.command); },
          "The text of `fit -o FITTED.toml`.")
      .def(
          "report_json",
          [](const PyFit& f) { return FitReportJson(f.problem, f.result, f.command); },
          "The text of `fit --report FIT.json`.")
      .def(
          "residuals_csv", [](const PyFit& f) { return FitResidualsCsv(f.problem, f.result); },
          "The text of `fit --residuals FIT.csv` "
          "(experiment,signal,unit,t,measured,simulated,residual).")
      .def(
          "summary", [](const PyFit& f) { return FitSummary(f.problem, f.result); },
          "The command line's summary table.")
      .def(
          "write",
          [](const PyFit& f, std::optional<std::filesystem::path> output,
             std::optional<std::filesystem::path> report,
             std::optional<std::filesystem::path> residuals, const std::string& mat_format) {
            const MatFormat format = ParseMatFormat(mat_format, "mat_format");
            // the command line's rule: no output replaces an input (the config, a measured CSV)
            // or another output
            std::vector<FileUse> outputs;
            if (output) outputs.push_back({*output, "output"});
            if (report) outputs.push_back({*report, "report"});
            if (residuals) outputs.push_back({*residuals, "residuals"});
            CheckWrites("FitResult.write", f.inputs, outputs);
            // one output set, as `tcpfinger fit`: all new or all as they were
            OutputSet set;
            if (output) set.Add(*output, FittedConfigToml(f.problem, f.result, f.command));
            if (report) {
              if (IsMatPath(*report))
                WriteFitReportMat(set, *report, f.problem, f.result, f.command, format);
              else
                set.Add(*report, FitReportJson(f.problem, f.result, f.command));
            }
            if (residuals) set.Add(*residuals, FitResidualsCsv(f.problem, f.result));
            set.Commit();
          },
          py::kw_only(), py::arg("output") = py::none(), py::arg("report") = py::none(),
          py::arg("residuals") = py::none(), py::arg("mat_format") = "5",
          "Writes the files of `tcpfinger fit -o OUTPUT --report REPORT --residuals RESIDUALS` (a "
          "report "
          "named *.mat is a MAT-file of format mat_format).")
      .def("__str__", [](const PyFit& f) { return FitSummary(f.problem, f.result); })
      .def("__repr__", [](const PyFit& f) {
        return fmt::format("<tcpfinger.FitResult {}: {} parameters, cost {} -> {}, {}>",
                           f.problem.source.string(), f.result.names.size(),
                           FormatNumber(f.result.initial_cost), FormatNumber(f.result.final_cost),
                           f.result.converged ? "converged" : "not converged");
      });

  m.def("fit", &RunFit, py::arg("config").none(false), py::arg("fit") = py::none(), py::kw_only(),
        py::arg("starts") = py::none(), py::arg("threads") = py::none(),
        py::arg("callback") = py::none(), R"doc(
Fits config parameters to measured experiments as `tcpfinger fit` does (docs/fit.md): the
config's [fit] table, or `fit`, a dict with its keys (parameters, experiment, ...). Relative
experiment files are relative to the config's folder (the current folder for a dict config).
`starts` and `threads` override fit.starts and fit.threads. `callback(info)` is called after
every iteration with {start, starts, iteration, cost, gradient_max_norm, step_norm,
step_successful}; an exception in it stops the fit and is raised. The GIL is released while
it runs. Returns a FitResult; warnings are FitWarning.
)doc");
  for (const char* name : {"Runs", "Sensitivity", "FitResult"}) NoPythonConstructor(m.attr(name));
}

}  // namespace tcpfinger::python
