#include "tcpfinger/export/mjcf.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "../io/text.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger {

namespace {

std::string Num(double x) { return FormatNumber(x); }

std::string Nums(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ' ';
    s += Num(x);
  }
  return s;
}

std::string Vec(std::initializer_list<double> v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ' ';
    s += Num(x);
  }
  return s;
}

// An attribute value: user text (a file name, a command line) with its control characters shown
// escaped (EscapeControl), then XML-escaped.
std::string Attr(const std::string& s) { return XmlEscape(EscapeControl(s)); }

// A line of an XML comment: "--" may not occur in one (nor a final '-'), so "--" becomes "- -".
std::string CommentLine(const std::string& s) {
  std::string out;
  for (char c : EscapeControl(s)) {
    if (c == '-' && !out.empty() && out.back() == '-') out.push_back(' ');
    out.push_back(c);
  }
  if (!out.empty() && out.back() == '-') out.push_back(' ');
  return out;
}

// One hinge as MJCF attributes. Everything a joint carries is here, so that joint limits are one
// more field (`range`).
struct HingeSpec {
  std::string name;
  double stiffness = 0.0;  // N m/rad
  double springref = 0.0;  // rad
  double damping = 0.0;    // N m s/rad
  // [lo, hi] in rad (finger.joint_limits), or none: the writer emits limited="true" range="lo hi"
  // (MuJoCo's limits are soft constraints: solreflimit/solimplimit, a note says so).
  std::optional<std::array<double, 2>> range;
};

std::array<HingeSpec, 3> Hinges(const Config& config) {
  const FingerParams& f = config.finger;
  std::array<HingeSpec, 3> h;
  for (int i = 0; i < 3; ++i) {
    h[i].name = fmt::format("j{}", i + 1);
    h[i].stiffness = f.stiffness[i];
    h[i].springref = f.rest_angles[i];
    h[i].damping = f.damping[i];
    if (f.has_limits()) {
      const Eigen::Vector2d& r = f.joint_limits[static_cast<std::size_t>(i)];
      h[i].range = std::array<double, 2>{r[0], r[1]};
    }
  }
  return h;
}

std::string HingeXml(const HingeSpec& h) {
  std::string s = fmt::format(R"(<joint name="{}" type="hinge" axis="0 0 1" pos="0 0 0")", h.name);
  if (h.range)
    s += fmt::format(R"( limited="true" range="{}")", Vec({(*h.range)[0], (*h.range)[1]}));
  else
    s += R"( limited="false")";
  s += fmt::format(R"( stiffness="{}" springref="{}" damping="{}"/>)", Num(h.stiffness),
                   Num(h.springref), Num(h.damping));
  return s;
}

void Notes(const Config& config, const MjcfOptions& options, const State& x0,
           std::vector<std::string>& notes) {
  const std::string replay =
      options.ctrl_csv.empty()
          ? std::string(
                "replay the tcpfinger run's tendon force with --ctrl-csv FILE (docs/mujoco.md)")
          : fmt::format("the tcpfinger run's tendon force is recorded in {} (t, ctrl) for replay",
                        EscapeControl(options.ctrl_csv));
  if (config.finger.model == ModelKind::kPaper)
    notes.push_back(
        "warning: finger.model = \"paper\" (diagonal D, no Coriolis terms) is not carried: MuJoCo "
        "integrates "
        "the full equations of motion, so the exported model is the full model");
  // each actuator's muscle and input (with several, the keys name the actuator: actuator[i].)
  const bool several = config.num_actuators() > 1;
  for (int a = 0; a < config.num_actuators(); ++a) {
    const ActuatorParams& act = config.actuators[static_cast<std::size_t>(a)];
    const std::string prefix = several ? fmt::format("actuator[{}].", a) : std::string();
    const MuscleKind muscle = act.muscle.model;
    if (muscle != MuscleKind::kNone)
      notes.push_back(
          fmt::format("warning: {}muscle.model = \"{}\" is not carried: the motor is a plain force "
                      "actuator (ctrl = tendon "
                      "force, N); {}",
                      prefix, MuscleKindName(muscle), replay));
    const Quantity qty = act.input.quantity;
    if (qty != Quantity::kForce) {
      // (an electric or temperature input always comes with a muscle: the replay hint is above)
      notes.push_back(
          fmt::format("warning: {}input.quantity = \"{}\" is not carried: the motor's ctrl is "
                      "the tendon force (N), not the {} ({})",
                      prefix, QuantityName(qty), QuantityName(qty), QuantityUnit(qty)));
    } else if (act.input.profile.kind != ProfileKind::kConstant) {
      notes.push_back(fmt::format(
          "note: {}input: the force profile (type = \"{}\") is not in the model: set {} to "
          "F(t) before each step "
          "or in mjcb_control (docs/mujoco.md){}",
          prefix, ProfileKindName(act.input.profile.kind),
          several ? fmt::format("the ctrl of motor \"{}\"", act.name) : std::string("ctrl"),
          options.ctrl_csv.empty()
              ? std::string(", or record it with --ctrl-csv FILE")
              : fmt::format("; it is recorded in {}", EscapeControl(options.ctrl_csv))));
    }
  }
  if (config.finger.has_limits())
    notes.push_back(
        config.finger.stop == StopKind::kHard
            ? "warning: finger.stop = \"hard\" is carried as MuJoCo joint ranges, which are soft "
              "constraints (solreflimit, solimplimit): a strong actuator pushes through them, and "
              "finger.restitution is not carried"
            : "warning: finger.stop = \"compliant\" is carried as MuJoCo joint ranges with "
              "MuJoCo's "
              "default solreflimit and solimplimit, not finger.stop_stiffness and "
              "finger.stop_damping");
  if (!config.objects.empty())
    notes.push_back(fmt::format(
        "warning: the {} [[object]] table{} and [contact] are not carried: the exported model has "
        "no objects and no contact (docs/contact.md)",
        config.objects.size(), config.objects.size() == 1 ? "" : "s"));
  if (config.simulation.isometric)
    notes.push_back(
        "warning: simulation.isometric is not carried: the exported joints are free (the keyframe "
        "holds "
        "initial.q with dq = 0)");
  if (!x0.segment<6>(idx::kQ).isZero(0.0))
    notes.push_back(
        fmt::format("note: the initial state (q, dq{}) is the keyframe \"initial\": load it with "
                    "mj_resetDataKeyframe(m, d, 0); mj_resetData starts at q = 0, dq = 0",
                    config.initial.equilibrium && !config.simulation.isometric
                        ? ": the static equilibrium tcpfinger found"
                        : ""));
}

}  // namespace

const char* MjcfIntegratorName(MjcfIntegrator integrator) {
  return NameIn(kMjcfIntegratorNames, integrator);
}

std::string ExportMjcf(const Config& config, const MjcfOptions& options,
                       std::vector<std::string>* notes) {
  const double timestep = options.timestep > 0.0 ? options.timestep : config.simulation.step;
  if (!(options.timestep >= 0.0) || !std::isfinite(options.timestep) || !(timestep > 0.0))
    throw InputError(
        fmt::format("MjcfOptions.timestep: expected a positive number of seconds, got {}",
                    Num(options.timestep)));

  const FingerParams& f = config.finger;
  const FingerSystem system(config);
  const State x0 = StartState(system, config);  // the equilibrium search, if asked
  // the tension-only tendon forces at t = 0, one per actuator
  const Signals signals0 = system.Evaluate(0.0, x0);
  std::vector<double> ctrl0;
  for (const ActuatorSignals& a : signals0.actuators) ctrl0.push_back(a.force);
  ctrl0.resize(static_cast<std::size_t>(system.num_actuators()));

  std::vector<std::string> found;
  Notes(config, options, x0, found);
  if (notes) notes->insert(notes->end(), found.begin(), found.end());

  const std::string source = config.source.empty() ? std::string() : config.source.string();
  std::string o;
  // header comment: what made this file
  o += "<!--\n";
  o += CommentLine(fmt::format(
           "  MuJoCo model of a tcpfinger finger (docs/mujoco.md), written by tcpfinger {}",
           kVersion)) +
       "\n";
  o +=
      CommentLine(fmt::format("  source config: {}", source.empty() ? "(built in code)" : source)) +
      "\n";
  if (!options.ctrl_csv.empty())
    o += CommentLine(fmt::format(
             "  recorded control ({}): {}",
             system.num_actuators() == 1
                 ? std::string("t, ctrl = tendon force, N")
                 : std::string("t, then ctrl_<actuator> = each motor's tendon force, N"),
             options.ctrl_csv)) +
         "\n";
  o += "  Not carried (tcpfinger's notes):\n";
  if (found.empty()) o += "    nothing\n";
  for (const std::string& n : found) o += CommentLine("    " + n) + "\n";
  o += "  The resolved config:\n\n";
  std::string toml = ToToml(config);
  for (std::size_t a = 0; a < toml.size();) {
    const std::size_t b = std::min(toml.find('\n', a), toml.size());
    o += CommentLine(toml.substr(a, b - a)) + "\n";
    a = b + 1;
  }
  o += "-->\n";

  std::string model_name =
      config.source.empty() ? std::string("tcpfinger") : config.source.stem().string();
  o += fmt::format("<mujoco model=\"{}\">\n", Attr(model_name));
  o += "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  o += fmt::format("  <option timestep=\"{}\" integrator=\"{}\" gravity=\"{}\">\n", Num(timestep),
                   MjcfIntegratorName(options.integrator), Vec({f.gravity[0], f.gravity[1], 0.0}));
  o += "    <flag contact=\"disable\"/>\n";
  o += "  </option>\n";
  o += "  <custom>\n";
  o += fmt::format("    <text name=\"tcpfinger_version\" data=\"{}\"/>\n", Attr(kVersion));
  if (!source.empty())
    o += fmt::format("    <text name=\"tcpfinger_source\" data=\"{}\"/>\n", Attr(source));
  if (!options.command.empty())
    o += fmt::format("    <text name=\"tcpfinger_command\" data=\"{}\"/>\n", Attr(options.command));
  o += "  </custom>\n";

  // the links: nested bodies, each frame's origin at its proximal joint, x along the link
  const double radius = 0.1 * f.lengths.minCoeff();  // visual only
  const std::array<HingeSpec, 3> hinges = Hinges(config);
  o += "  <worldbody>\n";
  std::string indent = "    ";
  for (int i = 0; i < 3; ++i) {
    const double x = i == 0 ? 0.0 : f.lengths[i - 1];
    o += fmt::format("{}<body name=\"link{}\" pos=\"{}\">\n", indent, i + 1, Vec({x, 0.0, 0.0}));
    o += indent + "  " + HingeXml(hinges[i]) + "\n";
    o += fmt::format("{}  <inertial pos=\"{}\" mass=\"{}\" diaginertia=\"{}\"/>\n", indent,
                     Vec({f.com[i], 0.0, 0.0}), Num(f.masses[i]),
                     Vec({f.inertias[i], f.inertias[i], f.inertias[i]}));
    if (options.visual_geoms)
      o += fmt::format(
          "{}  <geom name=\"link{}\" type=\"capsule\" fromto=\"{}\" size=\"{}\" contype=\"0\" "
          "conaffinity=\"0\" "
          "rgba=\"0.85 0.7 0.55 1\"/>\n",
          indent, i + 1, Vec({0.0, 0.0, 0.0, f.lengths[i], 0.0, 0.0}), Num(radius));
    if (options.visual_geoms && i == 2)
      o += fmt::format("{}  <site name=\"tip\" pos=\"{}\" size=\"{}\"/>\n", indent,
                       Vec({f.lengths[i], 0.0, 0.0}), Num(radius));
    indent += "  ";
  }
  for (int i = 2; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    o += indent + "</body>\n";
  }
  o += "  </worldbody>\n";

  // the tendons: length = s = e (alpha q1 + beta q2 + gamma q3), one per actuator with its own
  // moment arms; each motor pulls its tendon with ctrl = F >= 0. One actuator: tendon "tendon"
  // and motor "muscle"; several: tendon "tendon_<name>" and motor "<name>"
  std::vector<std::string> tendons, motors;
  for (int a = 0; a < system.num_actuators(); ++a) {
    const std::string& name = system.actuator(a).name;
    tendons.push_back(system.num_actuators() == 1 ? "tendon" : "tendon_" + name);
    motors.push_back(system.num_actuators() == 1 ? "muscle" : name);
  }
  o += "  <tendon>\n";
  for (int a = 0; a < system.num_actuators(); ++a) {
    const Eigen::Vector3d& arms = system.actuator(a).r;
    o += fmt::format("    <fixed name=\"{}\" limited=\"false\">\n",
                     Attr(tendons[static_cast<std::size_t>(a)]));
    for (int i = 0; i < 3; ++i)
      o += fmt::format("      <joint joint=\"{}\" coef=\"{}\"/>\n", hinges[i].name, Num(arms[i]));
    o += "    </fixed>\n";
  }
  o += "  </tendon>\n";
  o += "  <actuator>\n";
  for (std::size_t a = 0; a < motors.size(); ++a)
    o += fmt::format(
        "    <motor name=\"{}\" tendon=\"{}\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"0 "
        "inf\"/>\n",
        Attr(motors[a]), Attr(tendons[a]));
  o += "  </actuator>\n";

  o += "  <keyframe>\n";
  o += fmt::format("    <key name=\"initial\" time=\"0\" qpos=\"{}\" qvel=\"{}\" ctrl=\"{}\"/>\n",
                   Vec({x0[idx::kQ], x0[idx::kQ + 1], x0[idx::kQ + 2]}),
                   Vec({x0[idx::kQd], x0[idx::kQd + 1], x0[idx::kQd + 2]}), Nums(ctrl0));
  o += "  </keyframe>\n";
  o += "</mujoco>\n";
  return o;
}

std::string RecordedControl::Csv() const {
  std::string s = "t";
  for (const std::string& n : names) {
    s += ',';
    s += n;
  }
  s += "\n";
  for (std::size_t k = 0; k < t.size(); ++k) {
    s += Num(t[k]);
    for (const std::vector<double>& c : ctrl) {
      s += ',';
      if (k < c.size()) s += Num(c[k]);
    }
    s += "\n";
  }
  return s;
}

RecordedControl RecordControl(const Config& config) {
  const FingerSystem system(config);
  const SimulationResult r = Simulate(system, config);
  const Table table = MakeTable(system, r);
  const Column* t = table.Find("t");
  if (!t) throw Error("RecordControl: the output table has no t column");
  RecordedControl out;
  out.t = t->values;
  for (int a = 0; a < system.num_actuators(); ++a) {
    // each actuator's tendon force: F, or F_<name> with several (docs/output.md)
    const std::string column = ActuatorColumn(system, "F", a);
    const Column* force = table.Find(column);
    if (!force) throw Error("RecordControl: the output table has no column " + column);
    out.names.push_back(system.num_actuators() == 1 ? std::string("ctrl")
                                                    : "ctrl_" + system.actuator(a).name);
    out.ctrl.push_back(force->values);
  }
  out.warnings = r.warnings;
  out.stopped_early = r.stopped_early;
  out.stop_reason = r.stop_reason;
  return out;
}

}  // namespace tcpfinger
