// Planar chains of 1, 2, 4, 5 and 6 links against MuJoCo 2.2.2 (Debian libmujoco-dev), an
// independent simulator with its own recursive algorithms (CRB mass matrix, RNE bias forces):
// the same chain written here as MJCF (nested bodies, one z hinge each with stiffness,
// springref and damping, gravity in the plane, no contacts), then
//   (a) the mass matrix and bias forces at random states, to 1e-12 of their scale;
//   (b) 1.5 s of motion from a random state under springs, damping, gravity in a random in-plane
//       direction and a constant joint torque (qfrc_applied): MuJoCo's RK4 against a classic
//       RK4 on CalcForwardDynamics, to 1e-7 rad, with MuJoCo's own step error (dt against dt/2)
//       below 1e-8 rad so that the comparison measures the models, not the integrators.
// (N = 3 is the exporter's finger, tested in test_mujoco.cpp.)
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "chain_support.hpp"
#include "model_support.hpp"
#include "mujoco_support.hpp"
#include "tcpfinger/model/planar_chain.hpp"

namespace tcpfinger {
namespace {

using testing::DataPtr;
using testing::LoadMjcf;
using testing::ModelPtr;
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

// The chain as MJCF: body i's frame at joint i with x along the link (all links along +x at
// q = 0), so that qpos are tcpfinger's q (q1 absolute, the others relative); only Izz of
// diaginertia matters for z hinges; <compiler angle="radian"/> for springref.
std::string ChainMjcf(const PlanarChainParams& p, double timestep) {
  const auto num = [](double x) { return fmt::format("{:.17g}", x); };
  std::string o = "<mujoco model=\"chain\">\n";
  o += "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  o += fmt::format("  <option timestep=\"{}\" integrator=\"RK4\" gravity=\"{} {} 0\">\n",
                   num(timestep), num(p.gravity[0]), num(p.gravity[1]));
  o += "    <flag contact=\"disable\"/>\n  </option>\n  <worldbody>\n";
  const std::size_t n = p.lengths.size();
  std::string indent = "    ";
  for (std::size_t i = 0; i < n; ++i) {
    o += fmt::format("{}<body name=\"link{}\" pos=\"{} 0 0\">\n", indent, i + 1,
                     num(i == 0 ? 0.0 : p.lengths[i - 1]));
    o += fmt::format(
        "{}  <joint name=\"q{}\" type=\"hinge\" axis=\"0 0 1\" pos=\"0 0 0\" stiffness=\"{}\" "
        "springref=\"{}\" damping=\"{}\"/>\n",
        indent, i + 1, num(p.stiffness[i]), num(p.rest_angles[i]), num(p.damping[i]));
    o += fmt::format("{}  <inertial pos=\"{} 0 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>\n",
                     indent, num(p.com[i]), num(p.masses[i]), num(p.inertias[i]),
                     num(p.inertias[i]), num(p.inertias[i]));
    indent += "  ";
  }
  for (std::size_t i = 0; i < n; ++i) {
    indent.resize(indent.size() - 2);
    o += indent + "</body>\n";
  }
  o += "  </worldbody>\n</mujoco>\n";
  return o;
}

constexpr int kSizes[] = {1, 2, 4, 5, 6};

Vec FromMj(const mjtNum* v, int n) {
  Vec out(n);
  for (int i = 0; i < n; ++i) out[i] = v[i];
  return out;
}

TEST(PlanarChainMuJoCo, MassMatrixAndBiasMatchAtRandomStates) {
  std::mt19937 rng(2821);
  double worst_m = 0.0, worst_b = 0.0, worst_p = 0.0;
  for (int n : kSizes) {
    const PlanarChainParams p = RandomChainParams(n, rng);
    const PlanarChain chain(p);
    std::string err;
    ModelPtr m = LoadMjcf(ChainMjcf(p, 1e-4), &err);
    ASSERT_TRUE(m) << err;
    ASSERT_EQ(m->nv, n);
    DataPtr d(mj_makeData(m.get()));
    for (int trial = 0; trial < 50; ++trial) {
      const Vec q = RandomChainVector(rng, n, -kPi, kPi);
      const Vec qd = RandomChainVector(rng, n, -20.0, 20.0);
      for (int i = 0; i < n; ++i) {
        d->qpos[i] = q[i];
        d->qvel[i] = qd[i];
      }
      mj_forward(m.get(), d.get());
      std::vector<mjtNum> full(static_cast<std::size_t>(n * n));
      mj_fullM(m.get(), full.data(), d->qM);
      Mat Dmj(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) Dmj(i, j) = full[static_cast<std::size_t>(n * i + j)];
      const Mat D = CalcMassMatrix(chain, q);
      const double em = MaxAbs(Dmj - D) / MaxAbs(D);
      worst_m = std::max(worst_m, em);
      EXPECT_LE(em, 1e-12) << "n " << n;
      const Vec bias = CalcBiasTorques(chain, q, qd);
      const double bs =
          MaxAbs(CalcCoriolisTorques(chain, q, qd)) + MaxAbs(CalcGravityTorques(chain, q));
      const double eb = MaxAbs(FromMj(d->qfrc_bias, n) - bias) / bs;
      worst_b = std::max(worst_b, eb);
      EXPECT_LE(eb, 1e-12) << "n " << n;
      const Vec passive = -(CalcSpringTorques(chain, q) + CalcDampingTorques(chain, qd));
      const double ep = MaxAbs(FromMj(d->qfrc_passive, n) - passive) / MaxAbs(passive);
      worst_p = std::max(worst_p, ep);
      EXPECT_LE(ep, 1e-14) << "n " << n;
    }
  }
  RecordProperty("worst_mass_matrix", Sci(worst_m));
  RecordProperty("worst_bias", Sci(worst_b));
  RecordProperty("worst_passive", Sci(worst_p));
}

// MuJoCo's RK4 from (q0, qd0) under the constant torque tau, q sampled every `every` steps
std::vector<Vec> RunMujoco(const PlanarChainParams& p, double dt, const Vec& q0, const Vec& qd0,
                           const Vec& tau, long steps, long every) {
  std::string err;
  ModelPtr m = LoadMjcf(ChainMjcf(p, dt), &err);
  EXPECT_TRUE(m) << err;
  if (!m) return {};
  DataPtr d(mj_makeData(m.get()));
  const int n = static_cast<int>(q0.size());
  for (int i = 0; i < n; ++i) {
    d->qpos[i] = q0[i];
    d->qvel[i] = qd0[i];
    d->qfrc_applied[i] = tau[i];
  }
  std::vector<Vec> out{q0};
  for (long s = 1; s <= steps; ++s) {
    mj_step(m.get(), d.get());
    if (s % every == 0) out.push_back(FromMj(d->qpos, n));
  }
  EXPECT_EQ(testing::DataWarnings(d.get()), 0);
  return out;
}

// classic RK4 on x = (q, q') with tcpfinger's forward dynamics
std::vector<Vec> RunChain(const PlanarChain& chain, double dt, const Vec& q0, const Vec& qd0,
                          const Vec& tau, long steps, long every) {
  Vec q = q0, v = qd0;
  const auto f = [&](const Vec& qq, const Vec& vv) {
    return CalcForwardDynamics(chain, qq, vv, tau);
  };
  std::vector<Vec> out{q0};
  for (long s = 1; s <= steps; ++s) {
    const Vec k1q = v, k1v = f(q, v);
    const Vec k2q = v + 0.5 * dt * k1v, k2v = f(q + 0.5 * dt * k1q, k2q);
    const Vec k3q = v + 0.5 * dt * k2v, k3v = f(q + 0.5 * dt * k2q, k3q);
    const Vec k4q = v + dt * k3v, k4v = f(q + dt * k3q, k4q);
    q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (s % every == 0) out.push_back(q);
  }
  return out;
}

double MaxDiff(const std::vector<Vec>& a, const std::vector<Vec>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    e = std::max(e, MaxAbs(a[k] - b[k]));
  return e;
}

TEST(PlanarChainMuJoCo, TrajectoriesAgreeTo1e7Rad) {
  std::mt19937 rng(2822);
  const double dt = 4e-5;
  const long steps = 37500, every = 25;  // 1.5 s, sampled every 1 ms
  for (int n : kSizes) {
    const PlanarChainParams p = RandomChainParams(n, rng);
    const PlanarChain chain(p);
    const Vec q0 = RandomChainVector(rng, n, -1.0, 1.0);
    const Vec qd0 = RandomChainVector(rng, n, -5.0, 5.0);
    const Vec tau = RandomChainVector(rng, n, -0.005, 0.005);
    const std::vector<Vec> mj = RunMujoco(p, dt, q0, qd0, tau, steps, every);
    const std::vector<Vec> mj2 = RunMujoco(p, dt / 2, q0, qd0, tau, 2 * steps, 2 * every);
    const std::vector<Vec> ours = RunChain(chain, dt, q0, qd0, tau, steps, every);
    const double self = MaxDiff(mj, mj2);
    const double e = MaxDiff(mj, ours);
    const double e2 = MaxDiff(mj2, ours);
    EXPECT_LT(self, 1e-8) << "n " << n;
    EXPECT_LT(e, 1e-7) << "n " << n;
    EXPECT_LT(e2, 1e-7) << "n " << n;
    double travel = 0.0;
    for (const Vec& q : ours) travel = std::max(travel, MaxAbs(q - q0));
    EXPECT_GT(travel, 0.3) << "n " << n;
    RecordProperty("err_n" + std::to_string(n), Sci(e));
    RecordProperty("err_dt2_n" + std::to_string(n), Sci(e2));
    RecordProperty("mujoco_dt_vs_dt2_n" + std::to_string(n), Sci(self));
    std::printf(
        "n %d: MuJoCo RK4 vs tcpfinger RK4 over 1.5 s: %.2g rad (MuJoCo at dt/2: %.2g rad; MuJoCo "
        "dt vs dt/2: %.2g rad), max travel %.2f rad\n",
        n, e, e2, self, travel);
  }
}

}  // namespace
}  // namespace tcpfinger
