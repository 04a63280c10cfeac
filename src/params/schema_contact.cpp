// The [[object]] and [contact] tables (params/contact.hpp): one declaration per key.
#include <fmt/format.h>

#include <array>
#include <cmath>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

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

namespace {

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

}  // namespace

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

}  // namespace tcpfinger::schema
