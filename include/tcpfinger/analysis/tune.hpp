#pragma once
/// @file tune.hpp
/// Gains for a [controller] from the model (docs/control.md, "Tuning"): an open-loop step test
/// of the plant, a first-order-plus-dead-time (FOPDT) model fitted to it by the two-point
/// method, and the SIMC or Ziegler-Nichols rules; or an optimiser (NLopt) that minimises a
/// closed-loop cost over one or several references ([tune] table).

#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tcpfinger/analysis/control_metrics.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/tune_table.hpp"

namespace tcpfinger::analysis {

/// y(t) ~ y0 + gain u_step (1 - exp(-(t - t_step - dead_time) / time_constant)) after the step.
struct StepModel {
  double u_step = 0.0;          ///< the input step, the controller's output unit
  double t_step = 0.0;          ///< s, when it was applied
  double y0 = 0.0;              ///< the measured signal before the step
  double y_final = 0.0;         ///< ... at the end of the test
  double gain = 0.0;            ///< K = (y_final - y0) / u_step, measured unit per output unit
  double time_constant = 0.0;   ///< tau, s
  double dead_time = 0.0;       ///< theta, s (>= 0)
  double t28 = 0.0, t63 = 0.0;  ///< s after the step: 28.3 % and 63.2 % of the change
};

/// The two-point method (Smith 1972): with t28 and t63 the times after t_step at which y has
/// covered 1 - e^(-1/3) = 28.3 % and 1 - e^(-1) = 63.2 % of its change (linear between samples),
/// tau = 1.5 (t63 - t28) and theta = max(0, t63 - tau). `t` increasing, y(t) settled at the end.
/// Throws InputError if y does not change or does not cross both levels.
StepModel FitStepModel(const std::vector<double>& t, const std::vector<double>& y, double t_step,
                       double u_step);

/// The open-loop step test of the plant of `config` (which must have a [controller]): the
/// controller's output stepped from output_min to `u_step` (default: the middle of
/// [output_min, output_max]) at t = 1 s, simulated for `duration` s (it must settle: the last
/// 10 % of the run moves y by less than 1 % of its change) and measured as the controller
/// measures (no sensor noise), fitted by FitStepModel.
StepModel StepTest(const Config& config, std::optional<double> u_step = std::nullopt,
                   double duration = 60.0);

/// Gains from a rule applied to a StepTest's FOPDT model.
struct RuleTuning {
  std::string method;  ///< "simc" or "zn"
  StepModel model;
  double tau_c = 0.0;  ///< s, the closed-loop time constant asked for (SIMC)
  double kp = 0.0, ki = 0.0, kd = 0.0;
  double derivative_filter = 0.0;  ///< Tf, s (ZN: Td / 10)
  std::string summary;             ///< what was done, a few lines
};

/// SIMC PI gains (Skogestad 2003) from StepTest(config, u_step, duration): Kc = tau / (K (tau_c
/// + theta)), tau_I = min(tau, 4 (tau_c + theta)), kp = Kc, ki = Kc / tau_I, kd = 0, with tau_c
/// = theta (the "tight" setting), but not below tau / 4 (default; `tau_c` gives it).
RuleTuning TuneSimc(const Config& config, std::optional<double> tau_c = std::nullopt,
                    std::optional<double> u_step = std::nullopt, double duration = 60.0);

/// Ziegler-Nichols' reaction-curve PID rules (Ziegler & Nichols 1942) from StepTest: kp = 1.2
/// tau / (K theta), T_I = 2 theta, T_D = theta / 2, so ki = kp / T_I, kd = kp T_D, with the
/// derivative filtered by Tf = T_D / 10. Needs a dead time theta > 0 (InputError otherwise).
RuleTuning TuneZieglerNichols(const Config& config, std::optional<double> u_step = std::nullopt,
                              double duration = 60.0);

/// The control metrics of the closed loop of `config` (which has a [controller]), within its
/// output bounds, from the run's columns. Throws SimulationError naming `label` when the run
/// stops early.
ControlMetrics ClosedLoopMetrics(const Config& config, const std::string& label);

// --- the optimiser: `tcpfinger tune` with a [tune] table (docs/control.md, "Tuning") --------

// the [tune] table's types (params/tune_table.hpp), as analysis names them
using tcpfinger::TuneCost;
using tcpfinger::TuneParameter;
using tcpfinger::TuneReference;

/// The [tune] table (its references resolved: by default the [controller.reference] itself)
/// and the config whose [controller] is tuned (its gains: the default start).
struct TuneSpec : TuneTable {
  Config base;
};

/// The tuning of a config's [tune] table (read and checked with the config, with any --set):
/// checks what needs the model (a [controller], a thermal muscle for temperature_limit, each
/// reference's run, the start gains: by default the controller's, within the bounds) and
/// resolves the references' defaults. Every error an InputError naming the file, line and key
/// (docs/control.md, "Tuning").
TuneSpec MakeTuneSpec(const Config& config);
/// MakeTuneSpec of `base` with the [tune] table of the config file `path`.
TuneSpec LoadTuneSpec(const std::filesystem::path& path, const Config& base);

/// One evaluation of the cost at `values` (one per TuneSpec::parameters).
struct TuneEvaluation {
  std::vector<double> values;
  double cost = 0.0;                    ///< the normalised total (the start's = 1 + penalties)
  std::vector<ControlMetrics> metrics;  ///< per reference
  std::vector<double> raw;              ///< per reference: its IAE, ISE or ITAE
  std::string failure;                  ///< why a run failed ("" if none; then cost = 1e3)
};

struct TuneResult {
  TuneEvaluation start, best;
  int evaluations = 0;
  std::string stop_reason;
  std::vector<double> history;  ///< the cost of every evaluation, in order
  Config tuned;                 ///< base with the best values (and its own reference)
  /// where a cost term cannot act (an overshoot limit on a reference without a final step, an
  /// energy weight without electrical energy): one line each, for a warning
  std::vector<std::string> notes;
};

/// Called after every evaluation: its number (from 1), its cost, the best so far.
using TuneProgress = std::function<void(int, double, double)>;

/// Minimises the cost over the parameters' box with NLopt (deterministic: the same spec gives
/// the same result). The cost of values x: the mean over the references r of
///   C_r(x) / C_r(start) + w_os max(0, OS_r(x) - OS_lim) + w_T max(0, T_r(x) - T_lim)
///   + w_E E_r(x) / E_r(start)
/// with C the IAE, ISE or ITAE of the run, OS its overshoot (%), T its peak temperature and E
/// its electrical energy (ControlMetrics). A run that stops early costs 1e3.
TuneResult TuneOptimize(const TuneSpec& spec, const TuneProgress& progress = {});

/// The cost at `values`, normalised by `start` (nullptr: `values` is the start).
TuneEvaluation EvaluateTune(const TuneSpec& spec, const std::vector<double>& values,
                            const TuneEvaluation* start = nullptr);

}  // namespace tcpfinger::analysis
