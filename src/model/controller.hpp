#pragma once
/// @file controller.hpp
/// The sampled feedback controller of [controller] (docs/control.md): the discrete PID law,
/// the sensor (delay, noise, quantization) and the temperature supervisor. The law is a pure
/// function of its memory (ControlState, kept in the run's Mode); the per-run object that the
/// integration driver calls at each sample time is FingerSystem::MakeEvents' first event.

#include <memory>

#include "tcpfinger/model/event.hpp"
#include "tcpfinger/model/state.hpp"
#include "tcpfinger/params/controller.hpp"

namespace tcpfinger {

class FingerSystem;

/// One sample k of the discrete PID law at t_k = k Ts, exactly as docs/control.md states it:
///   e_k = r_k - y_k (e_{-1} = e_0, I_{-1} = D_{-1} = 0)
///   D_k = (Tf D_{k-1} + kd (e_k - e_{k-1})) / (Tf + Ts)
///   v   = kp e_k + I_{k-1} + ki Ts e_k + D_k + ff_k
///   I_k = I_{k-1} if anti_windup = "clamp" and (v > output_max and e_k > 0, or v < output_min
///         and e_k < 0), else I_{k-1} + ki Ts e_k
///   u_k = clamp(kp e_k + I_k + D_k + ff_k, output_min, output_max)
/// `s` holds sample k-1 (s.k = -1 before the first) and receives sample k (ref, y, e, u, I, D).
/// `hold_integral` (the supervisor has the output off) keeps I_k = I_{k-1}.
void PidSample(const ControllerParams& p, long k, double r, double y, double ff, ControlState& s,
               bool hold_integral = false);

/// The controlled signal at (t, x) before the sensor (no delay, noise or quantization), in
/// MeasureUnit(measure): a joint angle or their sum, the fingertip position, the tendon
/// excursion, or the tendon force (with the input `piece` and `mode`).
double MeasureSignal(const FingerSystem& system, MeasureKind measure, double t, const State& x,
                     const Piece& piece, const Mode& mode);

/// The standard normal deviate of noise sample k of a seed (SplitMix64 of (seed, k), then
/// Box-Muller): the same for the same (seed, k) on every run and thread.
double NoiseSample(std::uint64_t seed, long k);

/// The controller's event of one run: at every sample time it measures, runs the supervisor
/// and the law, stores the sample in run.mode.control and sets run.piece to the held output.
std::unique_ptr<Event> MakeControllerEvent(const FingerSystem& system, RunContext& run);

}  // namespace tcpfinger
