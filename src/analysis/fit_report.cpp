// Outputs of a fit: JSON report, residual CSV, fitted config, terminal summary.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "../io/json.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger::analysis {

namespace {

std::string JVec(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (int i = 0; i < v.size(); ++i) s += (i ? ", " : "") + JsonNumber(v[i]);
  return s + "]";
}

std::string JMat(const Eigen::MatrixXd& m, const std::string& indent) {
  std::string s = "[";
  for (int i = 0; i < m.rows(); ++i)
    s += (i ? ",\n" + indent + " " : "") + JVec(m.row(i).transpose());
  return s + "]";
}

const char* ScaleName(FitScale s) { return NameIn(kFitScaleNames, s); }

std::string Pct(double c) { return FormatNumber(100.0 * c); }

// enough significant digits to show a value's standard error (2 digits of it)
int Digits(double value, double se) {
  if (!(se > 0) || !std::isfinite(se) || value == 0) return 6;
  return std::clamp(static_cast<int>(std::ceil(std::log10(std::abs(value) / se))) + 2, 3, 17);
}

}  // namespace

std::string FitReportJson(const FitProblem& pb, const FitResult& r, const std::string& command) {
  std::ostringstream o;
  const int n = static_cast<int>(r.names.size());
  o << "{\n"
    << "  \"tcpfinger_version\": " << JsonString(kVersion) << ",\n"
    << "  \"command\": " << JsonString(command) << ",\n"
    << "  \"config\": " << JsonString(pb.source.string()) << ",\n"
    << "  \"fit_table\": " << JsonString(FitTableToml(pb)) << ",\n"
    << "  \"parameters\": [\n";
  for (int j = 0; j < n; ++j) {
    const auto& p = pb.parameters[static_cast<std::size_t>(j)];
    o << "    {\"name\": " << JsonString(p.name) << ", \"start\": " << JsonNumber(r.start[j])
      << ", \"value\": " << JsonNumber(r.values[j])
      << ", \"standard_error\": " << JsonNumber(r.standard_errors[j]) << ", \"interval\": ["
      << JsonNumber(r.lower[j]) << ", " << JsonNumber(r.upper[j]) << "]"
      << ", \"min\": " << JsonNumber(p.min) << ", \"max\": " << JsonNumber(p.max)
      << ", \"scale\": " << JsonString(ScaleName(p.scale))
      << ", \"at_bound\": " << (r.at_bound[static_cast<std::size_t>(j)] ? "true" : "false")
      << ", \"identifiable\": " << (r.identifiable[static_cast<std::size_t>(j)] ? "true" : "false")
      << ", \"start_sensitivity\": " << JsonNumber(r.start_sensitivity[j]) << "}"
      << (j + 1 < n ? "," : "") << "\n";
  }
  o << "  ],\n"
    << "  \"confidence\": " << JsonNumber(r.confidence) << ",\n"
    << "  \"interval_method\": \"value +- t quantile * standard error (Student t, dof = residuals "
       "- parameters); "
       "covariance s^2 (J^T J)^-1, s^2 = 2 cost / dof, J by central differences in the scaled "
       "parameters, "
       "mapped to the parameters by the delta method\",\n"
    << "  \"quantile\": " << JsonNumber(r.quantile) << ",\n"
    << "  \"degrees_of_freedom\": " << r.dof << ",\n"
    << "  \"covariance\": " << JMat(r.covariance, "  ") << ",\n"
    << "  \"correlation\": " << JMat(r.correlation, "  ") << ",\n"
    << "  \"condition_number\": " << JsonNumber(r.condition_number) << ",\n"
    << "  \"cost\": {\"initial\": " << JsonNumber(r.initial_cost)
    << ", \"final\": " << JsonNumber(r.final_cost)
    << ", \"definition\": \"1/2 sum (w (simulated - measured))^2, SI units and rad\"},\n"
    << "  \"residual_variance\": " << JsonNumber(r.residual_variance) << ",\n"
    << "  \"num_residuals\": " << r.num_residuals << ",\n"
    << "  \"iterations\": " << r.iterations << ",\n"
    << "  \"termination\": " << JsonString(r.termination) << ",\n"
    << "  \"converged\": " << (r.converged ? "true" : "false") << ",\n"
    << "  \"best_start\": " << r.best_start << ",\n"
    << "  \"starts\": [\n";
  for (std::size_t s = 0; s < r.starts.size(); ++s) {
    const auto& st = r.starts[s];
    o << "    {\"start\": " << JVec(st.start) << ", \"values\": " << JVec(st.values)
      << ", \"initial_cost\": " << JsonNumber(st.initial_cost)
      << ", \"final_cost\": " << JsonNumber(st.final_cost) << ", \"iterations\": " << st.iterations
      << ", \"termination\": " << JsonString(st.termination) << "}"
      << (s + 1 < r.starts.size() ? "," : "") << "\n";
  }
  o << "  ],\n  \"experiments\": [\n";
  for (std::size_t e = 0; e < pb.experiments.size(); ++e) {
    const auto& ex = pb.experiments[e];
    const auto& er = r.experiments[e];
    o << "    {\"name\": " << JsonString(ex.name) << ", \"file\": " << JsonString(ex.file)
      << ", \"samples\": " << ex.times.size() << ", \"cost\": " << JsonNumber(er.cost)
      << ", \"signals\": [";
    for (std::size_t s = 0; s < ex.signals.size(); ++s) {
      const auto& sg = ex.signals[s];
      o << (s ? ", " : "") << "{\"name\": " << JsonString(sg.name)
        << ", \"column\": " << JsonString(sg.column) << ", \"unit\": " << JsonString(sg.unit)
        << ", \"weight\": " << JsonNumber(sg.weight) << ", \"rmse\": " << JsonNumber(er.rmse[s])
        << ", \"r2\": " << JsonNumber(er.r2[s]) << "}";
    }
    o << "]}" << (e + 1 < pb.experiments.size() ? "," : "") << "\n";
  }
  o << "  ],\n"
    << "  \"derivatives\": " << JsonString(r.derivatives) << ",\n"
    << "  \"simulations\": " << r.simulations << ",\n"
    << "  \"sensitivity_runs\": " << r.sensitivity_runs << ",\n"
    << "  \"seconds\": " << JsonNumber(r.seconds) << ",\n"
    << "  \"warnings\": [";
  for (std::size_t i = 0; i < r.warnings.size(); ++i)
    o << (i ? ",\n    " : "\n    ") << JsonString(r.warnings[i]);
  o << (r.warnings.empty() ? "]\n" : "\n  ]\n") << "}\n";
  return o.str();
}

std::string FitResidualsCsv(const FitProblem& pb, const FitResult& r) {
  std::string out = "experiment,signal,unit,t,measured,simulated,residual\n";
  fmt::memory_buffer buf;
  for (std::size_t e = 0; e < pb.experiments.size(); ++e) {
    const auto& ex = pb.experiments[e];
    for (std::size_t s = 0; s < ex.signals.size(); ++s) {
      const auto& sg = ex.signals[s];
      const auto& sim = r.experiments[e].simulated[s];
      for (std::size_t k = 0; k < ex.times.size(); ++k) {
        const double meas = sg.measured[k] / sg.to_si, simv = sim[k] / sg.to_si;
        fmt::format_to(std::back_inserter(buf), "{},{},{},{},{},{},{}\n", ex.name, sg.name, sg.unit,
                       ex.times[k], meas, simv, simv - meas);
      }
    }
  }
  out.append(buf.data(), buf.size());
  return out;
}

std::string FittedConfigToml(const FitProblem& pb, const FitResult& r, const std::string& command) {
  // the first experiment's model with the fitted values, over its duration
  const FitExperiment& ex = pb.experiments.front();
  Config c = ex.config;
  for (std::size_t j = 0; j < r.names.size(); ++j)
    SetConfigValue(c, r.names[j], r.values[static_cast<Eigen::Index>(j)]);
  c.simulation.duration = ex.times.back();
  // sample like the experiment when it is sampled uniformly from 0
  const double dt = ex.times[1] - ex.times[0];
  bool uniform = std::abs(ex.times.front()) <= 1e-9 * dt;
  for (std::size_t k = 1; k < ex.times.size() && uniform; ++k)
    uniform = std::abs(ex.times[k] - static_cast<double>(k) * dt) <= 1e-6 * dt;
  if (uniform) c.simulation.output_dt = dt;
  if (c.simulation.output_dt > c.simulation.duration)
    c.simulation.output_dt = c.simulation.duration;

  std::ostringstream o;
  o << "# written by tcpfinger " << kVersion << ": parameters fitted by `tcpfinger fit`\n"
    << "# command: " << EscapeControl(command) << "\n"
    << "# source config: " << EscapeControl(pb.source.string()) << "\n"
    << "# experiments:";
  for (const auto& e : pb.experiments) o << " " << e.name << " (" << EscapeControl(e.file) << ")";
  o << "\n# this file runs the first experiment (" << ex.name << ") with the fitted values\n"
    << fmt::format("# cost 1/2 sum r^2: {:.6g} -> {:.6g} in {} iterations ({}), {} residuals\n",
                   r.initial_cost, r.final_cost, r.iterations,
                   r.converged ? "converged" : "NOT converged", r.num_residuals)
    << fmt::format("# fitted values +- standard error, {} % interval (Student t):\n",
                   Pct(r.confidence));
  for (std::size_t j = 0; j < r.names.size(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const int d = Digits(r.values[i], r.standard_errors[i]);
    o << fmt::format("#   {} = {} +- {:.3g}  [{:.{}g}, {:.{}g}]  (start {})\n", r.names[j],
                     FormatNumber(r.values[i]), r.standard_errors[i], r.lower[i], d, r.upper[i], d,
                     FormatNumber(r.start[i]));
  }
  for (const auto& w : r.warnings) o << "# warning: " << EscapeControl(w) << "\n";
  // the [fit] table it ran (comments: this file is a model, `simulate` runs it)
  o << "# the [fit] table it ran, as resolved:\n";
  const std::string table = FitTableToml(pb);
  for (std::size_t at = 0; at < table.size();) {
    const std::size_t end = std::min(table.find('\n', at), table.size());
    o << "#   " << EscapeControl(table.substr(at, end - at)) << "\n";
    at = end + 1;
  }
  o << "\n" << ToToml(c);
  return o.str();
}

std::string FitSummary(const FitProblem& pb, const FitResult& r) {
  std::ostringstream o;
  o << fmt::format("fit of {}: {} experiment{}, {} residuals, {} parameter{}, {} start{}\n",
                   pb.source.string(), pb.experiments.size(), pb.experiments.size() == 1 ? "" : "s",
                   r.num_residuals, r.names.size(), r.names.size() == 1 ? "" : "s", r.starts.size(),
                   r.starts.size() == 1 ? "" : "s");
  o << fmt::format("cost {:.6g} -> {:.6g} in {} iterations ({}); {} simulations{}, {:.2f} s\n",
                   r.initial_cost, r.final_cost, r.iterations, r.termination, r.simulations,
                   r.derivatives == "sensitivities"
                       ? fmt::format(" ({} with forward sensitivities)", r.sensitivity_runs)
                       : fmt::format(" (Jacobians by {} differences)", r.derivatives),
                   r.seconds);
  std::size_t w = 9;
  for (const auto& name : r.names) w = std::max(w, name.size());
  o << "\n"
    << fmt::format("{:<{}}  {:>12}  {:>12}  {:>10}  {:>26}\n", "parameter", w, "start", "fitted",
                   "std.error", fmt::format("{} % interval", Pct(r.confidence)));
  for (std::size_t j = 0; j < r.names.size(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    std::string flags;
    if (r.at_bound[j]) flags += " (at bound)";
    if (!r.identifiable[j]) flags += " (not identifiable)";
    const int d = Digits(r.values[i], r.standard_errors[i]);
    o << fmt::format("{:<{}}  {:>12.6g}  {:>12.{}g}  {:>10.3g}  [{:>11.{}g}, {:>11.{}g}]{}\n",
                     r.names[j], w, r.start[i], r.values[i], d, r.standard_errors[i], r.lower[i], d,
                     r.upper[i], d, flags);
  }
  o << "\n"
    << fmt::format("{:<16} {:<6} {:>8} {:>12} {:>10}\n", "experiment", "signal", "unit", "RMSE",
                   "R^2");
  for (std::size_t e = 0; e < pb.experiments.size(); ++e) {
    const auto& ex = pb.experiments[e];
    for (std::size_t s = 0; s < ex.signals.size(); ++s)
      o << fmt::format("{:<16} {:<6} {:>8} {:>12.4g} {:>10.6f}\n", ex.name, ex.signals[s].name,
                       ex.signals[s].unit, r.experiments[e].rmse[s], r.experiments[e].r2[s]);
  }
  if (r.names.size() > 1) {
    o << "\ncorrelations:\n";
    for (std::size_t i = 0; i < r.names.size(); ++i) {
      o << fmt::format("  {:<{}}", r.names[i], w);
      for (std::size_t j = 0; j <= i; ++j)
        o << fmt::format(" {:>6.3f}",
                         r.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
      o << "\n";
    }
  }
  return o.str();
}

}  // namespace tcpfinger::analysis
