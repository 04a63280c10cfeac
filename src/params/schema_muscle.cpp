// The [muscle] table (params/muscle.hpp): one declaration per key.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

// --- [muscle] -------------------------------------------------------------------------------

namespace {

using MuscleWhy = std::function<std::optional<std::string>(const MuscleParams&, const Context&)>;

// the first rule that says why
MuscleWhy FirstOf(std::vector<MuscleWhy> rules) {
  return [rules](const MuscleParams& m, const Context& ctx) -> std::optional<std::string> {
    for (const auto& r : rules)
      if (auto why = r(m, ctx)) return why;
    return std::nullopt;
  };
}

Quantity QuantityOf(const Context& ctx) {
  return ctx.input ? ctx.input->quantity : Quantity::kForce;
}

double MaxPoleRealPart(const std::vector<double>& a) {
  // the largest real part of the roots of a_0 s^n + ... + a_n (highest power first), from the
  // eigenvalues of the companion matrix
  const int n = static_cast<int>(a.size()) - 1;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) comp(0, j) = -a[static_cast<std::size_t>(j + 1)] / a[0];
  for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return es.eigenvalues().real().maxCoeff();
}

}  // namespace

Group<MuscleParams> MuscleGroup() {
  using M = MuscleParams;
  Group<M> g;
  g.table = "muscle";
  g.summary = "optional; absent = force input, or the default thermal muscle for electric inputs";
  g.owner = [](Config& c) -> M& { return c.actuators.front().muscle; };
  g.context = [](const Config& c) {
    return Context{&c, &c.actuators.front().input, &c.actuators.front().muscle};
  };
  g.present = [](const Config& c) {
    return c.actuators.front().muscle.model != MuscleKind::kNone && !c.actuator_form();
  };
  g.absent_why = "the config has no muscle model (a force input drives the tendon)";
  g.on_absent = [](Config& c) {
    // the physics is the default for electric inputs
    ActuatorParams& a = c.actuators.front();
    if (a.input.quantity != Quantity::kForce) a.muscle.model = MuscleKind::kThermal;
  };
  const MuscleWhy thermal_value = [](const M& m, const Context&) -> std::optional<std::string> {
    if (m.model == MuscleKind::kTransferFunction)
      return "muscle.model = \"transfer_function\" does not use it (it is a thermal-model value)";
    return std::nullopt;
  };
  const MuscleWhy heat_balance = [](const M&, const Context& ctx) -> std::optional<std::string> {
    if (QuantityOf(ctx) == Quantity::kTemperature)
      return "input.quantity = \"temperature\" sets the temperature directly (no heat balance)";
    return std::nullopt;
  };
  const MuscleWhy electric_only = [](const M&, const Context& ctx) -> std::optional<std::string> {
    const Quantity q = QuantityOf(ctx);
    if (q != Quantity::kVoltage && q != Quantity::kCurrent)
      return fmt::format("input.quantity = \"{}\" needs no electrical resistance", QuantityName(q));
    return std::nullopt;
  };
  const MuscleWhy denominator_given = [](const M& m, const Context&) -> std::optional<std::string> {
    if (!m.denominator.empty())
      return "muscle.numerator/denominator replace gain and time_constant";
    return std::nullopt;
  };
  const auto tf_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model != MuscleKind::kThermal) return std::nullopt;
    return NotApplicable{
        "to muscle model \"thermal\" (it is a transfer_function key)",
        "muscle.model = \"thermal\" does not use it (it is a transfer-function value)"};
  };
  // parameters = "lumped" takes C_th, lambda, k, c and R0; "geometry" derives them
  const auto lumped_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.parameters != MuscleParameters::kGeometry) return std::nullopt;
    return NotApplicable{
        "to muscle.parameters = \"geometry\" (the value is derived from the geometry; "
        "tcpfinger muscle prints it)",
        "muscle.parameters = \"geometry\" derives it"};
  };
  const auto geometry_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry)
      return std::nullopt;
    return NotApplicable{
        "unless muscle.parameters = \"geometry\" (a muscle described by its geometry)",
        "muscle.parameters = \"lumped\" does not read it"};
  };
  const auto thermal_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal) return std::nullopt;
    return NotApplicable{"to muscle model \"transfer_function\" (it is a thermal-model key)",
                         "muscle.model = \"transfer_function\" does not use it"};
  };
  // an optional geometry value (NaN: not given) must be positive when given
  const auto positive_if_given = [](double M::*key, const char* what) {
    return [key, what](const M& m, const Context&,
                       const std::string& path) -> std::optional<Violation> {
      const double v = m.*key;
      if (std::isnan(v) || (v > 0 && std::isfinite(v))) return std::nullopt;
      return Violation{path, fmt::format("expected {}, got {}", what, Num(v))};
    };
  };
  const std::string geo = "parameters = geometry";
  const auto natural_only = [](const M& m, const Context&) -> std::optional<NotApplicable> {
    if (m.model == MuscleKind::kThermal && m.convection == Convection::kNatural)
      return std::nullopt;
    return NotApplicable{"unless muscle.convection = \"natural\"",
                         "muscle.convection = \"linear\" does not read it"};
  };
  const auto natural_lumped_only =
      [natural_only](const M& m, const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = natural_only(m, ctx)) return na;
    if (m.parameters == MuscleParameters::kLumped) return std::nullopt;
    return NotApplicable{
        "to muscle.parameters = \"geometry\" (eps sigma A follows from emissivity and the fibre's "
        "surface)",
        "muscle.parameters = \"geometry\" derives it"};
  };
  const auto natural_geometry_only =
      [natural_only](const M& m, const Context& ctx) -> std::optional<NotApplicable> {
    if (auto na = natural_only(m, ctx)) return na;
    if (m.parameters == MuscleParameters::kGeometry) return std::nullopt;
    return NotApplicable{
        "unless muscle.parameters = \"geometry\" (a lumped muscle gives radiation_coefficient)",
        "muscle.parameters = \"lumped\" does not read it"};
  };
  auto ambient = [](const M& m) { return Value(m.ambient_temperature); };
  const Range kelvin = Interval(-273.15, kInf, true, false, "a temperature above -273.15 deg C");
  const std::string tf = "model = transfer_function";
  g.keys = {
      Choice("model", &M::model, kMuscleKindNames)
          .Required()
          .ChoiceDocs({"lumped electro-thermo-mechanical model (Yip & Niemeyer)",
                       "a linear transfer function from power to force (the journal paper's form)"})
          .Means("the muscle model (docs/muscle.md)"),
      Choice("parameters", &M::parameters, kMuscleParametersNames)
          .ChoiceDocs(
              {"C_th, lambda, k, c and R0 given as lumped values",
               "the muscle as built (length, fibre and coil diameters, turns, materials, air): "
               "C_th, lambda, R0, k and c derived (docs/muscle.md; `tcpfinger muscle` prints "
               "them)"})
          .RefusedWhen(thermal_only)
          .OmitDefault()
          .Applies("model = thermal")
          .Means("how the thermal muscle is described"),
      Member("heat_capacity", KeyType::kNumber, &M::heat_capacity)
          .Unit("J/K")
          .Source("derived")
          .In(Positive("a positive heat capacity in J/K"))
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("C_th (175 mm of thread)")
          .Plausible(1e-5, 50.0, UnitMistake{1e-3, 0.0, "mJ/K"}),
      Member("heat_loss", KeyType::kNumber, &M::heat_loss)
          .Unit("W/K")
          .Source("derived")
          .In(Positive("a positive heat-loss coefficient in W/K"))
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("lambda, heat-transfer coefficient x area")
          .Plausible(1e-5, 10.0, UnitMistake{1e-3, 0.0, "mW/K"}),
      Choice("convection", &M::convection, kConvectionNames)
          .ChoiceDocs(
              {"Q = lambda (T - T_amb)",
               "natural convection and radiation: Q = lambda (|dT| / dT_ref)^n dT + eps sigma A "
               "(T^4 - T_amb^4), in kelvin (docs/muscle.md)"})
          .RefusedWhen(thermal_only)
          .OmitDefault()
          .Applies("model = thermal")
          .UnusedWhen(heat_balance)
          .Means("the heat loss to the air"),
      Member("convection_exponent", KeyType::kNumber, &M::convection_exponent)
          .Unit("1")
          .Source("lit")
          .In(Interval(0, 1, false, false, "an exponent in [0, 1]"))
          .RefusedWhen(natural_only)
          .Applies("convection = natural")
          .UnusedWhen(heat_balance)
          .Means("n of h ~ dT^n: 1/4 for laminar natural convection from a horizontal cylinder "
                 "(Churchill & "
                 "Chu 1975; Morgan 1975); 0 gives the linear law"),
      Member("convection_reference_rise", KeyType::kNumber, &M::convection_reference_rise)
          .Unit("K")
          .Source("est")
          .In(Positive("a positive temperature rise in K"))
          .RefusedWhen(natural_only)
          .Applies("convection = natural")
          .UnusedWhen(heat_balance)
          .Means("dT_ref, the rise above ambient at which `heat_loss` (or "
                 "`heat_transfer_coefficient`) holds")
          .Plausible(1.0, 300.0),
      Member("radiation_coefficient", KeyType::kNumber, &M::radiation_coefficient)
          .Unit("W/K^4")
          .In(NonNegative("a coefficient >= 0 in W/K^4"))
          .RefusedWhen(natural_lumped_only)
          .Applies("convection = natural, parameters = lumped")
          .UnusedWhen(heat_balance)
          .Means("eps sigma A of the radiation term (0: none); sigma = 5.670374419e-8 W/(m^2 K^4)")
          .Plausible(0.0, 1e-8),
      Member("emissivity", KeyType::kNumber, &M::emissivity)
          .Unit("1")
          .Source("est")
          .In(Interval(0, 1, false, false, "an emissivity in [0, 1]"))
          .RefusedWhen(natural_geometry_only)
          .Applies("convection = natural, parameters = geometry")
          .UnusedWhen(heat_balance)
          .Means("eps of the fibre's surface for the radiation term (est: bare nylon; a silver "
                 "coating "
                 "radiates far less, identify it)"),
      Member("heat_loss_fan", KeyType::kNumber, &M::heat_loss_fan)
          .Unit("W/K")
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped, input.fan")
          .OmitNonFinite()
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Check(positive_if_given(&M::heat_loss_fan, "a positive heat-loss coefficient in W/K"))
          .Means(
              "lambda_fan, the heat loss with the fan on (forced convection, linear); **required** "
              "with `input.fan`")
          .Plausible(1e-5, 10.0, UnitMistake{1e-3, 0.0, "mW/K"}),
      Member("heat_transfer_coefficient_fan", KeyType::kNumber, &M::heat_transfer_coefficient_fan)
          .Unit("W/(m^2 K)")
          .Source("derived")
          .In(Positive("a positive heat transfer coefficient in W/(m^2 K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo + ", input.fan")
          .UnusedWhen(heat_balance)
          .Means("h_fan with the fan on: about 300 for a 0.42 mm fibre across air at 3 m/s "
                 "(Churchill & "
                 "Bernstein 1977; docs/muscle.md)")
          .Plausible(1.0, 5000.0),
      Member("ambient_temperature", KeyType::kNumber, &M::ambient_temperature)
          .Unit("deg C")
          .Source("est")
          .In(kelvin)
          .UnusedWhen(thermal_value)
          .Means("T_amb")
          .Plausible(-50.0, 80.0, kKelvin),
      Member("initial_temperature", KeyType::kNumber, &M::initial_temperature)
          .Unit("deg C")
          .DefaultOf(ambient, "`ambient_temperature`")
          .In(kelvin)
          .UnusedWhen(FirstOf({thermal_value, heat_balance}))
          .Means("T(0)")
          .Plausible(-50.0, 300.0, kKelvin),
      Member("stiffness", KeyType::kNumber, &M::stiffness)
          .Unit("N/m")
          .Source("est")
          .In(NonNegative("a stiffness >= 0 in N/m"))
          .UnusedWhen(thermal_value)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("k of the force law")
          .Plausible(0.0, 1e5),
      Member("damping", KeyType::kNumber, &M::damping)
          .Unit("N s/m")
          .Source("est")
          .In(NonNegative("a damping >= 0 in N s/m"))
          .UnusedWhen(thermal_value)
          .Means("b of the force law"),
      Member("thermal_coefficient", KeyType::kNumber, &M::thermal_coefficient)
          .Unit("N/K")
          .Source("est")
          .UnusedWhen(thermal_value)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("c of the force law (c/lambda = 1.25 N/W)")
          .Plausible(0.0, 1.0),
      Member("pretension", KeyType::kNumber, &M::pretension)
          .Unit("N")
          .Source("est")
          .In(NonNegative("a pretension >= 0 in N"))
          .Means("tendon force at q = 0 and T_amb (sets the muscle's rest length)")
          .Plausible(0.0, 50.0),
      Member("work_coupling", KeyType::kBool, &M::work_coupling)
          .Means("draw the active work c (T - T_amb) s' from the heat balance (energy-consistent); "
                 "false: the plain Yip & Niemeyer model"),
      Member("resistance", KeyType::kNumber, &M::resistance)
          .Unit("ohm")
          .Source("est")
          .In(Positive("a positive resistance in ohm"))
          .UnusedWhen(electric_only)
          .RefusedWhen(lumped_only)
          .Applies("parameters = lumped")
          .Means("R0 at `reference_temperature`; **required** for voltage and current inputs")
          .Plausible(0.01, 1e5),
      Member("resistance_tempco", KeyType::kNumber, &M::resistance_tempco)
          .Unit("1/K")
          .Source("est")
          .UnusedWhen(FirstOf({thermal_value, electric_only}))
          .Means("alpha_R in R(T) = R0 (1 + alpha_R (T - T0))"),
      Member("reference_temperature", KeyType::kNumber, &M::reference_temperature)
          .Unit("deg C")
          .DefaultOf(ambient, "`ambient_temperature`")
          .UnusedWhen(FirstOf({thermal_value, electric_only}))
          .Means("T0 of R(T)")
          .Plausible(-50.0, 300.0, kKelvin),
      Member("length", KeyType::kNumber, &M::length)
          .Unit("m")
          .Required()
          .In(Positive("a positive length in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("L, the coiled muscle's length at rest (as mounted, between its clamps)")
          .Plausible(0.005, 1.0, kMm),
      Member("fiber_diameter", KeyType::kNumber, &M::fiber_diameter)
          .Unit("m")
          .Required()
          .In(Positive("a positive diameter in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("d, the fibre's (thread's) diameter")
          .Plausible(5e-5, 3e-3, kMm),
      Member("coil_diameter", KeyType::kNumber, &M::coil_diameter)
          .Unit("m")
          .Required()
          .In(Positive("a positive diameter in m"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!(m.coil_diameter > m.fiber_diameter))
              return Violation{
                  path,
                  fmt::format("expected a mean coil diameter larger than fiber_diameter ({} m), "
                              "got {}",
                              Num(m.fiber_diameter), Num(m.coil_diameter))};
            return std::nullopt;
          })
          .Means("D, the coil's mean diameter (centre line of the fibre); > fiber_diameter")
          .Plausible(1e-4, 0.02, kMm),
      Member("turns", KeyType::kNumber, &M::turns)
          .Unit("1 (coils)")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .Check([positive_if_given](const M& m, const Context& ctx,
                                     const std::string& path) -> std::optional<Violation> {
            if (auto v = positive_if_given(&M::turns, "a positive number of coils")(m, ctx, path))
              return v;
            // coils of a fibre of diameter d are at least d apart (closed coils touch)
            if (std::isfinite(m.turns) && !(m.length / m.turns >= m.fiber_diameter))
              return Violation{
                  path,
                  fmt::format("expected at most length / fiber_diameter = {} coils ({} m / {} m: "
                              "closed coils touch), got {}: the coils would overlap",
                              Num(m.length / m.fiber_diameter), Num(m.length),
                              Num(m.fiber_diameter), Num(m.turns))};
            return std::nullopt;
          })
          .Means("N, the number of coils; or give `coil_pitch` (one of the two); at most "
                 "length / fiber_diameter")
          .Plausible(1.0, 1e4),
      Member("coil_pitch", KeyType::kNumber, &M::coil_pitch)
          .Unit("m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .Check([positive_if_given](const M& m, const Context& ctx,
                                     const std::string& path) -> std::optional<Violation> {
            if (auto v = positive_if_given(&M::coil_pitch, "a positive pitch in m")(m, ctx, path))
              return v;
            if (std::isfinite(m.coil_pitch) && !(m.coil_pitch >= m.fiber_diameter))
              return Violation{path, fmt::format("expected at least fiber_diameter = {} m (closed "
                                                 "coils touch), got {}: the coils would overlap",
                                                 Num(m.fiber_diameter), Num(m.coil_pitch))};
            return std::nullopt;
          })
          .Means("p, the distance between coils (length / turns); or give `turns`; at least "
                 "fiber_diameter")
          .Plausible(5e-5, 0.01, kMm),
      Member("fiber_length", KeyType::kNumber, &M::fiber_length)
          .Unit("m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .DefaultOf([](const M& m) { return Value(m.fiber_length); }, "`N sqrt((pi D)^2 + p^2)`")
          .Check([positive_if_given](const M& m, const Context& ctx,
                                     const std::string& path) -> std::optional<Violation> {
            if (auto v =
                    positive_if_given(&M::fiber_length, "a positive length in m")(m, ctx, path))
              return v;
            if (!std::isfinite(m.fiber_length)) return std::nullopt;  // the helix's
            // twisting only shortens a fibre: the precursor is at least as long as its helix
            const double turns = std::isfinite(m.turns) ? m.turns : m.length / m.coil_pitch;
            const double helix =
                turns * std::hypot(std::numbers::pi * m.coil_diameter, m.length / turns);
            if (std::isfinite(helix) && !(m.fiber_length >= helix))
              return Violation{
                  path,
                  fmt::format("expected at least the length of the helix it is coiled into, N "
                              "sqrt((pi D)^2 + p^2) = {} m (N = {} coils of coil_diameter D = {} "
                              "m, pitch p = {} m), got {} m: a fibre cannot make a coil longer "
                              "than itself",
                              Num(helix), Num(turns), Num(m.coil_diameter), Num(m.length / turns),
                              Num(m.fiber_length))};
            return std::nullopt;
          })
          .Means("L_f, the precursor fibre's length (measured before twisting); default: the "
                 "helix's; at least the helix's")
          .Plausible(0.005, 50.0, kMm),
      Member("density", KeyType::kNumber, &M::density)
          .Unit("kg/m^3")
          .Source("lit")
          .In(Positive("a positive density in kg/m^3"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("rho of the fibre (nylon 6,6, Sun & Zhao 2022)")
          .Plausible(500.0, 3000.0, UnitMistake{1e3, 0.0, "g/cm^3"}),
      Member("specific_heat", KeyType::kNumber, &M::specific_heat)
          .Unit("J/(kg K)")
          .Source("lit")
          .In(Positive("a positive specific heat in J/(kg K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .UnusedWhen(heat_balance)
          .Means("c_p of the fibre (nylon 6,6, Sun & Zhao 2022)")
          .Plausible(500.0, 5000.0, UnitMistake{1e3, 0.0, "J/(g K)"}),
      Member("shear_modulus", KeyType::kNumber, &M::shear_modulus)
          .Unit("Pa")
          .Source("est")
          .In(Positive("a positive shear modulus in Pa"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .Means("G of the twisted fibre, for the coil's spring stiffness k (identify it)")
          .Plausible(1e7, 1e11, UnitMistake{1e9, 0.0, "GPa"}),
      Member("heat_transfer_coefficient", KeyType::kNumber, &M::heat_transfer_coefficient)
          .Unit("W/(m^2 K)")
          .Source("lit")
          .In(Positive("a positive heat transfer coefficient in W/(m^2 K)"))
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .UnusedWhen(heat_balance)
          .Means("h, convection from the fibre's surface: about 23 in still air (Sun & Zhao 2022)")
          .Plausible(1.0, 2000.0),
      Member("resistance_per_length", KeyType::kNumber, &M::resistance_per_length)
          .Unit("ohm/m")
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OmitNonFinite()
          .UnusedWhen(electric_only)
          .Check(positive_if_given(&M::resistance_per_length,
                                   "a positive resistance per length in ohm/m"))
          .Means(
              "r', the fibre's resistance per metre at `reference_temperature`; **required** for "
              "voltage and current inputs")
          .Plausible(0.1, 1e5),
      // eps_T, or the measured free strain as a table [[T (deg C), strain], ...]
      Member("thermal_strain", KeyType::kNumber, &M::thermal_strain)
          .Unit("1/K")
          .Required()
          .RefusedWhen(geometry_only)
          .Applies(geo)
          .OrPoints([](M& m) -> std::vector<Eigen::Vector2d>& { return m.thermal_strain_table; },
                    "T (deg C)", "1, a fraction of the length")
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!m.thermal_strain_table.empty() &&
                !(m.thermal_strain_table.back()[0] > m.ambient_temperature))
              return Violation{
                  path,
                  fmt::format("expected the table to reach above "
                              "ambient_temperature = {} deg C (its last T is {}): "
                              "the muscle would never pull",
                              Num(m.ambient_temperature), Num(m.thermal_strain_table.back()[0]))};
            for (std::size_t i = 0; i < m.thermal_strain_table.size(); ++i) {
              const Eigen::Vector2d& p = m.thermal_strain_table[i];
              if (!(p[0] > -273.15 && p[0] < 1000.0))
                return Violation{fmt::format("{}[{}]", path, i),
                                 fmt::format("expected a temperature in deg C above "
                                             "-273.15 and below 1000, got {}",
                                             Num(p[0]))};
              if (!(std::abs(p[1]) < 1.0))
                return Violation{fmt::format("{}[{}]", path, i),
                                 fmt::format("expected a free strain (a fraction of the length) "
                                             "between -1 and 1, got {} (in %?)",
                                             Num(p[1]))};
            }
            return std::nullopt;
          })
          .Means("eps_T, the free contraction per kelvin (a free-strain test: unloaded "
                 "shortening / (length x rise)); c = k length eps_T. Or the measured free "
                 "strain as a table `[[T (deg C), strain], ...]` (T strictly increasing, "
                 "piecewise linear, held beyond the ends): the force law's thermal term is "
                 "then k length (strain(T) - strain(T_amb))")
          .Plausible(0.0, 0.01, UnitMistake{1e-2, 0.0, "%/K"}),
      Member("max_temperature", KeyType::kNumber, &M::max_temperature)
          .Unit("deg C")
          .Source("est")
          .UnusedWhen(thermal_value)
          .Check(
              [](const M& m, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!(m.max_temperature > m.ambient_temperature))
                  return Violation{
                      path, fmt::format("expected a limit above the ambient {} deg C, got {}",
                                        Num(m.ambient_temperature), Num(m.max_temperature))};
                return std::nullopt;
              })
          .Means("safety limit: a warning with the crossing time")
          .Plausible(30.0, 350.0, kKelvin),
      Member("stop_at_max_temperature", KeyType::kBool, &M::stop_at_max_temperature)
          .Means("stop the run at the limit (exit code 3, the CSV up to there is written)"),
      Member("gain", KeyType::kNumber, &M::gain)
          .Unit("N/W")
          .Source("derived")
          .RefusedWhen(tf_only)
          .UnusedWhen(denominator_given)
          .Applies(tf)
          .Means("K of K e^(-theta s)/(tau s + 1) (c/lambda)"),
      Member("time_constant", KeyType::kNumber, &M::time_constant)
          .Unit("s")
          .Source("derived")
          .RefusedWhen(tf_only)
          .UnusedWhen(denominator_given)
          .Applies(tf)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (m.denominator.empty() && !(m.time_constant > 0))
              return Violation{path, fmt::format("expected a positive time constant in s, got {}",
                                                 Num(m.time_constant))};
            return std::nullopt;
          })
          .Means("tau (C_th/lambda); > 0")
          .Plausible(1e-3, 1000.0, kMs),
      Member("dead_time", KeyType::kNumber, &M::dead_time)
          .Unit("s")
          .RefusedWhen(tf_only)
          .Applies(tf)
          .In(NonNegative("a dead time >= 0 in s"))
          .Means("theta")
          .Plausible(0.0, 100.0, kMs),
      Member("numerator", KeyType::kNumbers, &M::numerator)
          .Unit("N/W s^k")
          .Sizes(1, 5)
          .OmitEmpty()
          .RefusedWhen(tf_only)
          .Applies(tf)
          .Means(
              "b0..bm, highest power first (with `denominator`, replaces gain and time_constant)"),
      Member("denominator", KeyType::kNumbers, &M::denominator)
          .Unit("s^k")
          .Sizes(1, 5)
          .OmitEmpty()
          .RefusedWhen(tf_only)
          .Applies(tf)
          .Check([](const M& m, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (m.denominator.empty()) return std::nullopt;
            if (m.denominator.front() == 0)
              return Violation{path + "[0]", "expected a non-zero leading coefficient"};
            if (m.denominator.size() < 2)
              return Violation{path, "expected a polynomial of order 1 to 4 (2 to 5 coefficients)"};
            if (m.numerator.size() > m.denominator.size())
              return Violation{"muscle.numerator",
                               fmt::format("expected a proper transfer function: at most {} "
                                           "coefficients",
                                           m.denominator.size())};
            if (const double re = MaxPoleRealPart(m.denominator); !(re < 0))
              return Violation{
                  path,
                  fmt::format("expected a stable transfer function (every pole with a negative "
                              "real part), but a pole has real part {:.4g} 1/s",
                              re)};
            return std::nullopt;
          })
          .Means(
              "a0..an, n = 1..4, proper (m <= n) and stable (every pole in the left half-plane)"),
  };
  g.after_read = [](M& m, detail::TableReader& r, const std::filesystem::path&) {
    if (m.model == MuscleKind::kTransferFunction && m.numerator.empty() != m.denominator.empty())
      r.Missing(m.numerator.empty() ? "numerator" : "denominator",
                "numerator and denominator together");
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry) {
      if (!r.Has("turns") && !r.Has("coil_pitch"))
        r.Missing("turns", "turns (number of coils) or coil_pitch (m)");
      if (r.Has("turns") && r.Has("coil_pitch"))
        r.FailKey("coil_pitch",
                  "expected turns or coil_pitch, not both (coil_pitch = length / turns)");
    }
  };
  g.check = [](const M& m, const Context& ctx) -> std::optional<Violation> {
    const Quantity q = QuantityOf(ctx);
    if (q == Quantity::kForce)
      return Violation{
          "muscle.model",
          "a muscle model needs input.quantity = \"power\", \"voltage\", \"current\" or "
          "\"temperature\"; got \"force\""};
    if (m.model == MuscleKind::kTransferFunction && q == Quantity::kTemperature)
      return Violation{
          "input.quantity",
          "a transfer_function muscle takes power, voltage or current, not \"temperature\""};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kLumped && ctx.input &&
        !ctx.input->fan.empty() && std::isnan(m.heat_loss_fan))
      return Violation{"muscle.heat_loss_fan",
                       "missing required key: input.fan needs the heat loss with the fan on, W/K"};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry &&
        std::isfinite(m.turns) && std::isfinite(m.coil_pitch))
      return Violation{"muscle.coil_pitch",
                       "expected turns or coil_pitch, not both (coil_pitch = length / turns)"};
    if (m.model == MuscleKind::kThermal && m.parameters == MuscleParameters::kGeometry &&
        (q == Quantity::kVoltage || q == Quantity::kCurrent) && std::isnan(m.resistance_per_length))
      return Violation{
          "muscle.resistance_per_length",
          fmt::format(
              "missing: input.quantity = \"{}\" needs the fibre's resistance per metre (ohm/m)",
              QuantityName(q))};
    return std::nullopt;
  };
  return g;
}

}  // namespace tcpfinger::schema
