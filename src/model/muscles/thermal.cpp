// The lumped electro-thermo-mechanical TCP muscle (Yip & Niemeyer, ICRA 2015, T-RO 2017),
// docs/muscle.md:
//   thermal:    C_th T' = P - Q(T) - [work_coupling] G(T) s'
//   heat loss:  Q = lambda (T - T_amb)                                  (convection = "linear")
//               Q = lambda (|dT| / dT_ref)^n dT + eps sigma A (T_K^4 - T_amb,K^4)  ("natural")
//               with the fan on: lambda_fan dT (forced convection) in place of the convective term
//   force law:  F_law = pretension - k s - b s' + G(T)               (tension only outside)
//               G(T) = c (T - T_amb), or k L (strain(T) - strain(T_amb)) for a geometry muscle
//               given a measured free-strain table (piecewise linear)
//   electrical: P = V^2 / R(T) or I^2 R(T), R(T) = R0 (1 + alpha_R (T - T0))
// With a temperature input T(t) is prescribed: no heat balance, no state. A muscle given by its
// geometry runs on its derived lumped values (model/muscle_geometry.hpp).
#include <fmt/format.h>

#include <cmath>

#include "muscles.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/model/muscle_geometry.hpp"

namespace tcpfinger::muscles {

namespace {

class Thermal final : public MuscleModel {
 public:
  Thermal(const MuscleParams& p, Quantity q)
      : m_(LumpedMuscle(p)), qty_(q), thermal_force_(CalcDerivedMuscle(p).thermal_force) {}

  int num_states() const override { return qty_ == Quantity::kTemperature ? 0 : 1; }
  void InitialState(double* z) const override {
    if (num_states() == 1) z[0] = m_.initial_temperature;
  }

  void Evaluate(const MuscleIn& in, const double* z, MuscleOut& out, double* dz) const override {
    const MuscleParams& m = m_;
    const double u = in.u;
    const double temp = qty_ == Quantity::kTemperature ? u : z[0];
    double power = 0.0, resistance = 0.0;
    if (qty_ == Quantity::kVoltage || qty_ == Quantity::kCurrent) {
      resistance = m.resistance * (1.0 + m.resistance_tempco * (temp - m.reference_temperature));
      if (!(resistance > 0.0))
        throw SimulationError(fmt::format(
            "t = {:.6g} s: muscle resistance R(T) = {:.4g} ohm at T = {:.4g} deg C is not positive "
            "(check muscle.resistance_tempco)",
            in.t, resistance, temp));
      power = qty_ == Quantity::kVoltage ? u * u / resistance : u * u * resistance;
    } else if (qty_ == Quantity::kPower) {
      power = u;
    }
    const double dtemp = temp - m.ambient_temperature;
    const double thermal = ThermalForce(temp, dtemp, nullptr);
    out.force_raw = m.pretension - m.stiffness * in.s - m.damping * in.sd + thermal;
    const bool taut = out.force_raw > 0.0;
    const double active = taut ? thermal * in.sd : 0.0;
    if (qty_ != Quantity::kTemperature) {
      const double coupling = m.work_coupling ? active : 0.0;
      const double loss = HeatLoss(temp, dtemp, in.fan, nullptr);
      dz[0] = (power - loss - coupling) / m.heat_capacity;
      out.heat_loss = loss;
    }
    out.power = power;
    out.active_power = active;
    out.temperature = temp;
    out.resistance = resistance;
  }

  void Partials(const MuscleIn& in, const double* z, MusclePartials& p) const override {
    using P = MusclePartials;
    const MuscleParams& m = m_;
    const double u = in.u;
    const bool prescribed = qty_ == Quantity::kTemperature;
    const double temp = prescribed ? u : z[0];
    // column of the temperature: the input itself when prescribed, else the state
    const int col_t = prescribed ? P::kU : P::kState;
    double dpower_du = 0.0, dpower_dt = 0.0;
    if (qty_ == Quantity::kVoltage || qty_ == Quantity::kCurrent) {
      const double resistance =
          m.resistance * (1.0 + m.resistance_tempco * (temp - m.reference_temperature));
      if (!(resistance > 0.0))
        throw SimulationError(fmt::format(
            "t = {:.6g} s: muscle resistance R(T) = {:.4g} ohm at T = {:.4g} deg C is not positive "
            "(check muscle.resistance_tempco)",
            in.t, resistance, temp));
      const double dr_dt = m.resistance * m.resistance_tempco;
      if (qty_ == Quantity::kVoltage) {  // P = u^2 / R(T)
        dpower_du = 2.0 * u / resistance;
        dpower_dt = -u * u / (resistance * resistance) * dr_dt;
      } else {  // P = u^2 R(T)
        dpower_du = 2.0 * u * resistance;
        dpower_dt = u * u * dr_dt;
      }
    } else if (qty_ == Quantity::kPower) {
      dpower_du = 1.0;
    }
    const double dtemp = temp - m.ambient_temperature;
    double dthermal = 0.0;
    const double thermal = ThermalForce(temp, dtemp, &dthermal);
    const double force_raw = m.pretension - m.stiffness * in.s - m.damping * in.sd + thermal;
    p.d(P::kForceRaw, P::kS) = -m.stiffness;
    p.d(P::kForceRaw, P::kSd) = -m.damping;
    p.d(P::kForceRaw, col_t) += dthermal;
    // active = G(T) s' while taut (G = c (T - T_amb) for a constant eps_T)
    double dactive_dt = 0.0, dactive_dsd = 0.0;
    if (force_raw > 0.0) {
      dactive_dt = dthermal * in.sd;
      dactive_dsd = thermal;
    }
    p.d(P::kActivePower, col_t) += dactive_dt;
    p.d(P::kActivePower, P::kSd) = dactive_dsd;
    if (!prescribed) {
      p.d(P::kPower, P::kU) = dpower_du;
      p.d(P::kPower, P::kState) = dpower_dt;
      double dloss = 0.0;
      HeatLoss(temp, dtemp, in.fan, &dloss);
      p.d(P::kHeatLoss, P::kState) = dloss;
      // C_th T' = P - Q(T) - [coupling] active
      const double cpl = m.work_coupling ? 1.0 : 0.0, inv_c = 1.0 / m.heat_capacity;
      p.d(P::kStateRate, P::kU) = dpower_du * inv_c;
      p.d(P::kStateRate, P::kState) = (dpower_dt - dloss - cpl * dactive_dt) * inv_c;
      p.d(P::kStateRate, P::kSd) = -cpl * dactive_dsd * inv_c;
    }
  }

  double Temperature(const MuscleIn& in, const double* z) const override {
    return qty_ == Quantity::kTemperature ? in.u : z[0];
  }

  std::optional<TemperatureLimit> temperature_limit() const override {
    return TemperatureLimit{m_.max_temperature, m_.stop_at_max_temperature};
  }

  std::vector<SignalColumn> Columns() const override {
    std::vector<SignalColumn> cols;
    cols.push_back({"T", "deg C", "muscle temperature",
                    [](const ActuatorSignals& s, const double*) { return s.temperature; }});
    for (auto& c : ElectricColumns(qty_)) cols.push_back(std::move(c));
    if (num_states() == 1) {
      cols.push_back({"E_loss", "J", "heat lost to the surroundings since t = 0",
                      [](const ActuatorSignals&, const double* b) { return b[block::kELoss]; }});
      const double c_th = m_.heat_capacity, t_init = m_.initial_temperature;
      cols.push_back({"E_stored", "J", "heat stored, C_th (T - T(0))",
                      [c_th, t_init](const ActuatorSignals&, const double* b) {
                        return c_th * (b[block::kMuscle] - t_init);
                      }});
    }
    cols.push_back({"W_active", "J",
                    "work of the muscle's active force G(T) (c (T - T_amb)) on the tendon",
                    [](const ActuatorSignals&, const double* b) { return b[block::kWActive]; }});
    return cols;
  }

 private:
  // the force law's thermal term G(T) and dG/dT: c (T - T_amb), or a measured free-strain
  // table's k L (strain(T) - strain(T_amb)), piecewise linear (model/muscle_geometry.hpp)
  double ThermalForce(double temp, double dtemp, double* slope) const {
    if (thermal_force_.empty()) {
      if (slope) *slope = m_.thermal_coefficient;
      return m_.thermal_coefficient * dtemp;
    }
    return PiecewiseLinear(thermal_force_, temp, slope);
  }

  // the heat loss Q(T) to the surroundings, W, and dQ/dT in `slope`
  double HeatLoss(double temp, double dtemp, double fan, double* slope) const {
    const MuscleParams& m = m_;
    const bool fan_on = fan > 0.5;
    if (m.convection == Convection::kLinear) {
      const double lambda = fan_on ? m.heat_loss_fan : m.heat_loss;
      if (slope) *slope = lambda;
      return lambda * dtemp;
    }
    // natural convection, h ~ dT^n: Q = lambda (|dT| / dT_ref)^n dT, dQ/dT = (n + 1) lambda
    // (...)^n; forced by the fan: lambda_fan dT
    double q = 0.0, dq = 0.0;
    if (fan_on) {
      q = m.heat_loss_fan * dtemp;
      dq = m.heat_loss_fan;
    } else {
      const double g =
          std::pow(std::abs(dtemp) / m.convection_reference_rise, m.convection_exponent);
      q = m.heat_loss * g * dtemp;
      dq = (m.convection_exponent + 1.0) * m.heat_loss * g;
    }
    // radiation to surroundings at T_amb: eps sigma A (T^4 - T_amb^4), in kelvin
    if (m.radiation_coefficient != 0.0) {
      const double tk = temp + kZeroCelsius, ta = m.ambient_temperature + kZeroCelsius;
      q += m.radiation_coefficient * (tk * tk * tk * tk - ta * ta * ta * ta);
      dq += 4.0 * m.radiation_coefficient * tk * tk * tk;
    }
    if (slope) *slope = dq;
    return q;
  }

  MuscleParams m_;  // lumped
  Quantity qty_;
  std::vector<Eigen::Vector2d> thermal_force_;  // a strain table's G(T) points (else empty)
};

}  // namespace

std::unique_ptr<const MuscleModel> MakeThermal(const MuscleParams& params, Quantity quantity) {
  return std::make_unique<Thermal>(params, quantity);
}

}  // namespace tcpfinger::muscles
