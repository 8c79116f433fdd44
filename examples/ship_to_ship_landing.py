"""A container lowered onto a barge alongside, in Sea State III, with and without the hoist
compensating the deck's heave relative to the trolley, on paired seas: the numbers of
docs/transfer.md ("Relative-motion compensation").

    python examples/ship_to_ship_landing.py [--seeds 12]

The shipped scenario ship_to_ship_sea_state_3.toml on the seas of seeds 1..N: the built-in crane
ship and an identical barge 30 m to port, its origin 1.2 m lower; waves from 100 deg; TP-SMC
lowers the box straight down from l = 3 m over the landing point at (5, 10), the move ending
with the box's bottom 0.3 m below the deck's mean level; the compensation starts at 7.5 s,
blended in over 3 s, knowing both hulls' motions exactly (an upper bound). The core watches each
landing inside its run and ends the run at touchdown.
"""

from __future__ import annotations

import argparse

import numpy as np

import offshore_crane as oc
from offshore_crane.config import SCENARIO_DIR, load_document, read_toml
from offshore_crane.landing import Touchdown

SCENARIO = SCENARIO_DIR / "ship_to_ship_sea_state_3.toml"


def landing(seed: int) -> tuple[Touchdown | None, Touchdown | None]:
    """The touchdown without and with compensation in the sea of ``seed``."""
    data = read_toml(SCENARIO, "scenario")
    data["ship"]["seed"] = seed
    runs = dict(load_document(data, str(SCENARIO), SCENARIO.parent, SCENARIO.stem).runs)
    plain, compensated = oc.simulate_batch([runs["TP-SMC"], runs["TP-SMC compensated"]])
    return (
        None if plain.landing is None else plain.landing.touchdown,
        None if compensated.landing is None else compensated.landing.touchdown,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12, help="paired seas, seeds 1..N (default 12)")
    args = parser.parse_args()
    rows = []
    print(f"{'seed':>4}  {'closing m/s':>11} {'compensated':>11}  {'time s':>6} {'compensated':>11}  deck")
    for seed in range(1, args.seeds + 1):
        a, b = landing(seed)
        if a is None or b is None:
            print(f"{seed:>4}  no touchdown ({'plain' if a is None else 'compensated'})")
            continue
        rows.append((a.closing_speed, b.closing_speed))
        deck = "rising" if a.deck_rising else "falling"
        print(
            f"{seed:>4}  {a.closing_speed:11.3f} {b.closing_speed:11.3f}  {a.time:6.2f} {b.time:11.2f}  {deck}"
        )
    plain, compensated = np.array(rows).T
    difference = plain - compensated
    rng = np.random.default_rng(0)
    medians = [np.median(rng.choice(difference, len(difference))) for _ in range(20000)]
    low, high = np.percentile(medians, [2.5, 97.5])
    print(
        f"\nclosing speed, median: {np.median(plain):.2f} m/s without, {np.median(compensated):.2f} m/s with "
        f"({np.median(compensated) / np.median(plain):.2f} of it); lower with compensation on "
        f"{int(np.sum(difference > 0))} of {len(difference)} seas; median paired difference "
        f"{np.median(difference):.2f} m/s (95 % bootstrap interval over the seas {low:.2f} to {high:.2f})"
    )


if __name__ == "__main__":
    main()
