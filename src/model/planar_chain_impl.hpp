#pragma once
// Private to the library: the algorithms of planar_chain.hpp as templates on the scalar of the
// state and torques and on the number of links N, so that the same code runs on doubles and on
// forward-mode dual numbers (ceres::Jet: the automatic-differentiation Jacobian), and every loop
// has a compile-time length (the public functions dispatch once on the chain's N). The chain's
// constants stay doubles.
//
// Planar spatial vectors (docs/equations.md, "Chains of N links"): a motion vector is
// (w, vx, vy), the angular rate and the velocity of the point at the frame's origin; a force
// vector is (n, fx, fy), the moment about the origin and the force. Frame i has its origin at
// joint i and its x axis along link i. The transform from frame i-1 to frame i (joint angle q_i,
// origin at (l_{i-1}, 0) in frame i-1; l_{-1} = 0 for the base) is
//
//     X_i = [[1, 0, 0], [l s, c, s], [l c, -s, c]],   c = cos q_i, s = sin q_i, l = l_{i-1},
//
// for motion vectors, and X_i^T carries a force vector of frame i back to frame i-1. Every joint's
// motion subspace is S = (1, 0, 0). Link i's spatial inertia in frame i is
// [[J_i, 0, h_i], [0, m_i, 0], [h_i, 0, m_i]] with J_i = I_i + m_i lc_i^2 and h_i = m_i lc_i.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <type_traits>

#include "tcpfinger/model/planar_chain.hpp"

namespace tcpfinger::detail {

template <class T, int N>
using Vn = Eigen::Matrix<T, N, 1>;
template <class T, int N>
using Mn = Eigen::Matrix<T, N, N>;
template <class T>
using Spatial = Eigen::Matrix<T, 3, 1>;

/// Calls f(std::integral_constant<int, N>) for the chain's N: one dispatch per evaluation.
template <class F>
decltype(auto) WithLinks(int n, F&& f) {
  switch (n) {
    case 1:
      return f(std::integral_constant<int, 1>{});
    case 2:
      return f(std::integral_constant<int, 2>{});
    case 3:
      return f(std::integral_constant<int, 3>{});
    case 4:
      return f(std::integral_constant<int, 4>{});
    case 5:
      return f(std::integral_constant<int, 5>{});
    default:
      return f(std::integral_constant<int, 6>{});
  }
}

/// cos q_i and sin q_i of every joint: the only transcendental functions of the dynamics.
template <class T, int N>
struct JointTrig {
  std::array<T, N> c, s;
  explicit JointTrig(const Vn<T, N>& q) {
    using std::cos;
    using std::sin;
    for (int i = 0; i < N; ++i) {
      c[static_cast<std::size_t>(i)] = cos(q[i]);
      s[static_cast<std::size_t>(i)] = sin(q[i]);
    }
  }
  const T& C(int i) const { return c[static_cast<std::size_t>(i)]; }
  const T& S(int i) const { return s[static_cast<std::size_t>(i)]; }
};

/// X m: a motion vector of frame i-1 in frame i.
template <class T>
inline Spatial<T> XMotion(const T& c, const T& s, double l, const Spatial<T>& m) {
  const T vy = m[2] + l * m[0];  // the velocity of the new origin, still in frame i-1
  return {m[0], c * m[1] + s * vy, c * vy - s * m[1]};
}

/// X^T f: a force vector of frame i in frame i-1 (moment about the old origin).
template <class T>
inline Spatial<T> XForceT(const T& c, const T& s, double l, const Spatial<T>& f) {
  const T fy = s * f[1] + c * f[2];
  return {f[0] + l * fy, c * f[1] - s * f[2], fy};
}

/// Link i's spatial inertia times a motion vector.
template <class T>
inline Spatial<T> InertiaTimes(const PlanarChain& ch, int i, const Spatial<T>& v) {
  const double m = ch.masses()[i], h = m * ch.com()[i], J = ch.joint_inertias()[i];
  return {J * v[0] + h * v[2], m * v[1], m * v[2] + h * v[0]};
}

/// v x* f, the spatial cross product of a motion and a force vector, in the plane.
template <class T>
inline Spatial<T> CrossForce(const Spatial<T>& v, const Spatial<T>& f) {
  return {v[1] * f[2] - v[2] * f[1], -v[0] * f[2], v[0] * f[1]};
}

/// The recursive Newton-Euler algorithm: the joint torques of the rigid chain (no springs, no
/// dampers) for q' (zero when null), q'' (zero when null), with or without gravity (as the
/// base's acceleration -g).
template <class T, int N>
Vn<T, N> Rnea(const PlanarChain& ch, const JointTrig<T, N>& t, const Vn<T, N>* qd,
              const Vn<T, N>* qdd, bool gravity) {
  std::array<Spatial<T>, N> f;
  Spatial<T> v(T(0.0), T(0.0), T(0.0));
  Spatial<T> a(T(0.0), T(gravity ? -ch.gravity()[0] : 0.0), T(gravity ? -ch.gravity()[1] : 0.0));
  for (int i = 0; i < N; ++i) {
    const double lp = i == 0 ? 0.0 : ch.lengths()[i - 1];
    a = XMotion(t.C(i), t.S(i), lp, a);
    if (qd) {
      const T& w = (*qd)[i];
      v = XMotion(t.C(i), t.S(i), lp, v);
      v[0] += w;
      a[1] += w * v[2];  // v x S q'_i
      a[2] -= w * v[1];
    }
    if (qdd) a[0] += (*qdd)[i];
    Spatial<T> fi = InertiaTimes(ch, i, a);
    if (qd) fi += CrossForce(v, InertiaTimes(ch, i, v));
    f[static_cast<std::size_t>(i)] = fi;
  }
  Vn<T, N> tau;
  for (int i = N - 1; i >= 0; --i) {
    const Spatial<T>& fi = f[static_cast<std::size_t>(i)];
    tau[i] = fi[0];
    if (i > 0)
      f[static_cast<std::size_t>(i - 1)] += XForceT(t.C(i), t.S(i), ch.lengths()[i - 1], fi);
  }
  return tau;
}

/// Composite rigid bodies: links i..N-1 about joint i in frame i, as (J, hx, hy, m): the
/// rotational inertia about the joint, the first moment of mass and the mass.
template <class T, int N>
struct Composites {
  std::array<T, N> J, hx, hy, m;
};

template <class T, int N>
void CompositeInertias(const PlanarChain& ch, const JointTrig<T, N>& t, Composites<T, N>& cb) {
  for (int i = N - 1; i >= 0; --i) {
    const std::size_t u = static_cast<std::size_t>(i);
    T J(ch.joint_inertias()[i]), hx(ch.masses()[i] * ch.com()[i]), hy(0.0), m(ch.masses()[i]);
    if (i + 1 < N) {
      // add composite i+1, carried to frame i: h -> R h + m r, J -> J + 2 r . (R h) + m |r|^2,
      // r = (l_i, 0), R the rotation by q_{i+1}
      const std::size_t d = u + 1;
      const double l = ch.lengths()[i];
      const T rhx = t.C(i + 1) * cb.hx[d] - t.S(i + 1) * cb.hy[d];
      const T rhy = t.S(i + 1) * cb.hx[d] + t.C(i + 1) * cb.hy[d];
      J += cb.J[d] + 2.0 * l * rhx + cb.m[d] * (l * l);
      hx += rhx + cb.m[d] * l;
      hy += rhy;
      m += cb.m[d];
    }
    cb.J[u] = J;
    cb.hx[u] = hx;
    cb.hy[u] = hy;
    cb.m[u] = m;
  }
}

/// The composite-rigid-body algorithm: D(q), lower triangle (and the upper one if `full`).
template <class T, int N>
void Crba(const PlanarChain& ch, const JointTrig<T, N>& t, const Composites<T, N>& cb, Mn<T, N>& D,
          bool full) {
  for (int i = 0; i < N; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    D(i, i) = cb.J[u];
    Spatial<T> F(cb.J[u], -cb.hy[u], cb.hx[u]);  // composite inertia times S
    for (int j = i; j > 0; --j) {
      F = XForceT(t.C(j), t.S(j), ch.lengths()[j - 1], F);
      D(i, j - 1) = F[0];
      if (full) D(j - 1, i) = F[0];
    }
  }
}

/// Gravity torques from the composites: g_i = -(h_i x g_i), h_i the composite's first moment
/// about joint i and g_i gravity, both in frame i.
template <class T, int N>
Vn<T, N> CompositeGravity(const PlanarChain& ch, const JointTrig<T, N>& t,
                          const Composites<T, N>& cb) {
  Vn<T, N> out;
  T gx(ch.gravity()[0]), gy(ch.gravity()[1]);
  for (int i = 0; i < N; ++i) {
    const T x = t.C(i) * gx + t.S(i) * gy;  // R(q_i)^T g
    const T y = t.C(i) * gy - t.S(i) * gx;
    gx = x;
    gy = y;
    const std::size_t u = static_cast<std::size_t>(i);
    out[i] = cb.hy[u] * gx - cb.hx[u] * gy;
  }
  return out;
}

/// In-place LDL^T factorisation of the lower triangle of the symmetric positive definite A:
/// afterwards A's strict lower triangle holds L (unit diagonal) and its diagonal holds 1 / D.
template <class T, int N>
void LdltFactor(Mn<T, N>& A) {
  std::array<T, N> d, v;  // D, and L_jk D_k of the row being factored
  for (int j = 0; j < N; ++j) {
    T dj = A(j, j);
    for (int k = 0; k < j; ++k) {
      const std::size_t uk = static_cast<std::size_t>(k);
      v[uk] = A(j, k) * d[uk];
      dj -= A(j, k) * v[uk];
    }
    d[static_cast<std::size_t>(j)] = dj;
    const T inv = 1.0 / dj;
    A(j, j) = inv;
    for (int i = j + 1; i < N; ++i) {
      T x = A(i, j);
      for (int k = 0; k < j; ++k) x -= A(i, k) * v[static_cast<std::size_t>(k)];
      A(i, j) = x * inv;
    }
  }
}

/// Solves (L D L^T) x = b in place with the factor of LdltFactor.
template <class T, int N, class Vec>
void LdltSolve(const Mn<T, N>& F, Vec& b) {
  for (int i = 1; i < N; ++i)
    for (int k = 0; k < i; ++k) b[i] -= F(i, k) * b[k];
  for (int i = 0; i < N; ++i) b[i] *= F(i, i);
  for (int i = N - 2; i >= 0; --i)
    for (int k = i + 1; k < N; ++k) b[i] -= F(k, i) * b[k];
}

/// The forward dynamics of CalcForwardDynamicsCrba. With `factor` (full model) it also returns
/// the LDL^T factor of D; with `diag` (paper model) the diagonal of D.
template <class T, int N>
Vn<T, N> ForwardDynamicsCrba(const PlanarChain& ch, ModelKind kind, const Vn<T, N>& q,
                             const Vn<T, N>& qd, const Vn<T, N>& tau, Mn<T, N>* factor = nullptr,
                             Vn<T, N>* diag = nullptr) {
  const JointTrig<T, N> t(q);
  Composites<T, N> cb;
  CompositeInertias(ch, t, cb);
  Vn<T, N> rhs;
  for (int i = 0; i < N; ++i)
    rhs[i] = tau[i] - ch.stiffness()[i] * (q[i] - ch.rest_angles()[i]) - ch.damping()[i] * qd[i];
  if (kind == ModelKind::kPaper) {
    rhs -= CompositeGravity(ch, t, cb);
    for (int i = 0; i < N; ++i) rhs[i] /= cb.J[static_cast<std::size_t>(i)];
    if (diag)
      for (int i = 0; i < N; ++i) (*diag)[i] = cb.J[static_cast<std::size_t>(i)];
    return rhs;
  }
  rhs -= Rnea<T, N>(ch, t, &qd, nullptr, true);
  Mn<T, N> local;
  Mn<T, N>& D = factor ? *factor : local;
  Crba(ch, t, cb, D, false);
  LdltFactor(D);
  LdltSolve(D, rhs);
  return rhs;
}

}  // namespace tcpfinger::detail
