#pragma once
/// @file sweep.hpp
/// Parameter sweeps: a full grid, uniform random samples or a Latin hypercube over parameter
/// ranges, one run (and one CSV row) per sample, in parallel and shardable (plan.hpp).
/// The [sweep] TOML table is documented in docs/analysis.md.
///
/// Sample i depends only on (spec, i): random samples use SplitMix64 of a hash of
/// (seed, i, parameter); the Latin hypercube uses one seeded permutation of the strata per
/// parameter (Fisher-Yates driven by SplitMix64 of (seed, parameter)) and a SplitMix64 jitter
/// per (seed, i, parameter). No std:: distribution is used, so the samples are the same on every
/// platform and standard library.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/io/measured.hpp"
#include "tcpfinger/params/plan_table.hpp"
#include "tcpfinger/random.hpp"

namespace tcpfinger::analysis {

// the [sweep] table's types (params/plan_table.hpp), as analysis names them
using tcpfinger::Spacing;
using tcpfinger::SweepMethod;
using tcpfinger::SweepParameter;

struct SweepSpec {
  SweepMethod method = SweepMethod::kLhs;
  std::vector<SweepParameter> parameters;
  long samples = 0;        ///< random / lhs: number of runs
  std::uint64_t seed = 1;  ///< random / lhs
  std::vector<std::string> outputs;
  std::filesystem::path experiment;  ///< resolved; empty if none
  std::string experiment_time_column = "t";
  /// as given, else as the experiment's header writes it ("q1 [deg]"), else rad
  AngleUnit experiment_angle_unit = AngleUnit::kRad;
  /// the experiment as read and checked when the spec was read (shared by copies of the spec);
  /// null with no experiment, or for a spec built by hand (then it is read when the plan runs)
  std::shared_ptr<const Experiment> experiment_data;
  /// what looks wrong in the experiment but was read (angle columns beyond a full turn with no
  /// unit given: degrees?), one line each
  std::vector<std::string> warnings;
  double step_budget = 100.0;  ///< a run may take this many times the nominal run's steps per
                               ///< simulated second; 0 = off
};

const char* SweepMethodName(SweepMethod m);

/// The sweep of a config's [sweep] table (read and checked with the config, with any --set):
/// checks what needs the model (every parameter path names a value of it, the outputs are
/// columns of its runs) and loads the experiment. Throws InputError "file:line:col:
/// sweep.<key>: what was expected", or "<file>: missing [sweep] table: ..." without one.
SweepSpec MakeSweepSpec(const Config& config);
/// MakeSweepSpec of `base` with the [sweep] table of the config file `config_file`, or of the
/// TOML text `text` (`source` names it and anchors a relative experiment path).
SweepSpec ReadSweepSpec(const std::filesystem::path& config_file, const Config& base);
SweepSpec ParseSweepSpec(const std::string& text, const std::filesystem::path& source,
                         const Config& base);

/// Appends the files a sweep reads, for CheckOutputs (io/files.hpp): the config and its CSVs
/// (params/config_files.hpp) and the experiment file of `spec` (sweep.experiment).
void AddSweepInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                    const Config& base, const SweepSpec& spec);

/// The sample points of a sweep. Building it costs O(samples x parameters) for a Latin
/// hypercube (the permutations) and nothing otherwise; Sample() is thread-safe.
class SweepDesign {
 public:
  explicit SweepDesign(const SweepSpec& spec);
  long size() const { return size_; }
  /// Parameter values of run i, 0 <= i < size(), in the order of spec.parameters.
  std::vector<double> Sample(long i) const;
  /// Unit-cube coordinates in [0, 1) of random / lhs run i (before the ranges are applied).
  std::vector<double> UnitSample(long i) const;

 private:
  SweepSpec spec_;
  long size_ = 0;
};

/// A keyed pseudo-random permutation of [0, n), evaluated at one index in O(1) memory: a
/// 4-round Feistel network on the smallest even number of bits that covers n, keyed by (seed,
/// key), cycle-walking until the image falls in [0, n). The Latin hypercube's strata.
std::uint64_t PermuteIndex(std::uint64_t i, std::uint64_t n, std::uint64_t seed, std::uint64_t key);

/// `base` with the sample's values written with SetConfigValue (an array path without an index
/// sets every element).
Config ApplySample(const Config& base, const SweepSpec& spec, const std::vector<double>& values);

/// Runs the sweep's runs in options.shard. `context` names the config in messages.
RunTable RunSweep(const Config& base, const SweepSpec& spec, const ParallelOptions& options,
                  const std::string& context);

}  // namespace tcpfinger::analysis
