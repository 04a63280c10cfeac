// The [[actuator]] tables (params/config.hpp's ActuatorParams): each one's own keys, its
// [actuator.input] and [actuator.muscle] (the [input] and [muscle] groups).
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "schema_declare.hpp"
#include "tcpfinger/params/input_check.hpp"

namespace tcpfinger::schema {

// --- [[actuator]] ---------------------------------------------------------------------------

namespace {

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

// actuator i of the config and its parts
ActuatorParams& ActuatorAt(Config& c, std::size_t i) { return c.actuators.at(i); }
MuscleParams& MuscleAt(Config& c, std::size_t i) { return ActuatorAt(c, i).muscle; }
InputSpec& InputAt(Config& c, std::size_t i) { return ActuatorAt(c, i).input; }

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
  std::vector<ActuatorParams> actuators;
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
    actuators.push_back(std::move(act));
  }
  c.actuators = std::move(actuators);
}

std::string WriteActuators(const Config& c, bool file_paths) {
  if (!c.actuator_form()) return "";
  std::string out;
  const Group<ActuatorParams>& keys = ActuatorKeys();
  for (int i = 0; i < c.num_actuators(); ++i) {
    const ActuatorParams& a = c.actuators[static_cast<std::size_t>(i)];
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
    const ActuatorParams& a = c.actuators[static_cast<std::size_t>(i)];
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
    const ActuatorParams& a = c.actuators[static_cast<std::size_t>(i)];
    const Context ctx{&c, &a.input, &a.muscle};
    const std::string prefix = ActuatorPrefix(static_cast<std::size_t>(i)) + ".";
    if (auto v = ValidateGroup(ActuatorKeys(), a, ctx, prefix)) return v;
    for (int j = 0; j < i; ++j)
      if (c.actuators[static_cast<std::size_t>(j)].name == a.name)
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
    const ActuatorParams& a = c.actuators[static_cast<std::size_t>(i)];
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
  bk.choices = k.choices;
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
      const ActuatorParams& a = c.actuators.at(i);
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

}  // namespace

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
    b.keys.push_back(ActuatorKey<ActuatorParams>(k, "", ActuatorAt));
  }
  for (const Key<InputSpec>& k : InputGroup().keys)
    b.keys.push_back(ActuatorKey<InputSpec>(k, "input", InputAt));
  for (const Key<MuscleParams>& k : MuscleKeys().keys)
    b.keys.push_back(ActuatorKey<MuscleParams>(k, "muscle", MuscleAt));
  return b;
}

}  // namespace tcpfinger::schema

namespace tcpfinger {

std::optional<Violation> FindInputViolation(const Config& c) {
  for (std::size_t i = 0; i < c.actuators.size(); ++i) {
    if (!schema::InputGiven(c, i)) continue;
    const ActuatorParams& a = c.actuators[i];
    const schema::Context ctx{&c, &a.input, &a.muscle};
    // the single form's keys are input.KEY, the [[actuator]] form's actuator[i].input.KEY
    const std::string prefix = c.actuator_form() ? schema::ActuatorPrefix(i) + "." : "";
    if (auto v = schema::ValidateGroup(schema::InputGroup(), a.input, ctx, prefix + "input."))
      return schema::InActuator(v, prefix);
  }
  return std::nullopt;
}

}  // namespace tcpfinger
