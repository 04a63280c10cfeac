#pragma once
/// @file muscle.hpp
/// The seam between the input and the tendon: a muscle model turns the input (force, power,
/// voltage, current or temperature) and the tendon's motion into the tendon force, with states
/// of its own (a temperature, a transfer function's states), its power and heat terms for the
/// energy audit, and the output columns it adds. FingerSystem calls it once per right-hand-side
/// evaluation; a model is immutable and shared by threads. docs/muscle.md describes the models;
/// docs/muscle.md ("Adding a muscle model") says how to add one.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "tcpfinger/model/state.hpp"
#include "tcpfinger/params/input.hpp"
#include "tcpfinger/params/muscle.hpp"

namespace tcpfinger {

/// What a muscle sees at one instant.
struct MuscleIn {
  double t = 0.0;    ///< time, s (for messages)
  double u = 0.0;    ///< the input's value in its quantity's unit
  double s = 0.0;    ///< tendon excursion, m (positive as the finger flexes: the muscle shortens)
  double sd = 0.0;   ///< its rate, m/s
  double fan = 0.0;  ///< the fan (input.fan): 0 off, 1 on; constant between breakpoints
};

/// What a muscle gives back. Power and heat terms are rates of the energy-audit states.
struct MuscleOut {
  double force_raw = 0.0;     ///< the force law before the tension-only clamp, N
  double power = 0.0;         ///< electrical power in, W (rate of E_elec)
  double heat_loss = 0.0;     ///< heat lost to the surroundings, W (rate of E_loss)
  double active_power = 0.0;  ///< work rate of the active force on the tendon, W (rate of W_active)
  double temperature = 0.0;   ///< deg C (0 for a model without one)
  double resistance = 0.0;    ///< ohm (electric inputs)
};

/// The partial derivatives of a muscle's outputs with respect to its inputs and states at one
/// instant, for the right-hand side's exact Jacobian (FingerSystem::Jacobian). Row r, column c
/// of `d` is d(output r)/d(input c): rows force_raw, power, heat_loss, active_power, then the
/// state rates dz[0..n-1]; columns u, s, s', then the states z[0..n-1]. The caller zeroes `d`;
/// a model fills its non-zeros. At the tension-only kink (force_raw = 0) a model may take
/// either one-sided derivative (the clamp's own derivative is FingerSystem's).
struct MusclePartials {
  enum Row { kForceRaw = 0, kPower = 1, kHeatLoss = 2, kActivePower = 3, kStateRate = 4 };
  enum Col { kU = 0, kS = 1, kSd = 2, kState = 3 };
  static constexpr int kRows = kStateRate + kMaxMuscleStates, kCols = kState + kMaxMuscleStates;
  using Matrix = Eigen::Matrix<double, kRows, kCols>;
  Matrix d = Matrix::Zero();
};

/// Beyond this temperature no fibre material of a TCP muscle survives (nylon 6,6 melts at
/// about 260 deg C, and every polymer has decomposed long before): a run that gets there stops,
/// whatever stop_at_max_temperature says (docs/muscle.md, "Temperature safety"), deg C.
inline constexpr double kBeyondAnyMaterial = 1000.0;

/// The temperature a muscle must stay below (docs/muscle.md, "Temperature safety").
struct TemperatureLimit {
  double max = 0.0;   ///< deg C
  bool stop = false;  ///< stop the run at the limit (else warn)
  /// the run stops above it in any case: kBeyondAnyMaterial, or `max` if that is higher (a
  /// user who sets max_temperature above it asks for that limit, or none), deg C
  double ceiling() const { return max > kBeyondAnyMaterial ? max : kBeyondAnyMaterial; }
};

class MuscleModel {
 public:
  virtual ~MuscleModel() = default;
  /// Its own states, at most kMaxMuscleStates.
  virtual int num_states() const = 0;
  /// Their values at t = 0.
  virtual void InitialState(double* z) const = 0;
  /// The force law, the power and heat terms, and the rates of its states `dz` (which the
  /// caller has zeroed). Throws SimulationError (with the time) if it cannot go on.
  virtual void Evaluate(const MuscleIn& in, const double* z, MuscleOut& out, double* dz) const = 0;
  /// The exact partial derivatives of what Evaluate computes at the same (in, z) (`p.d` zeroed
  /// by the caller). Every model provides its own: tests/test_jacobian.cpp checks each against
  /// central differences of Evaluate. Throws as Evaluate does.
  virtual void Partials(const MuscleIn& in, const double* z, MusclePartials& p) const = 0;
  /// The input reaches the muscle this much later (a transfer function's dead time), s.
  virtual double input_delay() const { return 0.0; }
  /// The limit its temperature must stay below, if it has a temperature.
  virtual std::optional<TemperatureLimit> temperature_limit() const { return std::nullopt; }
  /// MuscleOut::temperature of Evaluate at (in, z), for the limit's check at every output
  /// sample. By default Evaluate itself; a model with a temperature overrides it with the cheap
  /// direct value.
  virtual double Temperature(const MuscleIn& in, const double* z) const {
    MuscleOut out;
    double dz[kMaxMuscleStates] = {};
    Evaluate(in, z, out, dz);
    return out.temperature;
  }
  /// The output columns it adds, in order (docs/output.md).
  virtual std::vector<SignalColumn> Columns() const = 0;
};

/// The model `params` and the input quantity call for: the tendon force itself for a force
/// input (MuscleKind::kNone), the thermal model, or the transfer function. `params` must be
/// valid (ValidateConfig).
std::unique_ptr<const MuscleModel> MakeMuscleModel(const MuscleParams& params, Quantity quantity);

/// The columns of the electrical input every muscle with an electric input has: P, V or I, R
/// and E_elec (none for force and temperature inputs).
std::vector<SignalColumn> ElectricColumns(Quantity quantity);

}  // namespace tcpfinger
