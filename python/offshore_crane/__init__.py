"""offshore-crane: simulator and controllers for container cranes on ships.

A 5-DOF crane model on a moving deck (gantry, trolley, rope length, two sway angles; ship
heave, roll and pitch as prescribed inputs), derived from Li, Li, Pham and Hong, "Robust
Control of Offshore Container Cranes", with its physics in a Rust core.

Start with :class:`CraneParams`, :func:`accelerations` and :func:`integrate_forces`; see
``docs/model.md`` for the equations and conventions.
"""

import sys as _sys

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
from .io import files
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
from .studies import reproduce, robustness, tuning
from .studies.tuning import tune
from .trajectory import Move
from .viz import animation, plotting

# The modules' paths before studies/, io/ and viz/ (offshore_crane.tuning, ...) keep working:
# they are the same module objects.
for _module in (files, reproduce, robustness, tuning, animation, plotting):
    _sys.modules[f"{__name__}.{_module.__name__.rpartition('.')[2]}"] = _module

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
