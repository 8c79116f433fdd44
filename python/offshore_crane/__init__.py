"""offshore-crane: simulator and controllers for container cranes on ships.

A 5-DOF crane model on a moving deck (gantry, trolley, rope length, two sway angles; ship
heave, roll and pitch as prescribed inputs), derived from Li, Li, Pham and Hong, "Robust
Control of Offshore Container Cranes", with its physics in a Rust core.

Start with :class:`CraneParams`, :func:`accelerations` and :func:`integrate_forces`; see
``docs/model.md`` for the equations and conventions.
"""

import sys as _sys

from . import _gym_registration, control, errors, forces, hardware, integrate, model, sea, trajectory
from ._core import Simulator, StopRequest, __version__
from .control import ASMC, DPF, HSMC, LQI, MPC, STSMC, TPPD, TPSMC, OpenLoop
from .errors import *
from .integrate import *
from .io import files
from .model import *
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
    "MPC",
    "DPF",
    "OpenLoop",
    "Move",
    "Scenario",
    "SimulationResult",
    "Metrics",
    "simulate",
    "simulate_batch",
    "tune",
    "Simulator",
    "StopRequest",
]
# Every exception, the model's functions and the open-loop integrations, as their modules list them.
__all__ += errors.__all__
__all__ += model.__all__
__all__ += integrate.__all__
