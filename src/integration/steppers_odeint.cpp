// rk45 (Dormand-Prince 5(4) with dense output) and rk4 (classic fixed-step Runge-Kutta), both
// from Boost.Odeint, behind the driver's Stepper seam (stepper.hpp).
#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#include <cmath>
#include <optional>

#include "stepper.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::integration {

namespace {

namespace odeint = boost::numeric::odeint;

using Dopri =
    odeint::runge_kutta_dopri5<State, double, State, double, odeint::vector_space_algebra>;

// Step-size control for Dormand-Prince, plugged into odeint's StepAdjuster extension point: the
// PI controller of Hairer & Wanner's DOPRI5 (Solving ODEs I, sec. II.4; beta = 0.04, safety
// 0.9, factor limits 0.2 and 10, no growth right after a rejection) instead of odeint's
// default, which only grows a step when the error is below 0.5 and oscillates where stability,
// not accuracy, limits the step (the reference finger's fast mode): 17 % fewer evaluations
// there, measured in docs/benchmarks.md. It also counts the rejected steps, which odeint's
// dense-output stepper does not report.
class PiStepAdjuster {
 public:
  using time_type = double;
  using value_type = double;
  PiStepAdjuster(double max_dt, long* rejected) : max_dt_(max_dt), rejected_(rejected) {}
  // only for the default arguments of odeint's constructors, which clang instantiates where
  // std::optional asks whether the dense stepper is default-constructible; never used to step
  PiStepAdjuster() : PiStepAdjuster(0.0, nullptr) {}

  double decrease_step(double dt, double err, int /*error_order*/) {
    ++*rejected_;
    last_rejected_ = true;
    return Limit(dt * std::max(kMinFactor, kSafety * std::pow(err, -kAlpha)));
  }
  double increase_step(double dt, double err, int /*stepper_order*/) {
    err = std::max(err, 1e-4);
    double fac = kSafety * std::pow(err, -kAlpha) * std::pow(err_old_, kBeta);
    fac = std::clamp(fac, kMinFactor, kMaxFactor);
    if (last_rejected_) fac = std::min(fac, 1.0);
    last_rejected_ = false;
    err_old_ = err;
    return Limit(dt * fac);
  }
  bool check_step_size_limit(double dt) const { return max_dt_ == 0.0 || std::abs(dt) <= max_dt_; }
  double get_max_dt() const { return max_dt_; }

 private:
  static constexpr double kBeta = 0.04, kAlpha = 0.2 - 0.75 * kBeta;  // 1/5: error order 4, + 1
  static constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 10.0;
  double Limit(double dt) const { return max_dt_ > 0.0 ? std::min(dt, max_dt_) : dt; }
  double max_dt_;
  long* rejected_;
  double err_old_ = 1e-4;
  bool last_rejected_ = false;
};

using DopriControlled = odeint::controlled_runge_kutta<
    Dopri,
    odeint::default_error_checker<double, odeint::vector_space_algebra, odeint::default_operations>,
    PiStepAdjuster, odeint::initially_resizer, odeint::explicit_error_stepper_fsal_tag>;
using DopriDense =
    odeint::dense_output_runge_kutta<DopriControlled, odeint::explicit_controlled_stepper_fsal_tag>;
using Rk4Stepper = odeint::runge_kutta4<State, double, State, double, odeint::vector_space_algebra>;

// the right-hand side of the current segment for odeint, counting its evaluations
struct OdeintRhs {
  const FingerSystem* sys;
  const Piece* piece;
  const Mode* mode;
  long* evals;
  void operator()(const State& x, State& dx, double t) const {
    sys->Derivative(t, x, *piece, *mode, dx);
    ++*evals;
  }
};

// Dormand-Prince: a fresh odeint stepper (and controller) per segment, started with the last
// step of the one before; it may step past the segment's end, the driver interpolates back.
class Rk45 final : public Stepper {
 public:
  Rk45(const FingerSystem& sys, const SimulationOptions& o)
      : sys_(sys),
        o_(o),
        dt_(std::min(1e-4, o.duration)),
        max_dt_(o.max_step > 0 ? o.max_step : 0.0) {}
  const char* name() const override { return SolverName(Solver::kRk45); }
  void Start(const StartInfo& info, const State& x) override {
    piece_ = info.piece;
    mode_ = info.mode;
    dense_.emplace(DopriControlled(DopriControlled::error_checker_type(o_.atol, o_.rtol),
                                   PiStepAdjuster(max_dt_, &rejected_), Dopri()));
    dense_->initialize(x, info.t, std::min(dt_, info.end - info.t));
    started_at_ = info.t;
    x_start_ = x;
    stepped_ = false;
  }
  void Step() override {
    try {
      dense_->do_step(OdeintRhs{&sys_, &piece_, &mode_, &evals_});
    } catch (const odeint::step_adjustment_error& e) {
      SolverFailed(dense_->current_time(), e.what());
    }
    stepped_ = true;
    dt_ = dense_->current_time_step();
  }
  double time() const override { return stepped_ ? dense_->current_time() : started_at_; }
  double previous_time() const override { return stepped_ ? dense_->previous_time() : started_at_; }
  const State& state() const override { return stepped_ ? dense_->current_state() : x_start_; }
  void Interpolate(double t, State& x) override {
    if (!stepped_) {
      x = x_start_;
      return;
    }
    dense_->calc_state(t, x);
  }
  double step_size() const override { return dense_ ? dense_->current_time_step() : dt_; }
  Effort effort() const override { return {evals_, 0, 0}; }
  void AddStats(SolverStats& st) override {
    st.rhs_evals += evals_;
    st.rejected += rejected_;
  }

 private:
  const FingerSystem& sys_;
  SimulationOptions o_;
  double dt_, max_dt_;
  Piece piece_;
  Mode mode_;
  std::optional<DopriDense> dense_;
  double started_at_ = 0.0;
  State x_start_ = State::Zero();
  bool stepped_ = false;
  long evals_ = 0, rejected_ = 0;
};

// Classic RK4 with its fixed steps placed on the output times: each interval between
// consecutive output times (and the segment's end) is split into equal steps of at most
// options.step. With events it keeps f at each step's end (the next step's first stage, so at no
// extra cost) for a cubic Hermite interpolant.
class Rk4 final : public Stepper {
 public:
  Rk4(const FingerSystem& sys, const SimulationOptions& o, const std::vector<double>& times)
      : sys_(sys), step_(o.step), times_(times) {}
  const char* name() const override { return SolverName(Solver::kRk4); }
  void EnableInterpolation() override { hermite_ = true; }
  void Start(const StartInfo& info, const State& x) override {
    piece_ = info.piece;
    mode_ = info.mode;
    end_ = info.end;
    t_ = t_prev_ = e_next_ = info.t;
    x_ = x_prev_ = x;
    i_ = n_ = 0;
    if (hermite_) {
      OdeintRhs{&sys_, &piece_, &mode_, &evals_}(x_, f_, t_);
      f_prev_ = f_;
    }
  }
  void Step() override {
    if (i_ == n_) {  // the next interval: up to the next output time, or the segment's end
      e_prev_ = e_next_;
      const auto it = std::upper_bound(times_.begin(), times_.end(), e_prev_);
      e_next_ = it != times_.end() && *it < end_ ? *it : end_;
      n_ = std::max(1L, static_cast<long>(std::ceil((e_next_ - e_prev_) / step_ - 1e-9)));
      h_ = (e_next_ - e_prev_) / static_cast<double>(n_);
      i_ = 0;
    }
    t_prev_ = t_;
    x_prev_ = x_;
    const double t0 = e_prev_ + static_cast<double>(i_) * h_;
    const OdeintRhs rhs{&sys_, &piece_, &mode_, &evals_};
    if (hermite_) {
      f_prev_ = f_;
      rk4_.do_step(rhs, x_, f_prev_, t0, h_);  // the same arithmetic as do_step(rhs, x_, t0, h_)
    } else {
      rk4_.do_step(rhs, x_, t0, h_);
    }
    ++i_;
    t_ = i_ == n_ ? e_next_ : e_prev_ + static_cast<double>(i_) * h_;
    if (hermite_) rhs(x_, f_, t_);
  }
  double time() const override { return t_; }
  double previous_time() const override { return t_prev_; }
  const State& state() const override { return x_; }
  void Interpolate(double t, State& x) override {
    if (t == t_ || !(t_ > t_prev_)) {
      x = x_;
      return;
    }
    if (t == t_prev_) {
      x = x_prev_;
      return;
    }
    // cubic Hermite on [t_prev, t] with the states and their rates at both ends
    const double h = t_ - t_prev_, s = (t - t_prev_) / h, s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                 h11 = s3 - s2;
    x = h00 * x_prev_ + (h10 * h) * f_prev_ + h01 * x_ + (h11 * h) * f_;
  }
  double step_size() const override { return h_; }
  Effort effort() const override { return {evals_, 0, 0}; }
  void AddStats(SolverStats& st) override { st.rhs_evals += evals_; }

 private:
  const FingerSystem& sys_;
  double step_;
  const std::vector<double>& times_;
  bool hermite_ = false;
  Rk4Stepper rk4_;
  Piece piece_;
  Mode mode_;
  double end_ = 0.0, t_ = 0.0, t_prev_ = 0.0, e_prev_ = 0.0, e_next_ = 0.0, h_ = 0.0;
  long i_ = 0, n_ = 0, evals_ = 0;
  State x_ = State::Zero(), x_prev_ = State::Zero(), f_ = State::Zero(), f_prev_ = State::Zero();
};

}  // namespace

std::unique_ptr<Stepper> MakeRk45(const FingerSystem& sys, const SimulationOptions& options) {
  return std::make_unique<Rk45>(sys, options);
}

std::unique_ptr<Stepper> MakeRk4(const FingerSystem& sys, const SimulationOptions& options,
                                 const std::vector<double>& times) {
  return std::make_unique<Rk4>(sys, options, times);
}

}  // namespace tcpfinger::integration
