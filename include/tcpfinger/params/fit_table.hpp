#pragma once
/// @file fit_table.hpp
/// The [fit] table of a config as written (docs/fit.md): plain structs whose keys the config
/// schema declares (src/params/schema_fit.cpp), read, checked, settable by --set
/// (fit.max_iterations) and described with the rest of the config. What needs a model or the
/// measured data (the parameter paths, the signals, the experiments' CSVs) is checked by
/// analysis, which builds its FitProblem from these (analysis/fit.hpp).

#include <map>
#include <string>
#include <vector>

#include "tcpfinger/params/input.hpp"
#include "tcpfinger/params/plan_table.hpp"

namespace tcpfinger {

enum class FitScale {
  kLog,     ///< z = ln p (needs min > 0)
  kLinear,  ///< z = p / s
};

/// A free parameter: a numeric config path (GetConfigValue) with start and bounds.
struct FitParameter {
  std::string name;  ///< e.g. "finger.stiffness[0]" (kt1) or "finger.damping" (all three)
  /// NaN in a [fit] table without start: the config's value (LoadFitProblem resolves it)
  double start = 0.0;
  double min = 0.0;
  double max = 0.0;
  FitScale scale = FitScale::kLog;
  std::string origin;  ///< "file:line:col" of its entry in fit.parameters (messages)
};

/// The most starts a fit may be given (fit.starts, --starts, Python's starts=).
inline constexpr int kMaxStarts = 10000;

/// The [fit] table's settings.
struct FitOptions {
  int starts = 1;            ///< 1 = the given start; more: seeded random starts within bounds
  unsigned long seed = 1;    ///< seed of the extra starts
  int max_iterations = 100;  ///< Levenberg-Marquardt iterations per start
  double function_tolerance = 1e-10;   ///< Ceres: stop when |d cost| / cost is below
  double gradient_tolerance = 1e-14;   ///< Ceres: stop when the max-norm of the gradient is below
  double parameter_tolerance = 1e-10;  ///< Ceres: stop when |dz| / (|z| + tol) is below
  double fd_step = 1e-3;               ///< finite-difference step in the scaled variable z
  /// Jacobians by forward sensitivities (integration/sensitivities.hpp: one CVODES run per
  /// experiment integrates the state and all n sensitivities) for the guard, the iterations
  /// and the covariance; the default. Falls back to central differences, with a warning, where
  /// they do not apply (a controller, joint limits, contact, a parameter that moves the input's
  /// breakpoints).
  bool sensitivities = true;
  /// Without sensitivities: Jacobians during the iterations by central (2n simulations per
  /// experiment) or forward (n) differences; the guard at the start and the covariance at the
  /// optimum always use central differences
  bool forward_differences = false;
  double rtol = 1e-10;  ///< simulation tolerances of the fit runs
  double atol = 1e-12;
  /// rtol of the sensitivity runs (their atol: atol * sensitivity_rtol / rtol). CVODES' BDF
  /// needs about 10x the steps at 1e-10 than at 1e-8, and the Jacobians agree with central
  /// differences alike at both (to 1e-7, the differences' own error): only the residuals need
  /// the tight rtol.
  double sensitivity_rtol = 1e-8;
  double confidence = 0.95;  ///< level of the reported intervals
  int threads = 0;           ///< OpenMP threads for the simulations; 0 = all cores
};

/// One [[fit.experiment]] table as written.
struct FitExperimentTable {
  std::string file;           ///< the measured CSV as written
  std::string file_resolved;  ///< ... as an absolute path
  std::string name;           ///< "" = the file's stem
  std::string time_column = "t";
  std::string angle_unit;  ///< "rad", "deg", or "" (as the file's header says, else rad)
  std::vector<std::string> signals;
  std::map<std::string, std::string> columns;  ///< signal -> CSV column (default: its name)
  std::map<std::string, double> weights;       ///< signal -> weight (default: [fit] weights)
  bool has_input = false;                      ///< its own `input` table (then `input` holds it)
  InputSpec input;
  std::map<std::string, double> set;  ///< config path -> value for this experiment's model
  std::string origin;                 ///< "file:line:col" of its table (messages)
};

/// The [fit] table.
struct FitTable {
  bool given = false;  ///< the config has a [fit] table
  FitOptions options;
  std::string solver;  ///< a solver's name for the fit's runs; "" = simulation.solver
  std::vector<FitParameter> parameters;
  std::map<std::string, double> weights;  ///< signal -> weight for every experiment
  std::vector<FitExperimentTable> experiments;
};

}  // namespace tcpfinger
