#pragma once
/// @file sensitivities.hpp
/// Forward sensitivities of a run: the states x(t) and their derivatives s_j(t) = dx(t)/dp_j
/// with respect to model parameters p_j, by the variational equations
///
///   s_j' = J(t, x) s_j + df/dp_j(t, x),   s_j(0) = dx(0)/dp_j,
///
/// integrated alongside the state, by one of two solvers:
///   rosenbrock (the default): the project's Rodas5P on the state and the sensitivities as one
///     block-structured system (rosenbrock.hpp, "Sensitivity blocks": one LU of W per step
///     serves every parameter), at the method's order for the sensitivities too;
///   bdf: SUNDIALS CVODES (BDF, dense direct solver, staggered corrector).
/// Both keep the sensitivities in the error test. J is the exact state Jacobian
/// (FingerSystem::Jacobian); df/dp_j is a central difference of the right-hand side alone at
/// fixed (t, x) between two systems built with p_j + up and p_j - down (the caller builds them,
/// so any numeric config value can be a parameter), which is exact to about delta^2 (1e-10
/// relative for delta = 1e-5) and needs no whole-run differences. The Rosenbrock method's
/// second derivatives d(J s_j + df/dp_j)/dx are the same difference of J along (s_j, 1).
/// docs/fit.md ("Exact gradients").
///
/// The run is segmented at the input breakpoints as Simulate does (the input is one smooth
/// piece per segment). Supported: every model variant without events and without a controller
/// (SensitivitiesUnsupported says why not otherwise), and only parameters that leave the
/// breakpoints where they are.

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/model/system.hpp"

namespace tcpfinger {

/// One parameter of a sensitivity run.
struct SensitivityParameter {
  const FingerSystem* plus = nullptr;   ///< the system at p_j + up
  const FingerSystem* minus = nullptr;  ///< the system at p_j - down
  double up = 0.0, down = 0.0;          ///< >= 0, up + down > 0, in the parameter's unit
  State s0 = State::Zero();             ///< dx(0)/dp_j
  double span() const { return up + down; }
};

/// The most parameters one run of `solver` takes for `system` (the Rosenbrock form holds the
/// state and its sensitivities in a fixed capacity of 5 x kStateCapacity doubles); more
/// parameters: several runs.
int SensitivityCapacity(const FingerSystem& system, Solver solver);

/// Why forward sensitivities cannot be computed for runs of `system` ("" if they can): events
/// (hard or compliant stops, contact) or a controller make the state or the input jump at
/// state-dependent times, which the variational equations above do not cover.
std::string SensitivitiesUnsupported(const FingerSystem& system);

/// Called at every sample time: k, t_k, x(t_k) and s_j(t_k) for every parameter j.
using SensitivitySink =
    std::function<void(std::size_t k, double t, const State& x, std::span<const State> s)>;

/// Runs `system` from `x0` with the tolerances, step budget and max_step of `options`
/// (options.solver: bdf runs CVODES, any other the Rosenbrock form), sampling x and the
/// sensitivities at `times` (sorted, strictly increasing, times[0] = 0, the last at most
/// options.duration). The sensitivities are in the error test with the same rtol and atol as the
/// state. Throws InputError if SensitivitiesUnsupported, a parameter moves the breakpoints or there
/// are more parameters than SensitivityCapacity, SimulationError as Simulate does.
SolverStats SimulateSensitivities(const FingerSystem& system, const State& x0,
                                  std::span<const SensitivityParameter> parameters,
                                  const SimulationOptions& options,
                                  const std::vector<double>& times, const SensitivitySink& sink);

}  // namespace tcpfinger
