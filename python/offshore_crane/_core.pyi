# Type stubs of the compiled extension (rust/bindings). Checked by mypy.stubtest in the tests.
from typing import Any, final

import numpy as np
from numpy.typing import ArrayLike

__version__: str

__all__ = [
    "__version__",
    "CraneParams",
    "Simulator",
    "InvalidInputError",
    "SingularStateError",
    "SimulationDivergedError",
    "accelerations",
    "mass_matrix",
    "bias_forces",
    "actuated_dynamics",
    "energy",
    "payload_position",
    "payload_velocity",
    "generalized_force",
    "integrate_forces",
    "integrate_prescribed_motion",
    "WaveMotion",
    "ShapedQuintic",
    "RopeScheduledQuintic",
    "ShipRecord",
    "ForcePart",
    "Law",
    "Hardware",
    "Control",
    "Scoring",
    "RunDescription",
    "RunOutput",
    "Episode",
    "EpisodeBatch",
    "MAX_STEPS",
    "run",
    "available_memory",
    "run_batch",
    "StopRequest",
    "check_run",
    "controller_presets",
    "law_presets",
    "controller_schema",
    "fmu_variables",
    "fmu_binary_embedded",
    "fmu_archive",
    "watch_landing",
    "read_motion_units",
    "Landing",
    "portable_exp",
    "portable_log",
    "portable_sin",
    "portable_cos",
    "portable_tanh",
    "portable_pow",
    "solve_symmetric_five_band",
]

class InvalidInputError(ValueError): ...
class SingularStateError(InvalidInputError): ...

class SimulationDivergedError(RuntimeError):
    # Set on each instance the core raises: the last good time and state (q then qd, (10,)),
    # and what was computed up to it (None where the caller keeps it).
    time: float
    state: np.ndarray
    partial: Any

@final
class CraneParams:
    def __new__(
        cls,
        trolley_mass: float = 6000.0,
        payload_mass: float = 20000.0,
        height: float = 10.0,
        gravity: float = 9.81,
    ) -> CraneParams: ...
    @property
    def trolley_mass(self) -> float: ...
    @property
    def payload_mass(self) -> float: ...
    @property
    def height(self) -> float: ...
    @property
    def gravity(self) -> float: ...
    def replace(
        self,
        *,
        trolley_mass: float | None = None,
        payload_mass: float | None = None,
        height: float | None = None,
        gravity: float | None = None,
    ) -> CraneParams: ...
    def to_dict(self) -> dict[str, float]: ...
    def __getnewargs__(self) -> tuple[float, float, float, float]: ...

def accelerations(
    params: CraneParams,
    q: ArrayLike,
    qd: ArrayLike,
    u: ArrayLike,
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
) -> np.ndarray: ...
def mass_matrix(params: CraneParams, q: ArrayLike, ship: ArrayLike | None = None) -> np.ndarray: ...
def bias_forces(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray: ...
def actuated_dynamics(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]: ...
def energy(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> float | np.ndarray: ...
def payload_position(params: CraneParams, q: ArrayLike, ship: ArrayLike | None = None) -> np.ndarray: ...
def payload_velocity(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray: ...
def generalized_force(
    params: CraneParams, q: ArrayLike, force: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray: ...

_RunOutput = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any] | None]

def integrate_forces(
    params: CraneParams,
    q0: ArrayLike,
    qd0: ArrayLike,
    u: ArrayLike,
    dt: float,
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
    t0: float = 0.0,
) -> _RunOutput: ...
def integrate_prescribed_motion(
    params: CraneParams,
    position: ArrayLike,
    velocity: ArrayLike,
    acceleration: ArrayLike,
    dt: float,
    sway0: ArrayLike | None = None,
    sway_rate0: ArrayLike | None = None,
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
    t0: float = 0.0,
) -> _RunOutput: ...

MAX_STEPS: int

@final
class WaveMotion:
    def __new__(cls, frequency: ArrayLike, real: ArrayLike, imag: ArrayLike) -> WaveMotion: ...
    @property
    def components(self) -> int: ...
    @property
    def node_spacing(self) -> float: ...
    def sample(self, t: ArrayLike) -> np.ndarray: ...

@final
class ShipRecord:
    def __new__(cls, times: ArrayLike, samples: ArrayLike) -> ShipRecord: ...
    @property
    def span(self) -> tuple[float, float]: ...
    def sample(self, t: ArrayLike) -> np.ndarray: ...

@final
class ShapedQuintic:
    def __new__(
        cls,
        start: ArrayLike,
        target: ArrayLike,
        duration: float,
        start_time: float,
        amplitudes: ArrayLike,
        times: ArrayLike,
        shaped_axes: tuple[bool, bool, bool],
    ) -> ShapedQuintic: ...
    @property
    def end_time(self) -> float: ...
    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

@final
class RopeScheduledQuintic:
    def __new__(
        cls,
        start: ArrayLike,
        target: ArrayLike,
        duration: float,
        start_time: float,
        gravity: float,
        amplitudes: ArrayLike,
        damping_ratio: float,
        shaped_xy: tuple[bool, bool],
    ) -> RopeScheduledQuintic: ...
    @property
    def end_time(self) -> float: ...
    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

@final
class ForcePart:
    @staticmethod
    def pulse(time: float, duration: float, force: ArrayLike, shape: str) -> ForcePart: ...
    @staticmethod
    def step(time: float, force: ArrayLike) -> ForcePart: ...
    @staticmethod
    def series(times: ArrayLike, forces: ArrayLike) -> ForcePart: ...
    @staticmethod
    def wind(
        frequency: ArrayLike,
        real: ArrayLike,
        imag: ArrayLike,
        mean_speed: float,
        drag_factor: float,
        direction_deg: float,
    ) -> ForcePart: ...
    def sample(self, t: ArrayLike) -> np.ndarray: ...

_Reference = ShapedQuintic | RopeScheduledQuintic | tuple[ArrayLike, ArrayLike, ArrayLike]

@final
class Law:
    def __new__(cls, kind: str, model: CraneParams, **gains: float | list[float]) -> Law: ...
    @property
    def kind(self) -> str: ...
    @property
    def gains(self) -> dict[str, float | list[float]]: ...
    def evaluate(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        reference: ArrayLike,
        ship: ArrayLike | None = None,
        internal: ArrayLike | None = None,
    ) -> dict[str, np.ndarray]: ...
    def sample(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        reference: ArrayLike,
        period: float,
        ship: ArrayLike | None = None,
        internal: ArrayLike | None = None,
    ) -> dict[str, np.ndarray]: ...
    def mpc_problems(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        reference: ArrayLike,
        period: float,
        ship: ArrayLike | None = None,
        internal: ArrayLike | None = None,
    ) -> list[dict[str, Any]]: ...

@final
class Hardware:
    def __new__(
        cls,
        *,
        force_limit: ArrayLike,
        rate_limit: ArrayLike,
        time_constant: ArrayLike,
        inertia: ArrayLike,
        viscous: ArrayLike,
        coulomb: ArrayLike,
        smoothing_speed: float,
        measurement_delay_samples: int,
        actuation_delay_samples: int,
        position_noise_std: ArrayLike,
        position_bias: ArrayLike,
        position_resolution: ArrayLike,
        rate_noise_std: ArrayLike,
        rate_bias: ArrayLike,
        rate_resolution: ArrayLike,
        ship_noise_std: ArrayLike,
        ship_bias: ArrayLike,
        ship_resolution: ArrayLike,
        seed: int,
    ) -> Hardware: ...

@final
class Control:
    def __new__(
        cls,
        law: Law | None,
        *,
        every: int,
        motion_reference_unit: bool = False,
        hardware: Hardware | None = None,
    ) -> Control: ...

@final
class Scoring:
    def __new__(
        cls,
        *,
        target: ArrayLike,
        arrival_time: float,
        move_start_time: float,
        position_tolerance: float = 0.05,
        sway_tolerance: float = 0.01,
    ) -> Scoring: ...

@final
class RunDescription:
    def __new__(
        cls,
        *,
        label: str,
        plant: CraneParams,
        control: Control,
        q0: ArrayLike,
        qd0: ArrayLike,
        dt: float,
        steps: int,
        t0: float,
        reference: _Reference,
        planned: _Reference,
        ship: WaveMotion | ShipRecord | ArrayLike | None = None,
        payload_force: ArrayLike | None = None,
        force_parts: list[ForcePart] = ...,
        record_every: int = 1,
        scoring: Scoring,
        landing: Landing | None = None,
    ) -> RunDescription: ...
    @property
    def label(self) -> str: ...
    @property
    def steps(self) -> int: ...
    @property
    def recorded_rows(self) -> int: ...

@final
class RunOutput:
    @property
    def label(self) -> str: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def reason(self) -> str | None: ...
    @property
    def last_step(self) -> int: ...
    @property
    def last_time(self) -> float: ...
    @property
    def last_q(self) -> np.ndarray: ...
    @property
    def last_qd(self) -> np.ndarray: ...
    @property
    def metrics(self) -> dict[str, float]: ...
    @property
    def t(self) -> np.ndarray: ...
    @property
    def q(self) -> np.ndarray: ...
    @property
    def qd(self) -> np.ndarray: ...
    @property
    def u(self) -> np.ndarray: ...
    @property
    def applied(self) -> np.ndarray: ...
    @property
    def sliding(self) -> np.ndarray: ...
    @property
    def gain(self) -> np.ndarray: ...
    @property
    def touchdown(self) -> dict[str, Any] | None: ...
    @property
    def relift_time(self) -> float | None: ...
    @property
    def recontact(self) -> dict[str, Any] | None: ...
    @property
    def watched_landing(self) -> bool: ...

@final
class Episode:
    def __new__(
        cls,
        description: RunDescription,
        *,
        residual: bool,
        action_scale: ArrayLike,
        reward: ArrayLike,
        settle_time: float,
    ) -> Episode: ...
    def observation(self) -> np.ndarray: ...
    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool]: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def time(self) -> float: ...
    @property
    def q(self) -> np.ndarray: ...
    @property
    def qd(self) -> np.ndarray: ...
    @property
    def ship(self) -> np.ndarray: ...
    @property
    def force(self) -> np.ndarray: ...
    @property
    def control_every(self) -> int: ...
    @property
    def observation_size(self) -> int: ...

@final
class EpisodeBatch:
    def __new__(cls, episodes: list[Episode], threads: int | None = None) -> EpisodeBatch: ...
    def __len__(self) -> int: ...
    @property
    def threads(self) -> int: ...
    def set(self, i: int, episode: Episode) -> None: ...
    def observations(self) -> np.ndarray: ...
    def step(
        self, actions: ArrayLike, skip: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
    @property
    def ended(self) -> int: ...
    def ended_mask(self) -> np.ndarray: ...
    def status(self, i: int) -> tuple[str, str]: ...

def run(description: RunDescription) -> RunOutput: ...
def available_memory() -> int | None: ...
def check_run(*, control: Control, plant: CraneParams, dt: float) -> None: ...
def run_batch(
    descriptions: list[RunDescription], threads: int | None = None, stop: StopRequest | None = None
) -> list[RunOutput]: ...

@final
class StopRequest:
    """A request to stop a call's runs, made from any thread: a call given one stops its runs
    where they are within about a thousand steps of :meth:`set`, as Ctrl-C would, and returns
    their results (stopped) instead of raising. A request stays set: a later call given it
    stops at its first look. It cannot be pickled (it is one process's flag)."""

    def __new__(cls) -> StopRequest: ...
    def set(self) -> None:
        """Asks every call given this request to stop its runs (for good: it is not reset)."""
    def is_set(self) -> bool:
        """Whether :meth:`set` has been called."""

def controller_presets() -> dict[str, dict[str, Any]]: ...
def law_presets() -> dict[str, dict[str, dict[str, Any]]]: ...
def controller_schema() -> dict[str, dict[str, Any]]: ...
def fmu_variables(model: str, law: Law | None = None) -> list[dict[str, Any]]: ...
def fmu_binary_embedded() -> bool: ...
def watch_landing(
    landing: Landing,
    plant: CraneParams,
    t0: float,
    dt: float,
    q: ArrayLike,
    qd: ArrayLike,
    ship: ArrayLike | None = None,
) -> tuple[dict[str, Any] | None, float | None, dict[str, Any] | None]: ...
def read_motion_units(
    crane_channels: ArrayLike, second_channels: ArrayLike, seed: int, crane: ArrayLike, second: ArrayLike
) -> tuple[np.ndarray, np.ndarray]: ...

@final
class Landing:
    def __new__(
        cls,
        *,
        mean: ArrayLike,
        container_height: float,
        deck: WaveMotion | ShipRecord | None = None,
        lever: ArrayLike | None = None,
        on_touchdown: str = "end",
    ) -> Landing: ...
    @property
    def on_touchdown(self) -> str: ...

def fmu_archive(
    model: str,
    *,
    fmi: int,
    starts: list[tuple[str, float]],
    experiment: tuple[float, float, float],
    law: Law | None = None,
    sea: WaveMotion | None = None,
) -> bytes: ...

@final
class Simulator:
    def __new__(
        cls,
        params: CraneParams,
        dt: float,
        steps: int,
        ship: ArrayLike | None = None,
        payload_force: ArrayLike | None = None,
        t0: float = 0.0,
    ) -> Simulator: ...
    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None: ...
    def step(self, u: ArrayLike) -> tuple[float, np.ndarray, np.ndarray]: ...
    @property
    def time(self) -> float: ...
    @property
    def steps_taken(self) -> int: ...
    @property
    def q(self) -> np.ndarray: ...
    @property
    def qd(self) -> np.ndarray: ...

# CPU-independent elementary functions (offshore_crane.portable wraps them).
def portable_exp(x: ArrayLike) -> np.ndarray: ...
def portable_log(x: ArrayLike) -> np.ndarray: ...
def portable_sin(x: ArrayLike) -> np.ndarray: ...
def portable_cos(x: ArrayLike) -> np.ndarray: ...
def portable_tanh(x: ArrayLike) -> np.ndarray: ...
def portable_pow(x: ArrayLike, y: ArrayLike) -> np.ndarray: ...
def solve_symmetric_five_band(ab: ArrayLike, b: ArrayLike) -> np.ndarray: ...
