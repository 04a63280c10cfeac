// The [finger] and [tendon] tables (params/finger.hpp): one declaration per key
// (docs/architecture.md).
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

// --- [finger] -------------------------------------------------------------------------------

Group<FingerParams> FingerGroup() {
  using F = FingerParams;
  Group<F> g;
  g.table = "finger";
  g.summary = "optional";
  g.owner = [](Config& c) -> F& { return c.finger; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  const auto no_limits = [](const F& f, const Context&) -> std::optional<NotApplicable> {
    if (f.has_limits()) return std::nullopt;
    return NotApplicable{"without finger.joint_limits", "the config has no finger.joint_limits"};
  };
  const auto hard_only = [no_limits](const F& f,
                                     const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = no_limits(f, ctx)) return na;
    if (f.stop == StopKind::kHard) return std::nullopt;
    return NotApplicable{"to finger.stop = \"compliant\" (it is a hard-stop value)",
                         "finger.stop = \"compliant\" does not use it (it is a hard-stop value)"};
  };
  const auto compliant_only = [no_limits](const F& f,
                                          const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = no_limits(f, ctx)) return na;
    if (f.stop == StopKind::kCompliant) return std::nullopt;
    return NotApplicable{"to finger.stop = \"hard\" (it is a compliant-stop value)",
                         "finger.stop = \"hard\" does not use it (it is a compliant-stop value)"};
  };
  g.keys = {
      Choice("model", &F::model, kModelKindNames)
          .ChoiceDocs({"D(q) q'' + C(q, q') q' + phi(q) + c_d q' = tau, every term",
                       "the seed's Simulink model, diag(D(q)) q'' + phi(q) + c_d q' = tau (no "
                       "off-diagonal inertia, no Coriolis)"})
          .Means("the equations of motion"),
      Member("lengths", KeyType::kVector3, &F::lengths)
          .Unit("m")
          .Source("est")
          .In(Positive("a positive length in m"))
          .Means("link lengths l1..l3 (proximal, middle, distal)")
          .Plausible(0.002, 0.3, kMm, [](const std::vector<double>& v) { return Finger(v, "m"); }),
      Member("com", KeyType::kVector3, &F::com)
          .Unit("m")
          .Source("est")
          .DefaultOf([](const F& f) { return Value(Eigen::Vector3d(f.lengths / 2.0)); },
                     "`lengths / 2`")
          .Check(
              [](const F& f, const Context&, const std::string& path) -> std::optional<Violation> {
                const char* link[3] = {"1 (proximal)", "2 (middle)", "3 (distal)"};
                for (int i = 0; i < 3; ++i)
                  if (!(f.com[i] >= 0 && f.com[i] <= f.lengths[i]))
                    return Violation{
                        fmt::format("{}[{}]", path, i),
                        fmt::format("expected the centre of mass on link {}, in [0, {}] m, got {}",
                                    link[i], Num(f.lengths[i]), Num(f.com[i]))};
                return std::nullopt;
              })
          .Means("lc1..lc3: distance of each link's centre of mass from its proximal joint; in [0, "
                 "l_i]")
          .Plausible(0.0, 0.3, kMm),
      Member("masses", KeyType::kVector3, &F::masses)
          .Unit("kg")
          .Source("est")
          .In(Positive("a positive mass in kg"))
          .Means("link masses m1..m3")
          .Plausible(1e-4, 0.5, kGrams,
                     [](const std::vector<double>& v) { return Finger(v, "kg"); }),
      Member("inertias", KeyType::kVector3, &F::inertias)
          .Unit("kg m^2")
          .Source("est")
          .DefaultOf(
              [](const F& f) {
                Eigen::Vector3d I;
                for (int i = 0; i < 3; ++i) I[i] = f.masses[i] * f.lengths[i] * f.lengths[i] / 12.0;
                return Value(I);
              },
              "`m l^2 / 12` (uniform rods)")
          .In(Positive("a positive moment of inertia in kg m^2"))
          .Means("I1..I3, each link's moment of inertia about its centre of mass (z axis)")
          .Plausible(1e-12, 1e-3, UnitMistake{1e-9, 0.0, "g mm^2"}),
      Member("stiffness", KeyType::kVector3, &F::stiffness)
          .Unit("N m/rad")
          .Source("est")
          .In(NonNegative("a stiffness >= 0 in N m/rad"))
          .Means("torsional return springs kt1..kt3 (MCP, PIP, DIP)")
          .Plausible(0.0, 5.0, UnitMistake{1e-3, 0.0, "N mm/rad"}),
      Member("damping", KeyType::kVector3, &F::damping)
          .Unit("N m s/rad")
          .Source("est")
          .In(NonNegative("a damping >= 0 in N m s/rad"))
          .Means("viscous joint damping c_d per joint")
          .Plausible(0.0, 0.5, UnitMistake{1e-3, 0.0, "N mm s/rad"}),
      Member("rest_angles", KeyType::kVector3, &F::rest_angles)
          .Unit("rad")
          .Source("seed")
          .Means("spring neutral angles")
          .Plausible(-kTurn, kTurn, kDegrees, Turns),
      Member("gravity", KeyType::kVector2, &F::gravity)
          .Unit("m/s^2")
          .Source("seed")
          .Means("gravity vector in the finger's plane (the seed: along -y)")
          .Plausible(-30.0, 30.0, UnitMistake{1e-3, 0.0, "mm/s^2"}),
      Member("joint_limits", KeyType::kRanges, &F::joint_limits)
          .Unit("rad")
          .OmitEmpty()
          .Check([](const F& f, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (!f.has_limits()) return std::nullopt;
            for (int i = 0; i < 3; ++i) {
              const Eigen::Vector2d& r = f.joint_limits[static_cast<std::size_t>(i)];
              if (!(r[0] < r[1]))
                return Violation{fmt::format("{}[{}]", path, i),
                                 fmt::format("expected [lo, hi] with lo < hi (rad), got [{}, {}]",
                                             Num(r[0]), Num(r[1]))};
            }
            if (!ctx.config) return std::nullopt;
            const Eigen::Vector3d& q = ctx.config->initial.q;
            for (int i = 0; i < 3; ++i) {
              const Eigen::Vector2d& r = f.joint_limits[static_cast<std::size_t>(i)];
              if (!(q[i] >= r[0] && q[i] <= r[1]))
                return Violation{
                    fmt::format("initial.q[{}]", i),
                    fmt::format(
                        "expected an angle inside finger.joint_limits[{}] = [{}, {}] rad, got {}",
                        i, Num(r[0]), Num(r[1]), Num(q[i]))};
            }
            return std::nullopt;
          })
          .Means("`[[lo1, hi1], [lo2, hi2], [lo3, hi3]]`: each joint's range (q1 absolute from +x, "
                 "q2 and q3 "
                 "relative), lo < hi; `initial.q` must lie inside; absent: no limits "
                 "(docs/equations.md, "
                 "\"Joint limits\")")
          .Plausible(-kTurn, kTurn, kDegrees, Turns),
      Choice("stop", &F::stop, kStopKindNames)
          .RefusedWhen(no_limits)
          .Applies("joint_limits given")
          .ChoiceDocs(
              {"exact: no joint passes its limit; an impact is an event with the velocity jump of "
               "`restitution` through the full inertia matrix, then the joint stays locked (the "
               "constrained dynamics) while the stop pushes, and leaves when it would have to pull",
               "a one-sided spring-damper beyond the limit, tau = -max(0, stop_stiffness d + "
               "stop_damping d') with d the angle past it (MuJoCo-like soft limits)"})
          .Means("how the joint limits hold"),
      Member("restitution", KeyType::kNumber, &F::restitution)
          .Unit("1")
          .In(Interval(0.0, 1.0, false, false, "a restitution in [0, 1]"))
          .RefusedWhen(hard_only)
          .Applies("stop = hard")
          .Means("e of the impact law (Newton's restitution through the full inertia, one e for "
                 "every stop of an impact, so no impact creates energy): 0 plastic (the joint "
                 "stays on its stop), 1 elastic; a bounce lower than the rest height atol + rtol "
                 "|limit| (the solver's tolerance on the angle) is a rest (docs/equations.md, "
                 "\"Joint limits\")"),
      Member("stop_stiffness", KeyType::kNumber, &F::stop_stiffness)
          .Unit("N m/rad")
          .Source("est")
          .In(Positive("a positive stiffness in N m/rad"))
          .RefusedWhen(compliant_only)
          .Applies("stop = compliant")
          .Means("the compliant stop's spring: 10 N m/rad holds 0.09 N m (20 N on the 4.5 mm "
                 "tendon offset) "
                 "within 9 mrad")
          .Plausible(1e-3, 1e4, UnitMistake{1e-3, 0.0, "N mm/rad"}),
      Member("stop_damping", KeyType::kNumber, &F::stop_damping)
          .Unit("N m s/rad")
          .Source("est")
          .In(NonNegative("a damping >= 0 in N m s/rad"))
          .RefusedWhen(compliant_only)
          .Applies("stop = compliant")
          .Means("the compliant stop's damper (only while past the limit; the stop never pulls)")
          .Plausible(0.0, 10.0, UnitMistake{1e-3, 0.0, "N mm s/rad"}),
  };
  return g;
}

// --- [tendon] -------------------------------------------------------------------------------

Group<TendonParams> TendonGroup() {
  using T = TendonParams;
  Group<T> g;
  g.table = "tendon";
  g.summary = "optional";
  g.owner = [](Config& c) -> T& { return c.actuators.front().tendon; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return !c.actuator_form(); };
  g.absent_why = "the config gives its actuators as [[actuator]] tables";
  g.keys = {
      Member("offset", KeyType::kNumber, &T::offset)
          .Unit("m")
          .Source("seed")
          .In(Positive("a positive tendon offset in m"))
          .Means("tendon offset e")
          .Plausible(2e-4, 0.03, kMm),
      Member("torque_fractions", KeyType::kVector3, &T::torque_fractions)
          .Unit("1 (fraction)")
          .Source("est")
          .In(NonNegative("a fraction >= 0"))
          .Means("alpha, beta, gamma: tau = F e [alpha, beta, gamma]")
          .Plausible(0.0, 5.0),
  };
  return g;
}

}  // namespace tcpfinger::schema
