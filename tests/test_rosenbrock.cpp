// The Rosenbrock solver (src/integration/rosenbrock.hpp) against independent
// truth: the published coefficients digit by digit, the order conditions evaluated from the
// tableaus, closed-form solutions (observed orders), the reference solutions of the Test Set for
// IVP Solvers, events at known times, the failure paths, and no heap allocation while stepping.
// Nothing here is timed; nothing is random.

// Eigen's own heap allocations are caught by EIGEN_RUNTIME_NO_MALLOC, whose check is an
// eigen_assert: defined here (before Eigen) to count that check even in a Release build and to
// abort on any other failed Eigen assertion.
#define EIGEN_RUNTIME_NO_MALLOC
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
namespace rbtest {
inline std::atomic<long> eigen_heap_allocations{0};
inline void EigenAssertFailed(const char* what, const char* file, int line) {
  if (std::strstr(what, "heap allocation") != nullptr) {
    eigen_heap_allocations.fetch_add(1);
    return;
  }
  std::fprintf(stderr, "%s:%d: Eigen assertion failed: %s\n", file, line, what);
  std::abort();
}
}  // namespace rbtest
#define eigen_assert(x)                                            \
  do {                                                             \
    if (!(x)) ::rbtest::EigenAssertFailed(#x, __FILE__, __LINE__); \
  } while (false)

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <new>
#include <string>
#include <vector>

#include "../src/integration/rosenbrock.hpp"

// ---- operator new counting (the allocation test), for the whole test binary ----
namespace rbtest {
inline std::atomic<bool> counting{false};
inline std::atomic<long> new_calls{0};
inline void* Allocate(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) new_calls.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
inline void* AllocateAligned(std::size_t n, std::align_val_t al) {
  if (counting.load(std::memory_order_relaxed)) new_calls.fetch_add(1);
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace rbtest
void* operator new(std::size_t n) { return rbtest::Allocate(n); }
void* operator new[](std::size_t n) { return rbtest::Allocate(n); }
void* operator new(std::size_t n, std::align_val_t al) { return rbtest::AllocateAligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return rbtest::AllocateAligned(n, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

using namespace tcpfinger::rosenbrock;

constexpr int kN = 8;  // MaxN of every test system (HIRES has 8 states)
using Vec = Vector<kN>;
using Mat = Matrix<kN>;

Vec MakeVec(std::initializer_list<double> v) {
  Vec x(static_cast<Eigen::Index>(v.size()));
  int i = 0;
  for (double d : v) x[i++] = d;
  return x;
}

// =====================================================================================
// Tableau coefficients against the published decimal literals
// =====================================================================================

double Parse(const char* s) {  // Fortran D exponents too
  std::string t(s);
  for (char& ch : t)
    if (ch == 'D' || ch == 'd') ch = 'e';
  return std::strtod(t.c_str(), nullptr);
}

// Hairer & Wanner, rodas.f, subroutine ROCOE, METH = 1, as written there (the Fortran literals).
TEST(RosenbrockTableau, Rodas4IsRodasFortranDigitByDigit) {
  const Tableau& t = kRodas4;
  EXPECT_EQ(t.gamma, Parse("0.2500000000000000D+00"));
  const char* a[][4] = {
      {"0.1544000000000000D+01"},
      {"0.9466785280815826D+00", "0.2557011698983284D+00"},
      {"0.3314825187068521D+01", "0.2896124015972201D+01", "0.9986419139977817D+00"},
      {"0.1221224509226641D+01", "0.6019134481288629D+01", "0.1253708332932087D+02",
       "-0.6878860361058950D+00"}};
  for (int i = 1; i <= 4; ++i)
    for (int j = 0; j < i; ++j) EXPECT_EQ(t.a[i][j], Parse(a[i - 1][j])) << "a" << i + 1 << j + 1;
  for (int j = 0; j < 4; ++j)
    EXPECT_EQ(t.a[5][j], t.a[4][j]);  // A6j = A5j, A65 = 1 (stiffly accurate)
  EXPECT_EQ(t.a[5][4], 1.0);
  const char* c[][5] = {
      {"-0.5668800000000000D+01"},
      {"-0.2430093356833875D+01", "-0.2063599157091915D+00"},
      {"-0.1073529058151375D+00", "-0.9594562251023355D+01", "-0.2047028614809616D+02"},
      {"0.7496443313967647D+01", "-0.1024680431464352D+02", "-0.3399990352819905D+02",
       "0.1170890893206160D+02"},
      {"0.8083246795921522D+01", "-0.7981132988064893D+01", "-0.3152159432874371D+02",
       "0.1631930543123136D+02", "-0.6058818238834054D+01"}};
  for (int i = 1; i <= 5; ++i)
    for (int j = 0; j < i; ++j) EXPECT_EQ(t.c[i][j], Parse(c[i - 1][j])) << "c" << i + 1 << j + 1;
  const char* alpha[] = {"0",      "0.386D0", "0.21D0",
                         "0.63D0", "1",       "1"};  // C2, C3, C4; stages 5, 6 at X+H
  const char* d[] = {"0.2500000000000000D+00",
                     "-0.1043000000000000D+00",
                     "0.1035000000000000D+00",
                     "-0.3620000000000023D-01",
                     "0",
                     "0"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(t.alpha[i], Parse(alpha[i])) << i;
    EXPECT_EQ(t.gamma_sum[i], Parse(d[i])) << i;
  }
  const char* h[][5] = {
      {"0.1012623508344586D+02", "-0.7487995877610167D+01", "-0.3480091861555747D+02",
       "-0.7992771707568823D+01", "0.1025137723295662D+01"},
      {"-0.6762803392801253D+00", "0.6087714651680015D+01", "0.1643084320892478D+02",
       "0.2476722511418386D+02", "-0.6594389125716872D+01"}};
  for (int r = 0; r < 2; ++r) {
    for (int j = 0; j < 5; ++j) EXPECT_EQ(t.h[r][j], Parse(h[r][j])) << "d" << r + 2 << j + 1;
    EXPECT_EQ(t.h[r][5], 0.0);
  }
  EXPECT_EQ(t.stages, 6);
  EXPECT_EQ(t.dense_rows, 2);
}

// OrdinaryDiffEq.jl, lib/OrdinaryDiffEqRosenbrock/src/rosenbrock_tableaus.jl, Rodas5PTableau
// (Steinebach's coefficients of BIT 63, 2023), as written there.
TEST(RosenbrockTableau, Rodas5PIsPublishedDigitByDigit) {
  const Tableau& t = kRodas5P;
  EXPECT_EQ(t.gamma, Parse("0.21193756319429014"));
  const char* a[][5] = {
      {"3.0"},
      {"2.849394379747939", "0.45842242204463923"},
      {"-6.954028509809101", "2.489845061869568", "-10.358996098473584"},
      {"2.8029986275628964", "0.5072464736228206", "-0.3988312541770524", "-0.04721187230404641"},
      {"-7.502846399306121", "2.561846144803919", "-11.627539656261098", "-0.18268767659942256",
       "0.030198172008377946"}};
  for (int i = 1; i <= 5; ++i)
    for (int j = 0; j < i; ++j) EXPECT_EQ(t.a[i][j], Parse(a[i - 1][j])) << "A" << i + 1 << j + 1;
  for (int i = 6; i <= 7; ++i) {  // rows 7 and 8: row 6, then ones (stiffly accurate)
    for (int j = 0; j < 5; ++j) EXPECT_EQ(t.a[i][j], t.a[5][j]);
    for (int j = 5; j < i; ++j) EXPECT_EQ(t.a[i][j], 1.0);
  }
  const char* c[][7] = {
      {"-14.155112264123755"},
      {"-17.97296035885952", "-2.859693295451294"},
      {"147.12150275711716", "-1.41221402718213", "71.68940251302358"},
      {"165.43517024871676", "-0.4592823456491126", "42.90938336958603", "-5.961986721573306"},
      {"24.854864614690072", "-3.0009227002832186", "47.4931110020768", "5.5814197821558125",
       "-0.6610691825249471"},
      {"30.91273214028599", "-3.1208243349937974", "77.79954646070892", "34.28646028294783",
       "-19.097331116725623", "-28.087943162872662"},
      {"37.80277123390563", "-3.2571969029072276", "112.26918849496327", "66.9347231244047",
       "-40.06618937091002", "-54.66780262877968", "-9.48861652309627"}};
  for (int i = 1; i <= 7; ++i)
    for (int j = 0; j < i; ++j) EXPECT_EQ(t.c[i][j], Parse(c[i - 1][j])) << "C" << i + 1 << j + 1;
  const char* cc[] = {"0",
                      "0.6358126895828704",
                      "0.4095798393397535",
                      "0.9769306725060716",
                      "0.4288403609558664",
                      "1",
                      "1",
                      "1"};
  const char* d[] = {"0.21193756319429014",
                     "-0.42387512638858027",
                     "-0.3384627126235924",
                     "1.8046452872882734",
                     "2.325825639765069",
                     "0",
                     "0",
                     "0"};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(t.alpha[i], Parse(cc[i])) << i;
    EXPECT_EQ(t.gamma_sum[i], Parse(d[i])) << i;
  }
  const char* h[][8] = {
      {"25.948786856663858", "-2.5579724845846235", "10.433815404888879", "-2.3679251022685204",
       "0.524948541321073", "1.1241088310450404", "0.4272876194431874", "-0.17202221070155493"},
      {"-9.91568850695171", "-0.9689944594115154", "3.0438037242978453", "-24.495224566215796",
       "20.176138334709044", "15.98066361424651", "-6.789040303419874", "-6.710236069923372"},
      {"11.419903575922262", "2.8879645146136994", "72.92137995996029", "80.12511834622643",
       "-52.072871366152654", "-59.78993625266729", "-0.15582684282751913", "4.883087185713722"}};
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < 8; ++j) EXPECT_EQ(t.h[r][j], Parse(h[r][j])) << "H" << r + 1 << j + 1;
  EXPECT_EQ(t.stages, 8);
  EXPECT_EQ(t.dense_rows, 3);
}

// =====================================================================================
// Order conditions, stiff accuracy, L-stability, from the tableau alone
// =====================================================================================

// The classical coefficients (HW II, (7.4)) recovered from the transformed ones:
// Gamma = (I/gamma - C)^-1, alpha_ij = (a Gamma)_ij, b^T = m^T Gamma.
struct Classical {
  Eigen::MatrixXd alpha, gamma, beta;  // beta = alpha + Gamma
  int s;
  Eigen::VectorXd Weights(const Eigen::VectorXd& m) const { return gamma.transpose() * m; }
};

Classical ClassicalOf(const Tableau& t) {
  const int s = t.stages;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(s, s), c = Eigen::MatrixXd::Zero(s, s);
  for (int i = 0; i < s; ++i)
    for (int j = 0; j < i; ++j) {
      a(i, j) = t.a[i][j];
      c(i, j) = t.c[i][j];
    }
  Classical k;
  k.s = s;
  const Eigen::MatrixXd ginv = Eigen::MatrixXd::Identity(s, s) / t.gamma - c;
  k.gamma = ginv.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(s, s));
  k.alpha = a * k.gamma;
  k.beta = k.alpha + k.gamma;
  return k;
}

Eigen::VectorXd MOf(const Tableau& t) { return Eigen::Map<const Eigen::VectorXd>(t.m, t.stages); }
Eigen::VectorXd EOf(const Tableau& t) { return Eigen::Map<const Eigen::VectorXd>(t.e, t.stages); }
// u-weights of the dense output: theta m + theta (1 - theta) (h1 + theta h2 + theta^2 h3)
Eigen::VectorXd DenseMOf(const Tableau& t, double th) {
  Eigen::VectorXd w = th * MOf(t), p = Eigen::VectorXd::Zero(t.stages);
  double pw = 1.0;
  for (int r = 0; r < t.dense_rows; ++r, pw *= th)
    for (int i = 0; i < t.stages; ++i) p[i] += pw * t.h[r][i];
  return w + th * (1.0 - th) * p;
}

// Rooted trees up to a given order: each a multiset of children (indices of smaller trees).
struct Tree {
  std::vector<int> children;
  int order;
  double density;  // gamma(t) = |t| prod gamma(children)
};

std::vector<Tree> TreesUpTo(int max_order) {
  std::vector<Tree> trees{{{}, 1, 1.0}};
  for (int n = 2; n <= max_order; ++n) {
    const int smaller = static_cast<int>(trees.size());
    std::vector<int> cur;
    std::function<void(int, int)> rec = [&](int from, int remaining) {
      if (remaining == 0) {
        Tree t{cur, n, static_cast<double>(n)};
        for (int ch : cur) t.density *= trees[static_cast<std::size_t>(ch)].density;
        trees.push_back(t);
        return;
      }
      for (int i = from; i < smaller; ++i)
        if (trees[static_cast<std::size_t>(i)].order <= remaining) {
          cur.push_back(i);
          rec(i, remaining - trees[static_cast<std::size_t>(i)].order);
          cur.pop_back();
        }
    };
    rec(0, n - 1);
  }
  return trees;
}

// Elementary weights of a Rosenbrock method (the B-series of k_i = h f(g_i) + h J sum_j gamma_ij
// k_j): psi(tau) = 1; a vertex with one child t1: psi = beta psi(t1) (J acts, Gamma included); with
// children t1..tm (m >= 2): psi_i = prod_l (alpha psi(t_l))_i. The condition of tree t is b^T
// psi(t) = 1 / gamma(t) (Hairer & Wanner II, sec. IV.7, Table 7.1 in this notation).
std::vector<Eigen::VectorXd> ElementaryWeights(const Classical& k, const std::vector<Tree>& trees) {
  std::vector<Eigen::VectorXd> psi;
  for (const Tree& t : trees) {
    if (t.children.empty()) {
      psi.push_back(Eigen::VectorXd::Ones(k.s));
    } else if (t.children.size() == 1) {
      psi.push_back(k.beta * psi[static_cast<std::size_t>(t.children[0])]);
    } else {
      Eigen::VectorXd p = Eigen::VectorXd::Ones(k.s);
      for (int ch : t.children) p = p.cwiseProduct(k.alpha * psi[static_cast<std::size_t>(ch)]);
      psi.push_back(p);
    }
  }
  return psi;
}

// Largest residual |b^T psi(t) - theta^|t| / gamma(t)| over the trees of exactly `order`.
double Residual(const Eigen::VectorXd& b, const std::vector<Tree>& trees,
                const std::vector<Eigen::VectorXd>& psi, int order, double theta = 1.0) {
  double r = 0.0;
  for (std::size_t i = 0; i < trees.size(); ++i)
    if (trees[i].order == order)
      r = std::max(r, std::abs(b.dot(psi[i]) - std::pow(theta, order) / trees[i].density));
  return r;
}

TEST(RosenbrockTableau, TreeCountsAreTheKnownOnes) {
  const std::vector<Tree> trees = TreesUpTo(6);
  int count[7] = {};
  for (const Tree& t : trees) ++count[t.order];
  EXPECT_EQ(count[1], 1);
  EXPECT_EQ(count[2], 1);
  EXPECT_EQ(count[3], 2);
  EXPECT_EQ(count[4], 4);
  EXPECT_EQ(count[5], 9);
  EXPECT_EQ(count[6], 20);
}

// The coefficients have 16 significant digits and entries up to about 300 in size, so a
// satisfied condition holds to about 1e-13 and a violated one misses by far more: 1e-11 sorts them.
constexpr double kSatisfied = 1e-11;

void CheckOrders(const Tableau& t) {
  const Classical k = ClassicalOf(t);
  const std::vector<Tree> trees = TreesUpTo(t.order + 1);
  const std::vector<Eigen::VectorXd> psi = ElementaryWeights(k, trees);
  const Eigen::VectorXd b = k.Weights(MOf(t)), bhat = k.Weights(MOf(t) - EOf(t));
  for (int q = 1; q <= t.order; ++q)
    EXPECT_LT(Residual(b, trees, psi, q), kSatisfied) << t.name << " order " << q;
  EXPECT_GT(Residual(b, trees, psi, t.order + 1), 1e-5)
      << t.name << ": not of order " << t.order + 1;
  for (int q = 1; q <= t.embedded_order; ++q)
    EXPECT_LT(Residual(bhat, trees, psi, q), kSatisfied) << t.name << " embedded order " << q;
  EXPECT_GT(Residual(bhat, trees, psi, t.embedded_order + 1), 1e-5)
      << t.name << ": embedded too good";
  // the stored stage times and gamma_i are the row sums of (alpha_ij) and Gamma
  for (int i = 0; i < t.stages; ++i) {
    EXPECT_NEAR(k.alpha.row(i).sum(), t.alpha[i], 1e-13) << t.name << " alpha_" << i + 1;
    EXPECT_NEAR(k.gamma.row(i).sum(), t.gamma_sum[i], 1e-13) << t.name << " gamma_" << i + 1;
  }
  // dense output: of order dense_order for every theta, and equal to y1 at theta = 1
  for (double th : {0.1, 0.3, 0.5, 0.7, 0.9, 1.0}) {
    const Eigen::VectorXd bt = k.Weights(DenseMOf(t, th));
    for (int q = 1; q <= t.dense_order; ++q)
      EXPECT_LT(Residual(bt, trees, psi, q, th), kSatisfied)
          << t.name << " dense order " << q << " theta " << th;
  }
  EXPECT_LT((DenseMOf(t, 1.0) - MOf(t)).norm(), 1e-15);
}

TEST(RosenbrockTableau, Rodas4OrderConditions) { CheckOrders(kRodas4); }
TEST(RosenbrockTableau, Rodas5POrderConditions) { CheckOrders(kRodas5P); }

TEST(RosenbrockTableau, RodasDenseOutputOrderIsNotHigher) {
  // RODAS4's interpolant is of order 3, not 4 (a check that the dense test above can fail)
  const Classical k = ClassicalOf(kRodas4);
  const std::vector<Tree> trees = TreesUpTo(4);
  const std::vector<Eigen::VectorXd> psi = ElementaryWeights(k, trees);
  EXPECT_GT(Residual(k.Weights(DenseMOf(kRodas4, 0.5)), trees, psi, 4, 0.5), 1e-5);
}

// Stiffly accurate: y1 is the last stage's input plus u_s (b_i = beta_si), the last stage at t0 +
// h.
void CheckStifflyAccurate(const Tableau& t) {
  const int s = t.stages;
  for (int j = 0; j < s - 1; ++j) EXPECT_EQ(t.m[j], t.a[s - 1][j]) << t.name;
  EXPECT_EQ(t.m[s - 1], 1.0);
  EXPECT_EQ(t.alpha[s - 1], 1.0);
  const Classical k = ClassicalOf(t);
  const Eigen::VectorXd b = k.Weights(MOf(t));
  EXPECT_LT((b - k.beta.row(s - 1).transpose()).norm(), 1e-13) << t.name;
}

// R(z) for y' = lambda y, z = h lambda: (1/gamma - z) u_i = z (1 + sum a_ij u_j) + sum c_ij u_j
// (in long double, so that R(z) - e^z can be resolved down to 1e-17).
std::complex<long double> StabilityFunction(const Tableau& t, std::complex<long double> z) {
  using C = std::complex<long double>;
  C u[kMaxStages];
  C y1 = 1.0L;
  for (int i = 0; i < t.stages; ++i) {
    C g = 1.0L, rhs = 0.0L;
    for (int j = 0; j < i; ++j) {
      g += static_cast<long double>(t.a[i][j]) * u[j];
      rhs += static_cast<long double>(t.c[i][j]) * u[j];
    }
    u[i] = (z * g + rhs) / (1.0L / static_cast<long double>(t.gamma) - z);
    y1 += static_cast<long double>(t.m[i]) * u[i];
  }
  return y1;
}

// R(z) = e^z + O(z^(r+1)): r = p for RODAS4; for Rodas5P r = 6 > p = 5 (measured here; so on
// linear constant-coefficient problems Rodas5P converges with order 6, see below).
void CheckLStable(const Tableau& t, int stability_order) {
  CheckStifflyAccurate(t);
  // A-stable: the only pole is z = 1/gamma > 0, so |R| <= 1 on the imaginary axis suffices
  // (maximum principle); checked on a log grid from 1e-3 to 1e8, both signs.
  double worst = 0.0;
  for (double e = -3.0; e <= 8.0; e += 0.01)
    for (double sgn : {-1.0, 1.0})
      worst = std::max(
          worst,
          static_cast<double>(std::abs(StabilityFunction(t, {0.0L, sgn * std::pow(10.0L, e)}))));
  EXPECT_LE(worst, 1.0 + 1e-14) << t.name;
  // L-stable: R(z) -> 0 as z -> -inf (stiffly accurate: R(inf) = 0 exactly, R = O(1/z))
  const long double r6 = std::abs(StabilityFunction(t, -1e6L)),
                    r9 = std::abs(StabilityFunction(t, -1e9L));
  EXPECT_LT(r6, 1e-4) << t.name;
  EXPECT_LT(r9, 2e-3 * r6) << t.name;  // decays at least like 1/|z|
  // and R approximates exp(z): |R(z) - e^z| = O(z^(r+1)), halving z from -0.1
  const long double d1 = std::abs(StabilityFunction(t, -0.1L) - std::exp(-0.1L));
  const long double d2 = std::abs(StabilityFunction(t, -0.05L) - std::exp(-0.05L));
  EXPECT_NEAR(static_cast<double>(std::log2(d1 / d2)), stability_order + 1, 0.15)
      << t.name;  // measured 4.94, 6.90
}

TEST(RosenbrockTableau, Rodas4StifflyAccurateAndLStable) { CheckLStable(kRodas4, 4); }
TEST(RosenbrockTableau, Rodas5PStifflyAccurateAndLStable) { CheckLStable(kRodas5P, 6); }

// =====================================================================================
// Test systems
// =====================================================================================

// y = V x with x1' = -x1, (x2, x3)' = [-a -w; w -a] (x2, x3): exact y(t) = V x(t).
struct LinearSystem {
  static constexpr double kA = 0.5, kW = 2.0;
  Mat v, a;
  LinearSystem() {
    v = Mat::Zero(3, 3);
    v << 1, 2, 0, 0, 1, 1, 1, 0, 1;
    Mat d = Mat::Zero(3, 3);
    d << -1, 0, 0, 0, -kA, -kW, 0, kW, -kA;
    a = v * d * v.inverse();
  }
  void Rhs(double, const Vec& y, Vec& dy) { dy = a * y; }
  void Jacobian(double, const Vec&, Mat& J, Vec&) { J = a; }
  Vec Exact(double t) const {
    const Vec x0 = MakeVec({1.0, 0.5, -0.25});
    Vec x(3);
    const double e = std::exp(-kA * t);
    x << x0[0] * std::exp(-t), e * (std::cos(kW * t) * x0[1] - std::sin(kW * t) * x0[2]),
        e * (std::sin(kW * t) * x0[1] + std::cos(kW * t) * x0[2]);
    return v * x;
  }
};

// Prothero-Robinson: y' = lambda (y - sin t) + cos t, y(0) = 0, exact y = sin t for any lambda.
struct ProtheroRobinson {
  double lambda;
  void Rhs(double t, const Vec& y, Vec& dy) { dy[0] = lambda * (y[0] - std::sin(t)) + std::cos(t); }
  void Jacobian(double t, const Vec&, Mat& J, Vec& dfdt) {
    J(0, 0) = lambda;
    dfdt[0] = -lambda * std::cos(t) - std::sin(t);
  }
};

// Kepler: q'' = -q / |q|^3, state (q1, q2, q1', q2'); from (1, 0, 0, 1) the circle (cos t, sin t).
struct Kepler {
  void Rhs(double, const Vec& y, Vec& f) {
    const double r2 = y[0] * y[0] + y[1] * y[1], r3 = r2 * std::sqrt(r2);
    f << y[2], y[3], -y[0] / r3, -y[1] / r3;
  }
  void Jacobian(double, const Vec& y, Mat& J, Vec&) {
    const double r2 = y[0] * y[0] + y[1] * y[1], r3 = r2 * std::sqrt(r2), r5 = r3 * r2;
    J(0, 2) = J(1, 3) = 1.0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) J(2 + i, j) = (i == j ? -1.0 / r3 : 0.0) + 3.0 * y[i] * y[j] / r5;
  }
  static Vec Exact(double t) {
    return MakeVec({std::cos(t), std::sin(t), -std::sin(t), std::cos(t)});
  }
};

// Test Set for IVP Solvers (Mazzia & Magherini, Univ. Bari, release 2.4), problem VDPOL:
// y1' = y2, y2' = ((1 - y1^2) y2 - y1) / eps, eps = 1e-6, y(0) = (2, 0), t in [0, 2]
// (the scaled form of Van der Pol with mu = 1e3).
struct VanDerPol {
  double eps = 1e-6;
  void Rhs(double, const Vec& y, Vec& dy) {
    dy[0] = y[1];
    dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / eps;
  }
  void Jacobian(double, const Vec& y, Mat& J, Vec&) {
    J(0, 1) = 1.0;
    J(1, 0) = (-2.0 * y[0] * y[1] - 1.0) / eps;
    J(1, 1) = (1.0 - y[0] * y[0]) / eps;
  }
};
// vdpol.f, subroutine solut (RADAU at rtol = atol = h0 = 1.1d-18, uround 1.01d-19)
const Vec kVdpolRef = MakeVec({0.1706167732170483e+01, -0.8928097010247975e+00});

// Test Set, problem ROBER (rober.f), y(0) = (1, 0, 0), t in [0, 1e11]
struct Robertson {
  void Rhs(double, const Vec& y, Vec& f) {
    f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
    f[2] = 3e7 * y[1] * y[1];
  }
  void Jacobian(double, const Vec& y, Mat& J, Vec&) {
    J(0, 0) = -0.04;
    J(0, 1) = 1e4 * y[2];
    J(0, 2) = 1e4 * y[1];
    J(1, 0) = 0.04;
    J(1, 1) = -1e4 * y[2] - 6e7 * y[1];
    J(1, 2) = -1e4 * y[1];
    J(2, 1) = 6e7 * y[1];
  }
};
// rober.f, subroutine solut (RADAU at rtol = atol = h0 = 1.1d-18)
const Vec kRoberRef =
    MakeVec({0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050e+00});

// Test Set, problem HIRES (hires.f, parameters k1..k9, oks of hirespar), t in [0, 321.8122]
struct Hires {
  void Rhs(double, const Vec& y, Vec& f) {
    f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
    f[1] = 1.71 * y[0] - 8.75 * y[1];
    f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
    f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
    f[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
    f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
    f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
    f[7] = -f[6];
  }
  void Jacobian(double, const Vec& y, Mat& J, Vec&) {
    J(0, 0) = -1.71;
    J(0, 1) = 0.43;
    J(0, 2) = 8.32;
    J(1, 0) = 1.71;
    J(1, 1) = -8.75;
    J(2, 2) = -10.03;
    J(2, 3) = 0.43;
    J(2, 4) = 0.035;
    J(3, 1) = 8.32;
    J(3, 2) = 1.71;
    J(3, 3) = -1.12;
    J(4, 4) = -1.745;
    J(4, 5) = 0.43;
    J(4, 6) = 0.43;
    J(5, 3) = 0.69;
    J(5, 4) = 1.71;
    J(5, 5) = -280.0 * y[7] - 0.43;
    J(5, 6) = 0.69;
    J(5, 7) = -280.0 * y[5];
    J(6, 5) = 280.0 * y[7];
    J(6, 6) = -1.81;
    J(6, 7) = 280.0 * y[5];
    J(7, 5) = -280.0 * y[7];
    J(7, 6) = 1.81;
    J(7, 7) = -280.0 * y[5];
  }
};
// hires.f, subroutine hiressol (RADAU5 in true double precision on a Cray C90, rtol = atol
// = 1.1d-18)
const Vec kHiresRef = MakeVec({0.7371312573325668e-3, 0.1442485726316185e-3, 0.5888729740967575e-4,
                               0.1175651343283149e-2, 0.2386356198831331e-2, 0.6238968252742796e-2,
                               0.2849998395185769e-2, 0.2850001604814231e-2});

// Runs to t_end; returns the final state (fails the test on a failed step).
template <class System>
Vec RunTo(Solver<kN>& s, System& sys, double t0, const Vec& x0, double t_end, double h0 = 0.0) {
  s.SetStopTime(t_end);
  s.Initialize(t0, x0, h0);
  while (s.current_time() < t_end) {
    if (s.DoStep(sys) != StepStatus::kAccepted) {
      ADD_FAILURE() << s.failure_message();
      break;
    }
  }
  return s.current_state();
}

template <class System>
Vec RunFixed(const Tableau& tab, System sys, const Vec& x0, double t_end, int steps,
             Stats* stats = nullptr) {
  Options o;
  o.fixed_step = t_end / steps;
  Solver<kN> s(tab, static_cast<int>(x0.size()), o);
  const Vec x = RunTo(s, sys, 0.0, x0, t_end);
  EXPECT_EQ(s.stats().steps, steps);
  if (stats) *stats = s.stats();
  return x;
}

// Logistic growth y' = r y (1 - y) with its sensitivity s = dy/dr, s' = r (1 - 2y) s + y (1 - y):
// y = 1 / (1 + u), u = (1/y0 - 1) e^(-r t), dy/dr = t u / (1 + u)^2. `blocks`: the Jacobian in
// the sensitivity-block layout (J of y, and M = d(J s + f_r)/dy = 1 - 2y - 2 r s); otherwise the
// full 2 x 2 Jacobian of the pair.
struct LogisticSensitivity {
  double r = 3.0, y0 = 0.1;
  bool blocks = true;
  void Rhs(double, const Vec& x, Vec& dx) {
    dx[0] = r * x[0] * (1.0 - x[0]);
    dx[1] = r * (1.0 - 2.0 * x[0]) * x[1] + x[0] * (1.0 - x[0]);
  }
  void Jacobian(double, const Vec& x, Mat& J, Vec&) {
    J(0, 0) = r * (1.0 - 2.0 * x[0]);
    J(1, 0) = 1.0 - 2.0 * x[0] - 2.0 * r * x[1];
    if (!blocks) J(1, 1) = r * (1.0 - 2.0 * x[0]);
  }
  double Y(double t) const { return 1.0 / (1.0 + (1.0 / y0 - 1.0) * std::exp(-r * t)); }
  double S(double t) const {
    const double u = (1.0 / y0 - 1.0) * std::exp(-r * t);
    return t * u / ((1.0 + u) * (1.0 + u));
  }
};

// Sensitivity blocks: the block solve is the full solve (the same steps to rounding), the
// sensitivity is the closed form's to the tolerance, and it converges at the method's order.
TEST(RosenbrockSensitivityBlocks, LogisticGrowth) {
  const double t_end = 4.0;
  LogisticSensitivity sys;
  const Vec x0 = MakeVec({sys.y0, 0.0});
  auto run = [&](LogisticSensitivity& ode, Options o, int blocks) {
    o.n_coupled = blocks > 0 ? 1 : -1;
    o.sensitivity_blocks = blocks;
    Solver<kN> s(kRodas5P, 2, o);
    const Vec x = RunTo(s, ode, 0.0, x0, t_end);
    return std::pair{x, s.stats().steps};
  };
  Options adaptive;
  adaptive.rtol = 1e-10;
  adaptive.atol = 1e-12;
  LogisticSensitivity full = sys;
  full.blocks = false;
  const auto [xb, nb] = run(sys, adaptive, 1);
  const auto [xf, nf] = run(full, adaptive, 0);
  EXPECT_EQ(nb, nf);
  EXPECT_LT((xb - xf).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(std::abs(xb[0] - sys.Y(t_end)), 1e-10);
  EXPECT_LT(std::abs(xb[1] / sys.S(t_end) - 1.0), 1e-8);
  // with a fixed step, the sensitivity converges at the method's order 5, as the state does
  auto error = [&](int steps) {
    Options fixed;
    fixed.fixed_step = t_end / steps;
    const Vec x = run(sys, fixed, 1).first;
    return std::pair{std::abs(x[0] - sys.Y(t_end)), std::abs(x[1] - sys.S(t_end))};
  };
  const auto [y20, s20] = error(20);
  const auto [y40, s40] = error(40);
  std::printf("logistic, 20 -> 40 steps: y order %.3f, s order %.3f (s error %.2e)\n",
              std::log2(y20 / y40), std::log2(s20 / s40), s40);
  EXPECT_NEAR(std::log2(s20 / s40), 5.0, 0.5);
  EXPECT_GT(s40, 1e-12);
}

// =====================================================================================
// Convergence orders with a fixed step (step halving)
// =====================================================================================

// Observed order log2(e(h) / e(h/2)) on the finest pair whose errors are still far above
// rounding (1e-12 here): within 0.15 of the method's order (the asymptotic regime is reached:
// the orders of the coarser pairs already approach it, printed).
template <class Errors>
void ExpectOrder(const char* what, const Tableau& t, Errors&& error_with, int n0, int pairs,
                 double expected, double tol) {
  double prev = error_with(n0), last_order = 0.0;
  std::printf("%s %s: e(T/%d) = %.2e", t.name, what, n0, prev);
  for (int k = 1; k <= pairs; ++k) {
    const double e = error_with(n0 << k);
    last_order = std::log2(prev / e);
    std::printf(", order %.3f (e %.2e)", last_order, e);
    prev = e;
  }
  std::printf("\n");
  EXPECT_GT(prev, 1e-12) << "the last error is near rounding: choose coarser steps";
  EXPECT_NEAR(last_order, expected, tol) << t.name << " " << what;
}

// A linear constant-coefficient system sees only R(z): order 4 for RODAS4, 6 for Rodas5P (whose
// R(z) - e^z = O(z^7), checked above; still below 6 by 0.12-0.18 on the pairs measured, hence
// 0.25).
TEST(RosenbrockConvergence, LinearSystem) {
  LinearSystem sys;
  auto err4 = [&](int n) {
    return (RunFixed(kRodas4, sys, sys.Exact(0.0), 2.0, n) - sys.Exact(2.0)).cwiseAbs().maxCoeff();
  };
  auto err5 = [&](int n) {
    return (RunFixed(kRodas5P, sys, sys.Exact(0.0), 2.0, n) - sys.Exact(2.0)).cwiseAbs().maxCoeff();
  };
  ExpectOrder("linear 3x3, T = 2", kRodas4, err4, 8, 4, 4.0, 0.15);
  ExpectOrder("linear 3x3, T = 2", kRodas5P, err5, 8, 2, 6.0, 0.25);
}

// The Kepler problem on its circular orbit q = (cos t, sin t): nonlinear, autonomous, every
// elementary differential present: orders 4 and 5. (RODAS4 over one half orbit, T = 3: over
// longer times its error components change sign and the ratios scatter; Rodas5P over T = 20,
// where its h^6 term has faded.)
TEST(RosenbrockConvergence, KeplerCircularOrbitOrder4And5) {
  Kepler sys;
  auto err4 = [&](int n) {
    return (RunFixed(kRodas4, sys, Kepler::Exact(0.0), 3.0, n) - Kepler::Exact(3.0))
        .cwiseAbs()
        .maxCoeff();
  };
  auto err5 = [&](int n) {
    return (RunFixed(kRodas5P, sys, Kepler::Exact(0.0), 20.0, n) - Kepler::Exact(20.0))
        .cwiseAbs()
        .maxCoeff();
  };
  ExpectOrder("Kepler, T = 3", kRodas4, err4, 16, 5, 4.0, 0.15);
  ExpectOrder("Kepler, T = 20", kRodas5P, err5, 64, 5, 5.0, 0.15);
}

TEST(RosenbrockConvergence, ProtheroRobinsonNonStiffOrder4And5) {
  // lambda = -1: non-stiff, non-autonomous (exercises the gamma_i h df/dt terms)
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    auto err = [&](int n) {
      return std::abs(RunFixed(*t, ProtheroRobinson{-1.0}, MakeVec({0.0}), 1.0, n)[0] -
                      std::sin(1.0));
    };
    ExpectOrder("Prothero-Robinson lambda = -1", *t, err, 4, t->order == 5 ? 3 : 5, t->order, 0.15);
  }
}

TEST(RosenbrockConvergence, ProtheroRobinsonStiffOrderReduction) {
  // lambda = -1e6, h |lambda| from 3e4 to 4e3: the stiff limit. RODAS4 drops to order 1 there
  // (errors O(h / |lambda|), tiny), Rodas5P keeps order 3: measured, and the known
  // behaviour (order reduction of RODAS on Prothero-Robinson; Rodas5P built to limit it).
  auto err4 = [&](int n) {
    return std::abs(RunFixed(kRodas4, ProtheroRobinson{-1e6}, MakeVec({0.0}), 1.0, n)[0] -
                    std::sin(1.0));
  };
  auto err5 = [&](int n) {
    return std::abs(RunFixed(kRodas5P, ProtheroRobinson{-1e6}, MakeVec({0.0}), 1.0, n)[0] -
                    std::sin(1.0));
  };
  ExpectOrder("Prothero-Robinson lambda = -1e6", kRodas4, err4, 32, 3, 1.0, 0.15);
  ExpectOrder("Prothero-Robinson lambda = -1e6", kRodas5P, err5, 4, 2, 3.0, 0.15);
}

// =====================================================================================
// Dense output
// =====================================================================================

// Local error of the interpolant: one step of size h from the exact x(t0), error at
// theta = 0.25, 0.5, 0.75: O(h^(q+1)) for a dense output of order q.
// (On the Kepler problem: nonlinear, so that every order condition of the interpolant counts.)
TEST(RosenbrockDenseOutput, LocalOrder) {
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    Kepler sys;
    auto err = [&](int n) {
      const double h = 1.0 / n, t0 = 0.5;
      Options o;
      o.fixed_step = h;
      Solver<kN> s(*t, 4, o);
      RunTo(s, sys, t0, Kepler::Exact(t0), t0 + h);
      double e = 0.0;
      for (double th : {0.25, 0.5, 0.75}) {
        Vec x(4);
        s.CalcDenseOutput(t0 + th * h, x);
        e = std::max(e, (x - Kepler::Exact(t0 + th * h)).cwiseAbs().maxCoeff());
      }
      return e;
    };
    ExpectOrder("dense output, one step, local", *t, err, 1, t->order == 4 ? 6 : 5,
                t->dense_order + 1, 0.15);
  }
}

// Global, on the linear system: the interpolant's largest error over all steps decreases like
// h^min(p_linear, q + 1) = h^4 (RODAS4: 4, 4) and h^5 (Rodas5P: 6, 5).
TEST(RosenbrockDenseOutput, GlobalOrder) {
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    LinearSystem sys;
    auto err = [&](int n) {
      Options o;
      o.fixed_step = 2.0 / n;
      Solver<kN> s(*t, 3, o);
      s.SetStopTime(2.0);
      s.Initialize(0.0, sys.Exact(0.0));
      double e = 0.0;
      while (s.current_time() < 2.0) {
        EXPECT_EQ(s.DoStep(sys), StepStatus::kAccepted);
        for (double th : {0.2, 0.5, 0.8}) {
          const double tt = s.previous_time() + th * s.last_step();
          Vec x(3);
          s.CalcDenseOutput(tt, x);
          e = std::max(e, (x - sys.Exact(tt)).cwiseAbs().maxCoeff());
        }
      }
      return e;
    };
    ExpectOrder("dense output over [0, 2]", *t, err, 8, 4, t->dense_order + 1, 0.15);
  }
}

TEST(RosenbrockDenseOutput, EndsOfTheStep) {
  VanDerPol sys;
  Options o;
  o.rtol = o.atol = 1e-6;
  Solver<kN> s(kRodas5P, 2, o);
  s.SetStopTime(2.0);
  s.Initialize(0.0, MakeVec({2.0, 0.0}));
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
    Vec x(2);
    s.CalcDenseOutput(s.previous_time(), x);
    EXPECT_EQ(x, s.previous_state());  // theta = 0: exactly x0
    s.CalcDenseOutput(s.current_time(), x);
    EXPECT_LT((x - s.current_state()).cwiseAbs().maxCoeff(),
              1e-15 * (1.0 + s.current_state().cwiseAbs().maxCoeff()));
  }
}

// =====================================================================================
// Stiff test problems against the Test Set's reference solutions
// =====================================================================================

struct Outcome {
  double max_rel_error;  // max_i |y_i - ref_i| / |ref_i|
  Stats stats;
};

template <class System>
Outcome Solve(const Tableau& tab, System sys, const Vec& x0, double t_end, const Vec& ref,
              double rtol, double atol) {
  Options o;
  o.rtol = rtol;
  o.atol = atol;
  o.max_steps = 1000000;
  Solver<kN> s(tab, static_cast<int>(x0.size()), o);
  const Vec y = RunTo(s, sys, 0.0, x0, t_end);
  EXPECT_EQ(s.current_time(), t_end);
  return {((y - ref).cwiseAbs().array() / ref.cwiseAbs().array()).maxCoeff(), s.stats()};
}

void Report(const char* problem, const Tableau& t, double rtol, const Outcome& r) {
  std::printf(
      "%-10s %-8s rtol %.0e: max rel error %.2e (%.1f digits), steps %ld, rejected %ld, f %ld, J "
      "%ld\n",
      problem, t.name, rtol, r.max_rel_error, -std::log10(r.max_rel_error), r.stats.steps,
      r.stats.rejected, r.stats.rhs_evals, r.stats.jac_evals);
}

// Tolerance proportionality: at rtol 1e-4, 1e-6, 1e-8 (atol as stated per problem) the largest
// relative error of any component at the end is at most `factor` rtol; the factors are the
// measured ones with a margin of at least 1.5 (the runs are deterministic).
TEST(RosenbrockStiffProblems, VanDerPolEps1e6) {
  for (const Tableau* t : {&kRodas4, &kRodas5P})
    for (double rtol : {1e-4, 1e-6, 1e-8}) {
      const Outcome r = Solve(*t, VanDerPol{}, MakeVec({2.0, 0.0}), 2.0, kVdpolRef, rtol, rtol);
      Report("VDPOL", *t, rtol, r);
      EXPECT_LT(r.max_rel_error, 3.0 * rtol)
          << t->name << " rtol " << rtol;  // >= log10(1/rtol) - 0.5 digits
    }
}

TEST(RosenbrockStiffProblems, RobertsonTo1e11) {
  for (const Tableau* t : {&kRodas4, &kRodas5P})
    for (double rtol : {1e-4, 1e-6, 1e-8}) {
      // atol 1e-6 rtol: y2 is about 1e-13 at the end, so its digits are those of atol / y2
      const Outcome r =
          Solve(*t, Robertson{}, MakeVec({1.0, 0.0, 0.0}), 1e11, kRoberRef, rtol, 1e-6 * rtol);
      Report("ROBER", *t, rtol, r);
      EXPECT_LT(r.max_rel_error, 10.0 * rtol)
          << t->name << " rtol " << rtol;  // >= log10(1/rtol) - 1 digits
    }
}

TEST(RosenbrockStiffProblems, Hires) {
  for (const Tableau* t : {&kRodas4, &kRodas5P})
    for (double rtol : {1e-4, 1e-6, 1e-8}) {
      const Outcome r = Solve(*t, Hires{}, MakeVec({1, 0, 0, 0, 0, 0, 0, 0.0057}), 321.8122,
                              kHiresRef, rtol, 1e-4 * rtol);
      Report("HIRES", *t, rtol, r);
      EXPECT_LT(r.max_rel_error, 2.0 * rtol)
          << t->name << " rtol " << rtol;  // >= log10(1/rtol) - 0.3 digits
    }
}

TEST(RosenbrockStiffProblems, FiniteDifferenceJacobianGivesTheSameDigits) {
  VanDerPol vdp;
  FiniteDifferenceJacobian<VanDerPol, kN> fd(vdp, 2, -1, /*autonomous=*/true);
  const Outcome analytic =
      Solve(kRodas5P, VanDerPol{}, MakeVec({2.0, 0.0}), 2.0, kVdpolRef, 1e-6, 1e-6);
  Options o;
  o.rtol = o.atol = 1e-6;
  Solver<kN> s(kRodas5P, 2, o);
  const Vec y = RunTo(s, fd, 0.0, MakeVec({2.0, 0.0}), 2.0);
  const double rel = ((y - kVdpolRef).cwiseAbs().array() / kVdpolRef.cwiseAbs().array()).maxCoeff();
  // difference quotients of relative size ~1e-8 in J: the same accuracy to within a factor 2
  EXPECT_LT(rel, 2.0 * analytic.max_rel_error + 1e-12);
  EXPECT_EQ(s.stats().jac_rhs_evals, 3 * s.stats().jac_evals);  // f(x) and 2 columns, autonomous
  EXPECT_EQ(s.stats().jac_rhs_evals, fd.jacobian_rhs_evals());
  // the solver's own evaluations: 8 per step from the Jacobian's point, 7 per retry, 2 for h0
  EXPECT_EQ(s.stats().rhs_evals, 8 * s.stats().steps + 7 * s.stats().rejected + 1);
}

TEST(RosenbrockStiffProblems, FiniteDifferenceTimeDerivative) {
  // non-autonomous: n_coupled + 2 evaluations per Jacobian; the result matches the analytic one
  ProtheroRobinson pr{-50.0};
  FiniteDifferenceJacobian<ProtheroRobinson, kN> fd(pr, 1);
  Options o;
  o.rtol = 1e-9;
  o.atol = 1e-12;
  Solver<kN> s(kRodas4, 1, o), sa(kRodas4, 1, o);
  const double y = RunTo(s, fd, 0.0, MakeVec({0.0}), 3.0)[0];
  ProtheroRobinson pra{-50.0};
  const double ya = RunTo(sa, pra, 0.0, MakeVec({0.0}), 3.0)[0];
  EXPECT_NEAR(y, std::sin(3.0), 1e-8);
  EXPECT_NEAR(y, ya, 1e-9);
  EXPECT_EQ(s.stats().jac_rhs_evals, 3 * s.stats().jac_evals);
}

// =====================================================================================
// Quadrature states
// =====================================================================================

// c0' = c1, c1' = -1e4 c0 - 1e3 c1 + sin t (eigenvalues -10.1, -989.9), quadratures
// q0' = c0^2, q1' = c1 sin t + c0 c1: W block lower triangular.
struct WithQuadratures {
  void Rhs(double t, const Vec& x, Vec& f) {
    f[0] = x[1];
    f[1] = -1e4 * x[0] - 1e3 * x[1] + std::sin(t);
    f[2] = x[0] * x[0];
    f[3] = x[1] * std::sin(t) + x[0] * x[1];
  }
  void Jacobian(double t, const Vec& x, Mat& J, Vec& dfdt) {
    J(0, 1) = 1.0;
    J(1, 0) = -1e4;
    J(1, 1) = -1e3;
    J(2, 0) = 2.0 * x[0];
    J(3, 0) = x[1];
    J(3, 1) = std::sin(t) + x[0];
    dfdt[1] = std::cos(t);
    dfdt[3] = x[1] * std::cos(t);
  }
};

TEST(RosenbrockQuadrature, SubstitutionEqualsCoupledSolve) {
  const Vec x0 = MakeVec({1e-3, 0.0, 0.0, 0.0});
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    for (bool fixed : {true, false}) {
      Vec y[2];
      Stats st[2];
      for (int k = 0; k < 2; ++k) {
        Options o;
        o.rtol = 1e-8;
        o.atol = 1e-12;
        if (fixed) o.fixed_step = 0.01;
        o.n_coupled = k == 0 ? 2 : 4;
        WithQuadratures sys;
        Solver<kN> s(*t, 4, o);
        y[k] = RunTo(s, sys, 0.0, x0, 3.0);
        st[k] = s.stats();
      }
      // same arithmetic up to the order of operations in the LU: equal to a few ulps of the
      // largest value each component takes (the step sequences are identical)
      EXPECT_EQ(st[0].steps, st[1].steps) << t->name;
      EXPECT_EQ(st[0].rejected, st[1].rejected) << t->name;
      for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(y[0][i], y[1][i], 1e-14 * std::max(std::abs(y[1][i]), 1e-3))
            << t->name << " state " << i;
    }
  }
}

// The solver with its sizes fixed at compile time (Solver<MaxN, n, n_coupled>, the form the
// finger uses) takes the same steps to the same numbers, bit for bit, as the runtime-size one:
// HIRES (all coupled) and a system with quadratures, both tableaus, states and dense output.
TEST(RosenbrockFixedSize, SameResultsBitForBit) {
  auto run = [](auto& s, auto& sys, const Vec& x0, double t_end, std::vector<Vec>& dense) {
    s.SetStopTime(t_end);
    s.Initialize(0.0, x0);
    while (s.current_time() < t_end) {
      if (s.DoStep(sys) != StepStatus::kAccepted) {
        ADD_FAILURE() << s.failure_message();
        break;
      }
      Vec x(x0.size());
      s.CalcDenseOutput(0.5 * (s.previous_time() + s.current_time()), x);
      dense.push_back(x);
    }
    return s.current_state();
  };
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    {
      Options o;
      o.rtol = 1e-7;
      o.atol = 1e-11;
      const Vec x0 = MakeVec({1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057});
      Hires a, b;
      Solver<kN> dyn(*t, 8, o);
      Solver<kN, 8, 8> fix(*t, 8, o);
      std::vector<Vec> da, db;
      EXPECT_TRUE(run(dyn, a, x0, 321.8122, da) == run(fix, b, x0, 321.8122, db)) << t->name;
      EXPECT_EQ(dyn.stats().steps, fix.stats().steps);
      EXPECT_EQ(dyn.stats().rejected, fix.stats().rejected);
      ASSERT_EQ(da.size(), db.size());
      for (std::size_t k = 0; k < da.size(); ++k)
        ASSERT_TRUE(da[k] == db[k]) << t->name << " step " << k;
    }
    {
      Options o;
      o.rtol = 1e-8;
      o.atol = 1e-12;
      o.n_coupled = 2;
      const Vec x0 = MakeVec({1e-3, 0.0, 0.0, 0.0});
      WithQuadratures a, b;
      Solver<kN> dyn(*t, 4, o);
      Solver<kN, 4, 2> fix(*t, 4, o);
      std::vector<Vec> da, db;
      EXPECT_TRUE(run(dyn, a, x0, 3.0, da) == run(fix, b, x0, 3.0, db)) << t->name;
      EXPECT_EQ(dyn.stats().steps, fix.stats().steps);
      ASSERT_EQ(da.size(), db.size());
      for (std::size_t k = 0; k < da.size(); ++k)
        ASSERT_TRUE(da[k] == db[k]) << t->name << " step " << k;
    }
  }
  // the sizes must be the fixed ones
  Options o;
  o.n_coupled = 2;
  EXPECT_THROW((Solver<kN, 4, 2>(kRodas5P, 5, o)), std::invalid_argument);
  o.n_coupled = 3;
  EXPECT_THROW((Solver<kN, 4, 2>(kRodas5P, 4, o)), std::invalid_argument);
}

// The scattered dense output (component i to out[index[i]]) equals the vector one to rounding.
TEST(RosenbrockDenseOutput, ScatteredEqualsVectorForm) {
  Options o;
  o.rtol = 1e-8;
  o.atol = 1e-12;
  Hires sys;
  Solver<kN> s(kRodas5P, 8, o);
  s.SetStopTime(5.0);
  s.Initialize(0.0, MakeVec({1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057}));
  const int index[8] = {7, 6, 5, 4, 3, 2, 1, 0};
  int checked = 0;
  while (s.current_time() < 5.0 && s.DoStep(sys) == StepStatus::kAccepted) {
    for (double th : {0.0, 0.3, 0.77, 1.0}) {
      const double t = s.previous_time() + th * (s.current_time() - s.previous_time());
      Vec x(8);
      s.CalcDenseOutput(t, x);
      double out[8];
      s.CalcDenseOutput(t, out, index);
      for (int i = 0; i < 8; ++i)
        ASSERT_NEAR(out[index[i]], x[i], 4e-16 * std::max(1.0, std::abs(x[i])));
      ++checked;
    }
  }
  EXPECT_GT(checked, 40);
}

TEST(RosenbrockQuadrature, QuadratureIsExactForAPolynomialIntegrand) {
  // x0' = -2 x0 (coupled), q' = 3 t^2 + x0: q(t) = t^3 + (1 - e^-2t) / 2
  struct Sys {
    void Rhs(double t, const Vec& x, Vec& f) {
      f[0] = -2.0 * x[0];
      f[1] = 3.0 * t * t + x[0];
    }
    void Jacobian(double t, const Vec&, Mat& J, Vec& dfdt) {
      J(0, 0) = -2.0;
      J(1, 0) = 1.0;
      dfdt[1] = 6.0 * t;
    }
  } sys;
  Options o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.n_coupled = 1;
  Solver<kN> s(kRodas5P, 2, o);
  const Vec y = RunTo(s, sys, 0.0, MakeVec({1.0, 0.0}), 2.0);
  EXPECT_NEAR(y[0], std::exp(-4.0), 1e-11);
  EXPECT_NEAR(y[1], 8.0 + 0.5 * (1.0 - std::exp(-4.0)), 1e-9);
}

// =====================================================================================
// Events
// =====================================================================================

// A ball dropped from 1 m bounces with restitution 0.8: x'' = -g is integrated exactly (up to
// rounding: the solution is quadratic, within every tableau's order and its dense output's), so
// the located bounce times must match the closed form t_1 = sqrt(2 h0 / g),
// t_(k+1) = t_k + 2 e^k v_1 / g to the root finder's 1e-13 relative tolerance (asserted 1e-12).
TEST(RosenbrockEvents, BouncingBallTimes) {
  struct Ball {
    void Rhs(double, const Vec& x, Vec& f) {
      f[0] = x[1];
      f[1] = -9.81;
    }
    void Jacobian(double, const Vec&, Mat& J, Vec&) { J(0, 1) = 1.0; }
  };
  for (const Tableau* t : {&kRodas4, &kRodas5P}) {
    Ball ball;
    Options o;
    o.rtol = 1e-8;
    o.atol = 1e-10;
    o.hmax = 0.05;
    Solver<kN> s(*t, 2, o);
    s.SetStopTime(10.0);
    s.Initialize(0.0, MakeVec({1.0, 0.0}), 1e-3);
    const double g = 9.81, e = 0.8, v1 = std::sqrt(2.0 * 1.0 * g);
    double t_exact = v1 / g, v = v1;
    int bounces = 0;
    EventOptions eo;
    eo.direction = EventDirection::kFalling;
    EventHit<kN> hit;
    while (s.current_time() < 10.0 && bounces < 8) {
      ASSERT_EQ(s.DoStep(ball), StepStatus::kAccepted) << s.failure_message();
      if (LocateEvent(
              s, [](double, const Vec& x) { return x[0]; }, hit, eo)) {
        EXPECT_NEAR(hit.t, t_exact, 1e-12 * t_exact) << t->name << " bounce " << bounces;
        EXPECT_LE(hit.g, 0.0);           // at or just past the crossing
        EXPECT_GE(hit.t, hit.t_before);  // the bracket
        EXPECT_LT(hit.t - hit.t_before, 1e-13 * 10.0);
        Vec x = hit.x;
        x[0] = 0.0;
        x[1] = -e * x[1];
        s.Reset(hit.t, x);
        ++bounces;
        v *= e;
        t_exact += 2.0 * v / g;
      }
    }
    EXPECT_EQ(bounces, 8) << t->name;
  }
}

// cos t crosses zero at pi/2 and 3 pi/2 (x'' = -x, x(0) = 1): at rtol 1e-12 the dense output's
// error near the crossing is below 1e-12, so the located times are within 1e-12 of the truth.
TEST(RosenbrockEvents, OscillatorCrossings) {
  struct Osc {
    void Rhs(double, const Vec& x, Vec& f) {
      f[0] = x[1];
      f[1] = -x[0];
    }
    void Jacobian(double, const Vec&, Mat& J, Vec&) {
      J(0, 1) = 1.0;
      J(1, 0) = -1.0;
    }
  } osc;
  Options o;
  o.rtol = 1e-13;
  o.atol = 1e-15;
  Solver<kN> s(kRodas5P, 2, o);
  s.SetStopTime(5.0);
  s.Initialize(0.0, MakeVec({1.0, 0.0}));
  std::vector<double> found;
  EventHit<kN> hit;
  while (s.current_time() < 5.0) {
    ASSERT_EQ(s.DoStep(osc), StepStatus::kAccepted);
    if (LocateEvent(
            s, [](double, const Vec& x) { return x[0]; }, hit))
      found.push_back(hit.t);
  }
  ASSERT_EQ(found.size(), 2u);
  EXPECT_NEAR(found[0], 0.5 * M_PI, 1e-12);
  EXPECT_NEAR(found[1], 1.5 * M_PI, 1e-12);
}

TEST(RosenbrockEvents, DirectionAndNoEvent) {
  LinearSystem sys;
  Options o;
  o.fixed_step = 0.05;
  Solver<kN> s(kRodas4, 3, o);
  s.SetStopTime(1.0);
  s.Initialize(0.0, sys.Exact(0.0));
  ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
  EventHit<kN> hit;
  const double level = 0.5 * (s.previous_time() + s.current_time());
  auto g = [&](double t, const Vec&) { return t - level; };  // rises through 0 mid-step
  EventOptions rising, falling;
  rising.direction = EventDirection::kRising;
  falling.direction = EventDirection::kFalling;
  EXPECT_TRUE(LocateEvent(s, g, hit, rising));
  EXPECT_NEAR(hit.t, level, 1e-15);
  EXPECT_FALSE(LocateEvent(s, g, hit, falling));
  EXPECT_FALSE(LocateEvent(
      s, [](double, const Vec&) { return 1.0; }, hit));
}

// =====================================================================================
// Step budget, stop time, failure paths
// =====================================================================================

TEST(RosenbrockFailures, StepBudget) {
  VanDerPol sys;
  Options o;
  o.rtol = o.atol = 1e-6;
  o.max_steps = 50;
  Solver<kN> s(kRodas4, 2, o);
  s.SetStopTime(2.0);
  s.Initialize(0.0, MakeVec({2.0, 0.0}));
  StepStatus st = StepStatus::kAccepted;
  int calls = 0;
  while (s.current_time() < 2.0 && (st = s.DoStep(sys)) == StepStatus::kAccepted) ++calls;
  EXPECT_EQ(st, StepStatus::kFailed);
  EXPECT_EQ(calls, 50);
  EXPECT_EQ(s.stats().steps, 50);
  EXPECT_EQ(s.failure(), Failure::kStepBudget);
  EXPECT_NE(s.failure_message().find("max_steps"), std::string::npos) << s.failure_message();
  EXPECT_EQ(s.DoStep(sys), StepStatus::kFailed);  // stays failed
}

TEST(RosenbrockFailures, StepSizeUnderflowAtBlowUp) {
  // y' = y^2, y(0) = 1: y = 1 / (1 - t) blows up at t = 1
  struct BlowUp {
    void Rhs(double, const Vec& y, Vec& f) { f[0] = y[0] * y[0]; }
    void Jacobian(double, const Vec& y, Mat& J, Vec&) { J(0, 0) = 2.0 * y[0]; }
  } sys;
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-8;
  o.hmin = 1e-10;
  Solver<kN> s(kRodas5P, 1, o);
  s.SetStopTime(2.0);
  s.Initialize(0.0, MakeVec({1.0}));
  while (s.DoStep(sys) == StepStatus::kAccepted) {
  }
  // (the linearly implicit steps may land a little beyond the pole before the step collapses)
  EXPECT_EQ(s.failure(), Failure::kStepSizeUnderflow) << s.failure_message();
  EXPECT_NEAR(s.current_time(), 1.0, 1e-4);
  EXPECT_NE(s.failure_message().find("step size underflow at t = "), std::string::npos)
      << s.failure_message();
  EXPECT_NE(s.failure_message().find(" s: h = "), std::string::npos) << s.failure_message();
}

// f is NaN for t > 0.5: attempts reaching past 0.5 are rejected and retried with half the step,
// so the solver creeps up to 0.5 until the step underflows, and says so with the time.
TEST(RosenbrockFailures, NonFiniteRightHandSidePastATime) {
  struct NanPast {
    void Rhs(double t, const Vec& y, Vec& f) { f[0] = t > 0.5 ? std::nan("") : -y[0]; }
    void Jacobian(double, const Vec&, Mat& J, Vec&) { J(0, 0) = -1.0; }
  } sys;
  Options o;
  o.hmax = 0.01;
  Solver<kN> s(kRodas4, 1, o);
  s.SetStopTime(1.0);
  s.Initialize(0.0, MakeVec({1.0}));
  while (s.DoStep(sys) == StepStatus::kAccepted) {
  }
  EXPECT_EQ(s.failure(), Failure::kStepSizeUnderflow) << s.failure_message();
  EXPECT_LE(s.current_time(), 0.5);
  EXPECT_GT(s.current_time(), 0.5 - 1e-12);
  EXPECT_GT(s.stats().rejected, 10);
  EXPECT_NEAR(s.current_state()[0], std::exp(-s.current_time()), 1e-6);
  EXPECT_NE(s.failure_message().find("t = 0.49999"), std::string::npos) << s.failure_message();
}

// Every stage is NaN once the solver has reached t >= 0.3 (a model that fails away from its
// last good point): no step size helps, so it fails after max_consecutive_rejections.
TEST(RosenbrockFailures, TooManyConsecutiveRejections) {
  struct NanAway {
    double anchor = 0.0;  // where the solver last took the Jacobian: its accepted point
    void Rhs(double t, const Vec& y, Vec& f) {
      f[0] = anchor >= 0.3 && t != anchor ? std::nan("") : -y[0];
    }
    void Jacobian(double t, const Vec&, Mat& J, Vec&) {
      anchor = t;
      J(0, 0) = -1.0;
    }
  } sys;
  Options o;
  o.max_consecutive_rejections = 12;
  o.hmax = 0.01;
  Solver<kN> s(kRodas4, 1, o);
  s.SetStopTime(1.0);
  s.Initialize(0.0, MakeVec({1.0}));
  while (s.DoStep(sys) == StepStatus::kAccepted) {
  }
  EXPECT_EQ(s.failure(), Failure::kTooManyRejections) << s.failure_message();
  EXPECT_GE(s.current_time(), 0.3);
  EXPECT_LT(s.current_time(), 0.3 + 0.01);
  EXPECT_NE(s.failure_message().find("too many consecutive rejected steps"), std::string::npos);
  EXPECT_NE(s.failure_message().find("t = 0.3"), std::string::npos) << s.failure_message();
}

// A single NaN (a transient failure of the model) costs one rejection and nothing else.
TEST(RosenbrockFailures, TransientNonFiniteValueIsRetried) {
  struct OnceNan {
    bool done = false;
    void Rhs(double t, const Vec& y, Vec& f) {
      f[0] = -y[0];
      if (t > 0.3 && !done) {
        done = true;
        f[0] = std::numeric_limits<double>::infinity();
      }
    }
    void Jacobian(double, const Vec&, Mat& J, Vec&) { J(0, 0) = -1.0; }
  } sys;
  Options o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  Solver<kN> s(kRodas5P, 1, o);
  const Vec y = RunTo(s, sys, 0.0, MakeVec({1.0}), 1.0);
  EXPECT_TRUE(sys.done);
  EXPECT_GE(s.stats().rejected, 1);
  EXPECT_NEAR(y[0], std::exp(-1.0), 1e-10);
}

TEST(RosenbrockFailures, NonFiniteAtTheStartFails) {
  struct Bad {
    void Rhs(double, const Vec&, Vec& f) { f[0] = std::nan(""); }
    void Jacobian(double, const Vec&, Mat&, Vec&) {}
  } sys;
  Solver<kN> s(kRodas4, 1);
  s.Initialize(0.0, MakeVec({1.0}), 0.1);
  EXPECT_EQ(s.DoStep(sys), StepStatus::kFailed);
  EXPECT_EQ(s.failure(), Failure::kNonFiniteAtStart);
}

TEST(RosenbrockFailures, StopTimeIsHitExactlyAndNotPassed) {
  VanDerPol sys;
  Options o;
  o.rtol = o.atol = 1e-5;
  Solver<kN> s(kRodas5P, 2, o);
  const double stops[] = {0.1, 0.1 + 1e-9, 0.7, 2.0};  // including a tiny segment
  s.Initialize(0.0, MakeVec({2.0, 0.0}));
  for (double stop : stops) {
    s.SetStopTime(stop);
    while (s.current_time() < stop) {
      ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
      EXPECT_LE(s.current_time(), stop);
    }
    EXPECT_EQ(s.current_time(), stop);
    s.Reset(stop, s.current_state());  // as at an input breakpoint
  }
  EXPECT_EQ(s.DoStep(sys), StepStatus::kFailed);
  EXPECT_EQ(s.failure(), Failure::kAtStopTime);
  s.SetStopTime(2.5);  // kAtStopTime is not sticky: a later stop time goes on, without a Reset
  EXPECT_EQ(s.DoStep(sys), StepStatus::kAccepted);
  EXPECT_EQ(s.failure(), Failure::kNone);
  EXPECT_EQ(s.previous_time(), 2.0);
  Vec x2(2);
  s.CalcDenseOutput(2.0, x2);
  const double rel =
      ((x2 - kVdpolRef).cwiseAbs().array() / kVdpolRef.cwiseAbs().array()).maxCoeff();
  EXPECT_LT(rel, 3e-4);
}

TEST(RosenbrockOptions, HmaxAndResetKeepTheSuggestedStep) {
  Hires sys;
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-10;
  o.hmax = 2.0;
  Solver<kN> s(kRodas4, 8, o);
  s.SetStopTime(321.8122);
  s.Initialize(0.0, MakeVec({1, 0, 0, 0, 0, 0, 0, 0.0057}));
  double largest = 0.0;
  while (s.current_time() < 100.0) {
    ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
    largest = std::max(largest, s.last_step());
  }
  EXPECT_EQ(largest, 2.0);  // HIRES wants far longer steps here: hmax binds
  const double h = s.suggested_step();
  s.Reset(s.current_time(), s.current_state());
  EXPECT_EQ(s.suggested_step(), h);
  ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
  EXPECT_EQ(s.last_step(), h);  // the first step after a Reset is the suggestion, accepted
}

TEST(RosenbrockOptions, PerComponentAbsoluteTolerance) {
  // a vector of equal entries is the scalar atol; a looser atol on the small component y2 of
  // ROBER (at most 3.7e-5) takes fewer steps
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-12;
  Robertson sys;
  Solver<kN> a(kRodas5P, 3, o), b(kRodas5P, 3, o), c(kRodas5P, 3, o);
  b.SetAbsoluteTolerances(MakeVec({1e-12, 1e-12, 1e-12}));
  c.SetAbsoluteTolerances(MakeVec({1e-12, 1e-8, 1e-12}));
  const Vec ya = RunTo(a, sys, 0.0, MakeVec({1.0, 0.0, 0.0}), 1e11);
  const Vec yb = RunTo(b, sys, 0.0, MakeVec({1.0, 0.0, 0.0}), 1e11);
  const Vec yc = RunTo(c, sys, 0.0, MakeVec({1.0, 0.0, 0.0}), 1e11);
  EXPECT_EQ(ya, yb);
  EXPECT_EQ(a.stats().steps, b.stats().steps);
  EXPECT_LT(c.stats().steps, a.stats().steps);
  EXPECT_LT(std::abs(ya[1] - kRoberRef[1]) / kRoberRef[1], 1e-4);
  EXPECT_LT(std::abs(yc[1] - kRoberRef[1]) / kRoberRef[1],
            1e-4);  // (rtol still governs y2's digits)
}

TEST(RosenbrockFailures, SingularMatrixIsRetriedWithHalfTheStep) {
  // y' = 4 y with h = 1 and gamma = 1/4: I/(h gamma) - J = 0, singular; h = 1/2 is not.
  struct Grow {
    void Rhs(double, const Vec& y, Vec& f) { f[0] = 4.0 * y[0]; }
    void Jacobian(double, const Vec&, Mat& J, Vec&) { J(0, 0) = 4.0; }
  } sys;
  Options o;
  o.fixed_step = 1.0;
  Solver<kN> s(kRodas4, 1, o);
  s.SetStopTime(10.0);
  s.Initialize(0.0, MakeVec({1.0}));
  ASSERT_EQ(s.DoStep(sys), StepStatus::kAccepted);
  EXPECT_EQ(s.last_step(), 0.5);
  EXPECT_EQ(s.stats().decompositions, 2);
}

TEST(RosenbrockFailures, CountersPerStep) {
  // RODAS4: per accepted step 1 Jacobian, 6 RHS (f(x0) and 5 stages), 1 LU, 6 solves; per
  // rejected attempt 5 RHS, 1 LU, 6 solves; 1 RHS for the initial-step probe.
  Hires sys;
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-10;
  Solver<kN> s(kRodas4, 8, o);
  RunTo(s, sys, 0.0, MakeVec({1, 0, 0, 0, 0, 0, 0, 0.0057}), 321.8122);
  const Stats& st = s.stats();
  EXPECT_EQ(st.jac_evals, st.steps);
  EXPECT_EQ(st.rhs_evals, 6 * st.steps + 5 * st.rejected + 1);
  EXPECT_EQ(st.decompositions, st.steps + st.rejected);
  EXPECT_EQ(st.solves, 6 * (st.steps + st.rejected));
  EXPECT_EQ(st.jac_rhs_evals, 0);
}

// =====================================================================================
// No heap allocation in the step loop
// =====================================================================================

template <class System>
void CountAllocations(const Tableau& tab, System& sys, const Vec& x0, double t_end, int n_coupled,
                      long* news, long* eigen_heap) {
  Options o;
  o.rtol = o.atol = 1e-6;
  o.n_coupled = n_coupled;
  Solver<kN> s(tab, static_cast<int>(x0.size()), o);  // construction may allocate; stepping may not
  s.SetStopTime(t_end);
  Vec x(x0.size());
  EventHit<kN> hit;
  rbtest::new_calls = 0;
  rbtest::eigen_heap_allocations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  rbtest::counting = true;
  s.Initialize(0.0, x0);
  long steps = 0;
  while (s.current_time() < t_end && s.DoStep(sys) == StepStatus::kAccepted) {
    s.CalcDenseOutput(0.5 * (s.previous_time() + s.current_time()), x);
    LocateEvent(
        s, [](double, const Vec& y) { return y[0] - 0.5; }, hit);
    ++steps;
  }
  s.Reset(s.current_time(), s.current_state());
  rbtest::counting = false;
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(steps, 10);
  EXPECT_EQ(s.failure(), Failure::kNone);
  *news = rbtest::new_calls;
  *eigen_heap = rbtest::eigen_heap_allocations;
}

TEST(RosenbrockAllocation, StepLoopAllocatesNothing) {
  // the counter works: one allocation inside the window is seen
  rbtest::new_calls = 0;
  rbtest::counting = true;
  auto* probe = new std::vector<int>(3);
  rbtest::counting = false;
  delete probe;
  EXPECT_GE(rbtest::new_calls.load(), 1);
  {
    Eigen::internal::set_is_malloc_allowed(false);
    rbtest::eigen_heap_allocations = 0;
    Eigen::VectorXd heap(10);  // a dynamic Eigen vector: seen by EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_GE(rbtest::eigen_heap_allocations.load(), 1);
  }
  long news = -1, heap = -1;
  VanDerPol vdp;
  CountAllocations(kRodas5P, vdp, MakeVec({2.0, 0.0}), 2.0, -1, &news, &heap);
  EXPECT_EQ(news, 0);
  EXPECT_EQ(heap, 0);
  Hires hires;
  CountAllocations(kRodas4, hires, MakeVec({1, 0, 0, 0, 0, 0, 0, 0.0057}), 321.8122, -1, &news,
                   &heap);
  EXPECT_EQ(news, 0);
  EXPECT_EQ(heap, 0);
  WithQuadratures quad;
  CountAllocations(kRodas5P, quad, MakeVec({1e-3, 0.0, 0.0, 0.0}), 3.0, 2, &news, &heap);
  EXPECT_EQ(news, 0);
  EXPECT_EQ(heap, 0);
  FiniteDifferenceJacobian<VanDerPol, kN> fd(vdp, 2);
  CountAllocations(kRodas4, fd, MakeVec({2.0, 0.0}), 2.0, -1, &news, &heap);
  EXPECT_EQ(news, 0);
  EXPECT_EQ(heap, 0);
}

}  // namespace

// A restart at every switch of a piecewise-constant input (as the finger's driver does at input
// breakpoints and controller samples): y' = -lambda (y - u), z' = y - z, u alternating 1, 0
// every 10 ms, lambda = 1e3. Exact on each segment (tau from its start, u held):
// y = u + (y0 - u) e^(-lambda tau), z = u + B e^(-lambda tau) + (z0 - u - B) e^(-tau),
// B = (y0 - u) / (1 - lambda). With Options::restart_memory each restart tries at most the step
// proposed after the previous restart's first step, not the long step planned at the end of
// the previous segment, whose error estimate at the switch does not shrink as h^5.
struct SwitchedRun {
  long rejected = 0;  // after the first two segments
  long attempts = 0;  // accepted + rejected, all segments
  double max_err = 0.0;
};
SwitchedRun RunSwitched(bool restart_memory) {
  struct Switched {
    double lambda = 1e3, u = 0.0;
    void Rhs(double, const Vec& x, Vec& f) {
      f[0] = -lambda * (x[0] - u);
      f[1] = x[0] - x[1];
    }
    void Jacobian(double, const Vec&, Mat& J, Vec&) {
      J(0, 0) = -lambda;
      J(1, 0) = 1.0;
      J(1, 1) = -1.0;
    }
  } sys;
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  o.restart_memory = restart_memory;
  Solver<kN> s(kRodas5P, 2, o);
  const double period = 0.01;
  double y = 0.0, z = 0.0;  // the exact solution at the segment starts
  s.Initialize(0.0, MakeVec({y, z}));
  SwitchedRun out;
  for (int k = 0; k < 200; ++k) {
    sys.u = k % 2 == 0 ? 1.0 : 0.0;
    const double t0 = k * period, t1 = (k + 1) * period;
    if (k > 0) s.Reset(t0, s.current_state());
    s.SetStopTime(t1);
    const long rejected_before = s.stats().rejected;
    while (s.current_time() < t1)
      if (s.DoStep(sys) != StepStatus::kAccepted) return {};
    if (k >= 2) out.rejected += s.stats().rejected - rejected_before;
    const double b = (y - sys.u) / (1.0 - sys.lambda), ey = std::exp(-sys.lambda * period);
    const double y1 = sys.u + (y - sys.u) * ey;
    const double z1 = sys.u + b * ey + (z - sys.u - b) * std::exp(-period);
    y = y1;
    z = z1;
    out.max_err = std::max(
        {out.max_err, std::abs(s.current_state()[0] - y), std::abs(s.current_state()[1] - z)});
  }
  out.attempts = s.stats().steps + s.stats().rejected;
  return out;
}

TEST(RosenbrockRestart, SwitchedInputRestartsWithFewerRejections) {
  const SwitchedRun with = RunSwitched(true), without = RunSwitched(false);
  // both accurate: rtol 1e-6 on values of order 1, over 200 restarts
  EXPECT_LT(with.max_err, 1e-5);
  EXPECT_LT(without.max_err, 1e-5);
  // 198 restarts counted: 2 rejected attempts each without the memory (measured 396), one
  // every other restart with it (99); the memory's first steps are shorter, so the attempts
  // fall less, 4,499 -> 4,202 (on the finger's sampled controller: 15,097 -> 8,540)
  EXPECT_GE(without.rejected, 300);
  EXPECT_LE(with.rejected, 120);
  EXPECT_LT(static_cast<double>(with.attempts), 0.95 * static_cast<double>(without.attempts));
}
