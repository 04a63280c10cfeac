#pragma once
/// @file fit.hpp
/// System identification (`tcpfinger fit`): find the config parameters that reproduce measured
/// experiments, by bounded nonlinear least squares (Ceres Solver, Levenberg-Marquardt), and say
/// how good the fit is and how sure the parameters are (docs/fit.md is the reference).
///
/// Residuals: r = w_s (y_sim(t_k) - y_meas(t_k)) for every sample k of every signal s of every
/// experiment, in SI units and radians (degrees in a file are converted on reading). The
/// simulation runs at the measured sample times, so nothing is interpolated.
///
/// Parameters are optimised in a scaled variable z: z = ln p ("log", the default when min > 0)
/// or z = p / s with s = |start| (or (max - min) / 2 when start = 0) ("linear"). Derivatives
/// dr/dz are by forward sensitivities (the default: the variational equations integrated with
/// the state, integration/sensitivities.hpp), or by central finite differences in z with step
/// `fd_step` (a relative step of 1e-3 for log parameters), one-sided at a bound (optionally
/// forward differences during the iterations). The experiments' simulations (and the 2n + 1
/// of every experiment with differences) run in parallel (OpenMP).
///
/// Covariance at the optimum: C_z = s^2 (J^T J)^-1 with s^2 = 2 cost / (m - n) and J the
/// Jacobian in z (sensitivities, or central differences); C_p = G C_z G with G = diag(dp/dz) (delta
/// method). Intervals: p +- t_{dof, (1 + confidence)/2} se_p (Student t quantile, dof = m - n).

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "tcpfinger/io/files.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/fit_table.hpp"

namespace tcpfinger::analysis {

/// One measured signal of an experiment.
struct FitSignal {
  /// q1 q2 q3 (rad), dq1 dq2 dq3 (rad/s), F (N), T (deg C), P (W); with several actuators
  /// also F_<name>, T_<name>, P_<name> (that actuator's; plain F, T, P are the first one's)
  std::string name;
  int actuator = 0;     ///< F, T, P: the actuator they are of (0: the first)
  std::string column;   ///< the CSV column it was read from
  std::string unit;     ///< its unit in the file ("deg", "rad", "deg/s", "N", "W", "deg C")
  double to_si = 1.0;   ///< file unit -> SI / rad factor (pi/180 for degrees)
  double weight = 1.0;  ///< residual weight, 1 / (SI unit of the signal)
  std::vector<double> measured;  ///< one value per sample, SI / rad / deg C
};

/// 'F', 'T' or 'P' for a muscle signal's name (F, T, P, F_<actuator>, T_<actuator>,
/// P_<actuator>), 0 for any other.
char MuscleSignalQuantity(std::string_view name);

/// One measured experiment: its own input (and overrides) on the shared model.
struct FitExperiment {
  std::string name;           ///< for reports (default: the file's stem)
  std::string file;           ///< the measured CSV, resolved path
  std::vector<double> times;  ///< sample times, s (>= 0, strictly increasing)
  std::vector<FitSignal> signals;
  Config config;       ///< base config + this experiment's input and `set` overrides
  std::string origin;  ///< "file:line:col" of its [[fit.experiment]] table (messages)
};

// the [fit] table's types (params/fit_table.hpp), as analysis names them
using tcpfinger::FitOptions;
using tcpfinger::FitParameter;
using tcpfinger::FitScale;
using tcpfinger::kMaxStarts;

struct FitProblem {
  Config base;  ///< the model the parameters are written into (start values applied)
  /// the [fit] table as it runs: the config's, with every start and experiment name resolved
  /// (FitTableToml writes it into the reports)
  FitTable table;
  std::vector<FitParameter> parameters;
  std::vector<FitExperiment> experiments;
  FitOptions options;
  std::filesystem::path source;  ///< the config file
  /// what looks wrong in the measured data but was read (angles beyond a full turn with no
  /// angle_unit given: degrees?), one line each
  std::vector<std::string> warnings;
};

/// The fit problem of a config's [fit] table (read and checked with the config, with any
/// --set): checks what needs the model or the measured data (the parameter paths and their
/// starts, the signals, each experiment's model) and reads the experiment CSVs. A parameter
/// without a start starts from the config's value. Throws InputError "<file>:<line>:<col>:
/// fit.<key>: <what is wrong>", or "<file>: fit: missing [fit] table: ..." without one.
FitProblem MakeFitProblem(const Config& config);
/// MakeFitProblem of a config file (or TOML text) with `overrides` (config path, value text as
/// SetConfigText reads it: the
/// command line's --set, which may name the [fit] table's own keys, fit.max_iterations) applied
/// and checked first.
FitProblem LoadFitProblem(const std::filesystem::path& path,
                          const std::vector<std::pair<std::string, std::string>>& overrides = {});
/// As LoadFitProblem from TOML text; `source` names it and anchors relative paths.
FitProblem ParseFitProblem(const std::string& text, const std::filesystem::path& source,
                           const std::vector<std::pair<std::string, std::string>>& overrides = {});

/// Appends the files a fit of `problem` (read from `config_path`) reads, for CheckOutputs
/// (io/files.hpp): the config and its CSVs (params/config_files.hpp), and every experiment's
/// measured CSV with the CSVs of its own config.
void AddFitInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                  const FitProblem& problem);

/// Progress of the solver, reported once per iteration.
struct FitIteration {
  int start = 0;  ///< which start (0-based)
  int starts = 1;
  int iteration = 0;  ///< 0 = the start point
  double cost = 0.0;  ///< 1/2 sum r^2
  double gradient_max_norm = 0.0;
  double step_norm = 0.0;  ///< in z
  bool step_successful = false;
};
using FitCallback = std::function<void(const FitIteration&)>;

/// Result of one start.
struct FitStart {
  Eigen::VectorXd start;   ///< parameter values it started from
  Eigen::VectorXd values;  ///< where it ended
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  std::string termination;
};

/// The simulated and measured signals of one experiment at the fitted values.
struct FitExperimentResult {
  std::vector<std::vector<double>> simulated;  ///< per signal, SI / rad (as FitSignal::measured)
  std::vector<double> rmse;  ///< per signal, in the file's unit (deg if the file is in deg)
  std::vector<double> r2;    ///< per signal: 1 - SS_res / SS_tot (NaN for a constant signal)
  double cost = 0.0;         ///< this experiment's part of the final cost
};

struct FitResult {
  std::vector<std::string> names;
  Eigen::VectorXd start;            ///< the given start values
  Eigen::VectorXd values;           ///< fitted values (best start)
  Eigen::VectorXd standard_errors;  ///< +inf for a parameter that is not identifiable
  Eigen::VectorXd lower, upper;     ///< the confidence intervals
  Eigen::MatrixXd covariance;       ///< of the parameters (NaN rows for non-identifiable ones)
  Eigen::MatrixXd correlation;
  double confidence = 0.95;
  double quantile = 0.0;           ///< the Student t quantile the intervals use
  long dof = 0;                    ///< m - n
  long num_residuals = 0;          ///< m
  double initial_cost = 0.0;       ///< 1/2 sum r^2 at the given start
  double final_cost = 0.0;         ///< at the fitted values
  double residual_variance = 0.0;  ///< s^2 = 2 cost / (m - n)
  int iterations = 0;              ///< of the best start
  std::string termination;         ///< Ceres' termination type and message (best start)
  bool converged = false;
  double condition_number = 0.0;      ///< of the column-scaled J^T J at the optimum
  std::vector<bool> at_bound;         ///< per parameter
  std::vector<bool> identifiable;     ///< per parameter (false: in a near-null direction of J)
  Eigen::VectorXd start_sensitivity;  ///< ||dr/dz_j|| at the given start (the zero-gradient guard)
  std::vector<FitStart> starts;
  int best_start = 0;
  std::vector<FitExperimentResult> experiments;
  std::vector<std::string> warnings;
  /// how the Jacobians were computed: "sensitivities", or "central" / "forward" (differences)
  std::string derivatives;
  long simulations = 0;       ///< simulations run in total (a sensitivity run counts as one)
  long sensitivity_runs = 0;  ///< of them, forward-sensitivity runs
  double seconds = 0.0;       ///< wall time of Fit
  Config fitted;              ///< problem.base with the fitted values
};

/// Runs the fit. First checks that every free parameter changes the simulated signals at the
/// start (InputError naming the parameter if one does not: a zero gradient is an error, not a
/// silent 0-iteration fit). Throws SimulationError if a simulation fails at the start.
FitResult Fit(const FitProblem& problem, const FitCallback& callback = {});

/// The simulated signals of an experiment with `config` (its free parameters already set):
/// one vector per signal of the experiment, SI / rad, at the experiment's sample times.
/// `steps` (if given) receives the solver steps the simulation took.
std::vector<std::vector<double>> SimulateExperiment(const FitExperiment& experiment,
                                                    const Config& config, const FitOptions& options,
                                                    long* steps = nullptr);

/// The Jacobian dr/dz of the fit's residuals (m x n, rows in the order of FitResidualsCsv,
/// columns in the scaled parameters z of fit.hpp's header) at parameter values `values`: by
/// forward sensitivities if `sensitivities` (InputError if they do not apply), else by central
/// differences with options.fd_step. For checks: the two agree to about 1e-6 relative.
Eigen::MatrixXd FitJacobian(const FitProblem& problem, const Eigen::VectorXd& values,
                            bool sensitivities);

/// The step budget of the fit's simulations: 100 times the most steps an experiment takes at
/// the start values, at least 1e5, at most simulation.max_steps (0 if a start simulation
/// fails). A trial point the optimiser tries in a non-physical region then fails in a fraction
/// of a second instead of after 2e7 steps.
double FitStepBudget(const FitProblem& problem);

/// The problem's [fit] table as resolved (TOML that a config reads back to the same fit: paths
/// absolute, starts and defaults written out), for the reports.
std::string FitTableToml(const FitProblem& problem);

/// Outputs. `command` is recorded in the files; the JSON and MAT reports hold FitTableToml
/// (`fit_table`), FITTED.toml a copy of it in comments.
std::string FitReportJson(const FitProblem& problem, const FitResult& result,
                          const std::string& command);
/// Long format, one row per sample and signal:
/// experiment,signal,unit,t,measured,simulated,residual (file units; residual = sim - meas).
std::string FitResidualsCsv(const FitProblem& problem, const FitResult& result);
/// The fitted config as a complete TOML that `simulate` runs: the first experiment's input and
/// duration, and a comment header with the version, the command and the fit summary.
std::string FittedConfigToml(const FitProblem& problem, const FitResult& result,
                             const std::string& command);
/// A table for the terminal: parameters, intervals, costs, per-signal RMSE, correlations (the
/// warnings are in result.warnings).
std::string FitSummary(const FitProblem& problem, const FitResult& result);

}  // namespace tcpfinger::analysis
