# Type stubs of the compiled extension (rust/bindings). Checked by mypy.stubtest in the tests.
from typing import Any, Optional, Union, final

import numpy as np
from numpy.typing import ArrayLike

__version__: str

class InvalidInputError(ValueError): ...
class SingularStateError(InvalidInputError): ...
class SimulationDivergedError(RuntimeError): ...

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
        trolley_mass: Optional[float] = None,
        payload_mass: Optional[float] = None,
        height: Optional[float] = None,
        gravity: Optional[float] = None,
    ) -> CraneParams: ...
    def to_dict(self) -> dict[str, float]: ...
    def __getnewargs__(self) -> tuple[float, float, float, float]: ...

def accelerations(
    params: CraneParams,
    q: ArrayLike,
    qd: ArrayLike,
    u: ArrayLike,
    ship: Optional[ArrayLike] = None,
    payload_force: Optional[ArrayLike] = None,
) -> np.ndarray: ...
def mass_matrix(params: CraneParams, q: ArrayLike, ship: Optional[ArrayLike] = None) -> np.ndarray: ...
def bias_forces(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: Optional[ArrayLike] = None
) -> np.ndarray: ...
def actuated_dynamics(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: Optional[ArrayLike] = None
) -> tuple[np.ndarray, np.ndarray]: ...
def energy(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: Optional[ArrayLike] = None
) -> Union[float, np.ndarray]: ...
def payload_position(params: CraneParams, q: ArrayLike, ship: Optional[ArrayLike] = None) -> np.ndarray: ...
def payload_velocity(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: Optional[ArrayLike] = None
) -> np.ndarray: ...
def generalized_force(
    params: CraneParams, q: ArrayLike, force: ArrayLike, ship: Optional[ArrayLike] = None
) -> np.ndarray: ...

_RunOutput = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Optional[dict[str, Any]]]

def integrate_forces(
    params: CraneParams,
    q0: ArrayLike,
    qd0: ArrayLike,
    u: ArrayLike,
    dt: float,
    ship: Optional[ArrayLike] = None,
    payload_force: Optional[ArrayLike] = None,
    t0: float = 0.0,
) -> _RunOutput: ...
def integrate_prescribed_motion(
    params: CraneParams,
    position: ArrayLike,
    velocity: ArrayLike,
    acceleration: ArrayLike,
    dt: float,
    sway0: Optional[ArrayLike] = None,
    sway_rate0: Optional[ArrayLike] = None,
    ship: Optional[ArrayLike] = None,
    payload_force: Optional[ArrayLike] = None,
    t0: float = 0.0,
) -> _RunOutput: ...

def run_closed_loop_job(job: dict[str, Any]) -> tuple[Any, ...]: ...
def run_closed_loop_batch(jobs: list[dict[str, Any]], threads: Optional[int] = None) -> list[tuple[Any, ...]]: ...
def evaluate_controller(
    controller: dict[str, Any],
    model: CraneParams,
    t: float,
    q: ArrayLike,
    qd: ArrayLike,
    reference: ArrayLike,
    ship: Optional[ArrayLike] = None,
    internal: Optional[ArrayLike] = None,
) -> dict[str, np.ndarray]: ...
def controller_presets() -> dict[str, dict[str, Any]]: ...

@final
class Simulator:
    def __new__(
        cls,
        params: CraneParams,
        dt: float,
        steps: int,
        ship: Optional[ArrayLike] = None,
        payload_force: Optional[ArrayLike] = None,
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
