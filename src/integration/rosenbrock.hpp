#pragma once
/// @file rosenbrock.hpp
/// A Rosenbrock (linearly implicit, one-step) method for stiff ODEs x' = f(t, x) with an
/// embedded error estimate, step-size control and dense output; header-only, no heap
/// allocation in the step loop. Tableaus: rosenbrock_tableau.hpp (RODAS4, Rodas5P).
///
/// One step from (t0, x0) with step h, J = df/dx(t0, x0), f_t = df/dt(t0, x0), s stages:
/// @f[ \left(\tfrac{1}{h\gamma} I - J\right) u_i = f\big(t_0 + \alpha_i h,\;
///     x_0 + \textstyle\sum_{j<i} a_{ij} u_j\big) + \sum_{j<i} \tfrac{c_{ij}}{h} u_j
///     + \gamma_i h f_t, \qquad x_1 = x_0 + \sum_i m_i u_i, \qquad
///     \mathrm{err} = \big\| \textstyle\sum_i e_i u_i \big\| @f]
/// (Hairer & Wanner, Solving ODEs II, sec. IV.7, the transformed form of their rodas.f): one LU
/// of W = I/(h gamma) - J per step attempt (PivotedLu below, partial pivoting), s forward/back
/// substitutions, s - 1 new right-hand sides (f(t0, x0) and J are kept when a step is rejected
/// and retried with a smaller h).
///
/// Error norm: err = sqrt(1/n sum_i (d_i / (atol_i + rtol max(|x0_i|, |x1_i|)))^2). A step is
/// accepted when err <= 1. Step-size control of rodas.f: h_new = h / fac with
/// fac = clamp(err^(1/q) / safety, 1/fac_max, 1/fac_min), q = embedded order + 1, and after an
/// accepted step Gustafsson's predictive controller (Hairer & Wanner II, sec. IV.8, as in rodas.f):
/// fac_gus = (h_acc / h) (err^2 / err_acc)^(1/q) / safety, fac = max(fac, fac_gus); no growth in
/// the step right after a rejection; the first step (no accepted one yet) shrinks by 10 when
/// rejected.
///
/// Quadrature states: with n_coupled < n, states n_coupled..n-1 are quadratures: f does not
/// depend on them (their Jacobian columns are zero), so W is block lower triangular,
///   W = [ W_cc        0          ]     u_c = W_cc^-1 r_c                     (LU, size n_coupled)
///       [ -J_qc  I/(h gamma)     ],    u_q = h gamma (r_q + J_qc u_c)         (substitution);
/// they still enter the error norm and the dense output.
///
/// The system is a user type with
///   void Rhs(double t, const Vec& x, Vec& dx);                 // dx = f(t, x), sized n
///   void Jacobian(double t, const Vec& x, Mat& J, Vec& dfdt);  // J = df/dx (n x n), dfdt = df/dt
/// where Vec = rosenbrock::Vector<MaxN>, Mat = rosenbrock::Matrix<MaxN>. J and dfdt are sized
/// and zeroed by the solver before the call: fill the non-zeros only; columns n_coupled..n-1 of J
/// are not read (they must be zero by assumption); leave dfdt zero for an autonomous system.
/// The quadratures' entries of the stage values x0 + sum_j a_ij u_j passed to Rhs are not formed
/// (f must not read them).
/// FiniteDifferenceJacobian below wraps a system that has only Rhs.
///
/// Sensitivity blocks (Options::sensitivity_blocks = b > 0): the state is [x, s_1, ..., s_b],
/// each of n_coupled entries (n = n_coupled (1 + b)), the system x' = f(x) with its variational
/// equations s_j' = J_xx s_j + df/dp_j. Their Jacobian is block lower triangular with the same
/// diagonal block J_xx:
///   W = [ W_xx   0    ... ]     u_x  = W_xx^-1 r_x
///       [ -M_j   W_xx ... ],    u_sj = W_xx^-1 (r_sj + M_j u_x),   M_j = d(J_xx s_j + df/dp_j)/dx,
/// so one LU of W_xx serves every block. The system fills J_xx (top left) and each M_j (the
/// rows of block j, columns 0..n_coupled-1); the diagonal blocks of the s_j are J_xx by
/// assumption and not read. No quadratures then. The method is then the same Rosenbrock method
/// on the augmented system with its exact Jacobian: the s_j converge at the method's order
/// (they are not the exact derivatives of the discrete x_n, whose W depends on x_0 too).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "rosenbrock_tableau.hpp"

namespace tcpfinger::rosenbrock {

/// State vector of runtime size n <= MaxN, stored in place (no heap).
template <int MaxN>
using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MaxN, 1>;
/// Matrix of runtime size <= MaxN x MaxN, stored in place (no heap).
template <int MaxN>
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MaxN, MaxN>;

namespace detail {
/// x itself, hidden from the optimiser by an empty asm statement (no instruction). In the
/// triangular substitutions below it keeps GCC's SLP vectoriser from pairing the products of
/// two rows: that stores the entries one by one and reloads them as pairs, a failed store
/// forwarding on every step of the substitution's dependency chain (a 6 x 6 solve took twice
/// as long as with each entry in a register, which this gives). The values are unchanged.
inline double Opaque(double x) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  asm("" : "+x"(x));
#elif defined(__GNUC__) && defined(__aarch64__)
  asm("" : "+w"(x));
#endif
  return x;
}
}  // namespace detail

/// In-place LU decomposition with partial pivoting (row interchanges) of a runtime n x n
/// matrix, n <= MaxN, P A = L U with unit lower L: the solver's linear algebra. For the sizes
/// this solver is for (n of 2 to about 12) it is 1.15-1.3x faster than Eigen::PartialPivLU on
/// the same fixed-capacity matrix, and whole runs 17-20 % faster (bench_rosenbrock, BM_Lu*;
/// Eigen's version goes through its general code, computes an L1 norm for rcond() and applies
/// a permutation object).
/// The factors are kept in a plain column-major array of leading dimension n (a compile-time
/// constant with FixedN, so every index is a constant offset), and Solve works on a local copy
/// of the right-hand side (the compiler keeps it in registers for a fixed size; on the solver's
/// member vectors every substitution went through a store and a reload, with alias checks).
template <int MaxN, int FixedN = 0>
class PivotedLu {
  static_assert(FixedN >= 0 && FixedN <= MaxN,
                "FixedN: 0 (runtime size) or the size, at most MaxN");

 public:
  /// Factorises a (n x n). False if a pivot is zero or not finite (then Solve must not be used).
  bool Compute(const Matrix<MaxN>& a) {
    n_ = static_cast<int>(a.rows());
    if (FixedN > 0 && n_ != FixedN) return false;
    const int n = N();
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) At(i, j) = a(i, j);
    return Factor();
  }
  /// Factorises s I - B, B the leading n x n block of a column-major array b of leading
  /// dimension ldb (the solver's W = I / (h gamma) - J, formed here without a copy of J):
  /// the entries -b_ij, then s added to the diagonal, as a separate W = -J; W += s I would.
  bool ComputeShiftedNegative(double s, const double* b, Eigen::Index ldb, int n) {
    n_ = n;
    if (FixedN > 0 && n_ != FixedN) return false;
    const int m = N();
    for (int j = 0; j < m; ++j) {
      const double* col = b + static_cast<Eigen::Index>(j) * ldb;
      for (int i = 0; i < m; ++i) At(i, j) = -col[i];
    }
    for (int i = 0; i < m; ++i) At(i, i) += s;
    return Factor();
  }
  /// b <- A^-1 b on b's first n entries.
  template <class V>
  void Solve(V& b) const {
    SolveInto(b, b);
  }
  /// x <- A^-1 b on the first n entries (b and x may be the same vector, or raw pointers).
  template <class In, class Out>
  void SolveInto(const In& b, Out& x) const {
    const int n = N();
    double v[MaxN];
    // P b: perm_ composes the interchanges in the order they were made
    for (int k = 0; k < n; ++k) v[k] = b[perm_[k]];
    // L y = P b, then U x = y, by rows: each entry takes the same products in the same order
    // as by columns (L: j = 0, 1, ..; U: j = n - 1, n - 2, .., then the pivot's inverse), with a
    // register for the running entry instead of n - j updates in memory. No test for zero
    // entries: for these sizes the branches cost more than the arithmetic.
    for (int i = 1; i < n; ++i) {
      double s = v[i];
      for (int j = 0; j < i; ++j) s -= detail::Opaque(At(i, j) * v[j]);
      v[i] = s;
    }
    for (int i = n - 1; i >= 0; --i) {
      double s = v[i];
      for (int j = n - 1; j > i; --j) s -= detail::Opaque(At(i, j) * v[j]);
      v[i] = s * inv_diag_[i];
    }
    for (int k = 0; k < n; ++k) x[k] = v[k];
  }
  int size() const { return n_; }

 private:
  // the size, a compile-time constant when FixedN is given (constant trip counts)
  int N() const {
    if constexpr (FixedN > 0)
      return FixedN;
    else
      return n_;
  }
  // entry (i, j) of the factors, column-major with leading dimension N()
  double& At(int i, int j) { return lu_[i + j * N()]; }
  double At(int i, int j) const { return lu_[i + j * N()]; }

  // in place on lu_ (N() x N()): the row interchanges and the elimination
  bool Factor() {
    const int n = N();
    for (int k = 0; k < n; ++k) perm_[k] = k;
    for (int k = 0; k < n; ++k) {
      int p = k;
      double best = std::abs(At(k, k));
      for (int i = k + 1; i < n; ++i)
        if (std::abs(At(i, k)) > best) {
          best = std::abs(At(i, k));
          p = i;
        }
      if (!(best > 0.0) || !std::isfinite(best)) return false;
      if (p != k) {
        for (int j = 0; j < n; ++j) std::swap(At(k, j), At(p, j));
        std::swap(perm_[k], perm_[p]);
      }
      const double inv = 1.0 / At(k, k);
      inv_diag_[k] = inv;
      for (int i = k + 1; i < n; ++i) At(i, k) *= inv;
      for (int j = k + 1; j < n; ++j) {  // column-major: the inner loop runs down a column
        const double ukj = At(k, j);
        if (ukj != 0.0)
          for (int i = k + 1; i < n; ++i) At(i, j) -= At(i, k) * ukj;
      }
    }
    return true;
  }

  double lu_[MaxN * MaxN] = {};
  int n_ = 0;
  int perm_[MaxN] = {};  // row k of P A is row perm_[k] of A
  double inv_diag_[MaxN] = {};
};

/// Counters since Initialize (Reset keeps them).
struct Stats {
  long steps = 0;           ///< accepted steps
  long rejected = 0;        ///< rejected step attempts (error test or non-finite values)
  long rhs_evals = 0;       ///< right-hand-side evaluations by the solver (stages, initial step)
  long jac_evals = 0;       ///< Jacobian evaluations (one per accepted step, at its start)
  long decompositions = 0;  ///< LU decompositions of the coupled block (one per step attempt)
  long solves = 0;          ///< forward/back substitutions (one per stage)
  long jac_rhs_evals = 0;   ///< right-hand sides spent inside a finite-difference Jacobian
};

enum class StepStatus { kAccepted, kFailed };

/// Why DoStep failed (failure_message() says when and with what step).
enum class Failure {
  kNone,
  kStepBudget,         ///< max_steps accepted steps taken
  kStepSizeUnderflow,  ///< the step fell below hmin (or 16 ulp of t)
  kTooManyRejections,  ///< max_consecutive_rejections rejected attempts in a row
  kSingularMatrix,     ///< W singular 5 times in a row (each time retried with h / 2)
  kNonFiniteAtStart,   ///< f, J or df/dt not finite at the accepted point itself
  kAtStopTime,         ///< DoStep called at the stop time
};

struct Options {
  double rtol = 1e-6;
  double atol = 1e-8;       ///< scalar; a per-component vector: Solver::SetAbsoluteTolerances
  double hmax = 0.0;        ///< largest step; 0 = no limit
  double hmin = 0.0;        ///< smallest step (below it the step fails); never below 16 ulp of t
  long max_steps = 100000;  ///< accepted steps since Initialize before kStepBudget
  int max_consecutive_rejections = 30;
  double safety = 0.9;
  double fac_min = 0.2;    ///< h_new / h >= fac_min
  double fac_max = 6.0;    ///< h_new / h <= fac_max
  bool predictive = true;  ///< Gustafsson's predictive controller
  /// Reset tries at most the step proposed after the first step of the previous restart
  /// (Solver::Reset); false: the suggested step as it stands
  bool restart_memory = true;
  double fixed_step =
      0.0;             ///< > 0: every step takes this h (clipped to the stop time), no error test
  int n_coupled = -1;  ///< states 0..n_coupled-1 coupled, the rest quadratures; -1 = n
  /// b > 0: the states past n_coupled are b sensitivity blocks of n_coupled each (file comment)
  int sensitivity_blocks = 0;
};

/// Rosenbrock one-step solver for systems of runtime size n <= MaxN (see the file comment).
/// FixedN > 0 (with FixedNc, the coupled count): the sizes are known at compile time, n = FixedN
/// and n_coupled = FixedNc, so the loops over the components have constant trip counts (about
/// 15 % fewer instructions on the finger); the results are the same, bit for bit (tested).
template <int MaxN, int FixedN = 0, int FixedNc = 0>
class Solver {
  static_assert(FixedN >= 0 && FixedN <= MaxN && FixedNc >= 0 && FixedNc <= FixedN,
                "FixedN, FixedNc: 0 (runtime sizes) or the sizes, FixedNc <= FixedN <= MaxN");

 public:
  using Vec = Vector<MaxN>;
  using Mat = Matrix<MaxN>;

  Solver(const Tableau& tableau, int n, const Options& options = {})
      : tab_(tableau),
        opt_(options),
        n_(n),
        nc_(options.n_coupled < 0 ? n : options.n_coupled),
        blocks_(options.sensitivity_blocks) {
    if (n_ < 1 || n_ > MaxN || nc_ > n_)
      throw std::invalid_argument("rosenbrock::Solver: need 1 <= n <= MaxN and n_coupled <= n");
    if (blocks_ < 0 || (blocks_ > 0 && (FixedN > 0 || n_ != nc_ * (1 + blocks_))))
      throw std::invalid_argument(
          "rosenbrock::Solver: sensitivity blocks need n = n_coupled (1 + blocks), runtime sizes");
    if (FixedN > 0 && (n_ != FixedN || nc_ != FixedNc))
      throw std::invalid_argument("rosenbrock::Solver: n and n_coupled must be FixedN and FixedNc");
    if (tableau.stages < 1 || tableau.stages > kMaxStages || tableau.dense_rows < 0 ||
        tableau.dense_rows > kMaxDenseRows)
      throw std::invalid_argument("rosenbrock::Solver: tableau sizes out of range");
    atol_ = Vec::Constant(n_, opt_.atol);
    x_ = x_prev_ = f0_ = dfdt_ = xnew_ = g_ = fs_ = r_ = zero_ = Vec::Zero(n_);
    for (auto& u : u_) u = Vec::Zero(n_);
    for (auto& d : dense_) d = Vec::Zero(n_);
    J_ = Mat::Zero(n_, n_);
  }

  /// Per-component absolute tolerances (size n), replacing the scalar options.atol.
  void SetAbsoluteTolerances(const Vec& atol) { atol_ = atol; }
  /// Steps never pass this time: a step that would end within 1e-4 h of it or beyond is clipped
  /// to end exactly on it. Default +infinity.
  void SetStopTime(double t) { stop_time_ = t; }
  double stop_time() const { return stop_time_; }

  /// Starts at (t0, x0). h0 > 0: the first step tried; h0 <= 0: chosen by Hairer's initial-step
  /// algorithm (Solving ODEs I, sec. II.4) at the first DoStep. Clears the counters.
  void Initialize(double t0, const Vec& x0, double h0 = 0.0) {
    stats_ = Stats{};
    h_ = h0;
    accepted_since_init_ = false;
    h_restart_ = 0.0;
    Reset(t0, x0);
    after_reset_ = false;  // the first step is Initialize's, not a restart's
  }

  /// Restarts at (t, x) after a discontinuity (an input breakpoint, an event with a state
  /// jump): forgets the Jacobian, the dense output and the controller's memory, keeps the
  /// counters. The first step tried is the suggested step, but at most the step the controller
  /// proposed after the first step of the previous restart (Options::restart_memory): the
  /// error estimate of a step that starts at a discontinuity does not fall as h^q (the jump
  /// excites the system's fast modes), so from a step planned on a smooth stretch the
  /// controller's reductions take many rejections (a sampled controller's 10 ms segments on
  /// the finger took 5 rejected attempts each; with the memory, 12 in 2,000 segments).
  void Reset(double t, const Vec& x) {
    if (h_restart_ > 0.0 && h_ > h_restart_) h_ = h_restart_;
    after_reset_ = true;
    t_ = t_prev_ = t;
    x_ = x_prev_ = x;
    h_last_ = 0.0;
    have_jacobian_ = false;
    reject_ = false;
    have_acc_ = false;
    consecutive_rejections_ = 0;
    failure_ = Failure::kNone;
    message_.clear();
  }

  /// Advances over one accepted step [previous_time(), current_time()], retrying rejected
  /// attempts with smaller steps internally. kFailed: failure() and failure_message() say why;
  /// the state stays at the last accepted point, and every later call fails too until
  /// Initialize or Reset, except after kAtStopTime (a later SetStopTime goes on).
  template <class System>
  StepStatus DoStep(System& sys) {
    if (failure_ != Failure::kNone && failure_ != Failure::kAtStopTime) return StepStatus::kFailed;
    if (!(t_ < stop_time_))
      return Fail(Failure::kAtStopTime, "DoStep called at the stop time t = %.17g s", t_, 0.0);
    failure_ = Failure::kNone;  // kAtStopTime is not sticky: a later stop time goes on
    if (stats_.steps >= opt_.max_steps)
      return Fail(Failure::kStepBudget,
                  "t = %.17g s: the step budget (max_steps) is used up; the last step %.3g s", t_,
                  h_last_);
    if (!have_jacobian_) {
      sys.Rhs(t_, x_, f0_);
      ++stats_.rhs_evals;
      std::fill_n(J_.data(), N() * N(), 0.0);  // J_ is n x n (checked below), column-major
      std::fill_n(dfdt_.data(), N(), 0.0);
      const long fd_before = JacRhsEvals(sys);
      sys.Jacobian(t_, x_, J_, dfdt_);
      stats_.jac_rhs_evals += JacRhsEvals(sys) - fd_before;
      ++stats_.jac_evals;
      // the loops below take J_ as an n x n column-major array (leading dimension N())
      if (J_.rows() != n_ || J_.cols() != n_)
        throw std::logic_error("rosenbrock::Solver: the system's Jacobian resized J");
      if (!EveryFinite(f0_.data(), N()) || !EveryFinite(J_.data(), Nc() * N()) ||
          !EveryFinite(dfdt_.data(), N()))
        return Fail(Failure::kNonFiniteAtStart,
                    "t = %.17g s: the right-hand side or its Jacobian is not finite at the current "
                    "state (h = %.3g s)",
                    t_, h_);
      have_jacobian_ = true;
    }
    if (opt_.fixed_step > 0.0) {
      h_ = opt_.fixed_step;
    } else if (!(h_ > 0.0)) {
      h_ = InitialStep(sys);
    }
    int singular = 0;
    for (;;) {
      const double h_planned = opt_.hmax > 0.0 ? std::min(h_, opt_.hmax) : h_;
      double h = h_planned;
      bool clipped = false;
      if (t_ + h * (1.0 + 1e-4) >= stop_time_) {
        h = stop_time_ - t_;
        clipped = true;
      }
      const double h_floor =
          std::max(opt_.hmin, 16.0 * std::numeric_limits<double>::epsilon() * std::abs(t_));
      if (h < h_floor && !(clipped && h > 0.0))
        return Fail(Failure::kStepSizeUnderflow, "step size underflow at t = %.17g s: h = %.3g s",
                    t_, h);

      // W = I / (h gamma) - J on the coupled block, factorised once for all stages
      const double hg = h * tab_.gamma;
      const bool regular = nc_ == 0 || lu_.ComputeShiftedNegative(1.0 / hg, J_.data(), N(), Nc());
      ++stats_.decompositions;
      if (!regular) {
        if (++singular >= 5)
          return Fail(Failure::kSingularMatrix,
                      "t = %.17g s: I/(h gamma) - J is singular (h = %.3g s)", t_, h);
        h_ = 0.5 * h;
        continue;
      }

      bool finite = true;
      for (int i = 0; i < tab_.stages; ++i) {
        const Vec* f = &f0_;
        if (i > 0) {
          // g = x0 + sum_j a_ij u_j, the coupled states only: f does not read the quadratures
          Combine(x_, tab_.a[i], i, 1.0, g_, blocks_ == 0);
          sys.Rhs(t_ + tab_.alpha[i] * h, g_, fs_);
          ++stats_.rhs_evals;
          if (!AllFinite(fs_)) {
            finite = false;
            break;
          }
          f = &fs_;
        }
        Combine(*f, tab_.c[i], i, 1.0 / h, r_);  // r = f + sum_j (c_ij / h) u_j + gamma_i h f_t
        if (tab_.gamma_sum[i] != 0.0) {
          const double w = tab_.gamma_sum[i] * h;
          const double* __restrict ft = dfdt_.data();
          double* __restrict r = r_.data();
          const int n = N();
          for (int k = 0; k < n; ++k) r[k] += w * ft[k];
        }
        Solve(hg, u_[i]);
      }
      double err = 0.0;
      if (finite) {
        Combine(x_, tab_.m, tab_.stages, 1.0, xnew_);  // x1 = x0 + sum_i m_i u_i
        finite = AllFinite(xnew_);
        if (finite && opt_.fixed_step <= 0.0) {
          err = ErrorNorm();
          finite = std::isfinite(err);
        }
      }
      if (!finite) {  // a non-finite stage, solution or error: reject, retry with h / 2
        if (Rejected() == StepStatus::kFailed) return StepStatus::kFailed;
        h_ = 0.5 * h;
        continue;
      }
      if (opt_.fixed_step > 0.0) {
        Accept(h, clipped);
        return StepStatus::kAccepted;
      }

      const double q = 1.0 / static_cast<double>(tab_.embedded_order + 1);
      double fac =
          std::clamp(std::pow(err, q) / opt_.safety, 1.0 / opt_.fac_max, 1.0 / opt_.fac_min);
      double h_new = h / fac;
      if (err <= 1.0) {
        if (opt_.predictive) {
          if (have_acc_) {
            double fac_gus = (h_acc_ / h) * std::pow(err * err / err_acc_, q) / opt_.safety;
            fac_gus = std::clamp(fac_gus, 1.0 / opt_.fac_max, 1.0 / opt_.fac_min);
            fac = std::max(fac, fac_gus);
            h_new = h / fac;
          }
          h_acc_ = h;
          err_acc_ = std::max(1e-2, err);
          have_acc_ = true;
        }
        if (reject_) h_new = std::min(h_new, h);
        // A step shortened to land on the stop time says little about the next one: keep the
        // step that was planned unless the short step itself asked for no growth.
        if (clipped && h_new >= h) h_new = std::max(h_new, h_planned);
        h_ = opt_.hmax > 0.0 ? std::min(h_new, opt_.hmax) : h_new;
        if (after_reset_ && opt_.restart_memory) h_restart_ = h_;
        Accept(h, clipped);
        return StepStatus::kAccepted;
      }
      if (Rejected() == StepStatus::kFailed) return StepStatus::kFailed;
      h_ = accepted_since_init_ ? h_new : 0.1 * h;
    }
  }

  /// x(t) from the last accepted step's dense output, for t in [previous_time(), current_time()]
  /// (a little outside extrapolates). Before the first step after Initialize/Reset: the state.
  void CalcDenseOutput(double t, Vec& x) const {
    if (!(h_last_ > 0.0)) {
      x = x_;
      return;
    }
    const double th = (t - t_prev_) / h_last_, th1 = 1.0 - th;
    // (1 - th) x0 + th (x1 + (1 - th) (H1 + th (H2 + th H3)))
    if (tab_.dense_rows == 3)
      x = th1 * x_prev_ + th * (x_ + th1 * (dense_[0] + th * (dense_[1] + th * dense_[2])));
    else
      x = th1 * x_prev_ + th * (x_ + th1 * (dense_[0] + th * dense_[1]));
  }

  /// The same dense output, component i written to out[index[i]] (a caller's order, e.g. its
  /// own state layout when it permuted the state for the solver), without a temporary vector.
  /// Agrees with the other form to rounding (the same polynomial, expanded in theta).
  void CalcDenseOutput(double t, double* out, const int* index) const {
    const int n = N();
    if (!(h_last_ > 0.0)) {
      for (int i = 0; i < n; ++i) out[index[i]] = x_[i];
      return;
    }
    const double th = (t - t_prev_) / h_last_, th1 = 1.0 - th;
    // (1 - th) x0 + th x1 + th (1 - th) H1 + th^2 (1 - th) H2 + th^3 (1 - th) H3
    const double w0 = th1, w1 = th, w2 = th * th1, w3 = w2 * th,
                 w4 = tab_.dense_rows == 3 ? w3 * th : 0.0;
    const double *__restrict x0 = x_prev_.data(), *__restrict x1 = x_.data(), *__restrict h1 = dense_[0].data(),
                 *__restrict h2 = dense_[1].data(), *__restrict h3 = dense_[tab_.dense_rows == 3 ? 2 : 1].data();
    double v[MaxN];  // contiguous first (this vectorises), then scattered
    for (int i = 0; i < n; ++i)
      v[i] = w0 * x0[i] + w1 * x1[i] + w2 * h1[i] + w3 * h2[i] + w4 * h3[i];
    for (int i = 0; i < n; ++i) out[index[i]] = v[i];
  }

  double current_time() const { return t_; }
  const Vec& current_state() const { return x_; }
  double previous_time() const { return t_prev_; }
  const Vec& previous_state() const { return x_prev_; }
  double last_step() const { return h_last_; }  ///< 0 before the first step after Reset
  double suggested_step() const { return h_; }  ///< the next step the controller will try
  const Stats& stats() const { return stats_; }
  Failure failure() const { return failure_; }
  const std::string& failure_message() const { return message_; }
  int size() const { return n_; }
  int n_coupled() const { return nc_; }
  const Tableau& tableau() const { return tab_; }

 private:
  template <class System>
  static long JacRhsEvals(const System& sys) {
    if constexpr (requires { sys.jacobian_rhs_evals(); })
      return sys.jacobian_rhs_evals();
    else
      return 0;
  }

  // every component finite: one test of the sum (not finite if any component is not; a sum that
  // overflows counts as not finite too, which only rejects a step whose values are near 1e308)
  bool AllFinite(const Vec& v) const {
    double s = 0.0;
    const double* p = v.data();
    const int n = N();
    for (int i = 0; i < n; ++i) s += p[i];
    return std::isfinite(s);
  }
  // every one of p[0..count) finite, exactly (for f, J and df/dt at the accepted point; Eigen's
  // allFinite on a runtime-size block is an out-of-line call): x * 0 is 0 for a finite x and
  // NaN for an infinite or NaN one, and a NaN stays NaN in any sum; two partial sums, which
  // the compiler vectorises
  static bool EveryFinite(const double* p, int count) {
    double z0 = 0.0, z1 = 0.0;
    int i = 0;
    for (; i + 1 < count; i += 2) {
      z0 += p[i] * 0.0;
      z1 += p[i + 1] * 0.0;
    }
    if (i < count) z0 += p[i] * 0.0;
    return z0 + z1 == 0.0;
  }

  // the sizes, compile-time constants when FixedN is given
  int N() const {
    if constexpr (FixedN > 0)
      return FixedN;
    else
      return n_;
  }
  int Nc() const {
    if constexpr (FixedN > 0)
      return FixedNc;
    else
      return nc_;
  }

  // out = base + scale sum_{j<count} w[j] u_j, one pass over the components (for the small n
  // this is for, Eigen's one expression per stage costs more in loop set-up than in arithmetic)
  void Combine(const Vec& base, const double* w, int count, double scale, Vec& out,
               bool coupled_only = false) const {
    double ws[kMaxStages];
    const double* u[kMaxStages];
    int m = 0;
    for (int j = 0; j < count; ++j)
      if (w[j] != 0.0) {
        ws[m] = scale * w[j];
        u[m++] = u_[j].data();
      }
    // by stage, each pass over the components (which vectorises); the same sums in the same
    // order as component by component
    const double* __restrict b = base.data();
    double* __restrict o = out.data();  // never one of the stages or the base
    const int n = coupled_only ? Nc() : N();
    for (int k = 0; k < n; ++k) o[k] = b[k];
    for (int j = 0; j < m; ++j) {
      const double wj = ws[j];
      const double* __restrict uj = u[j];
      for (int k = 0; k < n; ++k) o[k] += wj * uj[k];
    }
  }

  // u = W^-1 r_ (block lower triangular W, see the file comment). J_ is read as an n x n
  // column-major array (leading dimension N()), the partial sums kept in local arrays: on the
  // members themselves the compiler must assume that u, r_ and J_ overlap.
  void Solve(double hg, Vec& u) {
    const int n = N(), nc = Nc();
    double* __restrict uc = u.data();
    const double* __restrict r = r_.data();
    const double* __restrict jac = J_.data();
    if (nc > 0) lu_.SolveInto(r, uc);
    if (blocks_ > 0) {  // u_sj = W_xx^-1 (r_sj + M_j u_x)
      double t[MaxN];
      for (int b = 1; b <= blocks_; ++b) {
        const int off = b * nc;
        for (int i = 0; i < nc; ++i) t[i] = r[off + i];
        for (int j = 0; j < nc; ++j) {
          const double uj = uc[j];
          const double* col = jac + static_cast<Eigen::Index>(j) * n + off;
          for (int i = 0; i < nc; ++i) t[i] += col[i] * uj;
        }
        double* us = uc + off;
        lu_.SolveInto(t, us);
      }
      ++stats_.solves;
      return;
    }
    if (nc < n) {
      // u_q = h gamma (r_q + J_qc u_c), by columns (for these sizes a plain loop beats Eigen's
      // general matrix-vector kernel, which costs more to set up than the arithmetic)
      const int nq = n - nc;
      double q[MaxN];
      for (int i = 0; i < nq; ++i) q[i] = r[nc + i];
      for (int j = 0; j < nc; ++j) {
        const double uj = uc[j];
        const double* col = jac + static_cast<Eigen::Index>(j) * n + nc;
        for (int i = 0; i < nq; ++i) q[i] += col[i] * uj;
      }
      for (int i = 0; i < nq; ++i) uc[nc + i] = q[i] * hg;
    }
    ++stats_.solves;
  }

  double ErrorNorm() const {
    const int n = N();
    // d = sum_k e_k u_k, the stages with e_k != 0 in order, a pass over the components each
    // (the same sums as component by component), then the scaled squares, all vectorisable;
    // only the final sum runs component by component, in order
    double d[MaxN];
    for (int i = 0; i < n; ++i) d[i] = 0.0;
    for (int k = 0; k < tab_.stages; ++k) {
      const double ek = tab_.e[k];
      if (ek == 0.0) continue;
      const double* __restrict uk = u_[k].data();
      for (int i = 0; i < n; ++i) d[i] += ek * uk[i];
    }
    const double* __restrict at = atol_.data();
    const double* __restrict x0 = x_.data();
    const double* __restrict x1 = xnew_.data();
    const double rtol = opt_.rtol;
    for (int i = 0; i < n; ++i) {
      const double sk = at[i] + rtol * std::max(std::abs(x0[i]), std::abs(x1[i]));
      d[i] = (d[i] / sk) * (d[i] / sk);
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += d[i];
    return std::sqrt(sum / static_cast<double>(n));
  }

  void Accept(double h, bool clipped) {
    for (int r = 0; r < tab_.dense_rows; ++r)
      Combine(zero_, tab_.h[r], tab_.stages, 1.0, dense_[r]);
    t_prev_ = t_;
    t_ = clipped ? stop_time_ : t_ + h;
    std::copy_n(x_.data(), N(), x_prev_.data());  // all of size n (constant with FixedN)
    std::copy_n(xnew_.data(), N(), x_.data());
    h_last_ = h;
    have_jacobian_ = false;
    reject_ = false;
    consecutive_rejections_ = 0;
    accepted_since_init_ = true;
    after_reset_ = false;
    ++stats_.steps;
  }

  StepStatus Rejected() {
    ++stats_.rejected;
    reject_ = true;
    if (++consecutive_rejections_ >= opt_.max_consecutive_rejections)
      return Fail(Failure::kTooManyRejections,
                  "t = %.17g s: too many consecutive rejected steps (the last h = %.3g s)", t_, h_);
    return StepStatus::kAccepted;
  }

  StepStatus Fail(Failure why, const char* format, double t, double h) {
    char buf[256];
    std::snprintf(buf, sizeof buf, format, t, h);
    failure_ = why;
    message_ = buf;
    return StepStatus::kFailed;
  }

  // Hairer's initial step (Solving ODEs I, sec. II.4; dopri5's HINIT): an explicit Euler probe.
  template <class System>
  double InitialStep(System& sys) {
    auto norm = [&](const Vec& v, const Vec& ref) {
      double s = 0.0;
      for (int i = 0; i < n_; ++i) {
        const double sk = atol_[i] + opt_.rtol * std::abs(ref[i]);
        s += (v[i] / sk) * (v[i] / sk);
      }
      return std::sqrt(s / static_cast<double>(n_));
    };
    const double dnf = norm(f0_, x_), dny = norm(x_, x_);
    double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * dny / dnf;
    if (opt_.hmax > 0.0) h = std::min(h, opt_.hmax);
    if (std::isfinite(stop_time_)) h = std::min(h, stop_time_ - t_);
    g_ = x_ + h * f0_;
    sys.Rhs(t_ + h, g_, fs_);
    ++stats_.rhs_evals;
    if (!fs_.allFinite()) return 1e-3 * h;
    r_ = fs_ - f0_;
    const double der2 = norm(r_, x_) / h;
    const double der12 = std::max(der2, dnf);
    const double h1 = der12 <= 1e-15
                          ? std::max(1e-6, h * 1e-3)
                          : std::pow(0.01 / der12, 1.0 / static_cast<double>(tab_.order));
    h = std::min(100.0 * h, h1);
    if (opt_.hmax > 0.0) h = std::min(h, opt_.hmax);
    return h;
  }

  Tableau tab_;
  Options opt_;
  int n_, nc_, blocks_;
  Vec atol_;
  double stop_time_ = std::numeric_limits<double>::infinity();
  double t_ = 0.0, t_prev_ = 0.0, h_ = 0.0, h_last_ = 0.0;
  Vec x_, x_prev_, f0_, dfdt_, xnew_, g_, fs_, r_, zero_;
  Vec u_[kMaxStages];
  Vec dense_[kMaxDenseRows];
  Mat J_;
  PivotedLu<MaxN, FixedNc> lu_;
  bool have_jacobian_ = false, reject_ = false, have_acc_ = false, accepted_since_init_ = false;
  bool after_reset_ = false;  // no step accepted since the last Reset (not Initialize)
  double h_restart_ = 0.0;    // the step proposed after the last restart's first (0: none yet)
  double h_acc_ = 0.0, err_acc_ = 1e-2;
  int consecutive_rejections_ = 0;
  Stats stats_;
  Failure failure_ = Failure::kNone;
  std::string message_;
};

/// Wraps a system that has only Rhs(t, x, dx) and adds a forward-difference Jacobian of the
/// coupled columns (Hairer's increments sqrt(eps max(1e-5, |x_j|)), as in rodas.f and radau5.f)
/// and, unless `autonomous`, a forward difference in t for df/dt: n_coupled + 2 right-hand sides
/// per Jacobian (n_coupled + 1 when autonomous), counted in jacobian_rhs_evals() and so in
/// Stats::jac_rhs_evals, apart from Stats::rhs_evals.
template <class System, int MaxN>
class FiniteDifferenceJacobian {
 public:
  using Vec = Vector<MaxN>;
  using Mat = Matrix<MaxN>;

  FiniteDifferenceJacobian(System& sys, int n, int n_coupled = -1, bool autonomous = false)
      : sys_(sys),
        nc_(n_coupled < 0 ? n : n_coupled),
        autonomous_(autonomous),
        f0_(Vec::Zero(n)),
        f1_(Vec::Zero(n)),
        xp_(Vec::Zero(n)) {}

  void Rhs(double t, const Vec& x, Vec& dx) { sys_.Rhs(t, x, dx); }

  void Jacobian(double t, const Vec& x, Mat& J, Vec& dfdt) {
    const double eps = std::numeric_limits<double>::epsilon();
    sys_.Rhs(t, x, f0_);
    ++evals_;
    xp_ = x;
    for (int j = 0; j < nc_; ++j) {
      const double delta = std::sqrt(eps * std::max(1e-5, std::abs(x[j])));
      xp_[j] = x[j] + delta;
      sys_.Rhs(t, xp_, f1_);
      ++evals_;
      J.col(j) = (f1_ - f0_) / (xp_[j] - x[j]);
      xp_[j] = x[j];
    }
    if (!autonomous_) {
      const double dt = std::sqrt(eps * std::max(1e-5, std::abs(t)));
      const volatile double t1 = t + dt;  // the increment actually represented
      sys_.Rhs(t1, x, f1_);
      ++evals_;
      dfdt = (f1_ - f0_) / (t1 - t);
    }
  }

  long jacobian_rhs_evals() const { return evals_; }

 private:
  System& sys_;
  int nc_;
  bool autonomous_;
  Vec f0_, f1_, xp_;
  long evals_ = 0;
};

enum class EventDirection { kEither, kRising, kFalling };

struct EventOptions {
  EventDirection direction = EventDirection::kEither;
  int samples = 4;         ///< g is sampled at this many equal sub-intervals of the step first
  double rel_tol = 1e-13;  ///< the bracket is narrowed to rel_tol * max(|t|, h)
  int max_iterations = 200;
};

template <int MaxN>
struct EventHit {
  double t = 0.0;  ///< first time known to be at or past the sign change (bracket's right end)
  double t_before = 0.0;  ///< bracket's left end: g still has the old sign
  Vector<MaxN> x;         ///< dense-output state at t
  double g = 0.0;         ///< g(t, x)
};

/// The bracket of the first sign change of a continuous g(t) on [t0, t1]: g is sampled at
/// `samples` equal sub-intervals (a pair of crossings within one sub-interval is not seen), then
/// the first bracketing sub-interval is narrowed by the Illinois method (regula falsi with
/// halving, bisection as a fallback) to a width of rel_tol * max(|t0|, |t1|, t1 - t0). A g that
/// is exactly zero at t0 (e.g. right after a restart at the event) takes its sign from the next
/// sample. On success: t_before (g still has the old sign there) < t_after (g changed sign or is
/// zero), g_after = g(t_after). `g` must return g(t0) and g(t1) for the interval's ends, and is
/// called in any order inside. Shared by LocateEvent below and by tcpfinger's integration driver
/// (every solver's events). Returns false if there is none.
template <class G>
bool BracketSignChange(double t0, double t1, G&& g, EventDirection direction,
                       const EventOptions& options, double& t_before, double& t_after,
                       double& g_after) {
  if (!(t1 > t0)) return false;
  const bool rising_ok = direction != EventDirection::kFalling;
  const bool falling_ok = direction != EventDirection::kRising;
  auto crosses = [&](double a, double b) {
    return (a < 0.0 && b >= 0.0 && rising_ok) || (a > 0.0 && b <= 0.0 && falling_ok);
  };
  double ta = t0, ga = g(t0);
  const int k_max = std::max(1, options.samples);
  for (int k = 1; k <= k_max; ++k) {
    const double tb =
        k == k_max ? t1 : t0 + (t1 - t0) * static_cast<double>(k) / static_cast<double>(k_max);
    double gb = g(tb);
    if (ga == 0.0 || !crosses(ga, gb)) {
      ta = tb;
      ga = gb;
      continue;
    }
    // Illinois on [ta, tb]: ga != 0, gb of the other sign or zero
    const double tol = options.rel_tol * std::max({std::abs(t0), std::abs(t1), t1 - t0});
    double fa = ga, fb = gb;  // secant values (halved by Illinois), signs as ga, gb
    int side = 0;
    double tbb = tb;
    for (int it = 0; it < options.max_iterations && gb != 0.0 && tbb - ta > tol; ++it) {
      double tm = tbb - fb * (tbb - ta) / (fb - fa);
      if (!(tm > ta && tm < tbb) || it % 8 == 7)
        tm = 0.5 * (ta + tbb);            // guard; a bisection now and then
      if (!(tm > ta && tm < tbb)) break;  // no double between ta and tb
      const double gm = g(tm);
      if ((gm < 0.0) == (ga < 0.0) && gm != 0.0) {
        ta = tm;
        ga = fa = gm;
        if (side == -1) fb *= 0.5;
        side = -1;
      } else {
        tbb = tm;
        gb = fb = gm;
        if (side == +1) fa *= 0.5;
        side = +1;
      }
    }
    t_before = ta;
    t_after = tbb;
    g_after = gb;
    return true;
  }
  return false;
}

/// Finds the first sign change of g(t, x) in (previous_time(), current_time()] of the solver's
/// last accepted step, on its dense output (BracketSignChange: 4 samples, then Illinois to
/// 1e-13 relative by default). Returns false if there is none.
/// The driver then typically calls solver.Reset(hit.t, jumped state).
template <int MaxN, int FixedN, int FixedNc, class G>
bool LocateEvent(const Solver<MaxN, FixedN, FixedNc>& solver, G&& g, EventHit<MaxN>& hit,
                 const EventOptions& options = {}) {
  const double t0 = solver.previous_time(), t1 = solver.current_time();
  Vector<MaxN> x = solver.previous_state();
  auto g_of_t = [&](double t) {
    if (t == t0)
      x = solver.previous_state();
    else if (t == t1)
      x = solver.current_state();
    else
      solver.CalcDenseOutput(t, x);
    return g(t, x);
  };
  double ta = 0.0, tb = 0.0, gb = 0.0;
  if (!BracketSignChange(t0, t1, g_of_t, options.direction, options, ta, tb, gb)) return false;
  hit.t = tb;
  hit.t_before = ta;
  if (tb == t1)
    hit.x = solver.current_state();
  else
    solver.CalcDenseOutput(tb, hit.x);
  hit.g = gb;
  return true;
}

}  // namespace tcpfinger::rosenbrock
