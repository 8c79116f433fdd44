"""The returns a learner has to beat: the zero residual (TP-SMC alone) and a uniformly random
residual, on the default environment (50 ms steps, seas drawn from the default ranges).

    python examples/baseline_returns.py [EPISODES]

Prints, for each policy, the median return with the 5th and 95th percentiles over the episodes
(seeds 0 to EPISODES - 1, the same seas for both policies), the median episode length and how
the episodes ended. docs/learning.md quotes its output.
"""

from __future__ import annotations

import sys

import numpy as np

from offshore_crane.envs import ShipCraneEnv


def returns(policy: str, episodes: int) -> tuple[list[float], list[int], dict[str, int]]:
    env = ShipCraneEnv()
    rng = np.random.default_rng(0)
    totals: list[float] = []
    lengths: list[int] = []
    endings: dict[str, int] = {}
    for seed in range(episodes):
        env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            action = np.zeros(3) if policy == "zero" else rng.uniform(-1.0, 1.0, 3)
            _, reward, terminated, truncated, info = env.step(action)
            total, steps = total + reward, steps + 1
            if terminated or truncated:
                break
        totals.append(total)
        lengths.append(steps)
        endings[info["status"]] = endings.get(info["status"], 0) + 1
    return totals, lengths, endings


def main() -> None:
    episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    for policy in ("zero", "random"):
        totals, lengths, endings = returns(policy, episodes)
        low, median, high = np.percentile(totals, [5, 50, 95])
        print(
            f"{policy:>6} residual: return {median:.2f} (5 % {low:.2f}, 95 % {high:.2f}) over {episodes} episodes, "
            f"{int(np.median(lengths))} steps, ended: {', '.join(f'{n} {s}' for s, n in sorted(endings.items()))}"
        )


if __name__ == "__main__":
    main()
