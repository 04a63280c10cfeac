#include "tcpfinger/analysis/mat_outputs.hpp"

#include <fmt/format.h>

#include <cmath>

#include "tcpfinger/params/names.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::analysis {

namespace {

Eigen::VectorXd Flags(const std::vector<bool>& b) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(b.size()));
  for (std::size_t i = 0; i < b.size(); ++i) v[static_cast<Eigen::Index>(i)] = b[i] ? 1.0 : 0.0;
  return v;
}

std::span<const double> Span(const Eigen::VectorXd& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

}  // namespace

void WriteRunTableMat(OutputSet& outputs, const std::filesystem::path& path, const RunTable& t,
                      MatFormat format) {
  static const std::vector<std::string> kOwn = {
      "run",          "status",           "message", "parameter_names", "parameter_variables",
      "output_names", "output_variables", "kind",    "metadata",        "shard",
      "total_runs"};
  const std::vector<std::string> pvars = MatVariableNames(t.parameter_names, kOwn);
  std::vector<std::string> taken = kOwn;
  taken.insert(taken.end(), pvars.begin(), pvars.end());
  const std::vector<std::string> ovars = MatVariableNames(t.output_names, taken);
  const std::size_t n = t.rows();
  std::vector<double> column(n);
  std::vector<std::string> status(n), message(n);
  WriteMatFile(outputs, path, format, [&](MatWriter& w) {
    for (std::size_t r = 0; r < n; ++r) column[r] = static_cast<double>(t.run[r]);
    w.Vector("run", column);
    for (std::size_t j = 0; j < pvars.size(); ++j) {
      for (std::size_t r = 0; r < n; ++r) column[r] = t.parameters[r][j];
      w.Vector(pvars[j], column);
    }
    for (std::size_t j = 0; j < ovars.size(); ++j) {
      for (std::size_t r = 0; r < n; ++r) column[r] = t.outcomes[r].values[j];
      w.Vector(ovars[j], column);
    }
    for (std::size_t r = 0; r < n; ++r) {
      status[r] = RunStatusName(t.outcomes[r].status);
      message[r] = t.outcomes[r].message;
    }
    w.Strings("status", status);
    w.Strings("message", message);
    w.Strings("parameter_names", t.parameter_names);
    w.Strings("parameter_variables", pvars);
    w.Strings("output_names", t.output_names);
    w.Strings("output_variables", ovars);
    w.String("kind", t.kind);
    w.String("metadata", t.metadata);
    w.String("shard", fmt::format("{}/{}", t.shard.k, t.shard.n));
    w.Scalar("total_runs", static_cast<double>(t.total_runs));
  });
}

void WriteSensitivityMat(OutputSet& outputs, const std::filesystem::path& path,
                         const std::vector<SensitivityEntry>& entries, double percent,
                         MatFormat format) {
  const std::size_t n = entries.size();
  std::vector<std::string> output(n), parameter(n);
  std::vector<double> rank(n), nominal(n), y0(n), ym(n), yp(n), dydp(n), s(n);
  for (std::size_t i = 0; i < n; ++i) {
    const SensitivityEntry& e = entries[i];
    output[i] = e.output;
    parameter[i] = e.parameter;
    rank[i] = e.rank;
    nominal[i] = e.nominal;
    y0[i] = e.y0;
    ym[i] = e.y_minus;
    yp[i] = e.y_plus;
    dydp[i] = e.dy_dp;
    s[i] = e.s;
  }
  WriteMatFile(outputs, path, format, [&](MatWriter& w) {
    w.Strings("output", output);
    w.Vector("rank", rank);
    w.Strings("parameter", parameter);
    w.Scalar("percent", percent);
    w.Vector("nominal", nominal);
    w.Vector("y_nominal", y0);
    w.Vector("y_minus", ym);
    w.Vector("y_plus", yp);
    w.Vector("dy_dp", dydp);
    w.Vector("sensitivity", s);
  });
}

void WriteGlobalSensitivityMat(OutputSet& outputs, const std::filesystem::path& path,
                               const GlobalSensitivity& g, MatFormat format) {
  const bool sobol = g.method == SensitivityMethod::kSobol;
  const std::size_t n = g.entries.size();
  std::vector<std::string> output(n), parameter(n);
  std::vector<double> rank(n), low(n), high(n);
  // the estimates' columns, in the CSV's order
  std::vector<std::pair<std::string, gsa::Estimate GlobalEntry::*>> fields;
  if (sobol)
    fields = {{"S1", &GlobalEntry::first}, {"ST", &GlobalEntry::total}};
  else
    fields = {{"mu", &GlobalEntry::mu},
              {"mu_star", &GlobalEntry::mu_star},
              {"sigma", &GlobalEntry::sigma}};
  for (std::size_t i = 0; i < n; ++i) {
    const GlobalEntry& e = g.entries[i];
    output[i] = e.output;
    parameter[i] = e.parameter;
    rank[i] = e.rank;
    low[i] = e.low;
    high[i] = e.high;
  }
  std::vector<double> column(n);
  auto estimates = [&](MatWriter& w, const std::string& name, auto get, std::size_t count) {
    column.resize(count);
    for (const auto& [suffix, part] :
         {std::pair{"", &gsa::Estimate::value}, std::pair{"_low", &gsa::Estimate::low},
          std::pair{"_high", &gsa::Estimate::high}}) {
      for (std::size_t i = 0; i < count; ++i) column[i] = get(i).*part;
      w.Vector(name + suffix, column);
    }
  };
  WriteMatFile(outputs, path, format, [&](MatWriter& w) {
    w.String("method", NameIn(kSensitivityMethodNames, g.method));
    w.Strings("output", output);
    w.Vector("rank", rank);
    w.Strings("parameter", parameter);
    w.Vector("low", low);
    w.Vector("high", high);
    for (const auto& [name, member] : fields)
      estimates(
          w, name, [&, m = member](std::size_t i) { return g.entries[i].*m; }, n);
    if (sobol) {
      w.Scalar("samples", static_cast<double>(g.samples));
      w.Scalar("second_order", g.second_order ? 1.0 : 0.0);
    } else {
      w.Scalar("trajectories", static_cast<double>(g.trajectories));
      w.Scalar("levels", static_cast<double>(g.levels));
    }
    w.Scalar("seed", static_cast<double>(g.seed));
    w.Scalar("bootstrap", static_cast<double>(g.bootstrap));
    w.Scalar("runs", static_cast<double>(g.runs));
    if (sobol && g.second_order) {
      const std::size_t m = g.second.size();
      std::vector<std::string> so(m), pi(m), pj(m);
      for (std::size_t i = 0; i < m; ++i) {
        so[i] = g.second[i].output;
        pi[i] = g.second[i].parameter_i;
        pj[i] = g.second[i].parameter_j;
      }
      w.Strings("S2_output", so);
      w.Strings("S2_parameter_i", pi);
      w.Strings("S2_parameter_j", pj);
      estimates(
          w, "S2", [&](std::size_t i) { return g.second[i].s; }, m);
    }
  });
}

void WriteFitReportMat(OutputSet& outputs, const std::filesystem::path& path, const FitProblem& pb,
                       const FitResult& r, const std::string& command, MatFormat format) {
  const std::size_t n = r.names.size();
  std::vector<std::string> scale(n);
  Eigen::VectorXd lo(static_cast<Eigen::Index>(n)), hi(static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < n; ++j) {
    const FitParameter& p = pb.parameters[j];
    scale[j] = NameIn(kFitScaleNames, p.scale);
    lo[static_cast<Eigen::Index>(j)] = p.min;
    hi[static_cast<Eigen::Index>(j)] = p.max;
  }
  std::vector<std::string> experiment_names;
  std::vector<double> experiment_cost;
  for (std::size_t e = 0; e < pb.experiments.size(); ++e) {
    experiment_names.push_back(pb.experiments[e].name);
    experiment_cost.push_back(e < r.experiments.size() ? r.experiments[e].cost : std::nan(""));
  }
  const Eigen::VectorXd at_bound = Flags(r.at_bound), identifiable = Flags(r.identifiable);
  WriteMatFile(outputs, path, format, [&](MatWriter& w) {
    w.String("tcpfinger_version", kVersion);
    w.String("command", command);
    w.String("config", pb.source.string());
    w.String("fit_table", FitTableToml(pb));
    w.Strings("parameter_names", r.names);
    w.Strings("scale", scale);
    w.Vector("start", Span(r.start));
    w.Vector("value", Span(r.values));
    w.Vector("standard_error", Span(r.standard_errors));
    w.Vector("interval_lower", Span(r.lower));
    w.Vector("interval_upper", Span(r.upper));
    w.Vector("bound_min", Span(lo));
    w.Vector("bound_max", Span(hi));
    w.Vector("at_bound", Span(at_bound));
    w.Vector("identifiable", Span(identifiable));
    w.Vector("start_sensitivity", Span(r.start_sensitivity));
    w.Matrix("covariance", r.covariance);
    w.Matrix("correlation", r.correlation);
    w.Scalar("confidence", r.confidence);
    w.Scalar("quantile", r.quantile);
    w.Scalar("degrees_of_freedom", static_cast<double>(r.dof));
    w.Scalar("num_residuals", static_cast<double>(r.num_residuals));
    w.Scalar("initial_cost", r.initial_cost);
    w.Scalar("final_cost", r.final_cost);
    w.Scalar("residual_variance", r.residual_variance);
    w.Scalar("iterations", r.iterations);
    w.Scalar("converged", r.converged ? 1.0 : 0.0);
    w.Scalar("best_start", r.best_start);
    w.Scalar("condition_number", r.condition_number);
    w.Scalar("simulations", static_cast<double>(r.simulations));
    w.Scalar("seconds", r.seconds);
    w.String("termination", r.termination);
    w.Strings("warnings", r.warnings);
    w.Strings("experiment_names", experiment_names);
    w.Vector("experiment_cost", experiment_cost);
    w.String("report_json", FitReportJson(pb, r, command));
  });
}

void WriteRunTableMat(const std::filesystem::path& path, const RunTable& table, MatFormat format) {
  OutputSet outputs;
  WriteRunTableMat(outputs, path, table, format);
  outputs.Commit();
}

void WriteSensitivityMat(const std::filesystem::path& path,
                         const std::vector<SensitivityEntry>& entries, double percent,
                         MatFormat format) {
  OutputSet outputs;
  WriteSensitivityMat(outputs, path, entries, percent, format);
  outputs.Commit();
}

void WriteFitReportMat(const std::filesystem::path& path, const FitProblem& problem,
                       const FitResult& result, const std::string& command, MatFormat format) {
  OutputSet outputs;
  WriteFitReportMat(outputs, path, problem, result, command, format);
  outputs.Commit();
}

}  // namespace tcpfinger::analysis
