#pragma once
/// @file gsa.hpp
/// Global sensitivity analysis of any function of D inputs on a box: variance-based (Sobol)
/// indices from Saltelli's sampling scheme on a scrambled Sobol sequence, and Morris's
/// elementary effects (docs/sensitivity.md). Pure functions of their arguments and the seed: the
/// designs are point sets in the unit cube (scaled to the bounds by ScaleToBounds), the caller
/// evaluates the function at every point in any order, on any number of threads, and passes the
/// values back in the design's row order; the same seed gives the same numbers everywhere.
///
/// Sobol (Saltelli 2010, "Variance based sensitivity analysis of model output", Comput. Phys.
/// Commun. 181:259-270): with two independent N-point matrices A and B and A_B^i (A with its
/// column i from B), V = Var(f), first-order S_i = mean(f(B) (f(A_B^i) - f(A))) / V (Saltelli
/// 2010's estimator) and total ST_i = mean((f(A) - f(A_B^i))^2) / (2 V) (Jansen 1999). With
/// second-order indices also B_A^i (B with its column i from A) and S_ij = mean(f(B_A^i)
/// f(A_B^j) - f(A) f(B)) / V - S_i - S_j (Saltelli 2002). 95 % intervals: percentiles of the
/// indices over bootstrap resamples of the N rows.
///
/// Morris (Morris 1991; Campolongo, Cariboni & Saltelli 2007 for mu*): r trajectories of D + 1
/// points on a p-level grid of the unit cube, each step moving one input by Delta = p / (2 (p -
/// 1)); an elementary effect EE_i = (f(x + Delta e_i) - f(x)) / Delta is per unit of the input's
/// range (the input scaled to [0, 1]), so effects of inputs with different units compare. mu,
/// mu* = mean |EE| and sigma (sample standard deviation) with 95 % bootstrap intervals over the
/// trajectories.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tcpfinger::gsa {

/// The largest number of inputs (the Sobol sequence's dimension 2 D is at most 3666, the
/// direction numbers Boost.Random carries: Joe & Kuo 2008).
inline constexpr int kMaxInputs = 1833;
/// The largest base sample count N of a Sobol design (2^24 rows of A alone).
inline constexpr long kMaxSobolSamples = 1L << 24;
/// The largest number of bootstrap resamples.
inline constexpr int kMaxBootstrap = 100000;

/// A rectangular design: `rows` points of `columns` coordinates, row-major.
struct Design {
  int rows = 0;
  int columns = 0;
  std::vector<double> points;  ///< rows x columns, row-major
  double at(int r, int c) const { return points[static_cast<std::size_t>(r) * columns + c]; }
};

/// The first `n` points (n >= 1) of the `dimension`-dimensional Sobol sequence (Joe-Kuo
/// direction numbers; the point 0 included, so n = 2^m points are a (t, m, s)-net), scrambled by
/// a random linear matrix scramble and a random digital shift drawn from `seed` (Matousek 1998;
/// the scheme SciPy's qmc.Sobol uses): every point is uniform on [0, 1)^dimension and the set
/// keeps the net's balance. InputError for n < 1 or a dimension outside 1..2 kMaxInputs.
Design ScrambledSobol(long n, int dimension, std::uint64_t seed);

/// Saltelli's design for D inputs and N base samples (a power of 2, 2 .. kMaxSobolSamples):
/// rows A (N), then for each i A_B^i (N each), then B (N), then with `second_order` for each i
/// B_A^i (N each): N (D + 2) rows, N (2 D + 2) with second order, in the unit cube. A and B are
/// the first and last D coordinates of one 2D-dimensional scrambled Sobol set.
struct SobolDesign {
  int inputs = 0;
  long samples = 0;
  bool second_order = false;
  std::uint64_t seed = 0;
};
/// Checks the design (InputError "<what>: ..." naming the field) and returns its points.
Design SaltelliSample(const SobolDesign& d, const std::string& what = "Sobol");
/// Rows a Saltelli design has: N (D + 2), or N (2 D + 2) with second order.
long SaltelliRows(const SobolDesign& d);

/// An estimate with its 95 % bootstrap interval.
struct Estimate {
  double value = 0.0;
  double low = 0.0;
  double high = 0.0;
};

struct SobolIndices {
  std::vector<Estimate> first;  ///< S_i
  std::vector<Estimate> total;  ///< ST_i
  /// S_ij for i < j at second[i * D + j] (with second order; empty otherwise); the entries with
  /// i >= j are NaN.
  std::vector<Estimate> second;
  double mean = 0.0;      ///< of f over A and B
  double variance = 0.0;  ///< of f over A and B (the denominator V)
};

/// The indices from the function's values `y` at SaltelliSample(d)'s rows, in its order, with
/// `bootstrap` resamples (0: no intervals, low = high = value) drawn from `bootstrap_seed`.
/// InputError for a wrong length or a value that is not finite (naming the row); a constant
/// function (V = 0) gives NaN indices.
SobolIndices SobolAnalyze(const SobolDesign& d, std::span<const double> y, int bootstrap = 1000,
                          std::uint64_t bootstrap_seed = 0, const std::string& what = "Sobol");

/// Morris's design: `trajectories` (r >= 2) of D + 1 points on a grid of `levels` (p even, 2 ..
/// 1000) levels, in the unit cube.
struct MorrisDesign {
  int inputs = 0;
  int trajectories = 0;
  int levels = 4;
  std::uint64_t seed = 0;
};
/// Checks the design and returns r (D + 1) points: trajectory t's rows t (D + 1) .. t (D + 1) + D.
Design MorrisSample(const MorrisDesign& d, const std::string& what = "Morris");
/// The grid step Delta = p / (2 (p - 1)) of a design with p levels.
double MorrisDelta(int levels);

struct MorrisIndices {
  std::vector<Estimate> mu;       ///< mean of EE_i
  std::vector<Estimate> mu_star;  ///< mean of |EE_i|
  std::vector<Estimate> sigma;    ///< sample standard deviation of EE_i
  /// the elementary effects, trajectories x inputs, row-major (per unit of the scaled input)
  std::vector<double> effects;
};

/// The indices from the values `y` at `design`'s rows (the design MorrisSample(d) returned: the
/// direction of each step is read from it), with `bootstrap` resamples of the trajectories.
MorrisIndices MorrisAnalyze(const MorrisDesign& d, const Design& design, std::span<const double> y,
                            int bootstrap = 1000, std::uint64_t bootstrap_seed = 0,
                            const std::string& what = "Morris");

/// The unit-cube points mapped to the box [low_i, high_i] (x = low + u (high - low)); InputError
/// "<what>: bounds ..." for a bound that is not finite or low >= high, or a count that is not
/// the design's.
Design ScaleToBounds(const Design& unit, std::span<const double> low, std::span<const double> high,
                     const std::string& what);

/// The seed of the bootstrap resamples of a design drawn from `seed` (the commands' and Python's
/// rule: one seed gives the design and its intervals).
constexpr std::uint64_t BootstrapSeed(std::uint64_t seed) { return seed ^ 0x9e3779b97f4a7c15ULL; }

/// The order of the inputs by decreasing `key` (NaN last; ties by index).
std::vector<int> RankDescending(std::span<const double> key);

}  // namespace tcpfinger::gsa
