// A thermal muscle described by its geometry (muscle.parameters = "geometry"): the derived
// lumped values against a hand calculation (the helix's length by summing chords, the spring
// stiffness by Castigliano's theorem on the twisted wire), the scaling laws, bit-identical runs
// of a geometry muscle and the same muscle as lumped values, tcpfinger muscle, and fit/--set
// reaching the geometry keys.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/model/muscle_geometry.hpp"
#include "tcpfinger/results/table.hpp"
#include "temp_dir.hpp"
#include "test_support.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// a 120 mm sewing-thread muscle: 0.42 mm fibre on a 1.2 mm coil, 0.5 mm pitch
MuscleParams BenchMuscle() {
  MuscleParams m;
  m.model = MuscleKind::kThermal;
  m.parameters = MuscleParameters::kGeometry;
  m.length = 0.12;
  m.fiber_diameter = 0.42e-3;
  m.coil_diameter = 1.2e-3;
  m.coil_pitch = 0.5e-3;
  m.shear_modulus = 1.2e9;
  m.heat_transfer_coefficient = 23.0;
  m.resistance_per_length = 300.0;
  m.thermal_strain = 1.5e-3;
  return m;
}

double Rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(MuscleGeometry, DerivedValuesMatchAHandCalculation) {
  const MuscleParams m = BenchMuscle();
  const DerivedMuscle d = CalcDerivedMuscle(m);
  // the coil: 240 turns of 0.5 mm
  const double N = 0.12 / 0.5e-3;
  EXPECT_LT(Rel(d.turns, N), 1e-15);
  // the fibre's centre line (R cos t, R sin t, p t / (2 pi)) for t in [0, 2 pi N], its length
  // from sums of chords
  const double R = m.coil_diameter / 2.0, p = m.coil_pitch;
  auto at = [&](double t) {
    return std::array<double, 3>{R * std::cos(t), R * std::sin(t), p * t / (2 * kPi)};
  };
  auto chords = [&](int n) {
    double sum = 0.0;
    auto prev = at(0.0);
    for (int i = 1; i <= n; ++i) {
      const auto cur = at(2 * kPi * N * i / n);
      sum += std::sqrt(std::pow(cur[0] - prev[0], 2) + std::pow(cur[1] - prev[1], 2) +
                       std::pow(cur[2] - prev[2], 2));
      prev = cur;
    }
    return sum;
  };
  // the chord sum's error is c h^2 + O(h^4): Richardson's extrapolation of n and 2n chords
  const double lf = (4.0 * chords(400000) - chords(200000)) / 3.0;
  EXPECT_LT(Rel(d.fiber_length, lf), 1e-10) << d.fiber_length << " vs " << lf;
  EXPECT_TRUE(d.fiber_length_from_coil);
  // heat: a cylinder of nylon, h over its lateral surface
  const double r = m.fiber_diameter / 2.0;
  const double volume = kPi * r * r * lf, surface = 2 * kPi * r * lf;
  EXPECT_LT(Rel(d.heat_capacity, 1127.0 * volume * 2000.0), 1e-9);
  EXPECT_LT(Rel(d.heat_loss, 23.0 * surface), 1e-9);
  EXPECT_LT(Rel(d.resistance, 300.0 * lf), 1e-9);
  // the time constant of a thin cylinder: rho c_p V / (h S) = rho c_p r / (2 h)
  EXPECT_LT(Rel(d.time_constant, 1127.0 * 2000.0 * r / (2 * 23.0)), 1e-12);
  // the coil as a spring by Castigliano: a load F twists the wire (length pi D N) by the torque
  // F D / 2, storing U = (F D / 2)^2 L_w / (2 G J), J = pi d^4 / 32; deflection dU/dF
  const double J = kPi * std::pow(m.fiber_diameter, 4) / 32.0, Lw = kPi * m.coil_diameter * N;
  const double compliance = std::pow(m.coil_diameter / 2.0, 2) * Lw / (m.shear_modulus * J);
  EXPECT_LT(Rel(d.stiffness, 1.0 / compliance), 1e-12);
  // the force law unloaded (F held at the pretension): heating by dT shortens the muscle by
  // c dT / k, which must be the free strain thermal_strain x length x dT
  const double dT = 80.0;
  EXPECT_LT(Rel(d.thermal_coefficient * dT / d.stiffness, m.thermal_strain * m.length * dT), 1e-14);
  // the numbers themselves, to the digits a reader checks by hand
  EXPECT_NEAR(d.fiber_length, 0.9127, 0.0001);  // 240 x sqrt(3.770^2 + 0.5^2) mm
  EXPECT_NEAR(d.time_constant, 10.29, 0.01);
}

TEST(MuscleGeometry, TurnsOrPitchAndAMeasuredFibreLength) {
  MuscleParams a = BenchMuscle();
  MuscleParams b = a;
  b.coil_pitch = kNotGiven;
  b.turns = 240.0;
  const DerivedMuscle da = CalcDerivedMuscle(a), db = CalcDerivedMuscle(b);
  EXPECT_LT(Rel(db.coil_pitch, 0.5e-3), 1e-15);
  EXPECT_LT(Rel(db.heat_capacity, da.heat_capacity), 1e-14);
  EXPECT_LT(Rel(db.stiffness, da.stiffness), 1e-14);
  // a measured precursor length replaces the helix's; k does not depend on it
  b.fiber_length = 1.0;
  const DerivedMuscle dc = CalcDerivedMuscle(b);
  EXPECT_FALSE(dc.fiber_length_from_coil);
  EXPECT_LT(Rel(dc.heat_capacity, da.heat_capacity / da.fiber_length), 1e-14);
  EXPECT_LT(Rel(dc.resistance, 300.0), 1e-15);
  EXPECT_EQ(dc.stiffness, db.stiffness);
}

// doubling the length (same pitch, so twice the turns) doubles C_th, lambda and R0, halves k
// and leaves the time constant unchanged; c = k L eps_T stays
TEST(MuscleGeometry, ScalingLaws) {
  const MuscleParams a = BenchMuscle();
  MuscleParams b = a;
  b.length = 2 * a.length;
  const DerivedMuscle da = CalcDerivedMuscle(a), db = CalcDerivedMuscle(b);
  EXPECT_LT(Rel(db.heat_capacity, 2 * da.heat_capacity), 1e-14);
  EXPECT_LT(Rel(db.heat_loss, 2 * da.heat_loss), 1e-14);
  EXPECT_LT(Rel(db.resistance, 2 * da.resistance), 1e-14);
  EXPECT_LT(Rel(db.stiffness, da.stiffness / 2), 1e-14);
  EXPECT_LT(Rel(db.time_constant, da.time_constant), 1e-14);
  EXPECT_LT(Rel(db.thermal_coefficient, da.thermal_coefficient), 1e-14);
  // and the time constant depends on neither the coil nor the length: rho c_p d / (4 h)
  MuscleParams c = a;
  c.coil_diameter = 2.5e-3;
  c.length = 0.05;
  EXPECT_LT(Rel(CalcDerivedMuscle(c).time_constant, da.time_constant), 1e-14);
}

Config GeometryRun(Quantity q) {
  Config c = testing::ReferenceConfig(3.0);
  c.actuators[0].input.quantity = q;
  c.actuators[0].input.profile.kind = ProfileKind::kStep;
  c.actuators[0].input.profile.value = q == Quantity::kVoltage ? 12.0 : 1.0;
  c.actuators[0].input.profile.t0 = 0.0;
  c.actuators[0].input.profile.t1 = 1.5;
  c.actuators[0].muscle = BenchMuscle();
  c.actuators[0].muscle.resistance_tempco = 2e-3;
  c.simulation.output_dt = 0.01;
  return c;
}

// the model runs on the lumped values: a geometry muscle and the same muscle given by
// LumpedMuscle's values give the same states, bit for bit, for power and voltage inputs
TEST(MuscleGeometry, GeometryAndItsLumpedValuesRunBitIdentically) {
  for (int k = 0; k < 3; ++k) {
    const Quantity q = k == 0 ? Quantity::kPower : Quantity::kVoltage;
    Config geo = GeometryRun(q);
    if (k == 2)
      geo.actuators[0].muscle.convection = Convection::kNatural;  // eps sigma A derived as well
    Config lumped = geo;
    lumped.actuators[0].muscle = LumpedMuscle(geo.actuators[0].muscle);
    ASSERT_EQ(lumped.actuators[0].muscle.parameters, MuscleParameters::kLumped);
    ValidateConfig(geo, "geometry");
    ValidateConfig(lumped, "lumped");
    const FingerSystem sg(geo), sl(lumped);
    const SimulationResult rg = Simulate(sg, geo), rl = Simulate(sl, lumped);
    ASSERT_EQ(rg.t.size(), rl.t.size());
    for (std::size_t i = 0; i < rg.t.size(); ++i)
      ASSERT_TRUE((rg.x[i].array() == rl.x[i].array()).all()) << "t = " << rg.t[i];
    // and the muscle heated by a few kelvin (tau = 10 s, a 1.5 s pulse)
    double peak = 0.0;
    for (const State& x : rg.x)
      peak = std::max(peak, x[idx::kMuscle] - geo.actuators[0].muscle.ambient_temperature);
    EXPECT_GT(peak, 2.0);
  }
}

// through the CLI: the geometry config and a config with the derived lumped values (written by
// the record's own writer, shortest round-trip numbers) give byte-identical CSVs; tcpfinger
// muscle prints the derived values, and the run record lists them
TEST(MuscleGeometry, CliRunsAndPrintsTheDerivedValues) {
  const fs::path dir = testing::TempDir("muscle_geometry_cli");
  const Config geo = GeometryRun(Quantity::kVoltage);
  Config lumped = geo;
  lumped.actuators[0].muscle = LumpedMuscle(geo.actuators[0].muscle);
  testing::WriteFile(dir / "geo.toml", ToToml(geo));
  testing::WriteFile(dir / "lumped.toml", ToToml(lumped));
  const std::string geo_text = testing::ReadFile(dir / "geo.toml");
  EXPECT_NE(geo_text.find("parameters = \"geometry\""), std::string::npos) << geo_text;
  EXPECT_EQ(geo_text.find("heat_capacity"), std::string::npos) << geo_text;
  EXPECT_EQ(testing::ReadFile(dir / "lumped.toml").find("parameters"), std::string::npos);
  auto r = testing::RunCli("simulate geo.toml -o geo.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = testing::RunCli("simulate lumped.toml -o lumped.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = testing::ReadFile(dir / "geo.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv, testing::ReadFile(dir / "lumped.csv"));
  const DerivedMuscle d = CalcDerivedMuscle(geo.actuators[0].muscle);
  r = testing::RunCli("muscle geo.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const std::string& want :
       {std::string("derived from its geometry"), FormatNumber(d.time_constant),
        FormatNumber(d.heat_capacity), FormatNumber(d.stiffness), FormatNumber(d.resistance),
        std::string("G d^4 / (8 D^3 N)")})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << " not in:\n" << r.out;
  const std::string record = testing::ReadFile(dir / "geo.config.toml");
  EXPECT_NE(record.find("#   heat capacity C_th"), std::string::npos) << record;
  EXPECT_NE(record.find(FormatNumber(d.heat_loss)), std::string::npos) << record;
  // a lumped muscle is printed as given
  r = testing::RunCli("muscle lumped.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("as given"), std::string::npos) << r.out;
  // no thermal muscle: exit 2 naming the file and the key
  testing::WriteFile(dir / "fis.toml", testing::ReferenceToml("0.1"));
  r = testing::RunCli("muscle fis.toml", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fis.toml: muscle.model"), std::string::npos) << r.err;
}

// every numeric geometry key is a --set and fit parameter; a lumped key is refused for a
// geometry muscle (it is derived)
TEST(MuscleGeometry, GeometryKeysAreParameters) {
  Config c = GeometryRun(Quantity::kPower);
  const double lambda = CalcDerivedMuscle(c.actuators[0].muscle).heat_loss;
  SetConfigValue(c, "muscle.heat_transfer_coefficient", 46.0);
  EXPECT_EQ(GetConfigValue(c, "muscle.heat_transfer_coefficient"), 46.0);
  EXPECT_LT(Rel(CalcDerivedMuscle(c.actuators[0].muscle).heat_loss, 2 * lambda), 1e-14);
  SetConfigValue(c, "muscle.thermal_strain", 2e-3);
  EXPECT_EQ(c.actuators[0].muscle.thermal_strain, 2e-3);
  const fs::path dir = testing::TempDir("muscle_geometry_set");
  testing::WriteFile(dir / "geo.toml", ToToml(c));
  // a lumped key has no effect on a geometry muscle: a warning that says so, the same run
  auto r = testing::RunCli("simulate geo.toml -o a.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = testing::RunCli("simulate geo.toml -o b.csv --set muscle.heat_loss=0.02", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("muscle.heat_loss"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("derives it"), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadFile(dir / "a.csv"), testing::ReadFile(dir / "b.csv"));
  // a geometry key changes the run
  r = testing::RunCli("simulate geo.toml -o c.csv --set muscle.shear_modulus=2e9", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(testing::ReadFile(dir / "a.csv"), testing::ReadFile(dir / "c.csv"));
}

// a measured free-strain curve (thermal_strain = [[T, strain], ...]): the force law's thermal
// term k L (strain(T) - strain(T_amb)), piecewise linear
double MaxAngleGap(const SimulationResult& a, const SimulationResult& b) {
  double gap = 0.0;
  EXPECT_EQ(a.t.size(), b.t.size());
  for (std::size_t i = 0; i < std::min(a.t.size(), b.t.size()); ++i)
    gap = std::max(gap,
                   (a.x[i].segment<3>(idx::kQ) - b.x[i].segment<3>(idx::kQ)).cwiseAbs().maxCoeff());
  return gap;
}

// a straight table through eps_T (T - T_amb) is the constant eps_T: the same run to round-off,
// the same derived secant
TEST(MuscleGeometry, AStraightStrainTableIsTheConstantStrain) {
  const Config lin = GeometryRun(Quantity::kPower);
  Config tab = lin;
  const double eps = lin.actuators[0].muscle.thermal_strain,
               ta = lin.actuators[0].muscle.ambient_temperature;
  tab.actuators[0].muscle.thermal_strain = kNotGiven;
  tab.actuators[0].muscle.thermal_strain_table = {
      {ta - 20.0, -20.0 * eps}, {ta + 80.0, 80.0 * eps}, {ta + 300.0, 300.0 * eps}};
  ValidateConfig(tab, "table");
  const DerivedMuscle dl = CalcDerivedMuscle(lin.actuators[0].muscle),
                      dt = CalcDerivedMuscle(tab.actuators[0].muscle);
  EXPECT_LT(Rel(dt.thermal_coefficient, dl.thermal_coefficient), 1e-13);
  ASSERT_EQ(dt.thermal_force.size(), 3u);
  EXPECT_LT(Rel(dt.thermal_force[1][1], dl.thermal_coefficient * 80.0), 1e-13);
  const FingerSystem sl(lin), st(tab);
  const SimulationResult rl = Simulate(sl, lin), rt = Simulate(st, tab);
  EXPECT_LT(MaxAngleGap(rl, rt), 1e-10);
  double peak = 0.0;
  for (const State& x : rt.x) peak = std::max(peak, x[idx::kMuscle] - ta);
  EXPECT_GT(peak, 2.0);  // it heated into the table
}

// contraction only above a threshold: below 60 deg C the muscle pulls no more than cold (the
// finger moves as with no power at all), above it it does; the energy balance still closes
TEST(MuscleGeometry, AThresholdStrainTablePullsOnlyAboveItsThreshold) {
  Config cold = GeometryRun(Quantity::kPower);
  cold.actuators[0].muscle.thermal_strain = kNotGiven;
  cold.actuators[0].muscle.thermal_strain_table = {{25.0, 0.0}, {60.0, 0.0}, {200.0, 0.04}};
  cold.simulation.duration = 20.0;
  cold.actuators[0].input.profile.t1 = 20.0;
  const double lambda = CalcDerivedMuscle(cold.actuators[0].muscle).heat_loss;
  auto run = [&](double watts) {
    Config c = cold;
    c.actuators[0].input.profile.value = watts;
    ValidateConfig(c, "threshold");
    const FingerSystem sys(c);
    const SimulationResult r = Simulate(sys, c);
    return std::make_pair(r, MakeTable(sys, r));
  };
  const auto [r0, t0] = run(0.0);
  const auto [r1, t1] = run(0.5 * 35.0 * lambda);   // steady at 42.5 deg C: below the threshold
  const auto [r2, t2] = run(1.0 * 135.0 * lambda);  // steady at 160 deg C: above it
  double peak1 = 0.0, peak2 = 0.0;
  for (const State& x : r1.x) peak1 = std::max(peak1, x[idx::kMuscle]);
  for (const State& x : r2.x) peak2 = std::max(peak2, x[idx::kMuscle]);
  EXPECT_GT(peak1, 35.0);
  EXPECT_LT(peak1, 60.0);
  EXPECT_GT(peak2, 100.0);
  EXPECT_LT(MaxAngleGap(r0, r1), 1e-9);
  EXPECT_GT(MaxAngleGap(r0, r2), 0.01);  // rad: it pulled (0.033 rad)
  // E_elec = E_loss + E_stored + W_active
  auto at_end = [](const Table& t, const char* name) { return t.Find(name)->values.back(); };
  const double e = at_end(t2, "E_elec");
  EXPECT_NEAR(e, at_end(t2, "E_loss") + at_end(t2, "E_stored") + at_end(t2, "W_active"), 1e-9 * e);
  EXPECT_GT(std::abs(at_end(t2, "W_active")), 1e-6);
}

// through the CLI: the table is read, written back in the run record (which reruns to the same
// CSV) and shown by tcpfinger muscle; bad tables exit 2 naming the key
TEST(MuscleGeometry, StrainTableThroughTheCli) {
  const fs::path dir = testing::TempDir("muscle_strain_table");
  Config c = GeometryRun(Quantity::kPower);
  const std::string base = ToToml(c);
  auto with = [&](const std::string& value) {
    std::string t = base;
    const std::string key = "thermal_strain = ";
    const auto at = t.find(key);
    t.replace(at, t.find('\n', at) - at, key + value);
    return t;
  };
  testing::WriteFile(dir / "table.toml", with("[[25.0, 0.0], [60.0, 0.0], [200.0, 0.04]]"));
  auto r = testing::RunCli("simulate table.toml -o a.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string record = testing::ReadFile(dir / "a.config.toml");
  EXPECT_NE(record.find("thermal_strain = [[25, 0], [60, 0], [200, 0.04]]"), std::string::npos)
      << record;
  r = testing::RunCli("simulate a.config.toml -o b.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadFile(dir / "a.csv"), testing::ReadFile(dir / "b.csv"));
  r = testing::RunCli("muscle table.toml", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("thermal force at 60 C"), std::string::npos) << r.out;
  // a sensitivity over the strain needs a number to perturb: refused by name, in seconds
  testing::WriteFile(dir / "sens.toml",
                     with("[[25.0, 0.0], [60.0, 0.0], [200.0, 0.04]]") +
                         "\n[sensitivity]\nparameters = [\"muscle.thermal_strain\"]\noutputs = "
                         "[\"peak_q1\"]\n");
  r = testing::RunCli("sensitivity sens.toml -o sens.csv", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("muscle.thermal_strain has no nominal number"), std::string::npos) << r.err;
  // --set gives the constant strain back
  r = testing::RunCli("simulate table.toml -o c.csv --set muscle.thermal_strain=1.5e-3", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadFile(dir / "c.config.toml").find("[[25, 0]"), std::string::npos);
  struct Bad {
    std::string value, key, what;
  };
  const std::vector<Bad> bad = {
      {"[[60.0, 0.0], [25.0, 0.01]]", "muscle.thermal_strain[1]", "must increase strictly"},
      {"[[60.0, 0.0]]", "muscle.thermal_strain", "at least 2"},
      {"[[25.0, 0.0], [200.0, 4.0]]", "muscle.thermal_strain[1]", "between -1 and 1"},
      {"[[25.0, 0.0], [200.0]]", "muscle.thermal_strain[1]", "expected a pair [T (deg C)"},
      {"[[0.0, 0.0], [20.0, 0.01]]", "muscle.thermal_strain", "reach above ambient_temperature"},
      {"\"x\"", "muscle.thermal_strain", "or a table [[T (deg C), value"},
      {"[]", "muscle.thermal_strain", "non-empty array of [T (deg C), value] pairs"},
  };
  for (const Bad& b : bad) {
    testing::WriteFile(dir / "bad.toml", with(b.value));
    r = testing::RunCli("simulate bad.toml -o bad.csv", dir);
    EXPECT_EQ(r.exit_code, 2) << b.value;
    EXPECT_NE(r.err.find(b.key), std::string::npos) << b.value << ": " << r.err;
    EXPECT_NE(r.err.find(b.what), std::string::npos) << b.value << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "bad.csv"));
  }
}

}  // namespace
}  // namespace tcpfinger
