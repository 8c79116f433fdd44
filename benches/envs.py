"""The Gymnasium environments' speed, measured from Python in one process.

    python benches/envs.py

1. One step of a single environment (the default episode: TP-SMC residual, a 200-component
   sea generated in the loop, 1 ms control period = one RK4 step): through ``ShipCraneEnv.step``
   (what a learning library calls, info dict included), through ``gymnasium.make``'s wrappers,
   and the core's ``Episode.step`` alone.
2. The vector environment, 1 ms period: environment steps per second, N = 256 on 1 and 2
   threads, N = 64 and 16 on 2 (actions all zero; 400 calls stay within the 30 s episodes, so no
   autoreset is timed).
3. ``Simulator.step`` (one RK4 step of the plant under a held force, a Python controller's path).
4. The baseline in the same process: the same episode's scenario run whole in Rust
   (``simulate``, metrics only), per step.

Times are the best of a few repetitions.
"""

from __future__ import annotations

import numpy as np

import offshore_crane as oc
from offshore_crane.envs import ENV_ID, ShipCraneEnv, ShipCraneVectorEnv
from runs import best  # benches/runs.py: the best of a few repetitions


def per_step(step, n=20000, reset=None):
    def run():
        for _ in range(n):
            step()

    if reset is not None:
        reset()
    return best(run) / n


def main() -> None:
    import gymnasium as gym

    a = np.zeros(3)
    env = ShipCraneEnv(control_period=1e-3)
    env.reset(seed=0)
    # 5000 steps per repetition (5 repetitions stay within one 30 s episode): reset before each.
    single = per_step(lambda: env.step(a), reset=lambda: env.reset(seed=0), n=5000)
    core = per_step(lambda: env.episode.step(a), reset=lambda: env.reset(seed=0), n=5000)
    wrapped_env = gym.make(ENV_ID, control_period=1e-3)
    wrapped_env.reset(seed=0)
    wrapped = per_step(lambda: wrapped_env.step(a), reset=lambda: wrapped_env.reset(seed=0), n=5000)

    scenario = env.scenario
    assert scenario is not None  # drawn by the reset above
    loop = best(lambda: oc.simulate(scenario), repeat=3) / scenario.steps
    print("1. one environment step (Sea State drawn by the default ranges, TP-SMC residual, 1 ms):")
    print(
        f"   ShipCraneEnv.step            {single * 1e6:6.2f} us  ({single / loop:.1f}x the Rust loop's step)"
    )
    print(f"   through gymnasium.make       {wrapped * 1e6:6.2f} us")
    print(f"   Episode.step (the core)      {core * 1e6:6.2f} us")
    print(f"   baseline: simulate(), a step {loop * 1e6:6.2f} us")

    print("2. the vector environment, 1 ms control period:")
    for n, threads in ((256, 1), (256, 2), (64, 2), (16, 2)):
        venv = ShipCraneVectorEnv(n, threads=threads, control_period=1e-3)
        venv.reset(seed=0)
        actions = np.zeros((n, 3))
        calls = 400
        t = best(lambda: [venv.step(actions) for _ in range(calls)], repeat=3)  # noqa: B023 (called at once)
        print(
            f"   N = {n:3d}, {threads} thread(s): {n * calls / t / 1e6:5.2f} million steps/s "
            f"({t / calls * 1e6:.1f} us a call)"
        )

    params = oc.CraneParams()
    sim = oc.Simulator(params, 1e-3, 200_000)
    sim.reset(np.array([0.0, 0.0, 10.0, 0.0, 0.0]), np.zeros(5))
    u = np.array([0.0, 0.0, -params.payload_mass * params.gravity])
    t = best(lambda: [sim.step(u) for _ in range(20000)], repeat=3) / 20000
    print(f"3. Simulator.step: {t * 1e6:.2f} us")


if __name__ == "__main__":
    main()
