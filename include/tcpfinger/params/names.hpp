#pragma once
/// @file names.hpp
/// The one place where each enumeration of the config is spelled: the names that the TOML
/// files, the command line (--model, --solver), the run record and the docs use.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tcpfinger/params/config.hpp"

namespace tcpfinger {

/// An enumerator and its name in configs and on the command line.
template <class E>
struct NamedValue {
  E value;
  const char* name;
};

inline constexpr NamedValue<ModelKind> kModelKindNames[] = {{ModelKind::kFull, "full"},
                                                            {ModelKind::kPaper, "paper"}};
inline constexpr NamedValue<Solver> kSolverNames[] = {{Solver::kRk45, "rk45"},
                                                      {Solver::kRk4, "rk4"},
                                                      {Solver::kBdf, "bdf"},
                                                      {Solver::kRosenbrock, "rosenbrock"}};
inline constexpr NamedValue<Quantity> kQuantityNames[] = {{Quantity::kForce, "force"},
                                                          {Quantity::kPower, "power"},
                                                          {Quantity::kVoltage, "voltage"},
                                                          {Quantity::kCurrent, "current"},
                                                          {Quantity::kTemperature, "temperature"}};
inline constexpr NamedValue<ProfileKind> kProfileKindNames[] = {
    {ProfileKind::kConstant, "constant"}, {ProfileKind::kStep, "step"},
    {ProfileKind::kTable, "table"},       {ProfileKind::kCsv, "csv"},
    {ProfileKind::kSine, "sine"},         {ProfileKind::kPwm, "pwm"},
    {ProfileKind::kChirp, "chirp"}};
/// The muscle models a [muscle] table can name (kNone is "no table", so it has no name here).
inline constexpr NamedValue<MuscleKind> kMuscleKindNames[] = {
    {MuscleKind::kThermal, "thermal"}, {MuscleKind::kTransferFunction, "transfer_function"}};
/// The thermal muscle's heat loss ([muscle] convection).
inline constexpr NamedValue<Convection> kConvectionNames[] = {{Convection::kLinear, "linear"},
                                                              {Convection::kNatural, "natural"}};
/// How a thermal muscle is described ([muscle] parameters).
inline constexpr NamedValue<MuscleParameters> kMuscleParametersNames[] = {
    {MuscleParameters::kLumped, "lumped"}, {MuscleParameters::kGeometry, "geometry"}};

inline constexpr NamedValue<StopKind> kStopKindNames[] = {{StopKind::kHard, "hard"},
                                                          {StopKind::kCompliant, "compliant"}};
/// The shapes of an [[object]] table.
inline constexpr NamedValue<ObjectKind> kObjectKindNames[] = {{ObjectKind::kPlane, "plane"},
                                                              {ObjectKind::kCircle, "circle"}};

/// The controller types a [controller] table can name (kNone is "no table").
inline constexpr NamedValue<ControllerKind> kControllerKindNames[] = {
    {ControllerKind::kPid, "pid"}};
inline constexpr NamedValue<MeasureKind> kMeasureNames[] = {
    {MeasureKind::kQ1, "q1"},      {MeasureKind::kQ2, "q2"},      {MeasureKind::kQ3, "q3"},
    {MeasureKind::kQSum, "q_sum"}, {MeasureKind::kTipX, "tip_x"}, {MeasureKind::kTipY, "tip_y"},
    {MeasureKind::kS, "s"},        {MeasureKind::kF, "F"}};
inline constexpr NamedValue<AntiWindup> kAntiWindupNames[] = {{AntiWindup::kClamp, "clamp"},
                                                              {AntiWindup::kNone, "none"}};
/// The quantities a controller's output can be (temperature is not an actuator).
inline constexpr NamedValue<Quantity> kControlQuantityNames[] = {{Quantity::kForce, "force"},
                                                                 {Quantity::kPower, "power"},
                                                                 {Quantity::kVoltage, "voltage"},
                                                                 {Quantity::kCurrent, "current"}};

/// The analysis tables' choices: [sweep] method and a parameter's spacing, a fit parameter's
/// scale, the [tune] cost.
inline constexpr NamedValue<SweepMethod> kSweepMethodNames[] = {
    {SweepMethod::kGrid, "grid"}, {SweepMethod::kRandom, "random"}, {SweepMethod::kLhs, "lhs"}};
inline constexpr NamedValue<SensitivityMethod> kSensitivityMethodNames[] = {
    {SensitivityMethod::kOat, "oat"},
    {SensitivityMethod::kSobol, "sobol"},
    {SensitivityMethod::kMorris, "morris"}};
inline constexpr NamedValue<Spacing> kSpacingNames[] = {{Spacing::kLinear, "linear"},
                                                        {Spacing::kLog, "log"}};
inline constexpr NamedValue<FitScale> kFitScaleNames[] = {{FitScale::kLog, "log"},
                                                          {FitScale::kLinear, "linear"}};
inline constexpr NamedValue<TuneCost> kTuneCostNames[] = {
    {TuneCost::kIae, "iae"}, {TuneCost::kIse, "ise"}, {TuneCost::kItae, "itae"}};

/// The name of `value` in `table` ("?" if it has none).
template <class E, std::size_t N>
constexpr const char* NameIn(const NamedValue<E> (&table)[N], E value) {
  for (const auto& nv : table)
    if (nv.value == value) return nv.name;
  return "?";
}

/// The enumerator named `name` in `table`, if any.
template <class E, std::size_t N>
constexpr std::optional<E> ValueIn(const NamedValue<E> (&table)[N], std::string_view name) {
  for (const auto& nv : table)
    if (name == nv.name) return nv.value;
  return std::nullopt;
}

/// Every name of `table`, in order (for CLI11's IsMember and for messages).
template <class E, std::size_t N>
std::vector<std::string> NamesOf(const NamedValue<E> (&table)[N]) {
  std::vector<std::string> out;
  for (const auto& nv : table) out.emplace_back(nv.name);
  return out;
}

inline const char* ModelKindName(ModelKind k) { return NameIn(kModelKindNames, k); }
inline const char* SolverName(Solver s) { return NameIn(kSolverNames, s); }
inline const char* MuscleKindName(MuscleKind m) { return NameIn(kMuscleKindNames, m); }

}  // namespace tcpfinger
