#include "tcpfinger/output/table.hpp"

#include <fmt/format.h>

#include <cmath>

#include "tcpfinger/errors.hpp"

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/kinematics.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger {

const Column* Table::Find(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

Table MakeTable(const FingerSystem& sys, const SimulationResult& r) {
  const std::size_t n = r.t.size();
  Table tab;
  auto add = [&](const std::string& name, const std::string& unit) -> std::vector<double>& {
    tab.columns.push_back({name, unit, std::vector<double>(n)});
    return tab.columns.back().values;
  };
  // fixed head of the header
  add("t", "s");
  for (int i = 1; i <= 3; ++i) add(fmt::format("q{}", i), "rad");
  for (int i = 1; i <= 3; ++i) add(fmt::format("dq{}", i), "rad/s");
  add("F", "N");
  for (int i = 1; i <= 3; ++i) add(fmt::format("tau{}", i), "N m");
  add("s", "m");
  add("slack", "1 = tendon slack");
  for (const char* j : {"pip", "dip", "tip"}) {
    add(fmt::format("{}_x", j), "m");
    add(fmt::format("{}_y", j), "m");
  }
  add("E_kin", "J");
  add("E_pot", "J");
  add("E_mech", "J");
  add("W_tendon", "J");
  add("E_damp", "J");
  const bool electric = sys.has_power();
  const Quantity qty = sys.config().input.quantity;
  if (electric) {
    if (sys.has_temperature()) add("T", "deg C");
    if (qty != Quantity::kTemperature) add("P", "W");
    if (qty == Quantity::kVoltage) add("V", "V");
    if (qty == Quantity::kCurrent) add("I", "A");
    if (qty == Quantity::kVoltage || qty == Quantity::kCurrent) add("R", "ohm");
    if (qty != Quantity::kTemperature) {
      add("E_elec", "J");
      if (sys.has_thermal_state()) {
        add("E_loss", "J");
        add("E_stored", "J");
      }
    }
    if (sys.has_temperature()) add("W_active", "J");
  }
  const FingerModel& model = sys.finger();
  const double c_th = sys.config().muscle.heat_capacity;
  const double t_init = sys.config().muscle.initial_temperature;
  for (std::size_t i = 0; i < n; ++i) {
    const State& x = r.x[i];
    const Signals sg = sys.Evaluate(r.t[i], x);
    const Eigen::Vector3d q = x.segment<3>(idx::kQ), qd = x.segment<3>(idx::kQd);
    const auto joints = CalcJointPositions(model, q);
    const double ek = CalcKineticEnergy(model, q, qd), ep = CalcPotentialEnergy(model, q);
    std::size_t c = 0;
    auto put = [&](double v) { tab.columns[c++].values[i] = v; };
    put(r.t[i]);
    for (int j = 0; j < 3; ++j) put(q[j]);
    for (int j = 0; j < 3; ++j) put(qd[j]);
    put(sg.force);
    for (int j = 0; j < 3; ++j) put(sg.tau[j]);
    put(sg.excursion);
    put(sg.slack ? 1.0 : 0.0);
    for (int j = 1; j <= 3; ++j) {
      put(joints(0, j));
      put(joints(1, j));
    }
    put(ek);
    put(ep);
    put(ek + ep);
    put(x[idx::kWTendon]);
    put(x[idx::kEDamp]);
    if (electric) {
      if (sys.has_temperature()) put(sg.temperature);
      if (qty != Quantity::kTemperature) put(sg.power);
      if (qty == Quantity::kVoltage || qty == Quantity::kCurrent) put(sg.input);
      if (qty == Quantity::kVoltage || qty == Quantity::kCurrent) put(sg.resistance);
      if (qty != Quantity::kTemperature) {
        put(x[idx::kEElec]);
        if (sys.has_thermal_state()) {
          put(x[idx::kELoss]);
          put(c_th * (x[idx::kMuscle] - t_init));
        }
      }
      if (sys.has_temperature()) put(x[idx::kWActive]);
    }
  }
  // the states are checked during the run; a derived value (a position, an energy) can still
  // overflow for non-physical parameters: no NaN or inf reaches an output
  for (const auto& c : tab.columns)
    for (std::size_t i = 0; i < c.values.size(); ++i)
      if (!std::isfinite(c.values[i]))
        throw SimulationError(fmt::format("t = {:.6g} s: output column '{}' is not finite ({}): the parameters "
                                          "are not physical (check lengths, masses and the input)",
                                          r.t[i], c.name, c.values[i]));
  return tab;
}

std::string ToCsv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    out += (c ? "," : "") + table.columns[c].name;
  out += '\n';
  const std::size_t n = table.rows();
  out.reserve(out.size() + n * table.columns.size() * 14);
  fmt::memory_buffer buf;
  for (std::size_t i = 0; i < n; ++i) {
    buf.clear();
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      if (c) buf.push_back(',');
      fmt::format_to(std::back_inserter(buf), "{}", table.columns[c].values[i]);
    }
    buf.push_back('\n');
    out.append(buf.data(), buf.size());
  }
  return out;
}

std::string RunRecord(const Config& config, const std::string& command) {
  return fmt::format("# written by tcpfinger {}\n# command: {}\n# source config: {}\n\n{}", kVersion,
                     EscapeControl(command), EscapeControl(config.source.string()), ToToml(config));
}

}  // namespace tcpfinger
