#pragma once
/// @file muscle_geometry.hpp
/// A thermal muscle described by what a user can measure (muscle.parameters = "geometry"): its
/// dimensions as built, its material and the air around it. From them come the lumped values
/// the thermal model runs on (docs/muscle.md, "A muscle described by its geometry", gives each
/// formula and its source):
///   turns N = L / p (or given), pitch p = L / N
///   fibre length L_f = N sqrt((pi D)^2 + p^2)   (a helix; or `fiber_length`)
///   surface A = pi d L_f,  mass m = rho (pi d^2 / 4) L_f
///   C_th = m c_p,  lambda = h A,  lambda_fan = h_fan A,  R0 = r' L_f,  eps sigma A (natural
///   convection's radiation) k = G d^4 / (8 D^3 N)                        (close-coiled helical
///   spring) c = k L eps_T                                (free contraction eps_T L per kelvin)
/// A muscle given by geometry and the same muscle given by these lumped values run
/// bit-identically (the model runs on LumpedMuscle's values).

#include <string>
#include <vector>

#include "tcpfinger/params/muscle.hpp"

namespace tcpfinger {

/// Stefan-Boltzmann constant sigma, W/(m^2 K^4) (CODATA 2018; exact in the SI since 2019).
inline constexpr double kStefanBoltzmann = 5.670374419e-8;
/// 0 deg C in kelvin.
inline constexpr double kZeroCelsius = 273.15;

/// The values a thermal muscle runs on, and for a geometry the intermediate quantities.
struct DerivedMuscle {
  bool from_geometry = false;
  // geometry (from_geometry only)
  double turns = kNotGiven;             ///< N
  double coil_pitch = kNotGiven;        ///< p, m
  double fiber_length = kNotGiven;      ///< L_f, m
  bool fiber_length_from_coil = false;  ///< L_f = N sqrt((pi D)^2 + p^2), not given
  double area = kNotGiven;              ///< A, m^2
  double mass = kNotGiven;              ///< m, kg
  // the lumped values
  double heat_capacity = 0.0;          ///< C_th, J/K
  double heat_loss = 0.0;              ///< lambda, W/K (natural convection: at the reference rise)
  double radiation_coefficient = 0.0;  ///< eps sigma A, W/K^4 (natural convection; else 0)
  double heat_loss_fan = kNotGiven;    ///< lambda_fan, W/K (NaN: a lumped muscle without it)
  double resistance = kNotGiven;       ///< R0, ohm (NaN: a geometry without resistance_per_length)
  double stiffness = 0.0;              ///< k, N/m
  double thermal_coefficient = 0.0;    ///< c, N/K (a strain table: its secant, below)
  double time_constant = 0.0;          ///< C_th / lambda, s
  /// with a thermal_strain table: the force law's thermal term G(T) = k length (strain(T) -
  /// strain(T_amb)) at the table's temperatures, [[T (deg C), G (N)], ...] (else empty: G = c dT);
  /// thermal_coefficient is then the secant G(T_last) / (T_last - T_amb)
  std::vector<Eigen::Vector2d> thermal_force;
};

/// y(x) through piecewise-linear `points` (x strictly increasing), held constant beyond the
/// ends; `slope` receives dy/dx there (the segment to the right at a point, 0 beyond the ends).
double PiecewiseLinear(const std::vector<Eigen::Vector2d>& points, double x,
                       double* slope = nullptr);

/// The lumped values of a valid thermal muscle (`m.parameters` either way).
DerivedMuscle CalcDerivedMuscle(const MuscleParams& m);

/// `m` as lumped values (parameters = "lumped") with the same physics: for a geometry, the
/// derived C_th, lambda, eps sigma A, R0, k and c in place of the dimensions (R0 unchanged when the
/// geometry has no resistance_per_length). A lumped `m` is returned as is.
MuscleParams LumpedMuscle(const MuscleParams& m);

/// The derived values as text, one line each with its unit and formula (`tcpfinger muscle`,
/// the run record's comments); `prefix` starts each line.
std::string DescribeDerivedMuscle(const MuscleParams& m, const std::string& prefix);

}  // namespace tcpfinger
