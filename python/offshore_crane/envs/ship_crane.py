"""``offshore_crane/ShipCrane-v0``: one crane on a ship in an irregular sea, as a Gymnasium
environment. The physics runs in Rust (:class:`~offshore_crane._core.Episode`): one
``step`` is one control period of the base scenario (RK4 steps of ``dt`` under the held force,
the sea generated at every stage). See ``docs/learning.md``.

Observation (float64, or float32 on request: :class:`ObservationSettings`): ``q`` (5), ``qd``
(5), the planned reference's position, velocity and acceleration of ``[x, y, l]`` (9) and, when
the base scenario has a motion reference unit, the ship's ``[z, dz, ddz, phi, dphi, ddphi, psi,
dpsi, ddpsi]`` (9): 19 or 28 values, within finite bounds (:data:`OBSERVATION_BOUND`); on
request the actuated coordinates and rates relative to the reference. One step is one control
period: ``control_period`` (default the base's, 50 ms for the default base: 600 steps an
episode).

Action (float64, in [-1, 1]^3): scaled by :class:`ActionSettings` to newtons, added to the base
controller's force (``mode="residual"``) or the whole force (``mode="force"``). An action
outside the box is refused, not clipped.

Reward: :class:`RewardWeights`. Termination: arrived and settled (the crane within the
scenario's position and sway tolerances of the target, after the planned arrival, for
``settle_time`` s), or diverged (the plant reached a singular state or a non-finite value: the
episode ends with ``info["status"] == "diverged"`` and ``info["message"]``; it never raises).
Truncation: the base scenario's duration. Ctrl-C during a step stops it part-way through the
period (within about 0.1 s) and raises ``KeyboardInterrupt``; ``reset()`` then starts a new
episode (the stopped one refuses another step).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .._checks import real
from .._core import InvalidInputError
from ..control import LAWS, OpenLoop, is_core_controller
from ..runs import describe
from ..scenario import Scenario
from .episodes import (
    FLOAT64,
    ActionSettings,
    EpisodeRanges,
    ObservationSettings,
    RewardWeights,
    check_ranges,
    default_scenario,
    draw_scenario,
    episode,
    real_array,
)

__all__ = ["ShipCraneEnv"]


def checked_settings(
    base: Scenario | None,
    ranges: EpisodeRanges | None,
    action: ActionSettings | None,
    reward: RewardWeights | None,
    settle_time: float,
    control_period: float | None = None,
) -> tuple[Scenario, EpisodeRanges, ActionSettings, RewardWeights, float]:
    base = default_scenario() if base is None else base
    if not isinstance(base, Scenario):
        raise InvalidInputError(f"base = {base!r} is not allowed: must be a Scenario")
    if control_period is not None:
        base = base.replace(control_period=real("control_period", control_period, "s", positive=True))
    ranges = EpisodeRanges() if ranges is None else ranges
    action = ActionSettings() if action is None else action
    reward = RewardWeights() if reward is None else reward
    for name, value, kind in (
        ("ranges", ranges, EpisodeRanges),
        ("action", action, ActionSettings),
        ("reward", reward, RewardWeights),
    ):
        if not isinstance(value, kind):
            raise InvalidInputError(f"{name} = {value!r} is not allowed: must be a {kind.__name__}")
    _check_base(base, action)
    try:
        # The base itself, in still water: a controller that cannot run at the control period
        # is named here, not blamed on the ranges when the first episode is drawn.
        describe(base)
    except InvalidInputError as e:
        period = "control_period" if control_period is not None else "base.control_period"
        raise InvalidInputError(f"base cannot run with {period} = {base.control_period!r} s: {e}") from None
    if real("settle_time", settle_time, "s") < 0:
        raise InvalidInputError(f"settle_time = {settle_time!r} is not allowed: must be >= 0 s")
    check_ranges(base, ranges, action, reward, float(settle_time))
    return base, ranges, action, reward, float(settle_time)


def _check_base(base: Scenario, action: ActionSettings) -> None:
    """What an episode cannot take from its base scenario, refused when the environment is made."""
    c = base.controller
    if action.mode == "residual" and not is_core_controller(c):
        raise InvalidInputError(
            f"base.controller = {c!r} is not allowed with a residual action: the residual is added to one of the "
            f"core's controllers ({', '.join(law.__name__ for law in LAWS.values())}); use "
            "ActionSettings(mode='force') for whole forces"
        )
    if action.mode == "force" and not (is_core_controller(c) or isinstance(c, OpenLoop)):
        raise InvalidInputError(
            f"base.controller = {c!r} is not allowed: with whole forces the base controller is not used; leave it a "
            "core controller (a Python controller cannot run inside an episode)"
        )
    if base.control_mode != "sampled":
        raise InvalidInputError(
            f"base.control_mode = {base.control_mode!r} is not allowed: an environment steps a sampled controller ('sampled')"
        )
    if not base.hardware.ideal:
        raise InvalidInputError(
            "base.hardware is not allowed: an environment runs the ideal crane (sensors, delays, drives and friction "
            "are not supported in episodes)"
        )
    if base.ship is not None:
        raise InvalidInputError(
            "base.ship must be None: every episode draws its own sea from ranges (EpisodeRanges: hs, tp, heading_deg)"
        )
    if base.transfer is not None:
        raise InvalidInputError(
            "base.transfer is not allowed: an episode has no landing on a second vessel (its sea is drawn per "
            "episode; a transfer is a scenario's, run by simulate)"
        )


def checked_observation(observation: ObservationSettings | None) -> ObservationSettings:
    observation = ObservationSettings() if observation is None else observation
    if not isinstance(observation, ObservationSettings):
        raise InvalidInputError(
            f"observation = {observation!r} is not allowed: must be an ObservationSettings"
        )
    return observation


def spaces(base: Scenario, observation: ObservationSettings) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """The action and observation spaces of one environment on ``base``."""
    size = 28 if base.motion_reference_unit else 19
    action = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float64)
    low, high = observation.bounds(size)
    return action, gym.spaces.Box(low, high, dtype=np.dtype(observation.dtype))


def ending_info(status: str, message: str) -> dict[str, Any]:
    return {"status": status, "message": message}


class ShipCraneEnv(gym.Env):
    """The crane environment (see the module documentation).

    Parameters
    ----------
    base : Scenario, optional
        Crane, move, controller, control period, motion reference unit and time limit
        (``duration``); default :func:`~offshore_crane.envs.default_scenario` (TP-SMC, 30 s).
    ranges : EpisodeRanges, optional
        What each reset draws (sea, payload mass, rope lengths).
    action : ActionSettings, optional
        Residual on the base controller (default) or whole forces, and their scale.
    reward : RewardWeights, optional
    settle_time : float
        Seconds in the settling band after arrival that end the episode.
    render_mode : "rgb_array" or None
    control_period : float, optional
        s, one step's length (a whole number of the base's ``dt``); default the base's (50 ms for
        the default base).
    observation : ObservationSettings, optional
        float32 observations, or relative to the reference (default float64, absolute).
    """

    # gymnasium declares metadata an instance attribute with a class default: a ClassVar would not
    # override it (so RUF012 is silenced here, not obeyed).
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 25}  # noqa: RUF012

    def __init__(
        self,
        base: Scenario | None = None,
        ranges: EpisodeRanges | None = None,
        action: ActionSettings | None = None,
        reward: RewardWeights | None = None,
        settle_time: float = 1.0,
        render_mode: str | None = None,
        control_period: float | None = None,
        observation: ObservationSettings | None = None,
    ) -> None:
        self.base, self.ranges, self.action, self.reward, self.settle_time = checked_settings(
            base, ranges, action, reward, settle_time, control_period
        )
        self.observation = checked_observation(observation)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"render_mode = {render_mode!r} is not allowed: must be 'rgb_array' or None"
            )
        self.render_mode = render_mode
        self.action_space, self.observation_space = spaces(self.base, self.observation)
        self.scenario: Scenario | None = None
        self._episode: Any = None
        self._drawing: Any = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.scenario = draw_scenario(self.base, self.ranges, self.np_random)
        self._episode = episode(self.scenario, self.action, self.reward, self.settle_time)
        return self.observation.convert(self._episode.observation()), {"scenario": self.scenario.name}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise InvalidInputError("step() before reset(): reset the environment first")
        if type(action) is not np.ndarray or action.dtype is not FLOAT64:  # else the fast path
            action = real_array("action", action)
        obs, reward, terminated, truncated = self._episode.step(action)
        info = ending_info(self._episode.status, self._episode.message) if terminated or truncated else {}
        return self.observation.convert(obs), reward, terminated, truncated, info

    def __getstate__(self) -> dict[str, Any]:
        if self._episode is not None and self._episode.status == "running":
            raise TypeError(
                "a ShipCraneEnv in the middle of an episode cannot be pickled or copied (its state lives in Rust); "
                "pickle it before reset() or after the episode ends, or rebuild it from its arguments"
            )
        state = dict(self.__dict__)
        state["_episode"], state["_drawing"] = None, None
        return state

    @property
    def episode(self) -> Any:
        """The core's episode (time, q, qd, ship, force, status), None before reset."""
        return self._episode

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self._episode is None or self.scenario is None:
            return None
        from ..viz.animation import CraneDrawing

        if self._drawing is None:
            self._drawing = CraneDrawing(self.scenario)
        self._drawing.scenario = self.scenario
        frame: np.ndarray = self._drawing.rgb(self._episode.time, self._episode.q, self._episode.ship)
        return frame

    def close(self) -> None:
        if self._drawing is not None:
            self._drawing.close()
            self._drawing = None
