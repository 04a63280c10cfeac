// The TCP muscle: thermal step response, isometric transfer function, the transfer_function
// model against an independent discretisation, energy balances, slack tendon, temperature limit.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/results/table.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

Config PowerConfig(double duration, double watts) {
  Config c = testing::ReferenceConfig(duration);
  c.actuators[0].input.quantity = Quantity::kPower;
  c.actuators[0].input.profile.kind = ProfileKind::kStep;
  c.actuators[0].input.profile.value = watts;
  c.actuators[0].input.profile.t0 = 0.0;
  c.actuators[0].muscle.model = MuscleKind::kThermal;
  c.simulation.output_dt = 0.01;
  c.simulation.rtol = 1e-11;
  c.simulation.atol = 1e-13;
  return c;
}

double ColumnAt(const Table& t, const std::string& name, std::size_t i) {
  const Column* c = t.Find(name);
  if (!c) throw std::runtime_error("no column " + name);
  return c->values[i];
}

// C T' = P - lambda (T - T_amb): T = T_amb + P/lambda (1 - exp(-t lambda / C)).
TEST(Thermal, StepResponseMatchesAnalytic) {
  for (Solver s : {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock}) {
    Config c = PowerConfig(20.0, 1.0);
    c.simulation.isometric = true;
    c.simulation.solver = s;
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    const Table tab = MakeTable(sys, r);
    const auto& m = c.actuators[0].muscle;
    const double tau = m.heat_capacity / m.heat_loss;
    double worst = 0.0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      const double rise = 1.0 / m.heat_loss * (1.0 - std::exp(-r.t[i] / tau));
      const double T = ColumnAt(tab, "T", i);
      if (i > 0) worst = std::max(worst, std::abs((T - m.ambient_temperature) - rise) / rise);
    }
    // BDF's error control is looser than Dormand-Prince's at the same rtol
    EXPECT_LT(worst, s == Solver::kBdf ? 1e-6 : 1e-8) << "solver " << static_cast<int>(s);
  }
}

// Isometric: F - F(0) = c (T - T_amb), i.e. F/P = (c/lambda) / ((C/lambda) s + 1), checked for a
// step and for a sine (the full analytic response of a first-order lag to P0 + A sin(w t)).
TEST(Thermal, IsometricForceFollowsFirstOrderTransferFunction) {
  Config c = PowerConfig(15.0, 0.0);
  c.simulation.isometric = true;
  c.actuators[0].input.profile.kind = ProfileKind::kSine;
  c.actuators[0].input.profile.offset = 0.8;
  c.actuators[0].input.profile.amplitude = 0.5;
  c.actuators[0].input.profile.frequency = 0.2;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const auto& m = c.actuators[0].muscle;
  const double K = m.thermal_coefficient / m.heat_loss, tau = m.heat_capacity / m.heat_loss;
  const double w = 2.0 * std::numbers::pi * c.actuators[0].input.profile.frequency;
  const double P0 = c.actuators[0].input.profile.offset, A = c.actuators[0].input.profile.amplitude;
  for (std::size_t i = 0; i < r.t.size(); i += 10) {
    const double t = r.t[i];
    // y' = (K P - y)/tau, y(0) = 0, P = P0 + A sin(w t)
    const double step = K * P0 * (1.0 - std::exp(-t / tau));
    const double g = K / (1.0 + w * w * tau * tau);
    const double sine =
        A * g * (std::sin(w * t) - w * tau * std::cos(w * t) + w * tau * std::exp(-t / tau));
    const double expected = m.pretension + step + sine;
    EXPECT_NEAR(ColumnAt(tab, "F", i), expected, 1e-8 * std::abs(expected)) << "t = " << t;
  }
}

// transfer_function with numerator/denominator against its step response by partial fractions
// (computed here by hand, not by the state-space realisation the library uses):
//   G(s) = (0.3 s + 1.5) / (2 s^2 + 3 s + 1) = (0.3 s + 1.5) / (2 (s + 0.5)(s + 1)),
//   y(t)/U = G(0) + r1 e^{-t/2} + r2 e^{-t}, r1 = (0.3(-0.5) + 1.5) / (2 (-0.5)(0.5)) = -2.7,
//   r2 = (0.3(-1) + 1.5) / (2 (-1)(-0.5)) = 1.2, G(0) = 1.5 (and y(0) = 1.5 - 2.7 + 1.2 = 0).
TEST(TransferFunction, MatchesPartialFractionStepResponse) {
  Config c = PowerConfig(6.0, 1.2);
  c.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  c.actuators[0].muscle.numerator = {0.3, 1.5};
  c.actuators[0].muscle.denominator = {2.0, 3.0, 1.0};
  c.actuators[0].muscle.pretension = 0.2;
  c.simulation.output_dt = 1e-3;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double t = r.t[i];
    const double y = 1.2 * (1.5 - 2.7 * std::exp(-t / 2.0) + 1.2 * std::exp(-t));
    worst = std::max(worst, std::abs(ColumnAt(tab, "F", i) - (0.2 + y)));
  }
  EXPECT_LT(worst, 1e-8);
}

// A proper (not strictly proper) G(s) = (s + 2)/(s + 1) has a direct feedthrough: the force
// jumps by U at t = 0+, then y = U (2 - e^{-t}).
TEST(TransferFunction, ProperTransferFunctionHasFeedthrough) {
  Config c = PowerConfig(3.0, 0.5);
  c.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  c.actuators[0].muscle.numerator = {1.0, 2.0};
  c.actuators[0].muscle.denominator = {1.0, 1.0};
  c.actuators[0].muscle.pretension = 0.0;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  for (std::size_t i = 0; i < r.t.size(); i += 13)
    EXPECT_NEAR(ColumnAt(tab, "F", i), 0.5 * (2.0 - std::exp(-r.t[i])), 1e-8) << r.t[i];
}

// First-order K/(tau s + 1) with a dead time: F = F0 + K P (1 - exp(-(t - theta)/tau)), t > theta.
TEST(TransferFunction, FirstOrderWithDeadTime) {
  Config c = PowerConfig(10.0, 1.0);
  c.actuators[0].muscle.model = MuscleKind::kTransferFunction;
  c.actuators[0].muscle.gain = 1.3;
  c.actuators[0].muscle.time_constant = 2.5;
  c.actuators[0].muscle.dead_time = 0.75;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  for (std::size_t i = 0; i < r.t.size(); i += 7) {
    const double t = r.t[i];
    const double y = t <= 0.75 ? 0.0 : 1.3 * (1.0 - std::exp(-(t - 0.75) / 2.5));
    EXPECT_NEAR(ColumnAt(tab, "F", i), c.actuators[0].muscle.pretension + y, 1e-8) << "t = " << t;
  }
}

// Over a heating-cooling cycle with a moving finger:
//   electrical energy = heat lost + heat stored + active mechanical work (work coupling on),
//   tendon work = change of the finger's energy + joint damping losses,
// each side recomputed from the sampled columns by Simpson's rule; F s' = tau . q' everywhere.
TEST(Energy, BalancesOverHeatingCoolingCycle) {
  Config c = PowerConfig(20.0, 1.0);
  c.actuators[0].input.profile.t1 = 10.0;
  c.simulation.output_dt = 1e-3;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const std::size_t n = r.t.size() - 1;
  const double e_elec = ColumnAt(tab, "E_elec", n), e_loss = ColumnAt(tab, "E_loss", n),
               e_stored = ColumnAt(tab, "E_stored", n), w_active = ColumnAt(tab, "W_active", n);
  EXPECT_NEAR(e_elec, 10.0, 1e-9);  // 1 W for 10 s
  EXPECT_NEAR(e_elec, e_loss + e_stored + w_active, 1e-8 * e_elec);
  EXPECT_GT(std::abs(w_active), 1e-6);  // the finger moved: the work term is exercised
  const double w_tendon = ColumnAt(tab, "W_tendon", n);
  const double d_mech = ColumnAt(tab, "E_mech", n) - ColumnAt(tab, "E_mech", 0);
  EXPECT_NEAR(w_tendon, d_mech + ColumnAt(tab, "E_damp", n), 1e-8 * std::abs(w_tendon) + 1e-12);
  // Simpson's rule on the sampled heat loss lambda (T - T_amb)
  double loss = 0.0;
  const double h = c.simulation.output_dt;
  auto f = [&](std::size_t i) {
    return c.actuators[0].muscle.heat_loss *
           (ColumnAt(tab, "T", i) - c.actuators[0].muscle.ambient_temperature);
  };
  for (std::size_t i = 0; i + 2 <= n; i += 2) loss += h / 3.0 * (f(i) + 4 * f(i + 1) + f(i + 2));
  EXPECT_NEAR(loss, e_loss, 1e-6 * e_loss);
  // muscle power F s' equals tau . q'
  for (std::size_t i = 0; i <= n; i += 997) {
    const Eigen::Vector3d qd = r.x[i].segment<3>(3);
    const Eigen::Vector3d tau(ColumnAt(tab, "tau1", i), ColumnAt(tab, "tau2", i),
                              ColumnAt(tab, "tau3", i));
    const double sd = sys.finger().moment_arms().dot(qd);
    EXPECT_NEAR(ColumnAt(tab, "F", i) * sd, tau.dot(qd), 1e-15 + 1e-12 * std::abs(tau.dot(qd)));
  }
}

// Natural convection with n = 0 and no radiation is the linear law, bit for bit (a heating
// pulse on a moving finger, work coupling on).
TEST(NaturalConvection, ExponentZeroWithoutRadiationIsTheLinearLaw) {
  Config lin = PowerConfig(6.0, 1.0);
  lin.actuators[0].input.profile.t1 = 3.0;
  Config nat = lin;
  nat.actuators[0].muscle.convection = Convection::kNatural;
  nat.actuators[0].muscle.convection_exponent = 0.0;
  nat.actuators[0].muscle.radiation_coefficient = 0.0;
  ValidateConfig(nat, "natural");
  const FingerSystem sl(lin), sn(nat);
  const SimulationResult rl = Simulate(sl, lin), rn = Simulate(sn, nat);
  ASSERT_EQ(rl.t.size(), rn.t.size());
  for (std::size_t i = 0; i < rl.t.size(); ++i)
    ASSERT_TRUE((rl.x[i].array() == rn.x[i].array()).all()) << "t = " << rl.t[i];
}

// Natural convection and radiation: the cooling curve from 150 deg C (isometric, no power)
// against an independent RK4 integration of C T' = -Q(T) with a 1e-4 s step, and the energy
// balance E_elec = E_loss + E_stored + W_active over a heating-cooling cycle on a moving finger.
TEST(NaturalConvection, CoolingCurveMatchesAnIndependentIntegration) {
  for (Solver s : {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock}) {
    Config c = PowerConfig(20.0, 0.0);
    c.simulation.isometric = true;
    c.simulation.solver = s;
    MuscleParams& m = c.actuators[0].muscle;
    m.convection = Convection::kNatural;
    m.initial_temperature = 150.0;
    m.radiation_coefficient = 3.6e-11;  // 0.9 sigma A, A = 0.016 / 23 m^2
    ValidateConfig(c, "cooling");
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    // Q(T) written out again: lambda (dT / 50)^(1/4) dT + eps sigma A ((T + 273.15)^4 - 298.15^4)
    auto q = [&](double T) {
      const double d = T - 25.0;
      return 0.016 * std::pow(std::abs(d) / 50.0, 0.25) * d +
             3.6e-11 * (std::pow(T + 273.15, 4) - std::pow(298.15, 4));
    };
    auto f = [&](double T) { return -q(T) / 0.055; };
    double T = 150.0, t = 0.0, worst = 0.0;
    const double h = 1e-4;
    std::size_t k = 0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      while (r.t[i] - t > 0.5 * h) {
        const double k1 = f(T), k2 = f(T + 0.5 * h * k1), k3 = f(T + 0.5 * h * k2),
                     k4 = f(T + h * k3);
        T += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
        t = h * static_cast<double>(++k);
      }
      worst = std::max(worst, std::abs(r.x[i][idx::kMuscle] - T) / (T - 25.0));
    }
    EXPECT_LT(worst, s == Solver::kBdf ? 1e-6 : 1e-8) << "solver " << static_cast<int>(s);
    // it cooled, and more slowly near ambient than the linear law with lambda at dT_ref would
    EXPECT_LT(r.x.back()[idx::kMuscle], 40.0);
  }
}

TEST(NaturalConvection, EnergyBalancesOverHeatingCoolingCycle) {
  Config c = PowerConfig(20.0, 1.0);
  c.actuators[0].input.profile.t1 = 10.0;
  c.simulation.output_dt = 1e-3;
  c.actuators[0].muscle.convection = Convection::kNatural;
  c.actuators[0].muscle.radiation_coefficient = 3.6e-11;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const std::size_t n = r.t.size() - 1;
  const double e_elec = ColumnAt(tab, "E_elec", n), e_loss = ColumnAt(tab, "E_loss", n),
               e_stored = ColumnAt(tab, "E_stored", n), w_active = ColumnAt(tab, "W_active", n);
  EXPECT_NEAR(e_elec, 10.0, 1e-9);
  EXPECT_NEAR(e_elec, e_loss + e_stored + w_active, 1e-9 * e_elec);
  EXPECT_GT(std::abs(w_active), 1e-6);
}

// The fan: cooling from 100 deg C (isometric, no power) with the fan switched on at 2 s and off at
// 5 s is three exponentials, lambda, lambda_fan, lambda again, each from where the last ended;
// a fan that stays off is no fan, bit for bit.
TEST(Fan, SwitchesTheHeatLossAtItsTimes) {
  for (Solver s : {Solver::kRk45, Solver::kBdf, Solver::kRosenbrock}) {
    Config c = PowerConfig(8.0, 0.0);
    c.simulation.isometric = true;
    c.simulation.solver = s;
    c.actuators[0].muscle.initial_temperature = 100.0;
    c.actuators[0].muscle.heat_loss_fan = 0.05;
    c.actuators[0].input.fan = {{0.0, 0.0}, {2.0, 1.0}, {5.0, 0.0}};
    ValidateConfig(c, "fan");
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    const double C = 0.055, l = 0.016, lf = 0.05;
    const double d2 = 75.0 * std::exp(-2.0 * l / C), d5 = d2 * std::exp(-3.0 * lf / C);
    double worst = 0.0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      const double t = r.t[i];
      const double rise = t < 2.0   ? 75.0 * std::exp(-t * l / C)
                          : t < 5.0 ? d2 * std::exp(-(t - 2.0) * lf / C)
                                    : d5 * std::exp(-(t - 5.0) * l / C);
      worst = std::max(worst, std::abs(r.x[i][idx::kMuscle] - 25.0 - rise) / rise);
    }
    EXPECT_LT(worst, s == Solver::kBdf ? 1e-6 : 1e-8) << "solver " << static_cast<int>(s);
  }
  Config off = PowerConfig(4.0, 1.0);
  off.actuators[0].input.profile.t1 = 2.0;
  Config never = off;
  never.actuators[0].muscle.heat_loss_fan = 0.05;
  never.actuators[0].input.fan = {{0.0, 0.0}};
  const FingerSystem so(off), sn(never);
  const SimulationResult ro = Simulate(so, off), rn = Simulate(sn, never);
  ASSERT_EQ(ro.t.size(), rn.t.size());
  for (std::size_t i = 0; i < ro.t.size(); ++i)
    ASSERT_TRUE((ro.x[i].array() == rn.x[i].array()).all());
}

TEST(Fan, EnergyBalancesWithTheFanSwitching) {
  Config c = PowerConfig(20.0, 1.0);
  c.actuators[0].input.profile.t1 = 10.0;
  c.actuators[0].input.fan = {{4.0, 1.0}, {7.5, 0.0}, {12.0, 1.0}};
  c.actuators[0].muscle.heat_loss_fan = 0.05;
  c.actuators[0].muscle.convection = Convection::kNatural;
  c.actuators[0].muscle.radiation_coefficient = 3.6e-11;
  c.simulation.output_dt = 1e-3;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  const std::size_t n = r.t.size() - 1;
  const double e_elec = ColumnAt(tab, "E_elec", n), e_loss = ColumnAt(tab, "E_loss", n),
               e_stored = ColumnAt(tab, "E_stored", n), w_active = ColumnAt(tab, "W_active", n);
  EXPECT_NEAR(e_elec, 10.0, 1e-9);
  EXPECT_NEAR(e_elec, e_loss + e_stored + w_active, 1e-9 * e_elec);
}

// A tendon never pushes: a prescribed temperature that falls faster than the finger can
// follow makes the force law negative; F stays >= 0 and the slack column says so.
TEST(Tendon, SlackNeverPushes) {
  Config c = testing::ReferenceConfig(3.0);
  c.actuators[0].input.quantity = Quantity::kTemperature;
  c.actuators[0].input.profile.kind = ProfileKind::kTable;
  c.actuators[0].input.profile.points = {{0.0, 25.0}, {0.5, 150.0}, {1.0, 150.0}, {1.05, 25.0}};
  c.actuators[0].muscle.model = MuscleKind::kThermal;
  c.actuators[0].muscle.pretension = 0.0;
  c.simulation.output_dt = 1e-3;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  std::size_t slack = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    EXPECT_GE(ColumnAt(tab, "F", i), 0.0);
    for (const char* t : {"tau1", "tau2", "tau3"}) EXPECT_GE(ColumnAt(tab, t, i), 0.0);
    const Signals sg = sys.Evaluate(r.t[i], r.x[i]);
    EXPECT_EQ(ColumnAt(tab, "slack", i) == 1.0, sg.actuators[0].force_raw <= 0.0);
    if (ColumnAt(tab, "slack", i) == 1.0 && r.t[i] > 1.0) ++slack;
  }
  EXPECT_GT(slack, 10u);  // the cooled muscle went slack while the flexed finger returned
}

// Temperature limit: the warning's time equals the analytic crossing time of the step response
// t* = -tau ln(1 - (T_max - T_amb) lambda / P), to the output interval.
TEST(Thermal, TemperatureLimitReportedAtTheRightTime) {
  Config c = PowerConfig(10.0, 2.0);
  c.actuators[0].muscle.max_temperature = 100.0;
  c.simulation.isometric = true;
  c.simulation.output_dt = 1e-3;
  const auto& m = c.actuators[0].muscle;
  const double t_star =
      -m.heat_capacity / m.heat_loss *
      std::log(1.0 - (m.max_temperature - m.ambient_temperature) * m.heat_loss / 2.0);
  const SimulationResult r = Simulate(FingerSystem(c), c);
  ASSERT_EQ(r.warnings.size(), 1u);
  const auto pos = r.warnings[0].find("t = ");
  ASSERT_NE(pos, std::string::npos);
  const double t_reported = std::stod(r.warnings[0].substr(pos + 4));
  EXPECT_NEAR(t_reported, t_star, 1e-3) << r.warnings[0];
  EXPECT_FALSE(r.stopped_early);
  // with stop_at_max_temperature the run ends at the first sample past the limit
  c.actuators[0].muscle.stop_at_max_temperature = true;
  const SimulationResult rs = Simulate(FingerSystem(c), c);
  EXPECT_TRUE(rs.stopped_early);
  EXPECT_NEAR(rs.t.back(), t_star, 1.5e-3);
  // with every solver: the stopped run is the full run's samples up to and including the first
  // one past the limit, bit for bit (the samples are recorded a step's worth at a time)
  for (Solver solver : {Solver::kRk45, Solver::kRk4, Solver::kBdf, Solver::kRosenbrock}) {
    c.simulation.solver = solver;
    c.actuators[0].muscle.stop_at_max_temperature = false;
    const SimulationResult full = Simulate(FingerSystem(c), c);
    c.actuators[0].muscle.stop_at_max_temperature = true;
    const SimulationResult stopped = Simulate(FingerSystem(c), c);
    const int name = static_cast<int>(solver);
    ASSERT_TRUE(stopped.stopped_early) << name;
    ASSERT_EQ(stopped.t.size(), stopped.x.size()) << name;
    ASSERT_GE(stopped.t.size(), 2u) << name;
    ASSERT_LT(stopped.t.size(), full.t.size()) << name;
    for (std::size_t k = 0; k < stopped.t.size(); ++k) {
      ASSERT_EQ(stopped.t[k], full.t[k]) << name << " " << k;
      ASSERT_TRUE(stopped.x[k] == full.x[k]) << name << " " << k;
    }
    const std::size_t last = stopped.t.size() - 1;
    EXPECT_GT(stopped.x[last][idx::kMuscle], m.max_temperature) << name;
    EXPECT_LE(stopped.x[last - 1][idx::kMuscle], m.max_temperature) << name;
  }
}

// A temperature beyond any fibre material (1000 deg C) stops the run whatever
// stop_at_max_temperature says (issue 26: a run reached 1.6e6 deg C and exited 0), at the first
// sample past it, with the crossing time of the step response t* = -tau ln(1 - (1000 - T_amb)
// lambda / P); a max_temperature above 1000 moves that limit (1e300: none).
TEST(Thermal, ATemperatureBeyondAnyMaterialStopsTheRun) {
  Config c = PowerConfig(2.0, 100.0);
  c.simulation.isometric = true;
  c.simulation.output_dt = 1e-3;
  ASSERT_FALSE(c.actuators[0].muscle.stop_at_max_temperature);
  const auto& m = c.actuators[0].muscle;
  const double tau = m.heat_capacity / m.heat_loss;
  const double t_star =
      -tau * std::log(1.0 - (kBeyondAnyMaterial - m.ambient_temperature) * m.heat_loss / 100.0);
  const SimulationResult r = Simulate(FingerSystem(c), c);
  ASSERT_TRUE(r.stopped_early);
  EXPECT_NEAR(r.t.back(), t_star, 1.5e-3);
  EXPECT_GT(r.x.back()[idx::kMuscle], kBeyondAnyMaterial);
  EXPECT_LE(r.x[r.x.size() - 2][idx::kMuscle], kBeyondAnyMaterial);
  const auto pos = r.stop_reason.find("muscle temperature passed 1000 deg C at t = ");
  ASSERT_EQ(pos, 0u) << r.stop_reason;
  EXPECT_NEAR(std::stod(r.stop_reason.substr(44)), t_star, 1e-3) << r.stop_reason;
  EXPECT_NE(r.stop_reason.find("muscle.max_temperature above 1000 deg C moves this limit"),
            std::string::npos);
  // asked for no limit: the whole run
  c.actuators[0].muscle.max_temperature = 1e300;
  const SimulationResult all = Simulate(FingerSystem(c), c);
  EXPECT_FALSE(all.stopped_early) << all.stop_reason;
  EXPECT_EQ(all.t.back(), 2.0);
  EXPECT_GT(all.x.back()[idx::kMuscle], 2000.0);
  // the command: exit code 3 saying when and why, the CSV up to there written
  const auto dir = testing::TempDir("beyond_materials");
  testing::WriteFile(dir / "hot.toml",
                     "[muscle]\nmodel = \"thermal\"\n[input]\nquantity = \"power\"\ntype = "
                     "\"constant\"\nvalue = 100.0\n[simulation]\nisometric = true\nduration = "
                     "2\noutput_dt = 0.001\n");
  const auto cli = testing::RunCli("simulate hot.toml -o hot.csv", dir);
  EXPECT_EQ(cli.exit_code, 3) << cli.err;
  EXPECT_NE(cli.err.find("error: hot.toml: run stopped: muscle temperature passed 1000 deg C at "
                         "t = 0.58"),
            std::string::npos)
      << cli.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "hot.csv"));
}

// Voltage drive: P = V^2 / R(T), R = R0 (1 + alpha_R (T - T0)).
TEST(Electric, VoltageUsesTemperatureDependentResistance) {
  Config c = PowerConfig(5.0, 0.0);
  c.actuators[0].input.quantity = Quantity::kVoltage;
  c.actuators[0].input.profile.kind = ProfileKind::kConstant;
  c.actuators[0].input.profile.value = 5.0;
  c.actuators[0].muscle.resistance = 20.0;
  c.actuators[0].muscle.resistance_tempco = 3.8e-3;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table tab = MakeTable(sys, r);
  for (std::size_t i = 0; i < r.t.size(); i += 50) {
    const double T = ColumnAt(tab, "T", i);
    const double R = 20.0 * (1.0 + 3.8e-3 * (T - 25.0));
    EXPECT_NEAR(ColumnAt(tab, "R", i), R, 1e-12 * R);
    EXPECT_NEAR(ColumnAt(tab, "P", i), 25.0 / R, 1e-12);
  }
  EXPECT_GT(ColumnAt(tab, "T", r.t.size() - 1), 40.0);
}

// The stiff solver and Dormand-Prince agree on the coupled power-input simulation.
TEST(Solvers, BdfAgreesOnCoupledSystem) {
  Config c = PowerConfig(12.0, 1.0);
  c.actuators[0].input.profile.t1 = 6.0;
  c.simulation.rtol = 1e-10;
  c.simulation.atol = 1e-12;
  c.simulation.output_dt = 0.1;
  const SimulationResult a = Simulate(FingerSystem(c), c);
  c.simulation.solver = Solver::kBdf;
  const SimulationResult b = Simulate(FingerSystem(c), c);
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    EXPECT_LT((a.x[i].head<6>() - b.x[i].head<6>()).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_NEAR(a.x[i][idx::kMuscle], b.x[i][idx::kMuscle], 1e-6);
  }
}

}  // namespace
}  // namespace tcpfinger
