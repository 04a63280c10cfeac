// Forward sensitivities by SUNDIALS CVODES (integration/sensitivities.hpp): the state and the
// variational equations s_j' = J s_j + df/dp_j in one BDF integration, segment by segment
// between the input breakpoints, sampled at the caller's times by CVODES' interpolants.
#include "tcpfinger/integration/sensitivities.hpp"

#include <cvodes/cvodes.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <memory>

#include "stepper.hpp"
#include "tcpfinger/errors.hpp"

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
        double v = (fp[i] - fm[i]) / p.span;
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

}  // namespace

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
  const int n = sys.size(), ns = static_cast<int>(params.size());
  const std::vector<double> bounds = integration::SegmentBounds(sys, times, o.duration);
  for (const SensitivityParameter& p : params) {
    if (integration::SegmentBounds(*p.plus, times, o.duration) != bounds ||
        integration::SegmentBounds(*p.minus, times, o.duration) != bounds)
      throw InputError(
          "forward sensitivities: a parameter moves the input's breakpoints (a time in the input "
          "profile or its delay): use finite differences");
    if (!(p.span > 0.0) || !std::isfinite(p.span))
      throw InputError("forward sensitivities: a parameter's perturbation is not positive");
  }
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

}  // namespace tcpfinger
