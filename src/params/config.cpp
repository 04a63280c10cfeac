// TOML -> Config: the boundary where every user value is type-checked and range-checked.
#include "tcpfinger/params/config.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "toml_reader.hpp"

namespace tcpfinger {

namespace {

using detail::Positions;

// the largest real part of the roots of a_0 s^n + ... + a_n (highest power first), from the
// eigenvalues of the companion matrix
double MaxPoleRealPart(const std::vector<double>& a) {
  const int n = static_cast<int>(a.size()) - 1;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) comp(0, j) = -a[static_cast<std::size_t>(j + 1)] / a[0];
  for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return es.eigenvalues().real().maxCoeff();
}
using detail::TableReader;

Eigen::Vector3d Vec3(TableReader& r, const std::string& key, const Eigen::Vector3d& def, const char* unit) {
  bool present = false;
  auto v = r.Numbers(key, 3, 3, unit, &present);
  return present ? Eigen::Vector3d(v[0], v[1], v[2]) : def;
}

Eigen::Vector2d Vec2(TableReader& r, const std::string& key, const Eigen::Vector2d& def, const char* unit) {
  bool present = false;
  auto v = r.Numbers(key, 2, 2, unit, &present);
  return present ? Eigen::Vector2d(v[0], v[1]) : def;
}

void ReadFinger(TableReader r, FingerParams& f) {
  const std::string model = r.Choice("model", "full", {"full", "paper"});
  f.model = model == "paper" ? ModelKind::kPaper : ModelKind::kFull;
  f.lengths = Vec3(r, "lengths", f.lengths, "m");
  f.com = Vec3(r, "com", f.lengths / 2.0, "m");
  f.masses = Vec3(r, "masses", f.masses, "kg");
  Eigen::Vector3d def_inertia;
  for (int i = 0; i < 3; ++i) def_inertia[i] = f.masses[i] * f.lengths[i] * f.lengths[i] / 12.0;
  f.inertias = Vec3(r, "inertias", def_inertia, "kg m^2");
  f.stiffness = Vec3(r, "stiffness", f.stiffness, "N m/rad");
  f.damping = Vec3(r, "damping", f.damping, "N m s/rad");
  f.rest_angles = Vec3(r, "rest_angles", f.rest_angles, "rad");
  f.gravity = Vec2(r, "gravity", f.gravity, "m/s^2");
  r.Finish();
}

void ReadTendon(TableReader r, TendonParams& t) {
  t.offset = r.Number("offset", t.offset, "m");
  t.torque_fractions = Vec3(r, "torque_fractions", t.torque_fractions, "1 (fraction)");
  r.Finish();
}

void ReadInitial(TableReader r, InitialState& s) {
  s.q = Vec3(r, "q", s.q, "rad");
  s.dq = Vec3(r, "dq", s.dq, "rad/s");
  s.equilibrium = r.Bool("equilibrium", s.equilibrium);
  r.Finish();
}

void ReadSimulation(TableReader r, SimulationOptions& s) {
  s.duration = r.RequiredNumber("duration", "s");
  s.output_dt = r.Number("output_dt", s.output_dt, "s");
  const std::string solver = r.Choice("solver", "rk45", {"rk45", "rk4", "bdf"});
  s.solver = solver == "rk4" ? Solver::kRk4 : solver == "bdf" ? Solver::kBdf : Solver::kRk45;
  s.rtol = r.Number("rtol", s.rtol, "1 (relative)");
  s.atol = r.Number("atol", s.atol, "state units");
  s.step = r.Number("step", s.step, "s");
  s.max_step = r.Number("max_step", s.max_step, "s");
  s.max_steps = r.Number("max_steps", s.max_steps, "steps");
  s.isometric = r.Bool("isometric", s.isometric);
  r.Finish();
}

void ReadMuscle(TableReader r, MuscleParams& m, bool* resistance_given) {
  const std::string model = r.Choice("model", "thermal", {"thermal", "transfer_function"});
  if (!r.Has("model")) r.Missing("model", "\"thermal\" | \"transfer_function\"");
  m.model = model == "thermal" ? MuscleKind::kThermal : MuscleKind::kTransferFunction;
  m.heat_capacity = r.Number("heat_capacity", m.heat_capacity, "J/K");
  m.heat_loss = r.Number("heat_loss", m.heat_loss, "W/K");
  m.ambient_temperature = r.Number("ambient_temperature", m.ambient_temperature, "deg C");
  m.initial_temperature = r.Number("initial_temperature", m.ambient_temperature, "deg C");
  m.stiffness = r.Number("stiffness", m.stiffness, "N/m");
  m.damping = r.Number("damping", m.damping, "N s/m");
  m.thermal_coefficient = r.Number("thermal_coefficient", m.thermal_coefficient, "N/K");
  m.pretension = r.Number("pretension", m.pretension, "N");
  m.work_coupling = r.Bool("work_coupling", m.work_coupling);
  *resistance_given = r.Has("resistance");
  m.resistance = r.Number("resistance", m.resistance, "ohm");
  m.resistance_tempco = r.Number("resistance_tempco", m.resistance_tempco, "1/K");
  m.reference_temperature = r.Number("reference_temperature", m.ambient_temperature, "deg C");
  m.max_temperature = r.Number("max_temperature", m.max_temperature, "deg C");
  m.stop_at_max_temperature = r.Bool("stop_at_max_temperature", m.stop_at_max_temperature);
  m.gain = r.Number("gain", m.gain, "N/W");
  m.time_constant = r.Number("time_constant", m.time_constant, "s");
  m.dead_time = r.Number("dead_time", m.dead_time, "s");
  m.numerator = r.Numbers("numerator", 1, 5, "N/W s^k");
  m.denominator = r.Numbers("denominator", 1, 5, "s^k");
  if (m.model == MuscleKind::kThermal) {
    r.Finish({"gain", "time_constant", "dead_time", "numerator", "denominator"},
             "to muscle model \"thermal\" (it is a transfer_function key)");
  } else {
    if (m.numerator.empty() != m.denominator.empty())
      r.Missing(m.numerator.empty() ? "numerator" : "denominator",
                "numerator and denominator together");
    r.Finish();
  }
}

// the keys of [input] that each profile type reads (the reader and UnusedConfigValue share it)
const std::set<std::string>& ProfileKeys(ProfileKind kind) {
  static const std::map<ProfileKind, std::set<std::string>> keys = {
      {ProfileKind::kConstant, {"value"}},
      {ProfileKind::kStep, {"value", "t0", "t1", "before"}},
      {ProfileKind::kTable, {"points"}},
      {ProfileKind::kCsv, {"file", "time_column", "value_column"}},
      {ProfileKind::kSine, {"amplitude", "frequency", "phase", "offset", "t0", "t1", "before"}},
      {ProfileKind::kPwm, {"amplitude", "period", "duty", "t0", "t1", "before"}},
  };
  return keys.at(kind);
}

void ReadProfile(TableReader& r, Profile& p, const std::filesystem::path& base, const char* unit) {
  const std::string type = r.Choice("type", "constant", {"constant", "step", "table", "csv", "sine", "pwm"});
  if (!r.Has("type")) r.Missing("type", "\"constant\" | \"step\" | \"table\" | \"csv\" | \"sine\" | \"pwm\"");
  const std::set<std::string> all = {"value", "t0", "t1", "before", "points", "file", "time_column",
                                     "value_column", "amplitude", "frequency", "phase", "offset",
                                     "period", "duty"};
  if (type == "constant") {
    p.kind = ProfileKind::kConstant;
    p.value = r.RequiredNumber("value", unit);
  } else if (type == "step") {
    p.kind = ProfileKind::kStep;
    p.value = r.RequiredNumber("value", unit);
  } else if (type == "table") {
    p.kind = ProfileKind::kTable;
    const toml::node* n = r.Node("points");
    if (!n) r.Missing("points", fmt::format("an array of [t (s), value ({})] pairs", unit));
    const toml::array* a = n->as_array();
    const std::string key = r.Path("points");
    if (!a || a->empty())
      r.Fail(n->source(), key, fmt::format("expected a non-empty array of [t, value] pairs"));
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::array* pt = (*a)[i].as_array();
      if (!pt || pt->size() != 2 || !(*pt)[0].is_number() || !(*pt)[1].is_number())
        r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i),
                     fmt::format("expected a pair [t (s), value ({})]", unit));
      const double t = detail::NumberValue((*pt)[0]), u = detail::NumberValue((*pt)[1]);
      if (!std::isfinite(t) || !std::isfinite(u))
        r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i), "expected finite numbers");
      if (!p.points.empty() && !(t > p.points.back()[0]))
        r.Fail((*a)[i].source(), fmt::format("{}[{}]", key, i),
                     fmt::format("time must increase: {} s follows {} s", FormatNumber(t),
                                 FormatNumber(p.points.back()[0])));
      p.points.emplace_back(t, u);
    }
  } else if (type == "csv") {
    p.kind = ProfileKind::kCsv;
    p.file = r.RequiredString("file", "a CSV file path (relative to the config)");
    p.time_column = r.String("time_column", "t");
    p.value_column = r.RequiredString("value_column", "the name of the CSV column with the input");
    std::filesystem::path f(p.file);
    if (f.is_relative()) f = base / f;
    p.file_resolved = std::filesystem::absolute(f).lexically_normal().string();
    const CsvTable csv = CsvTable::Read(p.file_resolved);
    const std::vector<double> t = csv.Times(p.time_column);
    const std::vector<double> u = csv.Numbers(p.value_column);
    if (t.empty()) throw InputError(fmt::format("{}: no data rows", p.file_resolved));
    for (std::size_t i = 0; i < t.size(); ++i) p.points.emplace_back(t[i], u[i]);
  } else if (type == "sine") {
    p.kind = ProfileKind::kSine;
    p.amplitude = r.RequiredNumber("amplitude", unit);
    p.frequency = r.RequiredNumber("frequency", "Hz");
    p.phase = r.Number("phase", 0.0, "rad");
    p.offset = r.Number("offset", 0.0, unit);
  } else {
    p.kind = ProfileKind::kPwm;
    p.amplitude = r.RequiredNumber("amplitude", unit);
    p.period = r.RequiredNumber("period", "s");
    p.duty = r.Number("duty", 0.5, "1 (fraction of the period)");
  }
  const std::set<std::string>& mine = ProfileKeys(p.kind);
  if (mine.count("t0")) {
    p.t0 = r.Number("t0", 0.0, "s");
    p.t1 = r.Number("t1", p.t1, "s");
    p.before = r.Number("before", 0.0, unit);
  }
  std::set<std::string> not_mine;
  for (const auto& k : all)
    if (!mine.count(k)) not_mine.insert(k);
  r.Finish(not_mine, "to input type \"" + type + "\"");
}

void ReadInput(TableReader r, InputSpec& in, const std::filesystem::path& base) {
  const std::string q = r.Choice("quantity", "force", {"force", "power", "voltage", "current", "temperature"});
  in.quantity = q == "power"         ? Quantity::kPower
                : q == "voltage"     ? Quantity::kVoltage
                : q == "current"     ? Quantity::kCurrent
                : q == "temperature" ? Quantity::kTemperature
                                     : Quantity::kForce;
  ReadProfile(r, in.profile, base, QuantityUnit(in.quantity));
}

double ProfileMin(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant: return p.value;
    case ProfileKind::kStep: return std::min(p.value, p.before);
    case ProfileKind::kTable:
    case ProfileKind::kCsv: {
      double m = p.points.front()[1];
      for (const auto& pt : p.points) m = std::min(m, pt[1]);
      return m;
    }
    case ProfileKind::kSine: return std::min(p.before, p.offset - std::abs(p.amplitude));
    case ProfileKind::kPwm: return std::min(p.amplitude, p.before);
  }
  return 0.0;
}

// the key that holds the profile's minimum (for an error message that points at it)
std::string ProfileMinKey(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant: return "input.value";
    case ProfileKind::kStep: return p.before < p.value ? "input.before" : "input.value";
    case ProfileKind::kTable: return "input.points";
    case ProfileKind::kCsv: return "input.file";
    case ProfileKind::kSine: return p.before < p.offset - std::abs(p.amplitude) ? "input.before" : "input.offset";
    case ProfileKind::kPwm: return p.before < p.amplitude ? "input.before" : "input.amplitude";
  }
  return "input.type";
}

std::string Num(double x) { return FormatNumber(x); }

}  // namespace

// used by the fit command for the inline input tables of its experiments (src/params/toml_reader.hpp)
namespace detail {
InputSpec ReadInputTable(const toml::table& table, const std::string& key_prefix,
                         const std::filesystem::path& source) {
  InputSpec in;
  ReadInput(TableReader(table, key_prefix, source.string()), in,
            source.has_parent_path() ? source.parent_path() : std::filesystem::path("."));
  return in;
}
}  // namespace detail

const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kForce: return "force";
    case Quantity::kPower: return "power";
    case Quantity::kVoltage: return "voltage";
    case Quantity::kCurrent: return "current";
    case Quantity::kTemperature: return "temperature";
  }
  return "?";
}

const char* QuantityUnit(Quantity q) {
  switch (q) {
    case Quantity::kForce: return "N";
    case Quantity::kPower: return "W";
    case Quantity::kVoltage: return "V";
    case Quantity::kCurrent: return "A";
    case Quantity::kTemperature: return "deg C";
  }
  return "?";
}

std::optional<Violation> FindViolation(const Config& c) {
  const char* link[3] = {"1 (proximal)", "2 (middle)", "3 (distal)"};
  const auto& f = c.finger;
  auto key = [](const char* base, int i) { return fmt::format("{}[{}]", base, i); };
  for (int i = 0; i < 3; ++i) {
    if (!(f.lengths[i] > 0))
      return Violation{key("finger.lengths", i), fmt::format("expected a positive length in m, got {}", Num(f.lengths[i]))};
    if (!(f.masses[i] > 0))
      return Violation{key("finger.masses", i), fmt::format("expected a positive mass in kg, got {}", Num(f.masses[i]))};
    if (!(f.inertias[i] > 0))
      return Violation{key("finger.inertias", i), fmt::format("expected a positive moment of inertia in kg m^2, got {}", Num(f.inertias[i]))};
    if (!(f.com[i] >= 0 && f.com[i] <= f.lengths[i]))
      return Violation{key("finger.com", i), fmt::format("expected the centre of mass on link {}, in [0, {}] m, got {}", link[i], Num(f.lengths[i]), Num(f.com[i]))};
    if (!(f.stiffness[i] >= 0))
      return Violation{key("finger.stiffness", i), fmt::format("expected a stiffness >= 0 in N m/rad, got {}", Num(f.stiffness[i]))};
    if (!(f.damping[i] >= 0))
      return Violation{key("finger.damping", i), fmt::format("expected a damping >= 0 in N m s/rad, got {}", Num(f.damping[i]))};
    if (!(c.tendon.torque_fractions[i] >= 0))
      return Violation{key("tendon.torque_fractions", i), fmt::format("expected a fraction >= 0, got {}", Num(c.tendon.torque_fractions[i]))};
  }
  if (!(c.tendon.offset > 0))
    return Violation{"tendon.offset", fmt::format("expected a positive tendon offset in m, got {}", Num(c.tendon.offset))};
  const auto& s = c.simulation;
  if (!(s.duration > 0))
    return Violation{"simulation.duration", fmt::format("expected a positive duration in s, got {}", Num(s.duration))};
  if (!(s.output_dt > 0))
    return Violation{"simulation.output_dt", fmt::format("expected a positive output interval in s, got {}", Num(s.output_dt))};
  if (s.output_dt > s.duration)
    return Violation{"simulation.output_dt", fmt::format("expected at most the duration ({} s), got {}", Num(s.duration), Num(s.output_dt))};
  if (s.duration / s.output_dt > 5e7)
    return Violation{"simulation.output_dt", fmt::format("expected at most 5e7 output samples, got {:.3g}", s.duration / s.output_dt)};
  if (!(s.rtol > 0 && s.rtol < 1))
    return Violation{"simulation.rtol", fmt::format("expected a relative tolerance in (0, 1), got {}", Num(s.rtol))};
  if (!(s.atol > 0 && s.atol <= 1))
    return Violation{"simulation.atol", fmt::format("expected an absolute tolerance in (0, 1] (state units: rad, rad/s, J, deg C), got {}", Num(s.atol))};
  if (!(s.step > 0))
    return Violation{"simulation.step", fmt::format("expected a positive step in s, got {}", Num(s.step))};
  if (!(s.max_step >= 0))
    return Violation{"simulation.max_step", fmt::format("expected a step >= 0 in s (0 = no limit), got {}", Num(s.max_step))};
  if (!(s.max_steps >= 100 && s.max_steps <= 1e10))
    return Violation{"simulation.max_steps", fmt::format("expected a step budget in [100, 1e10], got {}", Num(s.max_steps))};
  // a step so small that the run would take days is a typo, not a request
  constexpr double kMaxSteps = 1e9;
  // rk4's step count is known before the run: each output interval gets ceil(output_dt / step)
  // equal steps
  const double rk4_steps = std::ceil(s.duration / s.output_dt - 1e-9) * std::ceil(s.output_dt / s.step - 1e-9);
  if (s.solver == Solver::kRk4 && rk4_steps > s.max_steps)
    return Violation{"simulation.step", fmt::format("expected at most simulation.max_steps = {} rk4 steps over the duration, "
                                                    "got {:.3g} (step {} s); raise simulation.max_steps (up to 1e10) or the step",
                                                    Num(s.max_steps), rk4_steps, Num(s.step))};
  if (s.solver == Solver::kRk4 && s.duration / s.step > kMaxSteps)
    return Violation{"simulation.step", fmt::format("expected at most 1e9 steps over the duration, got {:.3g} (step {} s)",
                                                    s.duration / s.step, Num(s.step))};
  if (s.solver != Solver::kRk4 && s.max_step > 0 && s.duration / s.max_step > kMaxSteps)
    return Violation{"simulation.max_step", fmt::format("expected at most 1e9 steps over the duration, got {:.3g} "
                                                        "(max_step {} s)", s.duration / s.max_step, Num(s.max_step))};

  const auto& p = c.input.profile;
  const Quantity qty = c.input.quantity;
  if (p.kind == ProfileKind::kSine && !(p.frequency > 0))
    return Violation{"input.frequency", fmt::format("expected a positive frequency in Hz, got {}", Num(p.frequency))};
  // the periods while the sine is on within the run: from max(t0, 0) to min(t1, duration)
  const double sine_span = std::max(0.0, std::min(s.duration, p.t1) - std::max(p.t0, 0.0));
  if (p.kind == ProfileKind::kSine && p.frequency * sine_span > 1e6)
    return Violation{"input.frequency", fmt::format("expected at most 1e6 periods in the run, got {:.3g}", p.frequency * sine_span)};
  if (p.kind == ProfileKind::kPwm) {
    if (!(p.period > 0))
      return Violation{"input.period", fmt::format("expected a positive period in s, got {}", Num(p.period))};
    if (!(p.duty > 0 && p.duty <= 1))
      return Violation{"input.duty", fmt::format("expected a duty cycle in (0, 1], got {}", Num(p.duty))};
    if (p.period * 1e6 < s.duration && std::isinf(p.t1))
      return Violation{"input.period", fmt::format("expected at most 1e6 periods in the run, got {:.3g}", s.duration / p.period)};
  }
  if ((p.kind == ProfileKind::kStep || p.kind == ProfileKind::kSine || p.kind == ProfileKind::kPwm) && !(p.t1 > p.t0))
    return Violation{"input.t1", fmt::format("expected an end time after t0 = {} s, got {}", Num(p.t0), Num(p.t1))};
  if ((p.kind == ProfileKind::kTable || p.kind == ProfileKind::kCsv) && p.points.size() > 10'000'000)
    return Violation{"input.points", "expected at most 1e7 points"};
  const double umin = ProfileMin(p);
  if ((qty == Quantity::kForce || qty == Quantity::kPower) && umin < 0)
    return Violation{ProfileMinKey(p), fmt::format("expected a {} profile >= 0 {} (a tendon pulls, power heats), its minimum is {}", QuantityName(qty), QuantityUnit(qty), Num(umin))};
  if (qty == Quantity::kTemperature && umin <= -273.15)
    return Violation{ProfileMinKey(p), fmt::format("expected temperatures above -273.15 deg C, the minimum is {}", Num(umin))};

  const auto& m = c.muscle;
  if (qty == Quantity::kForce && m.model != MuscleKind::kNone)
    return Violation{"muscle.model", "a muscle model needs input.quantity = \"power\", \"voltage\", \"current\" or \"temperature\"; got \"force\""};
  if (m.model == MuscleKind::kNone) return std::nullopt;
  if (!(m.heat_capacity > 0))
    return Violation{"muscle.heat_capacity", fmt::format("expected a positive heat capacity in J/K, got {}", Num(m.heat_capacity))};
  if (!(m.heat_loss > 0))
    return Violation{"muscle.heat_loss", fmt::format("expected a positive heat-loss coefficient in W/K, got {}", Num(m.heat_loss))};
  if (!(m.ambient_temperature > -273.15))
    return Violation{"muscle.ambient_temperature", fmt::format("expected a temperature above -273.15 deg C, got {}", Num(m.ambient_temperature))};
  if (!(m.initial_temperature > -273.15))
    return Violation{"muscle.initial_temperature", fmt::format("expected a temperature above -273.15 deg C, got {}", Num(m.initial_temperature))};
  if (!(m.stiffness >= 0))
    return Violation{"muscle.stiffness", fmt::format("expected a stiffness >= 0 in N/m, got {}", Num(m.stiffness))};
  if (!(m.damping >= 0))
    return Violation{"muscle.damping", fmt::format("expected a damping >= 0 in N s/m, got {}", Num(m.damping))};
  if (!(m.pretension >= 0))
    return Violation{"muscle.pretension", fmt::format("expected a pretension >= 0 in N, got {}", Num(m.pretension))};
  if (!(m.resistance > 0))
    return Violation{"muscle.resistance", fmt::format("expected a positive resistance in ohm, got {}", Num(m.resistance))};
  if (!(m.max_temperature > m.ambient_temperature))
    return Violation{"muscle.max_temperature", fmt::format("expected a limit above the ambient {} deg C, got {}", Num(m.ambient_temperature), Num(m.max_temperature))};
  if (m.model == MuscleKind::kTransferFunction) {
    if (qty == Quantity::kTemperature)
      return Violation{"input.quantity", "a transfer_function muscle takes power, voltage or current, not \"temperature\""};
    if (!(m.dead_time >= 0))
      return Violation{"muscle.dead_time", fmt::format("expected a dead time >= 0 in s, got {}", Num(m.dead_time))};
    if (m.denominator.empty()) {
      if (!(m.time_constant > 0))
        return Violation{"muscle.time_constant", fmt::format("expected a positive time constant in s, got {}", Num(m.time_constant))};
    } else {
      if (m.denominator.front() == 0)
        return Violation{"muscle.denominator[0]", "expected a non-zero leading coefficient"};
      if (m.denominator.size() < 2)
        return Violation{"muscle.denominator", "expected a polynomial of order 1 to 4 (2 to 5 coefficients)"};
      if (m.numerator.size() > m.denominator.size())
        return Violation{"muscle.numerator", fmt::format("expected a proper transfer function: at most {} coefficients", m.denominator.size())};
      if (const double re = MaxPoleRealPart(m.denominator); !(re < 0))
        return Violation{"muscle.denominator", fmt::format("expected a stable transfer function (every pole with a negative real part), but a pole has real part {:.4g} 1/s", re)};
    }
  }
  return std::nullopt;
}

void ValidateConfig(const Config& config, const std::string& context) {
  if (auto v = FindViolation(config)) throw InputError(fmt::format("{}: {}: {}", context, v->key, v->message));
}

Config ParseConfig(const std::string& text, const std::filesystem::path& source) {
  const toml::table root = detail::ParseToml(text, source.string());
  Positions positions;
  Config c;
  c.source = source;
  const std::filesystem::path base = source.has_parent_path() ? source.parent_path() : ".";
  TableReader top(root, "", source.string(), &positions);
  if (auto t = top.Table("finger")) ReadFinger(top.Sub(*t, "finger"), c.finger);
  if (auto t = top.Table("tendon")) ReadTendon(top.Sub(*t, "tendon"), c.tendon);
  if (auto t = top.Table("initial")) ReadInitial(top.Sub(*t, "initial"), c.initial);
  const toml::table* sim = top.Table("simulation");
  if (!sim) top.Missing("simulation", "a [simulation] table with at least duration (s)");
  ReadSimulation(top.Sub(*sim, "simulation"), c.simulation);
  const toml::table* in = top.Table("input");
  if (!in) top.Missing("input", "an [input] table (quantity, type, ...)");
  ReadInput(top.Sub(*in, "input"), c.input, base);
  bool resistance_given = false;
  if (auto t = top.Table("muscle")) {
    ReadMuscle(top.Sub(*t, "muscle"), c.muscle, &resistance_given);
  } else if (c.input.quantity != Quantity::kForce) {
    c.muscle.model = MuscleKind::kThermal;  // the physics is the default for electric inputs
  }
  // tables that other commands read (fit, sweep, sensitivity, plot) are checked by them
  for (const char* k : {"fit", "sweep", "sensitivity", "plot"}) top.MarkUsed(k);
  top.Finish();
  if ((c.input.quantity == Quantity::kVoltage || c.input.quantity == Quantity::kCurrent) &&
      !resistance_given) {
    const auto where = root.get("muscle") ? root.get("muscle")->source() : in->source();
    top.Fail(where, "muscle.resistance",
             fmt::format("missing required key: a {} input needs the muscle's resistance R0 in ohm",
                         QuantityName(c.input.quantity)));
  }
  if (auto v = FindViolation(c)) {
    // point at the key if it was written, else at its table
    std::string k = v->key;
    auto it = positions.find(k);
    while (it == positions.end() && k.find('.') != std::string::npos) {
      const auto br = k.find('[');
      k = br != std::string::npos ? k.substr(0, br) : k.substr(0, k.rfind('.'));
      it = positions.find(k);
    }
    const toml::source_position pos =
        it != positions.end() ? it->second : toml::source_position{1, 1};
    throw InputError(fmt::format("{}: {}: {}", detail::Where(source.string(), pos), v->key, v->message));
  }
  return c;
}

Config LoadConfig(const std::filesystem::path& path) { return ParseConfig(detail::ReadText(path), path); }

namespace {

std::string Arr(const Eigen::Vector3d& v) {
  return fmt::format("[{}, {}, {}]", Num(v[0]), Num(v[1]), Num(v[2]));
}

std::string Quote(const std::string& s) { return TomlQuote(s); }

}  // namespace

std::string EscapeControl(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '\n') out += "\\n";
    else if (ch == '\r') out += "\\r";
    else if (ch == '\t') out += "\\t";
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\u{:04x}", u);
    else out += ch;
  }
  return out;
}

std::string TomlQuote(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else {
      out += EscapeControl(std::string(1, ch));
    }
  }
  return out + "\"";
}

std::string ToToml(const Config& c) {
  std::ostringstream o;
  const auto& f = c.finger;
  o << "[finger]\n"
    << "model = " << (f.model == ModelKind::kPaper ? "\"paper\"" : "\"full\"") << "\n"
    << "lengths = " << Arr(f.lengths) << "\n"
    << "com = " << Arr(f.com) << "\n"
    << "masses = " << Arr(f.masses) << "\n"
    << "inertias = " << Arr(f.inertias) << "\n"
    << "stiffness = " << Arr(f.stiffness) << "\n"
    << "damping = " << Arr(f.damping) << "\n"
    << "rest_angles = " << Arr(f.rest_angles) << "\n"
    << "gravity = [" << Num(f.gravity[0]) << ", " << Num(f.gravity[1]) << "]\n\n"
    << "[tendon]\n"
    << "offset = " << Num(c.tendon.offset) << "\n"
    << "torque_fractions = " << Arr(c.tendon.torque_fractions) << "\n\n"
    << "[initial]\n"
    << "q = " << Arr(c.initial.q) << "\n"
    << "dq = " << Arr(c.initial.dq) << "\n"
    << "equilibrium = " << (c.initial.equilibrium ? "true" : "false") << "\n\n";
  const auto& p = c.input.profile;
  o << "[input]\n"
    << "quantity = \"" << QuantityName(c.input.quantity) << "\"\n"
    << "type = \"" << ProfileKindName(p.kind) << "\"\n";
  switch (p.kind) {
    case ProfileKind::kConstant: o << "value = " << Num(p.value) << "\n"; break;
    case ProfileKind::kStep: o << "value = " << Num(p.value) << "\n"; break;
    case ProfileKind::kTable:
      o << "points = [";
      for (std::size_t i = 0; i < p.points.size(); ++i)
        o << (i ? ", " : "") << "[" << Num(p.points[i][0]) << ", " << Num(p.points[i][1]) << "]";
      o << "]\n";
      break;
    case ProfileKind::kCsv:
      o << "file = " << Quote(p.file_resolved) << "\n"
        << "time_column = " << Quote(p.time_column) << "\n"
        << "value_column = " << Quote(p.value_column) << "\n";
      break;
    case ProfileKind::kSine:
      o << "amplitude = " << Num(p.amplitude) << "\nfrequency = " << Num(p.frequency)
        << "\nphase = " << Num(p.phase) << "\noffset = " << Num(p.offset) << "\n";
      break;
    case ProfileKind::kPwm:
      o << "amplitude = " << Num(p.amplitude) << "\nperiod = " << Num(p.period)
        << "\nduty = " << Num(p.duty) << "\n";
      break;
  }
  if (p.kind == ProfileKind::kStep || p.kind == ProfileKind::kSine || p.kind == ProfileKind::kPwm) {
    o << "t0 = " << Num(p.t0) << "\n";
    if (std::isfinite(p.t1)) o << "t1 = " << Num(p.t1) << "\n";
    o << "before = " << Num(p.before) << "\n";
  }
  o << "\n";
  const auto& m = c.muscle;
  if (m.model != MuscleKind::kNone) {
    o << "[muscle]\n"
      << "model = " << (m.model == MuscleKind::kThermal ? "\"thermal\"" : "\"transfer_function\"") << "\n"
      << "heat_capacity = " << Num(m.heat_capacity) << "\n"
      << "heat_loss = " << Num(m.heat_loss) << "\n"
      << "ambient_temperature = " << Num(m.ambient_temperature) << "\n"
      << "initial_temperature = " << Num(m.initial_temperature) << "\n"
      << "stiffness = " << Num(m.stiffness) << "\n"
      << "damping = " << Num(m.damping) << "\n"
      << "thermal_coefficient = " << Num(m.thermal_coefficient) << "\n"
      << "pretension = " << Num(m.pretension) << "\n"
      << "work_coupling = " << (m.work_coupling ? "true" : "false") << "\n"
      << "resistance = " << Num(m.resistance) << "\n"
      << "resistance_tempco = " << Num(m.resistance_tempco) << "\n"
      << "reference_temperature = " << Num(m.reference_temperature) << "\n"
      << "max_temperature = " << Num(m.max_temperature) << "\n"
      << "stop_at_max_temperature = " << (m.stop_at_max_temperature ? "true" : "false") << "\n";
    if (m.model == MuscleKind::kTransferFunction) {
      o << "gain = " << Num(m.gain) << "\ntime_constant = " << Num(m.time_constant)
        << "\ndead_time = " << Num(m.dead_time) << "\n";
      auto list = [&](const char* k, const std::vector<double>& v) {
        if (v.empty()) return;
        o << k << " = [";
        for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << Num(v[i]);
        o << "]\n";
      };
      list("numerator", m.numerator);
      list("denominator", m.denominator);
    }
    o << "\n";
  }
  const auto& s = c.simulation;
  const char* solver = s.solver == Solver::kRk4 ? "rk4" : s.solver == Solver::kBdf ? "bdf" : "rk45";
  o << "[simulation]\n"
    << "duration = " << Num(s.duration) << "\n"
    << "output_dt = " << Num(s.output_dt) << "\n"
    << "solver = \"" << solver << "\"\n"
    << "rtol = " << Num(s.rtol) << "\n"
    << "atol = " << Num(s.atol) << "\n"
    << "step = " << Num(s.step) << "\n"
    << "max_step = " << Num(s.max_step) << "\n"
    << "max_steps = " << Num(s.max_steps) << "\n"
    << "isometric = " << (s.isometric ? "true" : "false") << "\n";
  return o.str();
}

namespace {

struct PathEntry {
  const char* name;
  int size;       // 0 = scalar, 2 or 3 = array
  double* first;  // the value (or the array's first element) in the config at hand
};

// Every numeric config value that --set, fit, sensitivity and sweep can name, in one table.
std::vector<PathEntry> Paths(Config& c) {
  auto& f = c.finger;
  auto& m = c.muscle;
  auto& p = c.input.profile;
  auto& s = c.simulation;
  return {
      {"finger.lengths", 3, f.lengths.data()}, {"finger.com", 3, f.com.data()},
      {"finger.masses", 3, f.masses.data()}, {"finger.inertias", 3, f.inertias.data()},
      {"finger.stiffness", 3, f.stiffness.data()}, {"finger.damping", 3, f.damping.data()},
      {"finger.rest_angles", 3, f.rest_angles.data()}, {"finger.gravity", 2, f.gravity.data()},
      {"tendon.offset", 0, &c.tendon.offset}, {"tendon.torque_fractions", 3, c.tendon.torque_fractions.data()},
      {"initial.q", 3, c.initial.q.data()}, {"initial.dq", 3, c.initial.dq.data()},
      {"muscle.heat_capacity", 0, &m.heat_capacity}, {"muscle.heat_loss", 0, &m.heat_loss},
      {"muscle.ambient_temperature", 0, &m.ambient_temperature},
      {"muscle.initial_temperature", 0, &m.initial_temperature}, {"muscle.stiffness", 0, &m.stiffness},
      {"muscle.damping", 0, &m.damping}, {"muscle.thermal_coefficient", 0, &m.thermal_coefficient},
      {"muscle.pretension", 0, &m.pretension}, {"muscle.resistance", 0, &m.resistance},
      {"muscle.resistance_tempco", 0, &m.resistance_tempco},
      {"muscle.reference_temperature", 0, &m.reference_temperature},
      {"muscle.max_temperature", 0, &m.max_temperature}, {"muscle.gain", 0, &m.gain},
      {"muscle.time_constant", 0, &m.time_constant}, {"muscle.dead_time", 0, &m.dead_time},
      {"input.value", 0, &p.value}, {"input.t0", 0, &p.t0}, {"input.t1", 0, &p.t1},
      {"input.before", 0, &p.before}, {"input.amplitude", 0, &p.amplitude},
      {"input.frequency", 0, &p.frequency}, {"input.phase", 0, &p.phase}, {"input.offset", 0, &p.offset},
      {"input.period", 0, &p.period}, {"input.duty", 0, &p.duty},
      {"simulation.duration", 0, &s.duration}, {"simulation.output_dt", 0, &s.output_dt},
      {"simulation.rtol", 0, &s.rtol}, {"simulation.atol", 0, &s.atol},
      {"simulation.step", 0, &s.step}, {"simulation.max_step", 0, &s.max_step},
      {"simulation.max_steps", 0, &s.max_steps},
  };
}

struct Resolved {
  double* first;
  int count;  // elements to write
};

Resolved Resolve(Config& c, const std::string& path) {
  std::string name = path;
  int index = -1;
  const auto br = path.find('[');
  if (br != std::string::npos) {
    name = path.substr(0, br);
    const auto close = path.find(']', br);
    const std::string idx = path.substr(br + 1, close == std::string::npos ? std::string::npos : close - br - 1);
    if (close != path.size() - 1 || idx.empty() || idx.size() > 6 ||
        idx.find_first_not_of("0123456789") != std::string::npos)
      throw InputError(fmt::format("parameter '{}': expected name or name[index] with a 0-based index", path));
    index = std::stoi(idx);
  }
  int size = -1;
  double* first = nullptr;
  for (const auto& e : Paths(c))
    if (name == e.name) {
      size = e.size;
      first = e.first;
    }
  if (!first) {
    throw InputError(fmt::format("parameter '{}': unknown config path (numeric paths: finger.stiffness[0..2], finger.damping, muscle.heat_loss, ...; see docs/config.md)", path));
  }
  if (index >= 0) {
    if (size == 0) throw InputError(fmt::format("parameter '{}': '{}' is a number, not an array", path, name));
    if (index >= size) throw InputError(fmt::format("parameter '{}': index {} out of range: '{}' has {} elements (0-based)", path, index, name, size));
    return {first + index, 1};
  }
  return {first, size == 0 ? 1 : size};
}

}  // namespace

double GetConfigValue(const Config& config, const std::string& path) {
  return *Resolve(const_cast<Config&>(config), path).first;
}

void SetConfigValue(Config& config, const std::string& path, double value) {
  const Resolved r = Resolve(config, path);
  for (int i = 0; i < r.count; ++i) r.first[i] = value;
}

std::optional<std::string> UnusedConfigValue(const Config& c, const std::string& path) {
  const std::string name = path.substr(0, path.find('['));
  auto is = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (name == n) return true;
    return false;
  };
  const auto& m = c.muscle;
  const Quantity qty = c.input.quantity;
  const bool electric = qty == Quantity::kVoltage || qty == Quantity::kCurrent;
  if (name.rfind("muscle.", 0) == 0) {
    if (m.model == MuscleKind::kNone) return "the config has no muscle model (a force input drives the tendon)";
    const bool tf = m.model == MuscleKind::kTransferFunction;
    if (tf && !is({"muscle.pretension", "muscle.resistance", "muscle.gain", "muscle.time_constant", "muscle.dead_time"}))
      return "muscle.model = \"transfer_function\" does not use it (it is a thermal-model value)";
    if (!tf && is({"muscle.gain", "muscle.time_constant", "muscle.dead_time"}))
      return "muscle.model = \"thermal\" does not use it (it is a transfer-function value)";
    if (tf && !m.denominator.empty() && is({"muscle.gain", "muscle.time_constant"}))
      return "muscle.numerator/denominator replace gain and time_constant";
    if (!electric && is({"muscle.resistance", "muscle.resistance_tempco", "muscle.reference_temperature"}))
      return fmt::format("input.quantity = \"{}\" needs no electrical resistance", QuantityName(qty));
    if (qty == Quantity::kTemperature && is({"muscle.heat_capacity", "muscle.heat_loss", "muscle.initial_temperature"}))
      return "input.quantity = \"temperature\" sets the temperature directly (no heat balance)";
    return std::nullopt;
  }
  if (name.rfind("input.", 0) == 0) {
    const ProfileKind k = c.input.profile.kind;
    if (!ProfileKeys(k).count(name.substr(6)))
      return fmt::format("input.type = \"{}\" does not read it", ProfileKindName(k));
    return std::nullopt;
  }
  const Solver sv = c.simulation.solver;
  if (name == "simulation.step" && sv != Solver::kRk4) return "only solver = \"rk4\" uses a fixed step";
  if (is({"simulation.rtol", "simulation.atol", "simulation.max_step"}) && sv == Solver::kRk4)
    return "solver = \"rk4\" has a fixed step (no tolerances)";
  if (name == "initial.dq" && c.initial.equilibrium) return "initial.equilibrium = true starts at rest";
  if (name == "initial.dq" && c.simulation.isometric) return "simulation.isometric = true holds the finger still";
  return std::nullopt;
}

const char* ProfileKindName(ProfileKind k) {
  switch (k) {
    case ProfileKind::kConstant: return "constant";
    case ProfileKind::kStep: return "step";
    case ProfileKind::kTable: return "table";
    case ProfileKind::kCsv: return "csv";
    case ProfileKind::kSine: return "sine";
    case ProfileKind::kPwm: return "pwm";
  }
  return "?";
}

bool ConfigPathsOverlap(const std::string& a, const std::string& b) {
  if (a == b) return true;
  auto base = [](const std::string& p) { return p.substr(0, p.find('[')); };
  const bool ai = a.find('[') != std::string::npos, bi = b.find('[') != std::string::npos;
  return base(a) == base(b) && (!ai || !bi);
}

std::vector<std::string> ConfigValuePaths() {
  std::vector<std::string> out;
  Config scratch;
  for (const auto& e : Paths(scratch)) {
    out.emplace_back(e.name);
    for (int i = 0; i < e.size; ++i) out.push_back(fmt::format("{}[{}]", e.name, i));
  }
  return out;
}

}  // namespace tcpfinger
