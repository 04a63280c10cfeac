#pragma once
/// @file mjcf.hpp
/// The configured finger as a MuJoCo model (MJCF XML, docs/mujoco.md), written without MuJoCo.
///
/// The mapping (SI units and radians on both sides; `<compiler angle="radian"/>`):
///   - the finger's plane (x, y) is MuJoCo's world x-y plane; every hinge axis is +z, so a
///     positive angle is counter-clockwise seen from +z, as in tcpfinger;
///   - gravity (gx, gy) -> `<option gravity="gx gy 0"/>`;
///   - link i is body `link<i>`, nested; its frame's origin is joint i (`link1` at the world
///     origin, `link2` at (l1, 0, 0) and `link3` at (l2, 0, 0) in their parents' frames), its x
///     axis along the link at q = 0. So MuJoCo's qpos is tcpfinger's q: q1 absolute from +x, q2
///     and q3 relative to the previous link;
///   - `<inertial pos="lc 0 0" mass="m" diaginertia="I I I"/>` (only Izz acts on z hinges;
///     MuJoCo rejects tiny x/y components, and balanceinertia would change Izz);
///   - hinge `j<i>`: stiffness kt_i, springref rest_angles[i], damping c_d,i;
///   - fixed tendon `tendon` with joint coefficients e [alpha, beta, gamma] (the moment arms; its
///     length is tcpfinger's excursion s), and the motor `muscle` on it with gear 1 and
///     ctrlrange [0, inf]: ctrl = F (N) gives the joint torques F e [alpha, beta, gamma], and a
///     negative ctrl is clamped to 0 as tcpfinger's tension-only tendon. With several actuators
///     ([[actuator]] tables) one fixed tendon `tendon_<name>` with that actuator's moment arms
///     and one motor `<name>` on it per actuator, in actuator order (ctrl[a] = actuator a's F);
///   - keyframe `initial`: q and dq of tcpfinger's initial state (the static equilibrium when
///     initial.equilibrium is set) and ctrl = the tendon forces at t = 0;
///   - visual capsules (no mass, no contacts; contacts are disabled) and a fingertip site.
/// Every number is written in shortest round-trip form, so MuJoCo reads back the same doubles.

#include <string>
#include <vector>

#include "tcpfinger/params/config.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger {

/// MuJoCo's integrator (`<option integrator>`). MuJoCo 2.2.2's RK4 treats joint damping
/// explicitly, as tcpfinger does; its Euler and implicit integrators treat damping implicitly.
enum class MjcfIntegrator { kRk4, kEuler, kImplicit };
/// The integrators' names, as MuJoCo spells them (export-mjcf --integrator).
inline constexpr NamedValue<MjcfIntegrator> kMjcfIntegratorNames[] = {
    {MjcfIntegrator::kRk4, "RK4"},
    {MjcfIntegrator::kEuler, "Euler"},
    {MjcfIntegrator::kImplicit, "implicit"}};

/// How to export. The defaults give a model that reproduces tcpfinger's trajectory.
struct MjcfOptions {
  /// `<option timestep>`, s; 0: the config's simulation.step (the rk4 step, default 1e-4 s).
  double timestep = 0.0;
  MjcfIntegrator integrator = MjcfIntegrator::kRk4;
  /// Visual capsules along the links and a fingertip site (massless, no contacts). Off: the
  /// model has no geoms at all.
  bool visual_geoms = true;
  /// The command line, recorded as `<custom>` text `tcpfinger_command` (empty: not recorded).
  std::string command;
  /// The file that holds the recorded control sequence (RecordControl), if one is written beside
  /// the model: named in the notes and in the header comment. Empty: none.
  std::string ctrl_csv;
};

/// MuJoCo's name of an integrator: "RK4", "Euler" or "implicit".
const char* MjcfIntegratorName(MjcfIntegrator integrator);

/// The finger of `config` (which must be valid: LoadConfig or ValidateConfig) as MJCF text. The
/// header comment records the tcpfinger version, the source config file and the resolved config;
/// `<custom>` texts `tcpfinger_version`, `tcpfinger_source` (if the config has a file) and
/// `tcpfinger_command` (if given) hold them in the compiled model.
///
/// What MuJoCo cannot carry is appended to `notes` (if not null), one line each starting with
/// "warning: " (the exported model behaves differently: the paper model, a muscle, a non-force
/// input, an isometric run) or "note: " (what the user must do: drive ctrl with a time-varying
/// force profile, load the keyframe for a non-zero initial state).
///
/// Throws InputError if options.timestep is not positive and finite, and (from the equilibrium
/// search) if initial.equilibrium finds no equilibrium.
std::string ExportMjcf(const Config& config, const MjcfOptions& options,
                       std::vector<std::string>* notes = nullptr);

/// The tendon forces of a tcpfinger run as control sequences for the exported motors.
struct RecordedControl {
  std::vector<double> t;  ///< the run's output times, s (k * simulation.output_dt)
  /// each motor's column name: "ctrl" for one actuator, "ctrl_<name>" for each of several
  std::vector<std::string> names;
  /// per actuator, its tendon force F at t (the output column F or F_<name>, >= 0), N
  std::vector<std::vector<double>> ctrl;
  std::vector<std::string> warnings;  ///< the run's warnings (temperature limit crossed, ...)
  bool stopped_early = false;  ///< the run stopped at the temperature limit (samples up to it)
  std::string stop_reason;
  /// CSV text: the header "t,ctrl" (several actuators: "t,ctrl_<name>,..." in actuator order),
  /// then one row per sample, numbers in shortest round-trip form.
  std::string Csv() const;
};

/// Runs `config` (valid) with tcpfinger's own Simulate and records its tendon forces: the
/// columns t and F (F_<name> of each actuator) of `tcpfinger simulate`. Replaying ctrl (linearly
/// interpolated in t) into the exported motors reproduces a muscle-driven run in MuJoCo up to
/// that interpolation.
/// Throws SimulationError as Simulate does.
RecordedControl RecordControl(const Config& config);

}  // namespace tcpfinger
