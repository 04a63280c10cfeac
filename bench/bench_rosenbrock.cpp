// The Rosenbrock solver (RODAS4, Rodas5P) against CVODE (BDF, dense direct solver) at matched
// accuracy on two stiff problems of the Test Set for IVP Solvers: VDPOL (Van der Pol, eps = 1e-6,
// t in [0, 2]) and HIRES (t in [0, 321.8122]). All three get the same analytic Jacobian.
//
// Matched accuracy: for each CVODE tolerance (rtol 1e-6 and 1e-8; atol = rtol for VDPOL,
// 1e-4 rtol for HIRES), CVODE's error E (max relative error of the final state against the
// Test Set's reference) is measured first; each Rosenbrock method then runs at the loosest
// rtol of the grid 10^(-k/8) whose error is at most E. The program prints, after Google
// Benchmark's table, each method's CPU time as a ratio to CVODE's in the same run.
#include <benchmark/benchmark.h>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "../src/integration/rosenbrock.hpp"

namespace {

namespace rb = tcpfinger::rosenbrock;
constexpr int kN = 8;
using Vec = rb::Vector<kN>;
using Mat = rb::Matrix<kN>;

struct VanDerPol {
  static constexpr double kEps = 1e-6;
  void Rhs(double, const Vec& y, Vec& dy) {
    dy[0] = y[1];
    dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / kEps;
  }
  void Jacobian(double, const Vec& y, Mat& J, Vec&) {
    J(0, 1) = 1.0;
    J(1, 0) = (-2.0 * y[0] * y[1] - 1.0) / kEps;
    J(1, 1) = (1.0 - y[0] * y[0]) / kEps;
  }
};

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

struct Problem {
  const char* name;
  int n;
  double t_end;
  double atol_factor;  // atol = atol_factor * rtol
  std::vector<double> x0, ref;
};

// The Test Set's reference solutions (vdpol.f, hires.f: subroutine solut / hiressol).
const Problem kVdpol{"VDPOL", 2,          2.0,
                     1.0,     {2.0, 0.0}, {0.1706167732170483e+01, -0.8928097010247975e+00}};
const Problem kHires{
    "HIRES",
    8,
    321.8122,
    1e-4,
    {1, 0, 0, 0, 0, 0, 0, 0.0057},
    {0.7371312573325668e-3, 0.1442485726316185e-3, 0.5888729740967575e-4, 0.1175651343283149e-2,
     0.2386356198831331e-2, 0.6238968252742796e-2, 0.2849998395185769e-2, 0.2850001604814231e-2}};

double MaxRelError(const Problem& p, const double* y) {
  double e = 0.0;
  for (int i = 0; i < p.n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    e = std::max(e, std::abs(y[i] - p.ref[k]) / std::abs(p.ref[k]));
  }
  return e;
}

struct Result {
  double error = 0.0;
  long steps = 0, rhs = 0, jac = 0;
};

// ---- Rosenbrock ----
template <class System>
Result RunRosenbrock(const rb::Tableau& tab, const Problem& p, double rtol) {
  rb::Options o;
  o.rtol = rtol;
  o.atol = p.atol_factor * rtol;
  o.max_steps = 10000000;
  rb::Solver<kN> s(tab, p.n, o);
  Vec x0(p.n);
  for (int i = 0; i < p.n; ++i) x0[i] = p.x0[static_cast<std::size_t>(i)];
  s.SetStopTime(p.t_end);
  s.Initialize(0.0, x0);
  System sys;
  while (s.current_time() < p.t_end)
    if (s.DoStep(sys) != rb::StepStatus::kAccepted) return {1e300, 0, 0, 0};
  return {MaxRelError(p, s.current_state().data()), s.stats().steps, s.stats().rhs_evals,
          s.stats().jac_evals};
}

// ---- CVODE: the problem's own Rhs/Jacobian through SUNDIALS' callbacks ----
template <class System>
int CvRhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const int n = static_cast<int>(N_VGetLength_Serial(y));
  Vec x = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(y), n), dx(n);
  static_cast<System*>(user)->Rhs(t, x, dx);
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ydot), n) = dx;
  return 0;
}

template <class System>
int CvJac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector, N_Vector,
          N_Vector) {
  const int n = static_cast<int>(N_VGetLength_Serial(y));
  Vec x = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(y), n), dfdt = Vec::Zero(n);
  Mat J = Mat::Zero(n, n);
  static_cast<System*>(user)->Jacobian(t, x, J, dfdt);
  for (int j = 0; j < n; ++j) {
    sunrealtype* col = SUNDenseMatrix_Column(jac, j);
    for (int i = 0; i < n; ++i) col[i] = J(i, j);
  }
  return 0;
}

template <class System>
class Cvode {
 public:
  explicit Cvode(const Problem& p) : p_(p) {
    SUNContext_Create(nullptr, &ctx_);
    y_ = N_VNew_Serial(p.n, ctx_);
    Load();
    mem_ = CVodeCreate(CV_BDF, ctx_);
    CVodeInit(mem_, CvRhs<System>, 0.0, y_);
    CVodeSetUserData(mem_, &sys_);
    A_ = SUNDenseMatrix(p.n, p.n, ctx_);
    ls_ = SUNLinSol_Dense(y_, A_, ctx_);
    CVodeSetLinearSolver(mem_, ls_, A_);
    CVodeSetJacFn(mem_, CvJac<System>);
    CVodeSetMaxNumSteps(mem_, 10000000);
    CVodeSetStopTime(mem_, p.t_end);
  }
  ~Cvode() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  Result Run(double rtol) {
    Load();
    CVodeReInit(mem_, 0.0, y_);
    CVodeSStolerances(mem_, rtol, p_.atol_factor * rtol);
    CVodeSetStopTime(mem_, p_.t_end);
    sunrealtype t = 0.0;
    if (CVode(mem_, p_.t_end, y_, &t, CV_NORMAL) < 0) return {1e300, 0, 0, 0};
    Result r;
    r.error = MaxRelError(p_, N_VGetArrayPointer(y_));
    CVodeGetNumSteps(mem_, &r.steps);
    CVodeGetNumRhsEvals(mem_, &r.rhs);
    CVodeGetNumJacEvals(mem_, &r.jac);
    return r;
  }

 private:
  void Load() {
    for (int i = 0; i < p_.n; ++i) N_VGetArrayPointer(y_)[i] = p_.x0[static_cast<std::size_t>(i)];
  }
  const Problem& p_;
  System sys_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
};

// The loosest rtol = 10^(-k/8) whose error is at most `target`.
template <class System>
double MatchedRtol(const rb::Tableau& tab, const Problem& p, double target) {
  for (int k = 8; k <= 112; ++k) {
    const double rtol = std::pow(10.0, -k / 8.0);
    if (RunRosenbrock<System>(tab, p, rtol).error <= target) return rtol;
  }
  return 1e-14;
}

void SetCounters(benchmark::State& state, const Result& r, double rtol) {
  state.counters["rtol"] = rtol;
  state.counters["max_rel_error"] = r.error;
  state.counters["steps"] = static_cast<double>(r.steps);
  state.counters["rhs_evals"] = static_cast<double>(r.rhs);
  state.counters["jac_evals"] = static_cast<double>(r.jac);
}

template <class System>
void Register(const Problem& p, double cvode_rtol) {
  const std::string tag =
      std::string(p.name) + "/cvode_rtol:" + (cvode_rtol == 1e-6 ? "1e-6" : "1e-8");
  const double target = Cvode<System>(p).Run(cvode_rtol).error;
  benchmark::RegisterBenchmark((tag + "/CVODE").c_str(), [&p, cvode_rtol](benchmark::State& state) {
    Cvode<System> cv(p);
    Result r;
    for (auto _ : state) {
      r = cv.Run(cvode_rtol);
      benchmark::DoNotOptimize(r);
    }
    SetCounters(state, r, cvode_rtol);
  })->Unit(benchmark::kMicrosecond);
  for (const rb::Tableau* tab : {&rb::kRodas4, &rb::kRodas5P}) {
    const double rtol = MatchedRtol<System>(*tab, p, target);
    benchmark::RegisterBenchmark((tag + "/" + tab->name).c_str(), [&p, tab,
                                                                   rtol](benchmark::State& state) {
      Result r;
      for (auto _ : state) {
        r = RunRosenbrock<System>(*tab, p, rtol);
        benchmark::DoNotOptimize(r);
      }
      SetCounters(state, r, rtol);
    })->Unit(benchmark::kMicrosecond);
  }
}

// The linear algebra of one RODAS4 step on an n x n W = I/(h gamma) - J: one decomposition and
// six solves, with Eigen::PartialPivLU and with rosenbrock::PivotedLu on the same
// fixed-capacity matrix (capacity 12; J seeded random, W diagonally dominant as for a small h).
constexpr int kLuMax = 12;
using Mat12 = rb::Matrix<kLuMax>;
using Vec12 = rb::Vector<kLuMax>;
Mat12 RandomW(int n) {
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat12 w(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) w(i, j) = u(gen) + (i == j ? 2.0 * n : 0.0);
  return w;
}

void BM_LuEigenPartialPivLU(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Mat12 w = RandomW(n);
  Eigen::PartialPivLU<Mat12> lu(n);
  Vec12 b = Vec12::Ones(n), x(n);
  for (auto _ : state) {
    lu.compute(w);
    for (int k = 0; k < 6; ++k) {
      x = lu.solve(b);
      b[0] = x[n - 1];
    }
    benchmark::DoNotOptimize(b.data());
  }
}
void BM_LuPivotedLu(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Mat12 w = RandomW(n);
  rb::PivotedLu<kLuMax> lu;
  Vec12 b = Vec12::Ones(n), x(n);
  for (auto _ : state) {
    lu.Compute(w);
    for (int k = 0; k < 6; ++k) {
      x = b;
      lu.Solve(x);
      b[0] = x[n - 1];
    }
    benchmark::DoNotOptimize(b.data());
  }
}
BENCHMARK(BM_LuEigenPartialPivLU)->Arg(2)->Arg(6)->Arg(8)->Arg(12);
BENCHMARK(BM_LuPivotedLu)->Arg(2)->Arg(6)->Arg(8)->Arg(12);

// Console output as usual, plus each method's CPU time over CVODE's of the same problem and
// tolerance (the median when --benchmark_repetitions is given).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  RatioReporter() : ConsoleReporter(OO_Tabular) {}  // no colour codes (the output goes to files)
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type == Run::RT_Iteration || median) {
        const std::string name = r.run_name.function_name;
        if (median || !has_median_[name]) cpu_[name] = r.GetAdjustedCPUTime();
        if (median) has_median_[name] = true;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void PrintRatios() const {
    std::printf("\nCPU time / CVODE's at matched accuracy:\n");
    for (const auto& [name, cpu] : cpu_) {
      const std::string base = name.substr(0, name.rfind('/')) + "/CVODE";
      const auto it = cpu_.find(base);
      if (it != cpu_.end() && name != base)
        std::printf("  %-40s %.3f\n", name.c_str(), cpu / it->second);
    }
  }

 private:
  std::map<std::string, double> cpu_;
  std::map<std::string, bool> has_median_;
};

}  // namespace

int main(int argc, char** argv) {
  for (double tol : {1e-6, 1e-8}) {
    Register<VanDerPol>(kVdpol, tol);
    Register<Hires>(kHires, tol);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios();
  benchmark::Shutdown();
  return 0;
}
