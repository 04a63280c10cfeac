#pragma once
/// @file time_grid.hpp
/// The times of a uniform grid, t_k = k dt, as the double nearest to the exact decimal product
/// of k and dt's shortest decimal form (0.35, not 0.35000000000000003): the output samples
/// (integration/simulate.hpp) and a controller's sample times (model/controller.hpp) use it, so
/// the two grids meet exactly where they should.

namespace tcpfinger {

/// k dt, from dt's shortest decimal representation times k in exact integer arithmetic, rounded
/// once. dt must be finite and positive; k >= 0.
double GridTime(long k, double dt);

/// The same grid with dt's decimal form read once: grid(k) == GridTime(k, dt), bit for bit,
/// for the many times of one grid (the output samples of a run).
class TimeGrid {
 public:
  explicit TimeGrid(double dt);
  double operator()(long k) const;

 private:
  unsigned long long mantissa_ = 0;  ///< dt's shortest decimal digits (at most 17)
  int exponent_ = 0;                 ///< dt = mantissa_ x 10^exponent_
};

}  // namespace tcpfinger
