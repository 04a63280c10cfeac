// Planar chains of 1 to 6 links (planar_chain.hpp) against independent truth:
//   - N = 3: the closed forms of dynamics.hpp and kinematics.hpp (full and paper models);
//   - any N: this file's own Lagrangian, written from the links' centre-of-mass velocities and
//     angular rates (no formula shared with the library): the mass matrix is the Hessian of the
//     kinetic energy, the inverse dynamics satisfies the Euler-Lagrange equations (numeric
//     derivatives), the paper model is the diagonal of D, and an integrated motion with springs,
//     damping, gravity and a constant torque keeps E_kin + E_pot + E_damp - W_tau constant;
//   - CRBA + LDL^T against ABA; the exact Jacobian against central differences;
//   - bad input. MuJoCo as a peer: test_planar_chain_mujoco.cpp; no heap allocation:
//     test_planar_chain_allocation.cpp.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "chain_support.hpp"
#include "model_support.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/kinematics.hpp"
#include "tcpfinger/model/planar_chain.hpp"

namespace tcpfinger {
namespace {

using testing::RandomChainParams;
using testing::RandomChainVector;
using testing::Sci;
using Vec = ChainVector;
using Mat = ChainMatrix;
constexpr double kPi = std::numbers::pi;

template <class M>
double MaxAbs(const Eigen::MatrixBase<M>& a) {
  return a.cwiseAbs().maxCoeff();
}

// the three-link finger's parameters as per-link arrays
PlanarChainParams FromFinger(const FingerParams& f) {
  PlanarChainParams p;
  p.model = f.model;
  for (int i = 0; i < 3; ++i) {
    p.lengths.push_back(f.lengths[i]);
    p.com.push_back(f.com[i]);
    p.masses.push_back(f.masses[i]);
    p.inertias.push_back(f.inertias[i]);
    p.stiffness.push_back(f.stiffness[i]);
    p.damping.push_back(f.damping[i]);
    p.rest_angles.push_back(f.rest_angles[i]);
  }
  p.gravity = f.gravity;
  return p;
}

Eigen::Vector3d To3(const Vec& v) { return {v[0], v[1], v[2]}; }

// ---- this file's own Lagrangian of the chain, from the definitions ----------------------------
// Link i points along th_i = q_1 + ... + q_i; its centre of mass is at
// c_i = sum_{j<i} l_j u(th_j) + lc_i u(th_i), u = (cos, sin), and moves with
// v_i = sum_{j<i} l_j th'_j n(th_j) + lc_i th'_i n(th_i), n = (-sin, cos).
struct Lagrangian {
  const PlanarChainParams& p;
  int n() const { return static_cast<int>(p.lengths.size()); }

  double Kinetic(const Vec& q, const Vec& qd) const {
    double k = 0.0, th = 0.0, thd = 0.0;
    Eigen::Vector2d vj = Eigen::Vector2d::Zero();  // velocity of the joint of link i
    for (int i = 0; i < n(); ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      th += q[i];
      thd += qd[i];
      const Eigen::Vector2d nrm(-std::sin(th), std::cos(th));
      const Eigen::Vector2d vc = vj + p.com[s] * thd * nrm;
      k += 0.5 * p.masses[s] * vc.squaredNorm() + 0.5 * p.inertias[s] * thd * thd;
      vj += p.lengths[s] * thd * nrm;
    }
    return k;
  }
  double Gravity(const Vec& q) const {
    double pg = 0.0, th = 0.0;
    Eigen::Vector2d oj = Eigen::Vector2d::Zero();
    for (int i = 0; i < n(); ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      th += q[i];
      const Eigen::Vector2d u(std::cos(th), std::sin(th));
      pg -= p.masses[s] * p.gravity.dot(oj + p.com[s] * u);
      oj += p.lengths[s] * u;
    }
    return pg;
  }
  double Springs(const Vec& q) const {
    double e = 0.0;
    for (int i = 0; i < n(); ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      e += 0.5 * p.stiffness[s] * (q[i] - p.rest_angles[s]) * (q[i] - p.rest_angles[s]);
    }
    return e;
  }
  double Potential(const Vec& q) const { return Gravity(q) + Springs(q); }
  double Dissipation(const Vec& qd) const {  // q'^T c_d q', W
    double e = 0.0;
    for (int i = 0; i < n(); ++i) e += p.damping[static_cast<std::size_t>(i)] * qd[i] * qd[i];
    return e;
  }
};

// d f / d t by Richardson-extrapolated central differences (error O(h^4))
template <class F>
auto Derivative(const F& f, double h) {
  const auto d1 = ((f(h) - f(-h)) / (2.0 * h)).eval();
  const auto d2 = ((f(0.5 * h) - f(-0.5 * h)) / h).eval();
  return ((4.0 * d2 - d1) / 3.0).eval();
}
template <class F>
double DerivativeScalar(const F& f, double h) {
  const double d1 = (f(h) - f(-h)) / (2.0 * h);
  const double d2 = (f(0.5 * h) - f(-0.5 * h)) / h;
  return (4.0 * d2 - d1) / 3.0;
}

Vec Unit(int n, int k) {
  Vec e = Vec::Zero(n);
  e[k] = 1.0;
  return e;
}

// the worst entry-wise relative difference, each entry against max(|truth_ij|, 1e-3 * its row's
// largest |truth|) (as tests/test_jacobian.cpp)
double WorstRelative(const Mat& exact, const Mat& truth) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < truth.rows(); ++i) {
    const double row = truth.row(i).cwiseAbs().maxCoeff();
    for (Eigen::Index j = 0; j < truth.cols(); ++j) {
      const double scale = std::max(std::abs(truth(i, j)), 1e-3 * row);
      const double diff = std::abs(exact(i, j) - truth(i, j));
      if (scale == 0.0) {
        if (diff != 0.0) return std::numeric_limits<double>::infinity();
        continue;
      }
      worst = std::max(worst, diff / scale);
    }
  }
  return worst;
}

// ---- N = 3 against the closed forms -----------------------------------------------------------

struct FingerCase {
  std::string name;
  FingerParams finger;
};

std::vector<FingerCase> Fingers() {
  return {{"reference", testing::ReferenceConfig().finger}, {"skewed", testing::SkewedParams()}};
}

TEST(PlanarChainThreeLinks, DynamicsMatchTheClosedForms) {
  // every quantity to 1e-12 of its own scale; the accelerations, whose two solves (LDL^T here,
  // the adjugate there) differ by cond(D) times the rounding, to 1e-12 of |tau| / lambda_min(D)
  double worst_d = 0.0, worst_fd = 0.0, worst_aba = 0.0, worst_paper = 0.0, worst_e = 0.0;
  double worst_bias = 0.0, worst_id = 0.0;
  for (const FingerCase& c : Fingers()) {
    const FingerModel model(c.finger, TendonParams{});
    const PlanarChain chain(FromFinger(c.finger));
    ASSERT_EQ(chain.links(), 3);
    std::mt19937 rng(2801);
    for (int trial = 0; trial < 200; ++trial) {
      const Vec q = RandomChainVector(rng, 3, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, 3, -20.0, 20.0);
      const Vec tau = RandomChainVector(rng, 3, -0.02, 0.02);
      const Vec qdd_in = RandomChainVector(rng, 3, -500.0, 500.0);
      const Eigen::Vector3d q3 = To3(q), qd3 = To3(qd), tau3 = To3(tau);

      const Eigen::Matrix3d D3 = CalcMassMatrix(model, q3);
      const Mat D = CalcMassMatrix(chain, q);
      const double ed = MaxAbs(D - D3) / MaxAbs(D3);
      worst_d = std::max(worst_d, ed);
      EXPECT_LE(ed, 1e-12) << c.name;
      EXPECT_EQ(CalcMassMatrixDiagonal(chain, q), D.diagonal());

      const Eigen::Vector3d cor3 = CalcCoriolisTorques(model, q3, qd3);
      const Eigen::Vector3d grav3 = CalcGravityTorques(model, q3);
      const double bs = MaxAbs(cor3) + MaxAbs(grav3);
      const double eb = std::max({MaxAbs(To3(CalcBiasTorques(chain, q, qd)) - cor3 - grav3) / bs,
                                  MaxAbs(To3(CalcCoriolisTorques(chain, q, qd)) - cor3) / bs,
                                  MaxAbs(To3(CalcGravityTorques(chain, q)) - grav3) / bs});
      worst_bias = std::max(worst_bias, eb);
      EXPECT_LE(eb, 1e-12) << c.name;
      EXPECT_LE(MaxAbs(To3(CalcSpringTorques(chain, q)) - CalcSpringTorques(model, q3)), 1e-17);
      EXPECT_LE(MaxAbs(To3(CalcDampingTorques(chain, qd)) - CalcDampingTorques(model, qd3)), 1e-17);

      const Eigen::Vector3d id3 = CalcInverseDynamics(model, q3, qd3, To3(qdd_in));
      const double ids = MaxAbs(D3 * To3(qdd_in)) + bs + MaxAbs(CalcSpringTorques(model, q3)) +
                         MaxAbs(CalcDampingTorques(model, qd3));
      const double eid = MaxAbs(To3(CalcInverseDynamics(chain, q, qd, qdd_in)) - id3) / ids;
      worst_id = std::max(worst_id, eid);
      EXPECT_LE(eid, 1e-12) << c.name;

      // energies, to 1e-12 of the kinetic energy and of the potential's terms
      const double k3 = CalcKineticEnergy(model, q3, qd3);
      const double ek = std::abs(CalcKineticEnergy(chain, q, qd) - k3) / k3;
      const double ps = model.gravity_weights().sum() * c.finger.gravity.norm() +
                        0.5 * (q3 - c.finger.rest_angles).cwiseAbs2().dot(c.finger.stiffness);
      const double ep =
          std::abs(CalcPotentialEnergy(chain, q) - CalcPotentialEnergy(model, q3)) / ps;
      worst_e = std::max({worst_e, ek, ep});
      EXPECT_LE(ek, 1e-12) << c.name;
      EXPECT_LE(ep, 1e-12) << c.name;

      // forward dynamics: full (CRBA + LDL^T and ABA) and paper
      const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(D3).eigenvalues()[0];
      const Eigen::Vector3d full3 = CalcForwardDynamics(model, ModelKind::kFull, q3, qd3, tau3);
      const Eigen::Vector3d rhs3 = D3 * full3;
      const double as = std::max(MaxAbs(full3), (MaxAbs(tau3) + MaxAbs(rhs3) + bs) / lmin);
      const double ef =
          MaxAbs(To3(CalcForwardDynamics(chain, ModelKind::kFull, q, qd, tau)) - full3) / as;
      const double ea = MaxAbs(To3(CalcForwardDynamicsAba(chain, q, qd, tau)) - full3) / as;
      worst_fd = std::max(worst_fd, ef);
      worst_aba = std::max(worst_aba, ea);
      EXPECT_LE(ef, 1e-12) << c.name;
      EXPECT_LE(ea, 1e-12) << c.name;
      const Eigen::Vector3d paper3 = CalcForwardDynamics(model, ModelKind::kPaper, q3, qd3, tau3);
      const double eps =
          MaxAbs(To3(CalcForwardDynamics(chain, ModelKind::kPaper, q, qd, tau)) - paper3) /
          MaxAbs(paper3);
      worst_paper = std::max(worst_paper, eps);
      EXPECT_LE(eps, 1e-12) << c.name;
    }
  }
  RecordProperty("worst_mass_matrix", Sci(worst_d));
  RecordProperty("worst_bias", Sci(worst_bias));
  RecordProperty("worst_inverse_dynamics", Sci(worst_id));
  RecordProperty("worst_energy", Sci(worst_e));
  RecordProperty("worst_forward_crba", Sci(worst_fd));
  RecordProperty("worst_forward_aba", Sci(worst_aba));
  RecordProperty("worst_forward_paper", Sci(worst_paper));
  std::printf(
      "N = 3 vs closed forms: D %.2g, bias %.2g, ID %.2g, energies %.2g, FD %.2g (ABA "
      "%.2g), paper %.2g\n",
      worst_d, worst_bias, worst_id, worst_e, worst_fd, worst_aba, worst_paper);
}

TEST(PlanarChainThreeLinks, JacobianMatchesTheClosedForm) {
  double worst = 0.0, worst_ad = 0.0;
  for (const FingerCase& c : Fingers()) {
    for (ModelKind kind : {ModelKind::kFull, ModelKind::kPaper}) {
      const FingerModel model(c.finger, TendonParams{});
      const PlanarChain chain(FromFinger(c.finger));
      std::mt19937 rng(2802);
      for (int trial = 0; trial < 100; ++trial) {
        const Vec q = RandomChainVector(rng, 3, -kPi, kPi);
        const Vec qd = RandomChainVector(rng, 3, -20.0, 20.0);
        const Vec tau = RandomChainVector(rng, 3, -0.02, 0.02);
        const ForwardDynamicsJacobian j3 =
            CalcForwardDynamicsJacobian(model, kind, To3(q), To3(qd), To3(tau));
        for (bool ad : {false, true}) {
          const ChainForwardDynamicsJacobian j =
              ad ? CalcForwardDynamicsJacobianAutoDiff(chain, kind, q, qd, tau)
                 : CalcForwardDynamicsJacobian(chain, kind, q, qd, tau);
          const double e =
              std::max({WorstRelative(j.d_q, Mat(j3.d_q)), WorstRelative(j.d_qd, Mat(j3.d_qd)),
                        WorstRelative(j.d_tau, Mat(j3.d_tau))});
          (ad ? worst_ad : worst) = std::max(ad ? worst_ad : worst, e);
          EXPECT_LE(e, 1e-12) << c.name << (ad ? " autodiff" : " closed form") << " kind "
                              << static_cast<int>(kind);
          EXPECT_LE(MaxAbs(To3(j.qdd) - j3.qdd), 1e-11 * MaxAbs(j3.qdd));
        }
      }
    }
  }
  RecordProperty("worst_closed_form", Sci(worst));
  RecordProperty("worst_autodiff", Sci(worst_ad));
  std::printf("N = 3 Jacobian vs closed form: closed form %.2g, autodiff %.2g\n", worst, worst_ad);
}

TEST(PlanarChainThreeLinks, KinematicsMatchTheClosedForms) {
  const FingerModel model(testing::SkewedParams(), TendonParams{});
  const PlanarChain chain(FromFinger(testing::SkewedParams()));
  std::mt19937 rng(2803);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec q = RandomChainVector(rng, 3, -kPi, kPi);
    const Eigen::Vector3d q3 = To3(q);
    EXPECT_LE(MaxAbs(Eigen::Matrix<double, 2, 4>(CalcJointPositions(chain, q)) -
                     CalcJointPositions(model, q3)),
              1e-16);
    EXPECT_LE(MaxAbs(Eigen::Matrix<double, 2, 3>(CalcComPositions(chain, q)) -
                     CalcComPositions(model, q3)),
              1e-16);
    EXPECT_LE(MaxAbs(CalcFingertipPosition(chain, q) - CalcFingertipPosition(model, q3)), 1e-16);
    const Eigen::Vector2d p = RandomChainVector(rng, 2, -0.05, 0.05);
    for (int link = 0; link < 3; ++link) {
      EXPECT_LE(MaxAbs(Eigen::Matrix<double, 2, 3>(CalcPointJacobian(chain, q, link, p)) -
                       CalcPointJacobian(model, q3, link, p)),
                1e-16);
      EXPECT_LE(MaxAbs(Eigen::Matrix<double, 2, 3>(CalcComJacobian(chain, q, link)) -
                       CalcComJacobian(model, q3, link)),
                1e-16);
    }
    EXPECT_LE(MaxAbs(Eigen::Matrix<double, 2, 3>(CalcFingertipJacobian(chain, q)) -
                     CalcFingertipJacobian(model, q3)),
              1e-16);
  }
}

// ---- any N against the independent derivation -------------------------------------------------

constexpr int kSizes[] = {1, 2, 3, 4, 5, 6};

TEST(PlanarChain, KinematicsAgainstGeometryAndFiniteDifferences) {
  std::mt19937 rng(2804);
  for (int n : kSizes) {
    for (int trial = 0; trial < 10; ++trial) {
      const PlanarChainParams p = RandomChainParams(n, rng);
      const PlanarChain chain(p);
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
      const ChainPoints o = CalcJointPositions(chain, q);
      ASSERT_EQ(o.cols(), n + 1);
      EXPECT_EQ(o.col(0), Eigen::Vector2d::Zero());
      const Vec th = CalcLinkAngles(chain, q);
      for (int i = 0; i < n; ++i) {
        // link i runs from joint i to joint i+1 with length l_i at the angle th_i
        const Eigen::Vector2d d = o.col(i + 1) - o.col(i);
        EXPECT_NEAR(d.norm(), p.lengths[static_cast<std::size_t>(i)], 1e-16);
        EXPECT_NEAR(std::remainder(std::atan2(d.y(), d.x()) - th[i], 2 * kPi), 0.0, 1e-12);
      }
      EXPECT_EQ(CalcFingertipPosition(chain, q), Eigen::Vector2d(o.col(n)));

      // the centres of mass move with the velocities of CalcComVelocities and the Jacobians
      const ChainPoints v = CalcComVelocities(chain, q, qd);
      const auto com_along = [&](double t) {
        return Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 6>(
            CalcComPositions(chain, q + t * qd));
      };
      const auto v_num = Derivative(com_along, 1e-4);
      EXPECT_LE(MaxAbs(v - v_num), 1e-10 * MaxAbs(v_num));
      for (int link = 0; link < n; ++link)
        EXPECT_LE((CalcComJacobian(chain, q, link) * qd - v.col(link)).norm(),
                  1e-15 * MaxAbs(v) + 1e-300);

      // a point fixed to link k (off its axis), and the fingertip: Jacobian columns vs differences
      const int k = static_cast<int>(rng() % static_cast<unsigned>(n));
      const Eigen::Vector2d local = RandomChainVector(rng, 2, -0.01, 0.03);
      const auto point = [&](const Vec& qq) -> Eigen::Vector2d {
        const ChainPoints oo = CalcJointPositions(chain, qq);
        const double a = CalcLinkAngles(chain, qq)[k];
        return oo.col(k) + Eigen::Rotation2Dd(a) * local;
      };
      const ChainPointJacobian J = CalcPointJacobian(chain, q, k, point(q));
      const ChainPointJacobian Jt = CalcFingertipJacobian(chain, q);
      for (int j = 0; j < n; ++j) {
        const Eigen::Vector2d col =
            Derivative([&](double h) { return point(q + h * Unit(n, j)); }, 1e-4);
        EXPECT_LE((J.col(j) - col).norm(), 1e-10 * 0.2) << "n " << n << " link " << k;
        const Eigen::Vector2d colt = Derivative(
            [&](double h) { return CalcFingertipPosition(chain, q + h * Unit(n, j)); }, 1e-4);
        EXPECT_LE((Jt.col(j) - colt).norm(), 1e-10 * 0.2);
      }
    }
  }
}

TEST(PlanarChain, MassMatrixIsTheHessianOfTheKineticEnergy) {
  std::mt19937 rng(2805);
  double worst = 0.0, worst_k = 0.0;
  for (int n : kSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PlanarChainParams p = RandomChainParams(n, rng);
      const PlanarChain chain(p);
      const Lagrangian L{p};
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
      const Mat D = CalcMassMatrix(chain, q);
      EXPECT_EQ(D, D.transpose());
      EXPECT_EQ(CalcMassMatrixDiagonal(chain, q), D.diagonal());
      EXPECT_EQ(D.llt().info(), Eigen::Success);
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat>(D).eigenvalues()[0], 0.0);
      // K is quadratic in q': its second central difference with step h is exact but for
      // rounding
      const double h = 1.0;
      Mat H(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const Vec ei = h * Unit(n, i), ej = h * Unit(n, j);
          H(i, j) = (L.Kinetic(q, qd + ei + ej) - L.Kinetic(q, qd + ei - ej) -
                     L.Kinetic(q, qd - ei + ej) + L.Kinetic(q, qd - ei - ej)) /
                    (4.0 * h * h);
        }
      const double e = MaxAbs(D - H) / MaxAbs(D);
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-10) << "n " << n;
      const double k = L.Kinetic(q, qd);
      const double ek = std::max(std::abs(CalcKineticEnergy(chain, q, qd) - k),
                                 std::abs(0.5 * qd.dot(D * qd) - k)) /
                        k;
      worst_k = std::max(worst_k, ek);
      EXPECT_LE(ek, 1e-13) << "n " << n;
      EXPECT_NEAR(CalcPotentialEnergy(chain, q), L.Potential(q),
                  1e-13 * (std::abs(L.Gravity(q)) + L.Springs(q)));
    }
  }
  RecordProperty("worst_hessian", Sci(worst));
  RecordProperty("worst_kinetic_energy", Sci(worst_k));
}

TEST(PlanarChain, InverseDynamicsSatisfiesTheEulerLagrangeEquations) {
  // d/dt dL/dq' - dL/dq + c_d q' = tau along q(t) = q + t q' + t^2/2 q'', q'(t) = q' + t q'':
  // dK/dq' by a central difference in q' (exact for a quadratic, step 1 rad/s), the rest by
  // Richardson-extrapolated central differences
  std::mt19937 rng(2806);
  double worst = 0.0, worst_g = 0.0, worst_inv = 0.0;
  for (int n : kSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PlanarChainParams p = RandomChainParams(n, rng);
      const PlanarChain chain(p);
      const Lagrangian L{p};
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
      const Vec qdd = RandomChainVector(rng, n, -300.0, 300.0);
      const auto momentum = [&](const Vec& qq, const Vec& vv) {
        Vec m(n);
        for (int k = 0; k < n; ++k)
          m[k] = (L.Kinetic(qq, vv + Unit(n, k)) - L.Kinetic(qq, vv - Unit(n, k))) / 2.0;
        return m;
      };
      const Vec dmom = Derivative(
          [&](double t) { return momentum(q + t * qd + 0.5 * t * t * qdd, qd + t * qdd); }, 1e-4);
      Vec dLdq(n), dPg(n);
      for (int k = 0; k < n; ++k) {
        dLdq[k] = DerivativeScalar(
            [&](double h) {
              const Vec qq = q + h * Unit(n, k);
              return L.Kinetic(qq, qd) - L.Potential(qq);
            },
            1e-4);
        dPg[k] = DerivativeScalar([&](double h) { return L.Gravity(q + h * Unit(n, k)); }, 1e-4);
      }
      Vec el = dmom - dLdq;
      for (int k = 0; k < n; ++k) el[k] += p.damping[static_cast<std::size_t>(k)] * qd[k];
      const Vec id = CalcInverseDynamics(chain, q, qd, qdd);
      const Mat D = CalcMassMatrix(chain, q);
      const Vec bias = CalcBiasTorques(chain, q, qd);
      const double scale = MaxAbs(D * qdd) + MaxAbs(bias) + MaxAbs(CalcSpringTorques(chain, q)) +
                           MaxAbs(CalcDampingTorques(chain, qd));
      const double e = MaxAbs(id - el) / scale;
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-8) << "n " << n;
      const double eg = MaxAbs(CalcGravityTorques(chain, q) - dPg) / MaxAbs(dPg);
      worst_g = std::max(worst_g, eg);
      EXPECT_LE(eg, 1e-8) << "n " << n;

      // the pieces add up: ID = D q'' + bias + springs + damping, and FD inverts ID (both ways)
      const Vec sum = D * qdd + bias + CalcSpringTorques(chain, q) + CalcDampingTorques(chain, qd);
      EXPECT_LE(MaxAbs(sum - id), 1e-13 * scale);
      EXPECT_LE(MaxAbs(CalcGravityTorques(chain, q) -
                       (CalcBiasTorques(chain, q, qd) - CalcCoriolisTorques(chain, q, qd))),
                1e-13 * scale);
      // the torques' rounding (eps of their scale) through D^-1
      const double acc_scale = scale * D.inverse().norm();
      const double ecrba =
          MaxAbs(CalcForwardDynamics(chain, ModelKind::kFull, q, qd, id) - qdd) / acc_scale;
      const double eaba = MaxAbs(CalcForwardDynamicsAba(chain, q, qd, id) - qdd) / acc_scale;
      worst_inv = std::max({worst_inv, ecrba, eaba});
      EXPECT_LE(ecrba, 1e-14) << "n " << n;
      EXPECT_LE(eaba, 1e-14) << "n " << n;
    }
  }
  RecordProperty("worst_forward_of_inverse", Sci(worst_inv));
  RecordProperty("worst_euler_lagrange", Sci(worst));
  RecordProperty("worst_gravity_gradient", Sci(worst_g));
  std::printf("Euler-Lagrange vs RNEA: %.2g; gravity torques vs dP/dq: %.2g; FD(ID) %.2g\n", worst,
              worst_g, worst_inv);
}

TEST(PlanarChain, CoriolisPowerIsHalfTheInertiaRate) {
  // q'^T C(q, q') q' = 1/2 q'^T D'(q) q' (D' - 2C skew-symmetric), D' by differences along q'
  std::mt19937 rng(2807);
  for (int n : kSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PlanarChain chain(RandomChainParams(n, rng));
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
      const Mat Dd = Derivative([&](double t) { return CalcMassMatrix(chain, q + t * qd); }, 1e-4);
      const double lhs = qd.dot(CalcCoriolisTorques(chain, q, qd));
      const double rhs = 0.5 * qd.dot(Dd * qd);
      EXPECT_NEAR(lhs, rhs, 1e-9 * qd.squaredNorm() * MaxAbs(Dd) + 1e-300) << "n " << n;
    }
  }
}

TEST(PlanarChain, PaperModelIsTheDiagonalOfD) {
  std::mt19937 rng(2808);
  for (int n : kSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PlanarChainParams p = RandomChainParams(n, rng, ModelKind::kPaper);
      const PlanarChain chain(p);
      const Lagrangian L{p};
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
      const Vec tau = RandomChainVector(rng, n, -0.02, 0.02);
      const Mat D = CalcMassMatrix(chain, q);
      Vec expect(n);
      for (int k = 0; k < n; ++k) {
        const double dP =
            DerivativeScalar([&](double h) { return L.Potential(q + h * Unit(n, k)); }, 1e-4);
        expect[k] = (tau[k] - dP - p.damping[static_cast<std::size_t>(k)] * qd[k]) / D(k, k);
      }
      const Vec got = CalcForwardDynamics(chain, q, qd, tau);  // the chain's own kind: paper
      EXPECT_LE(MaxAbs(got - expect), 1e-8 * MaxAbs(expect)) << "n " << n;
      // and nothing of the off-diagonal inertia or the Coriolis torques: q' enters by damping only
      const Vec still = CalcForwardDynamics(chain, q, Vec::Zero(n), tau);
      for (int k = 0; k < n; ++k)
        EXPECT_NEAR(got[k] - still[k], -p.damping[static_cast<std::size_t>(k)] * qd[k] / D(k, k),
                    1e-12 * MaxAbs(got));
    }
  }
}

TEST(PlanarChain, AbaAgreesWithCrba) {
  std::mt19937 rng(2809);
  double worst = 0.0;
  for (int n : kSizes) {
    for (int trial = 0; trial < 50; ++trial) {
      const PlanarChain chain(RandomChainParams(n, rng));
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -20.0, 20.0);
      const Vec tau = RandomChainVector(rng, n, -0.02, 0.02);
      const Vec crba = CalcForwardDynamicsCrba(chain, ModelKind::kFull, q, qd, tau);
      const Vec aba = CalcForwardDynamicsAba(chain, q, qd, tau);
      const Mat D = CalcMassMatrix(chain, q);
      const double cond = D.norm() * D.inverse().norm();
      const double e = MaxAbs(crba - aba) / (cond * MaxAbs(crba));
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-14) << "n " << n;
    }
  }
  RecordProperty("worst_over_condition", Sci(worst));
}

TEST(PlanarChain, EnergyBalanceOfIntegratedMotion) {
  // RK4 at a fixed step on x = (q, q', E_damp, W_tau) with a constant torque: the independent
  // E_kin + E_pot + E_damp - W_tau stays constant to the integrator's error, which falls as h^4
  // (a wrong term of the dynamics would leave an imbalance that no step size removes)
  std::mt19937 rng(2810);
  for (int n : kSizes) {
    const PlanarChainParams p = RandomChainParams(n, rng);
    const PlanarChain chain(p);
    const Lagrangian L{p};
    const Vec tau = RandomChainVector(rng, n, -0.005, 0.005);
    const Vec q0 = RandomChainVector(rng, n, -1.0, 1.0);
    const Vec qd0 = RandomChainVector(rng, n, -10.0, 10.0);
    struct X {
      Vec q, qd;
      double damp, work;
    };
    const auto f = [&](const X& x) {
      return X{x.qd, CalcForwardDynamics(chain, x.q, x.qd, tau), L.Dissipation(x.qd),
               tau.dot(x.qd)};
    };
    const auto add = [](const X& x, double h, const X& k) {
      return X{x.q + h * k.q, x.qd + h * k.qd, x.damp + h * k.damp, x.work + h * k.work};
    };
    const auto energy = [&](const X& s) {
      return L.Kinetic(s.q, s.qd) + L.Potential(s.q) + s.damp - s.work;
    };
    struct Run {
      double drift = 0.0, scale = 0.0, travel = 0.0, damp = 0.0;
    };
    const auto run = [&](double h) {
      X x{q0, qd0, 0.0, 0.0};
      const double e0 = energy(x);
      Run r;
      const long steps = std::lround(1.0 / h);  // 1 s
      for (long step = 0; step < steps; ++step) {
        const X k1 = f(x), k2 = f(add(x, 0.5 * h, k1)), k3 = f(add(x, 0.5 * h, k2)),
                k4 = f(add(x, h, k3));
        x = X{x.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q),
              x.qd + h / 6 * (k1.qd + 2 * k2.qd + 2 * k3.qd + k4.qd),
              x.damp + h / 6 * (k1.damp + 2 * k2.damp + 2 * k3.damp + k4.damp),
              x.work + h / 6 * (k1.work + 2 * k2.work + 2 * k3.work + k4.work)};
        r.drift = std::max(r.drift, std::abs(energy(x) - e0));
        r.scale = std::max({r.scale, L.Kinetic(x.q, x.qd), x.damp});
        r.travel = std::max(r.travel, MaxAbs(x.q - q0));
      }
      r.damp = x.damp;
      return r;
    };
    const Run coarse = run(2e-5), fine = run(1e-5);
    EXPECT_LE(coarse.drift, 1e-8 * coarse.scale) << "n " << n;
    EXPECT_LE(fine.drift, 1e-9 * fine.scale) << "n " << n;
    // fourth order: halving the step divides the drift by about 16 (at least 8), unless it is
    // already at rounding level
    EXPECT_LE(fine.drift, std::max(coarse.drift / 8.0, 1e-12 * fine.scale)) << "n " << n;
    // the motion is not trivial: the dampers took a good part of the energy, the joints moved
    EXPECT_GT(fine.damp, 0.1 * L.Kinetic(q0, qd0)) << "n " << n;
    EXPECT_GT(fine.travel, 0.2) << "n " << n;
    RecordProperty("relative_drift_n" + std::to_string(n), Sci(fine.drift / fine.scale));
    std::printf(
        "n %d: energy drift %.2g (h = 2e-5 s), %.2g (h = 1e-5 s) of %.2g J (dissipated %.2g J), "
        "max travel %.2f rad\n",
        n, coarse.drift, fine.drift, fine.scale, fine.damp, fine.travel);
  }
}

// ---- the Jacobian -----------------------------------------------------------------------------

using Wide = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 18>;

Wide Packed(const ChainForwardDynamicsJacobian& j) {
  const Eigen::Index n = j.qdd.size();
  Wide w(n, 3 * n);
  w.leftCols(n) = j.d_q;
  w.middleCols(n, n) = j.d_qd;
  w.rightCols(n) = j.d_tau;
  return w;
}

double WorstRelativeWide(const Wide& exact, const Wide& truth) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < truth.rows(); ++i) {
    const double row = truth.row(i).cwiseAbs().maxCoeff();
    for (Eigen::Index j = 0; j < truth.cols(); ++j) {
      const double scale = std::max(std::abs(truth(i, j)), 1e-3 * row);
      worst = std::max(worst, std::abs(exact(i, j) - truth(i, j)) / scale);
    }
  }
  return worst;
}

TEST(PlanarChainJacobian, ExactAgainstCentralDifferences) {
  std::mt19937 rng(2811);
  for (ModelKind kind : {ModelKind::kFull, ModelKind::kPaper}) {
    for (int n : kSizes) {
      double worst_cf = 0.0, worst_ad = 0.0, worst_ab = 0.0;
      for (int trial = 0; trial < 20; ++trial) {
        const PlanarChain chain(RandomChainParams(n, rng, kind));
        const Vec q = RandomChainVector(rng, n, -kPi, kPi);
        const Vec qd = RandomChainVector(rng, n, -5.0, 5.0);
        const Vec tau = RandomChainVector(rng, n, -0.02, 0.02);
        Wide num(n, 3 * n);
        for (int j = 0; j < 3 * n; ++j) {
          const double h = j < 2 * n ? 1e-3 : 1e-6;
          num.col(j) = Derivative(
              [&](double d) {
                Vec a = q, b = qd, c = tau;
                (j < n ? a[j] : j < 2 * n ? b[j - n] : c[j - 2 * n]) += d;
                return CalcForwardDynamics(chain, kind, a, b, c);
              },
              h);
        }
        const ChainForwardDynamicsJacobian cf =
            CalcForwardDynamicsJacobian(chain, kind, q, qd, tau);
        const ChainForwardDynamicsJacobian ad =
            CalcForwardDynamicsJacobianAutoDiff(chain, kind, q, qd, tau);
        const Vec qdd = CalcForwardDynamics(chain, kind, q, qd, tau);
        EXPECT_EQ(cf.qdd, qdd);  // the same code, bit for bit
        EXPECT_LE(MaxAbs(ad.qdd - qdd), 1e-13 * MaxAbs(qdd));
        worst_cf = std::max(worst_cf, WorstRelativeWide(Packed(cf), num));
        worst_ad = std::max(worst_ad, WorstRelativeWide(Packed(ad), num));
        worst_ab = std::max(worst_ab, WorstRelativeWide(Packed(cf), Packed(ad)));
      }
      const std::string what =
          std::string(kind == ModelKind::kFull ? "full" : "paper") + " n " + std::to_string(n);
      EXPECT_LE(worst_cf, 1e-7) << what;
      EXPECT_LE(worst_ad, 1e-7) << what;
      EXPECT_LE(worst_ab, 1e-11) << what;
      RecordProperty("closed_form_" + std::string(kind == ModelKind::kFull ? "full" : "paper") +
                         "_n" + std::to_string(n),
                     Sci(worst_cf));
      std::printf("%s: closed form %.2g, autodiff %.2g vs differences; between them %.2g\n",
                  what.c_str(), worst_cf, worst_ad, worst_ab);
    }
  }
}

// ---- bad input --------------------------------------------------------------------------------

std::string MessageOf(const PlanarChainParams& p, const std::string& context = "finger") {
  try {
    const PlanarChain chain(p, context);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

PlanarChainParams Resized(PlanarChainParams p, std::vector<double> PlanarChainParams::*array,
                          std::size_t n) {
  (p.*array).resize(n, 0.001);
  return p;
}

TEST(PlanarChain, BadInputNamesTheArrays) {
  std::mt19937 rng(2812);
  const PlanarChainParams three = RandomChainParams(3, rng);
  EXPECT_EQ(MessageOf(three), "(no error)");

  EXPECT_EQ(MessageOf(PlanarChainParams{}),
            "finger: 0 links (lengths, com, masses, inertias, stiffness, damping, rest_angles "
            "have 0 entries): expected 1 to 6 links, one entry per link in each array");
  EXPECT_EQ(MessageOf(RandomChainParams(7, rng), "hand.toml: [finger]"),
            "hand.toml: [finger]: 7 links (lengths, com, masses, inertias, stiffness, damping, "
            "rest_angles have 7 entries): expected 1 to 6 links, one entry per link in each array");
  EXPECT_EQ(MessageOf(RandomChainParams(6, rng)), "(no error)");
  EXPECT_EQ(MessageOf(RandomChainParams(1, rng)), "(no error)");

  PlanarChainParams two_odd = Resized(three, &PlanarChainParams::masses, 2);
  two_odd = Resized(two_odd, &PlanarChainParams::damping, 4);
  EXPECT_EQ(MessageOf(two_odd),
            "finger: the per-link arrays disagree in length: masses has 2 entries and damping has "
            "4 entries, but lengths, com, inertias, stiffness, rest_angles have 3 (expected one "
            "entry per link in every array)");
  EXPECT_EQ(MessageOf(Resized(three, &PlanarChainParams::lengths, 4)),
            "finger: the per-link arrays disagree in length: lengths has 4 entries, but com, "
            "masses, inertias, stiffness, damping, rest_angles have 3 (expected one entry per "
            "link in every array)");
  EXPECT_EQ(MessageOf(Resized(three, &PlanarChainParams::rest_angles, 1)),
            "finger: the per-link arrays disagree in length: rest_angles has 1 entry, but "
            "lengths, com, masses, inertias, stiffness, damping have 3 (expected one entry per "
            "link in every array)");

  // out-of-range entries, named with their index
  PlanarChainParams bad = three;
  bad.masses[1] = -0.002;
  EXPECT_EQ(MessageOf(bad), "finger: masses[1] = -0.002: expected a positive mass in kg");
  bad = three;
  bad.com[2] = 2 * bad.lengths[2];
  EXPECT_NE(MessageOf(bad).find("finger: com[2] = "), std::string::npos) << MessageOf(bad);
  bad = three;
  bad.lengths[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(MessageOf(bad), "finger: lengths[0] = nan: expected a positive length in m");
  bad = three;
  bad.damping[0] = -1.0;
  EXPECT_EQ(MessageOf(bad), "finger: damping[0] = -1: expected a damping >= 0 in N m s/rad");
  bad = three;
  bad.gravity = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(MessageOf(bad), "finger: gravity = [0, inf]: expected a finite vector in m/s^2");

  // a state of the wrong size is refused, not read out of bounds
  const PlanarChain chain(three);
  EXPECT_THROW(CalcMassMatrix(chain, Vec::Zero(4)), Error);
  EXPECT_THROW(CalcForwardDynamics(chain, Vec::Zero(3), Vec::Zero(2), Vec::Zero(3)), Error);
  EXPECT_THROW(CalcPointJacobian(chain, Vec::Zero(3), 3, Eigen::Vector2d::Zero()), Error);
}

}  // namespace
}  // namespace tcpfinger
