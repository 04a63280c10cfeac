#include "controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <numbers>
#include <utility>

#include "tcpfinger/model/kinematics.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/random.hpp"
#include "time_grid.hpp"

namespace tcpfinger {

void PidSample(const ControllerParams& p, long k, double r, double y, double ff, ControlState& s,
               bool hold_integral) {
  const bool first = s.k < 0;
  const double e = r - y;
  const double e_prev = first ? e : s.e;
  const double i_prev = first ? 0.0 : s.integral;
  const double d_prev = first ? 0.0 : s.derivative;
  const double ts = p.sample_time, tf = p.derivative_filter;
  const double d = (tf * d_prev + p.kd * (e - e_prev)) / (tf + ts);
  const double v = p.kp * e + i_prev + p.ki * ts * e + d + ff;
  const bool hold = hold_integral || (p.anti_windup == AntiWindup::kClamp &&
                                      ((v > p.output_max && e > 0) || (v < p.output_min && e < 0)));
  const double integral = hold ? i_prev : i_prev + p.ki * ts * e;
  s.k = k;
  s.ref = r;
  s.y = y;
  s.e = e;
  s.integral = integral;
  s.derivative = d;
  s.u = std::clamp(p.kp * e + integral + d + ff, p.output_min, p.output_max);
}

double MeasureSignal(const FingerSystem& system, MeasureKind measure, double t, const State& x,
                     const Piece& piece, const Mode& mode) {
  const Eigen::Vector3d q = x.segment<3>(idx::kQ);
  switch (measure) {
    case MeasureKind::kQ1:
      return q[0];
    case MeasureKind::kQ2:
      return q[1];
    case MeasureKind::kQ3:
      return q[2];
    case MeasureKind::kQSum:
      return q[0] + q[1] + q[2];
    case MeasureKind::kTipX:
      return CalcJointPositions(system.finger(), q)(0, 3);
    case MeasureKind::kTipY:
      return CalcJointPositions(system.finger(), q)(1, 3);
    case MeasureKind::kS:
      return system.finger().moment_arms().dot(q);
    case MeasureKind::kF: {
      State dx;
      Signals sig;
      system.Derivative(t, x, piece, mode, dx, &sig);
      return sig.actuators[0].force;
    }
  }
  return 0.0;
}

namespace {

class ControllerEvent final : public Event {
 public:
  ControllerEvent(const FingerSystem& system, RunContext& run)
      : system_(system),
        p_(system.controller()),
        run_(run),
        reference_(p_.reference.profile),
        feedforward_(p_.has_feedforward ? p_.feedforward.profile : Profile{}) {}

  bool located() const override { return false; }
  double Value(double, const State&) const override { return 1.0; }
  EventOutcome Apply(double, State&) override { return {}; }

  void SegmentStart(double t, State& x) override {
    // the previous output held through the segment (the driver set the input profile's piece,
    // which a controlled system does not use, except for the fan)
    ControlState& c = run_.mode.control;
    Piece held = run_.piece;
    held.c0 = c.u;
    held.c1 = held.amp = held.omega = held.phase = held.rate = 0.0;
    const double tk = GridTime(next_, p_.sample_time);
    if (t + 1e-9 * p_.sample_time >= tk) {
      const long k = next_++;
      // the sensor: delay (linear between samples), noise, quantization
      const double raw = MeasureSignal(system_, p_.measure, t, x, held, run_.mode);
      history_.emplace_back(t, raw);
      double y = Delayed(t - p_.delay);
      if (p_.noise > 0) y += p_.noise * NoiseSample(static_cast<std::uint64_t>(p_.seed), k);
      if (p_.quantization > 0) y = p_.quantization * std::round(y / p_.quantization);
      // the supervisor, on the muscle's true temperature
      if (std::isfinite(p_.max_temperature)) {
        const double temp = system_.Temperature(t, x);
        if (!c.supervisor_off && temp > p_.max_temperature) {
          c.supervisor_off = true;
          if (c.supervisor_acts++ == 0) c.supervisor_first = t;
        } else if (c.supervisor_off && temp < p_.max_temperature - p_.hysteresis) {
          c.supervisor_off = false;
        }
      }
      const double r = reference_(t);
      const double ff = p_.feedforward_gain * r + (p_.has_feedforward ? feedforward_(t) : 0.0);
      PidSample(p_, k, r, y, ff, c, c.supervisor_off);
      if (c.supervisor_off) c.u = 0.0;
      held.c0 = c.u;
    }
    run_.piece = held;
  }

 private:
  // the raw measurement at time `at` (<= the latest sample), linear between samples, the first
  // sample's value before it; samples no later one can need are dropped
  double Delayed(double at) {
    while (history_.size() > 2 && history_[1].first <= at) history_.pop_front();
    if (at <= history_.front().first) return history_.front().second;
    for (std::size_t i = 1; i < history_.size(); ++i) {
      const auto& [t1, y1] = history_[i];
      if (at <= t1) {
        const auto& [t0, y0] = history_[i - 1];
        return y0 + (at - t0) / (t1 - t0) * (y1 - y0);
      }
    }
    return history_.back().second;
  }

  const FingerSystem& system_;
  const ControllerParams& p_;
  RunContext& run_;
  InputSignal reference_, feedforward_;
  long next_ = 0;
  std::deque<std::pair<double, double>> history_;
};

}  // namespace

double NoiseSample(std::uint64_t seed, long k) {
  const std::uint64_t h = SplitMix64(SplitMix64(seed) ^ static_cast<std::uint64_t>(k));
  const double u1 = UnitInterval(SplitMix64(h ^ 0x632BE59BD9B4E019ull)),
               u2 = UnitInterval(SplitMix64(h));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::unique_ptr<Event> MakeControllerEvent(const FingerSystem& system, RunContext& run) {
  return std::make_unique<ControllerEvent>(system, run);
}

}  // namespace tcpfinger
