#pragma once
/// @file tune_table.hpp
/// The [tune] table of a config as written (docs/control.md, "Tuning"): plain structs whose
/// keys the config schema declares (src/params/schema_tune.cpp), read, checked, settable by
/// --set (tune.max_evaluations) and described with the rest of the config. What needs the model
/// (a thermal muscle for temperature_limit, each reference's run) is checked by analysis
/// (analysis/tune.hpp: LoadTuneSpec).

#include <limits>
#include <string>
#include <vector>

#include "tcpfinger/params/input.hpp"
#include "tcpfinger/params/plan_table.hpp"

namespace tcpfinger {

enum class TuneCost { kIae, kIse, kItae };

/// A free controller gain: `name` is a [controller] key (kp, ki, kd, derivative_filter or
/// feedforward_gain), searched in [min, max] from `start` (NaN in a [tune] table without start:
/// the controller's value; LoadTuneSpec resolves it).
struct TuneParameter {
  std::string name;
  double start = 0.0, min = 0.0, max = 0.0;
};

/// One closed-loop test: the controller follows `reference` for `duration` s (in a [tune] table
/// without them: the name "" is "reference <i>", the duration NaN is simulation.duration;
/// LoadTuneSpec resolves them).
struct TuneReference {
  std::string name;
  InputSpec reference;  ///< a [controller.reference] profile (measured signal's unit)
  double duration = 0.0;
};

/// The [tune] table.
struct TuneTable {
  bool given = false;  ///< the config has a [tune] table
  TuneCost cost = TuneCost::kIae;
  std::vector<TuneParameter> parameters;
  std::vector<TuneReference> references;  ///< [[tune.reference]]; none: the controller's own
  /// penalties, per reference: weight x (overshoot - limit) per % above the limit, weight x
  /// (peak temperature - limit) per K above the limit, weight x energy / the start's energy
  double overshoot_limit = std::numeric_limits<double>::infinity();    ///< %
  double overshoot_weight = 10.0;                                      ///< per %
  double temperature_limit = std::numeric_limits<double>::infinity();  ///< deg C
  double temperature_weight = 10.0;                                    ///< per K
  double energy_weight = 0.0;                                          ///< 1
  std::string algorithm = "neldermead";  ///< NLopt LN_ algorithm: neldermead, bobyqa, sbplx, cobyla
  int max_evaluations = 200;
  double tolerance = 1e-3;  ///< stop when a step moves every parameter by less (x (max - min))
  int threads = 0;          ///< references simulated at once (0: all cores)
};

}  // namespace tcpfinger
