#pragma once
/// @file config.hpp
/// The whole description of a run, read from TOML (docs/config.md is the reference). One plain
/// struct per TOML table; unknown keys are errors; every value is checked at load time.

#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tcpfinger/params/contact.hpp"
#include "tcpfinger/params/controller.hpp"
#include "tcpfinger/params/finger.hpp"
#include "tcpfinger/params/input.hpp"
#include "tcpfinger/params/muscle.hpp"

namespace tcpfinger {

enum class Solver { kRk45, kRk4, kBdf, kRosenbrock };

struct InitialState {
  Eigen::Vector3d q{0.0, 0.0, 0.0};   ///< rad
  Eigen::Vector3d dq{0.0, 0.0, 0.0};  ///< rad/s
  /// start at rest in static equilibrium under the t = 0 input (q is the Newton start, dq = 0)
  bool equilibrium = false;
};

struct SimulationOptions {
  double duration = 1.0;                ///< s (required in a config file)
  double output_dt = 1e-3;              ///< s
  Solver solver = Solver::kRosenbrock;  ///< the default by measurement (docs/benchmarks.md, "The
                                        ///< default solver")
  double rtol = 1e-8;
  double atol = 1e-10;
  double step = 1e-4;     ///< rk4 step, s
  double max_step = 0.0;  ///< rk45 / bdf largest step, s; 0 = no limit
  double max_steps =
      2e7;  ///< a run that needs more solver steps stops (exit code 3); 2e7 is ~15 s of CPU
  /// a run that needs more work stops (exit code 3): work counted from what the steps did
  /// (right-hand sides, Jacobians, LU factorisations, event samples) in units of about 1 s of
  /// CPU on the reference machine, the same for every solver and on every machine
  double max_work = 15.0;
  bool isometric = false;  ///< hold the finger at initial.q (blocked-force experiment)
};

/// The most output samples a run may have (simulation.output_dt, the sample times of a fit
/// experiment or of simulate(config, times) in Python): 5e7 rows, a 10 GB CSV.
inline constexpr std::size_t kMaxOutputSamples = 50'000'000;

/// The most actuators a finger may have ([[actuator]] tables).
inline constexpr int kMaxActuators = 4;
/// The most state variables a run may have (model/state.hpp's fixed capacity): q, q', W_tendon,
/// E_damp, and each actuator's E_elec, E_loss, W_active and its muscle's states.
inline constexpr int kMaxStates = 24;

/// One actuator: a tendon, the muscle that pulls it and the muscle's input (docs/actuators.md).
struct ActuatorParams {
  std::string name;  ///< [A-Za-z][A-Za-z0-9_]*: the suffix of its output columns (F_<name>)
  TendonParams tendon;
  MuscleParams muscle;
  InputSpec input;
};

struct Config {
  FingerParams finger;
  /// The first actuator: its tendon, muscle and input (the [tendon], [muscle] and [input]
  /// tables, or the first [[actuator]] table)
  TendonParams tendon;
  MuscleParams muscle;
  InputSpec input;
  /// The first actuator's name when the config gives its actuators as [[actuator]] tables;
  /// empty for the single-actuator form [tendon] / [muscle] / [input]
  std::string actuator_name;
  /// The actuators after the first (the second [[actuator]] table first); empty for one
  std::vector<ActuatorParams> more_actuators;
  InitialState initial;
  SimulationOptions simulation;
  /// a feedback law instead of the open-loop input profile (then `input` holds only its
  /// quantity, controller.quantity, and a zero profile)
  ControllerParams controller;
  std::vector<ObjectParams> objects;  ///< [[object]] tables (at most kMaxObjects)
  ContactParams contact;              ///< [contact]: read when there are objects
  std::filesystem::path source;       ///< the file it was read from (empty if built in code)
  /// the keys the file (and --set) gave, e.g. "finger.lengths"; empty for a config built in
  /// code. PlausibilityWarnings looks only at these: a default follows from them.
  std::set<std::string> keys_given;

  /// The config gives its actuators as [[actuator]] tables (then every actuator has a name).
  bool actuator_form() const { return !actuator_name.empty() || !more_actuators.empty(); }
  int num_actuators() const { return 1 + static_cast<int>(more_actuators.size()); }
};

/// Actuator i of the config (0: the first, from Config::tendon, muscle, input), as a copy.
ActuatorParams ActuatorOf(const Config& config, int i);

/// The number of states a muscle model has (model/muscle.hpp: MuscleModel::num_states): 0 for
/// a force input, 1 for the thermal muscle (0 with a temperature input), the order of a
/// transfer function.
int MuscleStateCount(const MuscleParams& muscle, Quantity quantity);

/// Reads and checks a config file; throws InputError naming file, line, key and expectation.
Config LoadConfig(const std::filesystem::path& path);

/// Parses TOML text. `source` names the file in messages and anchors relative paths.
Config ParseConfig(const std::string& text, const std::filesystem::path& source);

/// A violated physical constraint: the config key (e.g. "finger.masses[1]") and the message.
struct Violation {
  std::string key;
  std::string message;
};

/// Checks a config's values (ranges and cross-key constraints); nullopt if all is well.
std::optional<Violation> FindViolation(const Config& config);

/// Values that are valid but implausible for a finger and its muscle: the mistakes of a first
/// hour (lengths in mm, masses in g, angles in degrees, temperatures in kelvin), one line each
/// naming the key, the value and the likely unit mistake, e.g. "finger.lengths: [50, 30, 22] m
/// is a 102 m finger; mm? use [0.05, 0.03, 0.022]". The CLI prints them as warnings, or refuses
/// the config with --strict.
std::vector<std::string> PlausibilityWarnings(const Config& config);

/// Throws InputError("<context>: <key>: <message>") if FindViolation finds anything.
void ValidateConfig(const Config& config, const std::string& context);

/// `s` as a TOML basic string: quotes, backslashes and control characters escaped.
std::string TomlQuote(const std::string& s);

/// `s` with its control characters shown escaped (`\n`, `\r`, `\t`, `\u001b`): for one-line
/// messages and for comment lines in written files (a file name may hold a newline).
std::string EscapeControl(const std::string& s);

/// The complete, resolved config as TOML that LoadConfig reads back to the same values (file
/// paths absolute). Without `file_paths` the file-path keys are left out: the text then says
/// what decides a run whatever the machine's folders (with the CSV data in the profile points).
std::string ToToml(const Config& config, bool file_paths = true);

/// A numeric config value by its path with 0-based array indices, e.g. "finger.stiffness[0]"
/// (kt1, MCP) or "muscle.heat_loss". An array path without an index ("finger.damping") is one
/// value shared by all elements: Set writes every element, Get reads element 0.
/// Both throw InputError naming the path for unknown paths; Set also for a value that is not
/// finite (inf, nan), as a config file and --set refuse them.
double GetConfigValue(const Config& config, const std::string& path);
void SetConfigValue(Config& config, const std::string& path, double value);

/// Why the value at `path` cannot change a simulation of `config` (a muscle key with a force
/// input, a transfer-function key on a thermal muscle, an input key that the profile type does
/// not read, rk4's step with an adaptive solver, ...), or nullopt if it can. For warnings on
/// --set and on sweep and sensitivity parameters.
std::optional<std::string> UnusedConfigValue(const Config& config, const std::string& path);

/// True if the two config paths write a common value: "finger.damping" and
/// "finger.damping[1]", or the same path twice.
bool ConfigPathsOverlap(const std::string& a, const std::string& b);

/// Every numeric path that ConfigValue accepts (for messages and docs). The keys of the
/// [[object]] tables are not among them (they are not settable by path).
std::vector<std::string> ConfigValuePaths();

/// The key a value path names: "finger.lengths[1]" -> "finger.lengths", "object[0].center[1]"
/// -> "object[0].center" (the form of Config::keys_given).
std::string ConfigKeyOf(const std::string& path);

}  // namespace tcpfinger
