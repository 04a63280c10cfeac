// The interrupt check of long computations (io/interrupt.hpp).
#include "tcpfinger/io/interrupt.hpp"

#include <atomic>

namespace tcpfinger {

namespace {
std::atomic<InterruptCheck> g_check{nullptr};
}  // namespace

void SetInterruptCheck(InterruptCheck check) { g_check.store(check); }

void PollInterrupt() {
  const InterruptCheck check = g_check.load(std::memory_order_relaxed);
  if (check && check()) throw Interrupted();
}

bool IsInterrupted(const std::exception_ptr& e) {
  if (!e) return false;
  try {
    std::rethrow_exception(e);
  } catch (const Interrupted&) {
    return true;
  } catch (...) {
  }
  return false;
}

}  // namespace tcpfinger
