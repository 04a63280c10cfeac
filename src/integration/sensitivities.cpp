// Forward sensitivities by SUNDIALS CVODES (integration/sensitivities.hpp): the state and the
// variational equations s_j' = J s_j + df/dp_j in one BDF integration, segment by segment
// between the input breakpoints, sampled at the caller's times by CVODES' interpolants.
#include "sensitivities.hpp"

#include <cvodes/cvodes.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <memory>

#include "rosenbrock.hpp"
#include "stepper.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/interrupt.hpp"

namespace tcpfinger {

namespace {

struct SensData {
  const FingerSystem* sys = nullptr;
  std::span<const SensitivityParameter> params;
  Piece piece;                     // the nominal system's piece of the segment
  std::vector<Piece> plus, minus;  // each parameter's perturbed systems' pieces
  int n = 0;
  long evals = 0, jac_evals = 0;
  std::string error;
};

void ToState(N_Vector v, int n, State& x) {
  x.setZero();
  const double* p = N_VGetArrayPointer(v);
  for (int i = 0; i < n; ++i) x[i] = p[i];
}

int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<SensData*>(user);
  State x, dx;
  ToState(y, d->n, x);
  try {
    d->sys->Derivative(t, x, d->piece, dx);
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;
  }
  ++d->evals;
  double* out = N_VGetArrayPointer(ydot);
  for (int i = 0; i < d->n; ++i) {
    out[i] = dx[i];
    if (!std::isfinite(dx[i])) return 1;  // recoverable: a smaller step
  }
  return 0;
}

int Jac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector, N_Vector,
        N_Vector) {
  auto* d = static_cast<SensData*>(user);
  State x, dfdt;
  ToState(y, d->n, x);
  StateMatrix J;
  try {
    d->sys->Jacobian(t, x, d->piece, J, dfdt);
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;
  }
  ++d->jac_evals;
  for (int j = 0; j < d->n; ++j) {
    double* col = SUNDenseMatrix_Column(jac, j);
    for (int i = 0; i < d->n; ++i) {
      col[i] = J(i, j);
      if (!std::isfinite(col[i])) return 1;
    }
  }
  return 0;
}

// s_j' = J(t, x) s_j + (f(t, x; p_j + d+) - f(t, x; p_j - d-)) / (d+ + d-)
int SensRhs(int ns, sunrealtype t, N_Vector y, N_Vector, N_Vector* ys, N_Vector* ysdot, void* user,
            N_Vector, N_Vector) {
  auto* d = static_cast<SensData*>(user);
  const int n = d->n;
  State x, dfdt, fp, fm, s;
  ToState(y, n, x);
  StateMatrix J;
  try {
    d->sys->Jacobian(t, x, d->piece, J, dfdt);
    ++d->jac_evals;
    for (int j = 0; j < ns; ++j) {
      const SensitivityParameter& p = d->params[static_cast<std::size_t>(j)];
      p.plus->Derivative(t, x, d->plus[static_cast<std::size_t>(j)], fp);
      p.minus->Derivative(t, x, d->minus[static_cast<std::size_t>(j)], fm);
      d->evals += 2;
      ToState(ys[j], n, s);
      double* out = N_VGetArrayPointer(ysdot[j]);
      for (int i = 0; i < n; ++i) {
        double v = (fp[i] - fm[i]) / p.span();
        for (int k = 0; k < n; ++k) v += J(i, k) * s[k];
        out[i] = v;
        if (!std::isfinite(v)) return 1;
      }
    }
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;
  }
  return 0;
}

void ErrHandler(int, const char*, const char*, char* msg, void* user) {
  static_cast<SensData*>(user)->error = msg;
}

// CVODES' objects, freed in any case
struct Cvodes {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector* ys = nullptr;
  int ns = 0;
  SUNMatrix a = nullptr;
  SUNLinearSolver ls = nullptr;
  void* mem = nullptr;
  ~Cvodes() {
    if (mem) CVodeFree(&mem);
    if (ls) SUNLinSolFree(ls);
    if (a) SUNMatDestroy(a);
    if (ys) N_VDestroyVectorArray(ys, ns);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

[[noreturn]] void Fail(double t, const SensData& d, int flag) {
  throw SimulationError(
      fmt::format("t = {:.6g} s: the sensitivity integration (CVODES) could not go on ({})", t,
                  d.error.empty() ? fmt::format("CVODES flag {}", flag) : d.error));
}

// the CVODES form: the state and the sensitivities in CVODES' staggered corrector
SolverStats RunCvodes(const FingerSystem& sys, const State& x0,
                      std::span<const SensitivityParameter> params, const SimulationOptions& o,
                      const std::vector<double>& times, const std::vector<double>& bounds,
                      const SensitivitySink& sink) {
  const int n = sys.size(), ns = static_cast<int>(params.size());
  SensData d;
  d.sys = &sys;
  d.params = params;
  d.n = n;
  d.plus.resize(params.size());
  d.minus.resize(params.size());
  SolverStats st;
  Cvodes cv;
  if (SUNContext_Create(nullptr, &cv.ctx) != 0)
    throw SimulationError("the sensitivity integration: SUNContext_Create failed");
  cv.y = N_VNew_Serial(n, cv.ctx);
  double* yv = N_VGetArrayPointer(cv.y);
  for (int i = 0; i < n; ++i) yv[i] = x0[i];
  cv.ns = std::max(ns, 1);
  cv.ys = N_VCloneVectorArray(cv.ns, cv.y);
  for (int j = 0; j < cv.ns; ++j) {
    double* v = N_VGetArrayPointer(cv.ys[j]);
    for (int i = 0; i < n; ++i) v[i] = j < ns ? params[static_cast<std::size_t>(j)].s0[i] : 0.0;
  }
  cv.mem = CVodeCreate(CV_BDF, cv.ctx);
  CVodeSetErrHandlerFn(cv.mem, ErrHandler, &d);
  CVodeInit(cv.mem, Rhs, 0.0, cv.y);
  CVodeSStolerances(cv.mem, o.rtol, o.atol);
  CVodeSetUserData(cv.mem, &d);
  cv.a = SUNDenseMatrix(n, n, cv.ctx);
  cv.ls = SUNLinSol_Dense(cv.y, cv.a, cv.ctx);
  CVodeSetLinearSolver(cv.mem, cv.ls, cv.a);
  CVodeSetJacFn(cv.mem, Jac);
  const long budget = static_cast<long>(o.max_steps);
  CVodeSetMaxNumSteps(cv.mem, budget + 1);
  if (o.max_step > 0) CVodeSetMaxStep(cv.mem, o.max_step);
  std::vector<double> atol_s(static_cast<std::size_t>(cv.ns), o.atol);
  if (ns > 0) {
    CVodeSensInit(cv.mem, ns, CV_STAGGERED, SensRhs, cv.ys);
    CVodeSensSStolerances(cv.mem, o.rtol, atol_s.data());
    CVodeSetSensErrCon(cv.mem, SUNTRUE);
  }

  State x = x0;
  std::vector<State> s(static_cast<std::size_t>(ns));
  for (int j = 0; j < ns; ++j)
    s[static_cast<std::size_t>(j)] = params[static_cast<std::size_t>(j)].s0;
  std::size_t k = 0;
  sink(k, times[0], x, s);
  ++k;
  auto collect = [&]() {
    long v = 0;
    CVodeGetNumSteps(cv.mem, &v);
    st.steps += v;
    CVodeGetNumErrTestFails(cv.mem, &v);
    st.rejected += v;
    CVodeGetNumLinSolvSetups(cv.mem, &v);
    st.decompositions += v;
  };
  auto read = [&](double t_now) {
    ToState(cv.y, n, x);
    for (int i = n; i < kStateCapacity; ++i) x[i] = x0[i];
    if (ns > 0) {
      double tret = t_now;
      CVodeGetSens(cv.mem, &tret, cv.ys);
      for (int j = 0; j < ns; ++j) ToState(cv.ys[j], n, s[static_cast<std::size_t>(j)]);
    }
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(x[i]))
        throw SimulationError(fmt::format("t = {:.6g} s: the state is not finite", t_now));
  };
  for (std::size_t seg = 0; seg + 1 < bounds.size(); ++seg) {
    const double a = bounds[seg], b = bounds[seg + 1];
    const double mid = 0.5 * (a + b);
    d.piece = sys.SegmentPiece(mid);
    for (int j = 0; j < ns; ++j) {
      d.plus[static_cast<std::size_t>(j)] =
          params[static_cast<std::size_t>(j)].plus->SegmentPiece(mid);
      d.minus[static_cast<std::size_t>(j)] =
          params[static_cast<std::size_t>(j)].minus->SegmentPiece(mid);
    }
    if (seg > 0) {
      collect();
      CVodeReInit(cv.mem, a, cv.y);
      if (ns > 0) CVodeSensReInit(cv.mem, CV_STAGGERED, cv.ys);
    }
    CVodeSetStopTime(cv.mem, b);
    ++st.segments;
    double t = a;
    while (t < b) {
      const double tout = k < times.size() && times[k] <= b ? times[k] : b;
      const int flag = CVode(cv.mem, tout, cv.y, &t, CV_NORMAL);
      if (flag < 0) Fail(t, d, flag);
      long v = 0;
      CVodeGetNumSteps(cv.mem, &v);
      if (st.steps + v > budget)
        throw SimulationError(
            fmt::format("t = {:.6g} s: the sensitivity integration needed more than {:.3g} "
                        "steps (simulation.max_steps)",
                        t, static_cast<double>(budget)),
            SimulationError::Reason::kStepBudget);
      if (flag == CV_TSTOP_RETURN) t = b;
      PollInterrupt();
      read(t);
      for (; k < times.size() && times[k] <= t; ++k) sink(k, times[k], x, s);
    }
  }
  collect();
  for (; k < times.size(); ++k) sink(k, times[k], x, s);  // a rounding error past the end
  st.rhs_evals = d.evals;
  st.jac_evals = d.jac_evals;
  return st;
}

// --- the Rosenbrock form ------------------------------------------------------------------------

namespace rb = tcpfinger::rosenbrock;
// 5 x kStateCapacity: the most Eigen holds in place (its limit: 128 KB for the Jacobian); 16
// parameters for the thermal finger (7 coupled states), 4 for the largest state
constexpr int kAugCapacity = 5 * kStateCapacity;
using AugVec = rb::Vector<kAugCapacity>;
using AugMat = rb::Matrix<kAugCapacity>;

// The coupled states (q, q', the muscles'; the energy integrals are left out: nothing depends on
// them) and their sensitivities as one system in rosenbrock.hpp's sensitivity-block layout:
// v = [x_c, s_1c, ..., s_pc], x_c[i] = x[perm[i]].
class AugmentedOde {
 public:
  AugmentedOde(const FingerSystem& sys, std::span<const SensitivityParameter> params,
               const State& x0)
      : sys_(sys), params_(params), p_(static_cast<int>(params.size())), x_(x0) {
    int perm[kStateCapacity];
    nc_ = integration::CoupledFirst(sys, perm);
    perm_.assign(perm, perm + nc_);
    plus_.resize(params.size());
    minus_.resize(params.size());
    for (int i = sys.size(); i < kStateCapacity; ++i) x_[i] = x0[i];
    // the energy integrals stay at their start values in every f evaluation (f ignores them)
  }
  int coupled() const { return nc_; }
  int size() const { return nc_ * (1 + p_); }
  long evals() const { return evals_; }
  long jac_evals() const { return jac_evals_; }
  void SetSegment(double mid) {
    piece_ = sys_.SegmentPiece(mid);
    for (std::size_t j = 0; j < params_.size(); ++j) {
      plus_[j] = params_[j].plus->SegmentPiece(mid);
      minus_[j] = params_[j].minus->SegmentPiece(mid);
    }
  }
  // state and sensitivities between the solver's layout and the caller's
  void Pack(const State& x, std::span<const State> s, AugVec& v) const {
    for (int i = 0; i < nc_; ++i) v[i] = x[perm_[static_cast<std::size_t>(i)]];
    for (int j = 0; j < p_; ++j)
      for (int i = 0; i < nc_; ++i)
        v[(1 + j) * nc_ + i] = s[static_cast<std::size_t>(j)][perm_[static_cast<std::size_t>(i)]];
  }
  void Unpack(const double* v, State& x, std::vector<State>& s) const {
    for (int i = 0; i < nc_; ++i) x[perm_[static_cast<std::size_t>(i)]] = v[i];
    for (int j = 0; j < p_; ++j) {
      State& sj = s[static_cast<std::size_t>(j)];
      for (int i = 0; i < nc_; ++i) sj[perm_[static_cast<std::size_t>(i)]] = v[(1 + j) * nc_ + i];
    }
  }

  // f_aug: [f(x); J s_j + (f(x; p_j + up) - f(x; p_j - down)) / span]
  void Rhs(double t, const AugVec& v, AugVec& dv) {
    Load(v.data(), x_);
    sys_.Derivative(t, x_, piece_, dx_);
    sys_.Jacobian(t, x_, piece_, jac_, dfdt_);
    evals_ += 1;
    ++jac_evals_;
    for (int i = 0; i < nc_; ++i) dv[i] = dx_[perm_[static_cast<std::size_t>(i)]];
    for (int j = 0; j < p_; ++j) {
      const SensitivityParameter& p = params_[static_cast<std::size_t>(j)];
      p.plus->Derivative(t, x_, plus_[static_cast<std::size_t>(j)], fp_);
      p.minus->Derivative(t, x_, minus_[static_cast<std::size_t>(j)], fm_);
      evals_ += 2;
      const double* sj = v.data() + (1 + j) * nc_;
      double* out = dv.data() + (1 + j) * nc_;
      for (int i = 0; i < nc_; ++i) {
        const int pi = perm_[static_cast<std::size_t>(i)];
        double d = (fp_[pi] - fm_[pi]) / p.span();
        for (int k = 0; k < nc_; ++k) d += jac_(pi, perm_[static_cast<std::size_t>(k)]) * sj[k];
        out[i] = d;
      }
    }
  }

  // J_xx, and per parameter M_j = d(J s_j + df/dp_j)/dx and d(J s_j + df/dp_j)/dt: the change of
  // J and df/dt along (s_j, 1) in (x, p), a central difference between the two systems
  void Jacobian(double t, const AugVec& v, AugMat& J, AugVec& dfdt) {
    Load(v.data(), x_);
    sys_.Jacobian(t, x_, piece_, jac_, dfdt_);
    ++jac_evals_;
    for (int k = 0; k < nc_; ++k) {
      const int pk = perm_[static_cast<std::size_t>(k)];
      for (int i = 0; i < nc_; ++i) J(i, k) = jac_(perm_[static_cast<std::size_t>(i)], pk);
    }
    for (int i = 0; i < nc_; ++i) dfdt[i] = dfdt_[perm_[static_cast<std::size_t>(i)]];
    for (int j = 0; j < p_; ++j) {
      const SensitivityParameter& p = params_[static_cast<std::size_t>(j)];
      const double* sj = v.data() + (1 + j) * nc_;
      xp_ = x_;
      xm_ = x_;
      for (int i = 0; i < nc_; ++i) {
        xp_[perm_[static_cast<std::size_t>(i)]] += p.up * sj[i];
        xm_[perm_[static_cast<std::size_t>(i)]] -= p.down * sj[i];
      }
      p.plus->Jacobian(t, xp_, plus_[static_cast<std::size_t>(j)], jp_, dfp_);
      p.minus->Jacobian(t, xm_, minus_[static_cast<std::size_t>(j)], jm_, dfm_);
      jac_evals_ += 2;
      const int off = (1 + j) * nc_;
      const double w = 1.0 / p.span();
      for (int k = 0; k < nc_; ++k) {
        const int pk = perm_[static_cast<std::size_t>(k)];
        for (int i = 0; i < nc_; ++i) {
          const int pi = perm_[static_cast<std::size_t>(i)];
          J(off + i, k) = (jp_(pi, pk) - jm_(pi, pk)) * w;
        }
      }
      for (int i = 0; i < nc_; ++i) {
        const int pi = perm_[static_cast<std::size_t>(i)];
        dfdt[off + i] = (dfp_[pi] - dfm_[pi]) * w;
      }
    }
  }

 private:
  void Load(const double* v, State& x) const {
    for (int i = 0; i < nc_; ++i) x[perm_[static_cast<std::size_t>(i)]] = v[i];
  }

  const FingerSystem& sys_;
  std::span<const SensitivityParameter> params_;
  int p_, nc_ = 0;
  std::vector<int> perm_;
  Piece piece_;
  std::vector<Piece> plus_, minus_;
  State x_, dx_ = State::Zero(), dfdt_ = State::Zero(), fp_ = State::Zero(), fm_ = State::Zero(),
            xp_ = State::Zero(), xm_ = State::Zero(), dfp_ = State::Zero(), dfm_ = State::Zero();
  StateMatrix jac_ = StateMatrix::Zero(), jp_ = StateMatrix::Zero(), jm_ = StateMatrix::Zero();
  long evals_ = 0, jac_evals_ = 0;
};

SolverStats RunRosenbrock(const FingerSystem& sys, const State& x0,
                          std::span<const SensitivityParameter> params, const SimulationOptions& o,
                          const std::vector<double>& times, const std::vector<double>& bounds,
                          const SensitivitySink& sink) {
  const int ns = static_cast<int>(params.size());
  State x = x0;
  std::vector<State> s(params.size());
  for (std::size_t j = 0; j < params.size(); ++j) s[j] = params[j].s0;
  // the energy integrals are not integrated: x and every s_j keep their start values there
  std::vector<State> s_out = s;
  AugmentedOde ode(sys, params, x0);
  rb::Options opt;
  opt.rtol = o.rtol;
  opt.atol = o.atol;
  opt.hmax = o.max_step > 0 ? o.max_step : 0.0;
  opt.max_steps = static_cast<long>(o.max_steps);
  opt.n_coupled = ode.coupled();
  opt.sensitivity_blocks = ns;
  // about 0.35 MB (three matrices of the capacity): on the heap, once per run
  auto solver = std::make_unique<rb::Solver<kAugCapacity>>(rb::kRodas5P, ode.size(), opt);
  AugVec v = AugVec::Zero(ode.size());
  double dense[kAugCapacity];
  int identity[kAugCapacity];
  for (int i = 0; i < kAugCapacity; ++i) identity[i] = i;
  std::size_t k = 0;
  sink(k++, times[0], x, s_out);
  SolverStats st;
  for (std::size_t seg = 0; seg + 1 < bounds.size(); ++seg) {
    const double a = bounds[seg], b = bounds[seg + 1];
    ode.SetSegment(0.5 * (a + b));
    ode.Pack(x, s, v);
    if (seg == 0)
      solver->Initialize(a, v);
    else
      solver->Reset(a, v);
    solver->SetStopTime(b);
    ++st.segments;
    while (solver->current_time() < b) {
      if (solver->DoStep(ode) == rb::StepStatus::kFailed)
        throw SimulationError(
            fmt::format("the sensitivity integration (rosenbrock) could not go on: {}",
                        solver->failure_message()),
            solver->failure() == rb::Failure::kStepBudget ? SimulationError::Reason::kStepBudget
                                                          : SimulationError::Reason::kOther);
      if (solver->stats().steps % 64 == 0) PollInterrupt();
      const double tc = solver->current_time();
      for (; k < times.size() && times[k] <= tc; ++k) {
        if (times[k] == tc) {
          ode.Unpack(solver->current_state().data(), x, s_out);
        } else {
          solver->CalcDenseOutput(times[k], dense, identity);
          ode.Unpack(dense, x, s_out);
        }
        for (int i = 0; i < sys.size(); ++i)
          if (!std::isfinite(x[i]))
            throw SimulationError(fmt::format("t = {:.6g} s: the state is not finite", times[k]));
        sink(k, times[k], x, s_out);
      }
    }
    ode.Unpack(solver->current_state().data(), x, s);
  }
  for (; k < times.size(); ++k) sink(k, times[k], x, s);  // a rounding error past the end
  const rb::Stats& rs = solver->stats();
  st.steps = rs.steps;
  st.rejected = rs.rejected;
  st.decompositions = rs.decompositions;
  st.rhs_evals = ode.evals();
  st.jac_evals = ode.jac_evals();
  return st;
}
}  // namespace

int SensitivityCapacity(const FingerSystem& system, Solver solver) {
  if (solver == Solver::kBdf) return 1 << 20;
  int perm[kStateCapacity];
  return kAugCapacity / integration::CoupledFirst(system, perm) - 1;
}

std::string SensitivitiesUnsupported(const FingerSystem& system) {
  if (system.controlled())
    return "a [controller] (its sampled output depends on the state: the input jumps)";
  RunContext run;
  if (!system.MakeEvents(run).empty())
    return "joint limits or contact (events that change the state or the dynamics at "
           "state-dependent times)";
  return "";
}

SolverStats SimulateSensitivities(const FingerSystem& sys, const State& x0,
                                  std::span<const SensitivityParameter> params,
                                  const SimulationOptions& o, const std::vector<double>& times,
                                  const SensitivitySink& sink) {
  if (const std::string why = SensitivitiesUnsupported(sys); !why.empty())
    throw InputError("forward sensitivities do not cover " + why);
  if (times.empty() || times.front() != 0.0)
    throw InputError("forward sensitivities: the sample times must start at 0");
  if (static_cast<int>(params.size()) > SensitivityCapacity(sys, o.solver))
    throw InputError(fmt::format("forward sensitivities: {} parameters in one run, at most {}",
                                 params.size(), SensitivityCapacity(sys, o.solver)));
  const std::vector<double> bounds = integration::SegmentBounds(sys, times, o.duration);
  for (const SensitivityParameter& p : params) {
    if (integration::SegmentBounds(*p.plus, times, o.duration) != bounds ||
        integration::SegmentBounds(*p.minus, times, o.duration) != bounds)
      throw InputError(
          "forward sensitivities: a parameter moves the input's breakpoints (a time in the input "
          "profile or its delay): use finite differences");
    if (!(p.up >= 0.0 && p.down >= 0.0 && p.span() > 0.0) || !std::isfinite(p.span()))
      throw InputError("forward sensitivities: a parameter's perturbation is not positive");
  }
  return o.solver == Solver::kBdf ? RunCvodes(sys, x0, params, o, times, bounds, sink)
                                  : RunRosenbrock(sys, x0, params, o, times, bounds, sink);
}

}  // namespace tcpfinger
