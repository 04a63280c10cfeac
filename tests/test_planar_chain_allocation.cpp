// No evaluation of a planar chain allocates: every state vector and matrix has a fixed capacity
// of 6 (planar_chain.hpp). This program replaces glibc's malloc family with counting wrappers
// (as test_allocation.cpp does), so Eigen's allocations and operator new are seen too, and calls
// every kinematic and dynamic function for N = 1..6 while counting. Building a chain (it copies
// the user's arrays) may allocate; evaluating it may not.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <random>

#include "chain_support.hpp"
#include "tcpfinger/model/planar_chain.hpp"

// ---- the malloc family, counted (glibc: replacing malloc, with its __libc_ entry points) ----
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace alloctest {
std::atomic<bool> counting{false};
std::atomic<long> calls{0};
inline void Count() {
  if (counting.load(std::memory_order_relaxed)) calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace alloctest

extern "C" {
void* malloc(std::size_t n) {
  alloctest::Count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  alloctest::Count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  alloctest::Count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  alloctest::Count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  alloctest::Count();
  *p = __libc_memalign(a, n);
  return *p ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

namespace tcpfinger {
namespace {

TEST(PlanarChainAllocation, NoEvaluationAllocates) {
  // the counter sees allocations at all
  alloctest::calls = 0;
  alloctest::counting = true;
  void* volatile p = std::malloc(16);
  alloctest::counting = false;
  std::free(p);
  ASSERT_EQ(alloctest::calls.load(), 1);

  std::mt19937 rng(2831);
  for (int n = 1; n <= kMaxChainLinks; ++n) {
    for (ModelKind kind : {ModelKind::kFull, ModelKind::kPaper}) {
      const PlanarChain chain(testing::RandomChainParams(n, rng, kind));
      const ChainVector q = testing::RandomChainVector(rng, n, -1.0, 1.0);
      const ChainVector qd = testing::RandomChainVector(rng, n, -5.0, 5.0);
      const ChainVector tau = testing::RandomChainVector(rng, n, -0.01, 0.01);
      double sink = 0.0;
      alloctest::calls = 0;
      alloctest::counting = true;
      sink += CalcLinkAngles(chain, q).sum();
      sink += CalcJointPositions(chain, q).sum();
      sink += CalcFingertipPosition(chain, q).sum();
      sink += CalcComPositions(chain, q).sum();
      sink += CalcComVelocities(chain, q, qd).sum();
      sink += CalcPointJacobian(chain, q, n - 1, Eigen::Vector2d(0.01, 0.02)).sum();
      sink += CalcComJacobian(chain, q, 0).sum();
      sink += CalcFingertipJacobian(chain, q).sum();
      sink += CalcMassMatrix(chain, q).sum();
      sink += CalcMassMatrixDiagonal(chain, q).sum();
      sink += CalcBiasTorques(chain, q, qd).sum();
      sink += CalcCoriolisTorques(chain, q, qd).sum();
      sink += CalcGravityTorques(chain, q).sum();
      sink += CalcSpringTorques(chain, q).sum();
      sink += CalcDampingTorques(chain, qd).sum();
      sink += CalcInverseDynamics(chain, q, qd, tau).sum();
      sink += CalcKineticEnergy(chain, q, qd);
      sink += CalcPotentialEnergy(chain, q);
      sink += CalcForwardDynamics(chain, q, qd, tau).sum();
      sink += CalcForwardDynamics(chain, kind, q, qd, tau).sum();
      sink += CalcForwardDynamicsCrba(chain, kind, q, qd, tau).sum();
      sink += CalcForwardDynamicsAba(chain, q, qd, tau).sum();
      const ChainForwardDynamicsJacobian j = CalcForwardDynamicsJacobian(chain, kind, q, qd, tau);
      sink += j.d_q.sum() + j.d_qd.sum() + j.d_tau.sum() + j.qdd.sum();
      const ChainForwardDynamicsJacobian ad =
          CalcForwardDynamicsJacobianAutoDiff(chain, kind, q, qd, tau);
      sink += ad.d_q.sum();
      alloctest::counting = false;
      EXPECT_EQ(alloctest::calls.load(), 0) << "n " << n << " kind " << static_cast<int>(kind);
      EXPECT_TRUE(std::isfinite(sink));
    }
  }
}

}  // namespace
}  // namespace tcpfinger
