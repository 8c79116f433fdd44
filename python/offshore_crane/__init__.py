"""offshore-crane: simulator and controllers for container cranes on ships.

A 5-DOF crane model on a moving deck (gantry, trolley, rope length, two sway angles; ship
heave, roll and pitch as prescribed inputs), derived from Li, Li, Pham and Hong, "Robust
Control of Offshore Container Cranes", with its physics in a Rust core.

Start with :class:`CraneParams`, :func:`accelerations` and :func:`integrate_forces`; see
``docs/model.md`` for the equations and conventions.
"""

from . import _gym_registration, control, errors, forces, hardware, sea, trajectory
from ._core import (
    CraneParams,
    InvalidInputError,
    SimulationDivergedError,
    Simulator,
    SingularStateError,
    __version__,
)
from .control import ASMC, HSMC, LQI, STSMC, TPPD, TPSMC, OpenLoop
from .errors import MotionFileError, OutputError, ScenarioError
from .integrate import (
    OpenLoopResult,
    Trajectory,
    half_step_times,
    integrate_forces,
    integrate_prescribed_motion,
)
from .model import (
    SHIP_FIELDS,
    accelerations,
    actuated_dynamics,
    bias_forces,
    energy,
    generalized_force,
    linearize,
    mass_matrix,
    payload_position,
    payload_velocity,
    state_space,
)
from .results import Metrics, SimulationResult
from .runs import simulate, simulate_batch
from .scenario import Scenario
from .trajectory import Move
from .tuning import tune

# offshore_crane/ShipCrane-v0 for gymnasium.make, registered when Gymnasium is imported.
_gym_registration.install()

__all__ = [
    "__version__",
    "CraneParams",
    "InvalidInputError",
    "SingularStateError",
    "SimulationDivergedError",
    "ScenarioError",
    "MotionFileError",
    "OutputError",
    "SHIP_FIELDS",
    "accelerations",
    "mass_matrix",
    "bias_forces",
    "actuated_dynamics",
    "energy",
    "payload_position",
    "payload_velocity",
    "linearize",
    "state_space",
    "generalized_force",
    "OpenLoopResult",
    "Trajectory",
    "half_step_times",
    "integrate_forces",
    "integrate_prescribed_motion",
    "control",
    "errors",
    "forces",
    "hardware",
    "sea",
    "trajectory",
    "TPSMC",
    "ASMC",
    "TPPD",
    "STSMC",
    "LQI",
    "HSMC",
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
