// bdf: variable-order BDF with a dense direct Newton solver (SUNDIALS CVODE) and the exact
// Jacobian (FingerSystem::Jacobian, CVodeSetJacFn) behind the driver's Stepper seam
// (stepper.hpp). CVODE runs in CV_ONE_STEP mode and the driver samples its
// Nordsieck interpolant (CVodeGetDky); the steps are the ones CV_NORMAL mode takes, and the
// first call after each (re)start passes the first output time as tout, which CVODE's initial
// step uses, as CV_NORMAL mode did.
#include <cvodes/cvodes.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>

#include "stepper.hpp"
#include "tcpfinger/params/names.hpp"

namespace tcpfinger::integration {

namespace {

struct CvodeData {
  const FingerSystem* sys;
  Piece piece;
  Mode mode;
  int n = 0;
  long evals = 0;
  long jacobians = 0;
  std::string error;
};

int CvodeRhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<CvodeData*>(user);
  const int n = d->n;
  State x = State::Zero(), dx;
  const double* yv = N_VGetArrayPointer(y);
  for (int i = 0; i < n; ++i) x[i] = yv[i];
  try {
    d->sys->Derivative(t, x, d->piece, d->mode, dx);
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;
  }
  ++d->evals;
  double* dv = N_VGetArrayPointer(ydot);
  for (int i = 0; i < n; ++i) {
    dv[i] = dx[i];
    if (!std::isfinite(dx[i])) return 1;  // recoverable: CVODE retries with a smaller step
  }
  return 0;
}

// the exact Jacobian (FingerSystem::Jacobian) into CVODE's dense matrix, column-major
int CvodeJac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector, N_Vector,
             N_Vector) {
  auto* d = static_cast<CvodeData*>(user);
  const int n = d->n;
  State x = State::Zero(), dfdt;
  const double* yv = N_VGetArrayPointer(y);
  for (int i = 0; i < n; ++i) x[i] = yv[i];
  StateMatrix J;
  try {
    d->sys->Jacobian(t, x, d->piece, d->mode, J, dfdt);
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;
  }
  ++d->jacobians;
  for (int j = 0; j < n; ++j) {
    double* col = SUNDenseMatrix_Column(jac, j);
    for (int i = 0; i < n; ++i) {
      col[i] = J(i, j);
      if (!std::isfinite(col[i])) return 1;  // recoverable
    }
  }
  return 0;
}

void CvodeErr(int, const char*, const char*, char* msg, void* user) {
  static_cast<CvodeData*>(user)->error = msg;
}

class Bdf final : public Stepper {
 public:
  Bdf(const FingerSystem& sys, const SimulationOptions& o) : o_(o), n_(sys.size()) {
    data_.sys = &sys;
    data_.n = n_;
    if (SUNContext_Create(nullptr, &ctx_) != 0) SolverFailed(0.0, "SUNContext_Create failed");
    y_ = N_VNew_Serial(n_, ctx_);
    N_VConst(0.0, y_);
    work_ = N_VClone(y_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    CVodeSetErrHandlerFn(mem_, CvodeErr, &data_);
  }
  ~Bdf() override {
    if (mem_) CVodeFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (a_) SUNMatDestroy(a_);
    if (work_) N_VDestroy(work_);
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }
  Bdf(const Bdf&) = delete;
  Bdf& operator=(const Bdf&) = delete;

  const char* name() const override { return SolverName(Solver::kBdf); }

  void Start(const StartInfo& info, const State& x) override {
    data_.piece = info.piece;
    data_.mode = info.mode;
    double* yv = N_VGetArrayPointer(y_);
    for (int i = 0; i < n_; ++i) yv[i] = x[i];
    if (!initialised_) {
      CVodeInit(mem_, CvodeRhs, info.t, y_);
      CVodeSStolerances(mem_, o_.rtol, o_.atol);
      CVodeSetUserData(mem_, &data_);
      a_ = SUNDenseMatrix(n_, n_, ctx_);
      ls_ = SUNLinSol_Dense(y_, a_, ctx_);
      CVodeSetLinearSolver(mem_, ls_, a_);
      CVodeSetJacFn(mem_, CvodeJac);
      CVodeSetMaxNumSteps(mem_, static_cast<long>(o_.max_steps) + 1);
      if (o_.max_step > 0) CVodeSetMaxStep(mem_, o_.max_step);
      initialised_ = true;
    } else {
      Collect();  // CVodeReInit resets CVODE's counters
      CVodeReInit(mem_, info.t, y_);
    }
    CVodeSetStopTime(mem_, info.end);
    end_ = info.end;
    tout_ = info.first_output;
    t_ = t_prev_ = info.t;
    x_ = x;
  }

  void Step() override {
    double tret = t_;
    const int flag = CVode(mem_, tout_, y_, &tret, CV_ONE_STEP);
    if (flag < 0)
      SolverFailed(tret, data_.error.empty() ? fmt::format("CVODE flag {}", flag) : data_.error);
    double hu = 0.0;
    CVodeGetLastStep(mem_, &hu);
    double tn = tret;
    CVodeGetCurrentTime(mem_, &tn);
    t_prev_ = tn - hu;
    // at the stop time CVODE returns y(end) from its interpolant, tn within rounding of it
    t_ = flag == CV_TSTOP_RETURN ? end_ : tret;
    const double* yv = N_VGetArrayPointer(y_);
    for (int i = 0; i < n_; ++i) x_[i] = yv[i];
  }

  double time() const override { return t_; }
  double previous_time() const override { return t_prev_; }
  const State& state() const override { return x_; }
  void Interpolate(double t, State& x) override {
    if (t_ == t_prev_) {
      x = x_;
      return;
    }
    if (CVodeGetDky(mem_, t, 0, work_) != CV_SUCCESS)
      SolverFailed(t, "CVodeGetDky outside the last step");
    x = x_;  // the states past size() as they came in
    const double* v = N_VGetArrayPointer(work_);
    for (int i = 0; i < n_; ++i) x[i] = v[i];
  }
  double step_size() const override {
    double h = 0.0;
    CVodeGetLastStep(mem_, &h);
    return h;
  }
  Effort effort() const override {
    long setups = 0;  // since the last CVodeReInit
    if (initialised_) CVodeGetNumLinSolvSetups(mem_, &setups);
    return {data_.evals, data_.jacobians, decompositions_ + setups};
  }
  void AddStats(SolverStats& st) override {
    Collect();
    st.rhs_evals += data_.evals;
    st.rejected += rejected_;
    st.jac_evals += jac_evals_;
    st.decompositions += decompositions_;
  }

 private:
  void Collect() {
    if (!initialised_) return;
    long v = 0;
    CVodeGetNumErrTestFails(mem_, &v);
    rejected_ += v;
    CVodeGetNumJacEvals(mem_, &v);
    jac_evals_ += v;
    CVodeGetNumLinSolvSetups(mem_, &v);
    decompositions_ += v;
  }

  SimulationOptions o_;
  int n_;
  CvodeData data_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, work_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  bool initialised_ = false;
  double end_ = 0.0, tout_ = 0.0, t_ = 0.0, t_prev_ = 0.0;
  State x_ = State::Zero();
  long rejected_ = 0, jac_evals_ = 0, decompositions_ = 0;
};

}  // namespace

std::unique_ptr<Stepper> MakeBdf(const FingerSystem& sys, const SimulationOptions& options) {
  return std::make_unique<Bdf>(sys, options);
}

}  // namespace tcpfinger::integration
