#pragma once
// Shared helpers for the planar-chain tests (test_planar_chain.cpp,
// test_planar_chain_mujoco.cpp, test_planar_chain_allocation.cpp) and bench_planar_chain.cpp:
// finger-like random chains of N links with gravity in any in-plane direction, and random
// states.
#include <cmath>
#include <numbers>
#include <random>

#include "tcpfinger/model/planar_chain.hpp"

namespace tcpfinger::testing {

/// A chain of `n` links with finger-like, unequal parameters (lengths 15-50 mm, centres of mass
/// off the middle, 1-8 g, springs, dampers and rest angles of their own) and gravity of
/// 9.81 m/s^2 in a random direction of the plane.
inline PlanarChainParams RandomChainParams(int n, std::mt19937& rng,
                                           ModelKind kind = ModelKind::kFull) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PlanarChainParams p;
  p.model = kind;
  for (int i = 0; i < n; ++i) {
    const double l = 0.015 + 0.035 * u(rng);
    const double m = 0.001 + 0.007 * u(rng);
    p.lengths.push_back(l);
    p.com.push_back((0.3 + 0.4 * u(rng)) * l);
    p.masses.push_back(m);
    p.inertias.push_back(m * l * l / 12.0 * (0.5 + u(rng)));
    p.stiffness.push_back(0.002 + 0.008 * u(rng));
    p.damping.push_back(5e-5 + 3.5e-4 * u(rng));
    p.rest_angles.push_back(-0.5 + u(rng));
  }
  const double dir = 2.0 * std::numbers::pi * u(rng);
  p.gravity = {9.81 * std::cos(dir), 9.81 * std::sin(dir)};
  return p;
}

/// n independent uniform samples from [lo, hi).
inline ChainVector RandomChainVector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  ChainVector v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

}  // namespace tcpfinger::testing
