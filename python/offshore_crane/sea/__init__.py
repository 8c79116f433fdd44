"""Sea states, irregular waves, the ship's response and measured ship motion: the
disturbances the crane sees (see ``docs/sea.md``).

Every ship-motion source has ``sample(t) -> (len(t), 9)`` with the columns
``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]``, which ``offshore_crane.Scenario(ship=...)``
takes directly.
"""

from .measured import EXAMPLE_FILE, MeasuredShipMotion, MotionFileError, read_ship_motion_csv
from .spectra import (
    PAPER_SEA_STATE_III,
    PAPER_SEA_STATE_IV,
    WMO_SEA_STATES,
    SeaState,
    jonswap_spectrum,
    pierson_moskowitz_spectrum,
    sea_state,
)
from .two_vessels import (
    LandingPoint,
    MeasuredLandingPoint,
    SecondVessel,
    placement,
    second_vessel_motion,
    vessel_pair,
)
from .vessel import DEFAULT_VESSEL, RAOTable, SecondOrderVessel, ShipMotionRecord, WaveShipMotion, ship_motion
from .waves import WaveComponents, irregular_waves, sea_state_waves

__all__ = [
    "jonswap_spectrum",
    "pierson_moskowitz_spectrum",
    "SeaState",
    "WMO_SEA_STATES",
    "sea_state",
    "PAPER_SEA_STATE_III",
    "PAPER_SEA_STATE_IV",
    "WaveComponents",
    "irregular_waves",
    "sea_state_waves",
    "RAOTable",
    "SecondOrderVessel",
    "DEFAULT_VESSEL",
    "WaveShipMotion",
    "ShipMotionRecord",
    "ship_motion",
    "SecondVessel",
    "LandingPoint",
    "MeasuredLandingPoint",
    "placement",
    "second_vessel_motion",
    "vessel_pair",
    "MeasuredShipMotion",
    "MotionFileError",
    "read_ship_motion_csv",
    "EXAMPLE_FILE",
]
