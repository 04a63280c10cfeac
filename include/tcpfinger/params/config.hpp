#pragma once
/// @file config.hpp
/// The whole description of a run, read from TOML (docs/config.md is the reference). One plain
/// struct per TOML table; unknown keys are errors; every value is checked at load time.

#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tcpfinger/params/contact.hpp"
#include "tcpfinger/params/controller.hpp"
#include "tcpfinger/params/finger.hpp"
#include "tcpfinger/params/fit_table.hpp"
#include "tcpfinger/params/input.hpp"
#include "tcpfinger/params/muscle.hpp"
#include "tcpfinger/params/plan_table.hpp"
#include "tcpfinger/params/tune_table.hpp"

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
  /// The actuators, at least one (docs/actuators.md): each its tendon, muscle and input. The
  /// single-actuator form of a file ([tendon], [muscle] and [input]) is element 0 with an empty
  /// name; in the [[actuator]] form every element is one table, named.
  std::vector<ActuatorParams> actuators{ActuatorParams{}};
  InitialState initial;
  SimulationOptions simulation;
  /// a feedback law instead of the first actuator's open-loop input profile (then its `input`
  /// holds only its quantity, controller.quantity, and a zero profile)
  ControllerParams controller;
  std::vector<ObjectParams> objects;  ///< [[object]] tables (at most kMaxObjects)
  ContactParams contact;              ///< [contact]: read when there are objects
  std::filesystem::path source;       ///< the file it was read from (empty if built in code)
  /// the keys the file (and --set) gave, e.g. "finger.lengths"; empty for a config built in
  /// code. PlausibilityWarnings looks only at these: a default follows from them.
  std::set<std::string> keys_given;
  /// The analysis tables: read and checked with the config, settable by --set, used by the
  /// commands fit, sweep, sensitivity and tune (each checks what needs the model), and not
  /// part of the run record (ToToml; AnalysisTableToml writes one)
  FitTable fit;
  SweepTable sweep;
  SensitivityTable sensitivity;
  TuneTable tune;
  /// where the file gave each key, "file:line:col" by key path ("sweep.outputs[1]",
  /// "fit.experiment[0]"), for the messages of checks after reading (WhereGiven); null for a
  /// config built in code
  std::shared_ptr<const std::map<std::string, std::string>> key_positions;

  /// The config gives its actuators as [[actuator]] tables (then every actuator has a name).
  bool actuator_form() const {
    return actuators.size() > 1 || (actuators.size() == 1 && !actuators.front().name.empty());
  }
  int num_actuators() const { return static_cast<int>(actuators.size()); }
};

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
/// The value at `path` from its text, as `--set path=text` gives it: a number for a numeric key
/// (as SetConfigValue), one of the names of a choice key (`simulation.solver` = `bdf`), `true`
/// or `false` for a flag, the text itself for a string key. A file key is not settable this way.
/// Throws InputError naming the path and what was expected.
void SetConfigText(Config& config, const std::string& path, const std::string& text);
/// Whether `path` names a numeric key (or no key: unknown paths count as numeric, so that a
/// value's number check comes first); false for a choice, flag or string key.
bool IsNumericConfigPath(const std::string& path);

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

/// "file:line:col" where the config's file gave `path` ("sweep.outputs[1]"), or else the
/// closest enclosing key or table it gave ("sweep.outputs", "sweep"); the file's name when it
/// gave none of them (or "config" for a config built in code).
std::string WhereGiven(const Config& config, const std::string& path);
/// The path of the entry `name` of a table of names at `path` ("fit.weights.q1"; a name that
/// is no bare TOML key in quotes: `fit.experiment[0].set."finger.damping[0]"`), as messages
/// and WhereGiven name it.
std::string EntryPath(const std::string& path, const std::string& name);
/// The analysis table `table` ("fit", "sweep", "sensitivity" or "tune") as resolved, as TOML
/// that LoadConfig reads back to the same table (file paths absolute), or "" if the config has
/// none: for the records and reports of those commands.
std::string AnalysisTableToml(const Config& config, const std::string& table);
/// `base` with its analysis table `table` ("fit", "sweep", "sensitivity" or "tune") read from
/// the TOML `text` as LoadConfig reads it (the text's other tables are not read; without the
/// table the result has none), checked, with the text's positions. `source` names the text in
/// messages and anchors relative paths. Throws InputError "file:line:col: key: ...".
Config WithAnalysisTable(const Config& base, const std::string& table, const std::string& text,
                         const std::filesystem::path& source);
/// `config` without its analysis tables: what a run reads (sweep and fit copy configs per run).
Config ModelOnly(const Config& config);
/// Whether `path` names a value of an analysis table ("sweep.samples"), not of the model.
bool IsAnalysisPath(const std::string& path);

/// The key a value path names: "finger.lengths[1]" -> "finger.lengths", "object[0].center[1]"
/// -> "object[0].center" (the form of Config::keys_given).
std::string ConfigKeyOf(const std::string& path);

}  // namespace tcpfinger
