// Several actuators ([[actuator]] tables, docs/actuators.md): the two config forms of one
// actuator give the same run bit for bit; symmetry, name swaps, the energy audit of each
// muscle, the exact Jacobian against central differences, solver agreement, value paths and
// bad tables.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <regex>
#include <string>

#include "tcpfinger/analysis/sensitivity.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/results/table.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

using ::testing::HasSubstr;

// one [[actuator]] table: name, routing line, input and muscle bodies
std::string Actuator(const std::string& name, const std::string& routing, const std::string& input,
                     const std::string& muscle = "") {
  std::string s =
      "[[actuator]]\nname = \"" + name + "\"\n" + routing + "\n[actuator.input]\n" + input + "\n";
  if (!muscle.empty()) s += "[actuator.muscle]\n" + muscle + "\n";
  return s;
}

const char* kFinger = R"([finger]
model = "full"
stiffness = [0.01, 0.006, 0.004]
damping = [5e-4, 3e-4, 2e-4]

[initial]
equilibrium = true

[simulation]
duration = 4.0
output_dt = 0.01
)";

const char* kHeat = "quantity = \"power\"\ntype = \"step\"\nvalue = 1.0\nt0 = 0.0\nt1 = 2.0";
const char* kThermal = "model = \"thermal\"\npretension = 0.5";

Config Parse(const std::string& text) { return ParseConfig(text, "actuators_test.toml"); }

Table RunOf(const Config& c) {
  const FingerSystem sys(c);
  return MakeTable(sys, Simulate(sys, c));
}

std::string Csv(const std::string& text) { return ToCsv(RunOf(Parse(text))); }

const Column& Col(const Table& t, const std::string& name) {
  const Column* c = t.Find(name);
  if (!c) throw std::runtime_error("no column " + name);
  return *c;
}

TEST(Actuators, OneActuatorTableIsTheSingleForm) {
  const std::string single = std::string(kFinger) +
                             "[tendon]\noffset = 0.0045\ntorque_fractions = [1.0, 0.8, 0.6]\n"
                             "[input]\n" +
                             kHeat + "\n[muscle]\n" + kThermal + "\n";
  const std::string table =
      std::string(kFinger) +
      Actuator("flexor", "offset = 0.0045\ntorque_fractions = [1.0, 0.8, 0.6]", kHeat, kThermal);
  const std::string a = Csv(single), b = Csv(table);
  EXPECT_EQ(a, b);  // bit-identical, unsuffixed columns
  EXPECT_THAT(a.substr(0, a.find('\n')), HasSubstr(",F,"));
  // moment_arms given as the same numbers: the same run
  const std::string arms =
      std::string(kFinger) +
      Actuator("flexor", "moment_arms = [0.0045, 0.0036, 0.0027]", kHeat, kThermal);
  const Table ta = RunOf(Parse(single)), tb = RunOf(Parse(arms));
  double worst = 0.0;
  for (std::size_t i = 0; i < ta.rows(); ++i)
    worst = std::max(worst, std::abs(Col(ta, "q3").values[i] - Col(tb, "q3").values[i]));
  EXPECT_LT(worst, 1e-12);  // e * fraction vs the rounded decimal: last-digit differences only
  // the run record of the table form reads back to the same run
  const Config c = Parse(table);
  EXPECT_EQ(ToCsv(RunOf(Parse(ToToml(c)))), b);
  EXPECT_THAT(ToToml(c), HasSubstr("[[actuator]]\nname = \"flexor\""));
}

TEST(Actuators, OpposedIdenticalMusclesHoldTheFingerWhereTheSpringsDo) {
  // no gravity, springs at rest at q = 0: equal muscles on opposite arms, heated alike
  std::string text = R"([finger]
model = "full"
gravity = [0.0, 0.0]

[initial]
q = [0.0, 0.0, 0.0]

[simulation]
duration = 4.0
output_dt = 0.01
)";
  text += Actuator("a", "moment_arms = [0.004, 0.003, 0.002]", kHeat, kThermal);
  text += Actuator("b", "moment_arms = [-0.004, -0.003, -0.002]", kHeat, kThermal);
  const Table t = RunOf(Parse(text));
  double worst = 0.0, peak_force = 0.0;
  for (const char* q : {"q1", "q2", "q3"})
    for (double v : Col(t, q).values) worst = std::max(worst, std::abs(v));
  for (double v : Col(t, "F_a").values) peak_force = std::max(peak_force, v);
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(peak_force, 0.8);  // the muscles did pull (0.5 N pretension + heat)
  for (std::size_t i = 0; i < t.rows(); ++i)
    EXPECT_NEAR(Col(t, "F_a").values[i], Col(t, "F_b").values[i], 1e-12);
}

TEST(Actuators, SwappingNamesSwapsOnlyTheColumnSuffixes) {
  const std::string flex = "offset = 0.0045", ext = "moment_arms = [-0.003, -0.003, -0.002]";
  const char* late = "quantity = \"power\"\ntype = \"step\"\nvalue = 0.8\nt0 = 2.0\nt1 = 3.0";
  const Table a = RunOf(Parse(std::string(kFinger) + Actuator("flexor", flex, kHeat, kThermal) +
                              Actuator("extensor", ext, late, kThermal)));
  const Table b = RunOf(Parse(std::string(kFinger) + Actuator("extensor", flex, kHeat, kThermal) +
                              Actuator("flexor", ext, late, kThermal)));
  ASSERT_EQ(a.columns.size(), b.columns.size());
  auto swapped = [](std::string n) {
    for (const auto& [from, to] : {std::pair{"_flexor", "_extensor"}, {"_extensor", "_flexor"}})
      if (n.size() > std::string(from).size() && n.ends_with(from))
        return n.substr(0, n.size() - std::string(from).size()) + to;
    return n;
  };
  int suffixed = 0;
  for (std::size_t i = 0; i < a.columns.size(); ++i) {
    const Column& ca = a.columns[i];
    const std::string other = swapped(ca.name);
    suffixed += other != ca.name;
    EXPECT_EQ(Col(b, other).values, ca.values) << ca.name;
    EXPECT_EQ(b.columns[i].name, other) << "column order";
  }
  EXPECT_EQ(suffixed, 2 * 9);  // F s slack T P E_elec E_loss E_stored W_active per actuator
}

TEST(Actuators, EveryMuscleBalancesItsEnergyAndTheFingerItsOwn) {
  const std::string text = std::string(kFinger) +
                           Actuator("flexor", "offset = 0.0045", kHeat, kThermal) +
                           Actuator("extensor", "moment_arms = [-0.003, -0.003, -0.003]",
                                    "quantity = \"voltage\"\ntype = \"step\"\nvalue = 4.0\n"
                                    "t0 = 1.0\nt1 = 3.0",
                                    "model = \"thermal\"\nresistance = 20.0\n"
                                    "resistance_tempco = 0.002\nwork_coupling = true");
  const Table t = RunOf(Parse(text));
  for (const std::string a : {"flexor", "extensor"}) {
    SCOPED_TRACE(a);
    const auto& e = Col(t, "E_elec_" + a).values;
    const auto& l = Col(t, "E_loss_" + a).values;
    const auto& s = Col(t, "E_stored_" + a).values;
    const auto& w = Col(t, "W_active_" + a).values;
    double worst = 0.0;
    for (std::size_t i = 0; i < t.rows(); ++i)
      worst = std::max(worst, std::abs(e[i] - (l[i] + s[i] + w[i])) / std::max(e.back(), 1e-12));
    EXPECT_GT(e.back(), 0.5);  // heated: about 2 J for the flexor, ~1.3 J for the extensor
    EXPECT_LT(worst, 1e-9);
  }
  // the finger: E_mech(t) - E_mech(0) = W_tendon - E_damp, with W_tendon summing both tendons
  const auto& m = Col(t, "E_mech").values;
  const auto& wt = Col(t, "W_tendon").values;
  const auto& d = Col(t, "E_damp").values;
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < t.rows(); ++i) {
    worst = std::max(worst, std::abs(m[i] - m[0] - (wt[i] - d[i])));
    scale = std::max(scale, std::abs(wt[i]));
  }
  EXPECT_GT(scale, 1e-5);
  EXPECT_LT(worst, 1e-9 * scale + 1e-15);
}

TEST(Actuators, JacobianMatchesCentralDifferences) {
  const std::string text =
      std::string(kFinger) + Actuator("mcp", "moment_arms = [0.0045, 0.0, 0.0]", kHeat, kThermal) +
      Actuator("pip", "moment_arms = [0.0, 0.004, -0.001]",
               "quantity = \"current\"\ntype = \"sine\"\noffset = 0.2\namplitude = 0.05\n"
               "frequency = 1.0",
               "model = \"thermal\"\nresistance = 20.0\nresistance_tempco = 0.003") +
      Actuator("dip", "moment_arms = [0.001, 0.001, 0.003]",
               "quantity = \"power\"\ntype = \"sine\"\noffset = 0.5\namplitude = 0.2\n"
               "frequency = 2.0",
               "model = \"transfer_function\"\nnumerator = [1.25]\ndenominator = [1.0, 3.0, 1.0]");
  const Config c = Parse(text);
  const FingerSystem sys(c);
  ASSERT_EQ(sys.num_actuators(), 3);
  const int n = sys.size();
  ASSERT_EQ(n, 8 + 4 + 4 + 5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0, worst_t = 0.0;
  int taut = 0, checked = 0, moving = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const double t = 0.2 + 0.1 * trial;
    const Piece piece = sys.SegmentPiece(t);
    State x = State::Zero();
    for (int i = 0; i < 3; ++i) {
      x[idx::kQ + i] = 0.8 * u(rng);
      x[idx::kQd + i] = 2.0 * u(rng);
    }
    x[sys.actuator(0).base + 3] = 60.0 + 30.0 * u(rng);
    x[sys.actuator(1).base + 3] = 60.0 + 30.0 * u(rng);
    for (int k = 0; k < 2; ++k) x[sys.actuator(2).base + 3 + k] = 0.3 * u(rng);
    State dx;
    Signals sig;
    sys.Derivative(t, x, piece, dx, &sig);
    bool near_kink = false;
    for (int a = 0; a < 3; ++a) {
      near_kink |= std::abs(sig.actuators[static_cast<std::size_t>(a)].force_raw) < 0.05;
      taut += sig.actuators[static_cast<std::size_t>(a)].force_raw > 0.0;
    }
    if (near_kink) continue;
    ++checked;
    StateMatrix J;
    State dfdt;
    sys.Jacobian(t, x, piece, J, dfdt);
    // df/dt through the inputs (sines on two actuators): the piece held, t moved
    {
      const double h = 1e-4;
      auto f = [&](double d) {
        State out;
        sys.Derivative(t + d, x, piece, out);
        return Eigen::VectorXd(out.head(n));
      };
      const Eigen::VectorXd num =
          (4.0 * (f(0.5 * h) - f(-0.5 * h)) / h - (f(h) - f(-h)) / (2.0 * h)) / 3.0;
      for (int i = 0; i < n; ++i)
        worst_t = std::max(worst_t, std::abs(dfdt[i] - num[i]) / std::max(1.0, std::abs(num[i])));
      moving += num.cwiseAbs().maxCoeff() > 1e-3;
    }
    for (int j = 0; j < n; ++j) {
      const double h = 1e-4 * std::max(1.0, std::abs(x[j]));
      auto f = [&](double d) {
        State xp = x, out;
        xp[j] += d;
        sys.Derivative(t, xp, piece, out);
        return Eigen::VectorXd(out.head(n));
      };
      const Eigen::VectorXd num =
          (4.0 * (f(0.5 * h) - f(-0.5 * h)) / h - (f(h) - f(-h)) / (2.0 * h)) / 3.0;
      for (int i = 0; i < n; ++i) {
        const double row = std::max(1.0, J.row(i).head(n).cwiseAbs().maxCoeff());
        worst = std::max(worst, std::abs(J(i, j) - num[i]) / row);
      }
    }
  }
  EXPECT_GE(checked, 10);
  EXPECT_EQ(moving, checked);  // the inputs do move: dfdt is tested
  EXPECT_LT(worst_t, 1e-7);
  EXPECT_GT(taut, 20);  // most tendons were taut: their coupling was tested
  EXPECT_LT(worst, 1e-7);
}

TEST(Actuators, SolversAgreeOnTheAntagonisticPair) {
  Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/antagonist_pair.toml");
  c.simulation.duration = 12.0;
  c.simulation.output_dt = 0.05;
  const Table ref = RunOf(c);
  for (Solver s : {Solver::kRk45, Solver::kBdf}) {
    Config o = c;
    o.simulation.solver = s;
    const Table t = RunOf(o);
    double worst = 0.0;
    for (const char* q : {"q1", "q2", "q3"})
      for (std::size_t i = 0; i < t.rows(); ++i)
        worst = std::max(worst, std::abs(Col(t, q).values[i] - Col(ref, q).values[i]));
    EXPECT_LT(worst, 1e-6) << static_cast<int>(s);
  }
}

TEST(Actuators, TheExtensorReturnsTheFingerFasterThanCooling) {
  const Config c = LoadConfig(std::string(TCPFINGER_SOURCE_DIR) + "/examples/antagonist_pair.toml");
  Config passive = c;
  passive.actuators[1].input.profile.value = 0.0;  // the extensor never heated
  // the time after the flexor is switched off (6 s) until q1 + q2 + q3 is back within 10 % of
  // its peak rise above the start
  auto back = [](const Table& t) {
    const auto& time = Col(t, "t").values;
    std::vector<double> sum(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i)
      sum[i] = Col(t, "q1").values[i] + Col(t, "q2").values[i] + Col(t, "q3").values[i];
    double peak = 0.0;
    for (double v : sum) peak = std::max(peak, v - sum[0]);
    for (std::size_t i = 0; i < t.rows(); ++i)
      if (time[i] > 6.0 && sum[i] - sum[0] < 0.1 * peak) return time[i] - 6.0;
    return std::numeric_limits<double>::infinity();
  };
  const double active = back(RunOf(c)), slow = back(RunOf(passive));
  EXPECT_LT(active, 0.6 * slow) << active << " s vs " << slow << " s";
}

TEST(Actuators, ValuePathsNameTheActuator) {
  Config c = Parse(std::string(kFinger) + Actuator("flexor", "offset = 0.0045", kHeat, kThermal) +
                   Actuator("extensor", "moment_arms = [-0.003, -0.003, -0.003]", kHeat, kThermal));
  SetConfigValue(c, "actuator[1].muscle.stiffness", 210.0);
  SetConfigValue(c, "actuator[1].moment_arms[2]", -0.002);
  SetConfigValue(c, "actuator[0].offset", 0.005);
  SetConfigValue(c, "actuator[1].input.value", 0.7);
  EXPECT_EQ(c.actuators[1].muscle.stiffness, 210.0);
  EXPECT_EQ(c.actuators[1].tendon.moment_arms[2], -0.002);
  EXPECT_EQ(c.actuators[0].tendon.offset, 0.005);
  EXPECT_EQ(GetConfigValue(c, "actuator[0].offset"), 0.005);
  EXPECT_EQ(GetConfigValue(c, "actuator[1].input.value"), 0.7);
  EXPECT_EQ(GetConfigValue(c, "actuator[0].muscle.heat_capacity"),
            c.actuators[0].muscle.heat_capacity);
  EXPECT_THROW(SetConfigValue(c, "actuator[2].muscle.stiffness", 1.0), InputError);
  // the --set warnings follow each actuator's own muscle and input
  EXPECT_FALSE(UnusedConfigValue(c, "actuator[1].muscle.heat_loss").has_value());
  const auto gain = UnusedConfigValue(c, "actuator[1].muscle.gain");
  ASSERT_TRUE(gain.has_value());
  EXPECT_THAT(*gain, HasSubstr("transfer"));
  EXPECT_TRUE(UnusedConfigValue(c, "actuator[0].input.frequency").has_value());  // a step
  try {
    SetConfigValue(c, "muscle.stiffness", 1.0);
    ADD_FAILURE() << "muscle.stiffness accepted in the [[actuator]] form";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("actuator[0].muscle.stiffness"));
  }
}

TEST(Actuators, BadTablesNameTheKey) {
  const std::string force = "quantity = \"force\"\ntype = \"constant\"\nvalue = 1.0";
  const std::string geo =
      "model = \"thermal\"\nparameters = \"geometry\"\nlength = 0.1\ncoil_diameter = 0.001\n"
      "turns = 50\nthermal_strain = 1e-3";
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"duplicate names",
       {Actuator("a", "offset = 0.004", force) + Actuator("a", "offset = 0.004", force),
        "actuator[1].name: duplicate actuator name \"a\""}},
      {"no routing", {Actuator("a", "", force), "actuator[0].moment_arms: missing required key"}},
      {"both routings",
       {Actuator("a", "offset = 0.004\nmoment_arms = [0.004, 0.0, 0.0]", force),
        "actuator[0].offset: expected moment_arms or offset with torque_fractions, not both"}},
      {"geometry without a dimension",
       {Actuator("a", "offset = 0.004", kHeat, geo),
        "actuator[0].muscle.fiber_diameter: missing required key"}},
      {"negative diameter",
       {Actuator("a", "offset = 0.004", kHeat, geo + "\nfiber_diameter = -4e-4"),
        "actuator[0].muscle.fiber_diameter: expected a positive"}},
      {"no input", {"[[actuator]]\nname = \"a\"\noffset = 0.004\n", "actuator[0].input: missing"}},
      {"bad name", {Actuator("2nd", "offset = 0.004", force), "actuator[0].name: expected"}},
      {"zero arms",
       {Actuator("a", "moment_arms = [0.0, 0.0, 0.0]", force), "actuator[0].moment_arms:"}},
      {"with [muscle]",
       {"[muscle]\nmodel = \"thermal\"\n" + Actuator("a", "offset = 0.004", force),
        "muscle: does not apply with [[actuator]] tables"}},
      {"muscle with a force input",
       {Actuator("a", "offset = 0.004", force, kThermal),
        "actuator[0].muscle.model: a muscle model needs input.quantity"}},
      {"voltage without resistance",
       {Actuator("a", "offset = 0.004", "quantity = \"voltage\"\ntype = \"constant\"\nvalue = 2",
                 kThermal),
        "actuator[0].muscle.resistance: missing required key"}},
      {"empty name",
       {Actuator("", "offset = 0.004", force) + Actuator("b", "offset = 0.004", force),
        "actuator[0].name: expected a letter"}},
      {"states do not fit",
       {Actuator("a", "offset = 0.004", kHeat,
                 "model = \"transfer_function\"\ndenominator = [1, 1, 1, 1, 1]\nnumerator = [1]") +
            Actuator("b", "offset = 0.004", kHeat,
                     "model = \"transfer_function\"\ndenominator = [1, 1, 1, 1, 1]\n"
                     "numerator = [1]") +
            Actuator("c", "offset = 0.004", kHeat, kThermal),
        "actuator[2].muscle: the actuators' states do not fit: up to this actuator they need 26"}},
      {"too many",
       {Actuator("a", "offset = 0.004", force) + Actuator("b", "offset = 0.004", force) +
            Actuator("c", "offset = 0.004", force) + Actuator("d", "offset = 0.004", force) +
            Actuator("e", "offset = 0.004", force),
        "expected at most 4 [[actuator]] tables"}},
  };
  for (const auto& [what, tc] : cases) {
    SCOPED_TRACE(what);
    try {
      Parse(std::string(kFinger) + tc.first);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("actuators_test.toml:"));
      EXPECT_THAT(e.what(), HasSubstr(tc.second));
    }
  }
}

TEST(Actuators, AViolationInALaterActuatorPointsAtItsTable) {
  // heat_loss_fan is missing from the second actuator's muscle: the error points at that table
  const std::string text =
      std::string(kFinger) + Actuator("a", "offset = 0.004", kHeat, kThermal) +
      Actuator("b", "offset = 0.004", std::string(kHeat) + "\nfan = [[0.0, 1.0]]", kThermal);
  try {
    Parse(text);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, HasSubstr("actuator[1].muscle.heat_loss_fan"));
    // the line of the second [actuator.muscle] table, not the first [[actuator]]
    const std::size_t second = text.find("[actuator.muscle]", text.find("name = \"b\""));
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(second), '\n');
    EXPECT_THAT(msg, HasSubstr(fmt::format("actuators_test.toml:{}:", line)));
  }
}

TEST(Actuators, ControlMetricsReadTheControlledActuatorsColumns) {
  const auto dir = testing::TempDir("actuators_metrics");
  std::string cfg =
      testing::ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/control_step.toml");
  cfg.replace(cfg.find("[tendon]"), 8, "[[actuator]]\nname = \"flexor\"");
  cfg.replace(cfg.find("[muscle]"), 8, "[actuator.muscle]");
  cfg.replace(cfg.find("duration = 20.0"), 15, "duration = 6.0");
  cfg +=
      "\n[[actuator]]\nname = \"extensor\"\nmoment_arms = [-0.003, -0.003, -0.003]\n"
      "[actuator.input]\nquantity = \"power\"\ntype = \"constant\"\nvalue = 0.2\n";
  testing::WriteFile(dir / "c.toml", cfg);
  ASSERT_EQ(testing::RunCli("simulate c.toml -o c.csv", dir).exit_code, 0);
  const auto run = testing::RunCli("metrics c.csv --json m.json", dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string json = testing::ReadFile(dir / "m.json");
  // the controlled (first) actuator's power, energy and temperature: numbers, not null
  for (const char* key : {"peak_power_W", "energy_J", "peak_temperature_degC"}) {
    std::smatch m;
    ASSERT_TRUE(
        std::regex_search(json, m, std::regex(std::string("\"") + key + "\": ([0-9.e+-]+)")))
        << key << ": " << json;
    EXPECT_GT(std::stod(m[1]), 0.1) << key;
  }
  // an actuator's input CSV is an input: -o cannot overwrite it
  testing::WriteFile(dir / "drive.csv", "t,P\n0,0.1\n10,0.3\n");
  std::string two =
      testing::ReadFile(std::string(TCPFINGER_SOURCE_DIR) + "/examples/antagonist_pair.toml");
  const auto at = two.find("type = \"step\"", two.find("name = \"extensor\""));
  two.replace(at, 13, "type = \"csv\"\nfile = \"drive.csv\"\nvalue_column = \"P\"");
  two.replace(two.find("value = 1.0 ", at), 12, "#");
  two.replace(two.find("t0 = 6.0", at), 8, "#");
  two.replace(two.find("t1 = 9.0", at), 8, "#");
  testing::WriteFile(dir / "two.toml", two);
  const auto o = testing::RunCli("simulate two.toml -o drive.csv", dir);
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_THAT(o.err, HasSubstr("drive.csv"));
  EXPECT_EQ(testing::ReadFile(dir / "drive.csv"), "t,P\n0,0.1\n10,0.3\n");
}

TEST(Actuators, SensitivityScalesEveryElementOfAnActuatorsArray) {
  const Config c =
      Parse(std::string(kFinger) + Actuator("flexor", "offset = 0.0045", kHeat, kThermal) +
            Actuator("extensor", "moment_arms = [-0.004, -0.003, -0.002]", kHeat, kThermal));
  analysis::SensitivitySpec spec;
  spec.parameters = {"actuator[1].moment_arms", "actuator[0].muscle.heat_loss"};
  spec.percent = 10.0;
  const Config up = analysis::SensitivityConfig(c, spec, 2);  // parameter 0, +10 %
  for (int j = 0; j < 3; ++j)
    EXPECT_DOUBLE_EQ(up.actuators[1].tendon.moment_arms[j],
                     1.1 * c.actuators[1].tendon.moment_arms[j]);
  const Config down = analysis::SensitivityConfig(c, spec, 3);  // parameter 1, -10 %
  EXPECT_DOUBLE_EQ(down.actuators[0].muscle.heat_loss, 0.9 * c.actuators[0].muscle.heat_loss);
  EXPECT_EQ(down.actuators[1].muscle.heat_loss, c.actuators[1].muscle.heat_loss);
}

TEST(Actuators, AControllerDrivesTheFirstActuator) {
  const std::string control = R"([controller]
type = "pid"
quantity = "power"
measure = "q1"
kp = 5.0
ki = 1.5
sample_time = 0.01
output_max = 1.5

[controller.reference]
type = "constant"
value = -0.2
)";
  // one [[actuator]] table with a controller: the same run as [tendon] and [muscle]
  const std::string single =
      std::string(kFinger) + control + "[tendon]\noffset = 0.0045\n[muscle]\n" + kThermal + "\n";
  const std::string one = std::string(kFinger) + control +
                          "[[actuator]]\nname = \"flexor\"\noffset = 0.0045\n"
                          "[actuator.muscle]\n" +
                          kThermal + "\n";
  EXPECT_EQ(Csv(single), Csv(one));
  // a second, open-loop actuator: the controller's output u is the first one's power
  const Table t = RunOf(
      Parse(one + Actuator("extensor", "moment_arms = [-0.003, -0.003, -0.003]", kHeat, kThermal)));
  const auto& u = Col(t, "u").values;
  const auto& p = Col(t, "P_flexor").values;
  const auto& pe = Col(t, "P_extensor").values;
  for (std::size_t i = 0; i < t.rows(); ++i) EXPECT_EQ(p[i], u[i]);
  EXPECT_EQ(pe[10], 1.0);  // the extensor's own step (1 W for 2 s)
  try {
    Parse(one + "[actuator.input]\nquantity = \"power\"\ntype = \"constant\"\nvalue = 1\n");
    ADD_FAILURE() << "an input for the controlled actuator accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("actuator[0].input: does not apply with a [controller]"));
  }
}

TEST(Actuators, CliMuscleListsEveryActuatorAndExportCarriesEach) {
  const auto dir = testing::TempDir("actuators_cli");
  const std::string ex = std::string(TCPFINGER_SOURCE_DIR) + "/examples/antagonist_pair.toml";
  const auto m = testing::RunCli("muscle '" + ex + "'", dir);
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_THAT(m.out, HasSubstr("actuator flexor (actuator[0])"));
  EXPECT_THAT(m.out, HasSubstr("actuator extensor (actuator[1])"));
  // export-mjcf: a tendon and a motor per actuator (test_mjcf_export.cpp runs it in MuJoCo)
  const auto x = testing::RunCli("export-mjcf '" + ex + "' -o finger.xml", dir);
  EXPECT_EQ(x.exit_code, 0) << x.err;
  const std::string xml = testing::ReadFile(dir / "finger.xml");
  EXPECT_THAT(xml, HasSubstr("<fixed name=\"tendon_flexor\""));
  EXPECT_THAT(xml, HasSubstr("<motor name=\"extensor\" tendon=\"tendon_extensor\""));
  // the run record lists each thermal muscle's lumped values and reruns to the same CSV
  const auto s = testing::RunCli("simulate '" + ex + "' -o pair.csv", dir);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string record = testing::ReadFile(dir / "pair.config.toml");
  EXPECT_THAT(record, HasSubstr("# actuator extensor's thermal muscle, its lumped values"));
  ASSERT_EQ(testing::RunCli("simulate pair.config.toml -o again.csv", dir).exit_code, 0);
  EXPECT_EQ(testing::ReadFile(dir / "again.csv"), testing::ReadFile(dir / "pair.csv"));
}

}  // namespace
}  // namespace tcpfinger
