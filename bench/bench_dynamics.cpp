// Cost of one dynamics evaluation. Baseline in the same run: the separate-term evaluation
// (D, C q', phi, then an Eigen LDLT solve), so the figure for the fused path is also a ratio.
// And the Jacobians: closed form against automatic differentiation (Ceres' Jet, Eigen's
// AutoDiffScalar) of the same fused code, as ratios to one plain evaluation.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "../src/model/forward_dynamics.hpp"  // the fused code as a template (for Eigen's AutoDiff)

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/system.hpp"
#include "tcpfinger/params/names.hpp"
#include "test_support.hpp"

namespace {

using namespace tcpfinger;

struct Inputs {
  std::vector<Eigen::Vector3d> q, qd, tau;
  Inputs() {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 64; ++i) {
      q.emplace_back(u(rng), u(rng), u(rng));
      qd.emplace_back(u(rng), u(rng), u(rng));
      tau.emplace_back(1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng));
    }
  }
};

void BM_ForwardDynamicsFull(benchmark::State& state) {
  const FingerModel m;
  const Inputs in;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamics(m, ModelKind::kFull, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ForwardDynamicsFull);

void BM_ForwardDynamicsPaper(benchmark::State& state) {
  const FingerModel m;
  const Inputs in;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamics(m, ModelKind::kPaper, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ForwardDynamicsPaper);

// baseline: the same equations from the separate term functions
void BM_ForwardDynamicsSeparateTerms(benchmark::State& state) {
  const FingerModel m;
  const Inputs in;
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Matrix3d D = CalcMassMatrix(m, in.q[i]);
    const Eigen::Vector3d rhs = in.tau[i] - CalcCoriolisTorques(m, in.q[i], in.qd[i]) -
                                CalcPotentialGradient(m, in.q[i]) - CalcDampingTorques(m, in.qd[i]);
    benchmark::DoNotOptimize(D.ldlt().solve(rhs).eval());
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ForwardDynamicsSeparateTerms);

// the whole right-hand side of the coupled system (input, muscle, tendon, dynamics, quadratures)
void BM_SystemDerivative(benchmark::State& state) {
  Config c = testing::ReferenceConfig();
  if (state.range(0) == 1) {
    c.actuators[0].input.quantity = Quantity::kPower;
    c.actuators[0].muscle.model = MuscleKind::kThermal;
  }
  const FingerSystem sys(c);
  const Piece piece = sys.SegmentPiece(0.0);
  const Inputs in;
  State x = StartState(sys, c), dx;
  std::size_t i = 0;
  for (auto _ : state) {
    x.segment<3>(0) = in.q[i];
    x.segment<3>(3) = in.qd[i];
    sys.Derivative(0.1, x, piece, dx);
    benchmark::DoNotOptimize(dx);
    i = (i + 1) & 63;
  }
  state.SetLabel(state.range(0) == 1 ? "thermal muscle" : "force input");
}
BENCHMARK(BM_SystemDerivative)->Arg(0)->Arg(1);

// --- Jacobians (step 1 of the stiffness issue): closed form against forward-mode automatic
// differentiation of the fused forward dynamics' own code, on one evaluation; the ratios to
// BM_ForwardDynamicsFull (the plain forward dynamics) are what docs/benchmarks.md reports.

// Arg: 0 = full model, 1 = paper model
ModelKind KindOf(const benchmark::State& state) {
  return state.range(0) == 1 ? ModelKind::kPaper : ModelKind::kFull;
}

void BM_ForwardJacobianClosedForm(benchmark::State& state) {
  const FingerModel m;
  const Inputs in;
  const ModelKind kind = KindOf(state);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CalcForwardDynamicsJacobian(m, kind, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_ForwardJacobianClosedForm)->Arg(0)->Arg(1);

// ceres::Jet<double, 9> through the fused code (the library's CalcForwardDynamicsJacobianAutoDiff)
void BM_ForwardJacobianJet(benchmark::State& state) {
  const FingerModel m;
  const Inputs in;
  const ModelKind kind = KindOf(state);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsJacobianAutoDiff(m, kind, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_ForwardJacobianJet)->Arg(0)->Arg(1);

// Eigen's AutoDiffScalar with a fixed 9-vector of derivatives through the same fused code
void BM_ForwardJacobianEigenAutoDiff(benchmark::State& state) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 9, 1>>;
  const FingerModel m;
  const Inputs in;
  const ModelKind kind = KindOf(state);
  std::size_t i = 0;
  for (auto _ : state) {
    detail::Vec3<AD> q, qd, tau;
    for (int k = 0; k < 3; ++k) {
      q[k] = AD(in.q[i][k], 9, k);
      qd[k] = AD(in.qd[i][k], 9, 3 + k);
      tau[k] = AD(in.tau[i][k], 9, 6 + k);
    }
    const detail::Vec3<AD> qdd = detail::ForwardDynamics<AD>(m, kind, q, qd, tau);
    benchmark::DoNotOptimize(qdd[0].derivatives().data());
    benchmark::DoNotOptimize(qdd[1].derivatives().data());
    benchmark::DoNotOptimize(qdd[2].derivatives().data());
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_ForwardJacobianEigenAutoDiff)->Arg(0)->Arg(1);

// the whole right-hand side's Jacobian df/dx and df/dt (FingerSystem::Jacobian)
void BM_SystemJacobian(benchmark::State& state) {
  Config c = testing::ReferenceConfig();
  if (state.range(0) == 1) {
    c.actuators[0].input.quantity = Quantity::kPower;
    c.actuators[0].muscle.model = MuscleKind::kThermal;
  }
  const FingerSystem sys(c);
  const Piece piece = sys.SegmentPiece(0.0);
  const Inputs in;
  State x = StartState(sys, c), dfdt;
  StateMatrix J;
  std::size_t i = 0;
  for (auto _ : state) {
    x.segment<3>(0) = in.q[i];
    x.segment<3>(3) = in.qd[i];
    sys.Jacobian(0.1, x, piece, J, dfdt);
    benchmark::DoNotOptimize(J.data());
    benchmark::DoNotOptimize(dfdt.data());
    i = (i + 1) & 63;
  }
  state.SetLabel(state.range(0) == 1 ? "thermal muscle" : "force input");
}
BENCHMARK(BM_SystemJacobian)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
