#pragma once
// Shared helpers for the model tests (test_kinematics.cpp, test_dynamics.cpp, test_rnea.cpp,
// test_mujoco.cpp): the reference and a skewed finger, random vectors, a number format.
#include <Eigen/Core>
#include <cstdio>
#include <random>
#include <string>

#include "tcpfinger/model/finger_model.hpp"
#include "test_support.hpp"

namespace tcpfinger::testing {

/// A number for RecordProperty (std::to_string would print 1e-14 as 0.000000).
inline std::string Sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// The reference finger (ReferenceConfig) as a model.
inline FingerModel ReferenceFinger() {
  const Config c = ReferenceConfig();
  return FingerModel(c.finger, c.actuators[0].tendon);
}

/// Unequal links with lc != l/2 (the other parameters at their defaults), so that l/lc mix-ups
/// and index slips show in the kinematics.
inline FingerParams SkewedGeometry() {
  FingerParams f;
  f.lengths = {0.05, 0.03, 0.018};
  f.com = {0.021, 0.017, 0.0065};
  f.masses = {0.0072, 0.0031, 0.0014};
  f.inertias = {1.9e-6, 2.6e-7, 5.1e-8};
  return f;
}

/// SkewedGeometry with spring rest angles and tilted gravity: every parameter enters with its
/// own value, so slips between them show.
inline FingerParams SkewedParams(ModelKind kind = ModelKind::kFull) {
  FingerParams f = SkewedGeometry();
  f.model = kind;
  f.stiffness = {0.012, 0.007, 0.0035};
  f.damping = {6e-4, 2.5e-4, 1.5e-4};
  f.rest_angles = {0.2, -0.1, 0.35};
  f.gravity = {1.3, -9.1};
  return f;
}

/// A tendon with unequal torque shares.
inline TendonParams SkewedTendon() {
  TendonParams t;
  t.offset = 0.0045;
  t.torque_fractions = {1.0, 0.8, 0.6};
  return t;
}

/// Three independent uniform samples from [lo, hi).
inline Eigen::Vector3d Uniform3(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return {u(rng), u(rng), u(rng)};
}

}  // namespace tcpfinger::testing
