// Cost of one evaluation of a planar chain of N = 1..6 links (planar_chain.hpp): forward
// dynamics by CRBA + LDL^T (the default), by ABA, by CRBA + Eigen's LLT, the paper model, the
// inverse dynamics (RNEA), and the exact Jacobian in closed form and by ceres::Jet. The figures
// of docs/benchmarks.md are ratios to N = 3 of the same benchmark, and for N = 3 to the fused
// three-link closed form (CalcForwardDynamics, CalcForwardDynamicsJacobian of dynamics.hpp) on
// the same finger in the same run (BM_ClosedForm3*, BM_Chain3Reference*).
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <random>
#include <vector>

#include "../src/model/planar_chain_impl.hpp"  // the pieces, for the Eigen LLT variant
#include "chain_support.hpp"
#include "tcpfinger/model/dynamics.hpp"
#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/model/planar_chain.hpp"
#include "tcpfinger/params/names.hpp"

namespace {

using namespace tcpfinger;

struct Inputs {
  std::vector<ChainVector> q, qd, tau;
  explicit Inputs(int n) {
    std::mt19937 rng(1);
    for (int i = 0; i < 64; ++i) {
      q.push_back(testing::RandomChainVector(rng, n, -1.0, 1.0));
      qd.push_back(testing::RandomChainVector(rng, n, -1.0, 1.0));
      tau.push_back(testing::RandomChainVector(rng, n, -1e-3, 1e-3));
    }
  }
};

PlanarChain Chain(int n, ModelKind kind = ModelKind::kFull) {
  std::mt19937 rng(2840);
  return PlanarChain(testing::RandomChainParams(n, rng, kind));
}

// the reference finger (FingerModel's defaults) as a chain of 3 links
PlanarChain ReferenceChain() {
  const FingerParams f;
  PlanarChainParams p;
  for (int i = 0; i < 3; ++i) {
    p.lengths.push_back(f.lengths[i]);
    p.com.push_back(f.com[i]);
    p.masses.push_back(f.masses[i]);
    p.inertias.push_back(f.inertias[i]);
    p.stiffness.push_back(f.stiffness[i]);
    p.damping.push_back(f.damping[i]);
    p.rest_angles.push_back(f.rest_angles[i]);
  }
  p.gravity = f.gravity;
  return PlanarChain(p);
}

void BM_ChainForwardDynamics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsCrba(chain, ModelKind::kFull, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainForwardDynamics)->DenseRange(1, 6);

void BM_ChainForwardDynamicsAba(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CalcForwardDynamicsAba(chain, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainForwardDynamicsAba)->DenseRange(1, 6);

// the same pieces as CalcForwardDynamicsCrba, solved by Eigen's LLT instead of the hand LDL^T
template <int N>
ChainVector EigenLltForward(const PlanarChain& chain, const ChainVector& qv, const ChainVector& qdv,
                            const ChainVector& tauv) {
  const detail::Vn<double, N> q(qv), qd(qdv), tau(tauv);
  const detail::JointTrig<double, N> t(q);
  detail::Composites<double, N> cb;
  detail::CompositeInertias(chain, t, cb);
  detail::Mn<double, N> D;
  detail::Crba(chain, t, cb, D, true);  // Eigen's LLT copies the whole matrix
  detail::Vn<double, N> rhs = detail::Rnea<double, N>(chain, t, &qd, nullptr, true);
  for (int i = 0; i < N; ++i)
    rhs[i] = tau[i] - chain.stiffness()[i] * (q[i] - chain.rest_angles()[i]) -
             chain.damping()[i] * qd[i] - rhs[i];
  return Eigen::LLT<detail::Mn<double, N>, Eigen::Lower>(D).solve(rhs);
}

void BM_ChainForwardDynamicsEigenLlt(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(detail::WithLinks(n, [&](auto links) {
      return EigenLltForward<decltype(links)::value>(chain, in.q[i], in.qd[i], in.tau[i]);
    }));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainForwardDynamicsEigenLlt)->DenseRange(1, 6);

void BM_ChainForwardDynamicsPaper(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n, ModelKind::kPaper);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsCrba(chain, ModelKind::kPaper, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainForwardDynamicsPaper)->DenseRange(1, 6);

void BM_ChainInverseDynamics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CalcInverseDynamics(chain, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainInverseDynamics)->DenseRange(1, 6);

void BM_ChainMassMatrix(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CalcMassMatrix(chain, in.q[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainMassMatrix)->DenseRange(1, 6);

void BM_ChainJacobian(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsJacobian(chain, ModelKind::kFull, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainJacobian)->DenseRange(1, 6);

void BM_ChainJacobianPaper(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n, ModelKind::kPaper);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsJacobian(chain, ModelKind::kPaper, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainJacobianPaper)->DenseRange(1, 6);

void BM_ChainJacobianJet(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PlanarChain chain = Chain(n);
  const Inputs in(n);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsJacobianAutoDiff(chain, ModelKind::kFull, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
}
BENCHMARK(BM_ChainJacobianJet)->DenseRange(1, 6);

// ---- N = 3: the chain against the fused closed form, on the reference finger -------------------

void BM_ClosedForm3(benchmark::State& state) {
  const FingerModel m;
  const Inputs in(3);
  const ModelKind kind = state.range(0) == 1 ? ModelKind::kPaper : ModelKind::kFull;
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d q = in.q[i], qd = in.qd[i], tau = in.tau[i];
    benchmark::DoNotOptimize(CalcForwardDynamics(m, kind, q, qd, tau));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_ClosedForm3)->Arg(0)->Arg(1);

void BM_Chain3Reference(benchmark::State& state) {
  const PlanarChain chain = ReferenceChain();
  const Inputs in(3);
  const ModelKind kind = state.range(0) == 1 ? ModelKind::kPaper : ModelKind::kFull;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CalcForwardDynamics(chain, kind, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_Chain3Reference)->Arg(0)->Arg(1);

void BM_ClosedForm3Jacobian(benchmark::State& state) {
  const FingerModel m;
  const Inputs in(3);
  const ModelKind kind = state.range(0) == 1 ? ModelKind::kPaper : ModelKind::kFull;
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d q = in.q[i], qd = in.qd[i], tau = in.tau[i];
    benchmark::DoNotOptimize(CalcForwardDynamicsJacobian(m, kind, q, qd, tau));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_ClosedForm3Jacobian)->Arg(0)->Arg(1);

void BM_Chain3ReferenceJacobian(benchmark::State& state) {
  const PlanarChain chain = ReferenceChain();
  const Inputs in(3);
  const ModelKind kind = state.range(0) == 1 ? ModelKind::kPaper : ModelKind::kFull;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        CalcForwardDynamicsJacobian(chain, kind, in.q[i], in.qd[i], in.tau[i]));
    i = (i + 1) & 63;
  }
  state.SetLabel(ModelKindName(kind));
}
BENCHMARK(BM_Chain3ReferenceJacobian)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
