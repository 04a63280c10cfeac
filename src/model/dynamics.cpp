#include "tcpfinger/model/dynamics.hpp"

#include <cmath>

namespace tcpfinger {

namespace {

// T^T v for the map th = T q (T lower triangular ones): generalised forces in joint coordinates.
inline Eigen::Vector3d JointFromLink(const Eigen::Vector3d& v) {
  return {v[0] + v[1] + v[2], v[1] + v[2], v[2]};
}

}  // namespace

Eigen::Matrix3d CalcMassMatrix(const FingerModel& model, const Eigen::Vector3d& q) {
  // M in absolute link angles: off-diagonals depend on the relative angles only
  const double m12 = model.a12() * std::cos(q[1]);
  const double m13 = model.a13() * std::cos(q[1] + q[2]);
  const double m23 = model.a23() * std::cos(q[2]);
  const double m11 = model.a11(), m22 = model.a22(), m33 = model.a33();
  // D = T^T M T
  Eigen::Matrix3d D;
  D(2, 2) = m33;
  D(1, 2) = m23 + m33;
  D(0, 2) = m13 + m23 + m33;
  D(1, 1) = m22 + 2.0 * m23 + m33;
  D(0, 1) = m12 + m13 + m22 + 2.0 * m23 + m33;
  D(0, 0) = m11 + m22 + m33 + 2.0 * (m12 + m13 + m23);
  D(1, 0) = D(0, 1);
  D(2, 0) = D(0, 2);
  D(2, 1) = D(1, 2);
  return D;
}

double CalcPaperPrintedD11(const FingerModel& model, const Eigen::Vector3d& q) {
  const auto& p = model.params();
  const double l1 = p.lengths[0], l2 = p.lengths[1];
  const double lc1 = p.com[0], lc2 = p.com[1], lc3 = p.com[2];
  const double m1 = p.masses[0], m2 = p.masses[1], m3 = p.masses[2];
  return m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * std::cos(q[1])) +
         m3 * (l1 * l1 + l2 * l2 + lc3 * lc3 + 2 * l1 * l2 * std::cos(q[1]) +
               2 * l2 * lc3 * std::cos(q[2]) + lc3 * std::cos(q[1] + q[2])) +
         p.inertias.sum();
}

Eigen::Matrix3d CalcCoriolisMatrix(const FingerModel& model, const Eigen::Vector3d& q,
                                   const Eigen::Vector3d& qd) {
  // In link angles the Christoffel matrix is Cth_kj = a_kj sin(th_k - th_j) th'_j; C = T^T Cth T.
  const Eigen::Vector3d w{qd[0], qd[0] + qd[1], qd[0] + qd[1] + qd[2]};
  const double s12 = model.a12() * std::sin(q[1]);          // a12 sin(th2 - th1)
  const double s13 = model.a13() * std::sin(q[1] + q[2]);   // a13 sin(th3 - th1)
  const double s23 = model.a23() * std::sin(q[2]);          // a23 sin(th3 - th2)
  Eigen::Matrix3d Cth;
  Cth << 0.0, -s12 * w[1], -s13 * w[2],
         s12 * w[0], 0.0, -s23 * w[2],
         s13 * w[0], s23 * w[1], 0.0;
  Eigen::Matrix3d T;
  T << 1, 0, 0, 1, 1, 0, 1, 1, 1;
  return T.transpose() * Cth * T;
}

Eigen::Vector3d CalcCoriolisTorques(const FingerModel& model, const Eigen::Vector3d& q,
                                    const Eigen::Vector3d& qd) {
  // bias_th_i = sum_j a_ij sin(th_i - th_j) th'_j^2, mapped to joints by T^T
  const double w1 = qd[0], w2 = qd[0] + qd[1], w3 = w2 + qd[2];
  const double s12 = model.a12() * std::sin(q[1]);
  const double s13 = model.a13() * std::sin(q[1] + q[2]);
  const double s23 = model.a23() * std::sin(q[2]);
  const double w1s = w1 * w1, w2s = w2 * w2, w3s = w3 * w3;
  const Eigen::Vector3d bias{-s12 * w2s - s13 * w3s, s12 * w1s - s23 * w3s, s13 * w1s + s23 * w2s};
  return JointFromLink(bias);
}

Eigen::Vector3d CalcGravityTorques(const FingerModel& model, const Eigen::Vector3d& q) {
  // P_g = -sum_i w_i g . u(th_i)  =>  dP_g/dth_i = -w_i g . n(th_i), n = (-sin, cos)
  const Eigen::Vector2d& g = model.params().gravity;
  const Eigen::Vector3d& w = model.gravity_weights();
  const double th[3] = {q[0], q[0] + q[1], q[0] + q[1] + q[2]};
  Eigen::Vector3d dth;
  for (int i = 0; i < 3; ++i)
    dth[i] = -w[i] * (-g[0] * std::sin(th[i]) + g[1] * std::cos(th[i]));
  return JointFromLink(dth);
}

Eigen::Vector3d CalcSpringTorques(const FingerModel& model, const Eigen::Vector3d& q) {
  return model.params().stiffness.cwiseProduct(q - model.params().rest_angles);
}

Eigen::Vector3d CalcPotentialGradient(const FingerModel& model, const Eigen::Vector3d& q) {
  return CalcGravityTorques(model, q) + CalcSpringTorques(model, q);
}

Eigen::Vector3d CalcDampingTorques(const FingerModel& model, const Eigen::Vector3d& qd) {
  return model.params().damping.cwiseProduct(qd);
}

Eigen::Vector3d CalcTendonTorques(const FingerModel& model, double force) {
  return force * model.moment_arms();
}

double CalcTendonExcursion(const FingerModel& model, const Eigen::Vector3d& q) {
  return model.moment_arms().dot(q);
}

double CalcKineticEnergy(const FingerModel& model, const Eigen::Vector3d& q,
                         const Eigen::Vector3d& qd) {
  return 0.5 * qd.dot(CalcMassMatrix(model, q) * qd);
}

double CalcPotentialEnergy(const FingerModel& model, const Eigen::Vector3d& q) {
  const Eigen::Vector2d& g = model.params().gravity;
  const Eigen::Vector3d& w = model.gravity_weights();
  double pg = 0.0;
  const double th[3] = {q[0], q[0] + q[1], q[0] + q[1] + q[2]};
  for (int i = 0; i < 3; ++i) pg -= w[i] * (g[0] * std::cos(th[i]) + g[1] * std::sin(th[i]));
  const Eigen::Vector3d dq = q - model.params().rest_angles;
  return pg + 0.5 * dq.dot(model.params().stiffness.cwiseProduct(dq));
}

Eigen::Vector3d CalcForwardDynamics(const FingerModel& model, ModelKind kind,
                                    const Eigen::Vector3d& q, const Eigen::Vector3d& qd,
                                    const Eigen::Vector3d& tau) {
  // The same terms as CalcMassMatrix, CalcCoriolisTorques and CalcPotentialGradient, fused so
  // that three sincos calls serve all of them (angle-addition formulas for the rest). The tests
  // check this against the separate functions.
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]);
  const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double c3 = std::cos(q[2]), s3 = std::sin(q[2]);
  const double cth2 = c1 * c2 - s1 * s2, sth2 = s1 * c2 + c1 * s2;  // th2 = q1 + q2
  const double cth3 = cth2 * c3 - sth2 * s3, sth3 = sth2 * c3 + cth2 * s3;  // th3 = th2 + q3
  const double c23 = c2 * c3 - s2 * s3, s23 = s2 * c3 + c2 * s3;  // q2 + q3
  const FingerParams& p = model.params();

  // mass matrix D = T^T M T
  const double m12 = model.a12() * c2, m13 = model.a13() * c23, m23 = model.a23() * c3;
  const double m11 = model.a11(), m22 = model.a22(), m33 = model.a33();
  const double d33 = m33, d23 = m23 + m33, d13 = m13 + m23 + m33;
  const double d22 = m22 + 2.0 * m23 + m33, d12 = m12 + m13 + m22 + 2.0 * m23 + m33;
  const double d11 = m11 + m22 + m33 + 2.0 * (m12 + m13 + m23);

  // gravity in link angles, then springs and damping in joint coordinates
  const Eigen::Vector2d& g = p.gravity;
  const Eigen::Vector3d& w = model.gravity_weights();
  const double g1 = -w[0] * (-g[0] * s1 + g[1] * c1);
  const double g2 = -w[1] * (-g[0] * sth2 + g[1] * cth2);
  const double g3 = -w[2] * (-g[0] * sth3 + g[1] * cth3);
  Eigen::Vector3d rhs;
  rhs[0] = tau[0] - (g1 + g2 + g3) - p.stiffness[0] * (q[0] - p.rest_angles[0]) - p.damping[0] * qd[0];
  rhs[1] = tau[1] - (g2 + g3) - p.stiffness[1] * (q[1] - p.rest_angles[1]) - p.damping[1] * qd[1];
  rhs[2] = tau[2] - g3 - p.stiffness[2] * (q[2] - p.rest_angles[2]) - p.damping[2] * qd[2];
  if (kind == ModelKind::kPaper) return {rhs[0] / d11, rhs[1] / d22, rhs[2] / d33};

  // Coriolis and centrifugal torques
  const double w1 = qd[0], w2 = qd[0] + qd[1], w3 = w2 + qd[2];
  const double k12 = model.a12() * s2, k13 = model.a13() * s23, k23 = model.a23() * s3;
  const double w1s = w1 * w1, w2s = w2 * w2, w3s = w3 * w3;
  const double b1 = -k12 * w2s - k13 * w3s, b2 = k12 * w1s - k23 * w3s, b3 = k13 * w1s + k23 * w2s;
  rhs[0] -= b1 + b2 + b3;
  rhs[1] -= b2 + b3;
  rhs[2] -= b3;

  // solve D qdd = rhs with the adjugate of the symmetric 3x3 D: one division instead of the
  // three square roots and six chained divisions of a Cholesky solve (measured in
  // docs/benchmarks.md). Its accuracy follows the conditioning of D scaled to a unit diagonal,
  // det / (d11 d22 d33), not cond(D): a finger with an almost massless tip has cond(D) ~ 1e13
  // but a ratio >= 0.39, where the adjugate matches Cholesky (tests/test_integration.cpp). A
  // ratio below 1e-4 (D nearly singular after scaling) goes through Cholesky instead.
  const double a11 = d22 * d33 - d23 * d23, a12 = d13 * d23 - d12 * d33, a13 = d12 * d23 - d13 * d22;
  const double a22 = d11 * d33 - d13 * d13, a23 = d12 * d13 - d11 * d23, a33 = d11 * d22 - d12 * d12;
  const double det = d11 * a11 + d12 * a12 + d13 * a13;
  if (det > 1e-4 * d11 * d22 * d33) {
    const double inv_det = 1.0 / det;
    return {(a11 * rhs[0] + a12 * rhs[1] + a13 * rhs[2]) * inv_det,
            (a12 * rhs[0] + a22 * rhs[1] + a23 * rhs[2]) * inv_det,
            (a13 * rhs[0] + a23 * rhs[1] + a33 * rhs[2]) * inv_det};
  }
  const double l11 = std::sqrt(d11);
  const double l21 = d12 / l11, l31 = d13 / l11;
  const double l22 = std::sqrt(d22 - l21 * l21);
  const double l32 = (d23 - l31 * l21) / l22;
  const double l33 = std::sqrt(d33 - l31 * l31 - l32 * l32);
  const double y1 = rhs[0] / l11;
  const double y2 = (rhs[1] - l21 * y1) / l22;
  const double y3 = (rhs[2] - l31 * y1 - l32 * y2) / l33;
  const double x3 = y3 / l33;
  const double x2 = (y2 - l32 * x3) / l22;
  const double x1 = (y1 - l21 * x2 - l31 * x3) / l11;
  return {x1, x2, x3};
}

Eigen::Vector3d CalcForwardDynamics(const FingerModel& model, const Eigen::Vector3d& q,
                                    const Eigen::Vector3d& qd, const Eigen::Vector3d& tau) {
  return CalcForwardDynamics(model, model.kind(), q, qd, tau);
}

Eigen::Vector3d CalcInverseDynamics(const FingerModel& model, const Eigen::Vector3d& q,
                                    const Eigen::Vector3d& qd, const Eigen::Vector3d& qdd) {
  return CalcMassMatrix(model, q) * qdd + CalcCoriolisTorques(model, q, qd) +
         CalcPotentialGradient(model, q) + CalcDampingTorques(model, qd);
}

}  // namespace tcpfinger
