#pragma once
/// @file interrupt.hpp
/// Stopping a long computation from outside (Ctrl-C in Python): the library's long loops (the
/// integration's steps, the runs of a sweep or sensitivity plan, a fit's simulations) call
/// PollInterrupt now and then; when the check installed with SetInterruptCheck says stop, it
/// throws Interrupted, which unwinds the computation (the runs of a plan, a fit's starts) and
/// comes out of the library call as it is. The command line installs none: a signal ends it.

#include <exception>

namespace tcpfinger {

/// A computation stopped by the interrupt check. Not an Error: no input was bad and no run
/// failed, so nothing records it as a failed run; it always reaches the caller.
class Interrupted : public std::exception {
 public:
  const char* what() const noexcept override { return "interrupted"; }
};

/// The check: true means stop. Called from any thread that runs a computation (a plan's and a
/// fit's worker threads too), often (every few hundred solver steps): it must be thread-safe and
/// cheap, or throttle itself.
using InterruptCheck = bool (*)();

/// Installs the process-wide check (nullptr: none, the default).
void SetInterruptCheck(InterruptCheck check);

/// Throws Interrupted when the installed check says stop; nothing without a check.
void PollInterrupt();

/// True if `e` holds an Interrupted.
bool IsInterrupted(const std::exception_ptr& e);

}  // namespace tcpfinger
