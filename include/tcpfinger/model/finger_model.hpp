#pragma once
/// @file finger_model.hpp
/// The finger model: an immutable value built once from validated parameters, holding the
/// constants that the kinematics and dynamics functions need. Nothing here changes during a run;
/// one FingerModel can be shared by any number of threads.

#include <Eigen/Core>

#include "tcpfinger/params/finger.hpp"

namespace tcpfinger {

/// Constants of the closed-form dynamics, derived from FingerParams.
///
/// With absolute link angles th = T q (th1 = q1, th2 = q1+q2, th3 = q1+q2+q3) the kinetic energy
/// is K = 1/2 th'^T M(th) th' with
///   M_ii = a_ii (constant),  M_ij = a_ij cos(th_j - th_i)  (i != j),
///   a11 = m1 lc1^2 + (m2+m3) l1^2 + I1,  a22 = m2 lc2^2 + m3 l2^2 + I2,  a33 = m3 lc3^2 + I3,
///   a12 = (m2 lc2 + m3 l2) l1,  a13 = m3 lc3 l1,  a23 = m3 lc3 l2,
/// and the gravity potential is P_g = -sum_i w_i g . u(th_i) with u(th) = (cos th, sin th),
///   w1 = m1 lc1 + (m2+m3) l1,  w2 = m2 lc2 + m3 l2,  w3 = m3 lc3.
/// See docs/equations.md for the derivation.
class FingerModel {
 public:
  FingerModel() : FingerModel(FingerParams{}, TendonParams{}) {}
  /// Parameters must already be validated (params::Validate); only asserted here.
  FingerModel(const FingerParams& finger, const TendonParams& tendon);

  const FingerParams& params() const { return finger_; }
  const TendonParams& tendon() const { return tendon_; }
  ModelKind kind() const { return finger_.model; }

  double a11() const { return a11_; }
  double a22() const { return a22_; }
  double a33() const { return a33_; }
  double a12() const { return a12_; }
  double a13() const { return a13_; }
  double a23() const { return a23_; }
  /// Gravity weights w_i, kg m.
  const Eigen::Vector3d& gravity_weights() const { return w_; }
  /// Tendon moment arms r = e [alpha, beta, gamma], m: tau = F r and s = r . q.
  const Eigen::Vector3d& moment_arms() const { return r_; }

 private:
  FingerParams finger_;
  TendonParams tendon_;
  double a11_, a22_, a33_, a12_, a13_, a23_;
  Eigen::Vector3d w_;
  Eigen::Vector3d r_;
};

}  // namespace tcpfinger
