// The integration driver's event seam (model/event.hpp) with test-only events, for every
// solver: a known crossing time located to 1e-12 and a velocity jump that equals two glued runs,
// a state event at a crossing known from a tight reference, events that change nothing leave a
// run bit-identical, a stop, and a hard stop with restitution (the shape the joint-limit issue
// will take) that never lets the joint pass its limit.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model_support.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/params/names.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReferenceConfig;

const std::vector<Solver> kSolvers = {Solver::kRk45, Solver::kRk4, Solver::kBdf,
                                      Solver::kRosenbrock};

const char* Name(Solver s) { return SolverName(s); }

Config Tight(Solver s, double duration) {
  Config c = ReferenceConfig(duration);
  c.simulation.solver = s;
  c.simulation.rtol = 1e-11;
  c.simulation.atol = 1e-13;
  c.simulation.step = 2e-5;
  c.simulation.output_dt = 1e-3;
  c.initial.dq = {3.0, -4.0, 6.0};
  return c;
}

// g = t - t_event; at it the joint rates jump to -0.5 q'
class TimeJump final : public Event {
 public:
  explicit TimeJump(double t_event) : t_event_(t_event) {}
  double Value(double t, const State&) const override { return t - t_event_; }
  EventDirection direction() const override { return EventDirection::kRising; }
  EventOutcome Apply(double t, State& x) override {
    hits.push_back(t);
    x.segment<3>(idx::kQd) *= -0.5;
    return {EventAction::kRestart, ""};
  }
  std::vector<double> hits;

 private:
  double t_event_;
};

TEST(Events, KnownCrossingTimeAndVelocityJumpEqualTwoGluedRuns) {
  const double te = 0.12371, t_end = 0.3;
  for (Solver s : kSolvers) {
    SCOPED_TRACE(Name(s));
    const Config c = Tight(s, t_end);
    const FingerSystem sys(c);
    TimeJump jump(te);
    Event* events[] = {&jump};
    const SimulationResult r =
        Simulate(sys, StartState(sys, c), c.simulation, OutputTimes(t_end, 1e-3), events);
    ASSERT_EQ(jump.hits.size(), 1u);
    EXPECT_NEAR(jump.hits[0], te, 1e-12 * te);
    EXPECT_EQ(r.stats.events, 1);
    ASSERT_EQ(r.t.size(), 301u);

    // glued: a run to te, the jump, a run from there (the input is constant, so time-shifted)
    Config a = c;
    a.simulation.duration = te;
    a.simulation.output_dt = te;
    const SimulationResult ra = Simulate(FingerSystem(a), a);
    State x = ra.x.back();
    x.segment<3>(idx::kQd) *= -0.5;
    Config b = c;
    b.simulation.duration = t_end - te;
    b.simulation.output_dt = t_end - te;
    const SimulationResult rb = Simulate(FingerSystem(b), x, b.simulation);
    const double diff = (rb.x.back().head<6>() - r.x.back().head<6>()).cwiseAbs().maxCoeff();
    EXPECT_LT(diff, s == Solver::kBdf ? 1e-7 : 1e-9);
    // the energy integrals carry on across the restart
    EXPECT_NEAR(r.x.back()[idx::kEDamp], rb.x.back()[idx::kEDamp],
                (s == Solver::kBdf ? 1e-7 : 1e-9) * r.x.back()[idx::kEDamp]);
  }
}

// g = q1 - level, recording where it rises through zero (kContinue)
class Crossing final : public Event {
 public:
  Crossing(int joint, double level, EventDirection dir) : joint_(joint), level_(level), dir_(dir) {}
  double Value(double, const State& x) const override { return x[joint_] - level_; }
  EventDirection direction() const override { return dir_; }
  EventOutcome Apply(double t, State&) override {
    hits.push_back(t);
    return {};
  }
  std::vector<double> hits;

 private:
  int joint_;
  double level_;
  EventDirection dir_;
};

// The level q1 has at t_c = 0.137 s in a reference run (rk45 at rtol 1e-13): each solver finds
// the crossing there, to its own accuracy over |q1'|.
TEST(Events, StateEventAtAKnownCrossing) {
  const double tc = 0.137;
  Config ref = Tight(Solver::kRk45, 0.2);
  ref.simulation.rtol = 1e-13;
  ref.simulation.atol = 1e-15;
  const SimulationResult rr = Simulate(FingerSystem(ref), ref);
  const std::size_t kc = 137;
  ASSERT_EQ(rr.t[kc], tc);
  const double level = rr.x[kc][0], rate = rr.x[kc][3];
  ASSERT_GT(std::abs(rate), 0.3);
  // the reference's crossings of the level in that direction
  const EventDirection dir = rate > 0 ? EventDirection::kRising : EventDirection::kFalling;
  long crossings = 0;
  for (std::size_t k = 1; k < rr.t.size(); ++k) {
    const double a = rr.x[k - 1][0] - level, b = rr.x[k][0] - level;
    if (rate > 0 ? (a < 0 && b >= 0) : (a > 0 && b <= 0)) ++crossings;
  }
  ASSERT_GE(crossings, 1);
  for (Solver s : kSolvers) {
    SCOPED_TRACE(Name(s));
    const Config c = Tight(s, 0.2);
    const FingerSystem sys(c);
    Crossing cross(0, level, dir);
    Event* events[] = {&cross};
    Simulate(sys, StartState(sys, c), c.simulation, OutputTimes(0.2, 1e-3), events);
    ASSERT_EQ(static_cast<long>(cross.hits.size()), crossings);
    double nearest = 1.0;
    for (double t : cross.hits) nearest = std::abs(t - tc) < std::abs(nearest - tc) ? t : nearest;
    // q errors of about 1e-10 (rk45, rk4 at 2e-5 s) and 1e-8 (bdf) at these tolerances
    EXPECT_NEAR(nearest, tc, (s == Solver::kBdf ? 1e-7 : 1e-9) / std::abs(rate));
    RecordProperty(std::string("time_error_") + Name(s), testing::Sci(std::abs(nearest - tc)));
  }
}

// Events that change nothing (kContinue) leave every sample bit-identical and are all found: q1
// passes -0.05 rad three times.
TEST(Events, ContinueEventsLeaveTheRunBitIdentical) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(Name(s));
    Config c = Tight(s, 0.5);
    c.simulation.rtol = 1e-9;
    c.simulation.atol = 1e-11;
    c.simulation.step = 1e-4;
    c.actuators[0].input.profile.kind = ProfileKind::kTable;
    c.actuators[0].input.profile.points = {{0.0, 0.0}, {0.1, 1.5}, {0.3, 1.5}, {0.35, 0.0}};
    const FingerSystem sys(c);
    const std::vector<double> times = OutputTimes(0.5, 1e-3);
    const SimulationResult plain = Simulate(sys, StartState(sys, c), c.simulation, times);
    const double level = -0.05;
    Crossing either(0, level, EventDirection::kEither), rising(0, level, EventDirection::kRising);
    Event* events[] = {&either, &rising};
    const SimulationResult with = Simulate(sys, StartState(sys, c), c.simulation, times, events);
    ASSERT_EQ(with.x.size(), plain.x.size());
    for (std::size_t k = 0; k < plain.x.size(); ++k)
      ASSERT_TRUE(with.x[k] == plain.x[k]) << "sample " << k;
    EXPECT_EQ(with.stats.steps, plain.stats.steps);
    // every sign change between samples is an event, in order; rising ones every other
    std::vector<double> expected;
    for (std::size_t k = 1; k < plain.x.size(); ++k)
      if ((plain.x[k - 1][0] - level) * (plain.x[k][0] - level) < 0.0)
        expected.push_back(plain.t[k]);
    ASSERT_GE(expected.size(), 3u);
    ASSERT_EQ(either.hits.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_GT(either.hits[i], expected[i] - 1e-3);
      EXPECT_LE(either.hits[i], expected[i]);
    }
    long rises = 0;
    for (std::size_t k = 1; k < plain.x.size(); ++k)
      if (plain.x[k - 1][0] < level && plain.x[k][0] > level) ++rises;
    EXPECT_EQ(static_cast<long>(rising.hits.size()), rises);
    EXPECT_EQ(with.stats.events, static_cast<long>(either.hits.size() + rising.hits.size()));
  }
}

class StopAt final : public Event {
 public:
  double Value(double t, const State&) const override { return t - 0.0425; }
  EventOutcome Apply(double, State&) override {
    return {EventAction::kStop, "stopped by the test's event"};
  }
};

TEST(Events, StopEndsTheRunAtTheEvent) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(Name(s));
    const Config c = Tight(s, 0.1);
    const FingerSystem sys(c);
    StopAt stop;
    Event* events[] = {&stop};
    const SimulationResult r =
        Simulate(sys, StartState(sys, c), c.simulation, OutputTimes(0.1, 1e-3), events);
    EXPECT_TRUE(r.stopped_early);
    EXPECT_EQ(r.stop_reason, "stopped by the test's event");
    ASSERT_EQ(r.t.size(), 43u);  // 0 .. 0.042 s
    EXPECT_EQ(r.t.back(), 0.042);
  }
}

// A hard stop at q1 = -0.3 rad with restitution 0.5: g = q1 - q_min falling through zero flips
// q1'. The restarted solver starts just past the limit moving back, so only a falling g counts.
// Gravity presses the finger onto the stop, so the bounces shrink geometrically towards a
// resting contact that this test event does not model: it ends the run at the fifth contact.
class HardStop final : public Event {
 public:
  explicit HardStop(double q_min) : q_min_(q_min) {}
  double Value(double, const State& x) const override { return x[0] - q_min_; }
  EventDirection direction() const override { return EventDirection::kFalling; }
  EventOutcome Apply(double t, State& x) override {
    hits.push_back(t);
    if (hits.size() == 5) return {EventAction::kStop, "resting contact"};
    if (x[3] < 0.0) x[3] *= -0.5;
    return {EventAction::kRestart, ""};
  }
  std::vector<double> hits;

 private:
  double q_min_;
};

TEST(Events, HardStopWithRestitutionKeepsTheJointAtItsLimit) {
  for (Solver s : kSolvers) {
    SCOPED_TRACE(Name(s));
    Config c = Tight(s, 0.6);
    c.actuators[0].input.profile.value = 0.0;  // gravity takes q1 to -0.5 rad without the stop
    const FingerSystem sys(c);
    const double q_min = -0.3;
    HardStop stop(q_min);
    Event* events[] = {&stop};
    const SimulationResult r =
        Simulate(sys, StartState(sys, c), c.simulation, OutputTimes(0.6, 1e-4), events);
    ASSERT_EQ(stop.hits.size(), 5u);
    EXPECT_TRUE(r.stopped_early);
    for (std::size_t i = 1; i < stop.hits.size(); ++i) EXPECT_GT(stop.hits[i], stop.hits[i - 1]);
    double over = 0.0;
    for (const State& x : r.x) over = std::max(over, q_min - x[0]);
    // at the event the joint is past the limit by |q1'| times the bracket (1e-13 t), no more
    EXPECT_LT(over, 1e-10);
    EXPECT_GT(r.t.back(), stop.hits[3]);
    RecordProperty(std::string("past_the_limit_") + Name(s), testing::Sci(over));
  }
}

}  // namespace
}  // namespace tcpfinger
