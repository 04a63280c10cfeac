// The config schema: every key of a run config, declared once. Reading, range checks, the run
// record, path rewriting, --set paths, the no-effect warnings and the docs/config.md tables all
// come from these declarations (schema_engine.hpp, config.cpp). To add a key: one declaration
// here and its use (docs/architecture.md).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>

#include "schema_engine.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::schema {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double x) { return FormatNumber(x); }

// --- declaring keys on a struct's members ---------------------------------------------------

template <class O, class T>
Key<O> Member(const char* name, KeyType type, T O::*m) {
  Key<O> k;
  k.name = name;
  k.type = type;
  k.get = [m](const O& o) { return Value(o.*m); };
  k.set = [m](O& o, const Value& v) { o.*m = std::get<T>(v); };
  return k;
}

// a member of a member (InputSpec::profile.value)
template <class O, class S, class T>
Key<O> Member(const char* name, KeyType type, S O::*outer, T S::*m) {
  Key<O> k;
  k.name = name;
  k.type = type;
  k.get = [outer, m](const O& o) { return Value(o.*outer.*m); };
  k.set = [outer, m](O& o, const Value& v) { o.*outer.*m = std::get<T>(v); };
  return k;
}

template <class O, class E, std::size_t N>
Key<O> Choice(const char* name, E O::*m, const NamedValue<E> (&names)[N]) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kChoice;
  k.get = [m, &names](const O& o) { return Value(std::string(NameIn(names, o.*m))); };
  k.set = [m, &names](O& o, const Value& v) { o.*m = *ValueIn(names, std::get<std::string>(v)); };
  k.choices = NamesOf(names);
  return k;
}

template <class O, class S, class E, std::size_t N>
Key<O> Choice(const char* name, S O::*outer, E S::*m, const NamedValue<E> (&names)[N]) {
  Key<O> k;
  k.name = name;
  k.type = KeyType::kChoice;
  k.get = [outer, m, &names](const O& o) { return Value(std::string(NameIn(names, o.*outer.*m))); };
  k.set = [outer, m, &names](O& o, const Value& v) {
    o.*outer.*m = *ValueIn(names, std::get<std::string>(v));
  };
  k.choices = NamesOf(names);
  return k;
}

// --- what a real finger and muscle have (PlausibilityWarnings) -----------------------------

const UnitMistake kMm{1e-3, 0.0, "mm"};
const UnitMistake kGrams{1e-3, 0.0, "g"};
const UnitMistake kDegrees{std::numbers::pi / 180.0, 0.0, "deg"};
const UnitMistake kKelvin{1.0, -273.15, "K"};
const UnitMistake kMs{1e-3, 0.0, "ms"};

double Sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}
std::string Finger(const std::vector<double>& v, const char* unit) {
  return fmt::format("is a {} {} finger", FormatNumber(Sum(v)), unit);
}
std::string Turns(const std::vector<double>&) { return "is more than a full turn (2 pi rad)"; }
constexpr double kTurn = 2.0 * std::numbers::pi;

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

// --- [[object]] -----------------------------------------------------------------------------

ArrayGroup<ObjectParams> ObjectGroup() {
  using O = ObjectParams;
  ArrayGroup<O> ag;
  ag.elements = [](Config& c) -> std::vector<O>& { return c.objects; };
  ag.max_elements = static_cast<std::size_t>(kMaxObjects);
  Group<O>& g = ag.element;
  g.table = "object";
  g.summary = fmt::format(
      "optional, repeatable: one `[[object]]` table per rigid object fixed in the finger's plane, "
      "at most {} (docs/contact.md)",
      kMaxObjects);
  auto only = [](ObjectKind kind) {
    return [kind](const O& o, const Context&) -> std::optional<NotApplicable> {
      if (o.type == kind) return std::nullopt;
      const char* type = NameIn(kObjectKindNames, o.type);
      return NotApplicable{fmt::format("to object type \"{}\"", type),
                           fmt::format("type = \"{}\" does not read it", type)};
    };
  };
  g.keys = {
      Choice("type", &O::type, kObjectKindNames)
          .Required()
          .ChoiceDocs(
              {"a half-space: its surface through `point`, `normal` pointing out of the solid",
               "a cylinder seen in section (its axis normal to the finger's plane): "
               "`center`, `radius`"})
          .Means("the object's shape, fixed in the finger's plane (MCP joint at the origin)"),
      Member("point", KeyType::kVector2, &O::point)
          .Unit("m")
          .Required("[x, y] in m")
          .RefusedWhen(only(ObjectKind::kPlane))
          .Applies("type = plane")
          .Means("a point of the plane's surface")
          .Plausible(-0.5, 0.5, kMm),
      Member("normal", KeyType::kVector2, &O::normal)
          .Unit("1 (direction)")
          .Required("[nx, ny], a direction")
          .RefusedWhen(only(ObjectKind::kPlane))
          .Applies("type = plane")
          .Check(
              [](const O& o, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!(o.normal.norm() > 0.0) || !std::isfinite(o.normal.norm()))
                  return Violation{path, fmt::format("expected a non-zero direction, got [{}, {}]",
                                                     Num(o.normal[0]), Num(o.normal[1]))};
                return std::nullopt;
              })
          .Means("the direction out of the solid (normalised; any length > 0)"),
      Member("center", KeyType::kVector2, &O::center)
          .Unit("m")
          .Required("[x, y] in m")
          .RefusedWhen(only(ObjectKind::kCircle))
          .Applies("type = circle")
          .Means("the circle's centre")
          .Plausible(-0.5, 0.5, kMm),
      Member("radius", KeyType::kNumber, &O::radius)
          .Unit("m")
          .Required()
          .RefusedWhen(only(ObjectKind::kCircle))
          .Applies("type = circle")
          .In(Positive("a positive radius in m"))
          .Means("the circle's radius")
          .Plausible(5e-4, 0.3, kMm),
  };
  return ag;
}

// --- [contact] ------------------------------------------------------------------------------

// MCP, PIP, DIP and fingertip at the angles q (the kinematics of model/kinematics.hpp, which
// the params may not include: q1 absolute, q2 and q3 relative)
std::array<Eigen::Vector2d, 4> FingerPoints(const FingerParams& f, const Eigen::Vector3d& q) {
  std::array<Eigen::Vector2d, 4> p{};
  p[0] = Eigen::Vector2d::Zero();
  double th = 0.0;
  for (int i = 0; i < 3; ++i) {
    th += q[i];
    p[static_cast<std::size_t>(i) + 1] =
        p[static_cast<std::size_t>(i)] + f.lengths[i] * Eigen::Vector2d(std::cos(th), std::sin(th));
  }
  return p;
}

Group<ContactParams> ContactGroup() {
  using K = ContactParams;
  Group<K> g;
  g.table = "contact";
  g.summary = "optional; read when there are `[[object]]` tables (docs/contact.md)";
  g.owner = [](Config& c) -> K& { return c.contact; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return !c.objects.empty(); };
  g.absent_why = "the config has no [[object]] tables";
  const auto with_objects = [](const K&, const Context& ctx) -> std::optional<NotApplicable> {
    if (!ctx.config || !ctx.config->objects.empty()) return std::nullopt;
    return NotApplicable{"without [[object]] tables", "the config has no [[object]] tables"};
  };
  g.keys = {
      Member("stiffness", KeyType::kNumber, &K::stiffness)
          .Unit("N/m^n")
          .Source("derived")
          .In(Positive("a positive contact stiffness in N/m^n"))
          .RefusedWhen(with_objects)
          .Means("k of fn = max(0, k d^n + c d^n d'): Hertz, k = 4/3 E* sqrt(R), for a printed PLA "
                 "fingertip (E = 3.5 GPa, nu = 0.35, R = 5 mm; estimates) on a rigid object")
          .Plausible(1e3, 1e12),
      Member("exponent", KeyType::kNumber, &K::exponent)
          .Unit("1")
          .Source("lit")
          .In(Interval(1.0, 3.0, false, false, "an exponent in [1, 3]"))
          .RefusedWhen(with_objects)
          .Means("n: 1.5 for Hertzian contact of curved bodies (Hertz), 1 for a linear spring"),
      Member("damping", KeyType::kNumber, &K::damping)
          .Unit("N s/m^(n+1)")
          .Source("est")
          .In(NonNegative("a contact damping >= 0 in N s/m^(n+1)"))
          .RefusedWhen(with_objects)
          .Means("c (Hunt & Crossley's damping): c = 3 k (1 - e^2) / (4 v) (Lankarani & "
                 "Nikravesh) with a restitution e = 0.7 at v = 0.1 m/s (estimates)")
          .Plausible(0.0, 1e14),
      Member("friction", KeyType::kNumber, &K::friction)
          .Unit("1")
          .Source("est")
          .In(NonNegative("a friction coefficient >= 0"))
          .RefusedWhen(with_objects)
          .Means("mu, Coulomb friction of printed PLA on a rigid object (an estimate)")
          .Plausible(0.0, 2.0),
      Member("slip_velocity", KeyType::kNumber, &K::slip_velocity)
          .Unit("m/s")
          .Source("est")
          .In(Positive("a positive slip velocity in m/s"))
          .RefusedWhen(with_objects)
          .Means("v_s, the friction's regularisation: ft = -mu fn tanh(v_t / v_s), so friction is "
                 "76 % of mu fn at this slip speed and a viscous drag mu fn / v_s below it")
          .Plausible(1e-5, 1.0, UnitMistake{1e-3, 0.0, "mm/s"}),
      Member("links", KeyType::kBool, &K::links)
          .RefusedWhen(with_objects)
          .Means("contact on the whole finger: each link a capsule of `link_radius` (PIP, DIP and "
                 "the fingertip are its caps); false: the fingertip point only"),
      Member("link_radius", KeyType::kNumber, &K::link_radius)
          .Unit("m")
          .Source("est")
          .In(Positive("a positive radius in m"))
          .RefusedWhen(with_objects)
          .UnusedWhen([](const K& k, const Context&) -> std::optional<std::string> {
            if (!k.links) return "contact.links = false (the fingertip is a point)";
            return std::nullopt;
          })
          .Means("the links' capsule radius (half the finger's thickness)")
          .Plausible(5e-4, 0.05, kMm),
  };
  // the finger must not start inside an object (at initial.q)
  g.check = [](const K& k, const Context& ctx) -> std::optional<Violation> {
    if (!ctx.config) return std::nullopt;
    const Config& c = *ctx.config;
    const std::array<Eigen::Vector2d, 4> p = FingerPoints(c.finger, c.initial.q);
    static const char* const kLinkNames[3] = {"link 1 (MCP-PIP)", "link 2 (PIP-DIP)",
                                              "link 3 (DIP-tip)"};
    for (std::size_t i = 0; i < c.objects.size(); ++i) {
      const ObjectParams& o = c.objects[i];
      std::string what;
      double depth = 0.0;
      if (k.links) {
        for (std::size_t l = 0; l < 3 && what.empty(); ++l) {
          const Eigen::Vector2d s = NearestOnSegment(o, p[l], p[l + 1]);
          depth = k.link_radius - SignedDistance(o, s);
          if (depth > 0.0) what = kLinkNames[l];
        }
      } else {
        depth = -SignedDistance(o, p[3]);
        if (depth > 0.0) what = "the fingertip";
      }
      if (!what.empty())
        return Violation{
            fmt::format("object[{}]", i),
            fmt::format("the finger starts inside this object: {} is {} m deep in it at initial.q "
                        "= [{}, {}, {}] rad",
                        what, Num(depth), Num(c.initial.q[0]), Num(c.initial.q[1]),
                        Num(c.initial.q[2]))};
    }
    return std::nullopt;
  };
  return g;
}

// --- [tendon] -------------------------------------------------------------------------------

Group<TendonParams> TendonGroup() {
  using T = TendonParams;
  Group<T> g;
  g.table = "tendon";
  g.summary = "optional";
  g.owner = [](Config& c) -> T& { return c.tendon; };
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
      Member("isometric", KeyType::kBool, &S::isometric)
          .Means("hold the finger at `initial.q` (blocked-force experiment)"),
  };
  return g;
}

// --- [input] --------------------------------------------------------------------------------

// the profile types that read a key
std::function<std::optional<NotApplicable>(const InputSpec&, const Context&)> OnlyFor(
    std::vector<ProfileKind> kinds, const std::string& table = "input") {
  return [kinds, table](const InputSpec& in, const Context&) -> std::optional<NotApplicable> {
    if (std::find(kinds.begin(), kinds.end(), in.profile.kind) != kinds.end()) return std::nullopt;
    const char* type = NameIn(kProfileKindNames, in.profile.kind);
    return NotApplicable{fmt::format("to {} type \"{}\"", table, type),
                         fmt::format("{}.type = \"{}\" does not read it", table, type)};
  };
}

std::string TypesText(std::initializer_list<ProfileKind> kinds) {
  std::string s = "type = ";
  for (auto it = kinds.begin(); it != kinds.end(); ++it)
    s += (it == kinds.begin() ? "" : ", ") + std::string(NameIn(kProfileKindNames, *it));
  return s;
}

double ProfileMin(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant:
      return p.value;
    case ProfileKind::kStep:
      return std::min(p.value, p.before);
    case ProfileKind::kTable:
    case ProfileKind::kCsv: {
      double m = p.points.front()[1];
      for (const auto& pt : p.points) m = std::min(m, pt[1]);
      return m;
    }
    case ProfileKind::kSine:
    case ProfileKind::kChirp:
      return std::min(p.before, p.offset - std::abs(p.amplitude));
    case ProfileKind::kPwm:
      return std::min(p.amplitude, p.before);
  }
  return 0.0;
}

// the key that holds the profile's minimum (for an error message that points at it)
std::string ProfileMinKey(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant:
      return "input.value";
    case ProfileKind::kStep:
      return p.before < p.value ? "input.before" : "input.value";
    case ProfileKind::kTable:
      return "input.points";
    case ProfileKind::kCsv:
      return "input.file";
    case ProfileKind::kSine:
    case ProfileKind::kChirp:
      return p.before < p.offset - std::abs(p.amplitude) ? "input.before" : "input.offset";
    case ProfileKind::kPwm:
      return p.before < p.amplitude ? "input.before" : "input.amplitude";
  }
  return "input.type";
}

// a profile's values by what they are: a force of a few newtons, a power of a few watts, ...
std::optional<Plausibility> InputPlausible(const InputSpec& in) {
  switch (in.quantity) {
    case Quantity::kForce:
      return Plausibility{0.0, 100.0, {}, {}};
    case Quantity::kPower:
      return Plausibility{0.0, 20.0, UnitMistake{1e-3, 0.0, "mW"}, {}};
    case Quantity::kVoltage:
      return Plausibility{0.0, 200.0, UnitMistake{1e-3, 0.0, "mV"}, {}};
    case Quantity::kCurrent:
      return Plausibility{0.0, 10.0, UnitMistake{1e-3, 0.0, "mA"}, {}};
    case Quantity::kTemperature:
      return Plausibility{-50.0, 350.0, kKelvin, {}};
  }
  return std::nullopt;
}

// [input], or the profile of [controller.reference] (in the measured signal's unit) or of
// [controller.feedforward] (in the controller output's unit): the same profile keys (type,
// value, points, ...), the two controller profiles without quantity and fan
enum class ProfileRole { kInput, kReference, kFeedforward };

Group<InputSpec> MakeProfileGroup(const std::string& table, ProfileRole role) {
  using In = InputSpec;
  using P = Profile;
  using PK = ProfileKind;
  Group<In> g;
  g.table = table;
  if (role == ProfileRole::kReference) {
    g.summary = "required with [controller]";
    g.owner = [](Config& c) -> In& { return c.controller.reference; };
    g.context = [](const Config& c) { return Context{&c, nullptr}; };
    g.present = [](const Config& c) { return c.controller.enabled(); };
    g.absent_why = "without a [controller]";
  } else if (role == ProfileRole::kFeedforward) {
    g.summary = "optional with [controller]";
    g.owner = [](Config& c) -> In& { return c.controller.feedforward; };
    g.context = [](const Config& c) { return Context{&c, nullptr}; };
    g.present = [](const Config& c) {
      return c.controller.enabled() && c.controller.has_feedforward;
    };
    g.absent_why = "without a [controller.feedforward] table";
  } else {
    g.summary = "required (unless a [controller] computes the input)";
    g.required = true;
    g.required_what = "an [input] table (quantity, type, ...)";
    g.owner = [](Config& c) -> In& { return c.input; };
    g.context = [](const Config& c) { return Context{&c, &c.input, &c.muscle}; };
    g.present = [](const Config& c) { return !c.controller.enabled() && !c.actuator_form(); };
    g.absent_why = "with a [controller] (it computes the input)";
  }
  std::function<std::string(const In&)> qty_unit = [](const In& in) {
    return std::string(QuantityUnit(in.quantity));
  };
  std::string qty_doc = "quantity's unit";
  if (role == ProfileRole::kReference) {
    qty_unit = [](const In&) { return std::string("controller.measure's unit"); };
    qty_doc = "controller.measure's unit (rad, m or N)";
  } else if (role == ProfileRole::kFeedforward) {
    qty_unit = [](const In&) { return std::string("controller.quantity's unit"); };
    qty_doc = "controller.quantity's unit (N, W, V or A)";
  }
  auto only = [table](std::vector<ProfileKind> kinds) { return OnlyFor(std::move(kinds), table); };
  const auto timed = {PK::kStep, PK::kSine, PK::kPwm, PK::kChirp};
  const auto sines = {PK::kSine, PK::kChirp};
  g.keys = {
      Choice("quantity", &In::quantity, kQuantityNames)
          .ChoiceDocs({"the tendon force F in N (force input simulation, FIS)",
                       "electrical power in W", "voltage across the muscle in V",
                       "current through the muscle in A",
                       "the muscle temperature in deg C (drives the thermal force law directly)"})
          .Means("what the profile prescribes; electric inputs and temperature need a muscle "
                 "(default: "
                 "`thermal`)"),
      Choice("type", &In::profile, &P::kind, kProfileKindNames)
          .Required()
          .ChoiceDocs(
              {"u = value", "u = value for t0 <= t < t1, else `before` (a pulse with t1)",
               "piecewise linear through `points`, held constant beyond the ends",
               "a measured profile from a CSV file, interpolated like `table`",
               "u = offset + amplitude sin(2 pi frequency (t - t0) + phase) for t0 <= t < t1, "
               "else `before`",
               "a pulse train: amplitude for the first duty x period of each period from t0, "
               "else `before`",
               "a linear frequency sweep: u = offset + amplitude sin(phase + 2 pi (f0 tau + (f1 - "
               "f0) "
               "tau^2 / (2 (t1 - t0)))), tau = t - t0, for t0 <= t < t1 (t1 required), else "
               "`before`; "
               "f0 = `frequency`, f1 = `frequency_end`"})
          .Means("the profile's shape"),
      Member("value", KeyType::kNumber, &In::profile, &P::value)
          .UnitOf(qty_unit, qty_doc)
          .Required()
          .RefusedWhen(only({PK::kConstant, PK::kStep}))
          .Applies(TypesText({PK::kConstant, PK::kStep}))
          .Means("the value u")
          .PlausibleOf(InputPlausible),
      Member("points", KeyType::kPoints, &In::profile, &P::points)
          .UnitOf(qty_unit, "s, " + qty_doc)
          .Required("an array of [t (s), value ({unit})] pairs")
          .RefusedWhen(only({PK::kTable}))
          .Applies(TypesText({PK::kTable}))
          .Means("`[[t, u], ...]`, t strictly increasing; at most 1e7 points")
          .PlausibleOf(InputPlausible),
      Member("file", KeyType::kFile, &In::profile, &P::file)
          .Unit("path")
          .Required("a CSV file path (relative to the config)")
          .ResolvedIn([](In& in) -> std::string& { return in.profile.file_resolved; })
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV file, relative to the config (the run record holds it absolute)"),
      Member("time_column", KeyType::kString, &In::profile, &P::time_column)
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV column of the time, s"),
      Member("value_column", KeyType::kString, &In::profile, &P::value_column)
          .Required("the name of the CSV column with the input")
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV column of the input value (in the quantity's unit)"),
      Member("amplitude", KeyType::kNumber, &In::profile, &P::amplitude)
          .UnitOf(qty_unit, qty_doc)
          .Required()
          .RefusedWhen(only({PK::kSine, PK::kPwm, PK::kChirp}))
          .Applies(TypesText({PK::kSine, PK::kPwm, PK::kChirp}))
          .Means("sine or chirp amplitude, or the pwm on-value")
          .PlausibleOf(InputPlausible),
      Member("frequency", KeyType::kNumber, &In::profile, &P::frequency)
          .Unit("Hz")
          .Required()
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .In(Positive("a positive frequency in Hz"))
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            const Profile& p = in.profile;
            if (!ctx.config) return std::nullopt;
            // the periods while the sine is on within the run: from max(t0, 0) to min(t1, duration)
            const double span = std::max(
                0.0, std::min(ctx.config->simulation.duration, p.t1) - std::max(p.t0, 0.0));
            const double f = p.kind == ProfileKind::kChirp ? std::max(p.frequency, p.frequency_end)
                                                           : p.frequency;
            if (f * span > 1e6)
              return Violation{
                  path,
                  fmt::format("expected at most 1e6 periods in the run, got {:.3g}", f * span)};
            return std::nullopt;
          })
          .Means("sine frequency, or the chirp's at t0; at most 1e6 periods in the run")
          .Plausible(0.0, 1000.0),
      Member("frequency_end", KeyType::kNumber, &In::profile, &P::frequency_end)
          .Unit("Hz")
          .Required()
          .RefusedWhen(only({PK::kChirp}))
          .Applies(TypesText({PK::kChirp}))
          .In(Positive("a positive frequency in Hz"))
          .Means("the chirp's frequency at t1")
          .Plausible(0.0, 1000.0),
      Member("phase", KeyType::kNumber, &In::profile, &P::phase)
          .Unit("rad")
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .Means("phase"),
      Member("offset", KeyType::kNumber, &In::profile, &P::offset)
          .UnitOf(qty_unit, qty_doc)
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .Means("the sine's mean value")
          .PlausibleOf(InputPlausible),
      Member("period", KeyType::kNumber, &In::profile, &P::period)
          .Unit("s")
          .Required()
          .RefusedWhen(only({PK::kPwm}))
          .Applies(TypesText({PK::kPwm}))
          .In(Positive("a positive period in s"))
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            const Profile& p = in.profile;
            if (ctx.config && p.period * 1e6 < ctx.config->simulation.duration && std::isinf(p.t1))
              return Violation{path,
                               fmt::format("expected at most 1e6 periods in the run, got {:.3g}",
                                           ctx.config->simulation.duration / p.period)};
            return std::nullopt;
          })
          .Means("the pwm period; at most 1e6 periods in the run"),
      Member("duty", KeyType::kNumber, &In::profile, &P::duty)
          .Unit("1 (fraction of the period)")
          .RefusedWhen(only({PK::kPwm}))
          .Applies(TypesText({PK::kPwm}))
          .In(Interval(0, 1, true, false, "a duty cycle in (0, 1]"))
          .Means("the fraction of each period that is on"),
      Member("t0", KeyType::kNumber, &In::profile, &P::t0)
          .Unit("s")
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Means("start time"),
      Member("t1", KeyType::kNumber, &In::profile, &P::t1)
          .Unit("s")
          .OmitNonFinite()
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Check([](const In& in, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!(in.profile.t1 > in.profile.t0))
              return Violation{path, fmt::format("expected an end time after t0 = {} s, got {}",
                                                 Num(in.profile.t0), Num(in.profile.t1))};
            if (in.profile.kind == ProfileKind::kChirp && !std::isfinite(in.profile.t1))
              return Violation{
                  path,
                  "expected the chirp's end time in s (the sweep reaches frequency_end at t1)"};
            return std::nullopt;
          })
          .Means("end time (default: never; a chirp needs it)"),
      Member("before", KeyType::kNumber, &In::profile, &P::before)
          .UnitOf(qty_unit, qty_doc)
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Means("the value outside [t0, t1)")
          .PlausibleOf(InputPlausible),
      Member("fan", KeyType::kPoints, &In::fan)
          .Unit("s, 1 (0 off, 1 on)")
          .OmitEmpty()
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (in.fan.empty()) return std::nullopt;
            for (std::size_t i = 0; i < in.fan.size(); ++i)
              if (in.fan[i][1] != 0.0 && in.fan[i][1] != 1.0)
                return Violation{
                    fmt::format("{}[{}]", path, i),
                    fmt::format("expected the fan off (0) or on (1), got {}", Num(in.fan[i][1]))};
            if (ctx.muscle && (ctx.muscle->model != MuscleKind::kThermal ||
                               in.quantity == Quantity::kTemperature))
              return Violation{path,
                               "expected a thermal muscle with a heat balance (power, voltage or "
                               "current input): "
                               "the fan changes its heat loss"};
            return std::nullopt;
          })
          .Means("the fan, `[[t, 0 or 1], ...]`, t strictly increasing: each value holds from its "
                 "time to "
                 "the next (off before the first); on, the muscle loses heat by forced convection "
                 "(`muscle.heat_loss_fan` or `heat_transfer_coefficient_fan`)"),
  };
  g.after_read = [](In& in, detail::TableReader&, const std::filesystem::path&) {
    Profile& p = in.profile;
    if (p.kind != ProfileKind::kCsv) return;
    const CsvTable csv = CsvTable::Read(p.file_resolved);
    const std::vector<double> t = csv.Times(p.time_column);
    const std::vector<double> u = csv.Numbers(p.value_column);
    if (t.empty()) throw InputError(fmt::format("{}: no data rows", p.file_resolved));
    for (std::size_t i = 0; i < t.size(); ++i) p.points.emplace_back(t[i], u[i]);
  };
  if (role != ProfileRole::kInput) {
    // the controller's profiles have no quantity and no fan; their values are the measured
    // signal's (reference) or the output's (feedforward), any sign
    std::erase_if(g.keys, [](const Key<In>& k) {
      return std::string_view(k.name) == "quantity" || std::string_view(k.name) == "fan";
    });
    for (Key<In>& k : g.keys) k.plausible = nullptr;
    g.check = [table](const In& in, const Context&) -> std::optional<Violation> {
      const Profile& p = in.profile;
      if ((p.kind == ProfileKind::kTable || p.kind == ProfileKind::kCsv) &&
          p.points.size() > 10'000'000)
        return Violation{table + ".points", "expected at most 1e7 points"};
      return std::nullopt;
    };
    return g;
  }
  g.check = [](const In& in, const Context&) -> std::optional<Violation> {
    const Profile& p = in.profile;
    const Quantity qty = in.quantity;
    if ((p.kind == ProfileKind::kTable || p.kind == ProfileKind::kCsv) &&
        p.points.size() > 10'000'000)
      return Violation{"input.points", "expected at most 1e7 points"};
    const double umin = ProfileMin(p);
    if ((qty == Quantity::kForce || qty == Quantity::kPower) && umin < 0)
      return Violation{
          ProfileMinKey(p),
          fmt::format(
              "expected a {} profile >= 0 {} (a tendon pulls, power heats), its minimum is {}",
              QuantityName(qty), QuantityUnit(qty), Num(umin))};
    if (qty == Quantity::kTemperature && umin <= -273.15)
      return Violation{
          ProfileMinKey(p),
          fmt::format("expected temperatures above -273.15 deg C, the minimum is {}", Num(umin))};
    return std::nullopt;
  };
  return g;
}

// --- [muscle] -------------------------------------------------------------------------------

using MuscleWhy = std::function<std::optional<std::string>(const MuscleParams&, const Context&)>;

// the first rule that says why
MuscleWhy FirstOf(std::vector<MuscleWhy> rules) {
  return [rules](const MuscleParams& m, const Context& ctx) -> std::optional<std::string> {
    for (const auto& r : rules)
      if (auto why = r(m, ctx)) return why;
    return std::nullopt;
  };
}

Quantity QuantityOf(const Context& ctx) {
  return ctx.input ? ctx.input->quantity : Quantity::kForce;
}

double MaxPoleRealPart(const std::vector<double>& a) {
  // the largest real part of the roots of a_0 s^n + ... + a_n (highest power first), from the
  // eigenvalues of the companion matrix
  const int n = static_cast<int>(a.size()) - 1;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) comp(0, j) = -a[static_cast<std::size_t>(j + 1)] / a[0];
  for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return es.eigenvalues().real().maxCoeff();
}

Group<MuscleParams> MuscleGroup() {
  using M = MuscleParams;
  Group<M> g;
  g.table = "muscle";
  g.summary = "optional; absent = force input, or the default thermal muscle for electric inputs";
  g.owner = [](Config& c) -> M& { return c.muscle; };
  g.context = [](const Config& c) { return Context{&c, &c.input, &c.muscle}; };
  g.present = [](const Config& c) {
    return c.muscle.model != MuscleKind::kNone && !c.actuator_form();
  };
  g.absent_why = "the config has no muscle model (a force input drives the tendon)";
  g.on_absent = [](Config& c) {
    // the physics is the default for electric inputs
    if (c.input.quantity != Quantity::kForce) c.muscle.model = MuscleKind::kThermal;
  };
  const MuscleWhy thermal_value = [](const M& m, const Context&) -> std::optional<std::string> {
    if (m.model == MuscleKind::kTransferFunction)
      return "muscle.model = \"transfer_function\" does not use it (it is a thermal-model value)";
    return std::nullopt;
  };
  const MuscleWhy heat_balance = [](const M&, const Context& ctx) -> std::optional<std::string> {
    if (QuantityOf(ctx) == Quantity::kTemperature)
      return "input.quantity = \"temperature\" sets the temperature directly (no heat balance)";
    return std::nullopt;
  };
  const MuscleWhy electric_only = [](const M&, const Context& ctx) -> std::optional<std::string> {
    const Quantity q = QuantityOf(ctx);
    if (q != Quantity::kVoltage && q != Quantity::kCurrent)
      return fmt::format("input.quantity = \"{}\" needs no electrical resistance", QuantityName(q));
    return std::nullopt;
  };
  const MuscleWhy denominator_given = [](const M& m, const Context&) -> std::optional<std::string> {
    if (!m.denominator.empty())
      return "muscle.numerator/denominator replace gain and time_constant";
    return std::nullopt;
  };
  const auto tf_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model != MuscleKind::kThermal) return std::nullopt;
    return NotApplicable{
        "to muscle model \"thermal\" (it is a transfer_function key)",
        "muscle.model = \"thermal\" does not use it (it is a transfer-function value)"};
  };
  // parameters = "lumped" takes C_th, lambda, k, c and R0; "geometry" derives them
  const auto lumped_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.parameters != MuscleParameters::kGeometry) return std::nullopt;
    return NotApplicable{
        "to muscle.parameters = \"geometry\" (the value is derived from the geometry; "
        "tcpfinger muscle prints it)",
        "muscle.parameters = \"geometry\" derives it"};
  };
  const auto geometry_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry)
      return std::nullopt;
    return NotApplicable{
        "unless muscle.parameters = \"geometry\" (a muscle described by its geometry)",
        "muscle.parameters = \"lumped\" does not read it"};
  };
  const auto thermal_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal) return std::nullopt;
    return NotApplicable{"to muscle model \"transfer_function\" (it is a thermal-model key)",
                         "muscle.model = \"transfer_function\" does not use it"};
  };
  // an optional geometry value (NaN: not given) must be positive when given
  const auto positive_if_given = [](double M::*key, const char* what) {
    return [key, what](const M& m, const Context&,
                       const std::string& path) -> std::optional<Violation> {
      const double v = m.*key;
      if (std::isnan(v) || (v > 0 && std::isfinite(v))) return std::nullopt;
      return Violation{path, fmt::format("expected {}, got {}", what, Num(v))};
    };
  };
  const std::string geo = "parameters = geometry";
  const auto natural_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal && m.convection == Convection::kNatural)
      return std::nullopt;
    return NotApplicable{"unless muscle.convection = \"natural\"",
                         "muscle.convection = \"linear\" does not read it"};
  };
  const auto natural_lumped_only =
      [natural_only](const M& m, const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = natural_only(m, ctx)) return na;
    if (m.parameters == MuscleParameters::kLumped) return std::nullopt;
    return NotApplicable{
        "to muscle.parameters = \"geometry\" (eps sigma A follows from emissivity and the fibre's "
        "surface)",
        "muscle.parameters = \"geometry\" derives it"};
  };
  const auto natural_geometry_only =
      [natural_only](const M& m, const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = natural_only(m, ctx)) return na;
    if (m.parameters == MuscleParameters::kGeometry) return std::nullopt;
    return NotApplicable{
        "unless muscle.parameters = \"geometry\" (a lumped muscle gives radiation_coefficient)",
        "muscle.parameters = \"lumped\" does not read it"};
  };
  auto ambient = [](const M& m) { return Value(m.ambient_temperature); };
  const Range kelvin = Interval(-273.15, kInf, true, false, "a temperature above -273.15 deg C");
  const std::string tf = "model = transfer_function";
  g.keys = {
      Choice("model", &M::model, kMuscleKindNames)
          .Required()
          .ChoiceDocs({"lumped electro-thermo-mechanical model (Yip & Niemeyer)",
                       "a linear transfer function from power to force (the journal paper's form)"})
          .Means("the muscle model (docs/muscle.md)"),
      Choice("parameters", &M::parameters, kMuscleParametersNames)
          .ChoiceDocs(
              {"C_th, lambda, k, c and R0 given as lumped values",
               "the muscle as built (length, fibre and coil diameters, turns, materials, air): "
               "C_th, lambda, R0, k and c derived (docs/muscle.md; `tcpfinger muscle` prints "
               "them)"})
          .RefusedWhen(thermal_only)
          .OmitDefault()
          .Applies("model = thermal")
          .Means("how the thermal muscle is described"),
      Member("heat_capacity", KeyType::kNumber, &M::heat_capacity)
          .Unit("J/K")
          .Source("derived")
          .In(Positive("a positive heat capacity in J/K"))
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("C_th (175 mm of thread)")
          .Plausible(1e-5, 50.0, UnitMistake{1e-3, 0.0, "mJ/K"}),
      Member("heat_loss", KeyType::kNumber, &M::heat_loss)
          .Unit("W/K")
          .Source("derived")
          .In(Positive("a positive heat-loss coefficient in W/K"))
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("lambda, heat-transfer coefficient x area")
          .Plausible(1e-5, 10.0, UnitMistake{1e-3, 0.0, "mW/K"}),
      Choice("convection", &M::convection, kConvectionNames)
          .ChoiceDocs(
              {"Q = lambda (T - T_amb)",
               "natural convection and radiation: Q = lambda (|dT| / dT_ref)^n dT + eps sigma A "
               "(T^4 - T_amb^4), in kelvin (docs/muscle.md)"})
          .RefusedWhen(thermal_only)
          .OmitDefault()
          .Applies("model = thermal")
          .UnusedWhen(heat_balance)
          .Means("the heat loss to the air"),
      Member("convection_exponent", KeyType::kNumber, &M::convection_exponent)
          .Unit("1")
          .Source("lit")
          .In(Interval(0, 1, false, false, "an exponent in [0, 1]"))
          .RefusedWhen(natural_only)
          .Applies("convection = natural")
          .UnusedWhen(heat_balance)
          .Means("n of h ~ dT^n: 1/4 for laminar natural convection from a horizontal cylinder "
                 "(Churchill & "
                 "Chu 1975; Morgan 1975); 0 gives the linear law"),
      Member("convection_reference_rise", KeyType::kNumber, &M::convection_reference_rise)
          .Unit("K")
          .Source("est")
          .In(Positive("a positive temperature rise in K"))
          .RefusedWhen(natural_only)
          .Applies("convection = natural")
          .UnusedWhen(heat_balance)
          .Means("dT_ref, the rise above ambient at which `heat_loss` (or "
                 "`heat_transfer_coefficient`) holds")
          .Plausible(1.0, 300.0),
      Member("radiation_coefficient", KeyType::kNumber, &M::radiation_coefficient)
          .Unit("W/K^4")
          .In(NonNegative("a coefficient >= 0 in W/K^4"))
          .RefusedWhen(natural_lumped_only)
          .Applies("convection = natural, parameters = lumped")
          .UnusedWhen(heat_balance)
          .Means("eps sigma A of the radiation term (0: none); sigma = 5.670374419e-8 W/(m^2 K^4)")
          .Plausible(0.0, 1e-8),
      Member("emissivity", KeyType::kNumber, &M::emissivity)
          .Unit("1")
          .Source("est")
          .In(Interval(0, 1, false, false, "an emissivity in [0, 1]"))
          .RefusedWhen(natural_geometry_only)
          .Applies("convection = natural, parameters = geometry")
          .UnusedWhen(heat_balance)
          .Means("eps of the fibre's surface for the radiation term (est: bare nylon; a silver "
                 "coating "
                 "radiates far less, identify it)"),
      Member("heat_loss_fan", KeyType::kNumber, &M::heat_loss_fan)
          .Unit("W/K")
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped, input.fan")
          .OmitNonFinite()
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Check(positive_if_given(&M::heat_loss_fan, "a positive heat-loss coefficient in W/K"))
          .Means(
              "lambda_fan, the heat loss with the fan on (forced convection, linear); **required** "
              "with `input.fan`")
          .Plausible(1e-5, 10.0, UnitMistake{1e-3, 0.0, "mW/K"}),
      Member("heat_transfer_coefficient_fan", KeyType::kNumber, &M::heat_transfer_coefficient_fan)
          .Unit("W/(m^2 K)")
          .Source("derived")
          .In(Positive("a positive heat transfer coefficient in W/(m^2 K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo + ", input.fan")
          .UnusedWhen(heat_balance)
          .Means("h_fan with the fan on: about 300 for a 0.42 mm fibre across air at 3 m/s "
                 "(Churchill & "
                 "Bernstein 1977; docs/muscle.md)")
          .Plausible(1.0, 5000.0),
      Member("ambient_temperature", KeyType::kNumber, &M::ambient_temperature)
          .Unit("deg C")
          .Source("est")
          .In(kelvin)
          .UnusedWhen(thermal_value)
          .Means("T_amb")
          .Plausible(-50.0, 80.0, kKelvin),
      Member("initial_temperature", KeyType::kNumber, &M::initial_temperature)
          .Unit("deg C")
          .DefaultOf(ambient, "`ambient_temperature`")
          .In(kelvin)
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("T(0)")
          .Plausible(-50.0, 300.0, kKelvin),
      Member("stiffness", KeyType::kNumber, &M::stiffness)
          .Unit("N/m")
          .Source("est")
          .In(NonNegative("a stiffness >= 0 in N/m"))
          .UnusedWhen(thermal_value)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("k of the force law")
          .Plausible(0.0, 1e5),
      Member("damping", KeyType::kNumber, &M::damping)
          .Unit("N s/m")
          .Source("est")
          .In(NonNegative("a damping >= 0 in N s/m"))
          .UnusedWhen(thermal_value)
          .Means("b of the force law"),
      Member("thermal_coefficient", KeyType::kNumber, &M::thermal_coefficient)
          .Unit("N/K")
          .Source("est")
          .UnusedWhen(thermal_value)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("c of the force law (c/lambda = 1.25 N/W)")
          .Plausible(0.0, 1.0),
      Member("pretension", KeyType::kNumber, &M::pretension)
          .Unit("N")
          .Source("est")
          .In(NonNegative("a pretension >= 0 in N"))
          .Means("tendon force at q = 0 and T_amb (sets the muscle's rest length)")
          .Plausible(0.0, 50.0),
      Member("work_coupling", KeyType::kBool, &M::work_coupling)
          .Means("draw the active work c (T - T_amb) s' from the heat balance (energy-consistent); "
                 "false: the plain Yip & Niemeyer model"),
      Member("resistance", KeyType::kNumber, &M::resistance)
          .Unit("ohm")
          .Source("est")
          .In(Positive("a positive resistance in ohm"))
          .UnusedWhen(electric_only)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("R0 at `reference_temperature`; **required** for voltage and current inputs")
          .Plausible(0.01, 1e5),
      Member("resistance_tempco", KeyType::kNumber, &M::resistance_tempco)
          .Unit("1/K")
          .Source("est")
          .UnusedWhen(FirstOf({thermal_value, electric_only}))
          .Means("alpha_R in R(T) = R0 (1 + alpha_R (T - T0))"),
      Member("reference_temperature", KeyType::kNumber, &M::reference_temperature)
          .Unit("deg C")
          .DefaultOf(ambient, "`ambient_temperature`")
          .UnusedWhen(FirstOf({thermal_value, electric_only}))
          .Means("T0 of R(T)")
          .Plausible(-50.0, 300.0, kKelvin),
      Member("length", KeyType::kNumber, &M::length)
          .Unit("m")
          .Required()
          .In(Positive("a positive length in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("L, the coiled muscle's length at rest (as mounted, between its clamps)")
          .Plausible(0.005, 1.0, kMm),
      Member("fiber_diameter", KeyType::kNumber, &M::fiber_diameter)
          .Unit("m")
          .Required()
          .In(Positive("a positive diameter in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("d, the fibre's (thread's) diameter")
          .Plausible(5e-5, 3e-3, kMm),
      Member("coil_diameter", KeyType::kNumber, &M::coil_diameter)
          .Unit("m")
          .Required()
          .In(Positive("a positive diameter in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!(m.coil_diameter > m.fiber_diameter))
              return Violation{
                  path,
                  fmt::format("expected a mean coil diameter larger than fiber_diameter ({} m), "
                              "got {}",
                              Num(m.fiber_diameter), Num(m.coil_diameter))};
            return std::nullopt;
          })
          .Means("D, the coil's mean diameter (centre line of the fibre); > fiber_diameter")
          .Plausible(1e-4, 0.02, kMm),
      Member("turns", KeyType::kNumber, &M::turns)
          .Unit("1 (coils)")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .Check(positive_if_given(&M::turns, "a positive number of coils"))
          .Means("N, the number of coils; or give `coil_pitch` (one of the two)")
          .Plausible(1.0, 1e4),
      Member("coil_pitch", KeyType::kNumber, &M::coil_pitch)
          .Unit("m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .Check(positive_if_given(&M::coil_pitch, "a positive pitch in m"))
          .Means("p, the distance between coils (length / turns); or give `turns`")
          .Plausible(5e-5, 0.01, kMm),
      Member("fiber_length", KeyType::kNumber, &M::fiber_length)
          .Unit("m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .DefaultOf([](const M& m) { return Value(m.fiber_length); }, "`N sqrt((pi D)^2 + p^2)`")
          .Check(positive_if_given(&M::fiber_length, "a positive length in m"))
          .Means(
              "L_f, the precursor fibre's length (measured before twisting); default: the helix's")
          .Plausible(0.005, 50.0, kMm),
      Member("density", KeyType::kNumber, &M::density)
          .Unit("kg/m^3")
          .Source("lit")
          .In(Positive("a positive density in kg/m^3"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("rho of the fibre (nylon 6,6, Sun & Zhao 2022)")
          .Plausible(500.0, 3000.0, UnitMistake{1e3, 0.0, "g/cm^3"}),
      Member("specific_heat", KeyType::kNumber, &M::specific_heat)
          .Unit("J/(kg K)")
          .Source("lit")
          .In(Positive("a positive specific heat in J/(kg K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .UnusedWhen(heat_balance)
          .Means("c_p of the fibre (nylon 6,6, Sun & Zhao 2022)")
          .Plausible(500.0, 5000.0, UnitMistake{1e3, 0.0, "J/(g K)"}),
      Member("shear_modulus", KeyType::kNumber, &M::shear_modulus)
          .Unit("Pa")
          .Source("est")
          .In(Positive("a positive shear modulus in Pa"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("G of the twisted fibre, for the coil's spring stiffness k (identify it)")
          .Plausible(1e7, 1e11, UnitMistake{1e9, 0.0, "GPa"}),
      Member("heat_transfer_coefficient", KeyType::kNumber, &M::heat_transfer_coefficient)
          .Unit("W/(m^2 K)")
          .Source("lit")
          .In(Positive("a positive heat transfer coefficient in W/(m^2 K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .UnusedWhen(heat_balance)
          .Means("h, convection from the fibre's surface: about 23 in still air (Sun & Zhao 2022)")
          .Plausible(1.0, 2000.0),
      Member("resistance_per_length", KeyType::kNumber, &M::resistance_per_length)
          .Unit("ohm/m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .UnusedWhen(electric_only)
          .Check(positive_if_given(&M::resistance_per_length,
                                   "a positive resistance per length in ohm/m"))
          .Means(
              "r', the fibre's resistance per metre at `reference_temperature`; **required** for "
              "voltage and current inputs")
          .Plausible(0.1, 1e5),
      // eps_T, or the measured free strain as a table [[T (deg C), strain], ...]
      Member("thermal_strain", KeyType::kNumber, &M::thermal_strain)
          .Unit("1/K")
          .Required()
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OrPoints([](M& m) -> std::vector<Eigen::Vector2d>& { return m.thermal_strain_table; },
                    "T (deg C)", "1, a fraction of the length")
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!m.thermal_strain_table.empty() &&
                !(m.thermal_strain_table.back()[0] > m.ambient_temperature))
              return Violation{
                  path,
                  fmt::format("expected the table to reach above "
                              "ambient_temperature = {} deg C (its last T is {}): "
                              "the muscle would never pull",
                              Num(m.ambient_temperature), Num(m.thermal_strain_table.back()[0]))};
            for (std::size_t i = 0; i < m.thermal_strain_table.size(); ++i) {
              const Eigen::Vector2d& p = m.thermal_strain_table[i];
              if (!(p[0] > -273.15 && p[0] < 1000.0))
                return Violation{fmt::format("{}[{}]", path, i),
                                 fmt::format("expected a temperature in deg C above "
                                             "-273.15 and below 1000, got {}",
                                             Num(p[0]))};
              if (!(std::abs(p[1]) < 1.0))
                return Violation{fmt::format("{}[{}]", path, i),
                                 fmt::format("expected a free strain (a fraction of the length) "
                                             "between -1 and 1, got {} (in %?)",
                                             Num(p[1]))};
            }
            return std::nullopt;
          })
          .Means("eps_T, the free contraction per kelvin (a free-strain test: unloaded "
                 "shortening / (length x rise)); c = k length eps_T. Or the measured free "
                 "strain as a table `[[T (deg C), strain], ...]` (T strictly increasing, "
                 "piecewise linear, held beyond the ends): the force law's thermal term is "
                 "then k length (strain(T) - strain(T_amb))")
          .Plausible(0.0, 0.01, UnitMistake{1e-2, 0.0, "%/K"}),
      Member("max_temperature", KeyType::kNumber, &M::max_temperature)
          .Unit("deg C")
          .Source("est")
          .UnusedWhen(thermal_value)
          .Check(
              [](const M& m, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!(m.max_temperature > m.ambient_temperature))
                  return Violation{
                      path, fmt::format("expected a limit above the ambient {} deg C, got {}",
                                        Num(m.ambient_temperature), Num(m.max_temperature))};
                return std::nullopt;
              })
          .Means("safety limit: a warning with the crossing time")
          .Plausible(30.0, 350.0, kKelvin),
      Member("stop_at_max_temperature", KeyType::kBool, &M::stop_at_max_temperature)
          .Means("stop the run at the limit (exit code 3, the CSV up to there is written)"),
      Member("gain", KeyType::kNumber, &M::gain)
          .Unit("N/W")
          .Source("derived")
          .RefusedWhen(tf_only)
          .UnusedWhen(denominator_given)
          .Applies(tf)
          .Means("K of K e^(-theta s)/(tau s + 1) (c/lambda)"),
      Member("time_constant", KeyType::kNumber, &M::time_constant)
          .Unit("s")
          .Source("derived")
          .RefusedWhen(tf_only)
          .UnusedWhen(denominator_given)
          .Applies(tf)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (m.denominator.empty() && !(m.time_constant > 0))
              return Violation{path, fmt::format("expected a positive time constant in s, got {}",
                                                 Num(m.time_constant))};
            return std::nullopt;
          })
          .Means("tau (C_th/lambda); > 0")
          .Plausible(1e-3, 1000.0, kMs),
      Member("dead_time", KeyType::kNumber, &M::dead_time)
          .Unit("s")
          .RefusedWhen(tf_only)
          .Applies(tf)
          .In(NonNegative("a dead time >= 0 in s"))
          .Means("theta")
          .Plausible(0.0, 100.0, kMs),
      Member("numerator", KeyType::kNumbers, &M::numerator)
          .Unit("N/W s^k")
          .Sizes(1, 5)
          .OmitEmpty()
          .RefusedWhen(tf_only)
          .Applies(tf)
          .Means(
              "b0..bm, highest power first (with `denominator`, replaces gain and time_constant)"),
      Member("denominator", KeyType::kNumbers, &M::denominator)
          .Unit("s^k")
          .Sizes(1, 5)
          .OmitEmpty()
          .RefusedWhen(tf_only)
          .Applies(tf)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (m.denominator.empty()) return std::nullopt;
            if (m.denominator.front() == 0)
              return Violation{path + "[0]", "expected a non-zero leading coefficient"};
            if (m.denominator.size() < 2)
              return Violation{path, "expected a polynomial of order 1 to 4 (2 to 5 coefficients)"};
            if (m.numerator.size() > m.denominator.size())
              return Violation{"muscle.numerator",
                               fmt::format("expected a proper transfer function: at most {} "
                                           "coefficients",
                                           m.denominator.size())};
            if (const double re = MaxPoleRealPart(m.denominator); !(re < 0))
              return Violation{
                  path,
                  fmt::format("expected a stable transfer function (every pole with a negative "
                              "real part), but a pole has real part {:.4g} 1/s",
                              re)};
            return std::nullopt;
          })
          .Means(
              "a0..an, n = 1..4, proper (m <= n) and stable (every pole in the left half-plane)"),
  };
  g.after_read = [](M& m, detail::TableReader& r, const std::filesystem::path&) {
    if (m.model == MuscleKind::kTransferFunction && m.numerator.empty() != m.denominator.empty())
      r.Missing(m.numerator.empty() ? "numerator" : "denominator",
                "numerator and denominator together");
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry) {
      if (!r.Has("turns") && !r.Has("coil_pitch"))
        r.Missing("turns", "turns (number of coils) or coil_pitch (m)");
      if (r.Has("turns") && r.Has("coil_pitch"))
        r.FailKey("coil_pitch",
                  "expected turns or coil_pitch, not both (coil_pitch = length / turns)");
    }
  };
  g.check = [](const M& m, const Context& ctx) -> std::optional<Violation> {
    const Quantity q = QuantityOf(ctx);
    if (q == Quantity::kForce)
      return Violation{
          "muscle.model",
          "a muscle model needs input.quantity = \"power\", \"voltage\", \"current\" or "
          "\"temperature\"; got \"force\""};
    if (m.model == MuscleKind::kTransferFunction && q == Quantity::kTemperature)
      return Violation{
          "input.quantity",
          "a transfer_function muscle takes power, voltage or current, not \"temperature\""};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kLumped && ctx.input &&
        !ctx.input->fan.empty() && std::isnan(m.heat_loss_fan))
      return Violation{"muscle.heat_loss_fan",
                       "missing required key: input.fan needs the heat loss with the fan on, W/K"};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry &&
        std::isfinite(m.turns) && std::isfinite(m.coil_pitch))
      return Violation{"muscle.coil_pitch",
                       "expected turns or coil_pitch, not both (coil_pitch = length / turns)"};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry &&
        (q == Quantity::kVoltage || q == Quantity::kCurrent) && std::isnan(m.resistance_per_length))
      return Violation{
          "muscle.resistance_per_length",
          fmt::format(
              "missing: input.quantity = \"{}\" needs the fibre's resistance per metre (ohm/m)",
              QuantityName(q))};
    return std::nullopt;
  };
  return g;
}

}  // namespace

std::string Range::Words() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (hi_inf && !lo_inf) return fmt::format("{} {}", lo_open ? ">" : ">=", Num(lo));
  if (lo_inf && !hi_inf) return fmt::format("{} {}", hi_open ? "<" : "<=", Num(hi));
  if (lo_inf && hi_inf) return "";
  return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", Num(lo), Num(hi), hi_open ? ")" : "]");
}

// a number as TOML: -0.0 keeps its sign and stays a float ("-0" would be the integer 0, and a
// record of it would not reproduce its run; found by fuzz/fuzz_config)
static std::string TomlNum(double x) {
  return x == 0 && std::signbit(x) ? std::string("-0.0") : Num(x);
}

std::string FormatValue(KeyType type, const Value& v) {
  switch (type) {
    case KeyType::kNumber:
      return TomlNum(std::get<double>(v));
    case KeyType::kVector2: {
      const auto& x = std::get<Eigen::Vector2d>(v);
      return fmt::format("[{}, {}]", TomlNum(x[0]), TomlNum(x[1]));
    }
    case KeyType::kVector3: {
      const auto& x = std::get<Eigen::Vector3d>(v);
      return fmt::format("[{}, {}, {}]", TomlNum(x[0]), TomlNum(x[1]), TomlNum(x[2]));
    }
    case KeyType::kBool:
      return std::get<bool>(v) ? "true" : "false";
    case KeyType::kChoice:
    case KeyType::kString:
    case KeyType::kFile:
      return TomlQuote(std::get<std::string>(v));
    case KeyType::kNumbers: {
      std::string s = "[";
      const auto& x = std::get<std::vector<double>>(v);
      for (std::size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + TomlNum(x[i]);
      return s + "]";
    }
    case KeyType::kPoints:
    case KeyType::kRanges: {
      std::string s = "[";
      const auto& x = std::get<std::vector<Eigen::Vector2d>>(v);
      for (std::size_t i = 0; i < x.size(); ++i)
        s += fmt::format("{}[{}, {}]", i ? ", " : "", TomlNum(x[i][0]), TomlNum(x[i][1]));
      return s + "]";
    }
  }
  return "";
}

const Group<InputSpec>& InputGroup() {
  static const Group<InputSpec> g = MakeProfileGroup("input", ProfileRole::kInput);
  return g;
}

const Group<InputSpec>& ReferenceGroup() {
  static const Group<InputSpec> g =
      MakeProfileGroup("controller.reference", ProfileRole::kReference);
  return g;
}

const Group<InputSpec>& FeedforwardGroup() {
  static const Group<InputSpec> g =
      MakeProfileGroup("controller.feedforward", ProfileRole::kFeedforward);
  return g;
}

// --- [controller] ---------------------------------------------------------------------------

Group<ControllerParams> ControllerGroup() {
  using C = ControllerParams;
  Group<C> g;
  g.table = "controller";
  g.summary = "optional (replaces [input])";
  g.owner = [](Config& c) -> C& { return c.controller; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.controller.enabled(); };
  g.absent_why = "without a [controller] table";
  auto out_unit = [](const C& c) { return std::string(QuantityUnit(c.quantity)); };
  auto gain_unit = [](const char* per) {
    return [per](const C& c) {
      return fmt::format("{}/({}{})", QuantityUnit(c.quantity), MeasureUnit(c.measure), per);
    };
  };
  g.keys = {
      Choice("type", &C::type, kControllerKindNames)
          .Required()
          .ChoiceDocs({"a discrete PID law with zero-order hold (docs/control.md)"})
          .Means("the feedback law"),
      Choice("quantity", &C::quantity, kControlQuantityNames)
          .ChoiceDocs({"the tendon force F in N", "electrical power in W",
                       "voltage across the muscle in V", "current through the muscle in A"})
          .Means("what the controller's output u drives, as `input.quantity` does"),
      Choice("measure", &C::measure, kMeasureNames)
          .Required()
          .ChoiceDocs({"q1, rad", "q2, rad", "q3, rad", "q1 + q2 + q3, rad", "fingertip x, m",
                       "fingertip y, m", "tendon excursion s, m", "tendon force F, N"})
          .Means("the controlled signal y"),
      Member("kp", KeyType::kNumber, &C::kp)
          .UnitOf(gain_unit(""), "output unit / measured unit")
          .Means("proportional gain"),
      Member("ki", KeyType::kNumber, &C::ki)
          .UnitOf(gain_unit(" s"), "output unit / (measured unit s)")
          .Means("integral gain"),
      Member("kd", KeyType::kNumber, &C::kd)
          .UnitOf(gain_unit("/s"), "output unit s / measured unit")
          .Means("derivative gain"),
      Member("feedforward_gain", KeyType::kNumber, &C::feedforward_gain)
          .UnitOf(gain_unit(""), "output unit / measured unit")
          .OmitDefault()
          .Means("static feedforward: ff(t) = feedforward_gain r(t) (plus the "
                 "[controller.feedforward] profile) is added to the law's output"),
      Member("sample_time", KeyType::kNumber, &C::sample_time)
          .Unit("s")
          .In(Positive("a positive sample time in s"))
          .Check([](const C& c, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (ctx.config && ctx.config->simulation.duration / c.sample_time > 1e7)
              return Violation{path,
                               fmt::format("expected at most 1e7 samples in the run, got {:.3g}",
                                           ctx.config->simulation.duration / c.sample_time)};
            return std::nullopt;
          })
          .Means("Ts: the law runs at t_k = k Ts and its output is held until the next sample"),
      Member("derivative_filter", KeyType::kNumber, &C::derivative_filter)
          .Unit("s")
          .In(NonNegative("a filter time constant >= 0 in s"))
          .Means("Tf of the derivative's first-order filter (0: the plain difference quotient)"),
      Member("output_min", KeyType::kNumber, &C::output_min)
          .UnitOf(out_unit, "controller.quantity's unit")
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if ((c.quantity == Quantity::kForce || c.quantity == Quantity::kPower) &&
                    c.output_min < 0)
                  return Violation{path, fmt::format("expected a {} >= 0 {} (a tendon pulls, power "
                                                     "heats), got {}",
                                                     QuantityName(c.quantity),
                                                     QuantityUnit(c.quantity), Num(c.output_min))};
                if (!(c.output_min < c.output_max))
                  return Violation{path, fmt::format("expected less than output_max = {}, got {}",
                                                     Num(c.output_max), Num(c.output_min))};
                return std::nullopt;
              })
          .Means("the output's lower bound (default 0: a heater cannot cool)"),
      Member("output_max", KeyType::kNumber, &C::output_max)
          .UnitOf(out_unit, "controller.quantity's unit")
          .Required()
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!std::isfinite(c.output_max))
                  return Violation{path, "expected a finite upper bound"};
                return std::nullopt;
              })
          .Means("the output's upper bound (the supply's limit)"),
      Choice("anti_windup", &C::anti_windup, kAntiWindupNames)
          .ChoiceDocs({"hold the integral while the output saturates in the error's direction",
                       "always integrate"})
          .Means("integrator anti-windup"),
      Member("max_temperature", KeyType::kNumber, &C::max_temperature)
          .Unit("deg C")
          .OmitNonFinite()
          .Check([](const C& c, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (std::isfinite(c.max_temperature) && ctx.config &&
                (ctx.config->muscle.model != MuscleKind::kThermal ||
                 c.quantity == Quantity::kForce))
              return Violation{path,
                               "expected a thermal muscle driven by power, voltage or current: "
                               "the supervisor watches its temperature"};
            return std::nullopt;
          })
          .Means("temperature supervisor: above it the output is forced to 0 until the muscle "
                 "is `hysteresis` below it (default: off)"),
      Member("hysteresis", KeyType::kNumber, &C::hysteresis)
          .Unit("K")
          .In(Positive("a positive temperature difference in K"))
          .Means("how far below max_temperature the muscle must cool before the output is "
                 "released"),
      Member("delay", KeyType::kNumber, &C::delay)
          .Unit("s")
          .In(NonNegative("a delay >= 0 in s"))
          .Means("sensor delay: the controller sees y(t - delay) (y(0) before t = delay)"),
      Member("noise", KeyType::kNumber, &C::noise)
          .UnitOf([](const C& c) { return std::string(MeasureUnit(c.measure)); },
                  "controller.measure's unit")
          .In(NonNegative("a standard deviation >= 0"))
          .Means("standard deviation of Gaussian measurement noise (seeded, per sample)"),
      Member("quantization", KeyType::kNumber, &C::quantization)
          .UnitOf([](const C& c) { return std::string(MeasureUnit(c.measure)); },
                  "controller.measure's unit")
          .In(NonNegative("a resolution >= 0"))
          .Means("the sensor's resolution: y is rounded to a multiple of it (0: none)"),
      Member("seed", KeyType::kNumber, &C::seed)
          .Unit("1 (an integer)")
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!(c.seed >= 0 && c.seed <= 9007199254740992.0 && std::floor(c.seed) == c.seed))
                  return Violation{
                      path, fmt::format("expected an integer in [0, 2^53], got {}", Num(c.seed))};
                return std::nullopt;
              })
          .Means("the noise's seed: the same seed gives the same noise"),
  };
  g.after_read = [](C& c, detail::TableReader& r, const std::filesystem::path& base) {
    const toml::table* t = r.Table("reference");
    if (!t)
      r.Missing("reference",
                "a [controller.reference] table (type, value, ...) in controller.measure's unit");
    detail::TableReader sub = r.Sub(*t, r.Path("reference"));
    ReadGroup(ReferenceGroup(), c.reference, Context{nullptr, nullptr}, sub, base);
    c.has_feedforward = false;
    if (const toml::table* f = r.Table("feedforward")) {
      c.has_feedforward = true;
      detail::TableReader fsub = r.Sub(*f, r.Path("feedforward"));
      ReadGroup(FeedforwardGroup(), c.feedforward, Context{nullptr, nullptr}, fsub, base);
    }
  };
  g.check = [](const C& c, const Context& ctx) -> std::optional<Violation> {
    if (auto v = ValidateGroup(ReferenceGroup(), c.reference, ctx, "controller.reference."))
      return v;
    if (c.has_feedforward)
      if (auto v = ValidateGroup(FeedforwardGroup(), c.feedforward, ctx, "controller.feedforward."))
        return v;
    // the reference in the measured signal's unit: angles in rad, lengths in m, a force >= 0
    const Profile& p = c.reference.profile;
    double lo = ProfileMin(p), hi = -ProfileMin([&] {
                                 Profile n = p;
                                 n.value = -n.value;
                                 n.before = -n.before;
                                 n.offset = -n.offset;
                                 n.amplitude = -n.amplitude;
                                 for (auto& pt : n.points) pt[1] = -pt[1];
                                 return n;
                               }());
    const std::string key = "controller.reference";
    const char* unit = MeasureUnit(c.measure);
    const double big = std::max(std::abs(lo), std::abs(hi));
    if (std::string_view(unit) == "rad" && big > kTurn)
      return Violation{key, fmt::format("reaches {} rad, more than a full turn: controller.measure "
                                        "= \"{}\" is in rad (degrees?)",
                                        Num(big), MeasureName(c.measure))};
    if (std::string_view(unit) == "m" && big > 1.0)
      return Violation{key, fmt::format("reaches {} m, more than a metre: controller.measure = "
                                        "\"{}\" is in m (mm?)",
                                        Num(big), MeasureName(c.measure))};
    if (c.measure == MeasureKind::kF && lo < 0)
      return Violation{key, fmt::format("goes down to {} N: a tendon force is >= 0", Num(lo))};
    if (c.measure == MeasureKind::kF && c.quantity == Quantity::kForce)
      return Violation{"controller.measure",
                       "expected a signal other than F with controller.quantity = \"force\" (the "
                       "output would be its own measurement)"};
    return std::nullopt;
  };
  return g;
}

// --- [[actuator]] ---------------------------------------------------------------------------

namespace {

// a key of a member struct (the actuator's TendonParams) as a key of the struct that holds it
template <class Outer, class Inner>
Key<Outer> Lift(const Key<Inner>& k, Inner Outer::*m) {
  Key<Outer> o;
  o.name = k.name;
  o.type = k.type;
  o.unit = k.unit;
  if (k.unit_of) o.unit_of = [f = k.unit_of, m](const Outer& x) { return f(x.*m); };
  o.get = [f = k.get, m](const Outer& x) { return f(x.*m); };
  o.set = [f = k.set, m](Outer& x, const Value& v) { f(x.*m, v); };
  if (k.default_of) o.default_of = [f = k.default_of, m](const Outer& x) { return f(x.*m); };
  o.default_doc = k.default_doc;
  o.required = k.required;
  o.required_what = k.required_what;
  o.choices = k.choices;
  o.choice_docs = k.choice_docs;
  o.min_size = k.min_size;
  o.max_size = k.max_size;
  o.range = k.range;
  if (k.plausible) o.plausible = [f = k.plausible, m](const Outer& x) { return f(x.*m); };
  if (k.check)
    o.check = [f = k.check, m](const Outer& x, const Context& c, const std::string& p) {
      return f(x.*m, c, p);
    };
  if (k.refused)
    o.refused = [f = k.refused, m](const Outer& x, const Context& c) { return f(x.*m, c); };
  if (k.unused)
    o.unused = [f = k.unused, m](const Outer& x, const Context& c) { return f(x.*m, c); };
  o.omit_nonfinite = k.omit_nonfinite;
  o.omit_empty = k.omit_empty;
  o.omit_default = k.omit_default;
  o.source = k.source;
  o.applies_doc = k.applies_doc;
  o.meaning = k.meaning;
  return o;
}

bool ValidActuatorName(const std::string& n) {
  if (n.empty() || n.size() > 32 || !std::isalpha(static_cast<unsigned char>(n[0]))) return false;
  return std::all_of(n.begin(), n.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
  });
}

// the keys of an [[actuator]] table itself: its name and its tendon's routing (its input and
// muscle are the [input] and [muscle] keys, in [actuator.input] and [actuator.muscle])
const Group<ActuatorParams>& ActuatorKeys() {
  using A = ActuatorParams;
  static const Group<A> group = [] {
    Group<A> g;
    g.table = "actuator";
    g.summary =
        "optional, repeatable: one `[[actuator]]` table per tendon and its muscle, instead of "
        "`[tendon]`, `[muscle]` and `[input]` (docs/actuators.md); each has its own "
        "`[actuator.input]` (the `[input]` keys) and `[actuator.muscle]` (the `[muscle]` keys)";
    g.keys.push_back(
        Member("name", KeyType::kString, &A::name)
            .Unit("-")
            .Required("a name (a letter, then letters, digits or _; the suffix of the actuator's "
                      "output columns, F_<name>)")
            .Means("the actuator's name: its output columns are F_<name>, T_<name>, ... when "
                   "there are several")
            .Check([](const A& a, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (ValidActuatorName(a.name)) return std::nullopt;
              return Violation{path, fmt::format("expected a letter, then up to 31 letters, "
                                                 "digits or _ (a column suffix), got \"{}\"",
                                                 EscapeControl(a.name))};
            }));
    g.keys.push_back(
        Member("moment_arms", KeyType::kVector3, &A::tendon, &TendonParams::moment_arms)
            .Unit("m")
            .Means("the tendon's signed moment arms [r1, r2, r3] at MCP, PIP and DIP: tau = F r "
                   "and s = r . q; positive flexes, negative extends (instead of offset and "
                   "torque_fractions)")
            .Check([](const A& a, const Context&,
                      const std::string& path) -> std::optional<Violation> {
              if (!a.tendon.has_moment_arms()) return std::nullopt;
              const Eigen::Vector3d& r = a.tendon.moment_arms;
              for (int j = 0; j < 3; ++j)
                if (!std::isfinite(r[j]))
                  return Violation{fmt::format("{}[{}]", path, j),
                                   "expected a finite moment arm in m"};
              if (r.cwiseAbs().maxCoeff() == 0.0)
                return Violation{path,
                                 "expected a moment arm at some joint (all three are 0: the "
                                 "tendon would move nothing)"};
              return std::nullopt;
            })
            .PlausibleOf([](const A& a) -> std::optional<Plausibility> {
              if (!a.tendon.has_moment_arms()) return std::nullopt;
              return Plausibility{-0.03, 0.03, kMm, {}};
            }));
    g.keys.back().default_doc = "offset x torque_fractions";
    g.keys.back().applies_doc = "instead of offset (plausible: within +-0.03 m)";
    for (const Key<TendonParams>& k : TendonGroup().keys) {
      g.keys.push_back(Lift(k, &A::tendon));
      g.keys.back().applies_doc = "no moment_arms";
    }
    return g;
  }();
  return group;
}

const Group<MuscleParams>& MuscleKeys() {
  static const Group<MuscleParams> g = MuscleGroup();
  return g;
}

// actuator i's parts in the config (0: Config::tendon, muscle and input)
ActuatorParams* MoreAt(Config& c, std::size_t i) {
  return i == 0 ? nullptr : &c.more_actuators.at(i - 1);
}
MuscleParams& MuscleAt(Config& c, std::size_t i) {
  return i == 0 ? c.muscle : MoreAt(c, i)->muscle;
}
InputSpec& InputAt(Config& c, std::size_t i) { return i == 0 ? c.input : MoreAt(c, i)->input; }

// a group check's key ("muscle.model", "input.points") as actuator i's
std::optional<Violation> InActuator(std::optional<Violation> v, const std::string& prefix) {
  if (v && (v->key.rfind("muscle.", 0) == 0 || v->key.rfind("input.", 0) == 0))
    v->key = prefix + v->key;
  return v;
}

std::string ActuatorPrefix(std::size_t i) { return fmt::format("actuator[{}]", i); }

// actuator 0's input is the controller's output when there is one
bool InputGiven(const Config& c, std::size_t i) { return !(i == 0 && c.controller.enabled()); }

void ReadActuators(Config& c, detail::TableReader& top, const std::filesystem::path& base) {
  const toml::node* n = top.Node("actuator");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables() || a->empty())
    top.Fail(*n, "actuator",
             fmt::format("expected [[actuator]] tables (an array of tables), got {}",
                         detail::DescribeNode(*n)));
  if (a->size() > static_cast<std::size_t>(kMaxActuators))
    top.Fail(
        *n, "actuator",
        fmt::format("expected at most {} [[actuator]] tables, got {}", kMaxActuators, a->size()));
  const Group<ActuatorParams>& keys = ActuatorKeys();
  c.more_actuators.clear();
  std::vector<std::string> names;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string prefix = ActuatorPrefix(i);
    detail::TableReader r = top.Sub(*(*a)[i].as_table(), prefix);
    ActuatorParams act;
    // routing: moment_arms, or offset with torque_fractions
    const bool arms = r.Has("moment_arms");
    if (arms && (r.Has("offset") || r.Has("torque_fractions")))
      r.FailKey(r.Has("offset") ? "offset" : "torque_fractions",
                "expected moment_arms or offset with torque_fractions, not both");
    if (!arms && !r.Has("offset"))
      r.Missing("moment_arms",
                "the tendon's routing: moment_arms = [r1, r2, r3] in m (signed, positive flexes), "
                "or offset in m (with torque_fractions)");
    for (const Key<ActuatorParams>& k : keys.keys) engine::ReadKey(k, act, r, base);
    if (!ValidActuatorName(act.name))
      r.FailKey("name", fmt::format("expected a letter, then up to 31 letters, digits or _ (a "
                                    "column suffix), got \"{}\"",
                                    EscapeControl(act.name)));
    const auto dup = std::find(names.begin(), names.end(), act.name);
    if (dup != names.end())
      r.FailKey("name", fmt::format("duplicate actuator name \"{}\" (actuator[{}] has it)",
                                    EscapeControl(act.name), dup - names.begin()));
    names.push_back(act.name);
    // its input (the controller's output for the first actuator when there is one)
    const toml::table* in = r.Table("input");
    if (!InputGiven(c, i)) {
      if (in)
        r.FailKey("input",
                  "does not apply with a [controller] (it computes the first actuator's input; "
                  "give its quantity as controller.quantity)");
      act.input.quantity = c.controller.quantity;
    } else if (!in) {
      r.Missing("input", "an [actuator.input] table (quantity, type, ...)");
    } else {
      detail::TableReader ri = r.Sub(*in, prefix + ".input");
      ReadGroup(InputGroup(), act.input, Context{&c, &act.input, &act.muscle}, ri, base);
    }
    // its muscle: absent = the tendon force is the input, or the default thermal muscle
    const toml::table* mt = r.Table("muscle");
    if (mt) {
      detail::TableReader rm = r.Sub(*mt, prefix + ".muscle");
      ReadGroup(MuscleKeys(), act.muscle, Context{&c, &act.input, &act.muscle}, rm, base);
    } else if (act.input.quantity != Quantity::kForce) {
      act.muscle.model = MuscleKind::kThermal;
    }
    const Quantity q = act.input.quantity;
    if (q == Quantity::kVoltage || q == Quantity::kCurrent) {
      const bool geometry = act.muscle.model == MuscleKind::kThermal &&
                            act.muscle.parameters == MuscleParameters::kGeometry;
      const char* key = geometry ? "resistance_per_length" : "resistance";
      if (!mt || !mt->contains(key))
        top.Fail(mt ? mt->source() : (*a)[i].source(), prefix + ".muscle." + key,
                 fmt::format(
                     "missing required key: a {} input needs the muscle's {}", QuantityName(q),
                     geometry ? "resistance per metre of fibre in ohm/m" : "resistance R0 in ohm"));
    }
    std::set<std::string> known{"input", "muscle"};
    for (const Key<ActuatorParams>& k : keys.keys) known.insert(k.name);
    r.SetKnownKeys(std::move(known));
    r.FinishWith({});
    if (i == 0) {
      c.actuator_name = act.name;
      c.tendon = act.tendon;
      c.muscle = act.muscle;
      c.input = act.input;
    } else {
      c.more_actuators.push_back(std::move(act));
    }
  }
}

std::string WriteActuators(const Config& c, bool file_paths) {
  if (!c.actuator_form()) return "";
  std::string out;
  const Group<ActuatorParams>& keys = ActuatorKeys();
  for (int i = 0; i < c.num_actuators(); ++i) {
    const ActuatorParams a = ActuatorOf(c, i);
    const Context ctx{&c, &a.input, &a.muscle};
    if (!out.empty()) out += '\n';
    out += "[[actuator]]\n";
    for (const Key<ActuatorParams>& k : keys.keys) {
      const bool arms = k.name == "moment_arms";
      if (arms != a.tendon.has_moment_arms() && k.name != "name") continue;
      out += k.name + " = " + FormatValue(k.type, k.get(a)) + "\n";
    }
    if (InputGiven(c, static_cast<std::size_t>(i))) {
      out += '\n';
      out += WriteGroup(InputGroup(), a.input, ctx, file_paths, "[actuator.input]");
    }
    if (a.muscle.model != MuscleKind::kNone) {
      out += '\n';
      out += WriteGroup(MuscleKeys(), a.muscle, ctx, file_paths, "[actuator.muscle]");
    }
  }
  return out;
}

std::optional<Violation> ValidateActuators(const Config& c) {
  if (!c.actuator_form()) return std::nullopt;
  if (c.num_actuators() > kMaxActuators)
    return Violation{"actuator", fmt::format("expected at most {} [[actuator]] tables, got {}",
                                             kMaxActuators, c.num_actuators())};
  // the state vector's room (model/state.hpp): q, q', W_tendon, E_damp, then each actuator's
  // E_elec, E_loss, W_active and its muscle's states
  int states = 8;
  for (int i = 0; i < c.num_actuators(); ++i) {
    const ActuatorParams a = ActuatorOf(c, i);
    states += 3 + MuscleStateCount(a.muscle, a.input.quantity);
    if (states > kMaxStates)
      return Violation{
          ActuatorPrefix(static_cast<std::size_t>(i)) + ".muscle",
          fmt::format("the actuators' states do not fit: up to this actuator they need {}, at "
                      "most {} (each actuator 3 for its energies plus its muscle's: 1 thermal, "
                      "a transfer function's order)",
                      states, kMaxStates)};
  }
  for (int i = 0; i < c.num_actuators(); ++i) {
    const ActuatorParams a = ActuatorOf(c, i);
    const Context ctx{&c, &a.input, &a.muscle};
    const std::string prefix = ActuatorPrefix(static_cast<std::size_t>(i)) + ".";
    if (auto v = ValidateGroup(ActuatorKeys(), a, ctx, prefix)) return v;
    for (int j = 0; j < i; ++j)
      if (ActuatorOf(c, j).name == a.name)
        return Violation{prefix + "name",
                         fmt::format("duplicate actuator name \"{}\" (actuator[{}] has it)",
                                     EscapeControl(a.name), j)};
    if (InputGiven(c, static_cast<std::size_t>(i)))
      if (auto v = ValidateGroup(InputGroup(), a.input, ctx, prefix + "input."))
        return InActuator(v, prefix);
    if (a.muscle.model != MuscleKind::kNone)
      if (auto v = ValidateGroup(MuscleKeys(), a.muscle, ctx, prefix + "muscle."))
        return InActuator(v, prefix);
  }
  return std::nullopt;
}

std::vector<std::string> ImplausibleActuators(const Config& c) {
  std::vector<std::string> out;
  if (!c.actuator_form()) return out;
  auto add = [&out](std::vector<std::string> lines) {
    for (auto& l : lines) out.push_back(std::move(l));
  };
  for (int i = 0; i < c.num_actuators(); ++i) {
    const ActuatorParams a = ActuatorOf(c, i);
    const Context ctx{&c, &a.input, &a.muscle};
    const std::string prefix = ActuatorPrefix(static_cast<std::size_t>(i)) + ".";
    add(ImplausibleGroup(ActuatorKeys(), a, ctx, prefix));
    if (InputGiven(c, static_cast<std::size_t>(i)))
      add(ImplausibleGroup(InputGroup(), a.input, ctx, prefix + "input."));
    if (a.muscle.model != MuscleKind::kNone)
      add(ImplausibleGroup(MuscleKeys(), a.muscle, ctx, prefix + "muscle."));
  }
  return out;
}

// a key of actuator i's part `part` (its own keys: part = nullptr; else its input or muscle),
// reachable by path as actuator[i].key, actuator[i].input.key, actuator[i].muscle.key
template <class Owner>
BoundKey ActuatorKey(const Key<Owner>& k, const std::string& part,
                     std::function<Owner&(Config&, std::size_t)> at) {
  BoundKey bk;
  bk.table = "actuator";
  bk.name = part.empty() ? k.name : part + "." + k.name;
  bk.path = "actuator[i]." + bk.name;
  bk.type = k.type;
  bk.element = true;
  bk.present = [](const Config& c) { return c.actuator_form(); };
  bk.absent_why = "the config has no [[actuator]] tables";
  if (at) {
    bk.get_at = [at, get = k.get](const Config& c, std::size_t i) {
      return get(at(const_cast<Config&>(c), i));
    };
    bk.set_at = [at, set = k.set, pf = k.points_form](Config& c, std::size_t i, const Value& v) {
      set(at(c, i), v);
      if (pf && std::isfinite(std::get<double>(v))) pf(at(c, i)).clear();
    };
  }
  bk.count = [](const Config& c) {
    return c.actuator_form() ? static_cast<std::size_t>(c.num_actuators()) : std::size_t{0};
  };
  // the key's own rules in actuator i's context (its input's quantity, its muscle's model)
  if (at)
    bk.unused_at = [at, k, part](const Config& c, std::size_t i) -> std::optional<std::string> {
      Config& m = const_cast<Config&>(c);
      const ActuatorParams a = ActuatorOf(c, static_cast<int>(i));
      const Context ctx{&c, &a.input, &a.muscle};
      if (part == "muscle" && a.muscle.model == MuscleKind::kNone)
        return std::string("the actuator has no muscle model (a force input drives its tendon)");
      if (part == "input" && i == 0 && c.controller.enabled())
        return std::string("with a [controller] (it computes the first actuator's input)");
      if (k.refused)
        if (auto na = k.refused(at(m, i), ctx)) return na->no_effect;
      return k.unused ? k.unused(at(m, i), ctx) : std::nullopt;
    };
  return bk;
}

BoundGroup BindActuators() {
  BoundGroup b;
  b.table = "actuator";
  b.array = true;
  b.read_array = ReadActuators;
  b.write = WriteActuators;
  b.validate = ValidateActuators;
  b.implausible = ImplausibleActuators;
  b.describe = [] {
    TableDescription t = DescribeGroup(ActuatorKeys());
    for (auto& k : t.keys) {
      k.path = "actuator[i]." + k.name;
      k.settable = false;
    }
    return t;
  };
  for (const Key<ActuatorParams>& k : ActuatorKeys().keys) {
    if (k.type == KeyType::kString) continue;
    // actuator 0's routing is Config::tendon: read a copy, write through it
    BoundKey bk = ActuatorKey<ActuatorParams>(k, "", {});
    bk.get_at = [get = k.get](const Config& c, std::size_t i) {
      return get(ActuatorOf(c, static_cast<int>(i)));
    };
    bk.set_at = [set = k.set](Config& c, std::size_t i, const Value& v) {
      if (i > 0) {
        set(*MoreAt(c, i), v);
        return;
      }
      ActuatorParams a;
      a.tendon = c.tendon;
      set(a, v);
      c.tendon = a.tendon;
    };
    b.keys.push_back(std::move(bk));
  }
  for (const Key<InputSpec>& k : InputGroup().keys)
    b.keys.push_back(ActuatorKey<InputSpec>(k, "input", InputAt));
  for (const Key<MuscleParams>& k : MuscleKeys().keys)
    b.keys.push_back(ActuatorKey<MuscleParams>(k, "muscle", MuscleAt));
  return b;
}

}  // namespace

const std::vector<BoundGroup>& ConfigSchema() {
  static const std::vector<BoundGroup> schema = {
      Bind(FingerGroup()),      Bind(TendonGroup()),      Bind(InitialGroup()),
      Bind(InputGroup()),       Bind(ControllerGroup()),  Bind(ReferenceGroup()),
      Bind(FeedforwardGroup()), Bind(MuscleGroup()),      BindActuators(),
      Bind(SimulationGroup()),  BindArray(ObjectGroup()), Bind(ContactGroup())};
  return schema;
}

const std::vector<std::string>& ReadOrder() {
  // [simulation] and [input] are required and reported in this order; [muscle] needs the input,
  // which a [controller] replaces (read before [input]); [controller.reference] is read with
  // [controller]
  static const std::vector<std::string> order = {"finger",     "tendon", "initial", "simulation",
                                                 "controller", "input",  "muscle",  "actuator",
                                                 "object",     "contact"};
  return order;
}

}  // namespace tcpfinger::schema

namespace tcpfinger {

std::vector<TableDescription> DescribeConfig() {
  std::vector<TableDescription> out;
  for (const auto& g : schema::ConfigSchema()) out.push_back(g.describe());
  return out;
}

std::vector<std::string> ConfigTableNames() {
  std::vector<std::string> out;
  for (const auto& g : schema::ConfigSchema()) out.push_back(g.table);
  return out;
}

std::string KeyTableMarkdown(const std::string& table) {
  for (const auto& g : schema::ConfigSchema()) {
    if (g.table != table) continue;
    const TableDescription t = g.describe();
    std::string md =
        "| key | unit | default | source | range | plausible | applies when | meaning |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& k : t.keys)
      md += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} | {} |\n", k.name, k.unit,
                        k.default_text, k.source, k.range.empty() ? "-" : k.range,
                        k.plausible.empty() ? "-" : k.plausible,
                        k.applies.empty() ? "always" : k.applies, k.meaning);
    return md;
  }
  throw std::out_of_range("no config table " + table);
}

}  // namespace tcpfinger
