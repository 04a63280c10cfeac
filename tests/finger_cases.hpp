#pragma once
// Every kind of finger run, shared by the solver tests (test_integration.cpp) and the solver
// benchmarks (bench/bench_simulate.cpp, which chose the default solver on them).
#include <string>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "test_support.hpp"

namespace tcpfinger::testing {

struct FingerCase {
  std::string name;
  Config config;
};

// Every kind of finger run: force input (table kinks, sine, paper model, slack, from
// equilibrium), the thermal muscle (power, voltage with R(T), current, prescribed temperature,
// without work coupling, isometric, slack phases), the transfer function (first order with dead
// time, third order).
inline std::vector<FingerCase> FingerCases() {
  std::vector<FingerCase> v;
  auto base = [](double duration) {
    Config c = ReferenceConfig(duration);
    c.simulation.output_dt = 2e-3;
    return c;
  };
  Config c = base(5.0);
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.0}, {1.0, 1.0}, {3.0, 1.0}, {3.5, 0.0}};
  v.push_back({"force table (the example)", c});
  Config slack = c;  // the force drops to zero: the tendon is slack from 3.5 s
  slack.initial.dq = {4.0, -6.0, 9.0};
  v.push_back({"force table, slack after 3.5 s", slack});
  c = base(1.5);
  c.finger.model = ModelKind::kPaper;
  c.actuators[0].input.profile.kind = ProfileKind::kSine;
  c.actuators[0].input.profile.offset = 1.0;
  c.actuators[0].input.profile.amplitude = 0.6;
  c.actuators[0].input.profile.frequency = 4.0;
  v.push_back({"paper model, force sine", c});
  c = base(1.0);
  c.finger.rest_angles = {0.2, -0.1, 0.35};
  c.finger.gravity = {4.0, -8.9};
  c.actuators[0].tendon.torque_fractions = {1.0, 0.8, 0.6};
  c.initial.equilibrium = true;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 0.5}, {0.3, 1.5}, {0.6, 0.7}};
  v.push_back({"skewed finger from equilibrium, table", c});

  Config heat = base(10.0);
  heat.actuators[0].input.quantity = Quantity::kPower;
  heat.actuators[0].muscle.model = MuscleKind::kThermal;
  heat.actuators[0].input.profile.kind = ProfileKind::kStep;
  heat.actuators[0].input.profile.value = 1.0;
  heat.actuators[0].input.profile.t0 = 0.0;
  heat.actuators[0].input.profile.t1 = 5.0;
  v.push_back({"thermal, 1 W for 5 s then cooling", heat});
  Config uncoupled = heat;
  uncoupled.actuators[0].muscle.work_coupling = false;
  v.push_back({"thermal, no work coupling", uncoupled});
  Config iso = heat;
  iso.simulation.isometric = true;
  v.push_back({"thermal, isometric", iso});
  Config hang = heat;  // gravity flexes the finger past the muscle's rest length: slack phases
  hang.finger.gravity = {0.0, 9.81};
  hang.actuators[0].muscle.pretension = 0.05;
  v.push_back({"thermal, slack while cold", hang});
  Config volt = base(3.0);
  volt.actuators[0].input.quantity = Quantity::kVoltage;
  volt.actuators[0].muscle.model = MuscleKind::kThermal;
  volt.actuators[0].muscle.resistance_tempco = 3.8e-3;
  volt.actuators[0].input.profile.kind = ProfileKind::kPwm;
  volt.actuators[0].input.profile.amplitude = 8.0;
  volt.actuators[0].input.profile.period = 0.5;
  volt.actuators[0].input.profile.duty = 0.4;
  v.push_back({"thermal, voltage PWM, R(T)", volt});
  Config amp = base(2.0);
  amp.actuators[0].input.quantity = Quantity::kCurrent;
  amp.actuators[0].muscle.model = MuscleKind::kThermal;
  amp.actuators[0].muscle.resistance_tempco = 3.8e-3;
  amp.actuators[0].input.profile.kind = ProfileKind::kSine;
  amp.actuators[0].input.profile.offset = 0.25;
  amp.actuators[0].input.profile.amplitude = 0.1;
  amp.actuators[0].input.profile.frequency = 2.0;
  v.push_back({"thermal, current sine, R(T)", amp});
  Config temp = base(2.0);
  temp.actuators[0].input.quantity = Quantity::kTemperature;
  temp.actuators[0].muscle.model = MuscleKind::kThermal;
  temp.actuators[0].input.profile.kind = ProfileKind::kPwm;
  temp.actuators[0].input.profile.amplitude = 70.0;
  temp.actuators[0].input.profile.before = 25.0;
  temp.actuators[0].input.profile.period = 0.4;
  temp.actuators[0].input.profile.duty = 0.5;
  v.push_back({"prescribed temperature PWM", temp});
  Config tf = heat;
  tf.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  tf.actuators[0].muscle.dead_time = 0.15;
  v.push_back({"transfer function, dead time", tf});
  Config tf3 = volt;
  tf3.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  tf3.actuators[0].muscle.numerator = {0.1, 0.6, 1.25};
  tf3.actuators[0].muscle.denominator = {0.05, 0.4, 1.2, 1.0};
  v.push_back({"transfer function, third order, voltage PWM", tf3});
  return v;
}

}  // namespace tcpfinger::testing
