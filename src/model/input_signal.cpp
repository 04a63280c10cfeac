#include "tcpfinger/model/input_signal.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tcpfinger {

double PieceShape::operator()(double t) const {
  if (amp == 0.0) return c0 + c1 * t;
  if (rate == 0.0) return c0 + c1 * t + amp * std::sin(omega * t + phase);
  const double tau = t - tr;
  return c0 + c1 * t + amp * std::sin(phase + tau * (omega + 0.5 * rate * tau));
}

double PieceShape::Derivative(double t) const {
  if (amp == 0.0) return c1;
  if (rate == 0.0) return c1 + amp * omega * std::cos(omega * t + phase);
  const double tau = t - tr;
  return c1 + amp * (omega + rate * tau) * std::cos(phase + tau * (omega + 0.5 * rate * tau));
}

InputSignal::InputSignal(const Profile& profile) : p_(profile) {}

PieceShape InputSignal::PieceAt(double t) const {
  const Profile& p = p_;
  PieceShape out;
  const bool inside = t >= p.t0 && t < p.t1;
  switch (p.kind) {
    case ProfileKind::kConstant:
      out.c0 = p.value;
      break;
    case ProfileKind::kStep:
      out.c0 = inside ? p.value : p.before;
      break;
    case ProfileKind::kSine:
      if (inside) {
        out.c0 = p.offset;
        out.amp = p.amplitude;
        out.omega = 2.0 * std::numbers::pi * p.frequency;
        out.phase = p.phase - out.omega * p.t0;
      } else {
        out.c0 = p.before;
      }
      break;
    case ProfileKind::kChirp:
      // u = offset + amplitude sin(phase + 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T))), tau = t - t0,
      // T = t1 - t0: the frequency rises linearly from f0 at t0 to f1 at t1
      if (inside) {
        out.c0 = p.offset;
        out.amp = p.amplitude;
        out.omega = 2.0 * std::numbers::pi * p.frequency;
        out.rate = 2.0 * std::numbers::pi * (p.frequency_end - p.frequency) / (p.t1 - p.t0);
        out.tr = p.t0;
        out.phase = p.phase;
        if (out.rate == 0.0) out.phase = p.phase - out.omega * p.t0;  // f1 = f0: the plain sine
      } else {
        out.c0 = p.before;
      }
      break;
    case ProfileKind::kPwm: {
      out.c0 = p.before;
      if (inside) {
        const double k = std::floor((t - p.t0) / p.period);
        const double on_end = p.t0 + (k + p.duty) * p.period;
        if (t < on_end) out.c0 = p.amplitude;
      }
      break;
    }
    case ProfileKind::kTable:
    case ProfileKind::kCsv: {
      const auto& pts = p.points;
      if (t < pts.front()[0] || pts.size() == 1) {
        out.c0 = pts.front()[1];
        break;
      }
      if (t >= pts.back()[0]) {
        out.c0 = pts.back()[1];
        break;
      }
      // segment k with pts[k].t <= t < pts[k+1].t
      auto it = std::upper_bound(pts.begin(), pts.end(), t,
                                 [](double v, const Eigen::Vector2d& pt) { return v < pt[0]; });
      const auto& b = *it;
      const auto& a = *(it - 1);
      out.c1 = (b[1] - a[1]) / (b[0] - a[0]);
      out.c0 = a[1] - out.c1 * a[0];
      break;
    }
  }
  return out;
}

std::vector<double> InputSignal::Breakpoints(double t_begin, double t_end) const {
  const Profile& p = p_;
  std::vector<double> bp;
  auto add = [&](double t) {
    if (t > t_begin && t < t_end) bp.push_back(t);
  };
  switch (p.kind) {
    case ProfileKind::kConstant:
      break;
    case ProfileKind::kStep:
    case ProfileKind::kSine:
    case ProfileKind::kChirp:
      add(p.t0);
      add(p.t1);
      break;
    case ProfileKind::kPwm: {
      add(p.t0);
      add(p.t1);
      const double first = std::max(0.0, std::floor((t_begin - p.t0) / p.period));
      for (double k = first;; k += 1.0) {
        const double on = p.t0 + k * p.period;
        if (on >= t_end || on >= p.t1) break;
        add(on);
        add(std::min(on + p.duty * p.period, p.t1));
      }
      break;
    }
    case ProfileKind::kTable:
    case ProfileKind::kCsv:
      for (const auto& pt : p.points) add(pt[0]);
      break;
  }
  std::sort(bp.begin(), bp.end());
  bp.erase(std::unique(bp.begin(), bp.end()), bp.end());
  return bp;
}

double FanAt(const std::vector<Eigen::Vector2d>& fan, double t) {
  double on = 0.0;
  for (const Eigen::Vector2d& p : fan) {
    if (p[0] > t) break;
    on = p[1];
  }
  return on;
}

std::vector<double> FanBreakpoints(const std::vector<Eigen::Vector2d>& fan, double t_begin,
                                   double t_end) {
  std::vector<double> out;
  for (const Eigen::Vector2d& p : fan)
    if (p[0] > t_begin && p[0] < t_end) out.push_back(p[0]);
  return out;
}

}  // namespace tcpfinger
