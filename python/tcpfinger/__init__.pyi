"""Type stub of the tcpfinger module (docs/python.md)."""

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = str | os.PathLike[str]
ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
MatFormat = Literal["5", "7.3"]

class Error(Exception):
    """Base of every tcpfinger error."""

class InputError(Error, ValueError):
    """Bad input; the message is the command line's error line without 'error: '."""

class SimulationError(Error, RuntimeError):
    """A run that cannot go on; the message says when and why."""

class NoEffectWarning(UserWarning):
    """A value that cannot change a run of the config."""

class SimulationWarning(RuntimeWarning):
    """The temperature limit crossed or reached, or failed runs of a plan."""

class FitWarning(UserWarning):
    """Not converged, at a bound, not identifiable, strongly correlated, ..."""

class Config:
    """A validated run config (docs/config.md)."""

    def __init__(self, table: Mapping[str, Any], name: str = "<dict>") -> None: ...
    @property
    def source(self) -> str: ...
    @overload
    def set(self, path: str, value: float) -> Config: ...
    @overload
    def set(self, path: Mapping[str, float]) -> Config: ...
    def get(self, path: str) -> float: ...
    def unused(self, path: str) -> str | None: ...
    def set_input(self, *, t: ArrayLike, u: ArrayLike, quantity: str | None = None) -> Config: ...
    model: Literal["full", "paper"]
    solver: Literal["rk45", "rk4", "bdf", "rosenbrock"]
    @property
    def quantity(self) -> str: ...
    def copy(self) -> Config: ...
    def __copy__(self) -> Config: ...
    def __deepcopy__(self, memo: Any) -> Config: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def run_record(self, command: str = "") -> str: ...

def load(path: PathLike) -> Config:
    """Reads and checks a config file."""

def parse(text: str, source: str = "<string>") -> Config:
    """Parses config TOML text."""

def config_paths() -> list[str]:
    """Every numeric config path that Config.set accepts."""

class SolverStats:
    @property
    def steps(self) -> int: ...
    @property
    def rhs_evals(self) -> int: ...
    @property
    def rejected(self) -> int: ...
    @property
    def jac_evals(self) -> int: ...
    @property
    def segments(self) -> int: ...

class Result:
    """The output of simulate(): columns as read-only NumPy arrays under their CSV names."""

    def __getitem__(self, name: str) -> FloatArray: ...
    def __getattr__(self, name: str) -> FloatArray: ...
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[str]: ...
    def keys(self) -> list[str]: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def units(self) -> dict[str, str]: ...
    @property
    def stats(self) -> SolverStats: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def stopped_early(self) -> bool: ...
    @property
    def stop_reason(self) -> str: ...
    @property
    def config(self) -> Config: ...
    @property
    def run_record(self) -> str: ...
    def to_numpy(self) -> FloatArray: ...
    @overload
    def to_csv(self, path: None = None, record: bool = True) -> str: ...
    @overload
    def to_csv(self, path: PathLike, record: bool = True) -> None: ...
    def to_mat(self, path: PathLike, format: MatFormat = "5", record: bool = True) -> None: ...

def simulate(config: Config, times: ArrayLike | None = None) -> Result:
    """Runs the config as `tcpfinger simulate` does."""

def dynamics(config: Config, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> FloatArray:
    """Joint accelerations for joint torques; (3,) or (N, 3) arguments."""

def inverse_dynamics(config: Config, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> FloatArray:
    """Joint torques of the full model for accelerations ddq."""

def mass_matrix(config: Config, q: ArrayLike) -> FloatArray:
    """D(q): (3, 3), or (N, 3, 3) for q of shape (N, 3)."""

def coriolis_torques(config: Config, q: ArrayLike, dq: ArrayLike) -> FloatArray:
    """C(q, q') q'."""

def potential_gradient(config: Config, q: ArrayLike) -> FloatArray:
    """Gravity + spring torques phi(q)."""

def tendon_torques(config: Config, force: float) -> FloatArray:
    """F e [alpha, beta, gamma]."""

def joint_positions(config: Config, q: ArrayLike) -> FloatArray:
    """MCP, PIP, DIP and fingertip positions, shape (4, 2)."""

class Simulator:
    """Steps a run with an input computed outside (a controller in Python)."""

    def __init__(self, config: Config) -> None: ...
    def step(
        self, u: float | Sequence[float] | FloatArray | Mapping[str, float], dt: float
    ) -> dict[str, float]: ...
    def reset(self) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def q(self) -> FloatArray: ...
    @property
    def dq(self) -> FloatArray: ...
    @property
    def state(self) -> FloatArray: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def actuators(self) -> list[str]: ...
    @property
    def config(self) -> Config: ...

class Runs:
    """The table of runs of a sweep or sensitivity plan."""

    def __getitem__(self, name: str) -> Any: ...
    def __len__(self) -> int: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def kind(self) -> str: ...
    @property
    def metadata(self) -> str: ...
    @property
    def total_runs(self) -> int: ...
    @property
    def shard(self) -> str: ...
    @property
    def parameter_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def parameters(self) -> dict[str, FloatArray]: ...
    @property
    def outputs(self) -> dict[str, FloatArray]: ...
    @property
    def status(self) -> list[str]: ...
    @property
    def messages(self) -> list[str]: ...
    def to_csv(self, path: PathLike | None = None) -> str: ...
    def to_mat(self, path: PathLike, format: MatFormat = "5") -> None: ...

def sweep(
    config: Config,
    sweep: Mapping[str, Any] | None = None,
    *,
    seed: int | None = None,
    threads: int | None = None,
    shard: str | None = None,
) -> Runs:
    """Runs a [sweep] as `tcpfinger sweep` does, on the C++ threads."""

class Sensitivity:
    """Ranked one-at-a-time sensitivities."""

    def __len__(self) -> int: ...
    @property
    def percent(self) -> float: ...
    @property
    def runs(self) -> Runs: ...
    @property
    def output(self) -> list[str]: ...
    @property
    def parameter(self) -> list[str]: ...
    @property
    def rank(self) -> npt.NDArray[np.int64]: ...
    @property
    def nominal(self) -> FloatArray: ...
    @property
    def y_nominal(self) -> FloatArray: ...
    @property
    def y_minus(self) -> FloatArray: ...
    @property
    def y_plus(self) -> FloatArray: ...
    @property
    def dy_dp(self) -> FloatArray: ...
    @property
    def sensitivity(self) -> FloatArray: ...
    def records(self) -> list[dict[str, Any]]: ...
    def to_csv(self, path: PathLike | None = None) -> str: ...
    def to_json(self, path: PathLike | None = None) -> str: ...
    def to_mat(self, path: PathLike, format: MatFormat = "5") -> None: ...

def sensitivity(
    config: Config, sensitivity: Mapping[str, Any] | None = None, *, threads: int | None = None
) -> Sensitivity:
    """Runs a [sensitivity] table as `tcpfinger sensitivity` does."""

class FitResult:
    """The result of fit() (docs/fit.md)."""

    @property
    def names(self) -> list[str]: ...
    @property
    def values(self) -> FloatArray: ...
    @property
    def params(self) -> dict[str, float]: ...
    @property
    def start(self) -> FloatArray: ...
    @property
    def standard_errors(self) -> FloatArray: ...
    @property
    def lower(self) -> FloatArray: ...
    @property
    def upper(self) -> FloatArray: ...
    @property
    def covariance(self) -> FloatArray: ...
    @property
    def correlation(self) -> FloatArray: ...
    @property
    def confidence(self) -> float: ...
    @property
    def quantile(self) -> float: ...
    @property
    def dof(self) -> int: ...
    @property
    def num_residuals(self) -> int: ...
    @property
    def initial_cost(self) -> float: ...
    @property
    def final_cost(self) -> float: ...
    @property
    def residual_variance(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def termination(self) -> str: ...
    @property
    def converged(self) -> bool: ...
    @property
    def condition_number(self) -> float: ...
    @property
    def at_bound(self) -> list[bool]: ...
    @property
    def identifiable(self) -> list[bool]: ...
    @property
    def start_sensitivity(self) -> FloatArray: ...
    @property
    def best_start(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def simulations(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def experiments(self) -> list[dict[str, Any]]: ...
    @property
    def fitted(self) -> Config: ...
    def fitted_toml(self) -> str: ...
    def report_json(self) -> str: ...
    def residuals_csv(self) -> str: ...
    def summary(self) -> str: ...
    def write(
        self,
        *,
        output: PathLike | None = None,
        report: PathLike | None = None,
        residuals: PathLike | None = None,
        mat_format: MatFormat = "5",
    ) -> None: ...

def fit(
    config: Config,
    fit: Mapping[str, Any] | None = None,
    *,
    starts: int | None = None,
    threads: int | None = None,
    callback: Callable[[dict[str, Any]], None] | None = None,
) -> FitResult:
    """Fits config parameters to measured experiments as `tcpfinger fit` does."""

Bounds = Sequence[tuple[float, float]] | Mapping[str, tuple[float, float]]

def sobol(
    func: Callable[[FloatArray], Any],
    bounds: Bounds,
    samples: int,
    *,
    seed: int = 0,
    second_order: bool = False,
    bootstrap: int = 1000,
    names: Sequence[str] | None = None,
    vectorized: bool = False,
) -> dict[str, Any]:
    """Sobol indices (S1, ST, S2) of func over bounds with 95 % bootstrap intervals."""

def sobol_sample(
    bounds: Bounds, samples: int, *, seed: int = 0, second_order: bool = False
) -> FloatArray:
    """The points sobol() evaluates."""

def sobol_analyze(
    bounds: Bounds,
    samples: int,
    values: npt.ArrayLike,
    *,
    seed: int = 0,
    second_order: bool = False,
    bootstrap: int = 1000,
    names: Sequence[str] | None = None,
) -> dict[str, Any]:
    """sobol()'s indices from values at sobol_sample()'s points."""

def morris(
    func: Callable[[FloatArray], Any],
    bounds: Bounds,
    trajectories: int,
    *,
    levels: int = 4,
    seed: int = 0,
    bootstrap: int = 1000,
    names: Sequence[str] | None = None,
    vectorized: bool = False,
) -> dict[str, Any]:
    """Morris's mu, mu*, sigma of func over bounds with 95 % bootstrap intervals."""

def morris_sample(
    bounds: Bounds, trajectories: int, *, levels: int = 4, seed: int = 0
) -> FloatArray:
    """The points morris() evaluates."""

def morris_analyze(
    bounds: Bounds,
    trajectories: int,
    values: npt.ArrayLike,
    *,
    levels: int = 4,
    seed: int = 0,
    bootstrap: int = 1000,
    names: Sequence[str] | None = None,
) -> dict[str, Any]:
    """morris()'s indices from values at morris_sample()'s points."""
