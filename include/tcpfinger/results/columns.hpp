#pragma once
/// @file columns.hpp
/// The output columns of a run, declared once: each column's name, unit, meaning and how a
/// sample gives its value. The CSV header and its rows both come from this list
/// (docs/output.md describes every column). The header always starts with
/// t,q1,q2,q3,dq1,dq2,dq3,F; the muscle model adds its own columns at the end.

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tcpfinger/model/system.hpp"

namespace tcpfinger {

/// What a column's value is computed from: one output sample and what the pipeline and the
/// kinematics give at it.
struct Sample {
  double t = 0.0;
  const State* x = nullptr;
  const Signals* signals = nullptr;
  const Mode* mode = nullptr;          ///< the run's mode at the sample (hard stops), else all free
  Eigen::Matrix<double, 2, 4> joints;  ///< MCP, PIP, DIP, fingertip positions, m
  double kinetic_energy = 0.0;         ///< J
  double potential_energy = 0.0;       ///< J
};

/// One output column.
struct ColumnSpec {
  std::string name;
  std::string unit;
  std::string meaning;
  std::function<double(const Sample&)> value;
};

/// Every column a run of `system` writes, in CSV order.
std::vector<ColumnSpec> OutputColumns(const FingerSystem& system);
/// The column of actuator a's quantity `name` (F, T, P, ...): `name` itself with one actuator,
/// `name`_<actuator's name> with several (F_flexor, T_flexor, ...).
std::string ActuatorColumn(const FingerSystem& system, const std::string& name, int a);

/// The declared unit of every column a run of `system` writes, by column name.
std::map<std::string, std::string> ColumnUnits(const FingerSystem& system);

/// The declared units of the columns of the usual one-actuator runs (a force input with joint
/// limits, with an object; a thermal muscle on power, voltage or current; a transfer-function
/// muscle), for the columns of a CSV whose own run is not known (no run record beside it). A name
/// two of those runs declare with different units is left out.
const std::map<std::string, std::string>& StandardColumnUnits();

/// The sample at (t, x): the pipeline's signals, the joint positions and the energies.
/// `signals` receives the signals and must outlive the sample.
Sample MakeSample(const FingerSystem& system, double t, const State& x, Signals& signals);
/// The same in the run's mode at that sample (SimulationResult::modes); `mode` must outlive the
/// sample.
Sample MakeSample(const FingerSystem& system, double t, const State& x, const Mode& mode,
                  Signals& signals);

}  // namespace tcpfinger
