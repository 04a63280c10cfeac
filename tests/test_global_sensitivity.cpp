// `tcpfinger sensitivity` with method = "sobol" | "morris" against indices known in closed
// form. The muscle is the thermal model of examples/sensitivity.toml without the work coupling,
// heated by a constant power P from ambient: C T' = P - lambda (T - T_amb), so the hottest sample
// (the last, at t = duration) is
//     max_T = T_amb + P v(lambda),   v(lambda) = (1 - exp(-lambda t / C)) / lambda,
// whatever the finger does. For f = u(P) v(lambda) with independent inputs (uniform on their
// ranges) the variances are V_P = Var(u) E[v]^2, V_lambda = E[u]^2 Var(v), V_P,lambda = Var(u)
// Var(v), V = E[u^2] E[v^2] - E[u]^2 E[v]^2 (the moments of v by Gauss-Legendre quadrature
// here, not by sampling), and a finger spring cannot move max_T: its indices are 0. Morris on
// (P, spring) with lambda fixed: every elementary effect of P is (P_high - P_low) v(lambda), so
// mu = mu* = that, sigma = 0. Also: the outputs are the same bytes on 1 and 2 threads and
// through shards merged and read back with --from-runs, and the MAT-files hold the CSV's values.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/errors.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using testing::ReadFile;
using testing::RunCli;
using testing::TempDir;
using testing::WriteFile;

constexpr double kC = 0.055;                   // muscle.heat_capacity, J/K
constexpr double kDuration = 4.0;              // s
constexpr double kLambda0 = 0.02;              // muscle.heat_loss of the config, W/K
constexpr double kPLow = 0.2, kPHigh = 0.6;    // input.value range, W
constexpr double kLLow = 0.01, kLHigh = 0.04;  // muscle.heat_loss range, W/K

// the finger of examples/sensitivity.toml heated by P from t = 0 on, no work coupling
std::string Model() {
  return R"([finger]
lengths   = [0.045, 0.025, 0.020]
masses    = [0.006, 0.003, 0.002]
inertias  = [1.0e-6, 1.6e-7, 6.7e-8]
stiffness = [0.007, 0.008, 0.003]
damping   = [5e-4, 3e-4, 2e-4]

[initial]
equilibrium = true

[muscle]
model = "thermal"
heat_capacity = 0.055
heat_loss = 0.02
thermal_coefficient = 0.025
stiffness = 150.0
damping = 0.5
pretension = 0.5
work_coupling = false

[input]
quantity = "power"
type = "step"
value = 0.4
t0 = 0.0

[simulation]
duration = 4.0
output_dt = 0.1
)";
}

double V(double lambda) { return (1.0 - std::exp(-lambda * kDuration / kC)) / lambda; }

// E[g(lambda)] for lambda uniform on [kLLow, kLHigh]: 20-point Gauss-Legendre on 8 panels
template <class G>
double MeanOverLambda(G g) {
  // nodes and weights of 5-point Gauss-Legendre on [-1, 1]
  const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                       0.9061798459386640};
  const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                       0.2369268850561891, 0.2369268850561891};
  const int panels = 16;
  const double h = (kLHigh - kLLow) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = kLLow + (p + 0.5) * h;
    for (int k = 0; k < 5; ++k) sum += w[k] * 0.5 * h * g(mid + 0.5 * h * x[k]);
  }
  return sum / (kLHigh - kLLow);
}

struct Truth {
  double s_p, st_p, s_l, st_l;
};

Truth Exact() {
  const double eu = 0.5 * (kPLow + kPHigh);
  const double eu2 = (kPLow * kPLow + kPLow * kPHigh + kPHigh * kPHigh) / 3.0;
  const double ev = MeanOverLambda([](double l) { return V(l); });
  const double ev2 = MeanOverLambda([](double l) { return V(l) * V(l); });
  const double var_u = eu2 - eu * eu, var_v = ev2 - ev * ev;
  const double v = eu2 * ev2 - eu * eu * ev * ev;
  const double vp = var_u * ev * ev, vl = eu * eu * var_v, vpl = var_u * var_v;
  return {vp / v, (vp + vpl) / v, vl / v, (vl + vpl) / v};
}

// the rows of a CSV by "output/parameter": column name -> value
using Rows = std::map<std::string, std::map<std::string, double>>;
Rows ReadRows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) header.push_back(f);
  Rows rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<std::string> f;
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    EXPECT_EQ(f.size(), header.size()) << line;
    auto& r = rows[f[0] + "/" + f[2]];
    r["rank"] = std::stod(f[1]);
    for (std::size_t i = 3; i < f.size() && i < header.size(); ++i) r[header[i]] = std::stod(f[i]);
  }
  return rows;
}

const char* kSobol = R"(
[sensitivity]
method = "sobol"
parameters = ["input.value", "muscle.heat_loss", "finger.stiffness[0]"]
low  = [0.2, 0.01, 0.005]
high = [0.6, 0.04, 0.010]
samples = 256
seed = 3
outputs = ["max_T", "final_T"]
)";

TEST(GlobalSensitivity, SobolIndicesOfTheThermalModelMatchTheClosedForm) {
  const auto dir = TempDir("gsa_sobol");
  WriteFile(dir / "s.toml", Model() + kSobol);
  const auto r = RunCli("sensitivity s.toml --threads 2 -o s.csv --json s.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Truth t = Exact();
  // the closed form itself: P explains most, lambda much of the rest, a small interaction
  EXPECT_NEAR(t.s_p + t.s_l + (t.st_p - t.s_p), 1.0, 1e-12);
  EXPECT_GT(t.s_l, 0.2);
  EXPECT_GT(t.st_p - t.s_p, 0.005);
  const Rows rows = ReadRows(ReadFile(dir / "s.csv"));
  ASSERT_EQ(rows.size(), 6u);
  for (const std::string out : {"max_T", "final_T"}) {
    const auto& p = rows.at(out + "/input.value");
    const auto& l = rows.at(out + "/muscle.heat_loss");
    const auto& k = rows.at(out + "/finger.stiffness[0]");
    const std::pair<const std::map<std::string, double>*, std::pair<double, double>> cases[] = {
        {&p, {t.s_p, t.st_p}}, {&l, {t.s_l, t.st_l}}};
    for (const auto& [row, exact] : cases) {
      // inside the bootstrap interval, and close (N = 256 of a scrambled net)
      EXPECT_LE(row->at("S1_low"), exact.first) << out;
      EXPECT_GE(row->at("S1_high"), exact.first) << out;
      EXPECT_LE(row->at("ST_low"), exact.second) << out;
      EXPECT_GE(row->at("ST_high"), exact.second) << out;
      EXPECT_NEAR(row->at("S1"), exact.first, 0.03) << out;
      EXPECT_NEAR(row->at("ST"), exact.second, 0.03) << out;
    }
    // the spring cannot move the temperature (measured: ST 4e-29, S1 6e-16, the rounding of
    // the solver's steps), the interval neither
    EXPECT_LT(std::abs(k.at("ST")), 1e-9) << out;
    EXPECT_LT(std::abs(k.at("S1")), 1e-6) << out;
    EXPECT_LT(std::abs(k.at("ST_high")), 1e-9) << out;
    EXPECT_EQ(p.at("rank"), 1) << out;
    EXPECT_EQ(l.at("rank"), 2) << out;
    EXPECT_EQ(k.at("rank"), 3) << out;
    EXPECT_EQ(p.at("low"), kPLow);
    EXPECT_EQ(l.at("high"), kLHigh);
  }
  EXPECT_NE(r.out.find("Sobol indices"), std::string::npos) << r.out;
  const std::string json = ReadFile(dir / "s.json");
  EXPECT_NE(json.find("\"method\": \"sobol\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"runs\": 1280"), std::string::npos) << json;  // 256 (3 + 2)
}

TEST(GlobalSensitivity, SameBytesOnOneAndTwoThreadsAndThroughShards) {
  const auto dir = TempDir("gsa_determinism");
  std::string table = kSobol;
  table.replace(table.find("samples = 256"), 13, "samples = 32\nsecond_order = true");
  WriteFile(dir / "s.toml", Model() + table);
  auto r = RunCli(
      "sensitivity s.toml --threads 1 -o one.csv --json one.json --runs-output one_runs.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("sensitivity s.toml --threads 2 -o two.csv --json two.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "one.csv"), ReadFile(dir / "two.csv"));
  EXPECT_EQ(ReadFile(dir / "one.json"), ReadFile(dir / "two.json"));
  const std::string json = ReadFile(dir / "one.json");
  EXPECT_NE(json.find("\"second_order_indices\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"runs\": 256"), std::string::npos) << json;  // 32 (2 * 3 + 2)
  for (int k = 1; k <= 3; ++k) {
    r = RunCli(
        fmt::format("sensitivity s.toml --threads 2 --shard {}/3 --runs-output shard{}.csv", k, k),
        dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  r = RunCli("merge-shards -o runs.csv shard1.csv shard2.csv shard3.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "runs.csv"), ReadFile(dir / "one_runs.csv"));
  r = RunCli("sensitivity s.toml --from-runs runs.csv -o merged.csv --json merged.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir / "merged.csv"), ReadFile(dir / "one.csv"));
  EXPECT_EQ(ReadFile(dir / "merged.json"), ReadFile(dir / "one.json"));
  // the MAT-files hold the CSV's rows (read back with matio), in both formats
  const Rows csv = ReadRows(ReadFile(dir / "one.csv"));
  for (const std::string format : {"5", "7.3"}) {
    r = RunCli("sensitivity s.toml --from-runs runs.csv -o g.mat --mat-format " + format, dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    mat_t* m = Mat_Open((dir / "g.mat").c_str(), MAT_ACC_RDONLY);
    ASSERT_NE(m, nullptr) << format;
    auto vec = [&](const char* name) {
      std::vector<double> out;
      if (matvar_t* v = Mat_VarRead(m, name)) {
        if (v->class_type == MAT_C_DOUBLE) {
          const auto* d = static_cast<const double*>(v->data);
          out.assign(d, d + v->dims[0] * v->dims[1]);
        }
        Mat_VarFree(v);
      }
      return out;
    };
    const std::vector<double> st = vec("ST"), s1_low = vec("S1_low"), rank = vec("rank");
    const std::vector<double> s2 = vec("S2"), runs = vec("runs");
    Mat_Close(m);
    ASSERT_EQ(st.size(), 6u) << format;
    ASSERT_EQ(s1_low.size(), 6u) << format;
    EXPECT_EQ(s2.size(), 6u) << format;  // 3 pairs for each of 2 outputs
    ASSERT_EQ(runs.size(), 1u) << format;
    EXPECT_EQ(runs[0], 256);
    // rows in the CSV's order: max_T's three, then final_T's, each ranked
    std::size_t i = 0;
    for (const std::string out : {"max_T", "final_T"})
      for (const std::string p : {"input.value", "muscle.heat_loss", "finger.stiffness[0]"}) {
        const auto& row = csv.at(out + "/" + p);
        const auto k = static_cast<std::size_t>(row.at("rank")) - 1 + (out == "max_T" ? 0 : 3);
        EXPECT_EQ(st[k], row.at("ST")) << format << " " << out << " " << p;
        EXPECT_EQ(s1_low[k], row.at("S1_low")) << format << " " << out << " " << p;
        EXPECT_EQ(rank[k], row.at("rank")) << format;
        ++i;
      }
    EXPECT_EQ(i, 6u);
  }
  // another seed is another plan: its runs are not these
  r = RunCli("sensitivity s.toml --seed 4 --from-runs runs.csv -o other.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("different config or plan"), std::string::npos) << r.err;
  // and other numbers
  r = RunCli("sensitivity s.toml --seed 4 -o other.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(dir / "other.csv"), ReadFile(dir / "one.csv"));
}

TEST(GlobalSensitivity, MorrisEffectOfPowerIsItsRangeTimesTheClosedForm) {
  const auto dir = TempDir("gsa_morris");
  WriteFile(dir / "m.toml", Model() + R"(
[sensitivity]
method = "morris"
parameters = ["finger.stiffness[0]", "input.value"]
low  = [0.005, 0.2]
high = [0.010, 0.6]
trajectories = 10
levels = 4
seed = 5
outputs = ["max_T"]
)");
  const auto r = RunCli("sensitivity m.toml -o m.csv --json m.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Rows rows = ReadRows(ReadFile(dir / "m.csv"));
  const auto& p = rows.at("max_T/input.value");
  const auto& k = rows.at("max_T/finger.stiffness[0]");
  const double ee = (kPHigh - kPLow) * V(kLambda0);  // K per the range of P
  // measured: 1e-14 relative (the temperature is a linear ODE the solver integrates closely)
  EXPECT_NEAR(p.at("mu"), ee, 1e-6 * ee);
  EXPECT_NEAR(p.at("mu_star"), ee, 1e-6 * ee);
  EXPECT_NEAR(p.at("mu_star_low"), ee, 1e-6 * ee);
  EXPECT_NEAR(p.at("mu_star_high"), ee, 1e-6 * ee);
  EXPECT_LT(p.at("sigma"), 1e-6 * ee);
  EXPECT_LT(k.at("mu_star"), 1e-9 * ee);
  EXPECT_EQ(p.at("rank"), 1);
  EXPECT_NE(ReadFile(dir / "m.json").find("\"trajectories\": 10"), std::string::npos);
}

// an output that one run could not give has no indices (NaN, ranked in parameter order) and a
// warning naming the run; the other outputs keep theirs
TEST(GlobalSensitivity, AnOutputAFailedRunLacksIsNaNWithAWarning) {
  const auto dir = TempDir("gsa_failed_run");
  std::string table = kSobol;
  table.replace(table.find("samples = 256"), 13, "samples = 8");
  WriteFile(dir / "s.toml", Model() + table);
  const Config base = LoadConfig(dir / "s.toml");  // the model: [sensitivity] is read apart
  const analysis::SensitivitySpec spec = analysis::ReadSensitivitySpec(dir / "s.toml", base);
  analysis::ParallelOptions options;
  options.threads = 1;
  analysis::RunTable runs = analysis::RunSensitivityPlan(base, spec, options, "test");
  ASSERT_EQ(runs.rows(), 40u);  // 8 (3 + 2)
  const analysis::GlobalSensitivity whole = analysis::GlobalSensitivities(base, spec, runs);
  EXPECT_TRUE(whole.warnings.empty());
  runs.outcomes[17].values[1] = std::numeric_limits<double>::quiet_NaN();  // final_T of run 17
  const analysis::GlobalSensitivity g = analysis::GlobalSensitivities(base, spec, runs);
  ASSERT_EQ(g.warnings.size(), 1u);
  EXPECT_NE(g.warnings[0].find("final_T: no indices (NaN): run 17"), std::string::npos)
      << g.warnings[0];
  ASSERT_EQ(g.entries.size(), 6u);
  for (std::size_t i = 0; i < 3; ++i) {  // max_T as before
    EXPECT_EQ(g.entries[i].total.value, whole.entries[i].total.value);
    EXPECT_EQ(g.entries[i].parameter, whole.entries[i].parameter);
  }
  for (std::size_t i = 3; i < 6; ++i) {
    EXPECT_TRUE(std::isnan(g.entries[i].total.value));
    EXPECT_TRUE(std::isnan(g.entries[i].first.high));
    EXPECT_EQ(g.entries[i].parameter, spec.parameters[i - 3]);
    EXPECT_EQ(g.entries[i].rank, static_cast<int>(i - 2));
  }
  // the CSV writes them as nan, the JSON as null
  EXPECT_NE(analysis::GlobalSensitivityCsv(g).find("final_T,1,input.value,0.2,0.6,nan,nan"),
            std::string::npos);
  EXPECT_NE(analysis::GlobalSensitivityJson(g).find("\"ST\": null"), std::string::npos);
  // a row missing, or a run whose values are not this design's: not this plan
  analysis::RunTable short_table = runs;
  short_table.run.pop_back();
  short_table.parameters.pop_back();
  short_table.outcomes.pop_back();
  EXPECT_THROW(analysis::GlobalSensitivities(base, spec, short_table), InputError);
  analysis::RunTable moved = runs;
  moved.parameters[3][0] *= 1.0 + 1e-15;
  EXPECT_THROW(analysis::GlobalSensitivities(base, spec, moved), InputError);
}

}  // namespace
}  // namespace tcpfinger
