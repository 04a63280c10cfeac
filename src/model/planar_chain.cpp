// Planar serial chains of 1 to 6 links: validation, kinematics, the dynamics by CRBA, RNEA and
// ABA (the templates of planar_chain_impl.hpp on doubles), and the forward dynamics' Jacobian in
// closed form and by automatic differentiation (ceres::Jet). docs/equations.md, "Chains of N
// links", has the derivations.
#include "tcpfinger/model/planar_chain.hpp"

#include <ceres/jet.h>
#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "planar_chain_impl.hpp"
#include "tcpfinger/errors.hpp"

namespace tcpfinger {

namespace {

using detail::CompositeInertias;
using detail::Composites;
using detail::JointTrig;
using detail::Mn;
using detail::Spatial;
using detail::Vn;
using detail::WithLinks;

// ---- validation -------------------------------------------------------------------------------

struct NamedArray {
  const char* name;
  const std::vector<double>* values;
};

std::string JoinNames(const std::vector<const char*>& names) {
  std::string s;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) s += ", ";
    s += names[k];
  }
  return s;
}

// The number of links the arrays agree on; throws naming the arrays that disagree.
int AgreedLinkCount(const std::array<NamedArray, 7>& arrays, const std::string& context) {
  // the most common length (ties: the one of the earlier array) is taken as meant; the others
  // are named as the ones that disagree
  std::size_t meant = arrays[0].values->size();
  int best = 0;
  for (const NamedArray& a : arrays) {
    int count = 0;
    for (const NamedArray& b : arrays) count += b.values->size() == a.values->size() ? 1 : 0;
    if (count > best) {
      best = count;
      meant = a.values->size();
    }
  }
  std::vector<const char*> agree;
  std::string odd;
  for (const NamedArray& a : arrays) {
    if (a.values->size() == meant) {
      agree.push_back(a.name);
      continue;
    }
    odd += fmt::format("{}{} has {} {}", odd.empty() ? "" : " and ", a.name, a.values->size(),
                       a.values->size() == 1 ? "entry" : "entries");
  }
  if (!odd.empty())
    throw InputError(fmt::format(
        "{}: the per-link arrays disagree in length: {}, but {} {} {} (expected one entry per "
        "link in every array)",
        context, odd, JoinNames(agree), agree.size() == 1 ? "has" : "have", meant));
  const int n = static_cast<int>(meant);
  if (n < 1 || n > kMaxChainLinks)
    throw InputError(fmt::format(
        "{}: {} links (lengths, com, masses, inertias, stiffness, damping, rest_angles have {} "
        "entries): expected 1 to {} links, one entry per link in each array",
        context, n, n, kMaxChainLinks));
  return n;
}

template <class Ok>
void CheckEach(const std::string& context, const char* name, const std::vector<double>& v,
               const char* expected, Ok ok) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!ok(v[i], i))
      throw InputError(
          fmt::format("{}: {}[{}] = {}: expected {}", context, name, i, v[i], expected));
}

ChainVector ToVector(const std::vector<double>& v) {
  ChainVector out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[i];
  return out;
}

void CheckSize(const PlanarChain& chain, const ChainVector& v, const char* what,
               const char* function) {
  if (v.size() != chain.links())
    throw Error(fmt::format("{}: {} has {} entries, the chain {} links", function, what, v.size(),
                            chain.links()));
}

// T^T X T for the map th = T q (T lower triangular ones): suffix sums over rows, then columns
template <int N>
void JointFromLink(Mn<double, N>& x) {
  for (int i = N - 2; i >= 0; --i) x.row(i) += x.row(i + 1);
  for (int j = N - 2; j >= 0; --j) x.col(j) += x.col(j + 1);
}

// cos and sin of th_j - th_i for j > i (the rotation by q_{i+1} + ... + q_j) in the upper
// triangles of cc and ss, by products of the joints' rotations
template <int N>
void RelativeTrig(const JointTrig<double, N>& t, Mn<double, N>& cc, Mn<double, N>& ss) {
  for (int i = 0; i < N; ++i) {
    double c = 1.0, s = 0.0;
    cc(i, i) = 1.0;
    ss(i, i) = 0.0;
    for (int j = i + 1; j < N; ++j) {
      const double c2 = c * t.C(j) - s * t.S(j);
      s = s * t.C(j) + c * t.S(j);
      c = c2;
      cc(i, j) = c;
      ss(i, j) = s;
    }
  }
}

// cos and sin of the absolute link angles, by products of the joints' rotations
template <int N>
void AbsoluteTrig(const JointTrig<double, N>& t, Vn<double, N>& ct, Vn<double, N>& st) {
  double c = 1.0, s = 0.0;
  for (int i = 0; i < N; ++i) {
    const double c2 = c * t.C(i) - s * t.S(i);
    s = s * t.C(i) + c * t.S(i);
    c = c2;
    ct[i] = c;
    st[i] = s;
  }
}

template <int N>
ChainForwardDynamicsJacobian AutoDiffJacobian(const PlanarChain& chain, ModelKind kind,
                                              const ChainVector& q, const ChainVector& qd,
                                              const ChainVector& tau) {
  using Jet = ceres::Jet<double, 3 * N>;
  Vn<Jet, N> qj, qdj, tauj;
  for (int i = 0; i < N; ++i) {
    qj[i] = Jet(q[i], i);
    qdj[i] = Jet(qd[i], N + i);
    tauj[i] = Jet(tau[i], 2 * N + i);
  }
  const Vn<Jet, N> qdd = detail::ForwardDynamicsCrba<Jet, N>(chain, kind, qj, qdj, tauj);
  ChainForwardDynamicsJacobian out;
  out.qdd.resize(N);
  out.d_q.resize(N, N);
  out.d_qd.resize(N, N);
  out.d_tau.resize(N, N);
  for (int i = 0; i < N; ++i) {
    out.qdd[i] = qdd[i].a;
    for (int j = 0; j < N; ++j) {
      out.d_q(i, j) = qdd[i].v[j];
      out.d_qd(i, j) = qdd[i].v[N + j];
      out.d_tau(i, j) = qdd[i].v[2 * N + j];
    }
  }
  return out;
}

}  // namespace

// ---- the chain --------------------------------------------------------------------------------

PlanarChain::PlanarChain(const PlanarChainParams& p, const std::string& context) {
  const std::array<NamedArray, 7> arrays{{{"lengths", &p.lengths},
                                          {"com", &p.com},
                                          {"masses", &p.masses},
                                          {"inertias", &p.inertias},
                                          {"stiffness", &p.stiffness},
                                          {"damping", &p.damping},
                                          {"rest_angles", &p.rest_angles}}};
  n_ = AgreedLinkCount(arrays, context);
  const auto positive = [](double x, std::size_t) { return std::isfinite(x) && x > 0.0; };
  const auto non_negative = [](double x, std::size_t) { return std::isfinite(x) && x >= 0.0; };
  CheckEach(context, "lengths", p.lengths, "a positive length in m", positive);
  CheckEach(context, "com", p.com, "the centre of mass on its link, in [0, lengths[i]] m",
            [&](double x, std::size_t i) { return x >= 0.0 && x <= p.lengths[i]; });
  CheckEach(context, "masses", p.masses, "a positive mass in kg", positive);
  CheckEach(context, "inertias", p.inertias, "a positive moment of inertia in kg m^2", positive);
  CheckEach(context, "stiffness", p.stiffness, "a stiffness >= 0 in N m/rad", non_negative);
  CheckEach(context, "damping", p.damping, "a damping >= 0 in N m s/rad", non_negative);
  CheckEach(context, "rest_angles", p.rest_angles, "a finite angle in rad",
            [](double x, std::size_t) { return std::isfinite(x); });
  if (!p.gravity.allFinite())
    throw InputError(fmt::format("{}: gravity = [{}, {}]: expected a finite vector in m/s^2",
                                 context, p.gravity[0], p.gravity[1]));
  kind_ = p.model;
  l_ = ToVector(p.lengths);
  lc_ = ToVector(p.com);
  m_ = ToVector(p.masses);
  inertia_ = ToVector(p.inertias);
  kt_ = ToVector(p.stiffness);
  cd_ = ToVector(p.damping);
  rest_ = ToVector(p.rest_angles);
  g_ = p.gravity;

  // derived constants: distal masses, inertias about the joints, gravity weights, M's a_ij
  ChainVector distal = ChainVector::Zero(n_);  // sum_{k>i} m_k
  for (int i = n_ - 2; i >= 0; --i) distal[i] = distal[i + 1] + m_[i + 1];
  j_.resize(n_);
  w_.resize(n_);
  a_.resize(n_, n_);
  for (int i = 0; i < n_; ++i) {
    j_[i] = inertia_[i] + m_[i] * lc_[i] * lc_[i];
    w_[i] = m_[i] * lc_[i] + l_[i] * distal[i];
  }
  for (int i = 0; i < n_; ++i) {
    a_(i, i) = j_[i] + l_[i] * l_[i] * distal[i];
    for (int k = i + 1; k < n_; ++k) a_(i, k) = a_(k, i) = l_[i] * w_[k];
  }
}

// ---- kinematics -------------------------------------------------------------------------------

ChainVector CalcLinkAngles(const PlanarChain& chain, const ChainVector& q) {
  CheckSize(chain, q, "q", "CalcLinkAngles");
  ChainVector th(q.size());
  double sum = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) th[i] = sum += q[i];
  return th;
}

ChainPoints CalcJointPositions(const PlanarChain& chain, const ChainVector& q) {
  const ChainVector th = CalcLinkAngles(chain, q);
  const int n = chain.links();
  ChainPoints o(2, n + 1);
  o.col(0).setZero();
  for (int i = 0; i < n; ++i)
    o.col(i + 1) =
        o.col(i) + chain.lengths()[i] * Eigen::Vector2d(std::cos(th[i]), std::sin(th[i]));
  return o;
}

Eigen::Vector2d CalcFingertipPosition(const PlanarChain& chain, const ChainVector& q) {
  return CalcJointPositions(chain, q).col(chain.links());
}

ChainPoints CalcComPositions(const PlanarChain& chain, const ChainVector& q) {
  const ChainVector th = CalcLinkAngles(chain, q);
  const ChainPoints o = CalcJointPositions(chain, q);
  const int n = chain.links();
  ChainPoints c(2, n);
  for (int i = 0; i < n; ++i)
    c.col(i) = o.col(i) + chain.com()[i] * Eigen::Vector2d(std::cos(th[i]), std::sin(th[i]));
  return c;
}

ChainPoints CalcComVelocities(const PlanarChain& chain, const ChainVector& q,
                              const ChainVector& qd) {
  CheckSize(chain, qd, "qd", "CalcComVelocities");
  const ChainVector th = CalcLinkAngles(chain, q);
  const int n = chain.links();
  ChainPoints v(2, n);
  Eigen::Vector2d vo = Eigen::Vector2d::Zero();  // velocity of joint i
  double w = 0.0;                                // angular rate of link i
  for (int i = 0; i < n; ++i) {
    w += qd[i];
    const Eigen::Vector2d nrm(-std::sin(th[i]), std::cos(th[i]));
    v.col(i) = vo + chain.com()[i] * w * nrm;
    vo += chain.lengths()[i] * w * nrm;
  }
  return v;
}

ChainPointJacobian CalcPointJacobian(const PlanarChain& chain, const ChainVector& q, int link,
                                     const Eigen::Vector2d& p) {
  const int n = chain.links();
  if (link < 0 || link >= n)
    throw Error(fmt::format("CalcPointJacobian: link {} of a chain of {} links", link, n));
  const ChainPoints o = CalcJointPositions(chain, q);
  ChainPointJacobian J = ChainPointJacobian::Zero(2, n);
  for (int j = 0; j <= link; ++j) {
    const Eigen::Vector2d r = p - o.col(j);
    J(0, j) = -r.y();
    J(1, j) = r.x();
  }
  return J;
}

ChainPointJacobian CalcComJacobian(const PlanarChain& chain, const ChainVector& q, int link) {
  if (link < 0 || link >= chain.links())
    throw Error(
        fmt::format("CalcComJacobian: link {} of a chain of {} links", link, chain.links()));
  return CalcPointJacobian(chain, q, link, CalcComPositions(chain, q).col(link));
}

ChainPointJacobian CalcFingertipJacobian(const PlanarChain& chain, const ChainVector& q) {
  return CalcPointJacobian(chain, q, chain.links() - 1, CalcFingertipPosition(chain, q));
}

// ---- dynamics ---------------------------------------------------------------------------------
// Each function dispatches once on N (WithLinks) to code whose loops have compile-time lengths.

ChainMatrix CalcMassMatrix(const PlanarChain& chain, const ChainVector& q) {
  CheckSize(chain, q, "q", "CalcMassMatrix");
  return WithLinks(chain.links(), [&](auto links) -> ChainMatrix {
    constexpr int N = decltype(links)::value;
    const JointTrig<double, N> t{Vn<double, N>(q)};
    Composites<double, N> cb;
    CompositeInertias(chain, t, cb);
    Mn<double, N> D;
    detail::Crba(chain, t, cb, D, true);
    return D;
  });
}

ChainVector CalcMassMatrixDiagonal(const PlanarChain& chain, const ChainVector& q) {
  CheckSize(chain, q, "q", "CalcMassMatrixDiagonal");
  return WithLinks(chain.links(), [&](auto links) -> ChainVector {
    constexpr int N = decltype(links)::value;
    const JointTrig<double, N> t{Vn<double, N>(q)};
    Composites<double, N> cb;
    CompositeInertias(chain, t, cb);
    Vn<double, N> d;
    for (int i = 0; i < N; ++i) d[i] = cb.J[static_cast<std::size_t>(i)];
    return d;
  });
}

namespace {

// the RNEA for (q, q' or none, q'' or none, gravity or not)
ChainVector RneaOf(const PlanarChain& chain, const ChainVector& q, const ChainVector* qd,
                   const ChainVector* qdd, bool gravity) {
  return WithLinks(chain.links(), [&](auto links) -> ChainVector {
    constexpr int N = decltype(links)::value;
    const Vn<double, N> qn(q);
    const Vn<double, N> qdn = qd ? Vn<double, N>(*qd) : Vn<double, N>::Zero();
    const Vn<double, N> qddn = qdd ? Vn<double, N>(*qdd) : Vn<double, N>::Zero();
    return detail::Rnea<double, N>(chain, JointTrig<double, N>(qn), qd ? &qdn : nullptr,
                                   qdd ? &qddn : nullptr, gravity);
  });
}

}  // namespace

ChainVector CalcBiasTorques(const PlanarChain& chain, const ChainVector& q, const ChainVector& qd) {
  CheckSize(chain, q, "q", "CalcBiasTorques");
  CheckSize(chain, qd, "qd", "CalcBiasTorques");
  return RneaOf(chain, q, &qd, nullptr, true);
}

ChainVector CalcCoriolisTorques(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd) {
  CheckSize(chain, q, "q", "CalcCoriolisTorques");
  CheckSize(chain, qd, "qd", "CalcCoriolisTorques");
  return RneaOf(chain, q, &qd, nullptr, false);
}

ChainVector CalcGravityTorques(const PlanarChain& chain, const ChainVector& q) {
  CheckSize(chain, q, "q", "CalcGravityTorques");
  return WithLinks(chain.links(), [&](auto links) -> ChainVector {
    constexpr int N = decltype(links)::value;
    const JointTrig<double, N> t{Vn<double, N>(q)};
    Composites<double, N> cb;
    CompositeInertias(chain, t, cb);
    return detail::CompositeGravity(chain, t, cb);
  });
}

ChainVector CalcSpringTorques(const PlanarChain& chain, const ChainVector& q) {
  CheckSize(chain, q, "q", "CalcSpringTorques");
  return chain.stiffness().cwiseProduct(q - chain.rest_angles());
}

ChainVector CalcDampingTorques(const PlanarChain& chain, const ChainVector& qd) {
  CheckSize(chain, qd, "qd", "CalcDampingTorques");
  return chain.damping().cwiseProduct(qd);
}

ChainVector CalcInverseDynamics(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& qdd) {
  CheckSize(chain, q, "q", "CalcInverseDynamics");
  CheckSize(chain, qd, "qd", "CalcInverseDynamics");
  CheckSize(chain, qdd, "qdd", "CalcInverseDynamics");
  const ChainVector rigid = RneaOf(chain, q, &qd, &qdd, true);
  return rigid + chain.stiffness().cwiseProduct(q - chain.rest_angles()) +
         chain.damping().cwiseProduct(qd);
}

double CalcKineticEnergy(const PlanarChain& chain, const ChainVector& q, const ChainVector& qd) {
  CheckSize(chain, q, "q", "CalcKineticEnergy");
  CheckSize(chain, qd, "qd", "CalcKineticEnergy");
  // 1/2 sum_i v_i^T I_i v_i with the links' spatial velocities (the RNEA's outward pass)
  return WithLinks(chain.links(), [&](auto links) -> double {
    constexpr int N = decltype(links)::value;
    const JointTrig<double, N> t{Vn<double, N>(q)};
    Spatial<double> v = Spatial<double>::Zero();
    double k = 0.0;
    for (int i = 0; i < N; ++i) {
      v = detail::XMotion(t.C(i), t.S(i), i == 0 ? 0.0 : chain.lengths()[i - 1], v);
      v[0] += qd[i];
      k += v.dot(detail::InertiaTimes(chain, i, v));
    }
    return 0.5 * k;
  });
}

double CalcPotentialEnergy(const PlanarChain& chain, const ChainVector& q) {
  const ChainPoints c = CalcComPositions(chain, q);
  double pg = 0.0;
  for (int i = 0; i < chain.links(); ++i) pg -= chain.masses()[i] * chain.gravity().dot(c.col(i));
  const ChainVector dq = q - chain.rest_angles();
  return pg + 0.5 * dq.dot(chain.stiffness().cwiseProduct(dq));
}

ChainVector CalcForwardDynamicsCrba(const PlanarChain& chain, ModelKind kind, const ChainVector& q,
                                    const ChainVector& qd, const ChainVector& tau) {
  CheckSize(chain, q, "q", "CalcForwardDynamics");
  CheckSize(chain, qd, "qd", "CalcForwardDynamics");
  CheckSize(chain, tau, "tau", "CalcForwardDynamics");
  return WithLinks(chain.links(), [&](auto links) -> ChainVector {
    constexpr int N = decltype(links)::value;
    return detail::ForwardDynamicsCrba<double, N>(chain, kind, Vn<double, N>(q), Vn<double, N>(qd),
                                                  Vn<double, N>(tau));
  });
}

ChainVector CalcForwardDynamics(const PlanarChain& chain, ModelKind kind, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& tau) {
  return CalcForwardDynamicsCrba(chain, kind, q, qd, tau);
}

ChainVector CalcForwardDynamics(const PlanarChain& chain, const ChainVector& q,
                                const ChainVector& qd, const ChainVector& tau) {
  return CalcForwardDynamicsCrba(chain, chain.kind(), q, qd, tau);
}

namespace {

template <int N>
ChainVector Aba(const PlanarChain& chain, const Vn<double, N>& q, const Vn<double, N>& qd,
                const Vn<double, N>& tau) {
  using M3 = Eigen::Matrix3d;
  using V3 = Eigen::Vector3d;
  const JointTrig<double, N> t(q);
  std::array<M3, N> IA;           // articulated inertias, frame i
  std::array<V3, N> pA, c, U;     // bias forces, velocity products, IA S
  std::array<double, N> dinv, u;  // 1 / (S^T IA S), tau - S^T pA
  // outward: velocities, velocity-product accelerations, the links' own inertias and bias forces
  V3 v = V3::Zero();
  for (int i = 0; i < N; ++i) {
    const std::size_t s = static_cast<std::size_t>(i);
    v = detail::XMotion(t.C(i), t.S(i), i == 0 ? 0.0 : chain.lengths()[i - 1], v);
    v[0] += qd[i];
    c[s] = V3(0.0, qd[i] * v[2], -qd[i] * v[1]);
    const double m = chain.masses()[i], h = m * chain.com()[i];
    IA[s] << chain.joint_inertias()[i], 0.0, h, 0.0, m, 0.0, h, 0.0, m;
    pA[s] = detail::CrossForce(v, detail::InertiaTimes(chain, i, v));
  }
  // inward: articulated inertias and bias forces
  for (int i = N - 1; i >= 0; --i) {
    const std::size_t s = static_cast<std::size_t>(i);
    U[s] = IA[s].col(0);
    dinv[s] = 1.0 / U[s][0];
    u[s] = tau[i] - chain.stiffness()[i] * (q[i] - chain.rest_angles()[i]) -
           chain.damping()[i] * qd[i] - pA[s][0];
    if (i == 0) continue;
    const M3 Ia = IA[s] - dinv[s] * U[s] * U[s].transpose();
    const V3 pa = pA[s] + Ia * c[s] + (u[s] * dinv[s]) * U[s];
    const double l = chain.lengths()[i - 1], cq = t.C(i), sq = t.S(i);
    M3 X;
    X << 1.0, 0.0, 0.0, l * sq, cq, sq, l * cq, -sq, cq;
    IA[s - 1].noalias() += X.transpose() * Ia * X;
    pA[s - 1] += detail::XForceT(cq, sq, l, Spatial<double>(pa));
  }
  // outward: accelerations
  Vn<double, N> qdd;
  V3 a(0.0, -chain.gravity()[0], -chain.gravity()[1]);
  for (int i = 0; i < N; ++i) {
    const std::size_t s = static_cast<std::size_t>(i);
    a = detail::XMotion(t.C(i), t.S(i), i == 0 ? 0.0 : chain.lengths()[i - 1], a) + c[s];
    qdd[i] = (u[s] - U[s].dot(a)) * dinv[s];
    a[0] += qdd[i];
  }
  return qdd;
}

}  // namespace

ChainVector CalcForwardDynamicsAba(const PlanarChain& chain, const ChainVector& q,
                                   const ChainVector& qd, const ChainVector& tau) {
  CheckSize(chain, q, "q", "CalcForwardDynamicsAba");
  CheckSize(chain, qd, "qd", "CalcForwardDynamicsAba");
  CheckSize(chain, tau, "tau", "CalcForwardDynamicsAba");
  return WithLinks(chain.links(), [&](auto links) -> ChainVector {
    constexpr int N = decltype(links)::value;
    return Aba<N>(chain, Vn<double, N>(q), Vn<double, N>(qd), Vn<double, N>(tau));
  });
}

// ---- the Jacobian -----------------------------------------------------------------------------

namespace {

template <int N>
ChainForwardDynamicsJacobian ClosedFormJacobian(const PlanarChain& chain, ModelKind kind,
                                                const Vn<double, N>& q, const Vn<double, N>& qd,
                                                const Vn<double, N>& tau) {
  const ChainMatrix& A = chain.link_inertia_coefficients();
  const Eigen::Vector2d& g = chain.gravity();
  const ChainVector& w = chain.gravity_weights();
  Mn<double, N> factor;
  Vn<double, N> diag;
  const Vn<double, N> qdd =
      detail::ForwardDynamicsCrba<double, N>(chain, kind, q, qd, tau, &factor, &diag);
  ChainForwardDynamicsJacobian out;
  out.qdd = qdd;

  const JointTrig<double, N> t(q);
  Mn<double, N> cc, ss;  // cos, sin (th_j - th_i), j > i
  RelativeTrig(t, cc, ss);
  Vn<double, N> ct, st;  // cos, sin th_i
  AbsoluteTrig(t, ct, st);
  // dg_i/dth_i of the gravity torques in link angles, g_i = -w_i g . n(th_i)
  Vn<double, N> dg;
  for (int i = 0; i < N; ++i) dg[i] = w[i] * (g[0] * ct[i] + g[1] * st[i]);

  if (kind == ModelKind::kPaper) {
    // q''_i = rhs_i / d_ii: dq''_i = (drhs_i - q''_i dd_ii) / d_ii, with
    // dd_ii/dq_k = -2 sum_{a=i}^{k-1} sum_{b=k}^{N-1} a_ab sin(th_b - th_a) for k > i, else 0
    Mn<double, N> drhs = Mn<double, N>::Zero();
    drhs.diagonal() = -dg;
    JointFromLink<N>(drhs);
    for (int i = 0; i < N; ++i) drhs(i, i) -= chain.stiffness()[i];
    Mn<double, N> dq;
    for (int i = 0; i < N; ++i) {
      const double inv = 1.0 / diag[i];
      for (int k = 0; k < N; ++k) {
        double dd = 0.0;
        for (int a = i; a < k; ++a)
          for (int b = k; b < N; ++b) dd -= 2.0 * A(a, b) * ss(a, b);
        dq(i, k) = (drhs(i, k) - qdd[i] * dd) * inv;
      }
    }
    out.d_q = dq;
    out.d_qd = ChainMatrix::Zero(N, N);
    out.d_tau = ChainMatrix::Zero(N, N);
    for (int i = 0; i < N; ++i) {
      out.d_qd(i, i) = -chain.damping()[i] / diag[i];
      out.d_tau(i, i) = 1.0 / diag[i];
    }
    return out;
  }

  // link rates w = T q', link accelerations al = T q''
  Vn<double, N> lw, la;
  double sw = 0.0, sa = 0.0;
  for (int i = 0; i < N; ++i) {
    lw[i] = sw += qd[i];
    la[i] = sa += qdd[i];
  }
  // K = d(M al + b + g)/dth and B = db/dw in link angles, with Cc_ik = a_ik cos(th_k - th_i)
  // (symmetric) and S_ik = a_ik sin(th_k - th_i) (antisymmetric):
  //   K_ik = -S_ik al_k - Cc_ik w_k^2 (k != i),  K_ii = sum_{j != i} (S_ij al_j + Cc_ij w_j^2) +
  //   dg_i B_ik = -2 S_ik w_k (k != i),  B_ii = 0
  Mn<double, N> K, B;
  for (int i = 0; i < N; ++i) {
    double kii = dg[i];
    for (int k = 0; k < N; ++k) {
      if (k == i) continue;
      const double cik = A(i, k) * (k > i ? cc(i, k) : cc(k, i));
      const double sik = A(i, k) * (k > i ? ss(i, k) : -ss(k, i));
      const double w2 = lw[k] * lw[k];
      K(i, k) = -sik * la[k] - cik * w2;
      kii += sik * la[k] + cik * w2;
      B(i, k) = -2.0 * sik * lw[k];
    }
    K(i, i) = kii;
    B(i, i) = 0.0;
  }
  JointFromLink<N>(K);
  JointFromLink<N>(B);
  for (int i = 0; i < N; ++i) {
    K(i, i) += chain.stiffness()[i];
    B(i, i) += chain.damping()[i];
  }
  // D^-1 from the factor of the forward dynamics
  Mn<double, N> dinv = Mn<double, N>::Identity();
  for (int j = 0; j < N; ++j) {
    auto col = dinv.col(j);
    detail::LdltSolve<double, N>(factor, col);
  }
  out.d_tau = dinv;
  out.d_q = -dinv * K;
  out.d_qd = -dinv * B;
  return out;
}

}  // namespace

ChainForwardDynamicsJacobian CalcForwardDynamicsJacobian(const PlanarChain& chain, ModelKind kind,
                                                         const ChainVector& q,
                                                         const ChainVector& qd,
                                                         const ChainVector& tau) {
  CheckSize(chain, q, "q", "CalcForwardDynamicsJacobian");
  CheckSize(chain, qd, "qd", "CalcForwardDynamicsJacobian");
  CheckSize(chain, tau, "tau", "CalcForwardDynamicsJacobian");
  return WithLinks(chain.links(), [&](auto links) -> ChainForwardDynamicsJacobian {
    constexpr int N = decltype(links)::value;
    return ClosedFormJacobian<N>(chain, kind, Vn<double, N>(q), Vn<double, N>(qd),
                                 Vn<double, N>(tau));
  });
}

ChainForwardDynamicsJacobian CalcForwardDynamicsJacobianAutoDiff(const PlanarChain& chain,
                                                                 ModelKind kind,
                                                                 const ChainVector& q,
                                                                 const ChainVector& qd,
                                                                 const ChainVector& tau) {
  CheckSize(chain, q, "q", "CalcForwardDynamicsJacobianAutoDiff");
  CheckSize(chain, qd, "qd", "CalcForwardDynamicsJacobianAutoDiff");
  CheckSize(chain, tau, "tau", "CalcForwardDynamicsJacobianAutoDiff");
  return WithLinks(chain.links(), [&](auto links) -> ChainForwardDynamicsJacobian {
    constexpr int N = decltype(links)::value;
    return AutoDiffJacobian<N>(chain, kind, q, qd, tau);
  });
}

}  // namespace tcpfinger
