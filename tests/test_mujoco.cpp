// Cross-check against an independent simulator: the same finger as an MJCF model in MuJoCo
// (Debian libmujoco-dev 2.2.2), written by tcpfinger's exporter (ExportMjcf, the model of
// `tcpfinger export-mjcf`; test_mjcf_export.cpp tests the export itself). MuJoCo computes the
// dynamics with its own recursive algorithms (CRB for the mass matrix, RNE for the bias forces)
// and integrates with its own RK4.
//
// The MJCF mapping (include/tcpfinger/export/mjcf.hpp, docs/mujoco.md):
//   - one body per link, nested; the body frame's origin is the link's proximal joint, its x axis
//     along the link (all links along +x at q = 0), a hinge about z at the origin;
//   - <inertial pos="lc 0 0" mass="m" diaginertia="I I I"/>: only Izz matters for z hinges;
//   - joint stiffness = kt, springref = q_rest, damping = c_d; <compiler angle="radian"/> so that
//     springref is not read in degrees;
//   - gravity (gx, gy, 0) in the finger's plane; contacts disabled (and the visual geoms left out
//     here: no geoms at all);
//   - a fixed tendon with joint coefficients e alpha, e beta, e gamma and a motor (gear 1,
//     ctrlrange [0, inf]) on it: ctrl = F gives the joint torques F e [alpha, beta, gamma].
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "model_support.hpp"
#include "mujoco_support.hpp"
#include "tcpfinger/export/mjcf.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger {
namespace {

using testing::DataPtr;
using testing::LoadMjcf;
using testing::ModelPtr;
using testing::Sci;
using testing::SkewedParams;
using testing::SkewedTendon;
using testing::Uniform3;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = std::numbers::pi;

// The MJCF of `tcpfinger export-mjcf` (ExportMjcf), without the visual geoms.
std::string FingerMjcf(const FingerParams& p, const TendonParams& t, double timestep,
                       MjcfIntegrator integrator = MjcfIntegrator::kRk4) {
  Config config = testing::ReferenceConfig();
  config.finger = p;
  config.actuators[0].tendon = t;
  ValidateConfig(config, "test");
  MjcfOptions options;
  options.timestep = timestep;
  options.integrator = integrator;
  options.visual_geoms = false;
  return ExportMjcf(config, options);
}

double MaxAbs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

Vec3 ToVec3(const mjtNum* v) { return {v[0], v[1], v[2]}; }

void SetState(mjData* d, const Vec3& q, const Vec3& qd, double force) {
  for (int i = 0; i < 3; ++i) {
    d->qpos[i] = q[i];
    d->qvel[i] = qd[i];
  }
  d->ctrl[0] = force;
}

struct Case {
  std::string name;
  FingerParams finger;
  TendonParams tendon;
};

std::vector<Case> Cases() {
  const Config ref = testing::ReferenceConfig();
  return {{"reference", ref.finger, ref.actuators[0].tendon},
          {"skewed", SkewedParams(), SkewedTendon()}};
}

TEST(MuJoCo, VersionIsTheOneTheMappingWasWrittenFor) {
  EXPECT_EQ(mj_version(), mjVERSION_HEADER);
  EXPECT_EQ(mj_version(), 222);
}

TEST(MuJoCo, ModelCompilesToThreeHingesOneTendonOneMotor) {
  for (const Case& c : Cases()) {
    std::string err;
    ModelPtr m = LoadMjcf(FingerMjcf(c.finger, c.tendon, 1e-4), &err);
    ASSERT_TRUE(m) << err;
    EXPECT_EQ(m->nq, 3);
    EXPECT_EQ(m->nv, 3);
    EXPECT_EQ(m->nu, 1);
    EXPECT_EQ(m->ntendon, 1);
    EXPECT_EQ(m->ngeom, 0);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(m->jnt_type[i], mjJNT_HINGE);
      EXPECT_EQ(m->qpos_spring[i], c.finger.rest_angles[i]);  // radians, not degrees
      EXPECT_EQ(m->body_mass[i + 1], c.finger.masses[i]);
    }
  }
}

// (a) the equations of motion at single states
TEST(MuJoCo, ForwardDynamicsMatchesAtRandomStates) {
  // Tolerances: MuJoCo and tcpfinger compute D, the bias forces and the solve by different
  // algorithms, each with rounding of a few eps relative to the largest term. D and the forces:
  // 1e-12 relative to their own scale. q'': the two solves differ by up to cond(D) ~ 1e3 times
  // that, so 1e-10 relative to the acceleration scale max(|q''|, |tau| / lambda_min(D)).
  double worst_acc = 0.0, worst_m = 0.0, worst_bias = 0.0;
  for (const Case& c : Cases()) {
    std::string err;
    ModelPtr m = LoadMjcf(FingerMjcf(c.finger, c.tendon, 1e-4), &err);
    ASSERT_TRUE(m) << err;
    DataPtr d(mj_makeData(m.get()));
    const FingerModel model(c.finger, c.tendon);
    std::mt19937 rng(4101);
    std::uniform_real_distribution<double> uf(0.0, 3.0);
    for (int n = 0; n < 100; ++n) {
      const Vec3 q = Uniform3(rng, -kPi, kPi);
      const Vec3 qd = Uniform3(rng, -20.0, 20.0);
      const double F = uf(rng);
      SetState(d.get(), q, qd, F);
      mj_forward(m.get(), d.get());

      // mass matrix
      mjtNum full[9];
      mj_fullM(m.get(), full, d->qM);
      Mat3 Dmj;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Dmj(i, j) = full[3 * i + j];
      const Mat3 D = CalcMassMatrix(model, q);
      const double em = MaxAbs(Dmj - D) / MaxAbs(D);
      worst_m = std::max(worst_m, em);
      EXPECT_LE(em, 1e-12) << c.name << " q " << q.transpose();

      // bias = C q' + gravity torques
      const Vec3 cq = CalcCoriolisTorques(model, q, qd);
      const Vec3 grav = CalcGravityTorques(model, q);
      const Vec3 bias = cq + grav;
      const double bs = MaxAbs(cq) + MaxAbs(grav);
      const double eb = MaxAbs(ToVec3(d->qfrc_bias) - bias) / bs;
      worst_bias = std::max(worst_bias, eb);
      EXPECT_LE(eb, 1e-12) << c.name << " q " << q.transpose() << " qd " << qd.transpose();

      // passive = -(springs + dampers), actuator = tendon torques, tendon length = excursion
      const Vec3 passive = -(CalcSpringTorques(model, q) + CalcDampingTorques(model, qd));
      EXPECT_LE(MaxAbs(ToVec3(d->qfrc_passive) - passive), 1e-14 * (MaxAbs(passive) + 1e-3));
      const Vec3 tau = CalcTendonTorques(model, F);
      EXPECT_LE(MaxAbs(ToVec3(d->qfrc_actuator) - tau), 1e-15 * (MaxAbs(tau) + 1e-3));
      EXPECT_NEAR(d->ten_length[0], CalcTendonExcursion(model, q), 1e-16);

      // accelerations
      const Vec3 qdd = CalcForwardDynamics(model, ModelKind::kFull, q, qd, tau);
      const double lmin = Eigen::SelfAdjointEigenSolver<Mat3>(D).eigenvalues()[0];
      const double as = std::max(MaxAbs(qdd), (MaxAbs(tau) + MaxAbs(passive) + bs) / lmin);
      const double ea = MaxAbs(ToVec3(d->qacc) - qdd) / as;
      worst_acc = std::max(worst_acc, ea);
      EXPECT_LE(ea, 1e-10) << c.name << " q " << q.transpose() << " qd " << qd.transpose();
    }
  }
  RecordProperty("max_rel_error_qacc", Sci(worst_acc));
  RecordProperty("max_rel_error_mass_matrix", Sci(worst_m));
  RecordProperty("max_rel_error_bias", Sci(worst_bias));
}

// How MuJoCo 2.2.2 treats joint damping, shown by single steps from random states:
//   RK4:   the damping force -c_d q' is part of the explicit right-hand side at every stage, so one
//          mj_step equals one classic RK4 step of x' = (q', FD(q, q')) computed here;
//   Euler: damping is implicit, q'_1 = q'_0 + h (M + h diag(c_d))^-1 f(q_0, q'_0), q_1 = q_0 + h
//   q'_1
//          (semi-implicit Euler), which is what the "eulerdamp" option means.
TEST(MuJoCo, Rk4TreatsDampingExplicitlyEulerImplicitly) {
  const Case c = Cases()[1];
  const FingerModel model(c.finger, c.tendon);
  const double h = 2e-4;
  std::string err;
  ModelPtr m_rk4 = LoadMjcf(FingerMjcf(c.finger, c.tendon, h, MjcfIntegrator::kRk4), &err);
  ASSERT_TRUE(m_rk4) << err;
  ModelPtr m_eul = LoadMjcf(FingerMjcf(c.finger, c.tendon, h, MjcfIntegrator::kEuler), &err);
  ASSERT_TRUE(m_eul) << err;
  DataPtr d(mj_makeData(m_rk4.get()));
  DataPtr de(mj_makeData(m_eul.get()));
  std::mt19937 rng(4201);
  const double F = 1.5;
  const Vec3 tau = CalcTendonTorques(model, F);
  auto f = [&](const Vec3& q, const Vec3& qd) {
    return CalcForwardDynamics(model, ModelKind::kFull, q, qd, tau);
  };
  double worst_rk4 = 0.0, worst_eul = 0.0, explicit_vs_implicit = 0.0;
  for (int n = 0; n < 20; ++n) {
    const Vec3 q0 = Uniform3(rng, -kPi, kPi);
    const Vec3 v0 = Uniform3(rng, -20.0, 20.0);
    // classic RK4 on (q, q')
    const Vec3 k1q = v0, k1v = f(q0, v0);
    const Vec3 k2q = v0 + 0.5 * h * k1v, k2v = f(q0 + 0.5 * h * k1q, k2q);
    const Vec3 k3q = v0 + 0.5 * h * k2v, k3v = f(q0 + 0.5 * h * k2q, k3q);
    const Vec3 k4q = v0 + h * k3v, k4v = f(q0 + h * k3q, k4q);
    const Vec3 q1 = q0 + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    const Vec3 v1 = v0 + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    SetState(d.get(), q0, v0, F);
    mj_step(m_rk4.get(), d.get());
    // relative to the change over the step (q: h |q'|, q': h |q''|), tolerance 1e-9: rounding of
    // the accelerations (1e-12..1e-10, see above) times a few stages
    const double sq = h * MaxAbs(v0), sv = h * MaxAbs(k1v);
    const double e = std::max(MaxAbs(ToVec3(d->qpos) - q1) / sq, MaxAbs(ToVec3(d->qvel) - v1) / sv);
    worst_rk4 = std::max(worst_rk4, e);
    EXPECT_LE(e, 1e-9) << "RK4 step from q " << q0.transpose() << " qd " << v0.transpose();

    // implicit-damping Euler
    const Mat3 D = CalcMassMatrix(model, q0);
    const Vec3 force = D * k1v;  // = tau - C q' - phi - c_d q'
    const Mat3 Dh = D + h * Mat3(c.finger.damping.asDiagonal());
    const Vec3 ve = v0 + h * Dh.llt().solve(force);
    const Vec3 qe = q0 + h * ve;
    SetState(de.get(), q0, v0, F);
    mj_step(m_eul.get(), de.get());
    const double ee =
        std::max(MaxAbs(ToVec3(de->qpos) - qe) / sq, MaxAbs(ToVec3(de->qvel) - ve) / sv);
    worst_eul = std::max(worst_eul, ee);
    EXPECT_LE(ee, 1e-9) << "Euler step from q " << q0.transpose() << " qd " << v0.transpose();
    // and the difference is visible: explicit Euler would be off by far more than the tolerance
    const Vec3 v_explicit = v0 + h * k1v;
    explicit_vs_implicit = std::max(explicit_vs_implicit, MaxAbs(v_explicit - ve) / sv);
  }
  EXPECT_GT(explicit_vs_implicit, 1e-3);
  RecordProperty("max_rel_error_rk4_step", Sci(worst_rk4));
  RecordProperty("max_rel_error_euler_step", Sci(worst_eul));
  RecordProperty("explicit_vs_implicit_euler", Sci(explicit_vs_implicit));
}

// MuJoCo's RK4 from rest with a constant ctrl, sampled every `every` steps.
std::vector<Vec3> RunMujoco(const FingerParams& p, const TendonParams& t, double dt, double force,
                            long steps, long every) {
  std::string err;
  ModelPtr m = LoadMjcf(FingerMjcf(p, t, dt), &err);
  EXPECT_TRUE(m) << err;
  if (!m) return {};
  DataPtr d(mj_makeData(m.get()));
  SetState(d.get(), Vec3::Zero(), Vec3::Zero(), force);
  std::vector<Vec3> out{ToVec3(d->qpos)};
  for (long s = 1; s <= steps; ++s) {
    mj_step(m.get(), d.get());
    if (s % every == 0) out.push_back(ToVec3(d->qpos));
  }
  return out;
}

double MaxDiff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double e = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    e = std::max(e, MaxAbs(a[k] - b[k]));
  return e;
}

// (b) a trajectory: constant F = 1 N from rest for 0.5 s (the step at t = 0 is on the grid).
TEST(MuJoCo, TrajectoryFromRestAgreesWithSimulateRk45) {
  Config config = testing::ReferenceConfig(0.5);  // constant force 1 N, from rest
  config.simulation.solver = Solver::kRk45;
  config.simulation.rtol = 1e-12;
  config.simulation.atol = 1e-14;
  config.simulation.output_dt = 1e-3;
  ValidateConfig(config, "test");
  const FingerSystem system(config);
  const SimulationResult r = Simulate(system, config);
  const std::size_t samples = 501;
  ASSERT_EQ(r.t.size(), samples);
  std::vector<Vec3> ours;
  for (std::size_t k = 0; k < samples; ++k) {
    ASSERT_NEAR(r.t[k], 1e-3 * static_cast<double>(k), 1e-15);
    ours.push_back(r.x[k].segment<3>(idx::kQ));
  }
  const double force = config.actuators[0].input.profile.value;

  // MuJoCo at dt and dt/2: 40 and 80 steps per output sample.
  const double dt = 2.5e-5;
  const auto mj1 = RunMujoco(config.finger, config.actuators[0].tendon, dt, force, 20000, 40);
  const auto mj2 = RunMujoco(config.finger, config.actuators[0].tendon, dt / 2, force, 40000, 80);
  ASSERT_EQ(mj1.size(), samples);
  ASSERT_EQ(mj2.size(), samples);
  // MuJoCo's own error: RK4 is 4th order, so err(dt/2) ~ |q_dt - q_dt/2| / 15. Require the
  // estimate at dt to be below 1e-9 rad (well below the 1e-8 rad of the comparison).
  const double self = MaxDiff(mj1, mj2);
  EXPECT_LT(self, 1e-9);
  // Dormand-Prince at rtol 1e-12 / atol 1e-14 is good to ~1e-11 rad here, so the comparison
  // measures MuJoCo's and tcpfinger's models, not the integrators: 1e-8 rad.
  const double e1 = MaxDiff(mj1, ours), e2 = MaxDiff(mj2, ours);
  EXPECT_LT(e1, 1e-8);
  EXPECT_LT(e2, 1e-8);
  // the motion is not trivial: the finger flexes by a good fraction of a radian
  double travel = 0.0;
  for (const Vec3& q : ours) travel = std::max(travel, MaxAbs(q));
  EXPECT_GT(travel, 0.1);

  // Fourth order of MuJoCo's RK4 on this model, damping included (explicit, see above): the
  // error against tcpfinger drops by 2^4 = 16 from 2 dt to dt (accepted 12..20; a first-order
  // splitting of the damping would give 2). At 2e-4 s / 1e-4 s the ratio is still pre-asymptotic
  // (~22), hence the smaller pair.
  const auto c1 = RunMujoco(config.finger, config.actuators[0].tendon, 2 * dt, force, 10000, 20);
  const double ec1 = MaxDiff(c1, ours), ec2 = e1;
  EXPECT_GT(ec1 / ec2, 12.0);
  EXPECT_LT(ec1 / ec2, 20.0);

  RecordProperty("mujoco_dt_vs_dt2", Sci(self));
  RecordProperty("err_dt", Sci(e1));
  RecordProperty("err_dt2", Sci(e2));
  RecordProperty("err_2dt", Sci(ec1));
  RecordProperty("max_angle", Sci(travel));
  std::printf(
      "MuJoCo RK4 vs tcpfinger rk45: |q| max %.3g rad; dt %.3g: %.3g rad, dt/2: %.3g rad, "
      "dt vs dt/2: %.3g rad; 2 dt: %.3g rad (ratio to dt %.2f)\n",
      travel, dt, e1, e2, self, ec1, ec1 / ec2);
}

}  // namespace
}  // namespace tcpfinger
