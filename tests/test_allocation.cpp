// Nothing allocates in the integration driver's step loop, for any solver: every heap
// allocation of a run (malloc, and so operator new, CVODE's and Eigen's too: this program
// replaces glibc's malloc family with counting wrappers) happens before the first step or per
// segment, so a run of 4x the duration (4x the steps, 4x the samples, the same segments)
// allocates exactly as often as the short one. The Rosenbrock solver's own loop is tested
// alone in test_rosenbrock.cpp.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "tcpfinger/integration/simulate.hpp"
#include "test_support.hpp"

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

long AllocationsOfARun(const Config& c) {
  const FingerSystem sys(c);
  const State x0 = StartState(sys, c);
  const std::vector<double> times = OutputTimes(c.simulation.duration, c.simulation.output_dt);
  alloctest::calls = 0;
  alloctest::counting = true;
  const SimulationResult r = Simulate(sys, x0, c.simulation, times);
  alloctest::counting = false;
  EXPECT_EQ(r.t.size(), times.size());
  return alloctest::calls.load();
}

TEST(Allocation, StepLoopAllocatesNothingForAnySolver) {
  // the counter sees allocations at all
  alloctest::calls = 0;
  alloctest::counting = true;
  void* volatile p = std::malloc(16);
  alloctest::counting = false;
  std::free(p);
  ASSERT_EQ(alloctest::calls.load(), 1);

  // bdf since CVODE has the exact Jacobian: its own difference quotient (cvLsDenseDQJac) cloned an
  // N_Vector header at every Jacobian
  for (Solver s : {Solver::kRk45, Solver::kRk4, Solver::kBdf, Solver::kRosenbrock}) {
    for (bool muscle : {false, true}) {
      SCOPED_TRACE(std::to_string(static_cast<int>(s)) + (muscle ? " thermal" : " force"));
      Config c = testing::ReferenceConfig(0.5);
      c.simulation.solver = s;
      c.simulation.output_dt = 1e-3;
      c.actuators[0].input.profile.kind = ProfileKind::kSine;  // one segment, never at rest
      c.actuators[0].input.profile.offset = 1.0;
      c.actuators[0].input.profile.amplitude = 0.5;
      c.actuators[0].input.profile.frequency = 3.0;
      if (muscle) {
        c.actuators[0].input.quantity = Quantity::kPower;
        c.actuators[0].muscle.model = MuscleKind::kThermal;
      }
      const long short_run = AllocationsOfARun(c);
      c.simulation.duration = 2.0;
      const long long_run = AllocationsOfARun(c);
      EXPECT_EQ(long_run, short_run);
      EXPECT_LT(short_run, 200);  // set-up: CVODE allocates about 100 times, the others 5
      RecordProperty(
          "allocations_" + std::to_string(static_cast<int>(s)) + (muscle ? "_thermal" : "_force"),
          std::to_string(short_run));
    }
  }
}

}  // namespace
}  // namespace tcpfinger
