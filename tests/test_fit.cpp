// tcpfinger fit (issue 4): identification of known parameters from synthetic experiments made
// by Simulate, with and without seeded noise; the coverage of the reported intervals over
// repeated seeds; shared parameters over several experiments; the zero-gradient guard; the
// warnings; bad [fit] tables through the CLI (exit 2, file and key named); an end-to-end run
// simulate -> CSV -> fit -> FITTED.toml -> simulate.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fit_support.hpp"
#include "tcpfinger/analysis/fit.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using analysis::FitProblem;
using analysis::FitResult;
using testing::Param;

// The force-input finger with equal damping on all joints (so that "finger.damping" is a
// single shared value), 1 s.
Config ForceTruth(double duration = 1.0) {
  Config c = testing::ForceConfig(duration);
  c.finger.damping = Eigen::Vector3d::Constant(3e-4);
  return c;
}

FitProblem OneExperiment(const Config& truth, const std::vector<std::string>& signals, double dt,
                         double sigma = 0.0, unsigned seed = 1) {
  FitProblem pb;
  pb.base = truth;
  pb.source = "test.toml";
  pb.experiments.push_back(testing::SyntheticExperiment(truth, signals, dt, sigma, seed));
  return pb;
}

double Rel(double a, double b) { return std::abs(a / b - 1.0); }

// kt1..kt3 and c_d from a noise-free force-input experiment: recovered to 1e-6 relative
// (the residual floor is the simulation error at rtol 1e-10).
TEST(Fit, RecoversStiffnessAndDampingNoiseFree) {
  const Config truth = ForceTruth();
  FitProblem pb = OneExperiment(truth, {"q1", "q2", "q3"}, 0.01);
  pb.parameters = {Param("finger.stiffness[0]", 0.013, 1e-4, 0.1),
                   Param("finger.stiffness[1]", 0.0045, 1e-4, 0.1),
                   Param("finger.stiffness[2]", 0.005, 1e-4, 0.1),
                   Param("finger.damping", 4.5e-4, 1e-6, 1e-2)};
  const FitResult r = analysis::Fit(pb);
  ASSERT_EQ(r.values.size(), 4);
  EXPECT_LT(Rel(r.values[0], truth.finger.stiffness[0]), 1e-6);
  EXPECT_LT(Rel(r.values[1], truth.finger.stiffness[1]), 1e-6);
  EXPECT_LT(Rel(r.values[2], truth.finger.stiffness[2]), 1e-6);
  EXPECT_LT(Rel(r.values[3], 3e-4), 1e-6);
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.initial_cost, 1e-4);
  EXPECT_LT(r.final_cost, 1e-14);
  EXPECT_EQ(r.num_residuals, 3 * 101);
  EXPECT_EQ(r.dof, 3 * 101 - 4);
  for (int j = 0; j < 4; ++j) {
    EXPECT_TRUE(r.identifiable[static_cast<std::size_t>(j)]);
    EXPECT_TRUE(std::isfinite(r.standard_errors[j]));
    EXPECT_GT(r.start_sensitivity[j], 0.0);
  }
  // the fitted config carries the values
  EXPECT_DOUBLE_EQ(r.fitted.finger.stiffness[1], r.values[1]);
  EXPECT_DOUBLE_EQ(r.fitted.finger.damping[2], r.values[3]);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

// The same with forward differences during the iterations and the bdf solver.
TEST(Fit, ForwardDifferencesAndBdfAlsoRecover) {
  Config truth = ForceTruth();
  truth.simulation.solver = Solver::kBdf;
  FitProblem pb = OneExperiment(truth, {"q1", "q2", "q3"}, 0.01);
  pb.options.forward_differences = true;
  pb.parameters = {Param("finger.stiffness[0]", 0.007, 1e-4, 0.1),
                   Param("finger.stiffness[2]", 0.003, 1e-4, 0.1)};
  const FitResult r = analysis::Fit(pb);
  // bdf at rtol 1e-10 against data made at rtol 1e-12: 1e-6 relative
  EXPECT_LT(Rel(r.values[0], truth.finger.stiffness[0]), 1e-6);
  EXPECT_LT(Rel(r.values[1], truth.finger.stiffness[2]), 1e-6);
}

// Several experiments with their own inputs share the parameters: two power levels, the
// muscle's heat loss and thermal coefficient and kt1 recovered; the fit reproduces both
// experiments, which differ by a factor 2 in power, only because each runs its own input.
TEST(Fit, SharesParametersOverExperimentsWithTheirOwnInputs) {
  FitProblem pb;
  pb.source = "test.toml";
  for (double w : {0.5, 1.0}) {
    const Config c = testing::PowerConfig(w, 2.0, 1.0);
    pb.experiments.push_back(testing::SyntheticExperiment(c, {"q1", "q2", "q3", "T"}, 0.02, 0.0, 1,
                                                          fmt::format("{}W", w)));
  }
  pb.base = pb.experiments[0].config;
  const Config& t = pb.base;
  pb.parameters = {Param("finger.stiffness[0]", 0.7 * t.finger.stiffness[0], 1e-4, 0.1),
                   Param("muscle.heat_loss", 1.3 * t.actuators[0].muscle.heat_loss, 1e-3, 0.1),
                   Param("muscle.thermal_coefficient",
                         0.8 * t.actuators[0].muscle.thermal_coefficient, 1e-3, 0.2)};
  // temperatures in deg C weigh 1e4 less than angles in rad
  for (auto& e : pb.experiments) e.signals[3].weight = 1e-2;
  const FitResult r = analysis::Fit(pb);
  EXPECT_LT(Rel(r.values[0], t.finger.stiffness[0]), 1e-6);
  EXPECT_LT(Rel(r.values[1], t.actuators[0].muscle.heat_loss), 1e-6);
  EXPECT_LT(Rel(r.values[2], t.actuators[0].muscle.thermal_coefficient), 1e-6);
  ASSERT_EQ(r.experiments.size(), 2u);
  for (const auto& er : r.experiments)
    for (double rmse : er.rmse) EXPECT_LT(rmse, 1e-7);
  // simulated = what the synthetic experiment holds at the truth
  EXPECT_NEAR(r.experiments[1].simulated[3].back(), pb.experiments[1].signals[3].measured.back(),
              1e-6);
  // the experiments' costs add up to the total
  EXPECT_NEAR(r.experiments[0].cost + r.experiments[1].cost, r.final_cost,
              1e-12 + 1e-9 * r.final_cost);
}

// With seeded Gaussian noise the truth lies inside the 95 % intervals at about the nominal rate:
// 40 seeds x 3 parameters = 120 trials, binomial sd 2.4 around 114; we require >= 85 % (102),
// and the spread of the estimates over the seeds matches the reported standard errors within
// a factor [0.7, 1.4] (the sample sd of 40 draws is within +-25 % at ~95 %).
TEST(Fit, IntervalsCoverTheTruthAtTheNominalRate) {
  const Config truth = ForceTruth();
  const double sigma = 0.005;  // rad
  const analysis::FitExperiment clean =
      testing::SyntheticExperiment(truth, {"q1", "q2", "q3"}, 0.01);
  const std::vector<double> kt = {truth.finger.stiffness[0], truth.finger.stiffness[1],
                                  truth.finger.stiffness[2]};
  const int seeds = 40;
  int inside = 0, trials = 0;
  std::vector<std::vector<double>> est(3);
  std::vector<double> mean_se(3, 0.0);
  for (int seed = 1; seed <= seeds; ++seed) {
    FitProblem pb;
    pb.base = truth;
    pb.source = "test.toml";
    analysis::FitExperiment e = clean;
    std::mt19937_64 rng(static_cast<unsigned long>(seed));
    std::normal_distribution<double> noise(0.0, sigma);
    for (auto& s : e.signals)
      for (double& v : s.measured) v += noise(rng);
    pb.experiments.push_back(e);
    pb.parameters = {Param("finger.stiffness[0]", 1.2 * kt[0], 1e-4, 0.1),
                     Param("finger.stiffness[1]", 0.8 * kt[1], 1e-4, 0.1),
                     Param("finger.stiffness[2]", 1.25 * kt[2], 1e-4, 0.1)};
    pb.options.threads = 1;  // many small fits: no parallel overhead
    const FitResult r = analysis::Fit(pb);
    for (int j = 0; j < 3; ++j) {
      ++trials;
      if (r.lower[j] <= kt[static_cast<std::size_t>(j)] &&
          kt[static_cast<std::size_t>(j)] <= r.upper[j])
        ++inside;
      est[static_cast<std::size_t>(j)].push_back(r.values[j]);
      mean_se[static_cast<std::size_t>(j)] += r.standard_errors[j] / seeds;
    }
    // s^2 estimates the noise variance
    EXPECT_NEAR(std::sqrt(r.residual_variance), sigma, 0.2 * sigma);
  }
  const double rate = static_cast<double>(inside) / trials;
  std::printf("coverage of the 95 %% intervals: %d / %d = %.3f\n", inside, trials, rate);
  EXPECT_GE(rate, 0.85);
  for (int j = 0; j < 3; ++j) {
    const auto& v = est[static_cast<std::size_t>(j)];
    double m = 0, ss = 0;
    for (double x : v) m += x / seeds;
    for (double x : v) ss += (x - m) * (x - m);
    const double sd = std::sqrt(ss / (seeds - 1));
    std::printf("kt%d: mean %.6g (truth %.6g), sd over seeds %.3g, mean reported se %.3g\n", j + 1,
                m, kt[static_cast<std::size_t>(j)], sd, mean_se[static_cast<std::size_t>(j)]);
    EXPECT_GT(sd / mean_se[static_cast<std::size_t>(j)], 0.7);
    EXPECT_LT(sd / mean_se[static_cast<std::size_t>(j)], 1.4);
    EXPECT_NEAR(m, kt[static_cast<std::size_t>(j)],
                3.0 * mean_se[static_cast<std::size_t>(j)]);  // unbiased
  }
}

// The guard: a parameter that does not enter the model (a muscle parameter with a force
// input) or only changes signals that are not measured is an error, not a 0-iteration fit.
TEST(Fit, ZeroGradientIsAnError) {
  {
    FitProblem pb = OneExperiment(ForceTruth(0.5), {"q1", "q2"}, 0.01);
    pb.parameters = {Param("finger.stiffness[0]", 0.01, 1e-4, 0.1),
                     Param("muscle.heat_loss", 0.016, 1e-3, 0.1)};
    try {
      analysis::Fit(pb);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("parameter 'muscle.heat_loss' does not change the simulated signals"),
                std::string::npos)
          << m;
      EXPECT_NE(m.find("q1, q2"), std::string::npos) << m;
    }
  }
  {
    // the temperature limit only raises a warning: it changes no signal
    FitProblem pb = OneExperiment(testing::PowerConfig(1.0, 0.5, 0.5), {"q1", "T"}, 0.01);
    pb.parameters = {Param("muscle.max_temperature", 150, 100, 200)};
    EXPECT_THROW(analysis::Fit(pb), InputError);
  }
  {
    // the distal stiffness moves q2 only through the coupling (gravity and inertia of link 3):
    // small but real, so it passes the guard
    FitProblem pb = OneExperiment(ForceTruth(0.5), {"q2"}, 0.01);
    pb.parameters = {Param("finger.stiffness[2]", 0.005, 1e-4, 0.1)};
    EXPECT_NO_THROW(analysis::Fit(pb));
  }
}

// Warnings: a parameter on its bound; parameters that enter only as a product (the tendon
// offset e and the torque fractions: tau = F e alpha) are not identifiable.
TEST(Fit, WarnsAboutBoundsAndNonIdentifiableParameters) {
  const Config truth = ForceTruth(0.5);
  {
    FitProblem pb = OneExperiment(truth, {"q1", "q2", "q3"}, 0.01);
    pb.parameters = {Param("finger.stiffness[0]", 0.005, 1e-4, 0.008)};  // truth 0.01 is outside
    const FitResult r = analysis::Fit(pb);
    EXPECT_DOUBLE_EQ(r.values[0], 0.008);
    EXPECT_TRUE(r.at_bound[0]);
    bool found = false;
    std::string all;
    for (const auto& w : r.warnings) {
      found |= w.find("'finger.stiffness[0]' = 0.008 sits on its upper bound") != std::string::npos;
      all += w + "\n";
    }
    EXPECT_TRUE(found) << all;
  }
  {
    FitProblem pb = OneExperiment(truth, {"q1", "q2", "q3"}, 0.01);
    pb.parameters = {Param("tendon.offset", 0.004, 1e-3, 1e-2),
                     Param("tendon.torque_fractions", 1.1, 0.1, 2.0)};
    const FitResult r = analysis::Fit(pb);
    EXPECT_FALSE(r.identifiable[0]);
    EXPECT_FALSE(r.identifiable[1]);
    EXPECT_TRUE(std::isinf(r.standard_errors[0]));
    EXPECT_GT(r.condition_number, 1e12);
    bool found = false;
    for (const auto& w : r.warnings) found |= w.find("not identifiable") != std::string::npos;
    EXPECT_TRUE(found);
    // the product is still fitted
    EXPECT_NEAR(r.values[0] * r.values[1], truth.actuators[0].tendon.offset,
                1e-6 * truth.actuators[0].tendon.offset);
  }
}

// Multistart: deterministic for a seed, the best start is kept, every start is reported.
TEST(Fit, MultistartIsDeterministic) {
  FitProblem pb = OneExperiment(ForceTruth(0.5), {"q1", "q2", "q3"}, 0.01);
  pb.parameters = {Param("finger.stiffness[0]", 0.02, 1e-3, 0.05),
                   Param("finger.stiffness[1]", 0.01, 1e-3, 0.05)};
  pb.options.starts = 3;
  pb.options.seed = 7;
  const FitResult a = analysis::Fit(pb), b = analysis::Fit(pb);
  ASSERT_EQ(a.starts.size(), 3u);
  for (int s = 0; s < 3; ++s)
    EXPECT_EQ(a.starts[static_cast<std::size_t>(s)].start,
              b.starts[static_cast<std::size_t>(s)].start);
  EXPECT_NE(a.starts[1].start, a.starts[2].start);
  for (std::size_t s = 1; s < 3; ++s)
    for (int j = 0; j < 2; ++j) {
      EXPECT_GE(a.starts[s].start[j], 1e-3);
      EXPECT_LE(a.starts[s].start[j], 0.05);
    }
  EXPECT_LT(Rel(a.values[0], 0.01), 1e-6);
  EXPECT_LT(Rel(a.values[1], 0.006), 1e-6);
  for (const auto& st : a.starts)
    EXPECT_GE(st.final_cost, a.starts[static_cast<std::size_t>(a.best_start)].final_cost);
}

// ---- the [fit] table and the CLI ------------------------------------------------------------

constexpr const char* kModel = R"(
[input]
quantity = "force"
type = "table"
points = [[0.0, 0.0], [0.3, 1.0], [0.6, 1.0], [0.7, 0.2]]
[simulation]
duration = 1.0
output_dt = 0.01
)";

// simulate kModel, write meas.csv with t, q1..q3 in degrees and F; returns the folder
std::filesystem::path MakeMeasurement(const std::string& name) {
  const auto dir = testing::TempDir(name);
  testing::WriteFile(dir / "truth.toml", kModel);
  const auto sim =
      testing::RunCli(fmt::format("simulate '{}' -o '{}'", (dir / "truth.toml").string(),
                                  (dir / "sim.csv").string()),
                      dir);
  EXPECT_EQ(sim.exit_code, 0) << sim.err;
  const CsvTable t = CsvTable::Read(dir / "sim.csv");
  const auto tt = t.Numbers("t"), q1 = t.Numbers("q1"), q2 = t.Numbers("q2"), q3 = t.Numbers("q3"),
             f = t.Numbers("F");
  std::string csv = "time,q1,q2,MCP_deg_is_not_here,q3,F\n";
  const double deg = 180.0 / std::numbers::pi;
  for (std::size_t k = 0; k < tt.size(); ++k)
    csv += fmt::format("{},{},{},0,{},{}\n", tt[k], q1[k] * deg, q2[k] * deg, q3[k] * deg, f[k]);
  testing::WriteFile(dir / "meas.csv", csv);
  return dir;
}

std::string FitConfig(const std::string& parameters, const std::string& experiment_extra = "",
                      const std::string& fit_extra = "") {
  return std::string(kModel) + "\n[fit]\n" + fit_extra + "parameters = [\n" + parameters + "]\n" +
         "[[fit.experiment]]\nfile = \"meas.csv\"\ntime_column = \"time\"\nangle_unit = \"deg\"\n" +
         (experiment_extra.empty() ? "signals = [\"q1\", \"q2\", \"q3\"]\n" : experiment_extra);
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

constexpr const char* kThreeKt =
    "  { name = \"finger.stiffness[0]\", start = 0.014, min = 1e-4, max = 0.1 },\n"
    "  { name = \"finger.stiffness[1]\", start = 0.004, min = 1e-4, max = 0.1 },\n"
    "  { name = \"finger.stiffness[2]\", start = 0.0055, min = 1e-4, max = 0.1 },\n";

TEST(FitConfig, ReadsTheTable) {
  const auto dir = MakeMeasurement("fit_parse");
  testing::WriteFile(
      dir / "fit.toml",
      FitConfig("  { name = \"finger.stiffness[0]\", min = 1e-4, max = 0.1 },\n"
                "  { name = \"finger.rest_angles[1]\", start = 0.0, min = -0.5, max = 0.5 },\n",
                "signals = [\"q1\", \"F\"]\ncolumns = { q1 = \"q1\" }\nweights = { F = 0.1 }\n"
                "input = { quantity = \"force\", type = \"csv\", file = \"meas.csv\", time_column "
                "= \"time\", value_column = \"F\" }\n"
                "set = { \"finger.damping[0]\" = 4e-4 }\n",
                "starts = 2\nseed = 3\nderivatives = \"forward\"\nweights = { q1 = 2.0 }\n"));
  const FitProblem pb = analysis::LoadFitProblem(dir / "fit.toml");
  ASSERT_EQ(pb.parameters.size(), 2u);
  EXPECT_DOUBLE_EQ(pb.parameters[0].start, 0.01);  // no start: the config's value
  EXPECT_EQ(pb.parameters[0].scale, analysis::FitScale::kLog);
  EXPECT_EQ(pb.parameters[1].scale, analysis::FitScale::kLinear);  // min <= 0
  EXPECT_EQ(pb.options.starts, 2);
  EXPECT_EQ(pb.options.seed, 3u);
  EXPECT_TRUE(pb.options.forward_differences);
  ASSERT_EQ(pb.experiments.size(), 1u);
  const auto& e = pb.experiments[0];
  EXPECT_EQ(e.name, "meas");
  EXPECT_EQ(e.times.size(), 101u);
  ASSERT_EQ(e.signals.size(), 2u);
  EXPECT_EQ(e.signals[0].unit, "deg");
  EXPECT_DOUBLE_EQ(e.signals[0].to_si, std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(e.signals[0].weight, 2.0);  // [fit] default
  EXPECT_DOUBLE_EQ(e.signals[1].weight, 0.1);  // the experiment's own
  EXPECT_EQ(e.signals[1].unit, "N");
  EXPECT_EQ(e.config.actuators[0].input.profile.kind, ProfileKind::kCsv);
  EXPECT_EQ(e.config.actuators[0].input.profile.points.size(), 101u);
  EXPECT_DOUBLE_EQ(e.config.finger.damping[0], 4e-4);
  // degrees converted: compare with the simulation's radians
  const CsvTable sim = CsvTable::Read(dir / "sim.csv");
  EXPECT_NEAR(e.signals[0].measured[50], sim.Numbers("q1")[50], 1e-12);
}

struct BadCase {
  const char* name;
  std::string config;
  std::vector<std::string> expect;  // substrings of the message (besides the file name)
};

TEST(FitCli, BadTablesExitTwoNamingFileAndKey) {
  const auto dir = MakeMeasurement("fit_bad");
  const std::vector<BadCase> cases = {
      {"unknown_path",
       FitConfig("  { name = \"finger.stifness[0]\", start = 0.01, min = 1e-4, max = 0.1 },\n"),
       {":12:", "fit.parameters[0].name", "unknown config path"}},
      {"index_out_of_range",
       FitConfig("  { name = \"finger.stiffness[3]\", start = 0.01, min = 1e-4, max = 0.1 },\n"),
       {"fit.parameters[0].name", "out of range"}},
      {"min_above_start",
       FitConfig("  { name = \"finger.stiffness[0]\", start = 0.01, min = 0.02, max = 0.1 },\n"),
       {"fit.parameters[0].min", "bound above the start"}},
      {"max_below_start",
       FitConfig("  { name = \"finger.stiffness[0]\", start = 0.01, min = 1e-4, max = 0.005 },\n"),
       {"fit.parameters[0].max", "bound below the start"}},
      {"missing_bound",
       FitConfig("  { name = \"finger.stiffness[0]\", start = 0.01, min = 1e-4 },\n"),
       {"fit.parameters[0].max", "missing required key"}},
      {"log_needs_positive_min",
       FitConfig("  { name = \"finger.rest_angles[0]\", start = 0.0, min = -1, max = 1, scale = "
                 "\"log\" },\n"),
       {"fit.parameters[0].min", "log"}},
      {"no_free_parameters", FitConfig(""), {"fit.parameters", "no free parameters"}},
      {"missing_column",
       FitConfig(kThreeKt, "signals = [\"q1\", \"q2\", \"q3\"]\ncolumns = { q2 = \"PIP\" }\n"),
       {"fit.experiment[0].columns.q2", "needs column 'PIP'", "meas.csv"}},
      {"missing_signal_column",
       FitConfig(kThreeKt, "signals = [\"q1\", \"dq2\"]\n"),
       {"fit.experiment[0].signals[1]", "needs column 'dq2'", "meas.csv"}},
      {"missing_time_column",
       Replace(FitConfig(kThreeKt), "time_column = \"time\"", "time_column = \"t\""),
       {"fit.experiment[0].time_column", "no time column 't'"}},
      {"missing_file",
       std::string(kModel) + "[fit]\nparameters = [\n" + kThreeKt +
           "]\n[[fit.experiment]]\nfile = \"nothing.csv\"\nsignals = [\"q1\"]\n",
       {"fit.experiment[0].file", "nothing.csv", "cannot open"}},
      {"name_with_comma",
       FitConfig(kThreeKt, "signals = [\"q1\"]\nname = \"a,b\"\n"),
       {"fit.experiment[0].name", "without commas, quotes or control characters", "\"a,b\""}},
      {"name_with_newline",
       FitConfig(kThreeKt, "signals = [\"q1\"]\nname = \"a\\nb\"\n"),
       {"fit.experiment[0].name", "without commas", "\"a\\nb\""}},
      {"unknown_signal",
       FitConfig(kThreeKt, "signals = [\"q4\"]\n"),
       {"fit.experiment[0].signals[0]", "unknown signal"}},
      {"temperature_without_muscle",
       FitConfig(kThreeKt, "signals = [\"T\"]\ncolumns = { T = \"F\" }\n"),
       {"fit.experiment[0]", "needs a muscle temperature"}},
      {"unknown_fit_key", FitConfig(kThreeKt, "", "strats = 3\n"), {"fit.strats", "unknown key"}},
      {"atol_huge",
       FitConfig(kThreeKt, "", "atol = 1e10\n"),
       {"fit.atol", "expected a number in (0, 1)"}},
      {"unknown_experiment_key",
       FitConfig(kThreeKt, "signals = [\"q1\"]\nangle_units = \"deg\"\n"),
       {"fit.experiment[0].angle_units", "unknown key"}},
      {"bad_input_table",
       FitConfig(kThreeKt,
                 "signals = [\"q1\"]\ninput = { quantity = \"force\", type = \"csv\", file = "
                 "\"meas.csv\", time_column = \"time\", value_column = \"G\" }\n"),
       {"fit.experiment[0].input", "no column 'G'"}},
      {"no_experiments",
       std::string(kModel) + "[fit]\nparameters = [\n" + kThreeKt + "]\n",
       {"fit.experiment", "missing"}},
      {"no_fit_table", kModel, {"missing [fit] table"}},
      {"parameter_twice",
       FitConfig("  { name = \"finger.damping\", min = 1e-6, max = 1e-2 },\n"
                 "  { name = \"finger.damping[1]\", min = 1e-6, max = 1e-2 },\n"),
       {"fit.parameters[1].name", "overlaps"}},
      {"zero_gradient",
       FitConfig("  { name = \"muscle.heat_loss\", min = 1e-3, max = 0.1 },\n"),
       {"fit.parameters", "'muscle.heat_loss' does not change the simulated signals"}},
  };
  for (const auto& c : cases) {
    const auto file = dir / (std::string(c.name) + ".toml");
    testing::WriteFile(file, c.config);
    const auto r = testing::RunCli(fmt::format("fit '{}'", file.string()), dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(file.string()), std::string::npos) << c.name << ": " << r.err;
    for (const auto& s : c.expect)
      EXPECT_NE(r.err.find(s), std::string::npos) << c.name << ": '" << s << "' not in: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": one line: " << r.err;
  }
}

// an experiment is simulated from t = 0 to its last sample: that duration is checked before any
// simulation (issue 11: a last sample at 1e300 s ran for 81 s), with the model's own checks that
// depend on it (here rk4's step count against simulation.max_steps) for that duration
TEST(FitCli, ExperimentDurationIsCheckedBeforeSimulating) {
  const auto dir = MakeMeasurement("fit_far");
  const std::string meas = testing::ReadFile(dir / "meas.csv");
  testing::WriteFile(dir / "far.csv", meas + "1e300,0,0,0,0,0\n");
  testing::WriteFile(dir / "long.csv", meas + "500,0,0,0,0,0\n");
  testing::WriteFile(dir / "far.toml", Replace(FitConfig(kThreeKt), "meas.csv", "far.csv"));
  auto r = testing::RunCli("fit far.toml", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("fit.experiment[0].file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(
                "far.csv:103: column 'time': expected the last sample at most 1e+06 s after t = 0"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::string rk4 =
      Replace(Replace(FitConfig(kThreeKt), "meas.csv", "long.csv"), "output_dt = 0.01\n",
              "output_dt = 0.01\nsolver = \"rk4\"\nstep = 1e-3\nmax_steps = 1e5\n");
  testing::WriteFile(dir / "rk4.toml", rk4);
  r = testing::RunCli("fit rk4.toml", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("long.csv: a run to its last sample (500 s) is invalid: simulation."),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("simulation.max_steps"), std::string::npos) << r.err;
  // the same model loads with the measurement that ends at 1 s (500 x fewer steps)
  testing::WriteFile(dir / "rk4_ok.toml", Replace(rk4, "long.csv", "meas.csv"));
  EXPECT_NO_THROW(analysis::LoadFitProblem(dir / "rk4_ok.toml"));
}

// simulate -> CSV (converted to degrees) -> fit from a perturbed start -> FITTED.toml that
// simulate runs and that reproduces the measurement; the report and the residual CSV.
TEST(FitCli, EndToEnd) {
  const auto dir = MakeMeasurement("fit_e2e");
  testing::WriteFile(dir / "fit.toml", FitConfig(kThreeKt));
  const auto fit =
      testing::RunCli(fmt::format("fit '{}' -o '{}' --report '{}' --residuals '{}'",
                                  (dir / "fit.toml").string(), (dir / "fitted.toml").string(),
                                  (dir / "fit.json").string(), (dir / "res.csv").string()),
                      dir);
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  EXPECT_NE(fit.out.find("finger.stiffness[0]"), std::string::npos) << fit.out;
  EXPECT_NE(fit.out.find("95 % interval"), std::string::npos) << fit.out;
  EXPECT_EQ(fit.err.find("\r"),
            std::string::npos);  // no progress lines when stderr is not a terminal

  const Config fitted = LoadConfig(dir / "fitted.toml");
  EXPECT_LT(Rel(fitted.finger.stiffness[0], 0.01), 1e-6);
  EXPECT_LT(Rel(fitted.finger.stiffness[1], 0.006), 1e-6);
  EXPECT_LT(Rel(fitted.finger.stiffness[2], 0.004), 1e-6);
  EXPECT_DOUBLE_EQ(fitted.simulation.duration, 1.0);
  EXPECT_NEAR(fitted.simulation.output_dt, 0.01, 1e-15);
  const std::string text = testing::ReadFile(dir / "fitted.toml");
  EXPECT_EQ(text.rfind("# written by tcpfinger", 0), 0u);
  EXPECT_NE(text.find("finger.stiffness[0] = "), std::string::npos);

  const auto sim =
      testing::RunCli(fmt::format("simulate '{}' -o '{}'", (dir / "fitted.toml").string(),
                                  (dir / "refit.csv").string()),
                      dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto a = CsvTable::Read(dir / "refit.csv").Numbers("q3"),
             b = CsvTable::Read(dir / "sim.csv").Numbers("q3");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-7);

  const std::string json = testing::ReadFile(dir / "fit.json");
  for (const char* key :
       {"\"standard_error\"", "\"interval\"", "\"correlation\"", "\"covariance\"", "\"initial\"",
        "\"final\"", "\"iterations\"", "\"warnings\": []", "\"converged\": true"})
    EXPECT_NE(json.find(key), std::string::npos) << key;

  const CsvTable res = CsvTable::Read(dir / "res.csv");
  EXPECT_EQ(res.columns(), (std::vector<std::string>{"experiment", "signal", "unit", "t",
                                                     "measured", "simulated", "residual"}));
  EXPECT_EQ(res.rows(), 3u * 101u);
  const auto resid = res.Numbers("residual");
  for (double v : resid) EXPECT_LT(std::abs(v), 1e-5);  // degrees
}

// fit --set changes the model before the [fit] table is read: a wrong damping the fit does not
// free leaves a residual (the fitted stiffnesses move to compensate); a bad --set is exit 2
// With [[actuator]] tables each actuator's F, T and P are signals of their own (F_<name>,
// T_<name>, P_<name>; plain F, T, P are the first actuator's): the extensor's heat loss from
// its own temperature and force, in the CSV that `simulate` writes (columns T_extensor,
// F_extensor), with the flexor's temperature as plain T; its exact Jacobian against central
// differences; unknown actuators in signals and weights are errors that list the signals.
constexpr const char* kPair = R"(
[finger]
model = "full"
[initial]
equilibrium = true
[[actuator]]
name = "flexor"
offset = 0.0045
[actuator.input]
quantity = "power"
type = "step"
value = 1.0
t0 = 0.0
t1 = 1.5
[actuator.muscle]
model = "thermal"
pretension = 0.5
[[actuator]]
name = "extensor"
moment_arms = [-0.003, -0.003, -0.003]
[actuator.input]
quantity = "power"
type = "step"
value = 1.0
t0 = 1.5
t1 = 3.0
[actuator.muscle]
model = "thermal"
pretension = 0.5
[simulation]
duration = 4.0
output_dt = 0.01
)";

TEST(FitCli, ActuatorSignals) {
  const auto dir = testing::TempDir("fit_actuators");
  testing::WriteFile(dir / "truth.toml", kPair);
  const auto sim =
      testing::RunCli(fmt::format("simulate '{}' -o '{}'", (dir / "truth.toml").string(),
                                  (dir / "sim.csv").string()),
                      dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const double truth =
      GetConfigValue(LoadConfig(dir / "truth.toml"), "actuator[1].muscle.heat_loss");
  auto fit_text = [&](const std::string& signals, const std::string& weights) {
    return std::string(kPair) +
           "[fit]\nparameters = [ { name = \"actuator[1].muscle.heat_loss\", start = " +
           FormatNumber(1.25 * truth) + ", min = 1e-3, max = 0.1 } ]\n" + weights +
           "[[fit.experiment]]\nfile = \"sim.csv\"\nsignals = " + signals + "\n";
  };
  testing::WriteFile(dir / "fit.toml",
                     fit_text("[\"q1\", \"T_extensor\", \"F_extensor\", \"T\"]\n"
                              "columns = { T = \"T_flexor\" }",  // the CSV's name for it
                              "weights = { T_extensor = 0.1, T = 0.1 }\n"));
  const FitProblem pb = analysis::LoadFitProblem(dir / "fit.toml");
  ASSERT_EQ(pb.experiments.size(), 1u);
  const auto& sg = pb.experiments[0].signals;
  ASSERT_EQ(sg.size(), 4u);
  EXPECT_EQ(sg[0].actuator, 0);
  EXPECT_EQ(sg[1].actuator, 1);
  EXPECT_EQ(sg[2].actuator, 1);
  EXPECT_EQ(sg[3].actuator, 0);  // plain T: the flexor's
  EXPECT_EQ(sg[3].column, "T_flexor");
  EXPECT_EQ(sg[1].unit, "deg C");
  EXPECT_EQ(sg[2].unit, "N");
  EXPECT_DOUBLE_EQ(sg[1].weight, 0.1);
  // the exact Jacobian (sensitivities) against central differences, column by column
  const Eigen::VectorXd at = Eigen::VectorXd::Constant(1, 1.25 * truth);
  const Eigen::MatrixXd js = analysis::FitJacobian(pb, at, true);
  const Eigen::MatrixXd jd = analysis::FitJacobian(pb, at, false);
  EXPECT_GT(js.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((js - jd).cwiseAbs().maxCoeff(), 1e-5 * jd.cwiseAbs().maxCoeff());
  // the fit ends on the truth (noise-free data from the same model)
  const FitResult r = analysis::Fit(pb);
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_LT(Rel(r.values[0], truth), 1e-5) << r.values[0] << " vs " << truth;
  // one [[actuator]] table: its columns are unsuffixed (T, F), and so are its signals
  {
    const std::string one = Replace(kPair, "[[actuator]]\nname = \"extensor\"", "[removed]");
    const std::string single =
        one.substr(0, one.find("[removed]")) + "[simulation]\nduration = 4.0\n";
    testing::WriteFile(dir / "single.toml", single);
    const auto s1 =
        testing::RunCli(fmt::format("simulate '{}' -o '{}'", (dir / "single.toml").string(),
                                    (dir / "single.csv").string()),
                        dir);
    ASSERT_EQ(s1.exit_code, 0) << s1.err;
    const std::string fit_single =
        single +
        "[fit]\nparameters = [ { name = \"actuator[0].muscle.heat_loss\", min = 1e-3, max = 0.1 } "
        "]\n"
        "[[fit.experiment]]\nfile = \"single.csv\"\nsignals = [\"q1\", \"T\", \"F\"]\n";
    testing::WriteFile(dir / "single_fit.toml", fit_single);
    const FitProblem ps = analysis::LoadFitProblem(dir / "single_fit.toml");
    ASSERT_EQ(ps.experiments[0].signals.size(), 3u);
    EXPECT_EQ(ps.experiments[0].signals[1].actuator, 0);
    testing::WriteFile(dir / "single_bad.toml",
                       Replace(fit_single, "\"T\", \"F\"", "\"T_flexor\""));
    EXPECT_THROW((void)analysis::LoadFitProblem(dir / "single_bad.toml"), InputError);
  }
  // an actuator the config does not have: exit code 2, the signals listed
  for (const auto& [signals, weights] : std::vector<std::pair<std::string, std::string>>{
           {"[\"F_nobody\"]", ""}, {"[\"q1\"]", "weights = { P_nobody = 1.0 }\n"}}) {
    testing::WriteFile(dir / "bad.toml", fit_text(signals, weights));
    const auto bad = testing::RunCli(
        fmt::format("fit '{}' -o '{}'", (dir / "bad.toml").string(), (dir / "out.toml").string()),
        dir);
    EXPECT_EQ(bad.exit_code, 2) << signals << weights;
    EXPECT_NE(bad.err.find("unknown signal"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("F_extensor, T_extensor, P_extensor"), std::string::npos) << bad.err;
  }
}

TEST(FitCli, SetOverridesTheModel) {
  const auto dir = MakeMeasurement("fit_set");
  testing::WriteFile(dir / "fit.toml", FitConfig(kThreeKt));
  auto r = testing::RunCli("fit fit.toml -o plain.toml -q", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = testing::RunCli("fit fit.toml -o damped.toml -q --set finger.damping[0]=2e-3", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Config plain = LoadConfig(dir / "plain.toml"), damped = LoadConfig(dir / "damped.toml");
  EXPECT_DOUBLE_EQ(damped.finger.damping[0], 2e-3);
  EXPECT_NE(plain.finger.damping[0], 2e-3);
  EXPECT_GT(Rel(damped.finger.stiffness[0], 0.01), 1e-6);  // off the truth: the model is wrong now
  EXPECT_EQ(r.err.find("has no effect"), std::string::npos) << r.err;
  // what the fit's simulations cannot see is a warning: the fit's own tolerances, a fitted
  // parameter's start, a value without effect in every experiment
  r = testing::RunCli(
      "fit fit.toml -q --set simulation.rtol=1e-6 --set finger.stiffness[0]=0.02 "
      "--set muscle.heat_loss=0.1",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: --set simulation.rtol=1e-6 has no effect: the fit's simulations "
                       "use [fit] rtol and atol"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(
                "warning: --set finger.stiffness[0]=0.02 has no effect: it is the fitted parameter "
                "finger.stiffness[0], which starts at 0.014"),
            std::string::npos)
      << r.err;
  EXPECT_NE(
      r.err.find(
          "warning: --set muscle.heat_loss=0.1 has no effect: the config has no muscle model"),
      std::string::npos)
      << r.err;
  r = testing::RunCli("fit fit.toml -q --set finger.damping[0]=-1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fit.toml (after --set): finger.damping[0]: expected a damping >= 0"),
            std::string::npos)
      << r.err;
  r = testing::RunCli("fit fit.toml -q --set finger.dampin=1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown config path"), std::string::npos) << r.err;
}

// the fit's step budget: 100 x the most steps an experiment takes at the start (at least 1e5);
// a start that cannot be simulated leaves the configs' own max_steps (budget 0)
TEST(Fit, StepBudgetIsAHundredTimesTheStartRun) {
  const auto dir = MakeMeasurement("fit_budget");
  testing::WriteFile(dir / "fit.toml", FitConfig(kThreeKt));
  analysis::FitProblem pb = analysis::LoadFitProblem(dir / "fit.toml");
  long most = 0;
  for (const auto& ex : pb.experiments) {
    Config c = ex.config;
    for (const auto& p : pb.parameters) SetConfigValue(c, p.name, p.start);
    long steps = 0;
    (void)analysis::SimulateExperiment(ex, c, pb.options, &steps);
    EXPECT_GT(steps, 100);
    most = std::max(most, steps);
  }
  EXPECT_EQ(analysis::FitStepBudget(pb), std::max(1e5, 100.0 * static_cast<double>(most)));
  for (auto& ex : pb.experiments) ex.config.simulation.max_steps = 100;  // the start run fails now
  EXPECT_EQ(analysis::FitStepBudget(pb), 0.0);
}

// The example of examples/fit/ runs and recovers its truth.
TEST(FitCli, Example) {
  const auto dir = testing::TempDir("fit_example");
  const std::string cfg = std::string(TCPFINGER_SOURCE_DIR) + "/examples/fit/fit_power.toml";
  const auto r =
      testing::RunCli(fmt::format("fit '{}' -o '{}' --report '{}'", cfg,
                                  (dir / "fitted.toml").string(), (dir / "fit.json").string()),
                      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // exact gradients by default: one sensitivity run per experiment and Jacobian
  EXPECT_NE(r.out.find("with forward sensitivities"), std::string::npos) << r.out;
  const std::string report = testing::ReadFile(dir / "fit.json");
  EXPECT_NE(report.find("\"derivatives\": \"sensitivities\""), std::string::npos);
  const auto at = report.find("\"sensitivity_runs\": ");
  ASSERT_NE(at, std::string::npos) << report;
  EXPECT_GE(std::stol(report.substr(at + 20)), 3) << "at least one run per experiment";
  const Config fitted = LoadConfig(dir / "fitted.toml");
  EXPECT_LT(Rel(fitted.finger.stiffness[0], 0.01), 1e-4);
  EXPECT_LT(Rel(fitted.actuators[0].muscle.heat_loss, 0.016), 1e-4);
}

}  // namespace
}  // namespace tcpfinger
