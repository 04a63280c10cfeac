#pragma once
/// @file finger.hpp
/// Immutable description of the planar three-link finger and its tendon (seed paper, A1).
/// SI units and radians throughout. Defaults are the reference finger of docs/parameters.md
/// (engineering estimates, marked "est" there), except the tendon offset e = 4.5 mm,
/// which is from the seed paper.

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

namespace tcpfinger {

/// Which equations of motion to integrate.
enum class ModelKind {
  kFull,   ///< D(q) q'' + C(q,q') q' + phi(q) + c_d q' = tau (all terms, the default)
  kPaper,  ///< the seed's Simulink model: diag(D(q)) q'' + phi(q) + c_d q' = tau
};

/// How a joint limit holds (docs/equations.md, "Joint limits").
enum class StopKind {
  kHard,       ///< exact: an impact (restitution) and the locked, constrained dynamics
  kCompliant,  ///< a one-sided spring-damper beyond the limit (MuJoCo-like soft limits)
};

/// Link, spring and damper parameters. Index 0 is the proximal link / MCP joint.
struct FingerParams {
  ModelKind model = ModelKind::kFull;
  Eigen::Vector3d lengths{0.045, 0.025, 0.020};  ///< l1..l3, m (est)
  Eigen::Vector3d com{0.0225, 0.0125, 0.010};    ///< lc1..lc3 from the proximal joint, m (est: l/2)
  Eigen::Vector3d masses{0.006, 0.003, 0.002};   ///< m1..m3, kg (est)
  Eigen::Vector3d inertias{1.0125e-6, 1.5625e-7,
                           6.6667e-8};            ///< I1..I3 about the COM, kg m^2 (est: m l^2/12)
  Eigen::Vector3d stiffness{0.01, 0.006, 0.004};  ///< kt1..kt3, N m/rad (est)
  Eigen::Vector3d damping{5e-4, 3e-4, 2e-4};      ///< c_d per joint, N m s/rad (est)
  Eigen::Vector3d rest_angles{0.0, 0.0, 0.0};     ///< spring neutral angles, rad (seed: 0)
  Eigen::Vector2d gravity{0.0, -9.81};  ///< gravity in the finger's plane, m/s^2 (seed: -y)
  /// [lo, hi] of each joint, rad (q1 absolute, q2 and q3 relative); empty: no limits
  std::vector<Eigen::Vector2d> joint_limits;
  StopKind stop = StopKind::kHard;
  double restitution =
      0.0;  ///< hard stops: e in dq+ = dq- - (1 + e) D^-1 J^T (J D^-1 J^T)^-1 J dq-
  double stop_stiffness = 10.0;  ///< compliant stops, N m/rad (est)
  double stop_damping = 1e-3;    ///< compliant stops, N m s/rad (est)
  bool has_limits() const { return !joint_limits.empty(); }
};

/// Tendon routing: tau = F r with the moment arms r = e [alpha, beta, gamma] (seed eq. 4), or
/// r given directly (signed: positive flexes) for an actuator of several (docs/actuators.md).
struct TendonParams {
  double offset = 0.0045;                           ///< e, m (seed)
  Eigen::Vector3d torque_fractions{1.0, 1.0, 1.0};  ///< alpha, beta, gamma (est)
  /// r, m, signed (positive flexes); NaN (the default): e [alpha, beta, gamma]
  Eigen::Vector3d moment_arms{std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::quiet_NaN()};
  bool has_moment_arms() const { return !std::isnan(moment_arms[0]); }
  /// The moment arms r: tau = F r, s = r . q.
  Eigen::Vector3d arms() const {
    return has_moment_arms() ? moment_arms : Eigen::Vector3d(offset * torque_fractions);
  }
};

}  // namespace tcpfinger
