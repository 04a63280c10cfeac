// Bounded nonlinear least squares over simulated experiments (Ceres Levenberg-Marquardt), with
// parallel central-difference Jacobians, the zero-gradient guard, multistart and the covariance
// analysis at the optimum. docs/fit.md describes the method.
#include "tcpfinger/analysis/fit.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <boost/math/distributions/students_t.hpp>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "../integration/sensitivities.hpp"
#include "tcpfinger/analysis/plan.hpp"
#include "tcpfinger/analysis/stats.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/interrupt.hpp"
#include "tcpfinger/io/measured.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger::analysis {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// the times a run of the experiment samples: its own, after t = 0 if it starts later
std::vector<double> RunTimes(const FitExperiment& e) {
  std::vector<double> times;
  times.reserve(e.times.size() + 1);
  if (e.times.front() > 0.0) times.push_back(0.0);
  times.insert(times.end(), e.times.begin(), e.times.end());
  return times;
}

// a measured muscle signal (F, T or P, of the signal's actuator) of the system's signals
bool IsMuscleSignal(const FitSignal& s) { return MuscleSignalQuantity(s.name) != 0; }
double MuscleSignal(const FitSignal& s, const Signals& sg) {
  const ActuatorSignals& a = sg.actuators[static_cast<std::size_t>(s.actuator)];
  const char q = MuscleSignalQuantity(s.name);
  return q == 'F' ? a.force : q == 'T' ? a.temperature : a.power;
}
bool NeedsSignals(const FitExperiment& e) {
  for (const auto& s : e.signals)
    if (IsMuscleSignal(s)) return true;
  return false;
}

// p <-> z for every parameter (fit.hpp: log or linear scaling)
class Scaling {
 public:
  explicit Scaling(const std::vector<FitParameter>& params) : params_(params) {
    for (const auto& p : params) {
      s_.push_back(p.start != 0 ? std::abs(p.start) : 0.5 * (p.max - p.min));
    }
  }
  int size() const { return static_cast<int>(params_.size()); }
  double ToP(int j, double z) const {
    const auto& p = params_[static_cast<std::size_t>(j)];
    const double v = p.scale == FitScale::kLog ? std::exp(z) : z * s_[static_cast<std::size_t>(j)];
    return std::clamp(v, p.min, p.max);  // rounding in exp/log must not leave the box
  }
  double ToZ(int j, double v) const {
    return params_[static_cast<std::size_t>(j)].scale == FitScale::kLog
               ? std::log(v)
               : v / s_[static_cast<std::size_t>(j)];
  }
  double DpDz(int j, double z) const {
    return params_[static_cast<std::size_t>(j)].scale == FitScale::kLog
               ? std::exp(z)
               : s_[static_cast<std::size_t>(j)];
  }
  double Lower(int j) const { return ToZ(j, params_[static_cast<std::size_t>(j)].min); }
  double Upper(int j) const { return ToZ(j, params_[static_cast<std::size_t>(j)].max); }
  Eigen::VectorXd ToP(const Eigen::VectorXd& z) const {
    Eigen::VectorXd p(z.size());
    for (int j = 0; j < z.size(); ++j) p[j] = ToP(j, z[j]);
    return p;
  }
  Eigen::VectorXd ToZ(const Eigen::VectorXd& p) const {
    Eigen::VectorXd z(p.size());
    for (int j = 0; j < p.size(); ++j) z[j] = ToZ(j, p[j]);
    return z;
  }

 private:
  const std::vector<FitParameter>& params_;
  std::vector<double> s_;
};

// Residuals r(z) and their central-difference Jacobian, the simulations in parallel.
class Evaluator {
 public:
  explicit Evaluator(const FitProblem& problem) : pb_(problem), scaling_(problem.parameters) {
    long m = 0;
    for (const auto& e : pb_.experiments) {
      offsets_.push_back(m);
      m += static_cast<long>(e.times.size() * e.signals.size());
    }
    m_ = m;
#ifdef _OPENMP
    threads_ = ResolveThreads(pb_.options.threads);
#else
    threads_ = 1;
#endif
  }

  const Scaling& scaling() const { return scaling_; }
  long m() const { return m_; }
  int n() const { return scaling_.size(); }
  long offset(std::size_t e) const { return offsets_[e]; }
  long simulations() const { return simulations_.load(); }

  struct Point {
    Eigen::VectorXd r;
    std::exception_ptr error;  // null if the residuals are valid
  };

  // residuals at every point of `zs`, the (point, experiment) simulations in parallel
  std::vector<Point> Run(const std::vector<Eigen::VectorXd>& zs) {
    const int np = static_cast<int>(zs.size());
    const int ne = static_cast<int>(pb_.experiments.size());
    std::vector<Point> out(static_cast<std::size_t>(np));
    for (auto& p : out) p.r.resize(m_);
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(np * ne));
    const int tasks = np * ne;
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, std::min(threads_, tasks)))
    for (int task = 0; task < tasks; ++task) {
      const int pt = task / ne, e = task % ne;
      try {
        ExperimentResiduals(
            zs[static_cast<std::size_t>(pt)], static_cast<std::size_t>(e),
            out[static_cast<std::size_t>(pt)].r.data() + offsets_[static_cast<std::size_t>(e)]);
      } catch (...) {
        errors[static_cast<std::size_t>(task)] = std::current_exception();
      }
    }
    NoteInterrupted(errors);
    for (int t = 0; t < tasks; ++t)
      if (errors[static_cast<std::size_t>(t)] && !out[static_cast<std::size_t>(t / ne)].error)
        out[static_cast<std::size_t>(t / ne)].error = errors[static_cast<std::size_t>(t)];
    return out;
  }

  /// r(z); false (and `error`) if the point is invalid or a simulation failed.
  bool Residuals(const Eigen::VectorXd& z, Eigen::VectorXd& r,
                 std::exception_ptr* error = nullptr) {
    if (have_r_ && z == r_z_) {
      r = r_;
      return true;
    }
    auto pts = Run({z});
    if (pts[0].error) {
      if (error) *error = pts[0].error;
      return false;
    }
    r_z_ = z;
    r_ = pts[0].r;
    have_r_ = true;
    r = r_;
    return true;
  }

  /// r(z) and J = dr/dz (m x n); `delta` gets per parameter the max-norm of the residual change
  /// over its finite-difference stencil (the zero-gradient guard).
  bool Jacobian(const Eigen::VectorXd& z, Eigen::VectorXd& r, Eigen::MatrixXd& jac, bool central,
                Eigen::VectorXd* delta = nullptr, std::exception_ptr* error = nullptr) {
    if (have_j_ && z == j_z_ && !delta && (j_central_ || !central)) {
      r = j_r_;
      jac = j_;
      return true;
    }
    if (exact_) return ExactJacobian(z, r, jac, delta, error);
    const int n = scaling_.size();
    const double h = pb_.options.fd_step;
    std::vector<Eigen::VectorXd> zs;
    const bool need_base = !(have_r_ && z == r_z_);
    if (need_base) zs.push_back(z);
    std::vector<int> plus(static_cast<std::size_t>(n), -1), minus(static_cast<std::size_t>(n), -1);
    for (int j = 0; j < n; ++j) {
      const bool up = z[j] + h <= scaling_.Upper(j), down = z[j] - h >= scaling_.Lower(j);
      // one-sided at a bound (and forward unless central); central if the box is narrower than
      // the stencil
      const bool use_up = up || !down, use_down = (down && (central || !up)) || !up;
      if (use_up) {
        plus[static_cast<std::size_t>(j)] = static_cast<int>(zs.size());
        zs.push_back(z);
        zs.back()[j] += h;
      }
      if (use_down) {
        minus[static_cast<std::size_t>(j)] = static_cast<int>(zs.size());
        zs.push_back(z);
        zs.back()[j] -= h;
      }
    }
    auto pts = Run(zs);
    Eigen::VectorXd r0;
    if (need_base) {
      if (pts[0].error) {
        if (error) *error = pts[0].error;
        return false;
      }
      r0 = pts[0].r;
      r_z_ = z;
      r_ = r0;
      have_r_ = true;
    } else {
      r0 = r_;
    }
    jac.resize(m_, n);
    if (delta) delta->resize(n);
    for (int j = 0; j < n; ++j) {
      const Point* p = plus[static_cast<std::size_t>(j)] >= 0
                           ? &pts[static_cast<std::size_t>(plus[static_cast<std::size_t>(j)])]
                           : nullptr;
      const Point* q = minus[static_cast<std::size_t>(j)] >= 0
                           ? &pts[static_cast<std::size_t>(minus[static_cast<std::size_t>(j)])]
                           : nullptr;
      if (p && p->error) p = nullptr;
      if (q && q->error) q = nullptr;
      if (p && q) {
        jac.col(j) = (p->r - q->r) / (2.0 * h);
        if (delta) (*delta)[j] = (p->r - q->r).cwiseAbs().maxCoeff();
      } else if (p || q) {
        jac.col(j) = p ? (p->r - r0) / h : (r0 - q->r) / h;
        if (delta) (*delta)[j] = (p ? p->r - r0 : r0 - q->r).cwiseAbs().maxCoeff();
      } else {
        if (error) {
          const int k = plus[static_cast<std::size_t>(j)] >= 0 ? plus[static_cast<std::size_t>(j)]
                                                               : minus[static_cast<std::size_t>(j)];
          *error = pts[static_cast<std::size_t>(k)].error;
        }
        return false;
      }
    }
    j_z_ = z;
    j_r_ = r0;
    j_ = jac;
    have_j_ = true;
    j_central_ = central;
    r = r0;
    return true;
  }

  /// Central (or exact) r(z) and J at z; throws the failing simulation's error, or
  /// SimulationError "the simulation failed at <where>".
  void JacobianOrThrow(const Eigen::VectorXd& z, Eigen::VectorXd& r, Eigen::MatrixXd& jac,
                       Eigen::VectorXd* delta, const char* where) {
    std::exception_ptr err;
    const bool ok = Jacobian(z, r, jac, true, delta, &err);
    if (interrupted_) throw Interrupted();
    if (ok) return;
    if (err) std::rethrow_exception(err);
    throw SimulationError(std::string("the simulation failed at ") + where);
  }

  /// True once a simulation was interrupted (io/interrupt.hpp): every later point fails at once,
  /// and the solver stops.
  bool interrupted() const { return interrupted_.load(); }

  /// Jacobians by forward sensitivities from now on (FitOptions::sensitivities).
  void UseSensitivities() { exact_ = true; }
  bool sensitivities() const { return exact_; }
  long sensitivity_runs() const { return sensitivity_runs_.load(); }

  /// The z of parameter j's two sensitivity systems: z_j +- kDelta, one-sided at a bound.
  std::pair<double, double> Stencil(const Eigen::VectorXd& z, int j) const {
    const double up = z[j] + kDelta <= scaling_.Upper(j) ? z[j] + kDelta : z[j];
    const double down = z[j] - kDelta >= scaling_.Lower(j) ? z[j] - kDelta : z[j];
    if (up == down) return {z[j] + kDelta, z[j] - kDelta};  // a box narrower than the stencil
    return {up, down};
  }

  /// The experiment's config at z (its free parameters written in, checked, the step budget).
  Config ConfigAt(std::size_t e, const Eigen::VectorXd& z) const {
    Config c = pb_.experiments[e].config;
    for (int j = 0; j < scaling_.size(); ++j)
      SetConfigValue(c, pb_.parameters[static_cast<std::size_t>(j)].name, scaling_.ToP(j, z[j]));
    if (auto v = FindViolation(c))
      throw InputError(
          fmt::format("the parameter values give an invalid config: {}: {}", v->key, v->message));
    if (step_budget_ > 0) c.simulation.max_steps = std::min(c.simulation.max_steps, step_budget_);
    // a fit run always covers the whole experiment
    for (ActuatorParams& a : c.actuators) a.muscle.stop_at_max_temperature = false;
    return c;
  }

  /// Why the sensitivities do not apply to this problem at z ("" if they do).
  std::string SensitivitiesUnsupportedAt(const Eigen::VectorXd& z) const {
    for (std::size_t e = 0; e < pb_.experiments.size(); ++e) {
      const FitExperiment& ex = pb_.experiments[e];
      const FingerSystem sys(ConfigAt(e, z));
      if (std::string why = SensitivitiesUnsupported(sys); !why.empty())
        return fmt::format("experiment '{}' has {}", ex.name, why);
      const double end = ex.times.back();
      const std::vector<double> bp = sys.Breakpoints(0.0, end);
      for (int j = 0; j < scaling_.size(); ++j) {
        Eigen::VectorXd zj = z;
        zj[j] = Stencil(z, j).first;
        if (FingerSystem(ConfigAt(e, zj)).Breakpoints(0.0, end) != bp)
          return fmt::format("parameter '{}' moves the input's breakpoints in experiment '{}'",
                             pb_.parameters[static_cast<std::size_t>(j)].name, ex.name);
      }
    }
    return "";
  }

 private:
  static constexpr double kDelta = 1e-5;  // the df/dz stencil in z (sensitivities.hpp)

  void ExperimentResiduals(const Eigen::VectorXd& z, std::size_t e, double* out) {
    const FitExperiment& ex = pb_.experiments[e];
    const auto sim = SimulateExperiment(ex, ConfigAt(e, z), pb_.options);
    ++simulations_;
    const std::size_t nt = ex.times.size();
    for (std::size_t s = 0; s < ex.signals.size(); ++s) {
      const FitSignal& sg = ex.signals[s];
      for (std::size_t k = 0; k < nt; ++k)
        out[s * nt + k] = sg.weight * (sim[s][k] - sg.measured[k]);
    }
  }

  // experiment e's rows of dr/dz, columns [j0, j1), by one forward-sensitivity run
  void ExperimentJacobian(const Eigen::VectorXd& z, std::size_t e, int j0, int j1,
                          Eigen::MatrixXd& jac) {
    const FitExperiment& ex = pb_.experiments[e];
    const int n = j1 - j0;
    const Config c = ConfigAt(e, z);
    const FingerSystem sys(c);
    std::vector<FingerSystem> plus, minus;
    plus.reserve(static_cast<std::size_t>(n));
    minus.reserve(static_cast<std::size_t>(n));
    std::vector<SensitivityParameter> params(static_cast<std::size_t>(n));
    std::vector<std::pair<double, double>> dz(static_cast<std::size_t>(n));  // z+ - z, z- - z
    const State x0 = StartState(sys, c);
    for (int j = 0; j < n; ++j) {
      const auto [up, down] = Stencil(z, j0 + j);
      Eigen::VectorXd zp = z, zm = z;
      zp[j0 + j] = up;
      zm[j0 + j] = down;
      const Config cp = ConfigAt(e, zp), cm = ConfigAt(e, zm);
      plus.emplace_back(cp);
      minus.emplace_back(cm);
      SensitivityParameter& p = params[static_cast<std::size_t>(j)];
      p.plus = &plus.back();
      p.minus = &minus.back();
      p.up = up - z[j0 + j];
      p.down = z[j0 + j] - down;
      p.s0 = (StartState(plus.back(), cp) - StartState(minus.back(), cm)) / p.span();
      dz[static_cast<std::size_t>(j)] = {up - z[j0 + j], down - z[j0 + j]};
    }
    SimulationOptions so = c.simulation;
    so.rtol = pb_.options.sensitivity_rtol;
    so.atol = pb_.options.atol * pb_.options.sensitivity_rtol / pb_.options.rtol;
    so.duration = ex.times.back();
    const std::vector<double> times = RunTimes(ex);
    const bool need_signals = NeedsSignals(ex);
    const std::size_t nt = ex.times.size(), off = times.size() - nt;
    const long row0 = offsets_[e];
    auto sink = [&](std::size_t k, double t, const State& x, std::span<const State> s) {
      if (k < off) return;
      const std::size_t kk = k - off;
      for (std::size_t si = 0; si < ex.signals.size(); ++si) {
        const FitSignal& sg = ex.signals[si];
        const long row = row0 + static_cast<long>(si * nt + kk);
        const int a = AngleColumnIndex(sg.name);
        for (int j = 0; j < n; ++j) {
          const State& sj = s[static_cast<std::size_t>(j)];
          double d = 0.0;
          if (a >= 0) {
            d = a < 3 ? sj[idx::kQ + a] : sj[idx::kQd + (a - 3)];
          } else if (need_signals) {
            // the total derivative of the signal: along s_j and through the parameter
            const auto [dp, dm] = dz[static_cast<std::size_t>(j)];
            const State xp = x + dp * sj, xm = x + dm * sj;
            d = (MuscleSignal(sg, plus[static_cast<std::size_t>(j)].Evaluate(t, xp)) -
                 MuscleSignal(sg, minus[static_cast<std::size_t>(j)].Evaluate(t, xm))) /
                (dp - dm);
          }
          jac(row, j0 + j) = sg.weight * d;
        }
      }
    };
    try {
      (void)SimulateSensitivities(sys, x0, params, so, times, sink);
    } catch (const SimulationError& err) {
      throw SimulationError(fmt::format("experiment '{}' ({}): {}", ex.name, ex.file, err.what()),
                            err.reason());
    }
    ++simulations_;
    ++sensitivity_runs_;
  }

  // r(z) (the solver's own runs, as every residual) and dr/dz by sensitivities, the experiments
  // in parallel
  bool ExactJacobian(const Eigen::VectorXd& z, Eigen::VectorXd& r, Eigen::MatrixXd& jac,
                     Eigen::VectorXd* delta, std::exception_ptr* error) {
    if (!Residuals(z, r, error)) return false;
    const int ne = static_cast<int>(pb_.experiments.size()), n = scaling_.size();
    jac.resize(m_, n);
    // runs of at most SensitivityCapacity parameters each (one run per experiment but for very
    // many parameters)
    struct Task {
      int e, j0, j1;
    };
    std::vector<Task> tasks;
    for (int e = 0; e < ne; ++e) {
      const Config c = ConfigAt(static_cast<std::size_t>(e), z);
      const int cap = SensitivityCapacity(FingerSystem(c), c.simulation.solver);
      for (int j0 = 0; j0 < n; j0 += cap) tasks.push_back({e, j0, std::min(n, j0 + cap)});
    }
    const int nt = static_cast<int>(tasks.size());
    std::vector<std::exception_ptr> errors(tasks.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::max(1, std::min(threads_, nt)))
    for (int i = 0; i < nt; ++i) {
      const Task& t = tasks[static_cast<std::size_t>(i)];
      try {
        ExperimentJacobian(z, static_cast<std::size_t>(t.e), t.j0, t.j1, jac);
      } catch (...) {
        errors[static_cast<std::size_t>(i)] = std::current_exception();
      }
    }
    NoteInterrupted(errors);
    for (const auto& err : errors)
      if (err) {
        if (error) *error = err;
        return false;
      }
    if (delta)  // the change a central stencil of fd_step would show, to first order
      *delta = 2.0 * pb_.options.fd_step * jac.cwiseAbs().colwise().maxCoeff().transpose();
    j_z_ = z;
    j_r_ = r;
    j_ = jac;
    have_j_ = true;
    j_central_ = true;
    return true;
  }

  const FitProblem& pb_;
  Scaling scaling_;
  double step_budget_ = FitStepBudget(pb_);
  std::vector<long> offsets_;
  long m_ = 0;
  int threads_ = 1;
  std::atomic<long> simulations_{0}, sensitivity_runs_{0};
  std::atomic<bool> interrupted_{false};

  void NoteInterrupted(const std::vector<std::exception_ptr>& errors) {
    for (const auto& e : errors)
      if (IsInterrupted(e)) interrupted_ = true;
  }
  bool exact_ = false;  // Jacobians by forward sensitivities
  // caches: the last residual point and the last Jacobian point
  bool have_r_ = false, have_j_ = false, j_central_ = false;
  Eigen::VectorXd r_z_, r_, j_z_, j_r_;
  Eigen::MatrixXd j_;
};

class FitCost : public ceres::CostFunction {
 public:
  FitCost(Evaluator& ev, bool central) : ev_(ev), central_(central) {
    set_num_residuals(static_cast<int>(ev.m()));
    mutable_parameter_block_sizes()->push_back(ev.n());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    // an interrupted fit fails every point (an exception must not unwind through Ceres); the
    // iteration callback then aborts and SolveFrom throws Interrupted
    if (ev_.interrupted()) return false;
    const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(parameters[0], ev_.n());
    Eigen::VectorXd r;
    if (jacobians && jacobians[0]) {
      Eigen::MatrixXd jac;
      if (!ev_.Jacobian(z, r, jac, central_)) return false;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], ev_.m(), ev_.n()) = jac;
    } else if (!ev_.Residuals(z, r)) {
      return false;
    }
    Eigen::Map<Eigen::VectorXd>(residuals, ev_.m()) = r;
    return true;
  }

 private:
  Evaluator& ev_;
  bool central_;
};

class Progress : public ceres::IterationCallback {
 public:
  Progress(const FitCallback& cb, int start, int starts, const Evaluator& ev)
      : cb_(cb), start_(start), starts_(starts), ev_(ev) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (ev_.interrupted()) return ceres::SOLVER_ABORT;
    if (cb_) {
      cb_(FitIteration{start_, starts_, s.iteration, s.cost, s.gradient_max_norm, s.step_norm,
                       s.step_is_successful});
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const FitCallback& cb_;
  int start_, starts_;
  const Evaluator& ev_;
};

// deterministic uniform in [0, 1) from a 64-bit engine (portable, unlike std distributions)
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::string JoinNames(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// the zero-gradient guard: every free parameter must move some residual
void CheckSensitivity(const FitProblem& pb, const Evaluator& ev, const Eigen::VectorXd& delta) {
  // reference size of the residuals: the weighted measurements
  double ref = 0.0;
  for (const auto& e : pb.experiments)
    for (const auto& s : e.signals)
      for (double v : s.measured) ref = std::max(ref, std::abs(s.weight * v));
  (void)ev;
  for (std::size_t j = 0; j < pb.parameters.size(); ++j) {
    const double d = delta[static_cast<Eigen::Index>(j)];
    if (d > 1e-12 * std::max(ref, 1e-300) && std::isfinite(d)) continue;
    const FitParameter& p = pb.parameters[j];
    std::vector<std::string> what;
    for (const auto& e : pb.experiments) {
      std::vector<std::string> sig;
      for (const auto& s : e.signals) sig.push_back(s.name);
      what.push_back(fmt::format("'{}': {}", e.name, JoinNames(sig)));
    }
    throw InputError(fmt::format(
        "{}: fit.parameters: parameter '{}' does not change the simulated signals ({}) at the "
        "start "
        "values: a step of {} in its scaled value moves no residual (largest change {:.3g}). It "
        "does "
        "not enter this model (e.g. a muscle parameter with a force input, a transfer-function key "
        "with a thermal muscle) or it only affects signals that are not measured; remove it from "
        "fit.parameters or measure a signal it changes",
        p.origin, p.name, JoinNames(what), FormatNumber(pb.options.fd_step), d));
  }
}

struct Covariance {
  Eigen::MatrixXd cov;
  Eigen::VectorXd se;
  std::vector<char> identifiable;  // (not vector<bool>: GCC 12 -Wnull-dereference false positive)
  double condition = kNaN;
  std::vector<std::vector<std::string>> null_groups;  // parameters of each near-null direction
};

// C_p = G s^2 (J^T J)^-1 G via the SVD of the column-scaled Jacobian (truncated: a direction
// with singular value below 1e-6 of the largest is not identifiable)
Covariance ComputeCovariance(const FitProblem& pb, const Scaling& sc, const Eigen::VectorXd& z,
                             const Eigen::MatrixXd& jac, double s2) {
  const int n = static_cast<int>(jac.cols());
  Covariance out;
  out.identifiable.assign(static_cast<std::size_t>(n), 1);
  Eigen::VectorXd c = jac.colwise().norm().transpose();
  Eigen::MatrixXd jn = jac;
  for (int j = 0; j < n; ++j) {
    if (c[j] > 0)
      jn.col(j) /= c[j];
    else
      c[j] = 1.0;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jn, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  const Eigen::MatrixXd& v = svd.matrixV();
  const double smax = sv.size() ? sv[0] : 0.0;
  out.condition = sv[n - 1] > 0 ? (smax / sv[n - 1]) * (smax / sv[n - 1]) : kInf;
  constexpr double kNull = 1e-6;
  Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    if (sv[k] > kNull * smax && smax > 0) {
      inv += v.col(k) * v.col(k).transpose() / (sv[k] * sv[k]);
    } else {
      std::vector<std::string> group;
      for (int j = 0; j < n; ++j)
        if (std::abs(v(j, k)) > 0.1) {
          out.identifiable[static_cast<std::size_t>(j)] = 0;
          group.push_back(pb.parameters[static_cast<std::size_t>(j)].name);
        }
      out.null_groups.push_back(group);
    }
  }
  for (int j = 0; j < n; ++j)
    if (jac.col(j).norm() == 0) out.identifiable[static_cast<std::size_t>(j)] = 0;
  Eigen::VectorXd g(n);
  for (int j = 0; j < n; ++j) g[j] = sc.DpDz(j, z[j]) / c[j];
  out.cov = s2 * g.asDiagonal() * inv * g.asDiagonal();
  out.se.resize(n);
  for (int j = 0; j < n; ++j) {
    if (!out.identifiable[static_cast<std::size_t>(j)]) {
      out.se[j] = kInf;
      out.cov.row(j).setConstant(kNaN);
      out.cov.col(j).setConstant(kNaN);
    } else {
      out.se[j] = std::sqrt(out.cov(j, j));
    }
  }
  return out;
}

}  // namespace

std::vector<std::vector<double>> SimulateExperiment(const FitExperiment& e, const Config& config,
                                                    const FitOptions& options, long* steps) {
  Config c = config;
  // a fit run always covers the whole experiment
  for (ActuatorParams& a : c.actuators) a.muscle.stop_at_max_temperature = false;
  const FingerSystem sys(c);
  SimulationOptions so = c.simulation;
  so.rtol = options.rtol;
  so.atol = options.atol;
  so.duration = e.times.back();
  const std::vector<double> times = RunTimes(e);
  SimulationResult res;
  try {
    res = Simulate(sys, StartState(sys, c), so, times);
  } catch (const SimulationError& err) {
    throw SimulationError(fmt::format("experiment '{}' ({}): {}", e.name, e.file, err.what()),
                          err.reason());
  }
  if (steps) *steps = res.stats.steps;
  if (res.x.size() != times.size())
    throw SimulationError(fmt::format("experiment '{}': the simulation ended early", e.name));
  const bool need_signals = NeedsSignals(e);
  const std::size_t nt = e.times.size(), off = times.size() - nt;
  std::vector<std::vector<double>> out(e.signals.size(), std::vector<double>(nt));
  for (std::size_t k = 0; k < nt; ++k) {
    const State& x = res.x[k + off];
    Signals sg;
    if (need_signals) sg = sys.Evaluate(res.t[k + off], x);
    for (std::size_t s = 0; s < e.signals.size(); ++s) {
      const FitSignal& signal = e.signals[s];
      double v = 0.0;
      if (const int j = AngleColumnIndex(signal.name); j >= 0)
        v = j < 3 ? x[idx::kQ + j] : x[idx::kQd + (j - 3)];
      else if (IsMuscleSignal(signal))
        v = MuscleSignal(signal, sg);
      out[s][k] = v;
    }
  }
  return out;
}

Eigen::MatrixXd FitJacobian(const FitProblem& pb, const Eigen::VectorXd& values,
                            bool sensitivities) {
  Evaluator ev(pb);
  const Eigen::VectorXd z = ev.scaling().ToZ(values);
  if (sensitivities) {
    if (const std::string why = ev.SensitivitiesUnsupportedAt(z); !why.empty())
      throw InputError("forward sensitivities do not apply: " + why);
    ev.UseSensitivities();
  }
  Eigen::VectorXd r;
  Eigen::MatrixXd jac;
  ev.JacobianOrThrow(z, r, jac, nullptr, "the given values");
  return jac;
}

double FitStepBudget(const FitProblem& pb) {
  double most = 0.0, cap = 0.0;
  try {
    for (const FitExperiment& ex : pb.experiments) {
      Config c = ex.config;
      for (const FitParameter& p : pb.parameters) SetConfigValue(c, p.name, p.start);
      if (FindViolation(c)) return 0.0;
      long steps = 0;
      (void)SimulateExperiment(ex, c, pb.options, &steps);
      most = std::max(most, static_cast<double>(steps));
      cap = std::max(cap, c.simulation.max_steps);
    }
  } catch (const SimulationError&) {
    return 0.0;  // the fit reports the failing start itself
  }
  return std::clamp(100.0 * most, 1e5, std::max(cap, 1e5));
}

namespace {

// --- the stages of Fit() ----------------------------------------------------------------------

// 1. set-up: the problem's sizes, the start's residuals and Jacobian, the zero-gradient guard
Eigen::VectorXd SetUp(const FitProblem& pb, Evaluator& ev, FitResult& res) {
  const int n = static_cast<int>(pb.parameters.size());
  if (n == 0)
    throw InputError(fmt::format("{}: fit.parameters: no free parameters", pb.source.string()));
  if (pb.experiments.empty())
    throw InputError(fmt::format("{}: fit.experiment: no experiments", pb.source.string()));
  const Scaling& sc = ev.scaling();
  for (const auto& p : pb.parameters) res.names.push_back(p.name);
  res.start.resize(n);
  for (int j = 0; j < n; ++j) res.start[j] = pb.parameters[static_cast<std::size_t>(j)].start;
  res.confidence = pb.options.confidence;
  res.num_residuals = ev.m();
  res.dof = ev.m() - n;
  const Eigen::VectorXd z0 = sc.ToZ(res.start);
  res.derivatives = pb.options.forward_differences ? "forward" : "central";
  if (pb.options.sensitivities) {
    if (const std::string why = ev.SensitivitiesUnsupportedAt(z0); why.empty()) {
      ev.UseSensitivities();
      res.derivatives = "sensitivities";
    } else {
      res.warnings.push_back(fmt::format(
          "fit.derivatives = \"sensitivities\" does not apply ({}): the Jacobians are by {} "
          "differences",
          why, res.derivatives));
    }
  }
  Eigen::VectorXd r, delta;
  Eigen::MatrixXd jac;
  ev.JacobianOrThrow(z0, r, jac, &delta, "the start values");
  CheckSensitivity(pb, ev, delta);
  res.initial_cost = 0.5 * r.squaredNorm();
  res.start_sensitivity = jac.colwise().norm().transpose();
  return z0;
}

// one bounded Levenberg-Marquardt run from z (in scaled parameters)
ceres::Solver::Summary SolveFrom(const FitProblem& pb, Evaluator& ev, std::vector<double>& x,
                                 const FitCallback& callback, int start) {
  const Scaling& sc = ev.scaling();
  const int n = ev.n();
  FitCost cost(ev, !pb.options.forward_differences);
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddResidualBlock(&cost, nullptr, x.data());
  for (int j = 0; j < n; ++j) {
    problem.SetParameterLowerBound(x.data(), j, sc.Lower(j));
    problem.SetParameterUpperBound(x.data(), j, sc.Upper(j));
  }
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = pb.options.max_iterations;
  so.function_tolerance = pb.options.function_tolerance;
  so.gradient_tolerance = pb.options.gradient_tolerance;
  so.parameter_tolerance = pb.options.parameter_tolerance;
  so.num_threads = 1;  // the parallelism is in the simulations
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  Progress progress(callback, start, pb.options.starts, ev);
  so.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  PollInterrupt();
  ceres::Solve(so, &problem, &summary);
  if (ev.interrupted()) throw Interrupted();
  return summary;
}

// 2. solve: from the start and from options.starts - 1 random points of the box; the best
Eigen::VectorXd Solve(const FitProblem& pb, Evaluator& ev, const Eigen::VectorXd& z0,
                      const FitCallback& callback, FitResult& res, double& best_cost) {
  const Scaling& sc = ev.scaling();
  const int n = ev.n();
  std::mt19937_64 rng(pb.options.seed);
  Eigen::VectorXd best_z = z0;
  best_cost = kInf;
  std::vector<ceres::TerminationType> termination;
  for (int s = 0; s < pb.options.starts; ++s) {
    Eigen::VectorXd z = z0;
    if (s > 0)
      for (int j = 0; j < n; ++j) z[j] = sc.Lower(j) + Uniform(rng) * (sc.Upper(j) - sc.Lower(j));
    FitStart st;
    st.start = sc.ToP(z);
    std::vector<double> x(z.data(), z.data() + n);
    const ceres::Solver::Summary summary = SolveFrom(pb, ev, x, callback, s);
    const Eigen::VectorXd zf = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
    st.values = sc.ToP(zf);
    st.initial_cost = summary.initial_cost;
    st.final_cost = summary.termination_type == ceres::FAILURE && summary.iterations.empty()
                        ? kInf
                        : summary.final_cost;
    st.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    st.termination = fmt::format("{}: {}", ceres::TerminationTypeToString(summary.termination_type),
                                 summary.message);
    if (std::isfinite(st.final_cost) && st.final_cost < best_cost) {
      best_cost = st.final_cost;
      best_z = zf;
      res.best_start = s;
    }
    termination.push_back(summary.termination_type);
    res.starts.push_back(st);
  }
  if (!std::isfinite(best_cost))
    throw SimulationError(
        fmt::format("the fit failed from every start: {}", res.starts[0].termination));
  const FitStart& best = res.starts[static_cast<std::size_t>(res.best_start)];
  res.values = sc.ToP(best_z);
  res.iterations = best.iterations;
  res.termination = best.termination;
  res.converged = termination[static_cast<std::size_t>(res.best_start)] == ceres::CONVERGENCE;
  return best_z;
}

// 3. statistics at the optimum: covariance, standard errors, intervals, correlations, and per
// experiment and signal the RMSE and R^2 of the simulated against the measured values
Covariance Statistics(const FitProblem& pb, Evaluator& ev, const Eigen::VectorXd& best_z,
                      FitResult& res) {
  const int n = ev.n();
  // the Jacobian is usually cached from the last accepted step
  Eigen::VectorXd r;
  Eigen::MatrixXd jac;
  ev.JacobianOrThrow(best_z, r, jac, nullptr, "the fitted values");
  res.final_cost = 0.5 * r.squaredNorm();
  res.residual_variance = res.dof > 0 ? 2.0 * res.final_cost / static_cast<double>(res.dof) : kNaN;
  Covariance cv = ComputeCovariance(pb, ev.scaling(), best_z, jac, res.residual_variance);
  res.covariance = cv.cov;
  res.standard_errors = cv.se;
  res.identifiable.assign(cv.identifiable.begin(), cv.identifiable.end());
  res.condition_number = cv.condition;
  if (res.dof > 0) {
    const boost::math::students_t dist(static_cast<double>(res.dof));
    res.quantile =
        boost::math::quantile(boost::math::complement(dist, (1.0 - res.confidence) / 2.0));
  } else {
    res.quantile = kNaN;
  }
  res.lower.resize(n);
  res.upper.resize(n);
  res.correlation.resize(n, n);
  for (int i = 0; i < n; ++i) {
    res.lower[i] = res.values[i] - res.quantile * res.standard_errors[i];
    res.upper[i] = res.values[i] + res.quantile * res.standard_errors[i];
    for (int j = 0; j < n; ++j)
      res.correlation(i, j) =
          i == j && res.identifiable[static_cast<std::size_t>(i)]
              ? 1.0
              : res.covariance(i, j) / (res.standard_errors[i] * res.standard_errors[j]);
  }
  // per experiment: simulated = measured + r / w
  for (std::size_t e = 0; e < pb.experiments.size(); ++e) {
    const FitExperiment& ex = pb.experiments[e];
    FitExperimentResult er;
    const std::size_t nt = ex.times.size();
    for (std::size_t s = 0; s < ex.signals.size(); ++s) {
      const FitSignal& sg = ex.signals[s];
      std::vector<double> sim(nt);
      for (std::size_t k = 0; k < nt; ++k) {
        const double rk =
            r[static_cast<Eigen::Index>(ev.offset(e) + static_cast<long>(s * nt + k))];
        sim[k] = sg.measured[k] + rk / sg.weight;
        er.cost += 0.5 * rk * rk;
      }
      er.rmse.push_back(stats::Rmse(sim, sg.measured) / sg.to_si);
      er.r2.push_back(stats::RSquared(sim, sg.measured));
      er.simulated.push_back(std::move(sim));
    }
    res.experiments.push_back(std::move(er));
  }
  return cv;
}

// 4. report: what the user should know about the result
void Warnings(const FitProblem& pb, const Scaling& sc, const Eigen::VectorXd& best_z,
              const Covariance& cv, double best_cost, FitResult& res) {
  const int n = static_cast<int>(pb.parameters.size());
  auto& w = res.warnings;
  if (!res.converged) w.push_back(fmt::format("the solver did not converge: {}", res.termination));
  for (int j = 0; j < n; ++j) {
    const auto& p = pb.parameters[static_cast<std::size_t>(j)];
    const double span = sc.Upper(j) - sc.Lower(j);
    res.at_bound.push_back(false);
    for (const auto& [bound, name, z] :
         {std::tuple{p.min, "lower", sc.Lower(j)}, std::tuple{p.max, "upper", sc.Upper(j)}}) {
      if (std::abs(best_z[j] - z) <= 1e-6 * span) {
        res.at_bound.back() = true;
        // the scaled-space round trip leaves a few ulps: report the bound itself
        if (std::abs(res.values[j] - bound) <= 1e-9 * std::abs(bound)) res.values[j] = bound;
        w.push_back(
            fmt::format("parameter '{}' = {} sits on its {} bound {}: the optimum may lie beyond "
                        "it; its standard error and interval assume an interior optimum",
                        p.name, FormatNumber(res.values[j]), name, FormatNumber(bound)));
      }
    }
  }
  for (const auto& g : cv.null_groups)
    w.push_back(fmt::format(
        "not identifiable: J^T J is near-singular (condition number {:.3g}); the "
        "signals cannot separate {} (standard errors reported as infinite); fix "
        "some of them or measure more signals",
        res.condition_number, g.empty() ? "a combination of parameters" : JoinNames(g)));
  for (int j = 0; j < n; ++j)
    if (res.identifiable[static_cast<std::size_t>(j)] && std::isfinite(res.standard_errors[j]) &&
        res.standard_errors[j] > std::abs(res.values[j]))
      w.push_back(fmt::format(
          "parameter '{}' is poorly determined: standard error {:.3g} exceeds its "
          "value {:.3g}",
          res.names[static_cast<std::size_t>(j)], res.standard_errors[j], res.values[j]));
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (std::abs(res.correlation(i, j)) > 0.95)
        w.push_back(
            fmt::format("parameters '{}' and '{}' are strongly correlated (r = {:.3f}): the data "
                        "determine mainly a combination of them",
                        res.names[static_cast<std::size_t>(i)],
                        res.names[static_cast<std::size_t>(j)], res.correlation(i, j)));
  if (res.dof <= 0)
    w.push_back("as many parameters as residuals: no degrees of freedom for the standard errors");
  int higher = 0, failed = 0;
  for (const auto& st : res.starts) {
    if (!std::isfinite(st.final_cost))
      ++failed;
    else if (st.final_cost > best_cost * (1 + 1e-3) + 1e-300)
      ++higher;
  }
  if (higher > 0)
    w.push_back(
        fmt::format("{} of {} starts ended at a higher cost than the best (start {}): the "
                    "problem has other local minima",
                    higher, res.starts.size(), res.best_start));
  if (failed > 0)
    w.push_back(fmt::format("{} of {} starts failed (invalid parameters or simulation failures)",
                            failed, res.starts.size()));
}

}  // namespace

FitResult Fit(const FitProblem& pb, const FitCallback& callback) {
  const auto t_begin = std::chrono::steady_clock::now();
  Evaluator ev(pb);
  FitResult res;
  const Eigen::VectorXd z0 = SetUp(pb, ev, res);
  double best_cost = kInf;
  const Eigen::VectorXd best_z = Solve(pb, ev, z0, callback, res, best_cost);
  const Covariance cv = Statistics(pb, ev, best_z, res);
  Warnings(pb, ev.scaling(), best_z, cv, best_cost, res);
  res.fitted = pb.base;
  for (std::size_t j = 0; j < res.names.size(); ++j)
    SetConfigValue(res.fitted, res.names[j], res.values[static_cast<Eigen::Index>(j)]);
  res.simulations = ev.simulations();
  res.sensitivity_runs = ev.sensitivity_runs();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
  return res;
}

}  // namespace tcpfinger::analysis
