"""How much of relative-motion compensation survives measuring the two vessels: the shipped
ship-to-ship landing (Sea State III, TP-SMC, compensation from 7.5 s) on paired seas, with the
compensation knowing both hulls' motions exactly (the upper bound) and measuring them through a
motion reference unit on each, read at 100 Hz, late by a link's latency, held or extrapolated
by each reading's own rate and acceleration, with and without MRU noise (docs/transfer.md,
"Measuring the two vessels").

    python examples/compensation_sensing.py [--seeds 12]

The noise is an illustration of a marine MRU's (heave 5 cm, its rate 2 cm/s and acceleration
2 cm/s^2; roll and pitch 0.02 deg, their rates 0.05 deg/s and accelerations 0.1 deg/s^2, one
standard deviation), not a datasheet's.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import offshore_crane as oc
from offshore_crane.config import SCENARIO_DIR, load_document, read_toml
from offshore_crane.hardware import SensorChannel
from offshore_crane.landing import MotionSensing

SCENARIO = SCENARIO_DIR / "ship_to_ship_sea_state_3.toml"
DEG = np.pi / 180.0
NOISE = tuple(
    SensorChannel(noise_std=float(v))
    for v in (0.05, 0.02, 0.02, 0.02 * DEG, 0.05 * DEG, 0.1 * DEG, 0.02 * DEG, 0.05 * DEG, 0.1 * DEG)
)
VARIANTS: dict[str, MotionSensing | None] = {
    "exact, continuous (upper bound)": None,
    "100 Hz, 0.1 s late, held": MotionSensing(delay=0.1, period=0.01),
    "100 Hz, 0.1 s late, predicted": MotionSensing(delay=0.1, period=0.01, predict=True),
    "100 Hz, 0.25 s late, held": MotionSensing(delay=0.25, period=0.01),
    "100 Hz, 0.25 s late, predicted": MotionSensing(delay=0.25, period=0.01, predict=True),
    "100 Hz, 0.1 s late, predicted, MRU noise": MotionSensing(
        crane=NOISE, second=NOISE, delay=0.1, period=0.01, predict=True, seed=7
    ),
}


def scenario(seed: int) -> oc.Scenario:
    data = read_toml(SCENARIO, "scenario")
    data["ship"]["seed"] = seed
    return dict(load_document(data, str(SCENARIO), SCENARIO.parent, SCENARIO.stem).runs)["TP-SMC compensated"]


def with_sensing(s: oc.Scenario, sensing: MotionSensing | None, sea: int) -> oc.Scenario:
    """The scenario with the compensation measuring through ``sensing`` (its noise seeded
    apart on each sea)."""
    assert s.transfer is not None and s.transfer.compensation is not None
    if sensing is not None:
        sensing = dataclasses.replace(sensing, seed=sensing.seed + sea)
    compensation = dataclasses.replace(s.transfer.compensation, sensing=sensing)
    return s.replace(transfer=dataclasses.replace(s.transfer, compensation=compensation))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12, help="paired seas, seeds 1..N (default 12)")
    args = parser.parse_args()
    seeds = range(1, args.seeds + 1)
    bases = [scenario(seed) for seed in seeds]
    speeds = {}
    for name, sensing in VARIANTS.items():
        runs = oc.simulate_batch(
            [with_sensing(s, sensing, seed) for s, seed in zip(bases, seeds, strict=True)]
        )
        speeds[name] = np.array(
            [r.landing.touchdown.closing_speed for r in runs if r.landing and r.landing.touchdown]
        )
        assert len(speeds[name]) == len(bases), name
    ideal = speeds["exact, continuous (upper bound)"]
    print(f"closing speed at touchdown, m/s, {len(bases)} paired seas")
    print(f"{'compensation':<44} {'median':>7} {'min':>6} {'max':>6} {'max |v - ideal|':>16}")
    for name, v in speeds.items():
        print(f"{name:<44} {np.median(v):7.3f} {v.min():6.3f} {v.max():6.3f} {np.abs(v - ideal).max():16.3f}")


if __name__ == "__main__":
    main()
