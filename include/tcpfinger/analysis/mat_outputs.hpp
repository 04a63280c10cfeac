#pragma once
/// @file mat_outputs.hpp
/// The analysis outputs as MATLAB MAT-files (results/mat.hpp): `sweep -o SWEEP.mat`,
/// `sensitivity -o S.mat` and `fit --report FIT.mat`. docs/output.md lists the variables. Each
/// is written as WriteMatFile writes: whole or not at all, alone or as one of `outputs` (put in
/// place by its Commit, with the other outputs of the command).

#include <filesystem>
#include <string>
#include <vector>

#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/results/mat.hpp"

namespace tcpfinger::analysis {

/// A run table (sweep or sensitivity runs): `run` (indices), one n x 1 vector per parameter
/// and per output (MatVariableName of its name), `status` and `message` (cells),
/// `parameter_names`, `parameter_variables`, `output_names`, `output_variables` (cells: the
/// names as in the CSV header and their MAT names), `kind`, `metadata`, `shard` ("K/N") and
/// `total_runs`.
void WriteRunTableMat(const std::filesystem::path& path, const RunTable& table, MatFormat format);
void WriteRunTableMat(OutputSet& outputs, const std::filesystem::path& path, const RunTable& table,
                      MatFormat format);

/// The ranked sensitivities, one row per entry as in SensitivityCsv: `output`, `parameter`
/// (cells), `rank`, `nominal`, `y_nominal`, `y_minus`, `y_plus`, `dy_dp`, `sensitivity`
/// (vectors) and `percent`.
void WriteSensitivityMat(const std::filesystem::path& path,
                         const std::vector<SensitivityEntry>& entries, double percent,
                         MatFormat format);
void WriteSensitivityMat(OutputSet& outputs, const std::filesystem::path& path,
                         const std::vector<SensitivityEntry>& entries, double percent,
                         MatFormat format);

/// The global indices (sobol or morris), one row per entry as in GlobalSensitivityCsv:
/// `output`, `parameter` (cells), `rank`, `low`, `high` and the estimates with their
/// intervals, `S1`, `S1_low`, `S1_high`, `ST`, ... (sobol) or `mu`, `mu_star`, `sigma`, each
/// with `_low` and `_high` (morris), as vectors; `method` (string); `samples`, `second_order`
/// (sobol) or `trajectories`, `levels` (morris), `seed`, `bootstrap`, `runs` (scalars); with
/// second order `S2_output`, `S2_parameter_i`, `S2_parameter_j` (cells), `S2`, `S2_low`,
/// `S2_high`.
void WriteGlobalSensitivityMat(OutputSet& outputs, const std::filesystem::path& path,
                               const GlobalSensitivity& g, MatFormat format);

/// The fit report (the fields of FitReportJson): per parameter `parameter_names`, `scale`
/// (cells), `start`, `value`, `standard_error`, `interval_lower`, `interval_upper`,
/// `bound_min`, `bound_max`, `at_bound`, `identifiable` (0/1), `start_sensitivity`;
/// `covariance` and `correlation` (n x n); the scalars `confidence`, `quantile`,
/// `degrees_of_freedom`, `num_residuals`, `initial_cost`, `final_cost`, `residual_variance`,
/// `iterations`, `converged` (0/1), `best_start` (0-based), `condition_number`, `simulations`,
/// `seconds`; `termination`, `tcpfinger_version`, `command`, `config` (strings), `warnings`,
/// `experiment_names` (cells), `experiment_cost`; and `report_json`, the whole JSON report.
void WriteFitReportMat(const std::filesystem::path& path, const FitProblem& problem,
                       const FitResult& result, const std::string& command, MatFormat format);
void WriteFitReportMat(OutputSet& outputs, const std::filesystem::path& path,
                       const FitProblem& problem, const FitResult& result,
                       const std::string& command, MatFormat format);

}  // namespace tcpfinger::analysis
