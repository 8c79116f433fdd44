"""offshore-crane: simulator and controllers for container cranes on ships.

A 5-DOF crane model on a moving deck (gantry, trolley, rope length, two sway angles; ship
heave, roll and pitch as prescribed inputs), derived from Li, Li, Pham and Hong, "Robust
Control of Offshore Container Cranes", with its physics in a Rust core.

Start with :class:`CraneParams`, :func:`accelerations` and :func:`integrate_forces`; see
``docs/model.md`` for the equations and conventions.
"""

from ._core import (
    CraneParams,
    InvalidInputError,
    SimulationDivergedError,
    SingularStateError,
    __version__,
)
from . import control, forces, hardware, sea, trajectory
from ._core import Simulator
from .control import ASMC, TPPD, TPSMC, OpenLoop
from .integrate import (
    OpenLoopResult,
    Trajectory,
    half_step_times,
    integrate_forces,
    integrate_prescribed_motion,
)
from .results import Metrics, SimulationResult
from .runs import simulate, simulate_batch
from .tuning import tune
from .scenario import Scenario
from .trajectory import Move
from .model import (
    SHIP_FIELDS,
    accelerations,
    actuated_dynamics,
    bias_forces,
    energy,
    generalized_force,
    mass_matrix,
    payload_position,
    payload_velocity,
)



def _register_environments() -> None:
    """Registers ``offshore_crane/ShipCrane-v0`` with Gymnasium, if it is installed (it has
    no plugin entry points; importing it costs about 40 ms)."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        return
    import gymnasium

    if "offshore_crane/ShipCrane-v0" not in gymnasium.registry:
        gymnasium.register(
            id="offshore_crane/ShipCrane-v0",
            entry_point="offshore_crane.envs.ship_crane:ShipCraneEnv",
            vector_entry_point="offshore_crane.envs.vector:ShipCraneVectorEnv",
        )


_register_environments()

__all__ = [
    "__version__",
    "CraneParams",
    "InvalidInputError",
    "SingularStateError",
    "SimulationDivergedError",
    "SHIP_FIELDS",
    "accelerations",
    "mass_matrix",
    "bias_forces",
    "actuated_dynamics",
    "energy",
    "payload_position",
    "payload_velocity",
    "generalized_force",
    "OpenLoopResult",
    "Trajectory",
    "half_step_times",
    "integrate_forces",
    "integrate_prescribed_motion",
    "control",
    "forces",
    "hardware",
    "sea",
    "trajectory",
    "TPSMC",
    "ASMC",
    "TPPD",
    "OpenLoop",
    "Move",
    "Scenario",
    "SimulationResult",
    "Metrics",
    "simulate",
    "simulate_batch",
    "tune",
    "Simulator",
]
