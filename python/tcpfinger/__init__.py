"""tcpfinger: simulate, fit and analyse robotic fingers driven by TCP (nylon) artificial muscles.

The Python interface of the tcpfinger C++ library (docs/python.md): the same configs, checks,
numbers and messages as the ``tcpfinger`` command line.

    >>> import tcpfinger
    >>> cfg = tcpfinger.load("examples/power_1.0W.toml")
    >>> cfg.set("finger.stiffness[0]", 0.02)
    >>> res = tcpfinger.simulate(cfg)
    >>> res["q1"].max()
"""

from ._tcpfinger import (
    Config,
    Error,
    FitResult,
    FitWarning,
    InputError,
    NoEffectWarning,
    Result,
    Runs,
    Sensitivity,
    SimulationError,
    SimulationWarning,
    Simulator,
    SolverStats,
    __version__,
    config_paths,
    coriolis_torques,
    dynamics,
    fit,
    inverse_dynamics,
    joint_positions,
    load,
    morris,
    morris_analyze,
    morris_sample,
    mass_matrix,
    parse,
    potential_gradient,
    sensitivity,
    simulate,
    sobol,
    sobol_analyze,
    sobol_sample,
    sweep,
    tendon_torques,
)

__all__ = [
    "Config",
    "Error",
    "FitResult",
    "FitWarning",
    "InputError",
    "NoEffectWarning",
    "Result",
    "Runs",
    "Sensitivity",
    "SimulationError",
    "SimulationWarning",
    "Simulator",
    "SolverStats",
    "__version__",
    "config_paths",
    "coriolis_torques",
    "dynamics",
    "fit",
    "inverse_dynamics",
    "joint_positions",
    "load",
    "morris",
    "morris_analyze",
    "morris_sample",
    "mass_matrix",
    "parse",
    "potential_gradient",
    "sensitivity",
    "simulate",
    "sobol",
    "sobol_analyze",
    "sobol_sample",
    "sweep",
    "tendon_torques",
]


def _config_from_state(state):
    """A Config from Config.__getstate__() (what pickle stores a Config as: a function of this
    package, by name; the extension's own functions cannot be pickled)."""
    from ._tcpfinger import _config_from_state as make

    return make(state)
