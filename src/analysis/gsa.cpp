#include "tcpfinger/analysis/gsa.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <boost/random/sobol.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "tcpfinger/errors.hpp"

namespace tcpfinger::gsa {

namespace {

// a design holds at most this many coordinates (1 GiB of doubles)
constexpr long kMaxPoints = 1L << 27;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// an integer in [0, n): the high word of a 64 x 64-bit product (Lemire's map without the
// rejection step; its bias is below n / 2^64). std::uniform_int_distribution is not used: its
// algorithm is the library's, and the same seed must give the same numbers with every one
__extension__ typedef unsigned __int128 Wide;  // GCC's and Clang's 128-bit integer
std::uint64_t Below(std::mt19937_64& rng, std::uint64_t n) {
  return static_cast<std::uint64_t>((static_cast<Wide>(rng()) * n) >> 64);
}

// a [0, 1) double from the 53 high bits
double UnitDouble(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1p-53; }

// the linear matrix scramble of one coordinate: output digit k (k = 0 the most significant) is
// the parity of the input digits l <= k selected by row k of a random lower-triangular binary
// matrix with a unit diagonal; rows[k] holds row k as a mask in the integer's bit order
struct Scramble {
  std::uint64_t rows[64];
  std::uint64_t shift;

  explicit Scramble(std::mt19937_64& rng) {
    for (int k = 0; k < 64; ++k) {
      const std::uint64_t diagonal = std::uint64_t{1} << (63 - k);
      const std::uint64_t above = k == 0 ? 0 : ~((std::uint64_t{1} << (64 - k)) - 1);
      rows[k] = diagonal | (rng() & above);
    }
    shift = rng();
  }
  std::uint64_t operator()(std::uint64_t x) const {
    std::uint64_t out = 0;
    for (int k = 0; k < 64; ++k)
      out |= static_cast<std::uint64_t>(std::popcount(x & rows[k]) & 1) << (63 - k);
    return out ^ shift;
  }
};

bool IsPowerOfTwo(long n) { return n > 0 && (n & (n - 1)) == 0; }

void CheckInputs(int inputs, const std::string& what) {
  if (inputs < 1 || inputs > kMaxInputs)
    throw InputError(
        fmt::format("{}: {} inputs: expected 1 to {} parameters", what, inputs, kMaxInputs));
}

void CheckBootstrap(int bootstrap, const std::string& what) {
  if (bootstrap < 0 || bootstrap > kMaxBootstrap)
    throw InputError(fmt::format("{}: bootstrap {}: expected 0 (no intervals) to {} resamples",
                                 what, bootstrap, kMaxBootstrap));
}

void CheckPoints(long rows, int columns, const std::string& what) {
  if (rows > kMaxPoints / columns)
    throw InputError(fmt::format(
        "{}: the design would have {} runs of {} parameters: expected at most {} values in all",
        what, rows, columns, kMaxPoints));
}

void CheckValues(std::span<const double> y, long rows, const std::string& what) {
  if (static_cast<long>(y.size()) != rows)
    throw InputError(fmt::format("{}: {} values for a design of {} runs: expected one per run",
                                 what, y.size(), rows));
  for (std::size_t r = 0; r < y.size(); ++r)
    if (!std::isfinite(y[r]))
      throw InputError(
          fmt::format("{}: the value of run {} is {}: expected a finite number", what, r, y[r]));
}

// the 2.5 and 97.5 % quantiles of `v` (sorted in place; linear interpolation between order
// statistics, as NumPy's default)
std::pair<double, double> Interval95(std::vector<double>& v) {
  std::erase_if(v, [](double x) { return std::isnan(x); });
  if (v.empty()) return {kNaN, kNaN};
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double h = p * static_cast<double>(v.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  return {q(0.025), q(0.975)};
}

// the Sobol estimators over the base rows `rows` (all N, or a bootstrap resample)
struct SobolSums {
  const SobolDesign& d;
  std::span<const double> y;  // centred values
  long n;

  double A(long r) const { return y[r]; }
  double AB(int i, long r) const { return y[(1 + i) * n + r]; }
  double B(long r) const { return y[(1 + d.inputs) * n + r]; }
  double BA(int i, long r) const { return y[(2 + d.inputs + i) * n + r]; }

  // V, S_i, ST_i (and S_ij with second order) into out (D + D + D*D values)
  void Indices(std::span<const long> rows, std::vector<double>& first, std::vector<double>& total,
               std::vector<double>& second) const {
    const int D = d.inputs;
    const double m = static_cast<double>(rows.size());
    double sum = 0.0, sum2 = 0.0;
    for (long r : rows) {
      sum += A(r) + B(r);
      sum2 += A(r) * A(r) + B(r) * B(r);
    }
    const double mean = sum / (2.0 * m);
    const double var = sum2 / (2.0 * m) - mean * mean;
    first.assign(D, kNaN);
    total.assign(D, kNaN);
    second.assign(d.second_order ? static_cast<std::size_t>(D) * D : 0, kNaN);
    if (!(var > 0.0)) return;
    for (int i = 0; i < D; ++i) {
      double s1 = 0.0, st = 0.0;
      for (long r : rows) {
        s1 += B(r) * (AB(i, r) - A(r));
        const double e = A(r) - AB(i, r);
        st += e * e;
      }
      first[i] = s1 / m / var;
      total[i] = 0.5 * st / m / var;
    }
    if (!d.second_order) return;
    for (int i = 0; i < D; ++i)
      for (int j = i + 1; j < D; ++j) {
        double v = 0.0;
        for (long r : rows) v += BA(i, r) * AB(j, r) - A(r) * B(r);
        second[static_cast<std::size_t>(i) * D + j] = v / m / var - first[i] - first[j];
      }
  }
};

}  // namespace

Design ScrambledSobol(long n, int dimension, std::uint64_t seed) {
  if (n < 1 || dimension < 1 || dimension > static_cast<int>(2 * kMaxInputs + 1))
    throw InputError(
        fmt::format("sobol sequence: {} points of dimension {}: expected at least 1 "
                    "point of dimension 1 to {}",
                    n, dimension, 2 * kMaxInputs + 1));
  CheckPoints(n, dimension, "sobol sequence");
  std::mt19937_64 rng(seed);
  std::vector<Scramble> scramble;
  scramble.reserve(dimension);
  for (int j = 0; j < dimension; ++j) scramble.emplace_back(rng);
  Design out{static_cast<int>(n), dimension,
             std::vector<double>(static_cast<std::size_t>(n) * dimension)};
  // Boost's engine starts at the sequence's second point (it skips the zero point): point 0 is
  // the zero vector, so the first 2^m points are the whole net
  boost::random::sobol engine(static_cast<std::size_t>(dimension));
  for (long r = 0; r < n; ++r)
    for (int j = 0; j < dimension; ++j) {
      const std::uint64_t x = r == 0 ? 0 : engine();
      out.points[static_cast<std::size_t>(r) * dimension + j] = UnitDouble(scramble[j](x));
    }
  return out;
}

long SaltelliRows(const SobolDesign& d) {
  return d.samples * (d.second_order ? 2L * d.inputs + 2 : d.inputs + 2L);
}

Design SaltelliSample(const SobolDesign& d, const std::string& what) {
  CheckInputs(d.inputs, what);
  if (!IsPowerOfTwo(d.samples) || d.samples < 2 || d.samples > kMaxSobolSamples)
    throw InputError(fmt::format("{}: samples {}: expected a power of 2 from 2 to {}", what,
                                 d.samples, kMaxSobolSamples));
  const int D = d.inputs;
  const long n = d.samples;
  CheckPoints(SaltelliRows(d), D, what);
  const Design p = ScrambledSobol(n, 2 * D, d.seed);
  Design out{static_cast<int>(SaltelliRows(d)), D,
             std::vector<double>(static_cast<std::size_t>(SaltelliRows(d)) * D)};
  auto row = [&](long block, long r) { return out.points.data() + (block * n + r) * D; };
  for (long r = 0; r < n; ++r) {
    const double* a = p.points.data() + r * 2 * D;
    const double* b = a + D;
    std::copy(a, a + D, row(0, r));
    for (int i = 0; i < D; ++i) {
      std::copy(a, a + D, row(1 + i, r));
      row(1 + i, r)[i] = b[i];
    }
    std::copy(b, b + D, row(1 + D, r));
    if (d.second_order)
      for (int i = 0; i < D; ++i) {
        std::copy(b, b + D, row(2 + D + i, r));
        row(2 + D + i, r)[i] = a[i];
      }
  }
  return out;
}

SobolIndices SobolAnalyze(const SobolDesign& d, std::span<const double> y, int bootstrap,
                          std::uint64_t bootstrap_seed, const std::string& what) {
  CheckInputs(d.inputs, what);
  CheckBootstrap(bootstrap, what);
  CheckValues(y, SaltelliRows(d), what);
  const int D = d.inputs;
  const long n = d.samples;
  SobolIndices out;
  // centred by the mean over A and B: the estimators are unchanged in expectation and lose no
  // digits to a large mean
  double mean = 0.0;
  for (long r = 0; r < n; ++r) mean += y[r] + y[(1 + D) * n + r];
  mean /= 2.0 * static_cast<double>(n);
  std::vector<double> c(y.begin(), y.end());
  for (double& v : c) v -= mean;
  const SobolSums sums{d, c, n};
  std::vector<long> rows(n);
  std::iota(rows.begin(), rows.end(), 0L);
  std::vector<double> s1, st, s2;
  sums.Indices(rows, s1, st, s2);
  double var = 0.0;
  for (long r = 0; r < n; ++r) var += c[r] * c[r] + c[(1 + D) * n + r] * c[(1 + D) * n + r];
  out.mean = mean;
  out.variance = var / (2.0 * static_cast<double>(n));
  out.first.resize(D);
  out.total.resize(D);
  out.second.assign(s2.size(), Estimate{kNaN, kNaN, kNaN});
  for (int i = 0; i < D; ++i) {
    out.first[i] = {s1[i], s1[i], s1[i]};
    out.total[i] = {st[i], st[i], st[i]};
  }
  for (std::size_t k = 0; k < s2.size(); ++k) out.second[k] = {s2[k], s2[k], s2[k]};
  if (bootstrap == 0) return out;
  std::vector<std::vector<double>> b1(D), bt(D), b2(s2.size());
  std::mt19937_64 rng(bootstrap_seed);
  std::vector<double> r1, rt, r2;
  for (int b = 0; b < bootstrap; ++b) {
    for (long& r : rows) r = static_cast<long>(Below(rng, static_cast<std::uint64_t>(n)));
    sums.Indices(rows, r1, rt, r2);
    for (int i = 0; i < D; ++i) {
      b1[i].push_back(r1[i]);
      bt[i].push_back(rt[i]);
    }
    for (std::size_t k = 0; k < r2.size(); ++k) b2[k].push_back(r2[k]);
  }
  for (int i = 0; i < D; ++i) {
    std::tie(out.first[i].low, out.first[i].high) = Interval95(b1[i]);
    std::tie(out.total[i].low, out.total[i].high) = Interval95(bt[i]);
  }
  for (std::size_t k = 0; k < s2.size(); ++k)
    if (!std::isnan(out.second[k].value))
      std::tie(out.second[k].low, out.second[k].high) = Interval95(b2[k]);
  return out;
}

double MorrisDelta(int levels) {
  return static_cast<double>(levels) / (2.0 * static_cast<double>(levels - 1));
}

namespace {
void CheckMorris(const MorrisDesign& d, const std::string& what) {
  CheckInputs(d.inputs, what);
  if (d.trajectories < 2 || d.trajectories > 1000000)
    throw InputError(
        fmt::format("{}: trajectories {}: expected 2 to 1000000", what, d.trajectories));
  if (d.levels < 2 || d.levels > 1000 || d.levels % 2 != 0)
    throw InputError(
        fmt::format("{}: levels {}: expected an even number from 2 to 1000", what, d.levels));
  CheckPoints(static_cast<long>(d.trajectories) * (d.inputs + 1), d.inputs, what);
}
}  // namespace

Design MorrisSample(const MorrisDesign& d, const std::string& what) {
  CheckMorris(d, what);
  const int D = d.inputs;
  const int p = d.levels;
  const double delta = MorrisDelta(p);
  Design out{d.trajectories * (D + 1), D,
             std::vector<double>(static_cast<std::size_t>(d.trajectories) * (D + 1) * D)};
  std::mt19937_64 rng(d.seed);
  std::vector<int> order(D);
  std::vector<double> x(D);
  std::vector<int> direction(D);
  for (int t = 0; t < d.trajectories; ++t) {
    // a base point on the lower levels k / (p - 1), k < p / 2 (so x + Delta <= 1), a direction
    // per input and a random order of the inputs (Morris 1991)
    for (int j = 0; j < D; ++j) {
      const double base =
          static_cast<double>(Below(rng, static_cast<std::uint64_t>(p / 2))) / (p - 1);
      direction[j] = (rng() >> 63) != 0 ? 1 : -1;
      x[j] = direction[j] > 0 ? base : base + delta;
    }
    std::iota(order.begin(), order.end(), 0);
    for (int k = D - 1; k > 0; --k)
      std::swap(order[k], order[Below(rng, static_cast<std::uint64_t>(k + 1))]);
    double* row = out.points.data() + static_cast<std::size_t>(t) * (D + 1) * D;
    std::copy(x.begin(), x.end(), row);
    for (int s = 0; s < D; ++s) {
      const int j = order[s];
      x[j] += direction[j] * delta;
      row += D;
      std::copy(x.begin(), x.end(), row);
    }
  }
  return out;
}

MorrisIndices MorrisAnalyze(const MorrisDesign& d, const Design& design, std::span<const double> y,
                            int bootstrap, std::uint64_t bootstrap_seed, const std::string& what) {
  CheckMorris(d, what);
  CheckBootstrap(bootstrap, what);
  const int D = d.inputs;
  const int r = d.trajectories;
  if (design.columns != D || design.rows != r * (D + 1))
    throw InputError(fmt::format("{}: a design of {} x {} points for {} trajectories of {} inputs",
                                 what, design.rows, design.columns, r, D));
  CheckValues(y, design.rows, what);
  MorrisIndices out;
  out.effects.assign(static_cast<std::size_t>(r) * D, kNaN);
  for (int t = 0; t < r; ++t)
    for (int s = 0; s < D; ++s) {
      const int a = t * (D + 1) + s;
      int moved = -1;
      for (int j = 0; j < D; ++j)
        if (design.at(a + 1, j) != design.at(a, j)) {
          if (moved >= 0)
            throw InputError(
                fmt::format("{}: rows {} and {} differ in more than one input: not a Morris design",
                            what, a, a + 1));
          moved = j;
        }
      if (moved < 0 || !std::isnan(out.effects[static_cast<std::size_t>(t) * D + moved]))
        throw InputError(fmt::format(
            "{}: trajectory {} does not move each input once: not a Morris design", what, t));
      const double step = design.at(a + 1, moved) - design.at(a, moved);
      out.effects[static_cast<std::size_t>(t) * D + moved] = (y[a + 1] - y[a]) / step;
    }
  // mu, mu*, sigma over the trajectories `rows`
  auto stats = [&](std::span<const int> rows, std::vector<double>& mu, std::vector<double>& mus,
                   std::vector<double>& sigma) {
    mu.assign(D, 0.0);
    mus.assign(D, 0.0);
    sigma.assign(D, 0.0);
    const double m = static_cast<double>(rows.size());
    for (int j = 0; j < D; ++j) {
      for (int t : rows) {
        const double e = out.effects[static_cast<std::size_t>(t) * D + j];
        mu[j] += e;
        mus[j] += std::abs(e);
      }
      mu[j] /= m;
      mus[j] /= m;
      for (int t : rows) {
        const double e = out.effects[static_cast<std::size_t>(t) * D + j] - mu[j];
        sigma[j] += e * e;
      }
      sigma[j] = std::sqrt(sigma[j] / (m - 1.0));
    }
  };
  std::vector<int> rows(r);
  std::iota(rows.begin(), rows.end(), 0);
  std::vector<double> mu, mus, sigma;
  stats(rows, mu, mus, sigma);
  out.mu.resize(D);
  out.mu_star.resize(D);
  out.sigma.resize(D);
  for (int j = 0; j < D; ++j) {
    out.mu[j] = {mu[j], mu[j], mu[j]};
    out.mu_star[j] = {mus[j], mus[j], mus[j]};
    out.sigma[j] = {sigma[j], sigma[j], sigma[j]};
  }
  if (bootstrap == 0) return out;
  std::vector<std::vector<double>> bm(D), bs(D), bg(D);
  std::mt19937_64 rng(bootstrap_seed);
  for (int b = 0; b < bootstrap; ++b) {
    for (int& t : rows) t = static_cast<int>(Below(rng, static_cast<std::uint64_t>(r)));
    stats(rows, mu, mus, sigma);
    for (int j = 0; j < D; ++j) {
      bm[j].push_back(mu[j]);
      bs[j].push_back(mus[j]);
      bg[j].push_back(sigma[j]);
    }
  }
  for (int j = 0; j < D; ++j) {
    std::tie(out.mu[j].low, out.mu[j].high) = Interval95(bm[j]);
    std::tie(out.mu_star[j].low, out.mu_star[j].high) = Interval95(bs[j]);
    std::tie(out.sigma[j].low, out.sigma[j].high) = Interval95(bg[j]);
  }
  return out;
}

Design ScaleToBounds(const Design& unit, std::span<const double> low, std::span<const double> high,
                     const std::string& what) {
  if (static_cast<int>(low.size()) != unit.columns || static_cast<int>(high.size()) != unit.columns)
    throw InputError(fmt::format("{}: bounds for {} and {} parameters: expected {} pairs", what,
                                 low.size(), high.size(), unit.columns));
  for (int j = 0; j < unit.columns; ++j)
    if (!std::isfinite(low[j]) || !std::isfinite(high[j]) || !(low[j] < high[j]))
      throw InputError(
          fmt::format("{}: bounds of parameter {}: [{}, {}]: expected finite "
                      "numbers with low < high",
                      what, j, low[j], high[j]));
  Design out = unit;
  for (int r = 0; r < unit.rows; ++r)
    for (int j = 0; j < unit.columns; ++j) {
      double& x = out.points[static_cast<std::size_t>(r) * unit.columns + j];
      x = low[j] + x * (high[j] - low[j]);
    }
  return out;
}

std::vector<int> RankDescending(std::span<const double> key) {
  std::vector<int> order(key.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (std::isnan(key[a])) return false;
    if (std::isnan(key[b])) return true;
    return key[a] > key[b];
  });
  return order;
}

}  // namespace tcpfinger::gsa
