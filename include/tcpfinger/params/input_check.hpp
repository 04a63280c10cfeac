#pragma once
/// @file input_check.hpp
/// The check of a config's input tables alone, for a caller that changes only the inputs of a
/// config that ValidateConfig accepted (a stepper's held inputs: integration/stepped_run.hpp).

#include <optional>

#include "tcpfinger/params/config.hpp"

namespace tcpfinger {

/// Checks only the actuators' input tables of `config` ([input], or each [actuator.input]) with
/// FindViolation's keys and messages ("input.value", "actuator[1].input.value"); nullopt if
/// they are valid.
std::optional<Violation> FindInputViolation(const Config& config);

}  // namespace tcpfinger
