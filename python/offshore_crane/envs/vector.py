"""N crane environments stepped in one call into Rust: a Gymnasium ``VectorEnv``.

Every episode is drawn exactly as :class:`~offshore_crane.envs.ShipCraneEnv` draws it, each
environment ``i`` with its own random generator seeded ``seed + i`` (Gymnasium's convention for
vector environments), and stepped by the same Rust code in parallel threads with the GIL
released (:class:`~offshore_crane._core.EpisodeBatch`). So environment ``i`` gives, bit for bit,
the trajectory a single ``ShipCraneEnv`` reset with ``seed + i`` gives.

Autoreset is Gymnasium's ``NEXT_STEP`` mode: after an episode terminates or is truncated, the
next ``step`` resets that environment (a new episode drawn with its generator), ignores its
action and returns the new episode's first observation with reward 0 and both flags False.
When an episode ends, ``infos["status"]`` (and the mask ``infos["_status"]``) say how:
"arrived", "time_limit" or "diverged" (``infos["message"]`` says why).

Ctrl-C during a step stops the episodes part-way through their period (within about 0.1 s, as
a run stops) and raises ``KeyboardInterrupt``; the environments are then reset with ``reset()``
(every episode of that step is "stopped" and refuses another step).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeGuard

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._core import EpisodeBatch, InvalidInputError
from ..scenario import Scenario
from .episodes import (
    ActionSettings,
    EpisodeRanges,
    ObservationSettings,
    RewardWeights,
    draw_scenario,
    episode,
    real_array,
)
from .ship_crane import checked_observation, checked_settings, spaces

__all__ = ["ShipCraneVectorEnv"]


MAX_ENVS = 1 << 20
"""The most environments one vector environment steps (each keeps a scenario and an episode of
some kilobytes: a million is gigabytes)."""


class ShipCraneVectorEnv(VectorEnv):
    """``num_envs`` crane environments stepped together (see the module documentation).

    Parameters
    ----------
    num_envs : int
        Number of environments (>= 1).
    base, ranges, action, reward, settle_time, control_period, observation
        As for :class:`~offshore_crane.envs.ShipCraneEnv`; the same for every environment.
    threads : int, optional
        Threads to step on (default: every core). More threads than cores or environments
        cannot help and are not started; :attr:`threads_used` says how many are.
    """

    # gymnasium declares metadata an instance attribute with a class default: a ClassVar would not
    # override it (so RUF012 is silenced here, not obeyed).
    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int,
        base: Scenario | None = None,
        ranges: EpisodeRanges | None = None,
        action: ActionSettings | None = None,
        reward: RewardWeights | None = None,
        settle_time: float = 1.0,
        threads: int | None = None,
        render_mode: str | None = None,
        control_period: float | None = None,
        observation: ObservationSettings | None = None,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or not 1 <= num_envs <= MAX_ENVS
        ):
            raise InvalidInputError(
                f"num_envs = {num_envs!r} is not allowed: must be an integer from 1 to {MAX_ENVS}"
            )
        if render_mode is not None:
            raise InvalidInputError(
                f"render_mode = {render_mode!r} is not allowed: the vector environment does not render"
            )
        self.base, self.ranges, self.action, self.reward, self.settle_time = checked_settings(
            base, ranges, action, reward, settle_time, control_period
        )
        self.observation = checked_observation(observation)
        self.num_envs = int(num_envs)
        self.single_action_space, self.single_observation_space = spaces(self.base, self.observation)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        if threads is not None and (
            isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer)) or threads < 1
        ):
            raise InvalidInputError(
                f"threads = {threads!r} is not allowed: must be an integer >= 1 (or None for every core)"
            )
        self.threads = threads
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        # Episodes drawn for an autoreset but not yet stepped (a refused step keeps them).
        self._pending: dict[int, Any] = {}
        self._batch: Any = None
        self.scenarios: list[Scenario] = []

    @property
    def threads_used(self) -> int | None:
        """The threads the environments step on (None before :meth:`reset`)."""
        return None if self._batch is None else int(self._batch.threads)

    def __getstate__(self) -> dict[str, Any]:
        if self._batch is not None:
            raise TypeError(
                "a ShipCraneVectorEnv after reset() cannot be pickled or copied (its episodes live in Rust); "
                "pickle it before reset(), or rebuild it from its arguments"
            )
        return dict(self.__dict__)

    def _draw(self, i: int) -> Any:
        rng = self._rngs[i]
        assert rng is not None, "reset() gives every environment its generator"
        s = draw_scenario(self.base, self.ranges, rng)
        self.scenarios[i] = s
        return episode(s, self.action, self.reward, self.settle_time)

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        def integer(v: Any) -> TypeGuard[int | np.integer[Any]]:
            return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))

        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif integer(seed):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, (list, tuple, np.ndarray)) and all(s is None or integer(s) for s in seed):
            seeds = [None if s is None else int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise InvalidInputError(f"seed has {len(seeds)} entries for {self.num_envs} environments")
        else:
            raise InvalidInputError(
                f"seed = {seed!r} is not allowed: must be an integer, a list of {self.num_envs} integers or Nones, or None"
            )
        # A seed starts environment i's generator afresh; None keeps the one it has (a new one,
        # from the system's entropy, only if it has none yet), as Gymnasium's environments do.
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(s)[0]
        self.scenarios = [None] * self.num_envs  # type: ignore[list-item]
        episodes = [self._draw(i) for i in range(self.num_envs)]
        self._batch = EpisodeBatch(episodes, self.threads)
        self._pending.clear()
        return self.observation.convert(self._batch.observations()), {
            "scenario": np.array([s.name for s in self.scenarios], dtype=object),
            "_scenario": np.ones(self.num_envs, dtype=bool),
        }

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._batch is None:
            raise InvalidInputError("step() before reset(): reset the environment first")
        actions = real_array("actions", actions)
        # The last step's count of ended episodes decides, not a pass over its mask: a call's
        # numpy reductions were most of its fixed cost (benches/README.md, Environments).
        if self._batch.ended:
            # The batch's own mask of the last step's ends: a copy kept here went stale when a
            # KeyboardInterrupt left a step behind, and autoreset episodes Ctrl-C had stopped.
            skip = self._batch.ended_mask()
            for j in np.flatnonzero(skip):
                i = int(j)
                if i not in self._pending:
                    self._pending[i] = self._draw(i)
                self._batch.set(i, self._pending[i])
            obs, rewards, terminated, truncated = self._batch.step(actions, skip)
            self._pending.clear()  # stepped: the autoreset is done (a refused step draws nothing new)
        else:
            obs, rewards, terminated, truncated = self._batch.step(actions)
        infos: dict[str, Any] = {}
        if self._batch.ended:
            ended = terminated | truncated
            status = np.full(self.num_envs, "", dtype=object)
            message = np.full(self.num_envs, "", dtype=object)
            for j in np.flatnonzero(ended):
                status[j], message[j] = self._batch.status(int(j))
            infos = {"status": status, "_status": ended.copy(), "message": message, "_message": ended.copy()}
        return self.observation.convert(obs), rewards, terminated, truncated, infos
