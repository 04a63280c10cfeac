#pragma once
/// @file controller.hpp
/// A feedback controller in the loop ([controller], docs/control.md): instead of the open-loop
/// [input] profile, a discrete PID law computes the muscle's input from a measured signal,
/// sampled every sample_time and held between samples, with a temperature supervisor.

#include <cstdint>
#include <limits>

#include "tcpfinger/params/input.hpp"

namespace tcpfinger {

enum class ControllerKind { kNone, kPid };

/// The controlled (measured) signal.
enum class MeasureKind { kQ1, kQ2, kQ3, kQSum, kTipX, kTipY, kS, kF };

enum class AntiWindup { kClamp, kNone };

struct ControllerParams {
  ControllerKind type = ControllerKind::kNone;  ///< kNone: no [controller] (open loop)
  Quantity quantity = Quantity::kPower;         ///< what the controller's output u drives
  MeasureKind measure = MeasureKind::kQ1;
  /// the reference r(t), in the measured signal's unit (its `quantity` is not used)
  InputSpec reference;
  double kp = 0.0;  ///< output unit per measured unit
  double ki = 0.0;  ///< output unit per measured unit per s
  double kd = 0.0;  ///< output unit s per measured unit
  /// feedforward ff(t) = feedforward_gain r(t) + the [controller.feedforward] profile (when
  /// has_feedforward), added to the law's output before the clamp (docs/control.md)
  double feedforward_gain = 0.0;   ///< output unit per measured unit
  InputSpec feedforward;           ///< in the output's unit (its `quantity` is not used)
  bool has_feedforward = false;    ///< a [controller.feedforward] table was given
  double sample_time = 0.01;       ///< Ts, s
  double derivative_filter = 0.0;  ///< Tf, s (0: the plain difference quotient)
  double output_min = 0.0;         ///< output unit (a heater cannot cool)
  double output_max = std::numeric_limits<double>::infinity();  ///< output unit (required)
  AntiWindup anti_windup = AntiWindup::kClamp;
  /// temperature supervisor: above it the output is 0 until the muscle is `hysteresis` below
  double max_temperature = std::numeric_limits<double>::infinity();  ///< deg C (inf: off)
  double hysteresis = 5.0;                                           ///< K
  // the sensor
  double delay = 0.0;         ///< s: the controller sees y(t - delay)
  double noise = 0.0;         ///< standard deviation of Gaussian noise, measured unit
  double quantization = 0.0;  ///< resolution step of the measurement, measured unit (0: none)
  double seed = 1.0;          ///< the noise's seed, an integer in [0, 2^53]
  bool enabled() const { return type != ControllerKind::kNone; }
};

const char* MeasureName(MeasureKind m);
/// The measured signal's unit: "rad", "m" or "N".
const char* MeasureUnit(MeasureKind m);

}  // namespace tcpfinger
