"""The MPC against TP-SMC with drives limited to 60 % of TP-SMC's ideal peak force.

The Fig. 5 experiment (the shipped ``fig5_sea_state_3.toml``: Sea State III from 10 degrees
forward of the starboard beam, the paper's move, 40 s at 1 kHz) in N seas (seeds 1..N). In each
sea TP-SMC runs first on ideal drives; the gantry's and trolley's drives are then limited to 60 %
of its peak |fx| and |fy| there, and both laws run on them, the MPC told those limits
(``force_limit``), once with its preset's held disturbance and once told the sea's peak period
(``wave_period``, Sea State III's 7.5 s), with which it predicts the disturbance. A run places the load if, after the planned arrival, it stays within 0.25 m
RMS of the target in x and y (``docs/robustness.md``). Prints the placements with a 95 % Wilson
interval, the seeds it missed and the medians of the paper's metrics (docs/control.md quotes
runs of 320 and 640 seas). Further arguments are other reference shares (the governor's eta) to
place the MPC with in the same seas::

    python examples/mpc_saturation.py 160
    python examples/mpc_saturation.py 160 0.3 0.4 0.45 0.55 0.6 0.7 0.9
"""

from __future__ import annotations

import math
import sys
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 (tomllib is new in 3.11)
    import tomli as tomllib

import numpy as np

import offshore_crane as oc
from offshore_crane.campaign.statistics import wilson_interval
from offshore_crane.config import SCENARIO_DIR, load_scenario
from offshore_crane.hardware import Drive, Hardware
from offshore_crane.sea import sea_state

SHARE = 0.6
PLACED = 0.25
HOIST_LIMIT = 400e3  # the MPC's hoist limit (the hoist drive is not limited here)
ARRIVAL = 15.0  # the paper's move arrives at 15 s
ROLL = 3  # the roll's column in Scenario.ship_at (heave, its rate and acceleration first)


def placed(r: Any) -> bool:
    m = r.metrics()
    return r.complete and m.rmse_after_arrival_x <= PLACED and m.rmse_after_arrival_y <= PLACED


def main(seas: int, shares: list[float]) -> None:
    path = SCENARIO_DIR / "fig5_sea_state_3.toml"
    ship = tomllib.loads(path.read_text())["ship"]
    wave_period = sea_state(ship["code"]).tp
    base = []
    for seed in range(1, seas + 1):
        run = dict(load_scenario(path, {"ship": {**ship, "seed": seed}}).runs)["TP-SMC"]
        base.append(run.replace(record_every=0))
    ideal = oc.simulate_batch(base)
    runs = []
    limited = []  # each sea's scenario on its limited drives, with those limits
    for s, r in zip(base, ideal, strict=True):
        m = r.metrics()
        limits = (SHARE * m.max_fx, SHARE * m.max_fy, HOIST_LIMIT)
        drives = Hardware(drives=(Drive(force_limit=limits[0]), Drive(force_limit=limits[1]), Drive()))
        limited.append((s.replace(hardware=drives), limits))
        runs += [
            s.replace(hardware=drives),
            s.replace(hardware=drives, controller=oc.MPC(force_limit=limits)),
            s.replace(hardware=drives, controller=oc.MPC(force_limit=limits, wave_period=wave_period)),
        ]
    out = oc.simulate_batch(runs)
    laws = (("TP-SMC", out[0::3]), ("MPC", out[1::3]), ("MPC told the sea's period", out[2::3]))
    for name, results in laws:
        k = sum(placed(r) for r in results)
        lo, hi = wilson_interval(k, seas)
        print(
            f"{name} at {SHARE:.0%} of TP-SMC's peak: places {k} of {seas} seas ({lo:.0%} to {hi:.0%}, 95 % Wilson)"
        )
        missed = [seed for seed, r in enumerate(results, start=1) if not placed(r)]
        print(f"  missed seeds: {missed if len(missed) <= 20 else f'{len(missed)} seeds'}")
    # The two MPCs met the same seas: McNemar's exact test on the seas only one of them places.
    held, told = [placed(r) for r in out[1::3]], [placed(r) for r in out[2::3]]
    only_told = sum(t and not h for h, t in zip(held, told, strict=True))
    only_held = sum(h and not t for h, t in zip(held, told, strict=True))
    n = only_told + only_held
    p = min(1.0, 2 * sum(math.comb(n, i) for i in range(min(only_told, only_held) + 1)) / 2**n) if n else 1.0
    print(
        f"seas only the MPC told the sea's period places: {only_told}, only the held one: {only_held} (McNemar exact p = {p:.3g})"
    )
    # What the roll alone asks of the trolley after arrival, (m_t + m_p) g |sin(roll)| at its
    # largest, over the trolley's limit: above 1 no law can hold the load still on the rail.
    params = oc.CraneParams()
    weight = (params.trolley_mass + params.payload_mass) * params.gravity
    after = np.arange(ARRIVAL, base[0].duration, 0.01)
    demand = []
    for (s, limits), r in zip(limited, out[1::3], strict=True):
        ship = s.ship_at(after)
        roll = np.zeros(1) if ship is None else ship[:, ROLL]
        demand.append((weight * np.abs(np.sin(roll)).max() / limits[1], placed(r)))
    ratio = np.array([d for d, _ in demand])
    hit = np.array([p for _, p in demand])
    print(
        f"roll demand / trolley limit after arrival: median {np.median(ratio[hit]):.2f} in the seas the held MPC "
        f"places, {np.median(ratio[~hit]) if (~hit).any() else float('nan'):.2f} in those it misses; "
        f"above 1 in {int((ratio > 1).sum())} seas, {int((ratio[hit] > 1).sum())} of them placed"
    )
    for seed, (d, p) in enumerate(demand, start=1):
        if not p:
            print(f"  missed seed {seed}: {d:.2f}")
    keys = (
        "rmse_after_arrival_x",
        "rmse_after_arrival_y",
        "residual_lateral_sway",
        "residual_longitudinal_sway",
    )
    for name, results in (
        ("TP-SMC ideal drives", ideal),
        ("MPC limited drives", out[1::3]),
        ("MPC told the sea's period, limited drives", out[2::3]),
    ):
        medians = np.median([[r.metrics().as_dict()[key] for key in keys] for r in results], axis=0)
        print(name, "medians:", ", ".join(f"{key} {v:.4f}" for key, v in zip(keys, medians, strict=True)))
    # Other reference shares (the governor's eta) in the same seas and drives.
    for share in shares:
        paced = [
            s.replace(controller=oc.MPC(force_limit=limits, reference_share=share)) for s, limits in limited
        ]
        k = sum(placed(r) for r in oc.simulate_batch(paced))
        lo, hi = wilson_interval(k, seas)
        print(f"MPC with reference_share {share}: places {k} of {seas} seas ({lo:.0%} to {hi:.0%})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40, [float(a) for a in sys.argv[2:]])
