// The [tune] table (params/tune_table.hpp), its tune.parameters entries and [[tune.reference]]
// tables: one declaration per key (docs/control.md, "Tuning"). What needs the model (a thermal
// muscle for temperature_limit, each reference's run, the start gains' controller) analysis
// checks when it builds the tuning (analysis/tune.cpp).
#include <fmt/format.h>

#include <cmath>
#include <set>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// --- tune.parameters --------------------------------------------------------------------------

const Group<TuneParameter>& TuneParameterGroup() {
  using P = TuneParameter;
  static const Group<P> group = [] {
    Group<P> g;
    g.table = "tune.parameters";
    g.summary =
        "one or more, in [tune]: `parameters = [{ name = ..., min = ..., max = ... }, ...]`";
    g.analysis = true;
    g.page = "control.md";
    Key<P> name = Member("name", KeyType::kChoice, &P::name);
    name.choices = {"kp", "ki", "kd", "derivative_filter", "feedforward_gain"};
    g.keys = {
        name.Required().Unit("-").Means("the `[controller]` gain it tunes; listed once"),
        Member("start", KeyType::kNumber, &P::start)
            .Unit("the gain's")
            .DefaultOf([](const P&) { return Value(kNaN); }, "the `[controller]` value")
            .OmitNonFinite()
            .Means("the start value, min <= start <= max"),
        Member("min", KeyType::kNumber, &P::min)
            .Unit("the gain's")
            .Required("a number in the gain's unit")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.name == "derivative_filter" && p.min < 0 && p.min < p.max)
                return Violation{path,
                                 fmt::format("expected a filter time >= 0 s, got {}", Num(p.min))};
              return std::nullopt;
            })
            .Means("the lower bound"),
        Member("max", KeyType::kNumber, &P::max)
            .Unit("the gain's")
            .Required("a number in the gain's unit")
            .Check([](const P& p, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (p.min < p.max) return std::nullopt;
              return Violation{
                  path, fmt::format("expected max > min = {}, got {}", Num(p.min), Num(p.max))};
            })
            .Means("the upper bound, above min"),
    };
    return g;
  }();
  return group;
}

// --- [[tune.reference]] -----------------------------------------------------------------------

const Group<TuneReference>& TuneReferenceGroup() {
  using R = TuneReference;
  static const Group<R> group = [] {
    Group<R> g;
    g.table = "tune.reference";
    g.summary =
        "optional, repeatable, in [tune]: the keys of `[controller.reference]` (its `type`, "
        "`value`, `points`, ...) and these";
    g.analysis = true;
    g.page = "control.md";
    g.keys = {
        Member("name", KeyType::kString, &R::name)
            .Unit("-")
            .DocDefault("`reference <i>`")
            .OmitEmpty()
            .Means("its name in the output"),
        Member("duration", KeyType::kNumber, &R::duration)
            .Unit("s")
            .DefaultOf([](const R&) { return Value(kNaN); }, "`simulation.duration`")
            .OmitNonFinite()
            .Check([](const R& r, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (std::isnan(r.duration) || (r.duration > 0 && r.duration <= 1e6))
                return std::nullopt;
              return Violation{path, fmt::format("expected a run length in (0, 1e6] s, got {}",
                                                 Num(r.duration))};
            })
            .Means("the run's length"),
    };
    // the profile: the [controller.reference] keys, read as that table reads them
    for (const Key<InputSpec>& k : ReferenceGroup().keys) g.keys.push_back(Lift(k, &R::reference));
    g.after_read = [](R& r, detail::TableReader& reader, const std::filesystem::path& base) {
      if (ReferenceGroup().after_read) ReferenceGroup().after_read(r.reference, reader, base);
    };
    return g;
  }();
  return group;
}

// a reference's profile is read as [controller.reference] alone is (its checks against the run
// are the tuning's, with each reference's duration)
Context ReferenceContext(const Context&) { return Context{}; }

Group<TuneTable> TuneGroupOf() {
  using T = TuneTable;
  Group<T> g;
  g.table = "tune";
  g.summary = "for `tcpfinger tune` (the optimiser)";
  g.analysis = true;
  g.page = "control.md";
  g.owner = [](Config& c) -> T& { return c.tune; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.tune.given; };
  g.absent_why = "without a [tune] table";
  Key<T> algorithm = Member("algorithm", KeyType::kChoice, &T::algorithm);
  algorithm.choices = {"neldermead", "bobyqa", "sbplx", "cobyla"};
  auto at_least_zero = [](const char* unit) {
    return NonNegative(fmt::format("a number >= 0 ({})", unit));
  };
  g.keys = {
      Choice("cost", &T::cost, kTuneCostNames)
          .ChoiceDocs({"the integral of abs(e) dt", "of e^2 dt", "of t abs(e) dt"})
          .Means("C, the closed-loop cost of a run"),
      Tables("parameters", &T::parameters, TuneParameterGroup,
             "an array of { name, min, max } tables",
             "a table { name = \"kp\", min = ..., max = ... }")
          .Required()
          .MissingMessage("no free gains: list at least one, e.g. parameters = [{ name = \"kp\", "
                          "min = 0.1, max = 50 }]")
          .AtLeast(1, "at least one free gain")
          .Check(
              [](const T& t, const Context&, const std::string& path) -> std::optional<Violation> {
                std::set<std::string> seen;
                for (std::size_t i = 0; i < t.parameters.size(); ++i)
                  if (!seen.insert(t.parameters[i].name).second)
                    return Violation{ElementPath(path, i) + ".name",
                                     fmt::format("'{}' is listed twice", t.parameters[i].name)};
                return std::nullopt;
              })
          .Means("the free gains, an array of tables (next table)"),
      Tables("reference", &T::references, TuneReferenceGroup,
             "[[tune.reference]] tables (a profile like [controller.reference], with an optional "
             "name and duration)",
             "a [[tune.reference]] table (a profile like [controller.reference], with an "
             "optional name and duration)",
             ReferenceContext)
          .AtLeast(1,
                   "[[tune.reference]] tables (a profile like [controller.reference], with an "
                   "optional name and duration)")
          .DocDefault("the `[controller.reference]`")
          .Means("the closed-loop tests, `[[tune.reference]]` tables (below)"),
      Member("overshoot_limit", KeyType::kNumber, &T::overshoot_limit)
          .Unit("%")
          .In(at_least_zero("%"))
          .OmitNonFinite()
          .Means("OS_lim"),
      Member("overshoot_weight", KeyType::kNumber, &T::overshoot_weight)
          .Unit("cost per %")
          .In(at_least_zero("cost per %"))
          .Means("w_os"),
      Member("temperature_limit", KeyType::kNumber, &T::temperature_limit)
          .Unit("deg C")
          .In(at_least_zero("deg C"))
          .OmitNonFinite()
          .Means("T_lim (a thermal muscle only)"),
      Member("temperature_weight", KeyType::kNumber, &T::temperature_weight)
          .Unit("cost per K")
          .In(at_least_zero("cost per K"))
          .Means("w_T"),
      Member("energy_weight", KeyType::kNumber, &T::energy_weight)
          .Unit("1 (cost per start energy)")
          .In(at_least_zero("1 (cost per start energy)"))
          .Means("w_E"),
      algorithm.ChoiceDocs({"Nelder-Mead", "BOBYQA", "Subplex", "COBYLA"})
          .Means("NLopt's derivative-free local method"),
      Integer("max_evaluations", &T::max_evaluations, "a number of evaluations")
          .Unit("1")
          .In(Interval(2, 100000, false, false, "a number of evaluations in [2, 100000]"))
          .Means("cost evaluations at most (each simulates every reference once)"),
      Member("tolerance", KeyType::kNumber, &T::tolerance)
          .Unit("1 (fraction of each range)")
          .In(Interval(0, 1, true, true, "a fraction in (0, 1) of each parameter's range"))
          .Means("stop when a step moves every gain by less than this x (max - min)"),
      Integer("threads", &T::threads, "a number of threads")
          .Unit("1")
          .In(Interval(0, kMaxThreads, false, false,
                       fmt::format("a number of threads in [0, {}]", kMaxThreads)))
          .Means("references simulated at once; 0 = all cores"),
  };
  g.after_read = [](T& t, detail::TableReader&, const std::filesystem::path&) { t.given = true; };
  return g;
}

}  // namespace

Group<TuneTable> TuneGroup() { return TuneGroupOf(); }

}  // namespace tcpfinger::schema
