// The [initial] and [simulation] tables (params/config.hpp): one declaration per key.
#include <fmt/format.h>

#include <cmath>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

// --- [initial] ------------------------------------------------------------------------------

Group<InitialState> InitialGroup() {
  using I = InitialState;
  Group<I> g;
  g.table = "initial";
  g.summary = "optional";
  g.owner = [](Config& c) -> I& { return c.initial; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.keys = {
      Member("q", KeyType::kVector3, &I::q)
          .Unit("rad")
          .Means("initial joint angles q1 (absolute, from +x), q2, q3 (relative)")
          .Plausible(-kTurn, kTurn, kDegrees, Turns),
      Member("dq", KeyType::kVector3, &I::dq)
          .Unit("rad/s")
          .UnusedWhen([](const I& s, const Context& ctx) -> std::optional<std::string> {
            if (s.equilibrium) return "initial.equilibrium = true starts at rest";
            if (ctx.config && ctx.config->simulation.isometric)
              return "simulation.isometric = true holds the finger still";
            return std::nullopt;
          })
          .Means("initial joint velocities")
          .Plausible(-200.0, 200.0, UnitMistake{std::numbers::pi / 180.0, 0.0, "deg/s"}),
      Member("equilibrium", KeyType::kBool, &I::equilibrium)
          .Means("start at rest in static equilibrium under the t = 0 input (Newton from `q`; `dq` "
                 "ignored)"),
  };
  return g;
}

// --- [simulation] ---------------------------------------------------------------------------

Group<SimulationOptions> SimulationGroup() {
  using S = SimulationOptions;
  Group<S> g;
  g.table = "simulation";
  g.summary = "required";
  g.required = true;
  g.required_what = "a [simulation] table with at least duration (s)";
  g.owner = [](Config& c) -> S& { return c.simulation; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  auto rk4_only = [](const S& s, const Context&) -> std::optional<std::string> {
    if (s.solver != Solver::kRk4) return "only solver = \"rk4\" uses a fixed step";
    return std::nullopt;
  };
  auto adaptive_only = [](const S& s, const Context&) -> std::optional<std::string> {
    if (s.solver == Solver::kRk4) return "solver = \"rk4\" has a fixed step (no tolerances)";
    return std::nullopt;
  };
  // a step so small that the run would take days is a typo, not a request
  static constexpr double kMaxSteps = 1e9;
  g.keys = {
      Member("duration", KeyType::kNumber, &S::duration)
          .Unit("s")
          .Required()
          .In(Positive("a positive duration in s"))
          .Means("end time"),
      Member("output_dt", KeyType::kNumber, &S::output_dt)
          .Unit("s")
          .In(Positive("a positive output interval in s"))
          .Check([](const S& s, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (s.output_dt > s.duration)
              return Violation{path, fmt::format("expected at most the duration ({} s), got {}",
                                                 Num(s.duration), Num(s.output_dt))};
            if (s.duration / s.output_dt > static_cast<double>(kMaxOutputSamples))
              return Violation{path, fmt::format("expected at most 5e7 output samples, got {:.3g}",
                                                 s.duration / s.output_dt)};
            return std::nullopt;
          })
          .Means("output every output_dt exactly, from 0 to the largest multiple <= duration; at "
                 "most 5e7 samples"),
      Choice("solver", &S::solver, kSolverNames)
          .ChoiceDocs({"Dormand-Prince 5(4) with dense output (Boost.Odeint; Simulink's ode45)",
                       "classic fixed-step Runge-Kutta (Boost.Odeint)",
                       "variable-order BDF (SUNDIALS CVODE) with the exact Jacobian",
                       "Rodas5P: stiffly accurate, L-stable Rosenbrock 5(4) with dense output and "
                       "the exact "
                       "Jacobian (docs/solvers.md); the default: cheaper than rk45 on most finger "
                       "runs, rk45 is for "
                       "inputs that jump every fraction of a second (docs/muscle.md, \"Which "
                       "solver when\")"})
          .Means("the integrator"),
      Member("rtol", KeyType::kNumber, &S::rtol)
          .Unit("1 (relative)")
          .In(Interval(0, 1, true, true, "a relative tolerance in (0, 1)"))
          .UnusedWhen(adaptive_only)
          .Means("relative tolerance (rk45, bdf, rosenbrock)"),
      Member("atol", KeyType::kNumber, &S::atol)
          .Unit("state units")
          .In(Interval(0, 1, true, false,
                       "an absolute tolerance in (0, 1] (state units: rad, rad/s, J, deg C)"))
          .UnusedWhen(adaptive_only)
          .Means("absolute tolerance (rk45, bdf, rosenbrock)"),
      Member("step", KeyType::kNumber, &S::step)
          .Unit("s")
          .In(Positive("a positive step in s"))
          .UnusedWhen(rk4_only)
          .Check([](const S& s, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (s.solver != Solver::kRk4) return std::nullopt;
            // rk4's step count is known before the run: each output interval gets
            // ceil(output_dt / step) equal steps
            const double steps =
                std::ceil(s.duration / s.output_dt - 1e-9) * std::ceil(s.output_dt / s.step - 1e-9);
            if (steps > s.max_steps)
              return Violation{
                  path, fmt::format("expected at most simulation.max_steps = {} rk4 steps over the "
                                    "duration, got {:.3g} (step {} s); raise simulation.max_steps "
                                    "(up to 1e10) or the step",
                                    Num(s.max_steps), steps, Num(s.step))};
            if (s.duration / s.step > kMaxSteps)
              return Violation{
                  path, fmt::format(
                            "expected at most 1e9 steps over the duration, got {:.3g} (step {} s)",
                            s.duration / s.step, Num(s.step))};
            return std::nullopt;
          })
          .Means(
              "rk4 step, the largest (each interval between output times and breakpoints is split "
              "into equal steps); at most `max_steps` (and 1e9) steps over the duration, checked "
              "before the run"),
      Member("max_step", KeyType::kNumber, &S::max_step)
          .Unit("s")
          .In(NonNegative("a step >= 0 in s (0 = no limit)"))
          .UnusedWhen(adaptive_only)
          .Check([](const S& s, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (s.solver != Solver::kRk4 && s.max_step > 0 && s.duration / s.max_step > kMaxSteps)
              return Violation{
                  path, fmt::format("expected at most 1e9 steps over the duration, got {:.3g} "
                                    "(max_step {} s)",
                                    s.duration / s.max_step, Num(s.max_step))};
            return std::nullopt;
          })
          .Means("largest step of rk45, bdf and rosenbrock; 0 = no limit; at most 1e9 steps over "
                 "the duration"),
      Member("max_steps", KeyType::kNumber, &S::max_steps)
          .Unit("steps")
          .In(Interval(100, 1e10, false, false, "a step budget in [100, 1e10]"))
          .Means("a run that needs more solver steps stops with exit code 3 (a too-stiff or "
                 "non-physical config: 2e7 rk45 steps are about 15 s of CPU). `sweep` and "
                 "`sensitivity` lower it per run, see [analysis.md](analysis.md)"),
      Member("max_work", KeyType::kNumber, &S::max_work)
          .Unit("s of reference CPU")
          .In(Interval(0.01, 1e6, false, false, "a work budget in [0.01, 1e6]"))
          .OmitDefault()
          .Means("a run that needs more work stops with exit code 3, and one that stalls (at its "
                 "pace it would need more than 100 times the rest of it) stops early: work "
                 "counted from what the steps did (right-hand sides, Jacobians, LU "
                 "factorisations, event samples and values, output samples), weighted by their "
                 "cost on the reference machine, so 15 is about 15 s of CPU there for every "
                 "solver, with or without contact and stops; a count, so the same on every "
                 "machine and under any load, see [solvers.md](solvers.md#the-work-budget)"),
      Member("isometric", KeyType::kBool, &S::isometric)
          .Means("hold the finger at `initial.q` (blocked-force experiment)"),
  };
  return g;
}

}  // namespace tcpfinger::schema
