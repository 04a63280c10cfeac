// tcpfinger export-mjcf: the exported file, loaded from disk by MuJoCo 2.2.2 (Debian
// libmujoco-dev) as a MuJoCo user loads it, against tcpfinger itself:
//   - it compiles with no error and no warning, and every value MuJoCo holds is the config's
//     value exactly (==: masses, inertias, COM positions, stiffnesses, damping, spring
//     references, gravity, tendon coefficients, the keyframe);
//   - MuJoCo's RK4 at a small step, driven by the same force profile, follows tcpfinger's own
//     trajectory (rk45 at rtol 1e-12) to 1e-7 rad: a free swing, a step force, tilted gravity with
//     a sloped finger, a fast large-angle motion;
//   - what MuJoCo cannot carry is said on stderr; the recorded control sequence (--ctrl-csv) is
//     simulate's t and F columns, and replaying it reproduces a thermal-muscle run;
//   - bad input: one line, exit code 2, nothing written.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "model_support.hpp"
#include "mujoco_support.hpp"
#include "tcpfinger/export/mjcf.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/model/input_signal.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/config.hpp"
#include "tcpfinger/version.hpp"
#include "temp_dir.hpp"

namespace tcpfinger {
namespace {

namespace fs = std::filesystem;
using testing::DataPtr;
using testing::DataWarnings;
using testing::LoadMjcfFile;
using testing::ModelPtr;
using testing::ReadFile;
using testing::RunCli;
using testing::Sci;
using testing::TempDir;
using testing::WarningCapture;
using testing::WriteFile;
using Vec3 = Eigen::Vector3d;

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t a = 0; a < s.size();) {
    const std::size_t b = std::min(s.find('\n', a), s.size());
    out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

int CountPrefix(const std::vector<std::string>& lines, const std::string& prefix) {
  return static_cast<int>(std::count_if(
      lines.begin(), lines.end(), [&](const std::string& l) { return l.rfind(prefix, 0) == 0; }));
}

// mjcb_control is one global function: the current run's control law.
std::function<void(mjData*)>& ControlLaw() {
  static std::function<void(mjData*)> law;
  return law;
}
void Control(const mjModel*, mjData* d) {
  if (ControlLaw()) ControlLaw()(d);
}
struct ControlGuard {
  explicit ControlGuard(std::function<void(mjData*)> law) {
    ControlLaw() = std::move(law);
    mjcb_control = &Control;
  }
  ~ControlGuard() {
    mjcb_control = nullptr;
    ControlLaw() = nullptr;
  }
};

struct MjRun {
  std::vector<Vec3> q, qd;  // at t = 0, every, 2 every, ... steps
  int data_warnings = 0;
};

// MuJoCo from the keyframe "initial" for `steps` steps of the model's timestep h, q and q'
// sampled every `every` steps. `ctrl(t, t_mid)` is the tendon force at a stage time t of the step
// whose midpoint is t_mid (MuJoCo's RK4 calls mjcb_control at each of its four stages with
// d->time at the stage). The step's time is set to k h each step, so no rounding accumulates.
// With several motors, ctrls[i] drives motor i.
MjRun RunMujoco(const mjModel* m, long steps, long every,
                const std::vector<std::function<double(double, double)>>& ctrls) {
  DataPtr d(mj_makeData(m));
  mj_resetDataKeyframe(m, d.get(), 0);
  const double h = m->opt.timestep;
  double t_mid = 0.5 * h;
  ControlGuard guard([&](mjData* data) {
    for (std::size_t i = 0; i < ctrls.size(); ++i) data->ctrl[i] = ctrls[i](data->time, t_mid);
  });
  MjRun run;
  auto sample = [&] {
    run.q.emplace_back(d->qpos[0], d->qpos[1], d->qpos[2]);
    run.qd.emplace_back(d->qvel[0], d->qvel[1], d->qvel[2]);
  };
  sample();
  for (long k = 0; k < steps; ++k) {
    d->time = static_cast<double>(k) * h;
    t_mid = (static_cast<double>(k) + 0.5) * h;
    mj_step(m, d.get());
    if ((k + 1) % every == 0) sample();
  }
  run.data_warnings = DataWarnings(d.get());
  return run;
}

MjRun RunMujoco(const mjModel* m, long steps, long every,
                const std::function<double(double, double)>& ctrl) {
  return RunMujoco(m, steps, every, std::vector<std::function<double(double, double)>>{ctrl});
}

// The force profile of the config as MuJoCo's control: the piece of the segment that holds the
// step's midpoint, evaluated at the stage time, so that a jump on the step grid is taken exactly
// as tcpfinger's integrators take it (they stop and restart at every breakpoint).
std::function<double(double, double)> ProfileControl(const InputSignal& signal) {
  return [&signal](double t, double t_mid) { return signal.PieceAt(t_mid)(t); };
}

// A recorded control sequence (t, ctrl), linearly interpolated.
std::function<double(double, double)> ReplayControl(const std::vector<double>& t,
                                                    const std::vector<double>& u) {
  return [&t, &u](double time, double) {
    if (time <= t.front()) return u.front();
    if (time >= t.back()) return u.back();
    const std::size_t k =
        static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
    const double w = (time - t[k]) / (t[k + 1] - t[k]);
    return u[k] + w * (u[k + 1] - u[k]);
  };
}

struct Exported {
  ModelPtr model;
  std::string load_error;             // mj_loadXML's message: empty = no error and no warning
  std::vector<std::string> warnings;  // mju_warning while loading
  std::string stderr_text;            // tcpfinger's stderr
  int exit_code = -1;
};

// `tcpfinger export-mjcf finger.toml -o finger.xml <extra>` in `dir`, then the file in MuJoCo.
Exported ExportAndLoad(const fs::path& dir, const std::string& extra) {
  Exported e;
  const auto r = RunCli("export-mjcf finger.toml -o finger.xml " + extra, dir);
  e.exit_code = r.exit_code;
  e.stderr_text = r.err;
  if (r.exit_code != 0) return e;
  WarningCapture capture;
  e.model = LoadMjcfFile(dir / "finger.xml", &e.load_error);
  e.warnings = WarningCapture::Messages();
  return e;
}

double MaxDiff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff());
  return worst;
}

double MaxAbs(const std::vector<Vec3>& a) {
  double worst = 0.0;
  for (const Vec3& v : a) worst = std::max(worst, v.cwiseAbs().maxCoeff());
  return worst;
}

// The four trajectories. Each config is a complete tcpfinger file; tcpfinger runs it with rk45 at
// rtol 1e-12 / atol 1e-14 (good to ~1e-11 rad), MuJoCo runs the exported file with RK4 at 1e-5 s.
struct TrajectoryCase {
  std::string name;
  std::string toml;
  std::vector<std::string> notes;  // the expected stderr lines' beginnings (all "note: ")
  double min_travel;               // max |q| over the run must exceed this, rad
  double min_speed;                // max |q'| over the run must exceed this, rad/s
};
// how ctest and gtest name a case ("GetParam() = free_swing"), instead of its raw bytes
inline void PrintTo(const TrajectoryCase& c, std::ostream* os) { *os << c.name; }

const char* kSkewedFinger = R"(
[finger]
lengths = [0.05, 0.03, 0.018]
com = [0.021, 0.017, 0.0065]
masses = [0.0072, 0.0031, 0.0014]
inertias = [1.9e-6, 2.6e-7, 5.1e-8]
stiffness = [0.012, 0.007, 0.0035]
damping = [6e-4, 2.5e-4, 1.5e-4]
rest_angles = [0.2, -0.1, 0.35]
gravity = [4.0, -8.9]
[tendon]
offset = 0.0045
torque_fractions = [1.0, 0.8, 0.6]
)";

std::vector<TrajectoryCase> TrajectoryCases() {
  const std::string tight = "rtol = 1e-12\natol = 1e-14\noutput_dt = 0.001\n";
  const std::string note_initial = "note: the initial state (q, dq";
  return {
      {"free_swing",
       "[initial]\nq = [0.9, -0.6, 0.4]\n[input]\ntype = \"constant\"\nvalue = 0.0\n"
       "[simulation]\nduration = 1.0\n" +
           tight,
       {note_initial},
       0.5,
       2.0},
      {"step_force",
       "[input]\ntype = \"step\"\nvalue = 1.5\nt0 = 0.1\nt1 = 0.35\n[simulation]\nduration = "
       "0.6\n" +
           tight,
       {"note: input: the force profile (type = \"step\")"},
       0.3,
       2.0},
      {"tilted_gravity",
       std::string(kSkewedFinger) +
           "[initial]\nequilibrium = true\n[input]\ntype = \"table\"\n"
           "points = [[0.0, 0.3], [0.2, 1.4], [0.45, 0.5], [0.6, 0.9]]\n[simulation]\nduration = "
           "0.8\n" +
           tight,
       {"note: input: the force profile (type = \"table\")", note_initial},
       0.3,
       1.0},
      {"fast_large_angle",
       "[initial]\nq = [0.3, 0.2, 0.1]\ndq = [25.0, -40.0, 60.0]\n[input]\ntype = \"sine\"\noffset "
       "= 6.0\n"
       "amplitude = 5.0\nfrequency = 7.0\n[simulation]\nduration = 0.5\n" +
           tight,
       {"note: input: the force profile (type = \"sine\")", note_initial},
       3.0,
       50.0},
  };
}

class Trajectory : public ::testing::TestWithParam<TrajectoryCase> {};

TEST_P(Trajectory, MujocoFollowsTcpfingerTo1e7Rad) {
  const TrajectoryCase& c = GetParam();
  const fs::path dir = TempDir("mjcf_traj_" + c.name);
  WriteFile(dir / "finger.toml", c.toml);
  const double h = 1e-5;
  Exported e = ExportAndLoad(dir, fmt::format("--timestep {}", h));
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  ASSERT_TRUE(e.model) << e.load_error;
  EXPECT_EQ(e.load_error, "") << "MuJoCo compiled the model with a warning";
  EXPECT_TRUE(e.warnings.empty()) << e.warnings.front();
  ASSERT_EQ(e.model->opt.timestep, h);

  // stderr: the expected notes, nothing else (a force-input full-model config loses nothing)
  const auto lines = Lines(e.stderr_text);
  EXPECT_EQ(lines.size(), c.notes.size()) << e.stderr_text;
  for (const std::string& n : c.notes)
    EXPECT_EQ(CountPrefix(lines, n), 1) << n << "\nin:\n" << e.stderr_text;
  EXPECT_EQ(CountPrefix(lines, "warning: "), 0) << e.stderr_text;

  // tcpfinger's own run of the same file
  const Config config = LoadConfig(dir / "finger.toml");
  const SimulationResult r = Simulate(FingerSystem(config), config);
  std::vector<Vec3> ours, ours_qd;
  for (const State& x : r.x) {
    ours.push_back(x.segment<3>(idx::kQ));
    ours_qd.push_back(x.segment<3>(idx::kQd));
  }
  const long every = std::lround(config.simulation.output_dt / h);
  const long steps = every * static_cast<long>(r.t.size() - 1);
  ASSERT_NEAR(static_cast<double>(steps) * h, config.simulation.duration, 1e-12);

  // MuJoCo, driven by the same force profile
  const InputSignal signal(config.actuators[0].input.profile);
  WarningCapture capture;
  const MjRun mj = RunMujoco(e.model.get(), steps, every, ProfileControl(signal));
  EXPECT_TRUE(WarningCapture::Messages().empty()) << WarningCapture::Messages().front();
  EXPECT_EQ(mj.data_warnings, 0);
  ASSERT_EQ(mj.q.size(), ours.size());
  EXPECT_EQ(mj.q.front(), ours.front());  // the keyframe is tcpfinger's initial state, exactly
  EXPECT_EQ(mj.qd.front(), ours_qd.front());

  const double dq = MaxDiff(mj.q, ours);
  EXPECT_LT(dq, 1e-7) << c.name;
  // the motion is what the case says it is
  const double travel = MaxAbs(ours), speed = MaxAbs(ours_qd);
  EXPECT_GT(travel, c.min_travel);
  EXPECT_GT(speed, c.min_speed);
  RecordProperty("max_abs_dq_rad", Sci(dq));
  RecordProperty("max_abs_q_rad", Sci(travel));
  RecordProperty("max_abs_qdot_rad_s", Sci(speed));
  std::printf(
      "%s: MuJoCo RK4 (h = %.0e s) vs tcpfinger rk45: max |dq| = %.3g rad over %zu samples "
      "(max |q| %.3g rad, max |q'| %.3g rad/s)\n",
      c.name.c_str(), h, dq, ours.size(), travel, speed);
}

INSTANTIATE_TEST_SUITE_P(MjcfExport, Trajectory, ::testing::ValuesIn(TrajectoryCases()),
                         [](const ::testing::TestParamInfo<TrajectoryCase>& i) {
                           return i.param.name;
                         });

// Awkward values (17 significant digits, not short decimals) written with %.17g: MuJoCo must
// hold the very same doubles.
TEST(MjcfExport, EveryValueRoundTripsExactly) {
  const Vec3 lengths{0.045000000000000005, 0.025, 1.0 / 51.0};
  const Vec3 com{0.022499999999999999, 1.0 / 81.0, 0.0099999999999999985};
  const Vec3 masses{0.0061234567890123457, 0.0029999999999999996, 1.0 / 587.0};
  const Vec3 inertias{1.0125000000000001e-06, 1.5625e-07, 2.0 / 3.0 * 1e-7};
  const Vec3 stiffness{0.010000000000000002, 0.0060000000000000001, 1.0 / 300.0};
  const Vec3 damping{5.0000000000000001e-4, 3.0000000000000003e-4, 1.0 / 4900.0};
  const Vec3 rest{0.1, -0.30000000000000004, 1.0 / 3.0};
  const double gx = 0.1 + 0.2, gy = -9.8100000000000005;
  const double offset = 0.0045000000000000005;
  const Vec3 fractions{1.0, 0.8, 1.0 / 3.0};
  const Vec3 q0{0.7, -1.0 / 7.0, 0.2}, dq0{0.1 + 0.7, -2.0 / 3.0, 0.0};
  const double force0 = 1.0 / 3.0;
  auto arr = [](const Vec3& v) {
    return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v[0], v[1], v[2]);
  };
  const std::string toml = fmt::format(
      "[finger]\nlengths = {}\ncom = {}\nmasses = {}\ninertias = {}\nstiffness = {}\ndamping = {}\n"
      "rest_angles = {}\ngravity = [{:.17g}, {:.17g}]\n[tendon]\noffset = "
      "{:.17g}\ntorque_fractions = {}\n"
      "[initial]\nq = {}\ndq = {}\n[input]\ntype = \"constant\"\nvalue = "
      "{:.17g}\n[simulation]\nduration = 1.0\n",
      arr(lengths), arr(com), arr(masses), arr(inertias), arr(stiffness), arr(damping), arr(rest),
      gx, gy, offset, arr(fractions), arr(q0), arr(dq0), force0);
  const fs::path dir = TempDir("mjcf_roundtrip");
  WriteFile(dir / "finger.toml", toml);
  Exported e = ExportAndLoad(dir, "--timestep 2.5e-5");
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  ASSERT_TRUE(e.model) << e.load_error;
  EXPECT_EQ(e.load_error, "");
  EXPECT_TRUE(e.warnings.empty());
  const mjModel* m = e.model.get();

  ASSERT_EQ(m->nbody, 4);
  ASSERT_EQ(m->njnt, 3);
  ASSERT_EQ(m->nq, 3);
  ASSERT_EQ(m->nv, 3);
  ASSERT_EQ(m->nu, 1);
  ASSERT_EQ(m->ntendon, 1);
  ASSERT_EQ(m->nkey, 1);
  EXPECT_EQ(m->ngeom, 3);  // visual only: no mass (below), no contact
  EXPECT_EQ(m->nsite, 1);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const int b = i + 1;
    EXPECT_EQ(m->body_parentid[b], i);
    EXPECT_EQ(m->body_mass[b], masses[i]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m->body_inertia[3 * b + k], inertias[i]);
    EXPECT_EQ(m->body_ipos[3 * b], com[i]);
    EXPECT_EQ(m->body_ipos[3 * b + 1], 0.0);
    EXPECT_EQ(m->body_ipos[3 * b + 2], 0.0);
    EXPECT_EQ(m->body_pos[3 * b], i == 0 ? 0.0 : lengths[i - 1]);
    EXPECT_EQ(m->body_pos[3 * b + 1], 0.0);
    EXPECT_EQ(m->body_pos[3 * b + 2], 0.0);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(m->body_quat[4 * b + k], k == 0 ? 1.0 : 0.0);
      EXPECT_EQ(m->body_iquat[4 * b + k], k == 0 ? 1.0 : 0.0);
    }
    EXPECT_EQ(m->jnt_type[i], mjJNT_HINGE);
    EXPECT_EQ(m->jnt_bodyid[i], b);
    EXPECT_EQ(m->jnt_axis[3 * i + 2], 1.0);
    EXPECT_EQ(m->jnt_axis[3 * i], 0.0);
    EXPECT_EQ(m->jnt_pos[3 * i], 0.0);
    EXPECT_EQ(m->jnt_limited[i], 0);
    EXPECT_EQ(m->jnt_stiffness[i], stiffness[i]);
    EXPECT_EQ(m->dof_damping[i], damping[i]);
    EXPECT_EQ(m->dof_armature[i], 0.0);
    EXPECT_EQ(m->dof_frictionloss[i], 0.0);
    EXPECT_EQ(m->qpos_spring[i], rest[i]);  // radians, not degrees
    EXPECT_EQ(m->qpos0[i], 0.0);
    // the tendon: coefficients are the moment arms e [alpha, beta, gamma]
    EXPECT_EQ(m->wrap_type[m->tendon_adr[0] + i], mjWRAP_JOINT);
    EXPECT_EQ(m->wrap_objid[m->tendon_adr[0] + i], i);
    EXPECT_EQ(m->wrap_prm[m->tendon_adr[0] + i], offset * fractions[i]);
    // the keyframe: tcpfinger's initial state
    EXPECT_EQ(m->key_qpos[i], q0[i]);
    EXPECT_EQ(m->key_qvel[i], dq0[i]);
  }
  EXPECT_EQ(m->key_ctrl[0], force0);
  EXPECT_EQ(m->key_time[0], 0.0);
  EXPECT_EQ(m->tendon_num[0], 3);
  EXPECT_EQ(m->tendon_limited[0], 0);
  EXPECT_EQ(m->opt.gravity[0], gx);
  EXPECT_EQ(m->opt.gravity[1], gy);
  EXPECT_EQ(m->opt.gravity[2], 0.0);
  EXPECT_EQ(m->opt.timestep, 2.5e-5);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_TRUE(m->opt.disableflags & mjDSBL_CONTACT);
  // the motor: ctrl = tendon force, tension only
  EXPECT_EQ(m->actuator_trntype[0], mjTRN_TENDON);
  EXPECT_EQ(m->actuator_trnid[0], 0);
  EXPECT_EQ(m->actuator_dyntype[0], mjDYN_NONE);
  EXPECT_EQ(m->actuator_gear[0], 1.0);
  EXPECT_EQ(m->actuator_gainprm[0], 1.0);
  for (int k = 0; k < mjNBIAS; ++k) EXPECT_EQ(m->actuator_biasprm[k], 0.0);
  EXPECT_EQ(m->actuator_ctrllimited[0], 1);
  EXPECT_EQ(m->actuator_ctrlrange[0], 0.0);
  EXPECT_EQ(m->actuator_ctrlrange[1], std::numeric_limits<double>::infinity());
  // provenance in the compiled model
  auto text = [&](const char* name) {
    const int id = mj_name2id(m, mjOBJ_TEXT, name);
    return id < 0 ? std::string("<absent>") : std::string(m->text_data + m->text_adr[id]);
  };
  EXPECT_EQ(text("tcpfinger_version"), kVersion);
  EXPECT_EQ(text("tcpfinger_source"), "finger.toml");
  EXPECT_NE(text("tcpfinger_command").find("export-mjcf finger.toml"), std::string::npos);
  const std::string xml = ReadFile(dir / "finger.xml");
  EXPECT_NE(xml.find(fmt::format("written by tcpfinger {}", kVersion)), std::string::npos);
  EXPECT_NE(xml.find("source config: finger.toml"), std::string::npos);
  EXPECT_NE(xml.find("<compiler angle=\"radian\""), std::string::npos);

  // the tendon's length and the motor's torques at the keyframe: s = r . q, tau = F r
  DataPtr d(mj_makeData(m));
  mj_resetDataKeyframe(m, d.get(), 0);
  mj_forward(m, d.get());
  const Vec3 r = offset * fractions;
  EXPECT_NEAR(d->ten_length[0], r.dot(q0), 1e-17);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d->qfrc_actuator[i], force0 * r[i], 1e-18);
  EXPECT_EQ(DataWarnings(d.get()), 0);

  // without the visual geoms: no geoms, the same masses
  Exported bare = ExportAndLoad(dir, "--no-geoms --integrator Euler");
  ASSERT_TRUE(bare.model) << bare.load_error << bare.stderr_text;
  EXPECT_EQ(bare.model->ngeom, 0);
  EXPECT_EQ(bare.model->nsite, 0);
  EXPECT_EQ(bare.model->opt.integrator, mjINT_EULER);
  EXPECT_EQ(bare.model->opt.timestep, 1e-4);  // simulation.step's default
  for (int b = 1; b < 4; ++b) EXPECT_EQ(bare.model->body_mass[b], masses[b - 1]);
}

// The paper model, a muscle, a non-force input and an isometric run cannot be carried: one
// stderr line each; the model is still written and loads.
TEST(MjcfExport, JointLimitsAreCarriedAsRangesWithANote) {
  const double lo[3] = {-0.2, 1.0 / 7.0 - 0.5, 0.0}, hi[3] = {0.6, 0.8000000000000002, 1.0 / 3.0};
  const std::string toml = fmt::format(
      "[finger]\njoint_limits = [[{:.17g}, {:.17g}], [{:.17g}, {:.17g}], [{:.17g}, "
      "{:.17g}]]\n[initial]\n"
      "q = [0.0, 0.0, 0.0]\n[input]\ntype = \"constant\"\nvalue = 1.0\n[simulation]\nduration = "
      "1.0\n",
      lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  const fs::path dir = TempDir("mjcf_limits");
  WriteFile(dir / "finger.toml", toml);
  Exported e = ExportAndLoad(dir, "");
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  ASSERT_TRUE(e.model) << e.load_error;
  const mjModel* m = e.model.get();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m->jnt_limited[i], 1) << i;
    EXPECT_EQ(m->jnt_range[2 * i], lo[i]) << i;  // radians, to the bit
    EXPECT_EQ(m->jnt_range[2 * i + 1], hi[i]) << i;
  }
  EXPECT_NE(e.stderr_text.find(
                "finger.stop = \"hard\" is carried as MuJoCo joint ranges, which are soft"),
            std::string::npos)
      << e.stderr_text;
}

TEST(MjcfExport, WhatCannotBeCarriedIsSaidOnStderr) {
  struct NoteCase {
    std::string name, toml;
    std::vector<std::string> warnings;
  };
  const std::string thermal = ReadFile(fs::path(TCPFINGER_SOURCE_DIR) / "examples/power_1.0W.toml");
  const std::vector<NoteCase> cases = {
      {"paper",
       "[finger]\nmodel = \"paper\"\n[input]\ntype = \"constant\"\nvalue = "
       "1.0\n[simulation]\nduration = 1.0\n",
       {"warning: finger.model = \"paper\" (diagonal D, no Coriolis terms) is not carried: MuJoCo "
        "integrates the "
        "full equations of motion"}},
      {"thermal",
       thermal,
       {"warning: muscle.model = \"thermal\" is not carried: the motor is a plain force actuator "
        "(ctrl = tendon "
        "force, N); replay the tcpfinger run's tendon force with --ctrl-csv FILE",
        "warning: input.quantity = \"power\" is not carried: the motor's ctrl is the tendon force "
        "(N), not the power (W)"}},
      {"transfer_function",
       "[muscle]\nmodel = \"transfer_function\"\nresistance = 25.0\n[input]\nquantity = "
       "\"voltage\"\ntype = \"constant\"\nvalue = 5.0\n"
       "[simulation]\nduration = 1.0\n",
       {"warning: muscle.model = \"transfer_function\" is not carried",
        "warning: input.quantity = \"voltage\" is not carried"}},
      {"isometric",
       "[initial]\nq = [0.1, 0.2, 0.3]\n[input]\ntype = \"constant\"\nvalue = "
       "1.0\n[simulation]\nduration = 1.0\n"
       "isometric = true\n",
       {"warning: simulation.isometric is not carried: the exported joints are free"}},
  };
  for (const NoteCase& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = TempDir("mjcf_notes_" + c.name);
    WriteFile(dir / "finger.toml", c.toml);
    Exported e = ExportAndLoad(dir, "");
    ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
    ASSERT_TRUE(e.model) << e.load_error;
    EXPECT_EQ(e.load_error, "");
    const auto lines = Lines(e.stderr_text);
    EXPECT_EQ(CountPrefix(lines, "warning: "), static_cast<int>(c.warnings.size()))
        << e.stderr_text;
    for (const std::string& w : c.warnings)
      EXPECT_EQ(CountPrefix(lines, w), 1) << w << "\nin:\n" << e.stderr_text;
    for (const std::string& l : lines)
      EXPECT_TRUE(l.rfind("warning: ", 0) == 0 || l.rfind("note: ", 0) == 0) << l;
    // the header comment repeats them (up to a "--", which an XML comment cannot hold)
    const std::string xml = ReadFile(dir / "finger.xml");
    for (const std::string& w : c.warnings)
      EXPECT_NE(xml.find(w.substr(0, w.find("--"))), std::string::npos) << w;
  }
}

// --ctrl-csv: the recorded control is exactly simulate's t and F columns, the model is written
// beside it, and stdout gets the model when -o is not given.
TEST(MjcfExport, RecordedControlIsSimulatesForceColumn) {
  const fs::path dir = TempDir("mjcf_ctrl_csv");
  std::string toml = ReadFile(fs::path(TCPFINGER_SOURCE_DIR) / "examples/power_1.0W.toml");
  toml.replace(toml.find("duration = 20.0"), 15, "duration = 0.5");
  WriteFile(dir / "finger.toml", toml);
  const auto sim = RunCli("simulate finger.toml -o sim.csv", dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto r = RunCli("export-mjcf finger.toml --ctrl-csv force.csv", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("<!--", 0), 0u);  // the model on stdout
  EXPECT_NE(r.out.find("recorded control (t, ctrl = tendon force, N): force.csv"),
            std::string::npos);
  EXPECT_NE(
      r.err.find("the tcpfinger run's tendon force is recorded in force.csv (t, ctrl) for replay"),
      std::string::npos)
      << r.err;
  const CsvTable a = CsvTable::Read(dir / "sim.csv"), b = CsvTable::Read(dir / "force.csv");
  EXPECT_EQ(b.columns(), (std::vector<std::string>{"t", "ctrl"}));
  EXPECT_EQ(b.Numbers("t"), a.Numbers("t"));
  EXPECT_EQ(b.Numbers("ctrl"), a.Numbers("F"));
  EXPECT_EQ(b.rows(), 501u);
  const auto f = b.Numbers("ctrl");
  EXPECT_GT(*std::max_element(f.begin(), f.end()) - f.front(),
            0.01);  // the muscle heats up: F grows
}

// Replaying a thermal-muscle run's recorded force into the exported motor reproduces the run: the
// error is that of the linear interpolation of ctrl between samples, second order in output_dt
// (halving output_dt divides it by 4).
TEST(MjcfExport, ReplayOfAThermalMuscleRunReproducesIt) {
  const double h = 1e-5;
  double err[2] = {0, 0};
  const double dts[2] = {4e-4, 2e-4};
  double travel = 0.0;
  for (int n = 0; n < 2; ++n) {
    const fs::path dir = TempDir(fmt::format("mjcf_replay_{}", n));
    std::string toml = ReadFile(fs::path(TCPFINGER_SOURCE_DIR) / "examples/power_1.0W.toml");
    // 2 W for 0.4 s from ambient, with a quick muscle (C_th 5e-3 J/K: ~0.1 s to the force)
    toml.replace(toml.find("duration = 20.0"), 15, "duration = 0.6");
    toml.replace(toml.find("output_dt = 0.001"), 17, fmt::format("output_dt = {}", dts[n]));
    toml.replace(toml.find("rtol = 1e-8"), 11, "rtol = 1e-12");
    toml.replace(toml.find("atol = 1e-10"), 12, "atol = 1e-14");
    toml.replace(toml.find("heat_capacity = 0.055"), 21, "heat_capacity = 0.005");
    toml.replace(toml.find("value = 1.0"), 11, "value = 2.0");
    toml.replace(toml.find("t1 = 10.0"), 9, "t1 = 0.4");
    WriteFile(dir / "finger.toml", toml);
    Exported e = ExportAndLoad(dir, fmt::format("--timestep {} --ctrl-csv force.csv", h));
    ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
    ASSERT_TRUE(e.model) << e.load_error;
    const CsvTable rec = CsvTable::Read(dir / "force.csv");
    const std::vector<double> t = rec.Numbers("t"), u = rec.Numbers("ctrl");

    const Config config = LoadConfig(dir / "finger.toml");
    const SimulationResult r = Simulate(FingerSystem(config), config);
    std::vector<Vec3> ours;
    for (const State& x : r.x) ours.push_back(x.segment<3>(idx::kQ));
    ASSERT_EQ(ours.size(), t.size());
    const long every = std::lround(dts[n] / h);
    const MjRun mj = RunMujoco(e.model.get(), every * static_cast<long>(t.size() - 1), every,
                               ReplayControl(t, u));
    EXPECT_EQ(mj.data_warnings, 0);
    EXPECT_EQ(mj.q.front(), ours.front());  // the keyframe holds the equilibrium tcpfinger found
    err[n] = MaxDiff(mj.q, ours);
    for (const Vec3& q : ours) travel = std::max(travel, (q - ours.front()).cwiseAbs().maxCoeff());
  }
  const double ratio = err[0] / err[1];
  EXPECT_GT(travel, 0.05);  // the finger moves by a good fraction of a radian
  EXPECT_LT(err[1], 1e-5);
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.0);
  RecordProperty("replay_err_dt4e-4", Sci(err[0]));
  RecordProperty("replay_err_dt2e-4", Sci(err[1]));
  std::printf(
      "replay of a thermal run: max |dq| %.3g rad (output_dt 4e-4 s), %.3g rad (2e-4 s), ratio "
      "%.2f; "
      "motion %.3g rad\n",
      err[0], err[1], ratio, travel);
}

// export-mjcf of examples/antagonist_pair.toml (a flexor and an extensor, [[actuator]] tables):
// one fixed tendon and one motor per actuator, each tendon's coefficients that actuator's
// moment arms exactly, the keyframe's ctrl both tendon forces at t = 0, a note per actuator's
// muscle and input. Under force input (the pair's muscles taken out, so each tendon force is
// its input: 1 N on the flexor from 1 s to 6 s, then on the extensor to 9 s), MuJoCo's RK4 at
// 1e-5 s, driven by both force profiles, follows tcpfinger to 1e-7 rad over the 10 s.
TEST(MjcfExport, AntagonistPairHasATendonAndMotorPerActuatorAndFollowsTcpfinger) {
  const fs::path dir = TempDir("mjcf_pair");
  const std::string example =
      ReadFile(fs::path(TCPFINGER_SOURCE_DIR) / "examples/antagonist_pair.toml");
  WriteFile(dir / "finger.toml", example);
  {
    Exported e = ExportAndLoad(dir, "");
    ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
    ASSERT_TRUE(e.model) << e.load_error;
    EXPECT_EQ(e.load_error, "");
    const mjModel* m = e.model.get();
    const Config config = LoadConfig(dir / "finger.toml");
    const FingerSystem system(config);
    ASSERT_EQ(system.num_actuators(), 2);
    EXPECT_EQ(m->ntendon, 2);
    EXPECT_EQ(m->nu, 2);
    const State x0 = StartState(system, config);
    const Signals s0 = system.Evaluate(0.0, x0);
    const char* tendons[2] = {"tendon_flexor", "tendon_extensor"};
    const char* motors[2] = {"flexor", "extensor"};
    for (int a = 0; a < 2; ++a) {
      const int t = mj_name2id(m, mjOBJ_TENDON, tendons[a]);
      ASSERT_EQ(t, a) << tendons[a];
      EXPECT_EQ(mj_name2id(m, mjOBJ_ACTUATOR, motors[a]), a) << motors[a];
      EXPECT_EQ(m->actuator_trnid[2 * a], t);  // the motor pulls its own tendon
      EXPECT_EQ(m->actuator_trntype[a], mjTRN_TENDON);
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(m->wrap_type[m->tendon_adr[t] + i], mjWRAP_JOINT);
        EXPECT_EQ(m->wrap_objid[m->tendon_adr[t] + i], i);
        EXPECT_EQ(m->wrap_prm[m->tendon_adr[t] + i], system.actuator(a).r[i]) << a << " " << i;
      }
      EXPECT_EQ(m->key_ctrl[a], s0.actuators[static_cast<std::size_t>(a)].force);
      EXPECT_GT(m->key_ctrl[a], 0.0);  // both tendons taut at rest (their pretension)
    }
    // the extensor runs on the back of the finger
    EXPECT_LT(m->wrap_prm[m->tendon_adr[1]], 0.0);
    const auto lines = Lines(e.stderr_text);
    for (const char* n : {"warning: actuator[0].muscle.model = \"thermal\" is not carried",
                          "warning: actuator[1].muscle.model = \"thermal\" is not carried",
                          "warning: actuator[0].input.quantity = \"power\" is not carried",
                          "warning: actuator[1].input.quantity = \"power\" is not carried"})
      EXPECT_EQ(CountPrefix(lines, n), 1) << n << "\nin:\n" << e.stderr_text;
  }
  {
    // the recorded control: both tendon forces, simulate's F_flexor and F_extensor columns
    const auto r = RunCli(
        "export-mjcf finger.toml -o finger.xml --ctrl-csv forces.csv "
        "--set simulation.duration=1",
        dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_EQ(RunCli("simulate finger.toml -o sim.csv --set simulation.duration=1", dir).exit_code,
              0);
    const CsvTable a = CsvTable::Read(dir / "sim.csv"), b = CsvTable::Read(dir / "forces.csv");
    EXPECT_EQ(b.columns(), (std::vector<std::string>{"t", "ctrl_flexor", "ctrl_extensor"}));
    EXPECT_EQ(b.Numbers("t"), a.Numbers("t"));
    EXPECT_EQ(b.Numbers("ctrl_flexor"), a.Numbers("F_flexor"));
    EXPECT_EQ(b.Numbers("ctrl_extensor"), a.Numbers("F_extensor"));
  }

  // under force input: each actuator's tendon force is its input profile
  std::string toml = example;
  for (std::size_t at; (at = toml.find("quantity = \"power\"")) != std::string::npos;)
    toml.replace(at, 18, "quantity = \"force\"");
  for (std::size_t at; (at = toml.find("[actuator.muscle]")) != std::string::npos;)
    toml.erase(at, toml.find("\n\n", at) - at);
  toml.replace(toml.find("duration = 20.0"), 15, "duration = 10.0");
  toml.replace(toml.find("t0 = 0.0"), 8, "t0 = 1.0");  // the flexor's: from the passive rest
  toml += "rtol = 1e-12\natol = 1e-14\n";
  WriteFile(dir / "finger.toml", toml);
  const double h = 1e-5;
  Exported e = ExportAndLoad(dir, fmt::format("--timestep {}", h));
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  ASSERT_TRUE(e.model) << e.load_error;
  EXPECT_EQ(e.load_error, "");
  EXPECT_TRUE(e.warnings.empty()) << e.warnings.front();
  const auto lines = Lines(e.stderr_text);
  EXPECT_EQ(CountPrefix(lines, "warning: "), 0) << e.stderr_text;
  EXPECT_EQ(CountPrefix(lines, "note: actuator[0].input: the force profile (type = \"step\")"), 1)
      << e.stderr_text;
  EXPECT_EQ(CountPrefix(lines, "note: actuator[1].input: the force profile (type = \"step\")"), 1)
      << e.stderr_text;

  const Config config = LoadConfig(dir / "finger.toml");
  ASSERT_EQ(config.num_actuators(), 2);
  for (const ActuatorParams& a : config.actuators) {
    ASSERT_EQ(a.input.quantity, Quantity::kForce);
    ASSERT_EQ(a.muscle.model, MuscleKind::kNone);
  }
  const SimulationResult r = Simulate(FingerSystem(config), config);
  std::vector<Vec3> ours;
  for (const State& x : r.x) ours.push_back(x.segment<3>(idx::kQ));
  const long every = std::lround(config.simulation.output_dt / h);
  const long steps = every * static_cast<long>(r.t.size() - 1);
  ASSERT_NEAR(static_cast<double>(steps) * h, config.simulation.duration, 1e-12);
  const InputSignal flexor(config.actuators[0].input.profile),
      extensor(config.actuators[1].input.profile);
  WarningCapture capture;
  const MjRun mj =
      RunMujoco(e.model.get(), steps, every, {ProfileControl(flexor), ProfileControl(extensor)});
  EXPECT_TRUE(WarningCapture::Messages().empty()) << WarningCapture::Messages().front();
  EXPECT_EQ(mj.data_warnings, 0);
  ASSERT_EQ(mj.q.size(), ours.size());
  EXPECT_EQ(mj.q.front(), ours.front());  // the keyframe: the equilibrium tcpfinger found
  const double dq = MaxDiff(mj.q, ours);
  EXPECT_LT(dq, 1e-7);
  // the motion: the flexor flexes the finger from 1 s to 6 s, the extensor pulls it back by 9 s
  const std::size_t k6 = 6000, k9 = 9000;
  EXPECT_GT(ours[k6][0], ours[0][0] + 0.1);
  EXPECT_LT(ours[k9][0], ours[k6][0] - 0.1);
  RecordProperty("max_abs_dq_rad", Sci(dq));
  std::printf(
      "antagonist pair under force input: MuJoCo RK4 (h = %.0e s) vs tcpfinger: max |dq| = "
      "%.3g rad over %zu samples (q1 %.3g -> %.3g -> %.3g rad at 0, 6, 9 s)\n",
      h, dq, ours.size(), ours[0][0], ours[k6][0], ours[k9][0]);
}

// --set changes the exported model as it changes a run; a --set that changes nothing written is
// a warning (solver settings without --ctrl-csv), and the export still succeeds.
TEST(MjcfExport, SetOverridesTheModelAndWarnsWhenWithoutEffect) {
  const fs::path dir = TempDir("mjcf_set");
  WriteFile(dir / "finger.toml",
            "[input]\ntype = \"constant\"\nvalue = 1.0\n[simulation]\nduration = 0.1\n");
  Exported e = ExportAndLoad(
      dir,
      "--set finger.stiffness[1]=0.0123 --set simulation.rtol=1e-6 --set simulation.step=2e-5");
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  ASSERT_TRUE(e.model) << e.load_error;
  EXPECT_EQ(e.model->jnt_stiffness[1], 0.0123);
  EXPECT_EQ(e.model->opt.timestep, 2e-5);  // simulation.step is the timestep without --timestep
  EXPECT_EQ(e.stderr_text,
            "warning: --set simulation.rtol=1e-6 has no effect: the MuJoCo model holds no "
            "tcpfinger solver setting "
            "(the run of --ctrl-csv does)\n");
  // with the recorded run, rtol matters; with --timestep, simulation.step does not
  e = ExportAndLoad(
      dir,
      "--set simulation.rtol=1e-6 --set simulation.step=2e-5 --timestep 1e-5 --ctrl-csv f.csv");
  ASSERT_EQ(e.exit_code, 0) << e.stderr_text;
  EXPECT_EQ(e.model->opt.timestep, 1e-5);
  EXPECT_EQ(
      e.stderr_text,
      "warning: --set simulation.step=2e-5 has no effect: --timestep sets the MuJoCo timestep\n");
}

// The harness sees MuJoCo's warnings (else "no warning" above would prove nothing): a NaN angle
// is reported through mju_warning and counted in mjData.
TEST(MjcfExport, WarningCaptureSeesMujocoWarnings) {
  const fs::path dir = TempDir("mjcf_warning_capture");
  WriteFile(dir / "finger.toml",
            "[input]\ntype = \"constant\"\nvalue = 1.0\n[simulation]\nduration = 1.0\n");
  Exported e = ExportAndLoad(dir, "");
  ASSERT_TRUE(e.model) << e.load_error << e.stderr_text;
  WarningCapture capture;
  DataPtr d(mj_makeData(e.model.get()));
  d->qpos[1] = std::numeric_limits<double>::quiet_NaN();
  mj_step(e.model.get(), d.get());
  EXPECT_EQ(d->warning[mjWARN_BADQPOS].number, 1);
  EXPECT_EQ(DataWarnings(d.get()), 1);
  ASSERT_EQ(WarningCapture::Messages().size(), 1u);
  EXPECT_NE(WarningCapture::Messages()[0].find("QPOS"), std::string::npos)
      << WarningCapture::Messages()[0];
}

// A run that cannot go on while recording the control (exit code 3) leaves no model and no CSV.
TEST(MjcfExport, RecordedRunThatBlowsUpExitsWith3AndWritesNothing) {
  const fs::path dir = TempDir("mjcf_blowup");
  WriteFile(dir / "finger.toml",
            "[input]\ntype = \"constant\"\nvalue = 1.0\n"
            "[simulation]\nduration = 2.0\nsolver = \"rk4\"\nstep = 0.02\noutput_dt = 0.02\n");
  const auto r = RunCli("export-mjcf finger.toml -o finger.xml --ctrl-csv force.csv", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("non-finite"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "finger.xml"));
  EXPECT_FALSE(fs::exists(dir / "force.csv"));
}

// Bad input: one line naming the file or option, exit code 2, no file written.
TEST(MjcfExport, BadInputIsOneLineAndExitCode2) {
  const fs::path dir = TempDir("mjcf_bad");
  WriteFile(dir / "finger.toml",
            "[input]\ntype = \"constant\"\nvalue = 1.0\n[simulation]\nduration = 1.0\n");
  WriteFile(dir / "broken.toml",
            "[finger]\nmasses = [0.006, -0.003, 0.002]\n[input]\ntype = \"constant\"\n"
            "value = 1.0\n[simulation]\nduration = 1.0\n");
  struct BadCase {
    std::string args, expect;
  };
  const std::vector<BadCase> cases = {
      {"missing.toml -o out.xml", "missing.toml"},
      {"broken.toml -o out.xml", "finger.masses[1]"},
      {"finger.toml -o out.xml --set finger.masses[0]=-1", "finger.masses[0]"},
      {"finger.toml -o out.xml --set finger.mass=1", "finger.mass"},
      {"finger.toml -o out.xml --set finger.masses[0]", "--set 'finger.masses[0]'"},
      {"finger.toml -o out.xml --timestep -1e-5", "--timestep -1e-05"},
      {"finger.toml -o out.xml --timestep 0", "--timestep 0"},
      {"finger.toml -o out.xml --timestep nan", "--timestep"},
      {"finger.toml -o out.xml --integrator RK45", "--integrator"},
      {"finger.toml -o out.xml --ctrl-csv ./out.xml", "--ctrl-csv ./out.xml"},
      {"finger.toml -o finger.toml",
       "export-mjcf: -o finger.toml would overwrite the input config finger.toml"},
      {"finger.toml -o out.xml --ctrl-csv finger.toml",
       "export-mjcf: --ctrl-csv finger.toml would overwrite the input config finger.toml"},
      {"finger.toml -o no/such/dir/out.xml", "no/such/dir/out.xml"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.args);
    const std::string before = ReadFile(dir / "finger.toml");
    const auto r = RunCli("export-mjcf " + c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos)
        << "expected '" << c.expect << "' in: " << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_FALSE(fs::exists(dir / "out.xml"));
    EXPECT_EQ(ReadFile(dir / "finger.toml"), before);
  }
}

// No output overwrites an input (issue 26): the rule and the check of every command
// (io/files.hpp), here for the CSVs a config reads ([input], [controller.reference]) and a hard
// link to the config; the inputs are unchanged and nothing is written.
TEST(MjcfExport, NoOutputOverwritesAnInput) {
  const fs::path dir = TempDir("mjcf_inputs");
  const std::string csv = "t,F\n0,0.5\n1,0.5\n";
  WriteFile(dir / "u.csv", csv);
  WriteFile(dir / "r.csv", "t,q1\n0,0.1\n1,0.1\n");
  WriteFile(dir / "finger.toml",
            "[input]\nquantity = \"force\"\ntype = \"csv\"\nfile = \"u.csv\"\n"
            "time_column = \"t\"\nvalue_column = \"F\"\n[simulation]\nduration = 0.5\n");
  WriteFile(dir / "control.toml",
            "[muscle]\nmodel = \"thermal\"\n"
            "[controller]\ntype = \"pid\"\nquantity = \"power\"\nmeasure = \"q1\"\n"
            "kp = 5.0\nki = 1.0\nsample_time = 0.01\noutput_max = 1.5\n"
            "[controller.reference]\ntype = \"csv\"\nfile = \"r.csv\"\ntime_column = \"t\"\n"
            "value_column = \"q1\"\n[simulation]\nduration = 0.5\n");
  fs::create_hard_link(dir / "finger.toml", dir / "hard.toml");
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"finger.toml -o m.xml --ctrl-csv u.csv",
       "export-mjcf: --ctrl-csv u.csv would overwrite the input CSV " + (dir / "u.csv").string() +
           " (of finger.toml)"},
      {"finger.toml -o u.csv", "export-mjcf: -o u.csv would overwrite the input CSV"},
      {"finger.toml -o ./sub/../u.csv", "-o ./sub/../u.csv would overwrite the input CSV"},
      {"finger.toml -o hard.toml",
       "export-mjcf: -o hard.toml would overwrite the input config finger.toml"},
      {"control.toml -o m.xml --ctrl-csv r.csv",
       "export-mjcf: --ctrl-csv r.csv would overwrite the controller's reference CSV"},
      {"control.toml -o r.csv", "-o r.csv would overwrite the controller's reference CSV"},
      {"finger.toml -o m.xml --ctrl-csv m.xml",
       "export-mjcf: -o m.xml and --ctrl-csv m.xml are the same file"},
  };
  fs::create_directory(dir / "sub");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = RunCli("export-mjcf " + c.args, dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos)
        << "expected '" << c.expect << "' in: " << r.err;
    EXPECT_EQ(ReadFile(dir / "u.csv"), csv);
    EXPECT_EQ(ReadFile(dir / "r.csv"), "t,q1\n0,0.1\n1,0.1\n");
    EXPECT_FALSE(fs::exists(dir / "m.xml"));
  }
  // the same config with outputs of their own is exported
  const auto ok = RunCli("export-mjcf finger.toml -o m.xml --ctrl-csv force.csv", dir);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(dir / "m.xml"));
  EXPECT_TRUE(fs::exists(dir / "force.csv"));
}

}  // namespace
}  // namespace tcpfinger
