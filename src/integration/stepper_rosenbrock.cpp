// rosenbrock: the project's Rodas5P (integration/rosenbrock.hpp) on the finger with the exact
// Jacobian (FingerSystem::Jacobian), behind the driver's Stepper seam (stepper.hpp). The state
// is permuted so that the coupled states (q, q', the muscle's) come first and the five energy
// integrals, on which f does not depend, last: the solver treats those as quadratures (an LU
// of the coupled block only, the rest by substitution).
#include <limits>

#include "rosenbrock.hpp"
#include "stepper.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::integration {

namespace {

namespace rb = tcpfinger::rosenbrock;
constexpr int kMaxN = kStateCapacity;
using Vec = rb::Vector<kMaxN>;
using Mat = rb::Matrix<kMaxN>;

// The finger's ODE in the solver's order: x_solver[i] = x[perm[i]].
class FingerOde {
 public:
  explicit FingerOde(const FingerSystem& sys) : sys_(sys), n_(sys.size()) {
    n_coupled_ = CoupledFirst(sys, perm_);  // after perm_'s own initialiser
  }
  int size() const { return n_; }
  int n_coupled() const { return n_coupled_; }
  const int* permutation() const { return perm_; }
  void set_piece(const Piece& piece, const Mode& mode) {
    piece_ = piece;
    mode_ = mode;
  }

  void ToSolver(const State& x, Vec& v) const {
    for (int i = 0; i < n_; ++i) v[i] = x[perm_[i]];
  }
  void FromSolver(const Vec& v, State& x) const {
    for (int i = 0; i < n_; ++i) x[perm_[i]] = v[i];
  }

  void Rhs(double t, const Vec& v, Vec& dv) {
    FromSolver(v, x_);
    sys_.Derivative(t, x_, piece_, mode_, dx_);
    ToSolver(dx_, dv);
  }
  // the coupled columns only (the quadratures' are zero and not read)
  void Jacobian(double t, const Vec& v, Mat& J, Vec& dfdt) {
    FromSolver(v, x_);
    sys_.Jacobian(t, x_, piece_, mode_, jac_, dfdt_);
    for (int j = 0; j < n_coupled_; ++j)
      for (int i = 0; i < n_; ++i) J(i, j) = jac_(perm_[i], perm_[j]);
    ToSolver(dfdt_, dfdt);
  }

 private:
  const FingerSystem& sys_;
  int n_, n_coupled_ = 0;
  int perm_[kMaxN] = {};
  Piece piece_;
  Mode mode_;
  State x_ = State::Zero(), dx_ = State::Zero(), dfdt_ = State::Zero();
  StateMatrix jac_ = StateMatrix::Zero();
};

rb::Options SolverOptions(const SimulationOptions& o, int n_coupled) {
  rb::Options opt;
  opt.rtol = o.rtol;
  opt.atol = o.atol;
  opt.hmax = o.max_step > 0 ? o.max_step : 0.0;
  opt.max_steps = std::numeric_limits<long>::max();  // the driver keeps the budget
  opt.n_coupled = n_coupled;
  return opt;
}

// N > 0: the solver with the sizes fixed at compile time, n = N and n_coupled = N - 5 (the five
// energy integrals are the quadratures); 0: runtime sizes
template <int N>
class Rosenbrock final : public Stepper {
 public:
  Rosenbrock(const FingerSystem& sys, const SimulationOptions& o)
      : ode_(sys),
        solver_(rb::kRodas5P, ode_.size(), SolverOptions(o, ode_.n_coupled())),
        v_(Vec::Zero(ode_.size())) {}
  const char* name() const override { return SolverName(Solver::kRosenbrock); }

  void Start(const StartInfo& info, const State& x) override {
    ode_.set_piece(info.piece, info.mode);
    x_ = x;
    ode_.ToSolver(x, v_);
    if (!initialised_) {
      solver_.Initialize(info.t, v_);  // the first step from Hairer's initial-step algorithm
      initialised_ = true;
    } else {
      solver_.Reset(info.t, v_);  // keeps the suggested step
    }
    solver_.SetStopTime(info.end);
  }
  void Step() override {
    if (solver_.DoStep(ode_) == rb::StepStatus::kFailed)
      SolverFailed(solver_.current_time(), solver_.failure_message());
    ode_.FromSolver(solver_.current_state(), x_);
  }
  double time() const override { return solver_.current_time(); }
  double previous_time() const override { return solver_.previous_time(); }
  const State& state() const override { return x_; }
  void Interpolate(double t, State& x) override {
    if (t == solver_.current_time()) {
      x = x_;
      return;
    }
    solver_.CalcDenseOutput(t, x.data(), ode_.permutation());  // the first size() states
  }
  // Interpolate's two cases written out again: through a shared helper the 10 s runs took 3-10 %
  // longer (the thermal one 632 -> 653-703 us)
  void InterpolateMany(const double* t, std::size_t count, const State& fill, State* out) override {
    const int n = ode_.size();
    for (std::size_t i = 0; i < count; ++i) {
      State& x = out[i];
      for (int j = n; j < kMaxN; ++j) x[j] = fill[j];
      if (t[i] == solver_.current_time())
        for (int j = 0; j < n; ++j) x[j] = x_[j];
      else
        solver_.CalcDenseOutput(t[i], x.data(), ode_.permutation());
    }
  }
  double step_size() const override {
    return solver_.last_step() > 0.0 ? solver_.last_step() : solver_.suggested_step();
  }
  Effort effort() const override {
    const rb::Stats& s = solver_.stats();
    return {s.rhs_evals + s.jac_rhs_evals, s.jac_evals, s.decompositions};
  }
  void AddStats(SolverStats& st) override {
    const rb::Stats& s = solver_.stats();
    st.rhs_evals += s.rhs_evals + s.jac_rhs_evals;
    st.rejected += s.rejected;
    st.jac_evals += s.jac_evals;
    st.decompositions += s.decompositions;
  }

 private:
  FingerOde ode_;
  rb::Solver<kMaxN, N, N == 0 ? 0 : N - (idx::kMuscle - idx::kWTendon)> solver_;
  Vec v_;
  State x_ = State::Zero();
  bool initialised_ = false;
};

}  // namespace

int CoupledFirst(const FingerSystem& sys, int* perm) {
  int i = 0;
  for (int k = 0; k < idx::kWTendon; ++k) perm[i++] = k;  // q, q'
  for (int a = 0; a < sys.num_actuators(); ++a) {         // the muscles' states
    const Actuator& act = sys.actuator(a);
    for (int k = act.base + 3; k < act.base + act.states(); ++k) perm[i++] = k;
  }
  const int coupled = i;
  perm[i++] = idx::kWTendon;  // the energy integrals
  perm[i++] = idx::kEDamp;
  for (int a = 0; a < sys.num_actuators(); ++a)
    for (int k = 0; k < 3; ++k) perm[i++] = sys.actuator(a).base + k;
  return coupled;
}

std::unique_ptr<Stepper> MakeRosenbrock(const FingerSystem& sys, const SimulationOptions& options) {
  // one instance per size a finger with one actuator can have: the 11 states of a force input,
  // 12 with the thermal muscle, up to 15 with a fourth-order transfer function; runtime sizes
  // for several actuators
  static_assert(idx::kMuscle == 11 && kMaxMuscleStates == 5);
  if (sys.num_actuators() > 1) return std::make_unique<Rosenbrock<0>>(sys, options);
  switch (sys.size()) {
    case 11:
      return std::make_unique<Rosenbrock<11>>(sys, options);
    case 12:
      return std::make_unique<Rosenbrock<12>>(sys, options);
    case 13:
      return std::make_unique<Rosenbrock<13>>(sys, options);
    case 14:
      return std::make_unique<Rosenbrock<14>>(sys, options);
    case 15:
      return std::make_unique<Rosenbrock<15>>(sys, options);
    default:
      return std::make_unique<Rosenbrock<0>>(sys, options);
  }
}

}  // namespace tcpfinger::integration
