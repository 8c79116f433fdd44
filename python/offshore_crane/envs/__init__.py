"""Gymnasium environments on the Rust core (``pip install offshore-crane[gym]``).

``gymnasium.make("offshore_crane/ShipCrane-v0")`` makes :class:`ShipCraneEnv` and
``gymnasium.make_vec("offshore_crane/ShipCrane-v0", num_envs=N, vectorization_mode="vector_entry_point")``
makes :class:`ShipCraneVectorEnv`. Gymnasium (>= 1.1) has no plugin entry points, so
``import offshore_crane`` registers the environment when Gymnasium is imported, before or
after it, without importing Gymnasium itself (``offshore_crane/_gym_registration.py``).
See ``docs/learning.md``.
"""

from .episodes import (
    OBSERVATION_BOUND,
    ActionSettings,
    EpisodeRanges,
    ObservationSettings,
    RewardWeights,
    default_scenario,
    draw_scenario,
)
from .ship_crane import ShipCraneEnv
from .vector import ShipCraneVectorEnv

__all__ = [
    "ShipCraneEnv",
    "ShipCraneVectorEnv",
    "EpisodeRanges",
    "RewardWeights",
    "ActionSettings",
    "ObservationSettings",
    "OBSERVATION_BOUND",
    "default_scenario",
    "draw_scenario",
    "ENV_ID",
]

ENV_ID = "offshore_crane/ShipCrane-v0"
