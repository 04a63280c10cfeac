// Contact with objects (model/contact.hpp, issue 12), against independent truth: a finger
// pressed against a plane settles where tau_tendon - K (q - q_rest) - g(q) + J_c^T f_c = 0, every
// term computed here from the CSV columns and the config (its own kinematics and gravity); an
// object the finger never reaches changes no bit of the run; the Hunt-Crossley force and the
// friction of a single point against the formula, at a state whose penetration and velocities
// this file computes itself; the contact's onset located as an event (penetration ~0 there, no
// contact before, contact after); the energy audit with contact; bad objects refused with exit
// code 2 and a one-line message naming the file and the key.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../src/model/contact.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/results/table.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReferenceConfig;

// --- the test's own kinematics (q1 absolute, q2 and q3 relative) ---------------------------

struct Pose {
  Eigen::Vector2d o[4];  // MCP, PIP, DIP, tip
  double th[3];          // absolute link angles
};

Pose PoseAt(const FingerParams& f, const Eigen::Vector3d& q) {
  Pose p;
  p.o[0] = Eigen::Vector2d::Zero();
  double th = 0.0;
  for (int i = 0; i < 3; ++i) {
    th += q[i];
    p.th[i] = th;
    p.o[i + 1] = p.o[i] + f.lengths[i] * Eigen::Vector2d(std::cos(th), std::sin(th));
  }
  return p;
}

// the planar cross product a x b
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a[0] * b[1] - a[1] * b[0];
}

// the generalised force of a force f at point p on the last link: tau_k = (p - o_k) x f
Eigen::Vector3d TorqueOfTipForce(const Pose& pose, const Eigen::Vector2d& p,
                                 const Eigen::Vector2d& f) {
  return {Cross(p - pose.o[0], f), Cross(p - pose.o[1], f), Cross(p - pose.o[2], f)};
}

// g(q) = dV/dq of gravity: minus the generalised force of the links' weights
Eigen::Vector3d GravityGradient(const FingerParams& f, const Eigen::Vector3d& q) {
  const Pose pose = PoseAt(f, q);
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d c =
        pose.o[i] + f.com[i] * Eigen::Vector2d(std::cos(pose.th[i]), std::sin(pose.th[i]));
    const Eigen::Vector2d w = f.masses[i] * f.gravity;
    for (int k = 0; k <= i; ++k) g[k] -= Cross(c - pose.o[k], w);
  }
  return g;
}

double Col(const Table& t, const std::string& name, std::size_t row) {
  const Column* c = t.Find(name);
  EXPECT_NE(c, nullptr) << name;
  return c ? c->values[row] : std::nan("");
}

// a plane above the straight finger (solid above y = y0, its normal -y): the flexing finger's
// tip rises into it
ObjectParams Ceiling(double y0) {
  ObjectParams o;
  o.type = ObjectKind::kPlane;
  o.point = {0.0, y0};
  o.normal = {0.0, -1.0};
  return o;
}

Config Pressing(double force, double duration) {
  Config c = ReferenceConfig(duration);
  c.actuators[0].input.profile.value = force;
  c.objects = {Ceiling(0.03)};
  c.simulation.output_dt = 0.01;
  c.simulation.rtol = 1e-11;
  c.simulation.atol = 1e-13;
  return c;
}

// (1) static pressing: the balance from the CSV columns
TEST(Contact, StaticPressingBalancesTendonSpringsGravityAndTheContactForce) {
  const Config c = Pressing(1.0, 8.0);
  ASSERT_FALSE(FindViolation(c).has_value()) << FindViolation(c)->message;
  const FingerSystem sys(c);
  const SimulationResult r = Simulate(sys, c);
  const Table t = MakeTable(sys, r);
  const std::size_t last = t.rows() - 1;
  ASSERT_EQ(Col(t, "in_contact", last), 1.0);
  const Eigen::Vector3d q(Col(t, "q1", last), Col(t, "q2", last), Col(t, "q3", last));
  const Eigen::Vector3d tau(Col(t, "tau1", last), Col(t, "tau2", last), Col(t, "tau3", last));
  const Eigen::Vector2d p(Col(t, "contact_x", last), Col(t, "contact_y", last));
  const double fn = Col(t, "contact_fn", last), ft = Col(t, "contact_ft", last);
  const Pose pose = PoseAt(c.finger, q);
  // the CSV's joint columns are this file's kinematics
  EXPECT_NEAR(Col(t, "tip_x", last), pose.o[3][0], 1e-15);
  EXPECT_NEAR(Col(t, "tip_y", last), pose.o[3][1], 1e-15);
  // the fingertip presses on the plane: the contact point is the tip, just inside y = 0.03
  EXPECT_EQ(p, pose.o[3]);
  EXPECT_GT(p[1], 0.03);
  EXPECT_LT(p[1] - 0.03, 1e-4);
  EXPECT_GT(fn, 0.01);
  const Eigen::Vector2d n(0.0, -1.0), tang(1.0, 0.0);  // t = [-n_y, n_x]
  const Eigen::Vector3d contact = TorqueOfTipForce(pose, p, fn * n + ft * tang);
  const Eigen::Vector3d spring = c.finger.stiffness.cwiseProduct(q - c.finger.rest_angles);
  const Eigen::Vector3d grav = GravityGradient(c.finger, q);
  const Eigen::Vector3d residual = tau - spring - grav + contact;
  const double scale = std::max({tau.cwiseAbs().maxCoeff(), spring.cwiseAbs().maxCoeff(),
                                 grav.cwiseAbs().maxCoeff(), contact.cwiseAbs().maxCoeff()});
  const double rel = residual.cwiseAbs().maxCoeff() / scale;
  ::testing::Test::RecordProperty("static_pressing_relative_residual", fmt::format("{:.3g}", rel));
  EXPECT_LT(rel, 1e-8) << "residual " << residual.transpose() << " scale " << scale;
  // the contact really takes load: without it the balance is far off
  EXPECT_GT(contact.cwiseAbs().maxCoeff(), 0.1 * scale);
  // the normal force is Hunt-Crossley's at the final depth (at rest: k d^n)
  const double d = p[1] - 0.03;
  EXPECT_NEAR(fn, c.contact.stiffness * std::pow(d, c.contact.exponent), 1e-6 * fn);
}

// (2) an object the finger never reaches changes nothing
TEST(Contact, AnObjectNeverReachedLeavesTheRunBitIdentical) {
  for (Solver s : {Solver::kRosenbrock, Solver::kRk45, Solver::kBdf, Solver::kRk4}) {
    Config free = ReferenceConfig(0.5);
    free.actuators[0].input.profile.value = 3.0;
    free.simulation.solver = s;
    free.simulation.output_dt = 0.005;
    Config with = free;
    ObjectParams far;
    far.type = ObjectKind::kCircle;
    far.center = {0.3, -0.2};
    far.radius = 0.02;
    with.objects = {far, Ceiling(0.5)};
    ASSERT_FALSE(FindViolation(with).has_value());
    const FingerSystem a(free), b(with);
    const SimulationResult ra = Simulate(a, free), rb = Simulate(b, with);
    ASSERT_EQ(ra.x.size(), rb.x.size());
    for (std::size_t i = 0; i < ra.x.size(); ++i) ASSERT_EQ(ra.x[i], rb.x[i]) << i;
    EXPECT_EQ(rb.stats.events, 0);
    EXPECT_EQ(ra.stats.steps, rb.stats.steps);
    // the CSV: the same bytes once the contact columns are left out
    const Table ta = MakeTable(a, ra);
    Table tb = MakeTable(b, rb);
    ASSERT_NE(tb.Find("contact_fn_2"), nullptr);
    std::erase_if(tb.columns, [](const Column& col) {
      return col.name.rfind("contact_", 0) == 0 || col.name == "in_contact";
    });
    EXPECT_EQ(ToCsv(ta), ToCsv(tb));
  }
}

// (3) Hunt-Crossley and the friction of a single point
TEST(Contact, HuntCrossleyLawOfASinglePointMatchesTheFormula) {
  ContactParams p;
  for (double d : {1e-7, 1e-6, 3e-5})
    for (double v : {-0.5, -0.01, 0.0, 0.02, 0.3}) {
      const double want =
          std::max(0.0, p.stiffness * std::pow(d, 1.5) + p.damping * std::pow(d, 1.5) * v);
      EXPECT_NEAR(HuntCrossleyForce(p, d, v), want, 1e-14 * std::max(want, 1e-300))
          << d << " " << v;
    }
  EXPECT_EQ(HuntCrossleyForce(p, 0.0, 1.0), 0.0);
  EXPECT_EQ(HuntCrossleyForce(p, -1e-6, 1.0), 0.0);
  // v < -k / c pulls: clamped to 0
  EXPECT_EQ(HuntCrossleyForce(p, 1e-6, -1.1 * p.stiffness / p.damping), 0.0);

  // through the whole model: the tip 20 um into the ceiling, moving up and sideways
  Config c = ReferenceConfig(0.1);
  c.contact.exponent = 1.4;
  const Eigen::Vector3d q(0.3, 0.4, 0.35), qd(0.6, -0.2, 0.5);
  const Pose pose = PoseAt(c.finger, q);
  const double y0 = pose.o[3][1] - 2e-5;
  c.objects = {Ceiling(y0)};
  const FingerSystem sys(c);
  const Signals sig = sys.Evaluate(0.0, sys.MakeState(q, qd));
  // the tip's velocity from this file's Jacobian: v = sum_k z x (tip - o_k) q'_k
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d r = pose.o[3] - pose.o[k];
    v += qd[k] * Eigen::Vector2d(-r[1], r[0]);
  }
  const double d = pose.o[3][1] - y0, rate = v[1];  // penetration grows as the tip rises
  const double fn =
      c.contact.stiffness * std::pow(d, 1.4) + c.contact.damping * std::pow(d, 1.4) * rate;
  ASSERT_GT(fn, 0.0);
  const double ft = -c.contact.friction * fn * std::tanh(v[0] / c.contact.slip_velocity);
  EXPECT_TRUE(sig.in_contact);
  EXPECT_NEAR(sig.contact_fn, fn, 1e-9 * fn);
  EXPECT_NEAR(sig.contact_ft, ft, 1e-9 * fn);
  EXPECT_NEAR((sig.contact_point - pose.o[3]).norm(), 0.0, 1e-15);
  const Eigen::Vector3d tau_c = TorqueOfTipForce(
      pose, pose.o[3], fn * Eigen::Vector2d(0.0, -1.0) + ft * Eigen::Vector2d(1.0, 0.0));
  EXPECT_LT((sig.contact_tau - tau_c).cwiseAbs().maxCoeff(), 1e-9 * tau_c.cwiseAbs().maxCoeff());
}

// an event of the test's own: where this file's tip clearance to the ceiling falls through 0
class OnsetProbe final : public Event {
 public:
  OnsetProbe(const FingerParams& f, double y0) : f_(f), y0_(y0) {}
  double Value(double, const State& x) const override {
    return y0_ - PoseAt(f_, x.segment<3>(idx::kQ)).o[3][1];
  }
  EventDirection direction() const override { return EventDirection::kFalling; }
  EventOutcome Apply(double t, State& x) override {
    if (!found) {
      found = true;
      t_on = t;
      x_on = x;
    }
    return {EventAction::kContinue, ""};
  }
  bool found = false;
  double t_on = 0.0;
  State x_on = State::Zero();

 private:
  FingerParams f_;
  double y0_;
};

// (4) the onset is located: no contact before it, penetration ~0 there, contact right after
TEST(Contact, OnsetIsLocatedAsAnEvent) {
  for (Solver s : {Solver::kRosenbrock, Solver::kRk45, Solver::kBdf, Solver::kRk4}) {
    SCOPED_TRACE(static_cast<int>(s));
    Config c = Pressing(1.0, 0.3);
    c.simulation.solver = s;
    c.simulation.rtol = 1e-10;
    c.simulation.atol = 1e-12;
    c.simulation.step = 1e-5;
    c.simulation.output_dt = 1e-3;
    const FingerSystem sys(c);
    const State x0 = StartState(sys, c);
    OnsetProbe probe(c.finger, 0.03);
    Event* events[] = {&probe};
    const SimulationResult r = Simulate(
        sys, x0, c.simulation, OutputTimes(c.simulation.duration, c.simulation.output_dt), events);
    ASSERT_TRUE(probe.found);
    EXPECT_GT(probe.t_on, 0.05);
    const double clearance =
        ContactClearance(sys.finger(), c.objects, c.contact, 0, probe.x_on.segment<3>(idx::kQ));
    EXPECT_LT(std::abs(clearance), 1e-12) << "penetration at the located onset";
    // the model's own event is there too: the run has more events than the probe's
    EXPECT_GE(r.stats.events, 2);
    const Table t = MakeTable(sys, r);
    for (std::size_t i = 0; i < t.rows(); ++i) {
      const double ti = Col(t, "t", i);
      if (ti >= probe.t_on) break;
      ASSERT_EQ(Col(t, "in_contact", i), 0.0) << ti;
      ASSERT_EQ(Col(t, "contact_fn", i), 0.0) << ti;
    }
    // samples at the onset and 10 us after it (a run with output times there): the model's
    // contact starts at the probe's time
    const std::vector<double> times = {0.0, probe.t_on, probe.t_on + 1e-5};
    const SimulationResult at = Simulate(sys, x0, c.simulation, times);
    const Table ta = MakeTable(sys, at);
    const double d_on =
        -ContactClearance(sys.finger(), c.objects, c.contact, 0, at.x[1].segment<3>(idx::kQ));
    EXPECT_LT(std::abs(d_on), 1e-11) << "penetration at the onset, m";
    EXPECT_LT(Col(ta, "contact_fn", 1), 1e-6);
    EXPECT_EQ(Col(ta, "in_contact", 2), 1.0);
    EXPECT_GT(Col(ta, "contact_fn", 2), 0.0);
    EXPECT_GE(at.stats.events, 1);
  }
}

// the energy audit closes with contact: the contact's elastic energy is in E_pot, its damping
// and friction losses in E_damp
TEST(Contact, EnergyAuditClosesWithContact) {
  Config c = Pressing(1.0, 1.0);
  c.simulation.output_dt = 1e-3;
  const FingerSystem sys(c);
  const Table t = MakeTable(sys, Simulate(sys, c));
  const std::size_t last = t.rows() - 1;
  const double lhs = Col(t, "E_mech", last) - Col(t, "E_mech", 0);
  const double rhs = Col(t, "W_tendon", last) - Col(t, "E_damp", last);
  EXPECT_NEAR(lhs, rhs, 1e-7 * std::abs(Col(t, "W_tendon", last)));
}

// a finger closing with its link capsules on a circle settles where the same balance holds;
// the normal is this file's: from the circle's centre through the CSV's contact point
TEST(Contact, StaticGraspWithCapsulesOnACircleBalances) {
  Config c = Pressing(1.0, 8.0);
  ObjectParams rod;
  rod.type = ObjectKind::kCircle;
  rod.center = {0.068, 0.032};
  rod.radius = 0.008;
  c.objects = {rod};
  c.contact.links = true;
  c.contact.link_radius = 0.004;
  ASSERT_FALSE(FindViolation(c).has_value()) << FindViolation(c)->message;
  const FingerSystem sys(c);
  const Table t = MakeTable(sys, Simulate(sys, c));
  const std::size_t last = t.rows() - 1;
  ASSERT_EQ(Col(t, "in_contact", last), 1.0);
  const Eigen::Vector3d q(Col(t, "q1", last), Col(t, "q2", last), Col(t, "q3", last));
  const Eigen::Vector3d tau(Col(t, "tau1", last), Col(t, "tau2", last), Col(t, "tau3", last));
  const Eigen::Vector2d p(Col(t, "contact_x", last), Col(t, "contact_y", last));
  const double fn = Col(t, "contact_fn", last), ft = Col(t, "contact_ft", last);
  ASSERT_GT(fn, 0.0);
  const Pose pose = PoseAt(c.finger, q);
  // the contact is on the distal link's capsule: p lies link_radius from its axis
  const Eigen::Vector2d a = pose.o[2], b = pose.o[3];
  const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  EXPECT_NEAR((p - (a + s * (b - a))).norm(), c.contact.link_radius, 1e-5);
  const Eigen::Vector2d n = (p - rod.center).normalized(), tang(-n[1], n[0]);
  const Eigen::Vector3d contact = TorqueOfTipForce(pose, p, fn * n + ft * tang);
  const Eigen::Vector3d spring = c.finger.stiffness.cwiseProduct(q - c.finger.rest_angles);
  const Eigen::Vector3d grav = GravityGradient(c.finger, q);
  const Eigen::Vector3d residual = tau - spring - grav + contact;
  const double scale = std::max({tau.cwiseAbs().maxCoeff(), spring.cwiseAbs().maxCoeff(),
                                 grav.cwiseAbs().maxCoeff(), contact.cwiseAbs().maxCoeff()});
  const double rel = residual.cwiseAbs().maxCoeff() / scale;
  ::testing::Test::RecordProperty("static_grasp_relative_residual", fmt::format("{:.3g}", rel));
  EXPECT_LT(rel, 1e-8) << "residual " << residual.transpose() << " scale " << scale;
  EXPECT_GT(contact.cwiseAbs().maxCoeff(), 0.1 * scale);
}

// two coincident planes push like one plane of twice the stiffness and damping (every force
// doubles exactly); the per-object columns hold each one's half
TEST(Contact, TwoCoincidentPlanesAreOnePlaneOfDoubleStiffness) {
  Config one = Pressing(1.0, 0.5);
  one.simulation.output_dt = 1e-3;
  one.contact.stiffness *= 2.0;
  one.contact.damping *= 2.0;
  Config two = Pressing(1.0, 0.5);
  two.simulation.output_dt = 1e-3;
  two.objects = {Ceiling(0.03), Ceiling(0.03)};
  const FingerSystem s1(one), s2(two);
  const Table t1 = MakeTable(s1, Simulate(s1, one)), t2 = MakeTable(s2, Simulate(s2, two));
  ASSERT_EQ(t1.rows(), t2.rows());
  ASSERT_EQ(t1.Find("contact_fn_1"), nullptr);
  double peak = 0.0;
  for (std::size_t i = 0; i < t1.rows(); ++i) {
    const double fn = Col(t1, "contact_fn", i);
    peak = std::max(peak, fn);
    EXPECT_NEAR(Col(t2, "contact_fn", i), fn, 1e-6 * (fn + 1e-3)) << i;
    EXPECT_NEAR(Col(t2, "q3", i), Col(t1, "q3", i), 1e-9) << i;
    EXPECT_EQ(Col(t2, "contact_fn_1", i), Col(t2, "contact_fn_2", i)) << i;
    EXPECT_NEAR(Col(t2, "contact_fn_1", i) + Col(t2, "contact_fn_2", i), Col(t2, "contact_fn", i),
                1e-12 * (fn + 1e-300));
    EXPECT_EQ(Col(t2, "contact_ft_1", i), Col(t2, "contact_ft_2", i)) << i;
  }
  EXPECT_GT(peak, 0.01);
}

template <class F>
Eigen::VectorXd Richardson(const F& f, double h) {
  const Eigen::VectorXd d1 = (f(h) - f(-h)) / (2.0 * h);
  const Eigen::VectorXd d2 = (f(0.5 * h) - f(-0.5 * h)) / h;
  return (4.0 * d2 - d1) / 3.0;
}

// the implicit solvers' Jacobian with contact (the contact torque's partials by central
// differences) against numeric derivatives of the whole right-hand side
TEST(Contact, JacobianMatchesNumericDerivativesInContact) {
  for (bool links : {false, true}) {
    Config c = ReferenceConfig(0.1);
    c.contact.links = links;
    c.contact.link_radius = 0.003;
    const Eigen::Vector3d q(0.3, 0.4, 0.35), qd(0.3, -0.2, 0.25);
    const Pose pose = PoseAt(c.finger, q);
    ObjectParams rod;
    rod.type = ObjectKind::kCircle;
    rod.radius = 0.01;
    // the rod's surface 30 um (plus the capsule) inside the tip, beside the distal link
    const Eigen::Vector2d side(-std::sin(pose.th[2]), std::cos(pose.th[2]));
    rod.center = pose.o[3] + (rod.radius + (links ? c.contact.link_radius : 0.0) - 3e-5) * side;
    c.objects = {rod};
    const FingerSystem sys(c);
    const Piece piece = sys.SegmentPiece(0.0);
    const State x = sys.MakeState(q, qd);
    ASSERT_TRUE(sys.Evaluate(0.0, x).in_contact);
    const int n = sys.size();
    StateMatrix J;
    State dfdt;
    sys.Jacobian(0.0, x, piece, J, dfdt);
    double worst = 0.0;
    for (int j = 0; j < n; ++j) {
      const double h = 1e-7 * std::max(1.0, std::abs(x[j]));
      const Eigen::VectorXd num = Richardson(
          [&](double d) {
            State xp = x, dx;
            xp[j] += d;
            sys.Derivative(0.0, xp, piece, dx);
            return Eigen::VectorXd(dx.head(n));
          },
          h);
      const double col = std::max(1.0, num.cwiseAbs().maxCoeff());
      for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(J(i, j) - num[i]) / col);
    }
    ::testing::Test::RecordProperty(links ? "jacobian_capsule_worst" : "jacobian_tip_worst",
                                    fmt::format("{:.3g}", worst));
    EXPECT_LT(worst, 1e-5) << "links " << links;
  }
}

// contact and hard joint stops in one run: the stops hold, and the audit with E_impact closes
TEST(Contact, WorksWithHardStops) {
  for (Solver s : {Solver::kRosenbrock, Solver::kBdf, Solver::kRk45}) {
    SCOPED_TRACE(static_cast<int>(s));
    Config c = Pressing(1.0, 1.0);
    c.simulation.solver = s;
    c.simulation.rtol = 1e-9;
    c.simulation.atol = 1e-11;
    c.simulation.output_dt = 1e-3;
    c.finger.joint_limits = {{-0.5, 0.3}, {-0.2, 0.5}, {-0.2, 1.2}};
    ASSERT_FALSE(FindViolation(c).has_value());
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    const Table t = MakeTable(sys, r);
    double worst = -1.0, touched = 0.0, locked = 0.0;
    for (std::size_t i = 0; i < t.rows(); ++i) {
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector2d& lim = c.finger.joint_limits[static_cast<std::size_t>(j)];
        const double qj = Col(t, fmt::format("q{}", j + 1), i);
        worst = std::max({worst, qj - lim[1], lim[0] - qj});
        if (Col(t, fmt::format("stop_tau{}", j + 1), i) != 0.0) locked = 1.0;
      }
      touched = std::max(touched, Col(t, "in_contact", i));
    }
    EXPECT_LE(worst, 1e-9);
    EXPECT_EQ(touched, 1.0);
    EXPECT_EQ(locked, 1.0);
    const std::size_t last = t.rows() - 1;
    const double lhs = Col(t, "E_mech", last) - Col(t, "E_mech", 0);
    const double rhs = Col(t, "W_tendon", last) - Col(t, "E_damp", last) - Col(t, "E_impact", last);
    EXPECT_NEAR(lhs, rhs, 1e-6 * std::abs(Col(t, "W_tendon", last)));
  }
}

// (5) bad objects: exit code 2, one line naming the file and the key
std::string Bad(const std::string& object, const std::string& extra = "") {
  std::string toml = testing::ReferenceToml("0.1") + "\n[[object]]\n" + object + "\n" + extra;
  try {
    ParseConfig(toml, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Contact, BadObjectsAreRefusedNamingTheKey) {
  const std::string r0 = Bad("type = \"circle\"\ncenter = [0.05, 0.05]\nradius = 0");
  EXPECT_NE(r0.find("bad.toml:"), std::string::npos) << r0;
  EXPECT_NE(r0.find("object[0].radius"), std::string::npos) << r0;
  const std::string rn = Bad("type = \"circle\"\ncenter = [0.05, 0.05]\nradius = -0.01");
  EXPECT_NE(rn.find("object[0].radius"), std::string::npos) << rn;
  const std::string n0 = Bad("type = \"plane\"\npoint = [0, 0.03]\nnormal = [0, 0]");
  EXPECT_NE(n0.find("object[0].normal"), std::string::npos) << n0;
  EXPECT_NE(n0.find("non-zero"), std::string::npos) << n0;
  // the straight finger's tip at (0.09, 0) is inside this circle
  const std::string in = Bad("type = \"circle\"\ncenter = [0.09, 0.005]\nradius = 0.01");
  EXPECT_NE(in.find("object[0]"), std::string::npos) << in;
  EXPECT_NE(in.find("starts inside"), std::string::npos) << in;
  const std::string below = Bad("type = \"plane\"\npoint = [0, 0.001]\nnormal = [0, -1]");
  EXPECT_EQ(below, "accepted");  // the straight finger is below this ceiling
  // with link capsules the finger's thickness counts
  const std::string thick = Bad("type = \"plane\"\npoint = [0, 0.001]\nnormal = [0, -1]",
                                "[contact]\nlinks = true\nlink_radius = 0.002\n");
  EXPECT_NE(thick.find("starts inside"), std::string::npos) << thick;
  const std::string type = Bad("type = \"box\"\ncenter = [0.05, 0.05]");
  EXPECT_NE(type.find("object[0].type"), std::string::npos) << type;
  const std::string miss = Bad("type = \"circle\"\ncenter = [0.05, 0.05]");
  EXPECT_NE(miss.find("object[0]"), std::string::npos) << miss;
  EXPECT_NE(miss.find("radius"), std::string::npos) << miss;
  const std::string wrong =
      Bad("type = \"plane\"\npoint = [0, 0.03]\nnormal = [0, -1]\nradius = 1");
  EXPECT_NE(wrong.find("object[0].radius"), std::string::npos) << wrong;  // does not apply
}

TEST(Contact, BadObjectExitsTwoWithOneLineNamingFileAndKey) {
  const auto dir = testing::TempDir("contact_cli");
  testing::WriteFile(dir / "bad.toml", testing::ReferenceToml("0.1") +
                                           "\n[[object]]\ntype = \"circle\"\ncenter = [0.05, "
                                           "0.05]\nradius = 0\n");
  const testing::CliResult r = testing::RunCli("simulate bad.toml -o out.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.toml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("object[0].radius"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// plot draws the contact forces of a run with objects (and no contact figure without them)
TEST(Contact, PlotDrawsTheContactForces) {
  const auto dir = testing::TempDir("contact_plot");
  testing::WriteFile(dir / "press.toml",
                     "[input]\nquantity = \"force\"\ntype = \"constant\"\nvalue = 1.0\n"
                     "[simulation]\nduration = 0.3\noutput_dt = 0.001\n"
                     "[[object]]\ntype = \"plane\"\npoint = [0, 0.03]\nnormal = [0, -1]\n");
  const testing::CliResult r = testing::RunCli("simulate press.toml -o press.csv --plot figs", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir / "figs" / "contact.png"), 1000u);
  const std::string dat = testing::ReadFile(dir / "figs" / "contact.dat");
  EXPECT_NE(dat.find("contact_fn"), std::string::npos) << dat.substr(0, 300);
  testing::WriteFile(dir / "free.toml",
                     "[input]\nquantity = \"force\"\ntype = \"constant\"\nvalue = 1.0\n"
                     "[simulation]\nduration = 0.1\n");
  ASSERT_EQ(testing::RunCli("simulate free.toml -o free.csv --plot free_figs", dir).exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "free_figs" / "contact.png"));
}

// export-mjcf says that the objects are not carried
TEST(Contact, ExportMjcfWarnsThatObjectsAreNotCarried) {
  const auto dir = testing::TempDir("contact_mjcf");
  const testing::CliResult r =
      testing::RunCli("export-mjcf '" + std::string(TCPFINGER_SOURCE_DIR) +
                          "/examples/grasp_cylinder_1W.toml' -o finger.xml",
                      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the 1 [[object]] table and [contact] are not carried"), std::string::npos)
      << r.err;
}

// the record of a run with objects reads back to itself
TEST(Contact, TheRecordOfObjectsReadsBack) {
  const std::string toml = testing::ReferenceToml("0.1") +
                           "\n[[object]]\ntype = \"circle\"\ncenter = [0.05, 0.05]\nradius = "
                           "0.01\n\n[[object]]\ntype = \"plane\"\npoint = [0, -0.02]\nnormal = "
                           "[0, 1]\n\n[contact]\nfriction = 0.5\n";
  const Config c = ParseConfig(toml, "objects.toml");
  ASSERT_EQ(c.objects.size(), 2u);
  EXPECT_EQ(c.objects[0].type, ObjectKind::kCircle);
  EXPECT_EQ(c.objects[0].radius, 0.01);
  EXPECT_EQ(c.objects[1].normal, Eigen::Vector2d(0.0, 1.0));
  EXPECT_EQ(c.contact.friction, 0.5);
  const std::string record = ToToml(c);
  EXPECT_NE(record.find("[[object]]\ntype = \"circle\""), std::string::npos) << record;
  const Config again = ParseConfig(record, "record.toml");
  EXPECT_EQ(ToToml(again), record);
  ASSERT_EQ(again.objects.size(), 2u);
  EXPECT_EQ(again.objects[1].point, Eigen::Vector2d(0.0, -0.02));
}

// an object's numbers are config values like any other: object[i].key (and object[i].key[j])
// for --set, fit, sweep and sensitivity; an element the config does not have, or a key that is
// not a number, is refused by name
TEST(Contact, ObjectValuesAreReachableByPath) {
  const std::string toml = testing::ReferenceToml("0.1") +
                           "\n[[object]]\ntype = \"circle\"\ncenter = [0.05, 0.05]\nradius = "
                           "0.01\n\n[[object]]\ntype = \"plane\"\npoint = [0, -0.02]\nnormal = "
                           "[0, 1]\n";
  Config c = ParseConfig(toml, "objects.toml");
  EXPECT_EQ(GetConfigValue(c, "object[0].radius"), 0.01);
  EXPECT_EQ(GetConfigValue(c, "object[0].center[1]"), 0.05);
  EXPECT_EQ(GetConfigValue(c, "object[1].point[1]"), -0.02);
  SetConfigValue(c, "object[0].center[0]", 0.07);
  SetConfigValue(c, "object[1].point", 0.5);  // every element of the vector
  EXPECT_EQ(c.objects[0].center, Eigen::Vector2d(0.07, 0.05));
  EXPECT_EQ(c.objects[1].point, Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(c.objects[0].radius, 0.01);  // nothing else changed
  for (const auto& [path, want] : std::vector<std::pair<std::string, std::string>>{
           {"object[2].radius", "the config has 2 [[object]] tables"},
           {"object[0].type", "expected a number, got a choice key"},
           {"object[0].centre", "unknown config path"},
           {"object[0].center[2]", "index 2 out of range"},
           {"object.radius", "unknown config path"},
           {"object[x].radius", "0-based index"}}) {
    try {
      GetConfigValue(c, path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << path << ": " << e.what();
    }
  }
  EXPECT_TRUE(ConfigPathsOverlap("object[0].center", "object[0].center[1]"));
  EXPECT_FALSE(ConfigPathsOverlap("object[0].center[0]", "object[0].center[1]"));
  EXPECT_FALSE(ConfigPathsOverlap("object[0].radius", "object[1].radius"));
  // through the CLI: --set moves the rod, the record holds the moved rod and reruns the same
  const std::filesystem::path dir = testing::TempDir("contact_set_object");
  const std::string example =
      std::string(TCPFINGER_SOURCE_DIR) + "/examples/grasp_cylinder_1W.toml";
  // (the first 3 s: the finger reaches the rod after about 2.5 s)
  const std::string shorter = " --set simulation.duration=3";
  auto r = testing::RunCli("simulate '" + example + "' -o a.csv" + shorter, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = testing::RunCli(
      "simulate '" + example + "' -o b.csv --set object[0].center[0]=0.07" + shorter, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(testing::ReadFile(dir / "a.csv"), testing::ReadFile(dir / "b.csv"));
  EXPECT_NE(testing::ReadFile(dir / "b.config.toml").find("center = [0.07, 0.028]"),
            std::string::npos);
  r = testing::RunCli("simulate b.config.toml -o c.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadFile(dir / "b.csv"), testing::ReadFile(dir / "c.csv"));
  r = testing::RunCli("simulate '" + example + "' -o d.csv --set object[1].radius=0.01", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("object[1].radius"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "d.csv"));
}

}  // namespace
}  // namespace tcpfinger
