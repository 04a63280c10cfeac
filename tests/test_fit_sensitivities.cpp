// Forward sensitivities (integration/sensitivities.hpp) and the fit's exact gradients: against an
// analytic solution, against central differences of whole runs, and the fit with them against
// the fit with finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "../src/integration/sensitivities.hpp"
#include "fit_support.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "temp_dir.hpp"

namespace tcpfinger {
namespace {

double Rel(double a, double b) { return std::abs(a / b - 1.0); }

// One parameter p of `c` set by `set`: the systems at p (1 -+ rel) and the sensitivity of
// every sample, dx/dp, by SimulateSensitivities.
template <class Set>
std::vector<State> Sensitivity(const Config& c, Set set, double p, const std::vector<double>& times,
                               double rtol) {
  Config cp = c, cm = c;
  const double h = 1e-5 * p;
  set(cp, p + h);
  set(cm, p - h);
  const FingerSystem sys(c), sp(cp), sm(cm);
  SensitivityParameter par;
  par.plus = &sp;
  par.minus = &sm;
  par.up = par.down = h;
  par.s0 = (StartState(sp, cp) - StartState(sm, cm)) / par.span();
  SimulationOptions o = c.simulation;
  o.rtol = rtol;
  o.atol = 1e-3 * rtol;
  std::vector<State> out(times.size());
  SimulateSensitivities(
      sys, StartState(sys, c), std::span(&par, 1), o, times,
      [&](std::size_t k, double, const State&, std::span<const State> s) { out[k] = s[0]; });
  return out;
}

// The muscle's temperature with the finger held still, under a constant power P:
// T = T_a + P / lambda (1 - exp(-lambda t / C)), so dT/dlambda is known in closed form.
TEST(Sensitivities, TemperatureAgainstTheAnalyticDerivative) {
  Config c = testing::PowerConfig(1.0, 10.0, 100.0);
  c.simulation.isometric = true;
  const double lambda = c.actuators[0].muscle.heat_loss, C = c.actuators[0].muscle.heat_capacity,
               P = 1.0;
  const std::vector<double> times = OutputTimes(10.0, 0.5);
  const FingerSystem sys(c);
  const int iz = sys.actuator(0).base + 3;  // the thermal muscle's one state: its temperature
  const auto s = Sensitivity(
      c, [](Config& x, double v) { x.actuators[0].muscle.heat_loss = v; }, lambda, times, 1e-10);
  double worst = 0.0;
  for (std::size_t k = 1; k < times.size(); ++k) {
    const double t = times[k], e = std::exp(-lambda * t / C);
    const double exact = -P / (lambda * lambda) * (1.0 - e) + P / lambda * (t / C) * e;
    worst = std::max(worst, Rel(s[k][iz], exact));
  }
  EXPECT_LT(worst, 1e-7);
  // and the joints do not move: their sensitivities are zero
  for (const State& sk : s) EXPECT_EQ(sk.head<6>().norm(), 0.0);
}

// The whole finger under a force table: dq/dkt1 against central differences of whole runs at
// rtol 1e-12 (rosenbrock), over 3 s with the breakpoints of the table.
TEST(Sensitivities, JointAnglesAgainstDifferencesOfWholeRuns) {
  for (const bool paper : {false, true}) {
    Config c = testing::ForceConfig(3.0);
    c.finger.model = paper ? ModelKind::kPaper : ModelKind::kFull;
    const std::vector<double> times = OutputTimes(3.0, 0.01);
    const double kt = c.finger.stiffness[0];
    auto set = [](Config& x, double v) { x.finger.stiffness[0] = v; };
    const auto s = Sensitivity(c, set, kt, times, 1e-10);
    const double h = 1e-4 * kt;
    Config cp = c, cm = c;
    set(cp, kt + h);
    set(cm, kt - h);
    SimulationOptions o = c.simulation;
    o.rtol = 1e-12;
    o.atol = 1e-15;
    const FingerSystem sp(cp), sm(cm);
    const auto rp = Simulate(sp, StartState(sp, cp), o, times);
    const auto rm = Simulate(sm, StartState(sm, cm), o, times);
    double scale = 0.0, worst = 0.0;
    for (std::size_t k = 0; k < times.size(); ++k)
      for (int i = 0; i < 6; ++i) {
        const double fd = (rp.x[k][i] - rm.x[k][i]) / (2 * h);
        scale = std::max(scale, std::abs(fd));
        worst = std::max(worst, std::abs(s[k][i] - fd));
      }
    EXPECT_GT(scale, 1.0) << "kt1 must move the finger";
    EXPECT_LT(worst / scale, 1e-6) << (paper ? "paper" : "full") << " model";
  }
}

// The two forms, the block-structured Rosenbrock system (the default) and CVODES (bdf), are
// independent integrations of the same variational equations: they agree on the thermal finger
// (power on for 1.5 s of 3 s) for a finger and a muscle parameter.
TEST(Sensitivities, RosenbrockAndCvodesAgree) {
  Config c = testing::PowerConfig(1.0, 3.0, 1.5);
  const std::vector<double> times = OutputTimes(3.0, 0.01);
  auto kt2 = [](Config& x, double v) { x.finger.stiffness[1] = v; };
  auto lambda = [](Config& x, double v) { x.actuators[0].muscle.heat_loss = v; };
  for (int which = 0; which < 2; ++which) {
    std::vector<State> s[2];
    for (const Solver solver : {Solver::kRosenbrock, Solver::kBdf}) {
      c.simulation.solver = solver;
      s[solver == Solver::kBdf] =
          which == 0 ? Sensitivity(c, kt2, c.finger.stiffness[1], times, 1e-10)
                     : Sensitivity(c, lambda, c.actuators[0].muscle.heat_loss, times, 1e-10);
    }
    double scale = 0.0, worst = 0.0;
    for (std::size_t k = 0; k < times.size(); ++k)
      for (int i = 0; i < 6; ++i) {
        scale = std::max(scale, std::abs(s[1][k][i]));
        worst = std::max(worst, std::abs(s[0][k][i] - s[1][k][i]));
      }
    EXPECT_GT(scale, 0.1);
    EXPECT_LT(worst / scale, 1e-8) << (which == 0 ? "kt2" : "lambda");  // measured 2.4e-10
  }
}

TEST(Sensitivities, RefusesEventsAndControllers) {
  Config c = testing::ForceConfig(1.0);
  c.finger.joint_limits = {Eigen::Vector2d(-0.1, 1.0), Eigen::Vector2d(-0.1, 1.0),
                           Eigen::Vector2d(-0.1, 1.0)};
  const FingerSystem sys(c);
  EXPECT_NE(SensitivitiesUnsupported(sys).find("joint limits"), std::string::npos);
  SensitivityParameter par;
  par.plus = par.minus = &sys;
  par.up = 1.0;
  EXPECT_THROW(SimulateSensitivities(
                   sys, StartState(sys, c), std::span(&par, 1), c.simulation, OutputTimes(1.0, 0.1),
                   [](std::size_t, double, const State&, std::span<const State>) {}),
               InputError);
  EXPECT_EQ(SensitivitiesUnsupported(FingerSystem(testing::ForceConfig(1.0))), "");
}

// The fit's Jacobian by sensitivities against central differences (fd_step 1e-3 in z): the
// bundled example (q1..q3 in degrees, an equilibrium start) and a problem that measures the
// muscle's force, temperature and power too.
void ExpectJacobiansAgree(const analysis::FitProblem& pb, const Eigen::VectorXd& at, double tol) {
  const Eigen::MatrixXd js = analysis::FitJacobian(pb, at, true);
  const Eigen::MatrixXd jd = analysis::FitJacobian(pb, at, false);
  ASSERT_EQ(js.rows(), jd.rows());
  ASSERT_EQ(js.cols(), jd.cols());
  for (Eigen::Index j = 0; j < js.cols(); ++j) {
    const double scale = jd.col(j).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LT((js.col(j) - jd.col(j)).cwiseAbs().maxCoeff() / scale, tol)
        << "parameter " << pb.parameters[static_cast<std::size_t>(j)].name;
  }
}

TEST(FitSensitivities, ExampleJacobianAgreesWithCentralDifferences) {
  const auto pb =
      analysis::LoadFitProblem(std::string(TCPFINGER_SOURCE_DIR) + "/examples/fit/fit_power.toml");
  Eigen::VectorXd start(static_cast<Eigen::Index>(pb.parameters.size()));
  for (std::size_t j = 0; j < pb.parameters.size(); ++j)
    start[static_cast<Eigen::Index>(j)] = pb.parameters[j].start;
  ExpectJacobiansAgree(pb, start, 1e-6);
}

// (with noise of 1e-3 in every signal's SI unit, so that the residual variance is not rounding)
analysis::FitProblem MuscleSignalsProblem() {
  analysis::FitProblem pb;
  const Config truth = testing::PowerConfig(1.0, 4.0, 2.0);
  pb.experiments.push_back(
      testing::SyntheticExperiment(truth, {"q1", "dq2", "F", "T", "P"}, 0.01, 1e-3, 1, "muscle"));
  pb.base = truth;
  pb.parameters = {
      testing::Param("finger.stiffness[1]", 1.2 * truth.finger.stiffness[1], 1e-4, 0.1),
      testing::Param("muscle.heat_loss", 0.8 * truth.actuators[0].muscle.heat_loss, 1e-3, 0.1),
      testing::Param("muscle.stiffness", 1.1 * truth.actuators[0].muscle.stiffness, 1.0, 1e4),
      testing::Param("input.value", 1.1, 0.1, 10.0),
  };
  return pb;
}

TEST(FitSensitivities, ForceTemperatureAndPowerSignals) {
  const auto pb = MuscleSignalsProblem();
  Eigen::VectorXd start(4);
  for (int j = 0; j < 4; ++j) start[j] = pb.parameters[static_cast<std::size_t>(j)].start;
  ExpectJacobiansAgree(pb, start, 1e-6);
}

// The fit with sensitivities (the default) ends where the fit with central differences ends,
// with far fewer simulations; the result says which derivatives it used.
TEST(FitSensitivities, SameFitFewerSimulations) {
  const auto pb = MuscleSignalsProblem();
  const analysis::FitResult rs = analysis::Fit(pb);
  analysis::FitProblem pd = pb;
  pd.options.sensitivities = false;
  const analysis::FitResult rd = analysis::Fit(pd);
  EXPECT_EQ(rs.derivatives, "sensitivities");
  EXPECT_EQ(rd.derivatives, "central");
  ASSERT_TRUE(rs.converged) << rs.termination;
  for (Eigen::Index j = 0; j < rs.values.size(); ++j) {
    EXPECT_LT(Rel(rs.values[j], rd.values[j]), 1e-8) << j;
    EXPECT_LT(Rel(rs.standard_errors[j], rd.standard_errors[j]), 1e-3) << j;
  }
  EXPECT_GT(rs.sensitivity_runs, 0);
  EXPECT_EQ(rd.sensitivity_runs, 0);
  EXPECT_LT(rs.simulations * 2, rd.simulations);
}

// Where sensitivities do not apply (joint limits here), the fit says so and uses differences.
TEST(FitSensitivities, FallsBackToDifferencesWithAWarning) {
  analysis::FitProblem pb = MuscleSignalsProblem();
  for (auto& e : pb.experiments)
    e.config.finger.joint_limits = {Eigen::Vector2d(-1.0, 2.0), Eigen::Vector2d(-1.0, 2.0),
                                    Eigen::Vector2d(-1.0, 2.0)};
  pb.parameters.resize(1);
  pb.options.max_iterations = 2;
  const analysis::FitResult r = analysis::Fit(pb);
  EXPECT_EQ(r.derivatives, "central");
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("does not apply"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(r.sensitivity_runs, 0);
  EXPECT_THROW(analysis::FitJacobian(pb, Eigen::VectorXd::Constant(1, 0.01), true), InputError);
}

// A parameter that moves an input breakpoint (the end of the heating step) is not covered by the
// variational equations (the state's derivative jumps there): differences, with a warning.
TEST(FitSensitivities, ABreakpointParameterFallsBackToDifferences) {
  analysis::FitProblem pb = MuscleSignalsProblem();
  pb.parameters = {testing::Param("input.t1", 2.2, 1.0, 3.0)};
  pb.options.max_iterations = 2;
  const analysis::FitResult r = analysis::Fit(pb);
  EXPECT_EQ(r.derivatives, "central");
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("moves the input's breakpoints"), std::string::npos)
      << r.warnings[0];
}

// `tcpfinger sensitivity` with derivatives = "sensitivities": the exact local derivatives of the
// example's outputs (and of a temperature, a force and more metrics) against central differences
// at +/- 0.01 % (2P + 1 runs). On the example's outputs the dY/dp agree to 1.5e-7 to 1.7e-7
// relative (peak, final, rmse) and 1.1e-6 (t90, which interpolates between samples).
std::string ExampleSensitivityText() {
  std::ifstream in(std::string(TCPFINGER_SOURCE_DIR) + "/examples/sensitivity.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto at = text.find("outputs = [");
  text.replace(at, text.find('\n', at) - at,
               "outputs = [\"peak_q1\", \"peak_q3\", \"final_q1\", \"t90_q1\", \"rmse_q1\", "
               "\"nrmse_q1\", \"r2_q1\", \"max_T\", \"peak_F\", \"min_q2\", \"final_dq1\", "
               "\"tpeak_q1\"]");
  return text;
}

TEST(ExactSensitivity, AgreesWithSmallDifferences) {
  const std::filesystem::path src =
      std::string(TCPFINGER_SOURCE_DIR) + "/examples/sensitivity.toml";
  const Config base = LoadConfig(src);
  const std::string text = ExampleSensitivityText();
  analysis::SensitivitySpec fd = analysis::ParseSensitivitySpec(text, src, base);
  fd.percent = 0.01;
  analysis::SensitivitySpec ex = fd;
  ex.exact = true;
  analysis::ParallelOptions po;
  const auto table = analysis::RunSensitivityPlan(base, fd, po, "test");
  const auto d = analysis::Sensitivities(base, fd, table);
  const auto e = analysis::ExactSensitivities(base, ex);
  ASSERT_EQ(d.size(), e.size());
  // compared in S = (dY/Y)/(dp/p), against the largest |S| of the output: a parameter that
  // hardly moves an output (kt on the temperature) has a difference quotient of noise
  std::map<std::pair<std::string, std::string>, double> exact;
  std::map<std::string, double> largest;
  for (const auto& x : e) exact[{x.output, x.parameter}] = x.s;
  for (const auto& x : d)
    if (std::isfinite(x.s)) largest[x.output] = std::max(largest[x.output], std::abs(x.s));
  for (const auto& x : d) {
    const double v = exact.at({x.output, x.parameter});
    if (x.output == "tpeak_q1") {
      EXPECT_TRUE(std::isnan(v)) << "a sample time has no derivative";
      continue;
    }
    const double tol = x.output == "t90_q1" ? 1e-5 : 1e-6;
    EXPECT_LT(std::abs(v - x.s), tol * largest[x.output])
        << x.output << " / " << x.parameter << ": exact S " << v << ", differences " << x.s;
  }
}

// the command: one run, the text says so; no run table to shard or merge (exit 2)
TEST(ExactSensitivity, Command) {
  const auto dir = testing::TempDir("exact_sensitivity");
  std::string text = ExampleSensitivityText();
  const std::string rel = "\"fit/measured_1.0W.csv\"";
  text.replace(text.find(rel), rel.size(),
               "\"" + std::string(TCPFINGER_SOURCE_DIR) + "/examples/fit/measured_1.0W.csv\"");
  text.replace(text.find("percent = 5.0"), 13, "derivatives = \"sensitivities\"");
  std::ofstream(dir / "s.toml") << text;
  const auto ok = testing::RunCli("sensitivity s.toml -o s.csv --json s.json", dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("exact local derivatives"), std::string::npos) << ok.out;
  const auto shard = testing::RunCli("sensitivity s.toml --shard 1/2 --runs-output r.csv", dir);
  EXPECT_EQ(shard.exit_code, 2);
  EXPECT_NE(shard.err.find("derivatives = \"differences\""), std::string::npos) << shard.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "r.csv"));
}

TEST(ExactSensitivity, RefusesWhatItDoesNotCover) {
  const std::filesystem::path src =
      std::string(TCPFINGER_SOURCE_DIR) + "/examples/sensitivity.toml";
  Config base = LoadConfig(src);
  analysis::SensitivitySpec spec =
      analysis::ParseSensitivitySpec(ExampleSensitivityText(), src, base);
  spec.exact = true;
  analysis::SensitivitySpec tip = spec;
  tip.outputs = {"peak_q1", "peak_tip_x"};
  try {
    (void)analysis::ExactSensitivities(base, tip);
    ADD_FAILURE() << "tip_x has no exact derivative";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("sensitivity.outputs[1]"), std::string::npos)
        << err.what();
  }
  Config hot = base;  // the nominal run stops at the temperature limit: not the whole run
  hot.actuators[0].muscle.max_temperature = 40.0;
  hot.actuators[0].muscle.stop_at_max_temperature = true;
  try {
    (void)analysis::ExactSensitivities(hot, spec);
    ADD_FAILURE() << "the nominal run stops early";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("stopped early"), std::string::npos) << err.what();
  }
  base.finger.joint_limits = {Eigen::Vector2d(-1.0, 2.0), Eigen::Vector2d(-1.0, 2.0),
                              Eigen::Vector2d(-1.0, 2.0)};
  try {
    (void)analysis::ExactSensitivities(base, spec);
    ADD_FAILURE() << "joint limits are events";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("sensitivity.derivatives"), std::string::npos)
        << err.what();
  }
}

}  // namespace
}  // namespace tcpfinger
