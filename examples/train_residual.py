"""Training a residual policy on top of TP-SMC with a Gymnasium-compatible library.

    pip install 'offshore-crane[gym]' stable-baselines3
    python examples/train_residual.py

Stable-Baselines3's SAC learns a residual force on 16 single environments (SB3 vectorizes
them itself; each crane in its own sea drawn from the default ranges). Libraries that take a
``gymnasium.vector.VectorEnv`` can use ``gymnasium.make_vec(ENV_ID, num_envs=N,
vectorization_mode="vector_entry_point")``, which steps all N in Rust in one call.
Not run in CI: it downloads torch and trains for minutes; ``tests/test_envs.py`` holds a
dependency-free learner instead.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import offshore_crane  # noqa: F401  (registers offshore_crane/ShipCrane-v0)
from offshore_crane.envs import ENV_ID


def evaluate(policy, episodes: int = 5, seed: int = 1000) -> float:
    """The mean return of ``policy(obs) -> action`` on fresh seas."""
    env = gym.make(ENV_ID)
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            obs, r, terminated, truncated, _ = env.step(policy(obs))
            total += float(r)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def main() -> None:
    from stable_baselines3 import SAC
    from stable_baselines3.common.env_util import make_vec_env

    # SB3 steps a list of environments; each is our single environment (one Rust episode).
    venv = make_vec_env(ENV_ID, n_envs=16, seed=0)
    # One step is 50 ms; the discount's horizon 1 / (1 - gamma) = 125 steps spans the 10 m
    # pendulum's period (6.3 s), the time over which a residual's effect on the sway shows.
    model = SAC("MlpPolicy", venv, verbose=1, learning_starts=10_000, gamma=1.0 - 0.05 / 6.3)
    print("TP-SMC alone:", evaluate(lambda obs: np.zeros(3)))
    model.learn(total_timesteps=200_000)
    print("TP-SMC + learned residual:", evaluate(lambda obs: model.predict(obs, deterministic=True)[0]))


if __name__ == "__main__":
    main()
