#pragma once
/// @file random.hpp
/// Counter-based pseudo-random numbers: SplitMix64 is the mix behind the sweep's samples
/// (analysis/sweep.hpp) and the controller's sensor noise (model/controller.hpp), so a value
/// depends only on its inputs (seed, index), never on the order or thread it is computed in.

#include <cstdint>

namespace tcpfinger {

/// SplitMix64 (Steele, Lea & Flood 2014): the generator's output for the state x, a bijective
/// 64-bit mix of x + 0x9E3779B97F4A7C15 (state 0 gives 0xE220A8397B1DCDAF).
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A uniform deviate in (0, 1) from the top 53 bits of `bits` (never 0 or 1; the sensor noise's
/// Box-Muller transform needs log(u) finite).
constexpr double UnitInterval(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

}  // namespace tcpfinger
