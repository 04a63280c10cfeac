// The [fit] table (params/fit_table.hpp), its fit.parameters entries and [[fit.experiment]]
// tables: one declaration per key (docs/fit.md). What needs the model or the measured data (the
// parameter paths and their starts, the signals, the experiments' CSVs and `set` paths)
// analysis checks when it builds the fit problem (analysis/fit_config.cpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// --- fit.parameters ---------------------------------------------------------------------------

const Group<FitParameter>& FitParameterGroup() {
  using P = FitParameter;
  static const Group<P> group = [] {
    Group<P> g;
    g.table = "fit.parameters";
    g.summary = "one or more, in [fit]: `parameters = [{ name = ..., min = ..., max = ... }, ...]`";
    g.analysis = true;
    g.page = "fit.md";
    g.keys = {
        Member("name", KeyType::kString, &P::name)
            .Unit("-")
            .Required("a config path, e.g. \"finger.stiffness[0]\"")
            .Means("a numeric config path with 0-based indices "
                   "([analysis.md](analysis.md#parameter-paths)): `finger.stiffness[0]` is kt1 "
                   "(MCP); `finger.damping` (no index) is one value shared by all three joints"),
        Member("start", KeyType::kNumber, &P::start)
            .Unit("the parameter's")
            .DefaultOf([](const P&) { return Value(kNaN); }, "the config's value")
            .OmitNonFinite()
            .Means("start value, min <= start <= max; the config's value is replaced by it"),
        Member("min", KeyType::kNumber, &P::min)
            .Unit("the parameter's")
            .Required("a number in the parameter's unit")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.scale == FitScale::kLog && !(p.min > 0) && p.min < p.max)
                return Violation{
                    path, fmt::format("scale = \"{}\" needs min > 0, got {}; use scale = \"{}\"",
                                      NameIn(kFitScaleNames, FitScale::kLog), Num(p.min),
                                      NameIn(kFitScaleNames, FitScale::kLinear))};
              return std::nullopt;
            })
            .Means("the lower bound"),
        Member("max", KeyType::kNumber, &P::max)
            .Unit("the parameter's")
            .Required("a number in the parameter's unit")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.min < p.max) return std::nullopt;
              return Violation{
                  path, fmt::format("expected max > min = {}, got {}", Num(p.min), Num(p.max))};
            })
            .Means("the upper bound, above min"),
        Choice("scale", &P::scale, kFitScaleNames)
            .DefaultOf(
                [](const P& p) {
                  return Value(std::string(
                      NameIn(kFitScaleNames, p.min > 0 ? FitScale::kLog : FitScale::kLinear)));
                },
                "`\"log\"` if min > 0, else `\"linear\"`")
            .ChoiceDocs({"z = ln p (needs min > 0)",
                         "z = p / s with s = \\|start\\| (or (max - min) / 2 if start = 0)"})
            .Means("the variable the solver works in"),
    };
    g.after_read = [](P& p, detail::TableReader& r, const std::filesystem::path&) {
      p.origin = r.At();
    };
    return g;
  }();
  return group;
}

// --- [[fit.experiment]] -----------------------------------------------------------------------

// a name for the residual CSV and comment lines: no commas, quotes or control characters
bool Plain(char ch) {
  return ch != ',' && ch != '"' && static_cast<unsigned char>(ch) >= 0x20 && ch != 0x7f;
}

const Group<FitExperimentTable>& FitExperimentGroup() {
  using E = FitExperimentTable;
  static const Group<E> group = [] {
    Group<E> g;
    g.table = "fit.experiment";
    g.summary = "one or more, in [fit]";
    g.analysis = true;
    g.page = "fit.md";
    g.keys = {
        Member("file", KeyType::kFile, &E::file)
            .Unit("path")
            .Required("the measured CSV (relative to the config)")
            .ResolvedIn([](E& e) -> std::string& { return e.file_resolved; })
            .Means("the measured CSV, relative to the config (the record holds it absolute)"),
        Member("name", KeyType::kString, &E::name)
            .Unit("-")
            .DefaultOf(
                [](const E& e) {
                  // from the file's name: its unplain characters become '_'
                  std::string stem = std::filesystem::path(e.file).stem().string();
                  for (char& ch : stem)
                    if (!Plain(ch)) ch = '_';
                  return Value(stem.empty() ? std::string("experiment") : stem);
                },
                "the file's stem")
            .Check([](const E& e, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (!e.name.empty() && std::all_of(e.name.begin(), e.name.end(), Plain))
                return std::nullopt;
              return Violation{path, fmt::format("expected a non-empty name without commas, "
                                                 "quotes or control characters, got {}",
                                                 TomlQuote(e.name))};
            })
            .Means("its name in reports (a repeated name gets `_<index>`); no commas, quotes or "
                   "control characters (in the default, they become `_`)"),
        Member("time_column", KeyType::kString, &E::time_column)
            .Unit("-")
            .Means("the time column, s: >= 0, strictly increasing, at least 2 rows"),
        OptionalChoice("angle_unit", &E::angle_unit, {"rad", "deg"})
            .Unit("-")
            .DocDefault("the header's unit (`q1 [deg]`), else `\"rad\"`")
            .Means("the unit of the q columns in this file (dq in unit/s); without it, angles "
                   "beyond a full turn get a \"degrees?\" warning (`--strict`: an error)"),
        Member("signals", KeyType::kStrings, &E::signals)
            .Unit("-")
            .Required("an array of the signals to compare (q1, q2, q3, dq1, dq2, dq3, F, T, P; "
                      "with several actuators also F_<name>, T_<name>, P_<name>)")
            .AtLeast(1, "at least one signal (q1, q2, q3, dq1, dq2, dq3, F, T, P, ...)")
            .Means("the compared signals: `q1` `q2` `q3` (angles), `dq1` `dq2` `dq3` (rates), "
                   "`F` (N), `T` (deg C), `P` (W) of the first actuator; with several "
                   "`[[actuator]]` tables also each actuator's own `F_<name>`, `T_<name>`, "
                   "`P_<name>` (the names of its output columns); no repeats"),
        Member("columns", KeyType::kStringMap, &E::columns)
            .Unit("-")
            .Entries("a CSV column name")
            .OmitEmpty()
            .DocDefault("the signal's name")
            .Check([](const E& e, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              for (const auto& [s, column] : e.columns)
                if (std::find(e.signals.begin(), e.signals.end(), s) == e.signals.end())
                  return Violation{
                      detail::MapEntryPath(path, s),
                      fmt::format("\"{}\" is not one of this experiment's signals", s)};
              return std::nullopt;
            })
            .Means("`{ signal = \"column\" }`: the CSV column of a signal"),
        Member("weights", KeyType::kNumberMap, &E::weights)
            .Unit("1/(signal unit, SI)")
            .Entries("a positive weight in 1/(signal unit, SI)")
            .In(Positive("a positive weight in 1/(signal unit, SI)"))
            .OmitEmpty()
            .DocDefault("`fit.weights`")
            .Means("`{ signal = w }`: this experiment's residual weights, w > 0"),
        SubTable(
            "input", &E::input, &E::has_input, InputGroup,
            +[](const E& e) {
              return Context{nullptr, &e.input};
            })
            .DocDefault("the config's `[input]`")
            .Means("this experiment's input profile, a table of the `[input]` keys "
                   "([config.md](config.md)); a `csv` file is relative to the config. A force "
                   "input drops the muscle, an electric one adds the default thermal muscle, as "
                   "in `[input]`"),
        Member("set", KeyType::kNumberMap, &E::set)
            .Unit("the value's")
            .Entries("a number")
            .OmitEmpty()
            .DocDefault("no other values")
            .Means("`{ \"path\" = number }`: other config values of this experiment (e.g. its "
                   "ambient temperature); may not touch a free parameter"),
    };
    g.after_read = [](E& e, detail::TableReader& r, const std::filesystem::path&) {
      e.origin = r.At();
    };
    return g;
  }();
  return group;
}

Group<FitTable> FitGroupOf() {
  using F = FitTable;
  using O = FitOptions;
  Group<F> g;
  g.table = "fit";
  g.summary = "for `tcpfinger fit`";
  g.analysis = true;
  g.page = "fit.md";
  g.owner = [](Config& c) -> F& { return c.fit; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.fit.given; };
  g.absent_why = "without a [fit] table";
  auto fraction = [](const char* what) { return Interval(0, 1, true, true, what); };
  Key<F> derivatives;
  derivatives.name = "derivatives";
  derivatives.type = KeyType::kChoice;
  derivatives.choices = {"sensitivities", "central", "forward"};
  derivatives.get = [](const F& f) {
    return Value(std::string(f.options.sensitivities         ? "sensitivities"
                             : f.options.forward_differences ? "forward"
                                                             : "central"));
  };
  derivatives.set = [](F& f, const Value& v) {
    const std::string& d = std::get<std::string>(v);
    f.options.sensitivities = d == "sensitivities";
    f.options.forward_differences = d == "forward";
  };
  g.keys = {
      Tables("parameters", &F::parameters, FitParameterGroup,
             "an array of { name, start, min, max } tables",
             "a table { name = \"finger.stiffness[0]\", start = ..., min = ..., max = ... }")
          .Required()
          .MissingMessage("no free parameters: list at least one, e.g. parameters = "
                          "[{ name = \"finger.stiffness[0]\", start = 0.005, min = 1e-4, max = "
                          "0.1 }]")
          .AtLeast(1, "at least one free parameter")
          .Check(
              [](const F& f, const Context&, const std::string& path) -> std::optional<Violation> {
                for (std::size_t i = 0; i < f.parameters.size(); ++i)
                  for (std::size_t j = 0; j < i; ++j)
                    if (ConfigPathsOverlap(f.parameters[j].name, f.parameters[i].name))
                      return Violation{ElementPath(path, i) + ".name",
                                       fmt::format("'{}' overlaps '{}', listed before",
                                                   f.parameters[i].name, f.parameters[j].name)};
                return std::nullopt;
              })
          .Means("the free parameters, an array of tables (next table); no two may write the "
                 "same value"),
      Tables("experiment", &F::experiments, FitExperimentGroup,
             "[[fit.experiment]] tables (an array of tables)", "a table ([[fit.experiment]])")
          .Required()
          .MissingMessage("missing: add at least one [[fit.experiment]] table with file and "
                          "signals")
          .AtLeast(1, "at least one [[fit.experiment]] table")
          .Means("the measured experiments, `[[fit.experiment]]` tables (below); they share the "
                 "parameters"),
      Member("weights", KeyType::kNumberMap, &F::weights)
          .Unit("1/(signal unit, SI)")
          .Entries("a positive weight in 1/(signal unit, SI)")
          .In(Positive("a positive weight in 1/(signal unit, SI)"))
          .OmitEmpty()
          .DocDefault("1 for every signal")
          .Means("`{ signal = w }`: the residual weight of a signal in every experiment, w > 0"),
      Integer("starts", &F::options, &O::starts, "a number of starts")
          .Unit("1")
          .In(Interval(1, kMaxStarts, false, false,
                       fmt::format("a number of starts in [1, {}]", kMaxStarts)))
          .Means("1 = from the start values; more = the start values plus `starts - 1` random "
                 "starts within the bounds (`--starts` overrides it)"),
      Integer("seed", &F::options, &O::seed, "an integer >= 0")
          .Unit("1")
          .In(NonNegative("an integer >= 0"))
          .Means("the seed of the random starts"),
      Integer("max_iterations", &F::options, &O::max_iterations, "a number of iterations")
          .Unit("1")
          .In(Interval(1, 1e6, false, false, "a number of iterations in [1, 1000000]"))
          .Means("Levenberg-Marquardt iterations per start"),
      Integer("threads", &F::options, &O::threads, "a number of threads")
          .Unit("1")
          .In(Interval(0, kMaxThreads, false, false,
                       fmt::format("a number of threads in [0, {}]", kMaxThreads)))
          .Means("OpenMP threads for the simulations; 0 = all (`OMP_NUM_THREADS` if set; "
                 "`--threads` overrides it)"),
      Member("function_tolerance", KeyType::kNumber, &F::options, &O::function_tolerance)
          .Unit("1 (relative)")
          .In(fraction("a number in (0, 1)"))
          .Means("Ceres: stop when the relative cost change is below"),
      Member("gradient_tolerance", KeyType::kNumber, &F::options, &O::gradient_tolerance)
          .Unit("cost units")
          .In(Interval(0, 1e300, true, true, "a number in (0, 1e+300)"))
          .Means("Ceres: stop when the gradient's max-norm is below"),
      Member("parameter_tolerance", KeyType::kNumber, &F::options, &O::parameter_tolerance)
          .Unit("1 (relative)")
          .In(fraction("a number in (0, 1)"))
          .Means("Ceres: stop when the relative step is below"),
      Member("fd_step", KeyType::kNumber, &F::options, &O::fd_step)
          .Unit("scaled parameter units")
          .In(fraction("a number in (0, 1)"))
          .Means("finite-difference step h in the scaled parameter z (a relative step of 1e-3 "
                 "for `log` parameters)"),
      derivatives
          .ChoiceDocs({"forward sensitivities: one run per experiment integrates the state and "
                       "all n derivatives ([below](#exact-gradients-forward-sensitivities)); "
                       "where they do not apply (a controller, joint limits, contact, a "
                       "parameter that moves an input breakpoint) the fit warns and uses "
                       "central differences",
                       "central differences (2n simulations per experiment)",
                       "forward differences (n) during the iterations, central for the "
                       "zero-gradient check and the covariance"})
          .Means("how the Jacobians are computed"),
      Member("sensitivity_rtol", KeyType::kNumber, &F::options, &O::sensitivity_rtol)
          .Unit("1 (relative)")
          .In(fraction("a number in (0, 1)"))
          .Means("relative tolerance of the sensitivity runs (their absolute tolerance: `atol` "
                 "x `sensitivity_rtol` / `rtol`); the residuals keep `rtol`"),
      Member("rtol", KeyType::kNumber, &F::options, &O::rtol)
          .Unit("1 (relative)")
          .In(fraction("a number in (0, 1)"))
          .Means("relative tolerance of the fit's simulations (replaces `simulation.rtol`)"),
      // an atol of 1 rad or more controls nothing
      Member("atol", KeyType::kNumber, &F::options, &O::atol)
          .Unit("state units")
          .In(fraction("a number in (0, 1)"))
          .Means("absolute tolerance of the fit's simulations (replaces `simulation.atol`)"),
      OptionalChoice("solver", &F::solver, NamesOf(kSolverNames))
          .Unit("-")
          .DocDefault("`simulation.solver`")
          .Means("the integrator of the fit's simulations"),
      Member("confidence", KeyType::kNumber, &F::options, &O::confidence)
          .Unit("1 (fraction)")
          .In(fraction("a number in (0, 1)"))
          .Means("the level of the reported intervals"),
  };
  g.after_read = [](F& f, detail::TableReader&, const std::filesystem::path&) { f.given = true; };
  return g;
}

}  // namespace

Group<FitTable> FitGroup() { return FitGroupOf(); }

}  // namespace tcpfinger::schema
