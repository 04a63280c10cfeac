// The [sweep] and [sensitivity] tables (params/plan_table.hpp) and the keys they share
// (outputs, experiment, ...): one declaration per key (docs/analysis.md). What needs the model
// (the parameter paths, the outputs, the experiment's data) analysis checks when it builds its
// plan (analysis/sweep.cpp, sensitivity.cpp).
#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

namespace {

// --- the keys [sweep] and [sensitivity] share ------------------------------------------------

const Group<PlanOutputs>& OutputKeys() {
  using P = PlanOutputs;
  static const Group<P> group = [] {
    Group<P> g;
    auto no_experiment = [](const P& p, const Context&) -> std::optional<NotApplicable> {
      if (!p.experiment.empty()) return std::nullopt;
      return NotApplicable{"without experiment (a measured CSV)",
                           "there is no experiment (a measured CSV)"};
    };
    g.keys = {
        Member("outputs", KeyType::kStrings, &P::outputs)
            .Unit("-")
            .Required("an array of output names such as [\"peak_q1\", \"t90_q1\"]")
            .AtLeast(1, "at least one output name such as \"peak_q1\"")
            .Means("what each run outputs, `<metric>_<column>`: `peak_q1`, `t90_q1`, `final_F`, "
                   "`max_T`, `rmse_q1` (with `experiment`), ... (\"Outputs of a run\" above); "
                   "each checked against the columns of a run"),
        Member("experiment", KeyType::kFile, &P::experiment)
            .Unit("path")
            .ResolvedIn([](P& p) -> std::string& { return p.experiment_resolved; })
            .OmitEmpty()
            .Means("a measured CSV for the `rmse_`, `nrmse_` and `r2_` outputs, relative to the "
                   "config (the record holds it absolute)"),
        Member("experiment_time_column", KeyType::kString, &P::experiment_time_column)
            .Unit("-")
            .RefusedWhen(no_experiment)
            .Applies("with experiment")
            .Means("the experiment's time column, s"),
        OptionalChoice("experiment_angle_unit", &P::experiment_angle_unit, {"rad", "deg"})
            .Unit("-")
            .DocDefault("the header's unit, else `\"rad\"`")
            .RefusedWhen(no_experiment)
            .Applies("with experiment")
            .Means("the unit of the experiment's q1..q3 (dq per s), converted to rad"),
        Member("step_budget", KeyType::kNumber, &P::step_budget)
            .Unit("x the nominal run's steps per simulated second")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.step_budget == 0 || (p.step_budget >= 1 && p.step_budget <= 1e6))
                return std::nullopt;
              return Violation{path, fmt::format("expected 0 (off) or a factor in [1, 1e6], got {}",
                                                 Num(p.step_budget))};
            })
            .Means("a run may take this many times the nominal run's solver steps per simulated "
                   "second, else it fails (\"Step budget\" below); 0 = off, else in [1, 1e6]"),
    };
    return g;
  }();
  return group;
}

// the shared keys as keys of [sweep] or [sensitivity], and their reading's own checks
template <class T>
void AddOutputKeys(Group<T>& g) {
  for (const Key<PlanOutputs>& k : OutputKeys().keys) g.keys.push_back(Lift(k, &T::plan));
}

void CheckExperimentGiven(const PlanOutputs& p, detail::TableReader& r) {
  if (r.Has("experiment") && p.experiment.empty())
    r.FailKey("experiment", "expected a CSV file path, got \"\"");
}

// --- [[sweep.parameters]] ---------------------------------------------------------------------

const Group<SweepParameter>& SweepParameterGroup() {
  using P = SweepParameter;
  static const Group<P> group = [] {
    Group<P> g;
    g.table = "sweep.parameters";
    g.summary = "one or more, in [sweep]";
    g.analysis = true;
    g.page = "analysis.md";
    auto method = [](const Context& ctx) {
      return ctx.config ? ctx.config->sweep.method : SweepMethod::kGrid;
    };
    auto grid_only = [method](const P&, const Context& ctx) -> std::optional<NotApplicable> {
      if (method(ctx) == SweepMethod::kGrid) return std::nullopt;
      const char* m = NameIn(kSweepMethodNames, method(ctx));
      return NotApplicable{fmt::format("to method \"{}\" (grid only)", m),
                           fmt::format("sweep.method = \"{}\" has no levels (grid only)", m)};
    };
    auto with_values = [](const P& p, const Context&) -> std::optional<NotApplicable> {
      if (p.values.empty()) return std::nullopt;
      return NotApplicable{"together with values (give values, or min, max and levels)",
                           "the parameter's values replace it"};
    };
    g.keys = {
        Member("path", KeyType::kString, &P::path)
            .Unit("-")
            .Required("a numeric config path such as \"finger.stiffness[0]\"")
            .Means("the swept value's config path (\"Parameter paths\" above); no two may write "
                   "the same value"),
        Member("values", KeyType::kNumbers, &P::values)
            .Unit("the parameter's")
            .OmitEmpty()
            .AtLeast(1, "at least one value")
            .RefusedWhen(grid_only)
            .Applies("method = grid")
            .Means("explicit grid levels, instead of min, max, levels and spacing"),
        Member("min", KeyType::kNumber, &P::min)
            .Unit("the parameter's")
            .Required("a number in the parameter's unit")
            .RefusedWhen(with_values)
            .Applies("no values")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.spacing == Spacing::kLog && !(p.min > 0))
                return Violation{path, fmt::format("expected min > 0 for spacing = \"log\", got {}",
                                                   Num(p.min))};
              return std::nullopt;
            })
            .Means("the range's lower end"),
        Member("max", KeyType::kNumber, &P::max)
            .Unit("the parameter's")
            .Required("a number in the parameter's unit")
            .RefusedWhen(with_values)
            .Applies("no values")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.max > p.min) return std::nullopt;
              return Violation{path, fmt::format("expected a value above min = {}, got {}",
                                                 Num(p.min), Num(p.max))};
            })
            .Means("the range's upper end, above min"),
        Integer("levels", &P::levels, "a number of levels")
            .Unit("1")
            .Required("the number of grid levels from min to max (an integer >= 2), or values = "
                      "[...]")
            .RefusedWhen([grid_only, with_values](const P& p, const Context& ctx) {
              if (auto na = with_values(p, ctx)) return na;
              return grid_only(p, ctx);
            })
            .Applies("method = grid, no values")
            .In(Interval(2, 1e9, false, false, "a number of levels in [2, 1000000000]"))
            .Means("grid levels from min to max inclusive"),
        Choice("spacing", &P::spacing, kSpacingNames)
            .RefusedWhen(with_values)
            .Applies("no values")
            .ChoiceDocs({"even in the value", "even in log(value) (needs min > 0)"})
            .Means("how the levels or samples spread over [min, max]"),
    };
    return g;
  }();
  return group;
}

// --- [sweep] ----------------------------------------------------------------------------------

constexpr long kMaxRuns = 1'000'000'000;

Group<SweepTable> SweepGroupOf() {
  using S = SweepTable;
  Group<S> g;
  g.table = "sweep";
  g.summary = "for `tcpfinger sweep`";
  g.analysis = true;
  g.page = "analysis.md";
  g.owner = [](Config& c) -> S& { return c.sweep; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.sweep.given; };
  g.absent_why = "without a [sweep] table";
  auto grid = [](const S& s, const Context&) -> std::optional<NotApplicable> {
    if (s.method != SweepMethod::kGrid) return std::nullopt;
    return NotApplicable{"to method \"grid\" (the grid has one run per combination of levels)",
                         "sweep.method = \"grid\" has no random samples"};
  };
  g.keys = {
      Choice("method", &S::method, kSweepMethodNames)
          .Required()
          .ChoiceDocs({"a full grid of levels", "independent uniform samples",
                       "a Latin hypercube (each parameter's range in `samples` strata, one "
                       "sample in each)"})
          .Means("how the runs sample the parameters"),
      Integer("samples", &S::samples, "a number of runs")
          .Unit("1")
          .Required("the number of runs for method \"random\" or \"lhs\" (an integer >= 1)")
          .RefusedWhen(grid)
          .Applies("method = random, lhs")
          .In(Interval(1, static_cast<double>(kMaxRuns), false, false,
                       "a number of runs in [1, 1000000000]"))
          .Means("the number of runs"),
      Integer("seed", &S::seed, "a seed")
          .Unit("1")
          .RefusedWhen(grid)
          .Applies("method = random, lhs")
          .In(NonNegative("a seed >= 0"))
          .Means("the samples' seed: the same seed gives the same samples on any machine and "
                 "thread count (`--seed` overrides it)"),
      Tables("parameters", &S::parameters, SweepParameterGroup,
             "one or more [[sweep.parameters]] tables (path = \"...\", min = ..., max = ...)",
             "a [[sweep.parameters]] table (path = \"...\", min = ..., max = ...)")
          .Required("one or more [[sweep.parameters]] tables with path, min, max")
          .AtLeast(1,
                   "one or more [[sweep.parameters]] tables (path = \"...\", min = ..., max = ...)")
          .Means("the swept values, `[[sweep.parameters]]` tables (next table)"),
  };
  AddOutputKeys(g);
  g.after_read = [](S& s, detail::TableReader& r, const std::filesystem::path&) {
    s.given = true;
    CheckExperimentGiven(s.plan, r);
  };
  g.check = [](const S& s, const Context&) -> std::optional<Violation> {
    for (std::size_t i = 0; i < s.parameters.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (ConfigPathsOverlap(s.parameters[j].path, s.parameters[i].path))
          return Violation{
              ElementPath("sweep.parameters", i) + ".path",
              fmt::format("\"{}\" sets the same value as sweep.parameters[{}] (\"{}\")",
                          s.parameters[i].path, j, s.parameters[j].path)};
    if (s.method != SweepMethod::kGrid) return std::nullopt;
    long total = 1;
    for (std::size_t i = 0; i < s.parameters.size(); ++i) {
      const SweepParameter& p = s.parameters[i];
      const long levels = p.values.empty() ? p.levels : static_cast<long>(p.values.size());
      if (levels > 0 && total > kMaxRuns / levels)
        return Violation{ElementPath("sweep.parameters", i),
                         fmt::format("the grid has more than {} runs", kMaxRuns)};
      total *= std::max(levels, 1L);
    }
    return std::nullopt;
  };
  return g;
}

// --- [sensitivity] ----------------------------------------------------------------------------

Group<SensitivityTable> SensitivityGroupOf() {
  using S = SensitivityTable;
  Group<S> g;
  g.table = "sensitivity";
  g.summary = "for `tcpfinger sensitivity`";
  g.analysis = true;
  g.page = "analysis.md";
  g.owner = [](Config& c) -> S& { return c.sensitivity; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.sensitivity.given; };
  g.absent_why = "without a [sensitivity] table";
  Key<S> derivatives;
  derivatives.name = "derivatives";
  derivatives.type = KeyType::kChoice;
  derivatives.choices = {"differences", "sensitivities"};
  derivatives.get = [](const S& s) {
    return Value(std::string(s.exact ? "sensitivities" : "differences"));
  };
  derivatives.set = [](S& s, const Value& v) {
    s.exact = std::get<std::string>(v) != "differences";
  };
  using M = SensitivityMethod;
  // a key of some methods only: refused (named) for the others
  auto only = [](std::vector<M> methods, const char* which) {
    return [methods, which](const S& s, const Context&) -> std::optional<NotApplicable> {
      for (M m : methods)
        if (s.method == m) return std::nullopt;
      const char* name = NameIn(kSensitivityMethodNames, s.method);
      return NotApplicable{
          fmt::format("to method \"{}\" ({})", name, which),
          fmt::format("sensitivity.method = \"{}\" does not read it ({})", name, which)};
    };
  };
  const auto oat = only({M::kOat}, "method \"oat\" only");
  const auto global = only({M::kSobol, M::kMorris}, "methods \"sobol\" and \"morris\" only");
  const auto sobol = only({M::kSobol}, "method \"sobol\" only");
  const auto morris = only({M::kMorris}, "method \"morris\" only");
  derivatives.refused = oat;
  derivatives.applies_doc = "method = oat";
  // low and high: one per parameter, finite, low < high
  auto bounds = [](bool is_high) {
    return
        [is_high](const S& s, const Context&, const std::string& path) -> std::optional<Violation> {
          const std::vector<double>& v = is_high ? s.high : s.low;
          if (v.size() != s.parameters.size())
            return Violation{path, fmt::format("expected {} numbers, one per parameter (as "
                                               "sensitivity.parameters), got {}",
                                               s.parameters.size(), v.size())};
          for (std::size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i]))
              return Violation{ElementPath(path, i),
                               fmt::format("expected a finite number, got {}", Num(v[i]))};
          if (!is_high || s.low.size() != s.high.size()) return std::nullopt;
          for (std::size_t i = 0; i < v.size(); ++i)
            if (!(s.high[i] > s.low[i]))
              return Violation{
                  ElementPath(path, i),
                  fmt::format("expected a value above sensitivity.low[{}] = {} (the range of {}), "
                              "got {}",
                              i, Num(s.low[i]), s.parameters[i], Num(s.high[i]))};
          return std::nullopt;
        };
  };
  g.keys = {
      Member("parameters", KeyType::kStrings, &S::parameters)
          .Unit("-")
          .Required("an array of config paths such as [\"finger.stiffness[0]\", \"tendon.offset\"]")
          .AtLeast(1, "at least one config path")
          .Check(
              [](const S& s, const Context&, const std::string& path) -> std::optional<Violation> {
                for (std::size_t i = 0; i < s.parameters.size(); ++i)
                  for (std::size_t j = 0; j < i; ++j)
                    if (ConfigPathsOverlap(s.parameters[j], s.parameters[i]))
                      return Violation{
                          ElementPath(path, i),
                          fmt::format("\"{}\" overlaps sensitivity.parameters[{}] (\"{}\")",
                                      s.parameters[i], j, s.parameters[j])};
                return std::nullopt;
              })
          .Means("the perturbed (oat) or sampled (sobol, morris) values' config paths "
                 "(\"Parameter paths\" above); no two may write the same value; with oat a "
                 "nominal value of 0 is an error (a relative perturbation is undefined: sweep "
                 "it); with sobol and morris an array path without an index sets every element "
                 "to the sampled value"),
      Choice("method", &S::method, kSensitivityMethodNames)
          .OmitDefault()
          .ChoiceDocs({"one at a time, +/- `percent` or exact derivatives (below)",
                       "variance-based first-order and total indices (\"Global sensitivity\" "
                       "below), N (D + 2) runs",
                       "elementary effects mu, mu*, sigma on `trajectories` paths, r (D + 1) "
                       "runs"})
          .Means("local or global sensitivity"),
      Member("low", KeyType::kNumbers, &S::low)
          .Unit("the parameters'")
          .OmitEmpty()
          .Required("an array of lower bounds, one per parameter, e.g. [0.005, 0.0015]")
          .RefusedWhen(global)
          .Applies("method = sobol, morris")
          .Check(bounds(false))
          .Means("each parameter's lower bound (low[i] for parameters[i], in its unit); the "
                 "samples are uniform in [low, high]"),
      Member("high", KeyType::kNumbers, &S::high)
          .Unit("the parameters'")
          .OmitEmpty()
          .Required("an array of upper bounds, one per parameter, e.g. [0.01, 0.003]")
          .RefusedWhen(global)
          .Applies("method = sobol, morris")
          .Check(bounds(true))
          .Means("each parameter's upper bound, above its low"),
      Integer("samples", &S::samples, "a number of base samples")
          .Unit("1")
          .Required("the base sample count N of method \"sobol\" (a power of 2, e.g. 256)")
          .RefusedWhen(sobol)
          .Applies("method = sobol")
          .In(Interval(2, static_cast<double>(kMaxSensitivitySamples), false, false,
                       "a power of 2 in [2, 16777216]"))
          .Check(
              [](const S& s, const Context&, const std::string& path) -> std::optional<Violation> {
                if ((s.samples & (s.samples - 1)) == 0) return std::nullopt;
                long below = 1;
                while (below * 2 < s.samples) below *= 2;
                return Violation{path, fmt::format("expected a power of 2 (the Sobol net's balance "
                                                   "needs one), got {}: use {} or {}",
                                                   s.samples, below, below * 2)};
              })
          .Means("N: the runs are N (D + 2) for D parameters, N (2 D + 2) with second_order"),
      Member("second_order", KeyType::kBool, &S::second_order)
          .Unit("-")
          .RefusedWhen(sobol)
          .Applies("method = sobol")
          .Means("also the second-order indices S_ij (in the JSON and MAT outputs), N (2 D + 2) "
                 "runs"),
      Integer("trajectories", &S::trajectories, "a number of trajectories")
          .Unit("1")
          .Required("the number of Morris trajectories r (an integer >= 2, e.g. 20)")
          .RefusedWhen(morris)
          .Applies("method = morris")
          .In(Interval(2, 1e6, false, false, "a number of trajectories in [2, 1000000]"))
          .Means("r: each trajectory is D + 1 runs, each moving one parameter by Delta"),
      Integer("levels", &S::levels, "a number of levels")
          .Unit("1")
          .RefusedWhen(morris)
          .Applies("method = morris")
          .In(Interval(2, 1000, false, false, "an even number of levels in [2, 1000]"))
          .Check(
              [](const S& s, const Context&, const std::string& path) -> std::optional<Violation> {
                if (s.levels % 2 == 0) return std::nullopt;
                return Violation{path, fmt::format("expected an even number of levels (Delta = p / "
                                                   "(2 (p - 1)) lands on the grid), got {}",
                                                   s.levels)};
              })
          .Means("p: the grid of each parameter's range [low, high] has p levels; a step is "
                 "Delta = p / (2 (p - 1)) of the range"),
      Integer("seed", &S::seed, "a seed")
          .Unit("1")
          .RefusedWhen(global)
          .Applies("method = sobol, morris")
          .In(NonNegative("a seed >= 0"))
          .Means("the design's seed (scramble, trajectories) and the bootstrap's: the same seed "
                 "gives the same runs and intervals on any machine and thread count (`--seed` "
                 "overrides it)"),
      Integer("bootstrap", &S::bootstrap, "a number of resamples")
          .Unit("1")
          .RefusedWhen(global)
          .Applies("method = sobol, morris")
          .In(Interval(0, 100000, false, false, "a number of resamples in [0, 100000]"))
          .Means("bootstrap resamples of the 95 % intervals (0: none, low = high = the "
                 "estimate)"),
      derivatives
          .ChoiceDocs({"the +/- `percent` runs above",
                       "exact local derivatives (\"Exact "
                       "derivatives\" below), one run, `percent` "
                       "not used"})
          .Means("how the derivatives are computed"),
      Member("percent", KeyType::kNumber, &S::percent)
          .Unit("%")
          // below 1e-6 % the perturbation drowns in rounding (1e-320 % gave 0/0)
          .In(Interval(1e-6, 100, false, true, "a perturbation in [1e-6, 100) %"))
          .RefusedWhen(oat)
          .Applies("method = oat")
          .UnusedWhen([](const S& s, const Context&) -> std::optional<std::string> {
            if (!s.exact) return std::nullopt;
            return std::string("sensitivity.derivatives = \"sensitivities\" perturbs nothing");
          })
          .Means("the perturbation h x 100"),
  };
  AddOutputKeys(g);
  g.after_read = [](S& s, detail::TableReader& r, const std::filesystem::path&) {
    s.given = true;
    CheckExperimentGiven(s.plan, r);
  };
  return g;
}

}  // namespace

Group<SweepTable> SweepGroup() { return SweepGroupOf(); }
Group<SensitivityTable> SensitivityGroup() { return SensitivityGroupOf(); }

}  // namespace tcpfinger::schema
