#pragma once
/// @file input_signal.hpp
/// The input profile as a piecewise-smooth signal with known breakpoints. Between two
/// breakpoints the signal is one smooth Piece; the integrators stop and restart at every
/// breakpoint and evaluate the piece of the current segment only, so a step or a table kink
/// never falls inside an integration step.

#include <array>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/input.hpp"

namespace tcpfinger {

/// One actuator's input on a segment, one smooth piece: u(t) = c0 + c1 t + amp sin(omega t +
/// phase), or with a sweep rate (a chirp) u(t) = c0 + c1 t + amp sin(phase + omega tau + rate
/// tau^2 / 2), tau = t - tr.
struct PieceShape {
  double c0 = 0.0, c1 = 0.0, amp = 0.0, omega = 0.0, phase = 0.0;
  double rate = 0.0;  ///< rad/s^2: d omega / dt (0: a plain sine)
  double tr = 0.0;    ///< s: the reference time of a chirp's phase
  double fan = 0.0;   ///< the fan on this segment (input.fan): 0 off, 1 on
  double operator()(double t) const;
  /// du/dt.
  double Derivative(double t) const;
};

/// The inputs of every actuator on one segment: the first actuator's is the Piece itself, the
/// others' are in `others` (FingerSystem::SegmentPiece).
struct Piece : PieceShape {
  std::array<PieceShape, kMaxActuators - 1> others{};  ///< actuators 1, 2, ...
  /// Actuator a's piece.
  const PieceShape& of(int a) const {
    return a == 0 ? *this : others[static_cast<std::size_t>(a - 1)];
  }
};

class InputSignal {
 public:
  explicit InputSignal(const Profile& profile);
  /// The piece valid on the segment that starts at (or contains) time t.
  PieceShape PieceAt(double t) const;
  /// u(t) with the piece of the segment containing t (right-continuous at breakpoints).
  double operator()(double t) const { return PieceAt(t)(t); }
  /// Breakpoints strictly inside (t_begin, t_end), sorted.
  std::vector<double> Breakpoints(double t_begin, double t_end) const;

 private:
  Profile p_;
};

/// The fan (0 or 1) at t from its switching points [[t, 0 or 1], ...] (InputSpec::fan): the
/// value of the last point at or before t, 0 before the first (right-continuous).
double FanAt(const std::vector<Eigen::Vector2d>& fan, double t);

/// The fan's switching times strictly inside (t_begin, t_end).
std::vector<double> FanBreakpoints(const std::vector<Eigen::Vector2d>& fan, double t_begin,
                                   double t_end);

}  // namespace tcpfinger
