// The exact Jacobians against numerical differentiation: the forward dynamics (closed form and
// automatic differentiation, full and paper models), every muscle model's partials, and the
// whole right-hand side df/dx and df/dt (FingerSystem::Jacobian) for every model variant, at
// seeded random states. Truth: Richardson-extrapolated central differences (error O(h^4)),
// whose own error is about 1e-11 relative here, so 1e-7 relative is a strict test.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <functional>
#include <random>

#include "model_support.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/system.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

constexpr double kTol = 1e-7;
// fixed capacity (no heap: GCC's -Wnull-dereference flags a heap-backed vector's writes)
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1>;
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 16, 16>;
using testing::ReferenceConfig;

// d f / d x_j by Richardson-extrapolated central differences, step h
template <class F>
Vec NumericColumn(const F& f, double h) {
  const Vec d1 = (f(h) - f(-h)) / (2.0 * h);
  const Vec d2 = (f(0.5 * h) - f(-0.5 * h)) / h;
  return (4.0 * d2 - d1) / 3.0;
}

// the worst entry-wise relative difference, each entry measured against max(|truth_ij|,
// 1e-3 * the largest |truth_ik| of its row): entries a thousand times below their row's scale
// are held to 1e-10 of it, which is what "relative" means for a structural near-zero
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

// --- forward dynamics ----------------------------------------------------------------------

Mat NumericForwardJacobian(const FingerModel& m, ModelKind kind, const Eigen::Vector3d& q,
                           const Eigen::Vector3d& qd, const Eigen::Vector3d& tau) {
  Mat J(3, 9);
  for (int j = 0; j < 9; ++j) {
    const double h = j < 6 ? 1e-3 : 1e-6;
    J.col(j) = NumericColumn(
        [&](double d) {
          Eigen::Vector3d a = q, b = qd, c = tau;
          (j < 3 ? a[j] : j < 6 ? b[j - 3] : c[j - 6]) += d;
          return Vec(CalcForwardDynamics(m, kind, a, b, c));
        },
        h);
  }
  return J;
}

Mat Packed(const ForwardDynamicsJacobian& f) {
  Mat J(3, 9);
  J.leftCols(3) = f.d_q;
  J.middleCols(3, 3) = f.d_qd;
  J.rightCols(3) = f.d_tau;
  return J;
}

// the reference finger, a skewed one (rest angles, tilted gravity, unequal tendon shares) and
// one whose D is nearly singular once scaled (all the mass a point on link 3: three joints move
// one point in the plane), where both the dynamics and the Jacobian go through Cholesky
std::vector<FingerModel> Fingers(ModelKind kind) {
  std::vector<FingerModel> out;
  FingerParams ref = ReferenceConfig().finger;
  ref.model = kind;
  out.emplace_back(ref, ReferenceConfig().actuators[0].tendon);
  out.emplace_back(testing::SkewedParams(kind), testing::SkewedTendon());
  FingerParams odd = ref;
  odd.masses = {1e-6, 1e-6, 0.002};      // a quarter of the random states below the 1e-4 ratio
  odd.inertias = {1e-11, 1e-11, 1e-10};  // and the scaled D's condition number up to 1e5
  out.emplace_back(odd, ReferenceConfig().actuators[0].tendon);
  return out;
}

TEST(ForwardDynamicsJacobian, ClosedFormAndAutoDiffMatchNumericDerivatives) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  bool cholesky_seen = false;
  for (ModelKind kind : {ModelKind::kFull, ModelKind::kPaper}) {
    for (const FingerModel& m : Fingers(kind)) {
      // a solve with the scaled condition number kappa agrees with another to about kappa eps
      const double same = m.params().masses[0] < 1e-5 ? 1e-9 : 1e-12;
      double worst_cf = 0.0, worst_ad = 0.0, worst_ab = 0.0;
      for (int trial = 0; trial < 50; ++trial) {
        const Eigen::Vector3d q(2 * u(rng), 2 * u(rng), 2 * u(rng)),
            qd(5 * u(rng), 5 * u(rng), 5 * u(rng));
        const Eigen::Vector3d tau = 1e-2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        const Eigen::Matrix3d D = CalcMassMatrix(m, q);
        if (D.determinant() <= 1e-4 * D(0, 0) * D(1, 1) * D(2, 2)) cholesky_seen = true;
        const ForwardDynamicsJacobian cf = CalcForwardDynamicsJacobian(m, kind, q, qd, tau);
        const ForwardDynamicsJacobian ad = CalcForwardDynamicsJacobianAutoDiff(m, kind, q, qd, tau);
        const Eigen::Vector3d qdd = CalcForwardDynamics(m, kind, q, qd, tau);
        EXPECT_LT((cf.qdd - qdd).norm(), same * qdd.norm() + 1e-300);
        // the same code on Jets: the value part differs by rounding only (Jet's a / b is a * (1 /
        // b))
        EXPECT_LT((ad.qdd - qdd).norm(), same * qdd.norm() + 1e-300);
        const Mat num = NumericForwardJacobian(m, kind, q, qd, tau);
        worst_cf = std::max(worst_cf, WorstRelative(Packed(cf), num));
        worst_ad = std::max(worst_ad, WorstRelative(Packed(ad), num));
        worst_ab = std::max(worst_ab, WorstRelative(Packed(cf), Packed(ad)));
      }
      // the ill-conditioned finger's numeric derivatives carry its condition number too
      const double tol = same > 1e-12 ? 10 * kTol : kTol;
      EXPECT_LT(worst_cf, tol) << "closed form, kind " << static_cast<int>(kind);
      EXPECT_LT(worst_ad, tol) << "autodiff, kind " << static_cast<int>(kind);
      EXPECT_LT(worst_ab, 1e3 * same) << "closed form vs autodiff, kind " << static_cast<int>(kind);
      RecordProperty("worst_closed_form_" + std::to_string(static_cast<int>(kind)) + "_mass1_" +
                         testing::Sci(m.params().masses[0]),
                     testing::Sci(worst_cf));
    }
  }
  EXPECT_TRUE(cholesky_seen) << "no state exercised the Cholesky branch";
}

// --- the whole right-hand side ---------------------------------------------------------------

struct Variant {
  std::string name;
  Config config;
  Piece piece;  // the input piece the Jacobian is taken with
  bool slack;   // states drawn so that the tendon is slack (else taut)
};

Config Muscle(Quantity qty, MuscleKind kind) {
  Config c = ReferenceConfig(1.0);
  c.actuators[0].input.quantity = qty;
  c.actuators[0].muscle.model = kind;
  return c;
}

std::vector<Variant> Variants() {
  std::vector<Variant> v;
  const Piece force{0.8, 0.3, 0.4, 7.0, 0.2};  // u = 0.8 + 0.3 t + 0.4 sin(7 t + 0.2) N
  Config full = ReferenceConfig(1.0);
  full.finger = testing::SkewedParams(ModelKind::kFull);
  full.actuators[0].tendon = testing::SkewedTendon();
  v.push_back({"full, force", full, force, false});
  Config paper = full;
  paper.finger.model = ModelKind::kPaper;
  v.push_back({"paper, force", paper, force, false});
  v.push_back({"full, force, slack", full, Piece{-0.8, 0.1, 0.2, 3.0, 0.0}, true});

  const Piece watts{0.9, 0.1, 0.3, 5.0, 0.4};
  Config power = Muscle(Quantity::kPower, MuscleKind::kThermal);
  v.push_back({"thermal, power", power, watts, false});
  v.push_back({"thermal, power, slack", power, watts, true});
  Config paper_power = power;
  paper_power.finger.model = ModelKind::kPaper;
  v.push_back({"paper, thermal, power", paper_power, watts, false});
  Config uncoupled = power;
  uncoupled.actuators[0].muscle.work_coupling = false;
  v.push_back({"thermal, power, no work coupling", uncoupled, watts, false});
  Config voltage = Muscle(Quantity::kVoltage, MuscleKind::kThermal);
  voltage.actuators[0].muscle.resistance_tempco = 3.8e-3;
  const Piece volts{5.0, 0.5, 1.0, 4.0, 0.1};
  v.push_back({"thermal, voltage, R(T)", voltage, volts, false});
  v.push_back({"thermal, voltage, R(T), slack", voltage, volts, true});
  Config current = Muscle(Quantity::kCurrent, MuscleKind::kThermal);
  current.actuators[0].muscle.resistance_tempco = 3.8e-3;
  v.push_back({"thermal, current, R(T)", current, Piece{0.2, 0.01, 0.05, 6.0, 0.3}, false});
  Config temperature = Muscle(Quantity::kTemperature, MuscleKind::kThermal);
  v.push_back({"thermal, temperature", temperature, Piece{60.0, 2.0, 10.0, 2.0, 0.0}, false});
  v.push_back({"thermal, temperature, slack", temperature, Piece{60.0, 2.0, 10.0, 2.0, 0.0}, true});
  Config natural = power;
  natural.actuators[0].muscle.convection = Convection::kNatural;
  natural.actuators[0].muscle.radiation_coefficient = 3.6e-11;
  v.push_back({"thermal, power, natural convection and radiation", natural, watts, false});
  Config geometry = Muscle(Quantity::kVoltage, MuscleKind::kThermal);
  geometry.actuators[0].muscle.parameters = MuscleParameters::kGeometry;
  geometry.actuators[0].muscle.length = 0.12;
  geometry.actuators[0].muscle.fiber_diameter = 0.42e-3;
  geometry.actuators[0].muscle.coil_diameter = 1.2e-3;
  geometry.actuators[0].muscle.coil_pitch = 0.5e-3;
  geometry.actuators[0].muscle.thermal_strain = 1.5e-3;
  geometry.actuators[0].muscle.resistance_per_length = 300.0;
  geometry.actuators[0].muscle.resistance_tempco = 3.8e-3;
  geometry.actuators[0].muscle.convection = Convection::kNatural;
  v.push_back({"thermal, voltage, geometry, natural convection", geometry,
               Piece{12.0, 0.5, 1.0, 4.0, 0.1}, false});
  Config strain_table = geometry;
  strain_table.actuators[0].muscle.thermal_strain = kNotGiven;
  strain_table.actuators[0].muscle.thermal_strain_table = {
      {20.0, 0.0}, {45.0, 0.004}, {90.0, 0.02}, {400.0, 0.09}};
  v.push_back({"thermal, voltage, geometry, free-strain table", strain_table,
               Piece{12.0, 0.5, 1.0, 4.0, 0.1}, false});
  Config fan = natural;
  fan.actuators[0].muscle.heat_loss_fan = 0.05;
  fan.actuators[0].input.fan = {{0.0, 1.0}};
  Piece fan_on = watts;
  fan_on.fan = 1.0;
  v.push_back({"thermal, power, natural convection, fan on", fan, fan_on, false});
  Config iso = power;
  iso.simulation.isometric = true;
  v.push_back({"thermal, power, isometric", iso, watts, false});

  Config tf = Muscle(Quantity::kPower, MuscleKind::kTransferFunction);
  tf.actuators[0].muscle.dead_time = 0.05;
  v.push_back({"transfer function, first order, dead time", tf, watts, false});
  Config tf3 = Muscle(Quantity::kVoltage, MuscleKind::kTransferFunction);
  tf3.actuators[0].muscle.numerator = {0.1, 0.6, 1.25};
  tf3.actuators[0].muscle.denominator = {0.05, 0.4, 1.2, 1.0};
  v.push_back({"transfer function, third order, voltage", tf3, volts, false});
  Config tf4 = Muscle(Quantity::kCurrent, MuscleKind::kTransferFunction);
  tf4.actuators[0].muscle.numerator = {0.02, 0.1, 0.4, 1.0,
                                       1.25};  // not strictly proper: a direct term
  tf4.actuators[0].muscle.denominator = {0.5, 2.0, 3.0, 2.5, 1.0};
  v.push_back(
      {"transfer function, fourth order, current", tf4, Piece{0.2, 0.01, 0.05, 6.0, 0.3}, false});
  Config tf_direct =
      Muscle(Quantity::kPower, MuscleKind::kTransferFunction);  // F = 0.5 + 0.147 P + ...
  tf_direct.actuators[0].muscle.numerator = {0.5, 1.25};
  tf_direct.actuators[0].muscle.denominator = {3.4, 1.0};
  v.push_back(
      {"transfer function, direct term, slack", tf_direct, Piece{-20.0, 1.0, 2.0, 3.0, 0.0}, true});
  return v;
}

// A random state of `sys` (muscle states in their physical range) with the tendon taut or
// slack as asked, at least 0.05 N away from the tension-only kink, where the derivatives jump.
State RandomState(const FingerSystem& sys, const Piece& piece, double t, bool slack,
                  std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int attempt = 0; attempt < 100000; ++attempt) {
    State x = State::Zero();
    for (int i = 0; i < 3; ++i) {
      x[idx::kQ + i] = 1.2 * u(rng);
      x[idx::kQd + i] = sys.isometric() ? 0.0 : 4.0 * u(rng);
    }
    for (int i = idx::kWTendon; i < idx::kMuscle; ++i) x[i] = u(rng);
    for (int k = 0; k < sys.muscle().num_states(); ++k)
      x[idx::kMuscle + k] = sys.muscle().temperature_limit() ? 80.0 + 50.0 * u(rng) : 0.5 * u(rng);
    State dx;
    Signals sig;
    sys.Derivative(t, x, piece, dx, &sig);
    if (slack ? sig.actuators[0].force_raw < -0.05 : sig.actuators[0].force_raw > 0.05) return x;
  }
  throw std::runtime_error("no state on the requested side of the kink");
}

TEST(SystemJacobian, MatchesNumericDerivativesForEveryVariant) {
  std::mt19937 rng(2024);
  for (const Variant& v : Variants()) {
    SCOPED_TRACE(v.name);
    ASSERT_FALSE(FindViolation(v.config).has_value()) << FindViolation(v.config)->message;
    const FingerSystem sys(v.config);
    const int n = sys.size();
    double worst = 0.0, worst_t = 0.0;
    for (int trial = 0; trial < 20; ++trial) {
      const double t = 0.3 + 0.5 * trial / 20.0;
      const State x = RandomState(sys, v.piece, t, v.slack, rng);
      StateMatrix J;
      State dfdt;
      sys.Jacobian(t, x, v.piece, J, dfdt);
      // numeric df/dx, column by column (steps relative to each state's size)
      Mat num(n, n), exact = J.topLeftCorner(n, n);
      for (int j = 0; j < n; ++j) {
        const double h = 1e-3 * std::max(1.0, std::abs(x[j]));
        num.col(j) = NumericColumn(
            [&](double d) {
              State xp = x, dx;
              xp[j] += d;
              sys.Derivative(t, xp, v.piece, dx);
              return Vec(dx.head(n));
            },
            h);
      }
      worst = std::max(worst, WorstRelative(exact, num));
      // numeric df/dt with the piece held (the non-autonomous part)
      const Vec num_t = NumericColumn(
          [&](double d) {
            State dx;
            sys.Derivative(t + d, x, v.piece, dx);
            return Vec(dx.head(n));
          },
          1e-3);
      worst_t = std::max(worst_t, WorstRelative(dfdt.head(n), num_t));
      // nothing outside the used block
      EXPECT_EQ(J.bottomRows(kStateCapacity - n).cwiseAbs().sum() +
                    J.rightCols(kStateCapacity - n).cwiseAbs().sum(),
                0.0);
      // f does not depend on the energy integrals: exact zero columns
      EXPECT_EQ(J.block(0, idx::kWTendon, n, idx::kMuscle - idx::kWTendon).cwiseAbs().sum(), 0.0);
    }
    EXPECT_LT(worst, kTol);
    EXPECT_LT(worst_t, kTol);
    RecordProperty(v.name, testing::Sci(std::max(worst, worst_t)));
  }
}

// Slack: the tendon transmits nothing, so q'' does not depend on the muscle at all (the columns
// of the muscle states and the input's rate are exactly zero in q''), and isometric: q and q'
// do not move (their rows are exactly zero).
TEST(SystemJacobian, SlackAndIsometricStructure) {
  std::mt19937 rng(5);
  for (const Variant& v : Variants()) {
    const FingerSystem sys(v.config);
    const int n = sys.size();
    const State x = RandomState(sys, v.piece, 0.4, v.slack, rng);
    StateMatrix J;
    State dfdt;
    sys.Jacobian(0.4, x, v.piece, J, dfdt);
    if (v.slack) {
      SCOPED_TRACE(v.name);
      EXPECT_EQ((dfdt.segment<3>(idx::kQd).cwiseAbs().sum()), 0.0);
      for (int k = idx::kMuscle; k < n; ++k)
        EXPECT_EQ((J.block<3, 1>(idx::kQd, k).cwiseAbs().sum()), 0.0);
      // q'' without the tendon: the finger's own Jacobian
      const ForwardDynamicsJacobian fd =
          CalcForwardDynamicsJacobian(sys.finger(), sys.finger().kind(), x.segment<3>(idx::kQ),
                                      x.segment<3>(idx::kQd), Eigen::Vector3d::Zero());
      if (!sys.isometric()) {
        EXPECT_TRUE((J.block<3, 3>(idx::kQd, idx::kQ) == fd.d_q));
        EXPECT_TRUE((J.block<3, 3>(idx::kQd, idx::kQd) == fd.d_qd));
      }
    }
    if (sys.isometric()) {
      SCOPED_TRACE(v.name);
      EXPECT_EQ((J.topRows<6>().cwiseAbs().sum()), 0.0);
      EXPECT_EQ((dfdt.head<6>().cwiseAbs().sum()), 0.0);
    }
  }
}

// --- each muscle model on its own --------------------------------------------------------------

TEST(MusclePartials, EveryModelMatchesNumericDerivativesOfEvaluate) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Variant& v : Variants()) {
    SCOPED_TRACE(v.name);
    const FingerSystem sys(v.config);
    const MuscleModel& muscle = sys.muscle();
    const int nz = muscle.num_states();
    auto outputs = [&](const MuscleIn& in, const double* z) {
      MuscleOut out;
      double dz[kMaxMuscleStates] = {};
      muscle.Evaluate(in, z, out, dz);
      Vec y(4 + nz);
      y[0] = out.force_raw;
      y[1] = out.power;
      y[2] = out.heat_loss;
      y[3] = out.active_power;
      for (int k = 0; k < nz; ++k) y[4 + k] = dz[k];
      return y;
    };
    double worst = 0.0;
    for (int trial = 0; trial < 30; ++trial) {
      const State x = RandomState(sys, v.piece, 0.5, v.slack, rng);
      const Eigen::Vector3d& r = sys.finger().moment_arms();
      MuscleIn in{0.5, v.piece(0.5 - sys.muscle().input_delay()), r.dot(x.segment<3>(0)),
                  r.dot(x.segment<3>(3))};
      double z[kMaxMuscleStates] = {};
      for (int k = 0; k < nz; ++k) z[k] = x[idx::kMuscle + k];
      MusclePartials p;
      muscle.Partials(in, z, p);
      Mat num(4 + nz, 3 + nz);
      for (int c = 0; c < 3 + nz; ++c) {
        const double base = c == 0 ? in.u : c == 1 ? in.s : c == 2 ? in.sd : z[c - 3];
        const double h = 1e-3 * std::max(c == 1 || c == 2 ? 1e-2 : 1.0, std::abs(base));
        num.col(c) = NumericColumn(
            [&](double d) {
              MuscleIn ip = in;
              double zp[kMaxMuscleStates];
              std::copy(z, z + kMaxMuscleStates, zp);
              if (c == 0)
                ip.u += d;
              else if (c == 1)
                ip.s += d;
              else if (c == 2)
                ip.sd += d;
              else
                zp[c - 3] += d;
              return outputs(ip, zp);
            },
            h);
      }
      const Mat exact = p.d.topLeftCorner(4 + nz, 3 + nz);
      worst = std::max(worst, WorstRelative(exact, num));
      // nothing outside the model's rows and columns
      MusclePartials::Matrix rest = p.d;
      rest.topLeftCorner(4 + nz, 3 + nz).setZero();
      EXPECT_EQ(rest.cwiseAbs().maxCoeff(), 0.0);
    }
    EXPECT_LT(worst, kTol);
  }
}

}  // namespace
}  // namespace tcpfinger

namespace tcpfinger {
namespace {

// The cheap temperature of the limit's check (FingerSystem::Temperature, MuscleModel::
// Temperature) is exactly the temperature of the whole evaluation, for every variant.
TEST(MuscleTemperature, EqualsTheTemperatureOfEvaluate) {
  std::mt19937 rng(3);
  for (const Variant& v : Variants()) {
    SCOPED_TRACE(v.name);
    const FingerSystem sys(v.config);
    for (int trial = 0; trial < 10; ++trial) {
      const double t = 0.1 * trial;
      const State x =
          RandomState(sys, v.piece, t, v.slack, rng);  // Temperature takes the config's input
      EXPECT_EQ(sys.Temperature(t, x), sys.Evaluate(t, x).actuators[0].temperature);
    }
  }
}

}  // namespace
}  // namespace tcpfinger
