#pragma once
/// @file muscle.hpp
/// Parameters of the TCP muscle between the electrical input and the tendon
/// (docs/parameters.md, "The muscle"; docs/muscle.md has every value's source).
/// SI units, except temperatures in deg C.

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace tcpfinger {

enum class MuscleKind {
  kNone,              ///< no muscle: the tendon force is the input (force input simulation, FIS)
  kThermal,           ///< lumped electro-thermo-mechanical model (Yip & Niemeyer 2015/2017)
  kTransferFunction,  ///< linear transfer function from power to force (journal paper's form)
};

/// How a thermal muscle is described (docs/muscle.md).
enum class MuscleParameters {
  kLumped,    ///< C_th, lambda, k, c and R0 given directly
  kGeometry,  ///< the muscle as built: its dimensions and materials; the lumped values are derived
};

/// The thermal muscle's heat loss to the air (docs/muscle.md, "Heat loss").
enum class Convection {
  kLinear,   ///< lambda (T - T_amb)
  kNatural,  ///< natural convection, h ~ dT^n, plus radiation eps sigma A (T^4 - T_amb^4)
};

/// A value not given in the config (a NaN): a key whose default is derived, or a required key.
inline constexpr double kNotGiven = std::numeric_limits<double>::quiet_NaN();

struct MuscleParams {
  MuscleKind model = MuscleKind::kNone;
  MuscleParameters parameters = MuscleParameters::kLumped;  ///< thermal: lumped or geometry
  // thermal
  double heat_capacity = 0.055;       ///< C_th, J/K (derived from Sun & Zhao 2022, 175 mm thread)
  double heat_loss = 0.016;           ///< lambda, W/K (derived, same source)
  double ambient_temperature = 25.0;  ///< T_amb, deg C (est: lab air)
  double initial_temperature = 25.0;  ///< T(0), deg C (default: ambient)
  // heat loss Q(T): linear lambda dT, or natural lambda (|dT| / dT_ref)^n dT + eps sigma A (T^4 -
  // T_amb^4)
  Convection convection = Convection::kLinear;
  double convection_exponent = 0.25;        ///< n of h ~ dT^n (laminar natural convection)
  double convection_reference_rise = 50.0;  ///< dT_ref, K: the rise at which heat_loss (or h) holds
  double radiation_coefficient = 0.0;       ///< eps sigma A, W/K^4 (lumped, natural convection)
  double emissivity = 0.9;                  ///< eps of the fibre's surface (geometry, natural)
  // with the fan on (input.fan): forced convection, Q = lambda_fan dT (+ radiation)
  double heat_loss_fan = kNotGiven;              ///< lambda_fan, W/K (lumped; required with a fan)
  double heat_transfer_coefficient_fan = 300.0;  ///< h_fan, W/(m^2 K) (geometry; derived, see docs)
  // mechanical: F = pretension - k s - b s' + c (T - T_amb), tension only
  double stiffness = 150.0;           ///< k, N/m (est)
  double damping = 0.5;               ///< b, N s/m (est)
  double thermal_coefficient = 0.02;  ///< c, N/K (est: 1.25 N/W with lambda above)
  double pretension = 0.5;            ///< tendon force at q = 0 and T_amb, N (est)
  bool work_coupling = true;  ///< draw the active work c (T - T_amb) s' from the heat balance
  // electrical
  double resistance = 25.0;             ///< R0 at reference_temperature, ohm (est)
  double resistance_tempco = 0.0;       ///< alpha_R, 1/K (est: identify; bulk silver 3.8e-3)
  double reference_temperature = 25.0;  ///< T0 of R(T) = R0 (1 + alpha_R (T - T0)), deg C
  // geometry (parameters = "geometry"): the muscle as built (model/muscle_geometry.hpp derives
  // C_th, lambda, R0, k and c from it; docs/muscle.md has each formula and source)
  double length = kNotGiven;          ///< L, coiled muscle length at rest, m (required)
  double fiber_diameter = kNotGiven;  ///< d, m (required)
  double coil_diameter = kNotGiven;   ///< D, mean coil diameter, m (required)
  double turns = kNotGiven;           ///< N, number of coils (or coil_pitch)
  double coil_pitch = kNotGiven;      ///< p, m (or turns)
  double fiber_length = kNotGiven;    ///< L_f, the precursor fibre's length, m (NaN: from the coil)
  double density = 1127.0;            ///< rho, kg/m^3 (Sun & Zhao 2022)
  double specific_heat = 2000.0;      ///< c_p, J/(kg K) (Sun & Zhao 2022)
  double shear_modulus = 1.0e9;       ///< G of the fibre, Pa (est: identify)
  double heat_transfer_coefficient = 23.0;   ///< h, W/(m^2 K), still air (Sun & Zhao 2022)
  double resistance_per_length = kNotGiven;  ///< r', ohm per m of fibre (voltage, current inputs)
  double thermal_strain = kNotGiven;         ///< eps_T, free contraction per kelvin, 1/K (required)
  /// or the free strain as measured: [[T (deg C), strain (1)], ...], T strictly increasing,
  /// piecewise linear, held beyond the ends (replaces thermal_strain when not empty)
  std::vector<Eigen::Vector2d> thermal_strain_table;
  // safety
  double max_temperature = 150.0;        ///< deg C (est: nylon 6,6 degrades above 150-180 C)
  bool stop_at_max_temperature = false;  ///< stop the run (error) instead of warning
  // transfer function F = pretension + G(s) P, G = K e^{-theta s} / (tau s + 1) or num/den
  double gain = 1.25;             ///< K, N/W (default c/lambda)
  double time_constant = 3.4;     ///< tau, s (default C_th/lambda, rounded)
  double dead_time = 0.0;         ///< theta, s
  std::vector<double> numerator;  ///< b_0..b_m, highest power of s first (overrides K, tau)
  std::vector<double>
      denominator;  ///< a_0..a_n, highest power of s first, n <= 4, m < n... or m <= n
};

}  // namespace tcpfinger
