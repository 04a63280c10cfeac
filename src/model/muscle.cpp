// The muscle seam: which model a config calls for, and the electrical columns they share.
#include "tcpfinger/model/muscle.hpp"

#include "muscles/muscles.hpp"

namespace tcpfinger {

std::unique_ptr<const MuscleModel> MakeMuscleModel(const MuscleParams& params, Quantity quantity) {
  switch (params.model) {
    case MuscleKind::kNone:
      return muscles::MakeDirectForce();
    case MuscleKind::kThermal:
      return muscles::MakeThermal(params, quantity);
    case MuscleKind::kTransferFunction:
      return muscles::MakeTransferFunction(params, quantity);
  }
  return muscles::MakeDirectForce();
}

std::vector<SignalColumn> ElectricColumns(Quantity qty) {
  std::vector<SignalColumn> cols;
  if (qty == Quantity::kForce || qty == Quantity::kTemperature) return cols;
  cols.push_back({"P", "W", "electrical power",
                  [](const ActuatorSignals& s, const double*) { return s.power; }});
  if (qty == Quantity::kVoltage)
    cols.push_back({"V", "V", "the prescribed voltage",
                    [](const ActuatorSignals& s, const double*) { return s.input; }});
  if (qty == Quantity::kCurrent)
    cols.push_back({"I", "A", "the prescribed current",
                    [](const ActuatorSignals& s, const double*) { return s.input; }});
  if (qty == Quantity::kVoltage || qty == Quantity::kCurrent)
    cols.push_back({"R", "ohm", "muscle resistance R(T)",
                    [](const ActuatorSignals& s, const double*) { return s.resistance; }});
  cols.push_back({"E_elec", "J", "electrical energy in since t = 0",
                  [](const ActuatorSignals&, const double* b) { return b[block::kEElec]; }});
  return cols;
}

}  // namespace tcpfinger
