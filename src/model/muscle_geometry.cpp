// A thermal muscle's lumped values from its geometry (model/muscle_geometry.hpp,
// docs/muscle.md "A muscle described by its geometry").
#include "tcpfinger/model/muscle_geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tcpfinger/io/csv.hpp"

namespace tcpfinger {

double PiecewiseLinear(const std::vector<Eigen::Vector2d>& points, double x, double* slope) {
  if (slope) *slope = 0.0;
  if (std::isnan(x)) {  // a blown-up trial state: NaN out, no out-of-range read
    if (slope) *slope = x;
    return x;
  }
  if (x < points.front()[0]) return points.front()[1];
  if (x >= points.back()[0]) return points.back()[1];
  // the segment [x_i, x_{i+1}) holding x
  const auto it = std::upper_bound(points.begin(), points.end(), x,
                                   [](double v, const Eigen::Vector2d& p) { return v < p[0]; });
  const Eigen::Vector2d& b = *it;
  const Eigen::Vector2d& a = *(it - 1);
  const double k = (b[1] - a[1]) / (b[0] - a[0]);
  if (slope) *slope = k;
  return a[1] + k * (x - a[0]);
}

DerivedMuscle CalcDerivedMuscle(const MuscleParams& m) {
  DerivedMuscle d;
  if (m.parameters == MuscleParameters::kLumped) {
    d.heat_capacity = m.heat_capacity;
    d.heat_loss = m.heat_loss;
    d.radiation_coefficient = m.convection == Convection::kNatural ? m.radiation_coefficient : 0.0;
    d.heat_loss_fan = m.heat_loss_fan;
    d.resistance = m.resistance;
    d.stiffness = m.stiffness;
    d.thermal_coefficient = m.thermal_coefficient;
    d.time_constant = m.heat_capacity / m.heat_loss;
    return d;
  }
  constexpr double pi = std::numbers::pi;
  const double D = m.coil_diameter, fd = m.fiber_diameter;
  d.from_geometry = true;
  // the coil: N turns of pitch p over the length L
  d.turns = std::isfinite(m.turns) ? m.turns : m.length / m.coil_pitch;
  d.coil_pitch = m.length / d.turns;
  // the fibre: a helix of N turns, or as measured before coiling
  d.fiber_length_from_coil = !std::isfinite(m.fiber_length);
  d.fiber_length =
      d.fiber_length_from_coil ? d.turns * std::hypot(pi * D, d.coil_pitch) : m.fiber_length;
  d.area = pi * fd * d.fiber_length;
  d.mass = m.density * (pi * fd * fd / 4.0) * d.fiber_length;
  // the lumped values
  d.heat_capacity = d.mass * m.specific_heat;
  d.heat_loss = m.heat_transfer_coefficient * d.area;
  d.heat_loss_fan = m.heat_transfer_coefficient_fan * d.area;
  d.radiation_coefficient =
      m.convection == Convection::kNatural ? m.emissivity * kStefanBoltzmann * d.area : 0.0;
  d.resistance = m.resistance_per_length * d.fiber_length;
  d.stiffness = m.shear_modulus * std::pow(fd, 4) / (8.0 * D * D * D * d.turns);
  if (m.thermal_strain_table.empty()) {
    d.thermal_coefficient = d.stiffness * m.length * m.thermal_strain;
  } else {
    // G(T) = k L (strain(T) - strain(T_amb)): no thermal force at ambient, as for c dT
    const double kl = d.stiffness * m.length;
    const double at_ambient = PiecewiseLinear(m.thermal_strain_table, m.ambient_temperature);
    for (const Eigen::Vector2d& p : m.thermal_strain_table)
      d.thermal_force.emplace_back(p[0], kl * (p[1] - at_ambient));
    const Eigen::Vector2d& last = d.thermal_force.back();
    d.thermal_coefficient = last[0] > m.ambient_temperature
                                ? last[1] / (last[0] - m.ambient_temperature) + 0.0  // not -0
                                : 0.0;
  }
  d.time_constant = d.heat_capacity / d.heat_loss;
  return d;
}

MuscleParams LumpedMuscle(const MuscleParams& m) {
  if (m.parameters == MuscleParameters::kLumped) return m;
  const DerivedMuscle d = CalcDerivedMuscle(m);
  MuscleParams l = m;
  l.parameters = MuscleParameters::kLumped;
  l.heat_capacity = d.heat_capacity;
  l.heat_loss = d.heat_loss;
  l.radiation_coefficient = d.radiation_coefficient;
  l.heat_loss_fan = d.heat_loss_fan;
  if (std::isfinite(d.resistance)) l.resistance = d.resistance;
  l.stiffness = d.stiffness;
  l.thermal_coefficient = d.thermal_coefficient;
  return l;
}

std::string DescribeDerivedMuscle(const MuscleParams& m, const std::string& prefix) {
  const DerivedMuscle d = CalcDerivedMuscle(m);
  const bool geo = d.from_geometry;
  std::string s;
  auto line = [&](const char* what, double v, const char* unit, const char* how) {
    s += fmt::format("{}{:<24} {:>22} {:<7} {}\n", prefix, what, FormatNumber(v), unit, how);
  };
  if (geo) {
    line("turns N", d.turns, "-", std::isfinite(m.turns) ? "given" : "length / coil_pitch");
    line("coil pitch p", d.coil_pitch, "m", "length / N");
    line("fibre length L_f", d.fiber_length, "m",
         d.fiber_length_from_coil ? "N sqrt((pi D)^2 + p^2)" : "given");
    line("fibre surface A", d.area, "m^2", "pi d L_f");
    line("fibre mass m", d.mass, "kg", "density pi d^2 / 4 L_f");
  }
  line("heat capacity C_th", d.heat_capacity, "J/K", geo ? "m specific_heat" : "given");
  const bool natural = m.convection == Convection::kNatural;
  line(natural ? "heat loss at dT_ref" : "heat loss lambda", d.heat_loss, "W/K",
       geo ? "h A" : "given");
  if (std::isfinite(d.heat_loss_fan))
    line("heat loss, fan on", d.heat_loss_fan, "W/K", geo ? "h_fan A" : "given");
  if (natural)
    line("radiation eps sigma A", d.radiation_coefficient, "W/K^4",
         geo ? "emissivity sigma A" : "given");
  if (std::isfinite(d.resistance))
    line("resistance R0", d.resistance, "ohm", geo ? "resistance_per_length L_f" : "given");
  line("stiffness k", d.stiffness, "N/m", geo ? "G d^4 / (8 D^3 N)" : "given");
  if (d.thermal_force.empty()) {
    line("thermal coefficient c", d.thermal_coefficient, "N/K",
         geo ? "k length thermal_strain" : "given");
  } else {
    for (const Eigen::Vector2d& p : d.thermal_force)
      line(fmt::format("thermal force at {} C", FormatNumber(p[0])).c_str(), p[1], "N",
           "k length (strain(T) - strain(T_amb))");
    line("mean thermal coefficient", d.thermal_coefficient, "N/K", "secant to the table's last T");
  }
  const char* at_ref = natural ? "C_th / lambda (convection alone, at dT_ref)" : "C_th / lambda";
  line("time constant", d.time_constant, "s", at_ref);
  if (std::isfinite(d.heat_loss_fan))
    line("time constant, fan on", d.heat_capacity / d.heat_loss_fan, "s", "C_th / lambda_fan");
  line("steady rise per watt", 1.0 / d.heat_loss, "K/W",
       natural ? "1 / lambda (convection alone, at dT_ref)" : "1 / lambda");
  if (d.thermal_force.empty())
    line("steady force per watt", d.thermal_coefficient / d.heat_loss, "N/W",
         natural ? "c / lambda (at dT_ref)" : "c / lambda");
  return s;
}

}  // namespace tcpfinger
