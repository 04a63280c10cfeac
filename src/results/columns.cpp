// The output columns of a run (results/columns.hpp): the finger's, then the muscle model's.
#include "tcpfinger/results/columns.hpp"

#include <fmt/format.h>

#include <set>

#include "../model/contact.hpp"
#include "../model/limits.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/kinematics.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger {

std::string ActuatorColumn(const FingerSystem& system, const std::string& name, int a) {
  return system.num_actuators() == 1 ? name : name + "_" + system.actuator(a).name;
}

std::vector<ColumnSpec> OutputColumns(const FingerSystem& system) {
  const int n_act = system.num_actuators();
  // with several actuators each one's columns carry its name: F_flexor, T_flexor, ...
  auto suffixed = [&](const std::string& name, int a) { return ActuatorColumn(system, name, a); };
  auto whose = [&](int a) {
    return n_act == 1 ? std::string() : " (actuator " + system.actuator(a).name + ")";
  };
  std::vector<ColumnSpec> c;
  c.push_back({"t", "s", "time", [](const Sample& s) { return s.t; }});
  for (int j = 0; j < 3; ++j)
    c.push_back({fmt::format("q{}", j + 1), "rad",
                 "joint angle (q1 absolute from +x; q2, q3 relative)",
                 [j](const Sample& s) { return (*s.x)[idx::kQ + j]; }});
  for (int j = 0; j < 3; ++j)
    c.push_back({fmt::format("dq{}", j + 1), "rad/s", "joint velocity",
                 [j](const Sample& s) { return (*s.x)[idx::kQd + j]; }});
  for (int a = 0; a < n_act; ++a) {
    const auto k = static_cast<std::size_t>(a);
    c.push_back({suffixed("F", a), "N", "tendon force (>= 0)" + whose(a),
                 [k](const Sample& s) { return s.signals->actuators[k].force; }});
  }
  for (int j = 0; j < 3; ++j)
    c.push_back({fmt::format("tau{}", j + 1), "N m",
                 n_act == 1 ? "tendon torque F e [alpha, beta, gamma]"
                            : "the tendons' torque, sum of F r over the actuators",
                 [j](const Sample& s) { return s.signals->tau[j]; }});
  for (int a = 0; a < n_act; ++a) {
    const auto k = static_cast<std::size_t>(a);
    c.push_back({suffixed("s", a), "m",
                 n_act == 1 ? "tendon excursion e (alpha q1 + beta q2 + gamma q3)"
                            : "tendon excursion r . q" + whose(a),
                 [k](const Sample& s) { return s.signals->actuators[k].excursion; }});
    c.push_back({suffixed("slack", a), "1 = tendon slack",
                 "1 when the tendon transmits nothing (force law <= 0)" + whose(a),
                 [k](const Sample& s) { return s.signals->actuators[k].slack ? 1.0 : 0.0; }});
  }
  const char* points[3] = {"pip", "dip", "tip"};
  for (int j = 1; j <= 3; ++j) {
    c.push_back({fmt::format("{}_x", points[j - 1]), "m",
                 "joint or fingertip position (MCP at the origin)",
                 [j](const Sample& s) { return s.joints(0, j); }});
    c.push_back({fmt::format("{}_y", points[j - 1]), "m",
                 "joint or fingertip position (MCP at the origin)",
                 [j](const Sample& s) { return s.joints(1, j); }});
  }
  c.push_back({"E_kin", "J", "kinetic energy", [](const Sample& s) { return s.kinetic_energy; }});
  c.push_back({"E_pot", "J", "potential energy (gravity + springs)",
               [](const Sample& s) { return s.potential_energy; }});
  c.push_back({"E_mech", "J", "E_kin + E_pot",
               [](const Sample& s) { return s.kinetic_energy + s.potential_energy; }});
  c.push_back({"W_tendon", "J", "work done by the tendon on the finger since t = 0",
               [](const Sample& s) { return (*s.x)[idx::kWTendon]; }});
  c.push_back({"E_damp", "J", "energy dissipated by joint damping since t = 0",
               [](const Sample& s) { return (*s.x)[idx::kEDamp]; }});
  const FingerParams& fp = system.finger().params();
  if (fp.has_limits()) {
    for (int j = 0; j < 3; ++j)
      c.push_back({fmt::format("stop_tau{}", j + 1), "N m",
                   "reaction torque of the joint's stop (0 when free): a hard stop's constraint "
                   "torque while it "
                   "holds, a compliant stop's spring-damper torque",
                   [j](const Sample& s) { return s.signals->stop_tau[j]; }});
    if (fp.stop == StopKind::kHard)
      c.push_back({"E_impact", "J",
                   "kinetic energy lost at the hard stops' impacts since t = 0 "
                   "(E_mech(t) - E_mech(0) = W_tendon - E_damp - E_impact)",
                   [](const Sample& s) { return s.mode ? s.mode->impact_energy : 0.0; }});
  }
  if (system.controlled()) {
    const ControllerParams& k = system.controller();
    const std::string y_unit = MeasureUnit(k.measure), u_unit = QuantityUnit(k.quantity);
    c.push_back({"ref", y_unit, "the controller's reference r(t_k) at the last sample time",
                 [](const Sample& s) { return s.mode ? s.mode->control.ref : 0.0; }});
    c.push_back({"y", y_unit,
                 "the measured signal y_k at the last sample time (after delay, noise and "
                 "quantization)",
                 [](const Sample& s) { return s.mode ? s.mode->control.y : 0.0; }});
    c.push_back({"u", u_unit, "the controller's output u_k, held until the next sample",
                 [](const Sample& s) { return s.mode ? s.mode->control.u : 0.0; }});
    c.push_back({"e", y_unit, "the control error e_k = r(t_k) - y_k",
                 [](const Sample& s) { return s.mode ? s.mode->control.e : 0.0; }});
  }
  if (!system.objects().empty()) {
    c.push_back({"contact_fn", "N", "total normal force of the objects on the finger",
                 [](const Sample& s) { return s.signals->contact_fn; }});
    c.push_back({"contact_ft", "N",
                 "total tangential (friction) force on the finger, each along its contact's "
                 "tangent t = [-n_y, n_x]",
                 [](const Sample& s) { return s.signals->contact_ft; }});
    c.push_back({"contact_x", "m", "the point of the largest normal force (0 without contact)",
                 [](const Sample& s) { return s.signals->contact_point[0]; }});
    c.push_back({"contact_y", "m", "the point of the largest normal force (0 without contact)",
                 [](const Sample& s) { return s.signals->contact_point[1]; }});
    c.push_back({"in_contact", "1 = in contact",
                 "1 when some part of the finger overlaps an object",
                 [](const Sample& s) { return s.signals->in_contact ? 1.0 : 0.0; }});
    if (system.objects().size() > 1) {
      for (std::size_t i = 0; i < system.objects().size(); ++i) {
        c.push_back({fmt::format("contact_fn_{}", i + 1), "N",
                     fmt::format("normal force of object {} ([[object]] number {})", i + 1, i + 1),
                     [i](const Sample& s) { return s.signals->object_fn[i]; }});
        c.push_back({fmt::format("contact_ft_{}", i + 1), "N",
                     fmt::format("tangential force of object {}", i + 1),
                     [i](const Sample& s) { return s.signals->object_ft[i]; }});
      }
    }
  }
  // each actuator's muscle columns, read from its own signals and its block of states
  for (int a = 0; a < n_act; ++a) {
    const Actuator& act = system.actuator(a);
    for (SignalColumn& m : act.muscle->Columns()) {
      auto f = std::move(m.value);
      c.push_back({suffixed(m.name, a), m.unit, m.meaning + whose(a),
                   [f, k = static_cast<std::size_t>(a), base = act.base](const Sample& s) {
                     return f(s.signals->actuators[k], s.x->data() + base);
                   }});
    }
  }
  return c;
}

std::map<std::string, std::string> ColumnUnits(const FingerSystem& system) {
  std::map<std::string, std::string> units;
  for (const ColumnSpec& c : OutputColumns(system)) units.emplace(c.name, c.unit);
  return units;
}

const std::map<std::string, std::string>& StandardColumnUnits() {
  static const std::map<std::string, std::string> units = [] {
    const std::string run = "[simulation]\nduration = 0.01\n";
    auto input = [](Quantity q) {
      return fmt::format("[input]\nquantity = \"{}\"\ntype = \"{}\"\nvalue = 1\n",
                         NameIn(kQuantityNames, q),
                         NameIn(kProfileKindNames, ProfileKind::kConstant));
    };
    auto muscle = [&](MuscleKind m, Quantity q) {
      const bool electric = q == Quantity::kVoltage || q == Quantity::kCurrent;
      return fmt::format("[muscle]\nmodel = \"{}\"\n{}", MuscleKindName(m),
                         electric ? "resistance = 25\n" : "") +
             input(q);
    };
    const std::string force = run + input(Quantity::kForce);
    const std::vector<std::string> runs = {
        force + "[finger]\njoint_limits = [[-1, 1], [-1, 1], [-1, 1]]\n",
        force + fmt::format("[[object]]\ntype = \"{}\"\ncenter = [0.08, 0.028]\nradius = 0.01\n",
                            NameIn(kObjectKindNames, ObjectKind::kCircle)),
        run + muscle(MuscleKind::kThermal, Quantity::kPower),
        run + muscle(MuscleKind::kThermal, Quantity::kVoltage),
        run + muscle(MuscleKind::kThermal, Quantity::kCurrent),
        run + muscle(MuscleKind::kTransferFunction, Quantity::kPower)};
    std::map<std::string, std::string> out;
    std::set<std::string> ambiguous;
    for (const std::string& text : runs) {
      const FingerSystem system(ParseConfig(text, "<the standard runs' columns>"));
      for (const auto& [name, unit] : ColumnUnits(system))
        if (const auto [at, added] = out.emplace(name, unit); !added && at->second != unit)
          ambiguous.insert(name);
    }
    for (const std::string& name : ambiguous) out.erase(name);
    return out;
  }();
  return units;
}

Sample MakeSample(const FingerSystem& system, double t, const State& x, Signals& signals) {
  static const Mode free{};
  return MakeSample(system, t, x, free, signals);
}

Sample MakeSample(const FingerSystem& system, double t, const State& x, const Mode& mode,
                  Signals& signals) {
  signals = system.Evaluate(t, x, mode);
  Sample s;
  s.mode = &mode;
  s.t = t;
  s.x = &x;
  s.signals = &signals;
  const Eigen::Vector3d q = x.segment<3>(idx::kQ), qd = x.segment<3>(idx::kQd);
  s.joints = CalcJointPositions(system.finger(), q);
  s.kinetic_energy = CalcKineticEnergy(system.finger(), q, qd);
  s.potential_energy = CalcPotentialEnergy(system.finger(), q);
  const FingerParams& fp = system.finger().params();
  if (fp.has_limits() && fp.stop == StopKind::kCompliant)
    s.potential_energy += CalcCompliantStopTorque(fp, q, qd).energy;  // the stops' springs
  if (system.has_contact()) {  // the contacts' elastic energy
    const ContactForces cf =
        CalcContactForces(system.finger(), system.objects(), system.contact(), q, qd);
    if (cf.in_contact) s.potential_energy += cf.energy;
  }
  return s;
}

}  // namespace tcpfinger
