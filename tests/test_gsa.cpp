// Global sensitivity estimators (analysis/gsa.hpp) against exact indices: the Ishigami function
// (a = 7, b = 0.1) and the Sobol G function, whose variance decompositions are known in closed
// form; linear and product functions for Morris's elementary effects; the scrambled Sobol set's
// net property (every 1-D and 2-D elementary interval holds its share of points exactly).

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "tcpfinger/analysis/gsa.hpp"
#include "tcpfinger/errors.hpp"

namespace tcpfinger::gsa {
namespace {

constexpr double kPi = std::numbers::pi;

double Ishigami(const double* x) {
  const double a = 7.0, b = 0.1;
  return std::sin(x[0]) + a * std::sin(x[1]) * std::sin(x[1]) +
         b * std::pow(x[2], 4) * std::sin(x[0]);
}

// the exact decomposition of the Ishigami function on [-pi, pi]^3 (derived in docs/sensitivity.md):
// V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8, V3 = 0, V13 = 8 b^2 pi^8 / 225, V12 = V23 = 0
struct IshigamiExact {
  double v1, v2, v13, v;
  IshigamiExact() {
    const double a = 7.0, b = 0.1, p4 = std::pow(kPi, 4), p8 = std::pow(kPi, 8);
    v1 = 0.5 * (1.0 + b * p4 / 5.0) * (1.0 + b * p4 / 5.0);
    v2 = a * a / 8.0;
    v13 = 8.0 * b * b * p8 / 225.0;
    v = v1 + v2 + v13;
  }
  std::vector<double> first() const { return {v1 / v, v2 / v, 0.0}; }
  std::vector<double> total() const { return {(v1 + v13) / v, v2 / v, v13 / v}; }
};

std::vector<double> Evaluate(const Design& d, const std::function<double(const double*)>& f) {
  std::vector<double> y(d.rows);
  for (int r = 0; r < d.rows; ++r)
    y[r] = f(d.points.data() + static_cast<std::size_t>(r) * d.columns);
  return y;
}

SobolIndices IshigamiSobol(long n, std::uint64_t seed, bool second = false, int bootstrap = 500) {
  const SobolDesign d{3, n, second, seed};
  const std::vector<double> lo(3, -kPi), hi(3, kPi);
  const Design x = ScaleToBounds(SaltelliSample(d), lo, hi, "test");
  return SobolAnalyze(d, Evaluate(x, Ishigami), bootstrap, seed + 1);
}

TEST(ScrambledSobol, EveryElementaryIntervalHoldsItsShare) {
  // 2^m points: a (t, m, s)-net. Each coordinate alone is a (0, m, 1)-net (one point in each of
  // the 2^m intervals of length 2^-m); the first two Sobol coordinates are a (0, m, 2)-net (one
  // point in each box of 2^-i x 2^-(m-i)). The scramble keeps both (Matousek 1998)
  const int m = 9;
  const long n = 1L << m;
  for (std::uint64_t seed : {0ULL, 7ULL, 12345ULL}) {
    const Design p = ScrambledSobol(n, 6, seed);
    for (int j = 0; j < 6; ++j) {
      std::vector<int> count(n, 0);
      for (long r = 0; r < n; ++r) ++count[static_cast<long>(p.at(r, j) * n)];
      for (long k = 0; k < n; ++k) ASSERT_EQ(count[k], 1) << "seed " << seed << " dim " << j;
    }
    for (int i = 0; i <= m; ++i) {
      const long nx = 1L << i, ny = 1L << (m - i);
      std::vector<int> count(n, 0);
      for (long r = 0; r < n; ++r)
        ++count[static_cast<long>(p.at(r, 0) * nx) * ny + static_cast<long>(p.at(r, 1) * ny)];
      for (long k = 0; k < n; ++k) ASSERT_EQ(count[k], 1) << "seed " << seed << " split " << i;
    }
  }
}

TEST(ScrambledSobol, DeterministicForASeedAndAPrefixOfLongerSets) {
  const Design a = ScrambledSobol(64, 4, 3), b = ScrambledSobol(256, 4, 3),
               c = ScrambledSobol(64, 4, 4);
  for (int r = 0; r < 64; ++r)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(a.at(r, j), b.at(r, j));
  int same = 0;
  for (int r = 0; r < 64; ++r) same += a.at(r, 0) == c.at(r, 0);
  EXPECT_EQ(same, 0) << "another seed, another scramble";
  for (double x : b.points) {
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
}

TEST(SaltelliSample, BlocksAreAThenABThenBThenBA) {
  const SobolDesign d{3, 8, true, 1};
  const Design x = SaltelliSample(d);
  ASSERT_EQ(x.rows, 8 * (2 * 3 + 2));
  ASSERT_EQ(SaltelliRows(d), x.rows);
  auto at = [&](int block, int r, int j) { return x.at(block * 8 + r, j); };
  for (int r = 0; r < 8; ++r)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(at(1 + i, r, j), j == i ? at(4, r, j) : at(0, r, j));  // A_B^i
        EXPECT_EQ(at(5 + i, r, j), j == i ? at(0, r, j) : at(4, r, j));  // B_A^i
      }
  // A and B are independent halves of one set: no coordinate coincides
  for (int r = 1; r < 8; ++r)
    for (int j = 0; j < 3; ++j) EXPECT_NE(at(0, r, j), at(4, r, j));
}

TEST(Sobol, IshigamiIndicesWithinTheirIntervalsAndClose) {
  const IshigamiExact exact;
  const SobolIndices s = IshigamiSobol(1L << 13, 11, true);
  const std::vector<double> s1 = exact.first(), st = exact.total();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.first[i].value, s1[i], 0.02) << i;
    EXPECT_NEAR(s.total[i].value, st[i], 0.02) << i;
    EXPECT_LE(s.first[i].low, s1[i]) << i;
    EXPECT_GE(s.first[i].high, s1[i]) << i;
    EXPECT_LE(s.total[i].low, st[i]) << i;
    EXPECT_GE(s.total[i].high, st[i]) << i;
  }
  EXPECT_NEAR(s.variance, exact.v, 0.02 * exact.v);
  // second order: S13 = V13 / V, S12 = S23 = 0
  const double s13 = exact.v13 / exact.v;
  EXPECT_NEAR(s.second[0 * 3 + 2].value, s13, 0.04);
  EXPECT_NEAR(s.second[0 * 3 + 1].value, 0.0, 0.04);
  EXPECT_NEAR(s.second[1 * 3 + 2].value, 0.0, 0.04);
  EXPECT_LE(s.second[0 * 3 + 2].low, s13);
  EXPECT_GE(s.second[0 * 3 + 2].high, s13);
  EXPECT_TRUE(std::isnan(s.second[2 * 3 + 0].value));  // i >= j: not an index
}

TEST(Sobol, IntervalsCoverTheExactIndicesAtTheirRate) {
  // over 40 independent scrambles the 95 % intervals of the six indices cover the exact values
  // about 95 % of the time (a bootstrap of the base rows; the randomised QMC error is smaller
  // than Monte Carlo's, so the intervals are if anything wide)
  const IshigamiExact exact;
  const std::vector<double> s1 = exact.first(), st = exact.total();
  int covered = 0, total = 0;
  for (std::uint64_t seed = 100; seed < 140; ++seed) {
    const SobolIndices s = IshigamiSobol(1L << 10, seed, false, 300);
    for (int i = 0; i < 3; ++i) {
      covered += s.first[i].low <= s1[i] && s1[i] <= s.first[i].high;
      covered += s.total[i].low <= st[i] && st[i] <= s.total[i].high;
      total += 2;
    }
  }
  EXPECT_GE(covered, 0.88 * total) << covered << " of " << total;
}

TEST(Sobol, ErrorsFallAsTheSamplesGrow) {
  // root-mean-square error over 8 scrambles, N = 2^8 against N = 2^14: at least the Monte Carlo
  // rate sqrt(64) = 8 less... within a factor of two of it (4x)
  const IshigamiExact exact;
  const std::vector<double> s1 = exact.first(), st = exact.total();
  auto rms = [&](long n) {
    double e = 0.0;
    int k = 0;
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      const SobolIndices s = IshigamiSobol(n, seed, false, 0);
      for (int i = 0; i < 3; ++i) {
        e += std::pow(s.first[i].value - s1[i], 2) + std::pow(s.total[i].value - st[i], 2);
        k += 2;
      }
    }
    return std::sqrt(e / k);
  };
  const double coarse = rms(1L << 8), fine = rms(1L << 14);
  EXPECT_LT(fine, coarse / 4.0) << coarse << " -> " << fine;
  EXPECT_LT(fine, 0.01);
}

TEST(Sobol, GFunctionIndices) {
  // g(x) = prod (|4 x_i - 2| + a_i) / (1 + a_i) on [0, 1]^8: V_i = 1 / (3 (1 + a_i)^2),
  // V = prod (1 + V_i) - 1, S_i = V_i / V, ST_i = V_i prod_{j != i} (1 + V_j) / V
  const std::vector<double> a = {0, 1, 4.5, 9, 99, 99, 99, 99};
  const int D = 8;
  std::vector<double> vi(D), s1(D), st(D);
  double prod = 1.0;
  for (int i = 0; i < D; ++i) {
    vi[i] = 1.0 / (3.0 * (1.0 + a[i]) * (1.0 + a[i]));
    prod *= 1.0 + vi[i];
  }
  const double v = prod - 1.0;
  for (int i = 0; i < D; ++i) {
    s1[i] = vi[i] / v;
    st[i] = vi[i] * prod / (1.0 + vi[i]) / v;
  }
  const SobolDesign d{D, 1L << 13, false, 5};
  const Design x = SaltelliSample(d);
  const std::vector<double> y = Evaluate(x, [&](const double* u) {
    double g = 1.0;
    for (int i = 0; i < D; ++i) g *= (std::abs(4.0 * u[i] - 2.0) + a[i]) / (1.0 + a[i]);
    return g;
  });
  const SobolIndices s = SobolAnalyze(d, y, 500, 6);
  for (int i = 0; i < D; ++i) {
    EXPECT_NEAR(s.first[i].value, s1[i], 0.02) << i;
    EXPECT_NEAR(s.total[i].value, st[i], 0.02) << i;
    EXPECT_LE(s.total[i].low, st[i] + 1e-4) << i;
    EXPECT_GE(s.total[i].high, st[i] - 1e-4) << i;
  }
  EXPECT_NEAR(s.variance, v, 0.03 * v);
  const std::vector<double> key = {s.total[0].value, s.total[1].value, s.total[2].value};
  EXPECT_EQ(RankDescending(key), (std::vector<int>{0, 1, 2}));
}

TEST(Sobol, AConstantFunctionHasNoIndices) {
  const SobolDesign d{2, 16, false, 0};
  const std::vector<double> y(SaltelliRows(d), 3.0);
  const SobolIndices s = SobolAnalyze(d, y, 10, 0);
  EXPECT_EQ(s.variance, 0.0);
  EXPECT_TRUE(std::isnan(s.first[0].value));
  EXPECT_TRUE(std::isnan(s.total[1].low));
}

TEST(Morris, DesignMovesEachInputOnceOnTheGrid) {
  const MorrisDesign d{5, 20, 6, 9};
  const Design x = MorrisSample(d);
  ASSERT_EQ(x.rows, 20 * 6);
  const double delta = MorrisDelta(6);
  EXPECT_DOUBLE_EQ(delta, 0.6);
  for (int t = 0; t < 20; ++t) {
    std::vector<int> moved(5, 0);
    for (int s = 0; s < 5; ++s)
      for (int j = 0; j < 5; ++j) {
        const double step = x.at(t * 6 + s + 1, j) - x.at(t * 6 + s, j);
        if (step != 0.0) {
          ++moved[j];
          EXPECT_NEAR(std::abs(step), delta, 1e-15);
        }
      }
    for (int j = 0; j < 5; ++j) EXPECT_EQ(moved[j], 1) << t;
    for (int s = 0; s <= 5; ++s)
      for (int j = 0; j < 5; ++j) {
        const double level = x.at(t * 6 + s, j) * 5.0;  // levels k / (p - 1)
        EXPECT_NEAR(level, std::round(level), 1e-12);
        EXPECT_GE(x.at(t * 6 + s, j), -1e-15);
        EXPECT_LE(x.at(t * 6 + s, j), 1.0 + 1e-15);
      }
  }
}

TEST(Morris, LinearFunctionHasExactEffectsAndNoSpread) {
  // f = sum c_i x_i on a box: EE_i = c_i (high_i - low_i) per unit of the scaled input, exactly,
  // in every trajectory
  const std::vector<double> c = {2.0, -3.0, 0.0, 0.5}, lo = {0, -1, 10, 0}, hi = {1, 1, 20, 4};
  const MorrisDesign d{4, 30, 4, 2};
  const Design u = MorrisSample(d);
  const Design x = ScaleToBounds(u, lo, hi, "test");
  const std::vector<double> y = Evaluate(x, [&](const double* v) {
    double f = 0.0;
    for (int i = 0; i < 4; ++i) f += c[i] * v[i];
    return f;
  });
  const MorrisIndices m = MorrisAnalyze(d, u, y, 200, 3);
  for (int i = 0; i < 4; ++i) {
    const double ee = c[i] * (hi[i] - lo[i]);
    EXPECT_NEAR(m.mu[i].value, ee, 1e-12 * (1 + std::abs(ee))) << i;
    EXPECT_NEAR(m.mu_star[i].value, std::abs(ee), 1e-12 * (1 + std::abs(ee))) << i;
    EXPECT_NEAR(m.sigma[i].value, 0.0, 1e-11) << i;
    EXPECT_NEAR(m.mu_star[i].low, std::abs(ee), 1e-11 * (1 + std::abs(ee))) << i;
  }
  EXPECT_EQ(RankDescending(std::vector<double>{m.mu_star[0].value, m.mu_star[1].value,
                                               m.mu_star[2].value, m.mu_star[3].value}),
            (std::vector<int>{1, 0, 3, 2}));
}

TEST(Morris, ProductEffectsFollowTheOtherInputsLevels) {
  // f = x1 x2 on [0, 1]^2 with 4 levels: EE_1 = x2 at the step, whose distribution over the
  // design is uniform on the levels {0, 1/3, 2/3, 1}: mu = mu* = 1/2, sigma = sqrt(5/36) (the
  // levels' variance 7/18 - 1/4)
  const MorrisDesign d{2, 4000, 4, 17};
  const Design u = MorrisSample(d);
  const std::vector<double> y = Evaluate(u, [](const double* v) { return v[0] * v[1]; });
  const MorrisIndices m = MorrisAnalyze(d, u, y, 400, 18);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(m.mu[i].low, 0.5) << i;
    EXPECT_GE(m.mu[i].high, 0.5) << i;
    EXPECT_NEAR(m.mu_star[i].value, 0.5, 0.02) << i;
    EXPECT_NEAR(m.sigma[i].value, std::sqrt(5.0 / 36.0), 0.02) << i;
  }
}

TEST(Gsa, BadInputsAreNamed) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([] {
              SaltelliSample({3, 100, false, 0}, "sensitivity");
            }),
            "sensitivity: samples 100: expected a power of 2 from 2 to 16777216");
  EXPECT_EQ(message([] {
              SaltelliSample({0, 64, false, 0});
            }),
            "Sobol: 0 inputs: expected 1 to 1833 parameters");
  EXPECT_EQ(message([] {
              ScaleToBounds(ScrambledSobol(4, 2, 0), std::vector<double>{0, 2},
                            std::vector<double>{1, 1}, "sobol");
            }),
            "sobol: bounds of parameter 1: [2, 1]: expected finite numbers with low < high");
  EXPECT_EQ(message([] {
              MorrisSample({2, 10, 5, 0});
            }),
            "Morris: levels 5: expected an even number from 2 to 1000");
  EXPECT_EQ(message([] {
              MorrisSample({2, 1, 4, 0});
            }),
            "Morris: trajectories 1: expected 2 to 1000000");
  const SobolDesign d{2, 4, false, 0};
  std::vector<double> y(SaltelliRows(d), 1.0);
  EXPECT_EQ(message([&] { SobolAnalyze(d, std::span<const double>(y).first(3)); }),
            "Sobol: 3 values for a design of 16 runs: expected one per run");
  y[5] = std::nan("");
  EXPECT_EQ(message([&] { SobolAnalyze(d, y); }),
            "Sobol: the value of run 5 is nan: expected a finite number");
  EXPECT_EQ(message([&] { SobolAnalyze(d, y, -1); }),
            "Sobol: bootstrap -1: expected 0 (no intervals) to 100000 resamples");
  const MorrisDesign md{2, 3, 4, 0};
  Design bad = MorrisSample(md);
  bad.points[4 * 2 + 0] = bad.points[3 * 2 + 0];  // row 4 = row 3: the step moves no input
  bad.points[4 * 2 + 1] = bad.points[3 * 2 + 1];
  EXPECT_NE(message([&] {
              MorrisAnalyze(md, bad, std::vector<double>(9, 0.0));
            }).find("not a Morris design"),
            std::string::npos);
}

}  // namespace
}  // namespace tcpfinger::gsa
