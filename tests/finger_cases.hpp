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
  c.input.profile.kind = ProfileKind::kTable;
  c.input.profile.points = {{0.0, 0.0}, {1.0, 1.0}, {3.0, 1.0}, {3.5, 0.0}};
  v.push_back({"force table (the example)", c});
  Config slack = c;  // the force drops to zero: the tendon is slack from 3.5 s
  slack.initial.dq = {4.0, -6.0, 9.0};
  v.push_back({"force table, slack after 3.5 s", slack});
  c = base(1.5);
  c.finger.model = ModelKind::kPaper;
  c.input.profile.kind = ProfileKind::kSine;
  c.input.profile.offset = 1.0;
  c.input.profile.amplitude = 0.6;
  c.input.profile.frequency = 4.0;
  v.push_back({"paper model, force sine", c});
  c = base(1.0);
  c.finger.rest_angles = {0.2, -0.1, 0.35};
  c.finger.gravity = {4.0, -8.9};
  c.tendon.torque_fractions = {1.0, 0.8, 0.6};
  c.initial.equilibrium = true;
  c.input.profile.kind = ProfileKind::kTable;
  c.input.profile.points = {{0.0, 0.5}, {0.3, 1.5}, {0.6, 0.7}};
  v.push_back({"skewed finger from equilibrium, table", c});

  Config heat = base(10.0);
  heat.input.quantity = Quantity::kPower;
  heat.muscle.model = MuscleKind::kThermal;
  heat.input.profile.kind = ProfileKind::kStep;
  heat.input.profile.value = 1.0;
  heat.input.profile.t0 = 0.0;
  heat.input.profile.t1 = 5.0;
  v.push_back({"thermal, 1 W for 5 s then cooling", heat});
  Config uncoupled = heat;
  uncoupled.muscle.work_coupling = false;
  v.push_back({"thermal, no work coupling", uncoupled});
  Config iso = heat;
  iso.simulation.isometric = true;
  v.push_back({"thermal, isometric", iso});
  Config hang = heat;  // gravity flexes the finger past the muscle's rest length: slack phases
  hang.finger.gravity = {0.0, 9.81};
  hang.muscle.pretension = 0.05;
  v.push_back({"thermal, slack while cold", hang});
  Config volt = base(3.0);
  volt.input.quantity = Quantity::kVoltage;
  volt.muscle.model = MuscleKind::kThermal;
  volt.muscle.resistance_tempco = 3.8e-3;
  volt.input.profile.kind = ProfileKind::kPwm;
  volt.input.profile.amplitude = 8.0;
  volt.input.profile.period = 0.5;
  volt.input.profile.duty = 0.4;
  v.push_back({"thermal, voltage PWM, R(T)", volt});
  Config amp = base(2.0);
  amp.input.quantity = Quantity::kCurrent;
  amp.muscle.model = MuscleKind::kThermal;
  amp.muscle.resistance_tempco = 3.8e-3;
  amp.input.profile.kind = ProfileKind::kSine;
  amp.input.profile.offset = 0.25;
  amp.input.profile.amplitude = 0.1;
  amp.input.profile.frequency = 2.0;
  v.push_back({"thermal, current sine, R(T)", amp});
  Config temp = base(2.0);
  temp.input.quantity = Quantity::kTemperature;
  temp.muscle.model = MuscleKind::kThermal;
  temp.input.profile.kind = ProfileKind::kPwm;
  temp.input.profile.amplitude = 70.0;
  temp.input.profile.before = 25.0;
  temp.input.profile.period = 0.4;
  temp.input.profile.duty = 0.5;
  v.push_back({"prescribed temperature PWM", temp});
  Config tf = heat;
  tf.muscle.model = MuscleKind::kTransferFunction;
  tf.muscle.dead_time = 0.15;
  v.push_back({"transfer function, dead time", tf});
  Config tf3 = volt;
  tf3.muscle.model = MuscleKind::kTransferFunction;
  tf3.muscle.numerator = {0.1, 0.6, 1.25};
  tf3.muscle.denominator = {0.05, 0.4, 1.2, 1.0};
  v.push_back({"transfer function, third order, voltage PWM", tf3});
  return v;
}

}  // namespace tcpfinger::testing
