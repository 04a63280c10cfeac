#include "tcpfinger/integration/stepped_run.hpp"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger {

namespace {

// the config of the steps: every actuator's input a constant (its value set by each step)
Config StepConfig(const Config& config) {
  Config c = config;
  for (ActuatorParams& a : c.actuators) a.input.profile = Profile{};
  return c;
}

}  // namespace

SteppedRun::SteppedRun(const Config& config, std::string context)
    : context_(std::move(context)),
      config_(StepConfig(config)),
      system_(config),
      step_system_(system_),
      x0_(StartState(system_, config)),
      x_(x0_) {}

void SteppedRun::Reset() {
  x_ = x0_;
  t_ = 0.0;
}

const SimulationResult& SteppedRun::Step(std::span<const double> u, double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError(fmt::format("{}: dt = {}: expected a step > 0 s", context_, FormatNumber(dt)));
  const int n = num_actuators();
  if (static_cast<int>(u.size()) != n)
    throw InputError(fmt::format("{}: u: expected {} input value{} (one per actuator), got {}",
                                 context_, n, n == 1 ? "" : "s", u.size()));
  for (int a = 0; a < n; ++a) {
    const auto i = static_cast<std::size_t>(a);
    if (!std::isfinite(u[i]))
      throw InputError(fmt::format(
          "{}: {} = {}: expected a finite input value ({}){}", context_,
          n == 1 ? std::string("u") : fmt::format("u[{}]", a), FormatNumber(u[i]),
          QuantityUnit(system_.actuator(a).quantity),
          n == 1 ? std::string() : fmt::format(" of actuator '{}'", system_.actuator(a).name)));
  }
  // the held inputs, checked as the config's [input] tables (not the whole config again)
  for (std::size_t a = 0; a < u.size(); ++a) config_.actuators[a].input.profile.value = u[a];
  if (auto v = FindInputViolation(config_))
    throw InputError(fmt::format("{}: {}: {}", context_, v->key, v->message));
  // the step's model: the config's with the held inputs (no copy of the config, no check but
  // the inputs')
  step_system_ = FingerSystem(config_);
  stepped_ = true;
  SimulationOptions options = config_.simulation;
  options.duration = dt;
  options.output_dt = dt;
  times_[1] = dt;
  SimulateInto(step_system_, x_, options, times_, {}, result_);
  x_ = result_.x.back();
  t_ += result_.t.back();
  return result_;
}

}  // namespace tcpfinger
