"""guppy-control's allocator, controller, T200 curve, simulator and pool tools from Python.

Frames and units throughout: wrenches are body FLU (Fx, Fy, Fz in N; Tx, Ty, Tz in N m);
thrusts in N, one per motor in the coefficient matrix's column order; poses in the odometry
frame (ENU, m), quaternions (x, y, z, w); twists body FLU (m/s, rad/s); times in s.
"""

from os import PathLike
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
ArrayLike = Union[float, Sequence[float], FloatArray]
Path = Union[str, PathLike]

class Error(Exception):
    """Every error of guppy_control."""
    parameter: Optional[str]
    """The parameter (or argument) at fault, `name[index]` for a list entry."""
    value: Optional[str]
    """The offending value, as the Rust error renders it (floats round-trip)."""
    rule: Optional[str]
    """The rule it breaks."""

class ParamsError(Error):
    """Parameters that break a rule (a length, a range, a sign, a type, a missing one)."""

class ParamsFileError(Error):
    """A params or model file that cannot be read or parsed, or has no entry for the node."""

class AllocationError(Error):
    """An allocation problem that cannot be built."""

class ThrusterError(Error):
    """A T200 curve that cannot be built (supply voltage outside 10 to 20 V)."""

class SimulationError(Error):
    """A simulated vehicle that cannot be built or run."""

class InputError(Error):
    """An argument of the wrong shape or value."""

class Params:
    """Validated chassis controller parameters, read as the node reads them."""
    @staticmethod
    def from_file(path: Path, node_name: str = "control_chassis") -> Params:
        """Reads and validates a ROS 2 params YAML file for node `node_name`."""
    @staticmethod
    def from_dict(parameters: dict[str, Any]) -> Params:
        """Validates a dict as under `ros__parameters` (nested dicts flatten to dotted names)."""
    @staticmethod
    def builtin(name: str) -> Params:
        """A built-in vehicle's shipped parameters: `guppy` or `bluerov2_heavy`."""
    @property
    def warnings(self) -> list[str]:
        """Accepted but suspicious: unknown names, unreachable wrench directions."""
    @property
    def motor_count(self) -> int: ...
    @property
    def supply_voltage(self) -> float:
        """T200 supply voltage (V)."""
    @property
    def dt(self) -> float:
        """Controller period (s)."""
    @property
    def disabled_motors(self) -> list[int]: ...
    @property
    def motor_coefficients(self) -> FloatArray:
        """A, (6, N): column j is the body wrench of 1 N on motor j."""
    @property
    def axis_weight_matrix(self) -> FloatArray:
        """W, (6, 6)."""
    @property
    def thrust_regularization(self) -> float:
        """lambda: the allocator minimises (A x - s)' W (A x - s) + lambda |x|^2 in the bounds."""

class Allocation:
    """One allocation."""
    @property
    def thrust(self) -> FloatArray:
        """(N,) motor thrusts, N."""
    @property
    def achieved(self) -> FloatArray:
        """(6,) the wrench A x the thrusts produce, body FLU."""
    @property
    def residual(self) -> FloatArray:
        """(6,) desired minus achieved wrench, body FLU."""
    @property
    def saturated(self) -> BoolArray:
        """(N,) whether each motor ended on a bound (a disabled motor is not saturated)."""
    @property
    def iterations(self) -> int: ...
    @property
    def status(self) -> str:
        """`optimal`, `max_iterations`, `numerical_error`, `invalid_input` or `idle`."""

class Allocations:
    """n allocations solved in order, one row each."""
    thrust: FloatArray
    """(n, N), N."""
    achieved: FloatArray
    """(n, 6), body FLU."""
    residual: FloatArray
    """(n, 6), body FLU."""
    saturated: BoolArray
    """(n, N)."""
    iterations: npt.NDArray[np.uint32]
    """(n,)."""
    status: list[str]

class Allocator:
    """The exact box-QP thrust allocator of a parameter set, as the controller runs it."""
    def __init__(self, params: Params) -> None: ...
    def solve(self, wrench: Union[Sequence[float], FloatArray]) -> Allocation:
        """Allocates one body-FLU wrench (6,), warm-started from the previous solve."""
    def solve_many(self, wrenches: FloatArray) -> Allocations:
        """Allocates the rows of an (n, 6) float64 array in order (as `guppy alloc`); GIL released."""
    def reset_warm_start(self) -> None: ...
    @property
    def motor_count(self) -> int: ...
    @property
    def lower_bounds(self) -> FloatArray:
        """(N,) N, disabled motors at 0."""
    @property
    def upper_bounds(self) -> FloatArray:
        """(N,) N, disabled motors at 0."""

class T200:
    """The Blue Robotics T200 curve at one supply voltage (pulse = 1500 + 400 x throttle us)."""
    def __init__(self, volts: float) -> None: ...
    def thrust_from_throttle(self, throttle: ArrayLike) -> Any:
        """Thrust (N) at a throttle in [-1, 1]; float in, float out; array in, array out."""
    def throttle_from_thrust(self, thrust: ArrayLike) -> Any:
        """Throttle in [-1, 1] for a thrust (N)."""
    def thrust_from_pwm(self, pulse_us: ArrayLike) -> Any:
        """Thrust (N) at an ESC pulse width (us)."""
    def pwm_from_thrust(self, thrust: ArrayLike) -> Any:
        """ESC pulse width (us) for a thrust (N)."""
    @property
    def supply_voltage(self) -> float: ...
    @property
    def max_forward(self) -> float:
        """N."""
    @property
    def max_reverse(self) -> float:
        """N, negative."""
    @property
    def dead_band_us(self) -> Tuple[float, float]: ...

def pwm_from_throttle(throttle: ArrayLike) -> Any:
    """The board's pulse width (us): 1500 + 400 x throttle, throttle clamped to [-1, 1]."""

class Tick:
    """Every term of one controller tick (wrench terms N and N m, body FLU)."""
    reference: FloatArray
    velocity: FloatArray
    drag: FloatArray
    restoring: FloatArray
    acceleration: FloatArray
    hold: FloatArray
    wrench: FloatArray
    thrust: FloatArray
    throttle: FloatArray
    achieved: FloatArray
    saturated: BoolArray
    locked: BoolArray
    hold_error: FloatArray
    fault: Optional[str]
    active: bool
    status: str

class Controller:
    """The chassis controller of a parameter set."""
    def __init__(self, params: Params) -> None: ...
    def tick(
        self,
        dt: float,
        cmd_vel: Sequence[float],
        position: Sequence[float],
        orientation: Sequence[float],
        twist: Sequence[float],
        enabled: bool = True,
        hold: Optional[Tuple[int, Sequence[float], Sequence[float]]] = None,
    ) -> Tick:
        """One tick of `dt` s: cmd_vel, twist body FLU; position (m), orientation (x, y, z, w)
        in the odometry frame ENU; hold an optional (type 0..3, position, orientation)."""
    @property
    def motor_count(self) -> int: ...

class Simulator:
    """The simulated vehicle, stepped at its physics rate."""
    def __init__(self, vehicle: str = "guppy", model: Optional[Path] = None, seed: Optional[int] = None) -> None: ...
    def set_motor_forces(self, forces: FloatArray) -> None:
        """(N,) commanded force per motor (N); the thrusters follow with their lag."""
    def send_throttles(self, throttles: FloatArray) -> None:
        """(N,) throttle per motor in [-1, 1]."""
    def step(self, steps: int = 1) -> None:
        """Advances `steps` physics steps (GIL released)."""
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def motor_count(self) -> int: ...
    @property
    def state(self) -> FloatArray:
        """(13,) x, y, z (m, ENU), qx, qy, qz, qw, u, v, w (m/s), p, q, r (rad/s) body FLU."""
    @property
    def applied_thrust(self) -> FloatArray:
        """(N,) N, after the thrusters' lag."""

def open_loop(times: FloatArray, forces: FloatArray, vehicle: str = "guppy", model: Optional[Path] = None) -> FloatArray:
    """`guppy sim --open-loop`: forces (n, N) held from each time (s); returns (n, 14) rows
    t, x, y, z, qx, qy, qz, qw, u, v, w, p, q, r."""

def run_scenarios(
    vehicle: str = "guppy",
    model: Optional[Path] = None,
    params: Optional[Params] = None,
    scenarios: Optional[Sequence[str]] = None,
    seed: Optional[int] = None,
) -> dict[str, Any]:
    """The closed-loop scenarios; the metrics dict of `guppy sim --json`. GIL released."""

def robust(
    models: int,
    vehicle: str = "guppy",
    model: Optional[Path] = None,
    params: Optional[Params] = None,
    scenarios: Optional[Sequence[str]] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> dict[str, Any]:
    """The scenarios on `models` perturbed models; the summary of `guppy sim --robust N --json`.
    GIL released."""

def analyze(path: Path, params: Optional[Params] = None, odom_topic: str = "/odometry/filtered") -> dict[str, Any]:
    """A recording's metrics (MCAP); the dict of `guppy analyze --json`. GIL released."""

def identify(
    path: Path,
    params: Params,
    prior: Optional[Path] = None,
    holdout: float = 0.25,
    odom_topic: str = "/odometry/filtered",
) -> dict[str, Any]:
    """The vehicle model fitted to a recording: {"report", "model" (YAML text), "uncertainty"}."""

class Tuning:
    """What `tune` found: the data of `guppy tune`'s output."""

    gains: dict[str, Union[float, list[float]]]
    """Every parameter the search may change, tuned (as written to the file)."""
    start_gains: dict[str, Union[float, list[float]]]
    """The same parameters in the params file the search started from."""
    text: str
    """The params file's text with only the tuned lines rewritten (`guppy tune --out`'s file)."""
    changed: list[Tuple[str, int]]
    """Each rewritten parameter and its line (1-based), in file order."""
    param_set: list[str]
    """The `ros2 param set` line of each rewritten parameter."""
    table: list[dict[str, Any]]
    """Before/after over the seeds, one dict per judged metric: scenario, metric, threshold,
    with_margin (str), before, after (the worst value over the seeds, the metric's unit),
    before_verdict, after_verdict ("ok", "thin" or "FAIL")."""
    set_table: Optional[list[dict[str, Any]]]
    """With the model set: scenario, metric, threshold, worst_before, pass_before, worst_after,
    pass_after (fractions 0 to 1) per judged metric; None with single_model."""
    set_models: Optional[int]
    set_pass: Optional[Tuple[float, float]]
    """Fractions of the set passing every scenario, before and after (0 to 1)."""
    passes: bool
    """Every scenario passes on every seed with the tuned gains (`guppy tune` exits 1 if not)."""
    passed_with_margin: int
    """Seeds on which every metric passes with the margin."""
    seeds: list[int]
    evaluations: int
    """Evaluations the searches made, each start included."""
    runs: int
    """Cases the search ran (each every scenario on one model or seed)."""
    objective: str
    """What one evaluation ran, in words."""
    steps: list[str]
    """Each evaluation's line, as `guppy tune` prints them on stderr."""

def tune(
    params: Path,
    vehicle: str = "guppy",
    model: Optional[Path] = None,
    node_name: str = "control_chassis",
    seeds: int = 3,
    seed: Optional[int] = None,
    budget: Optional[int] = None,
    margin: float = 0.85,
    robust: int = 20,
    single_model: bool = False,
    threads: Optional[int] = None,
) -> Tuning:
    """`guppy tune`'s gain search from params file `params` on the built-in `vehicle` or the
    model file `model` (its set drawn from `MODEL.uncertainty.json` beside it if there is one).
    The keywords are the command's flags: `seeds` 1 to 100, `budget` evaluations (default 60,
    with single_model 200), `margin` in (0, 1], `robust` models 1 to 1000. Nothing is written:
    the tuned file is `Tuning.text`. GIL released (minutes with the defaults)."""
