#pragma once
/// @file planar_chain.hpp
/// Planar serial chains of 1 to 6 revolute links: a finger of any length (issue 28).
///
/// Conventions as for the three-link finger (docs/equations.md): the first joint is at the
/// origin, q1 is the absolute angle of link 1 from +x, q2..qN are relative; link i has length
/// l_i, its centre of mass lc_i from its proximal joint along the link, mass m_i and moment of
/// inertia I_i about its centre of mass; torsional springs kt_i (q_i - q_rest_i), viscous
/// damping c_d,i q'_i; gravity a vector in the plane. The fingertip is the end of link N.
///
///     full:   D(q) q'' + C(q, q') q' + g(q) + kt (q - q_rest) + c_d q' = tau
///     paper:  diag(D(q)) q'' + g(q) + kt (q - q_rest) + c_d q' = tau
///
/// The algorithms are those of rigid-body dynamics with spatial vectors reduced to the plane
/// (docs/equations.md, "Chains of N links"): the mass matrix by the composite-rigid-body
/// algorithm (CRBA), the bias and inverse dynamics by the recursive Newton-Euler algorithm
/// (RNEA), the forward dynamics by a Cholesky (LDL^T) solve of the CRBA matrix, or by the
/// articulated-body algorithm (ABA); the Jacobian of the forward dynamics in closed form, or by
/// forward-mode automatic differentiation (ceres::Jet) of the same templated code.
///
/// Every vector and matrix has a fixed capacity of 6 (kMaxChainLinks): no evaluation allocates.
/// Units: m, kg, kg m^2, rad, rad/s, N m, J.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tcpfinger/params/finger.hpp"  // ModelKind

namespace tcpfinger {

/// The longest chain: 6 links.
inline constexpr int kMaxChainLinks = 6;

/// One value per joint or link (q, q', q'', tau, ...): size N, capacity 6, never on the heap.
using ChainVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxChainLinks, 1>;
/// N x N (the mass matrix, the Jacobian's blocks), capacity 6 x 6.
using ChainMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxChainLinks, kMaxChainLinks>;
/// Points in the plane, one per column: up to N + 1 (the joints and the fingertip).
using ChainPoints = Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxChainLinks + 1>;
/// The 2 x N translational Jacobian of a point: its velocity is J(q) q'.
using ChainPointJacobian = Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxChainLinks>;

/// A chain's per-link arrays (index 0: the proximal link and its joint), as a user gives them.
/// Every array must have N entries, 1 <= N <= 6.
struct PlanarChainParams {
  ModelKind model = ModelKind::kFull;
  std::vector<double> lengths;          ///< l_i > 0, m
  std::vector<double> com;              ///< lc_i in [0, l_i], from the proximal joint, m
  std::vector<double> masses;           ///< m_i > 0, kg
  std::vector<double> inertias;         ///< I_i > 0 about the centre of mass (z axis), kg m^2
  std::vector<double> stiffness;        ///< kt_i >= 0, N m/rad
  std::vector<double> damping;          ///< c_d,i >= 0, N m s/rad
  std::vector<double> rest_angles;      ///< q_rest_i, rad (q1 absolute, the others relative)
  Eigen::Vector2d gravity{0.0, -9.81};  ///< in the chain's plane, m/s^2
};

/// An immutable planar chain of N links built from validated per-link arrays. It holds the
/// arrays and the derived constants of the closed forms in link angles; nothing changes after
/// construction, so one chain can be shared by any number of threads.
class PlanarChain {
 public:
  /// Validates and builds. Throws InputError with one line that starts with `context` (say
  /// "finger.toml: [finger]") and names the arrays that disagree in length, an N outside 1..6,
  /// or the entry that is out of range and what was expected.
  explicit PlanarChain(const PlanarChainParams& params, const std::string& context = "finger");

  int links() const { return n_; }  ///< N
  ModelKind kind() const { return kind_; }
  const ChainVector& lengths() const { return l_; }
  const ChainVector& com() const { return lc_; }
  const ChainVector& masses() const { return m_; }
  const ChainVector& inertias() const { return inertia_; }
  const ChainVector& stiffness() const { return kt_; }
  const ChainVector& damping() const { return cd_; }
  const ChainVector& rest_angles() const { return rest_; }
  const Eigen::Vector2d& gravity() const { return g_; }

  /// Rotational inertia of link i about its proximal joint, I_i + m_i lc_i^2, kg m^2.
  const ChainVector& joint_inertias() const { return j_; }
  /// Gravity weights w_i = m_i lc_i + l_i sum_{k>i} m_k, kg m: P_g = -sum_i w_i g . u(th_i).
  const ChainVector& gravity_weights() const { return w_; }
  /// The mass matrix in absolute link angles th = T q: M_ij = a_ij cos(th_j - th_i), with
  /// a_ii = I_i + m_i lc_i^2 + l_i^2 sum_{k>i} m_k and a_ij = l_min(i,j) w_max(i,j), kg m^2.
  const ChainMatrix& link_inertia_coefficients() const { return a_; }

 private:
  int n_ = 0;
  ModelKind kind_ = ModelKind::kFull;
  ChainVector l_, lc_, m_, inertia_, kt_, cd_, rest_, j_, w_;
  ChainMatrix a_;
  Eigen::Vector2d g_;
};

// ---- kinematics -------------------------------------------------------------------------------

/// Absolute link angles th_i = q_1 + ... + q_i, rad.
ChainVector CalcLinkAngles(const PlanarChain& chain, const ChainVector& q);

/// The joints (the first at the origin) and the fingertip, N + 1 columns, m.
ChainPoints CalcJointPositions(const PlanarChain& chain, const ChainVector& q);

/// The end of link N, m.
Eigen::Vector2d CalcFingertipPosition(const PlanarChain& chain, const ChainVector& q);

/// The links' centres of mass, N columns, m.
ChainPoints CalcComPositions(const PlanarChain& chain, const ChainVector& q);

/// The links' centre-of-mass velocities, N columns, m/s.
ChainPoints CalcComVelocities(const PlanarChain& chain, const ChainVector& q,
                              const ChainVector& qd);

/// Translational Jacobian of a point `p` (m, in the plane) moving with link `link` (0-based):
/// its velocity is J(q) q', m/rad. Column j <= link is z x (p - o_j) = [-(p_y - o_jy),
/// p_x - o_jx] with o_j joint j; the columns of the joints beyond the link are zero. The point
/// need not lie on the link's axis (a point of a capsule's surface, for contact).
ChainPointJacobian CalcPointJacobian(const PlanarChain& chain, const ChainVector& q, int link,
                                     const Eigen::Vector2d& p);

/// The Jacobian of link `link`'s centre of mass, m/rad.
ChainPointJacobian CalcComJacobian(const PlanarChain& chain, const ChainVector& q, int link);

/// The Jacobian of the fingertip, m/rad.
ChainPointJacobian CalcFingertipJacobian(const PlanarChain& chain, const ChainVector& q);

// ---- dynamics ---------------------------------------------------------------------------------

/// The mass matrix D(q) by the composite-rigid-body algorithm, kg m^2. Symmetric positive
/// definite.
ChainMatrix CalcMassMatrix(const PlanarChain& chain, const ChainVector& q);

/// The diagonal of D(q) alone (O(N): the composite inertias about each joint), kg m^2.
ChainVector CalcMassMatrixDiagonal(const PlanarChain& chain, const ChainVector& q);

/// Bias torques C(q, q') q' + g(q) by the recursive Newton-Euler algorithm with q'' = 0, N m.
ChainVector CalcBiasTorques(const PlanarChain& chain, const ChainVector& q, const ChainVector& qd);

/// Coriolis and centrifugal torques C(q, q') q' alone (RNEA without gravity), N m.
ChainVector CalcCoriolisTorques(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd);

/// Gravity torques g(q) = dP_g/dq, N m.
ChainVector CalcGravityTorques(const PlanarChain& chain, const ChainVector& q);

/// Spring torques kt (q - q_rest), N m.
ChainVector CalcSpringTorques(const PlanarChain& chain, const ChainVector& q);

/// Damping torques c_d q', N m.
ChainVector CalcDampingTorques(const PlanarChain& chain, const ChainVector& qd);

/// Inverse dynamics of the full model by RNEA: D q'' + C q' + g + kt (q - q_rest) + c_d q', N m.
ChainVector CalcInverseDynamics(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& qdd);

/// Kinetic energy 1/2 sum_i (m_i |v_ci|^2 + I_i w_i^2) = 1/2 q'^T D q', J.
double CalcKineticEnergy(const PlanarChain& chain, const ChainVector& q, const ChainVector& qd);

/// Potential energy -sum_i m_i g . p_ci + 1/2 sum_i kt_i (q_i - q_rest_i)^2, J (zero gravity
/// potential when every centre of mass is at the first joint's level along g).
double CalcPotentialEnergy(const PlanarChain& chain, const ChainVector& q);

/// Joint accelerations q'' for the model's kind (chain.kind()), rad/s^2:
/// full: D^-1 (tau - C q' - g - kt (q - q_rest) - c_d q'); paper: diag(D)^-1 (tau - g - ...).
/// The full model goes through CalcForwardDynamicsCrba (faster than ABA for N <= 6, measured:
/// docs/benchmarks.md).
ChainVector CalcForwardDynamics(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& tau);

/// The same for the given kind, whatever the chain's own kind is.
ChainVector CalcForwardDynamics(const PlanarChain& chain, ModelKind kind, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& tau);

/// Forward dynamics of the given kind: CRBA mass matrix and RNEA bias, LDL^T solve (full);
/// composite inertias about the joints and the gravity torques (paper).
ChainVector CalcForwardDynamicsCrba(const PlanarChain& chain, ModelKind kind, const ChainVector& q,
                                    const ChainVector& qd, const ChainVector& tau);

/// Forward dynamics of the full model by the articulated-body algorithm (O(N)).
ChainVector CalcForwardDynamicsAba(const PlanarChain& chain, const ChainVector& q,
                                   const ChainVector& qd, const ChainVector& tau);

/// The forward dynamics' value and exact first derivatives, q'' = f(q, q', tau).
struct ChainForwardDynamicsJacobian {
  ChainVector qdd;    ///< q'', rad/s^2
  ChainMatrix d_q;    ///< dq''/dq, 1/s^2
  ChainMatrix d_qd;   ///< dq''/dq', 1/s
  ChainMatrix d_tau;  ///< dq''/dtau: D^-1 (full), diag(D)^-1 (paper)
};

/// The forward dynamics of the given kind and its Jacobian in closed form (docs/equations.md,
/// "Chains of N links"): qdd from CalcForwardDynamicsCrba's code (bit for bit), then with link
/// angles th = T q, dq''/dq = -D^-1 (T^T K T + diag kt), dq''/dq' = -D^-1 (T^T B T + diag c_d),
/// dq''/dtau = D^-1, K and B the N x N link-angle partials of M(th) a + b(th, w) + g(th).
ChainForwardDynamicsJacobian CalcForwardDynamicsJacobian(const PlanarChain& chain, ModelKind kind,
                                                         const ChainVector& q,
                                                         const ChainVector& qd,
                                                         const ChainVector& tau);

/// The same by forward-mode automatic differentiation (ceres::Jet with 3N derivative lanes) of
/// CalcForwardDynamicsCrba's own templated code: an independent route to the same numbers, for
/// the tests and the benchmark.
ChainForwardDynamicsJacobian CalcForwardDynamicsJacobianAutoDiff(const PlanarChain& chain,
                                                                 ModelKind kind,
                                                                 const ChainVector& q,
                                                                 const ChainVector& qd,
                                                                 const ChainVector& tau);

}  // namespace tcpfinger
