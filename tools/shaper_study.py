"""Residual sway of the paper's open-loop experiment (Fig. 3) for each shaper and choice of
the rope length that sets its frequency, and of the rope-scheduled shaper on hoisting moves.

Prints the tables of docs/trajectory.md:  python tools/shaper_study.py
The drives follow the reference exactly (integrate_prescribed_motion), no disturbance, and
the residual sway is max(|delta|, |theta|) after the reference has arrived.
"""

from __future__ import annotations

import numpy as np

import offshore_crane as oc

DT = 1e-3
AFTER = 25.0  # seconds simulated after the reference arrives


def residual_sway(move: oc.Move, params: oc.CraneParams = oc.CraneParams()) -> float:
    """max |delta|, |theta| after arrival, rad."""
    plan = move.plan(params.gravity)
    steps = int(np.ceil((plan.end_time + AFTER) / DT))
    t = oc.half_step_times(steps, DT)
    r = plan.sample(t)
    run = oc.integrate_prescribed_motion(params, r.position, r.velocity, r.acceleration, DT)
    return float(np.abs(run.q[run.t > plan.end_time, 3:]).max())


def frequency_table(base: oc.Move) -> list[tuple[str, str, float, float]]:
    """(shaper, frequency_from, residual sway in rad, its ratio to unshaped)."""
    unshaped = residual_sway(base.__class__(**{**base.__dict__, "shaper": "none"}))
    rows = [("none", "-", unshaped, 1.0)]
    for name in ("zv", "zvd", "zvdd", "ei"):
        for source in oc.trajectory.FREQUENCY_CHOICES:
            m = oc.Move(**{**base.__dict__, "shaper": name, "frequency_from": source})
            r = residual_sway(m)
            rows.append((name, source, r, r / unshaped))
    return rows


HOISTING_MOVES = {
    "paper: l 10 -> 8 m": oc.Move(),
    "lowering: l 5 -> 15 m": oc.Move(start=(0, 0, 5), target=(5, 10, 15)),
    "lifting: l 15 -> 5 m": oc.Move(start=(0, 0, 15), target=(5, 10, 5)),
}


def scheduled_table(shape_l: bool) -> list[tuple[str, float, float, float, float, float]]:
    """(move, unshaped, ZVD initial, ZVD target, ZVD mean, scheduled ZVD) residual sway, with
    the fixed ZVD shaping l or not (the scheduled one never does)."""
    rows = []
    for label, move in HOISTING_MOVES.items():
        fixed = {**move.__dict__, "shape_axes": (True, True, shape_l)}
        unshaped = residual_sway(oc.Move(**{**fixed, "shaper": "none"}))
        initial, target, mean = (
            residual_sway(oc.Move(**{**fixed, "shaper": "zvd", "frequency_from": source}))
            for source in oc.trajectory.FREQUENCY_CHOICES
        )
        scheduled = residual_sway(oc.Move(**{**move.__dict__, "shaper": "scheduled-zvd"}))
        rows.append((label, unshaped, initial, target, mean, scheduled))
    return rows


def main() -> None:
    print("## The paper's move (x 0 -> 5 m, y 0 -> 10 m, l 10 -> 8 m, T = 15 s, zeta = 0.02)\n")
    print("| shaper | omega_n from l = | residual sway (rad) | / unshaped |")
    print("| --- | --- | --- | --- |")
    for name, source, r, ratio in frequency_table(oc.Move()):
        print(f"| {name} | {source} | {r:.2e} | {ratio:.4f} |")
    for shape_l in (False, True):
        which = "x, y and l" if shape_l else "x and y"
        print(f"\n## Fixed ZVD shaping {which} against the rope-scheduled ZVD (residual sway, rad)\n")
        print("| move | unshaped | ZVD, initial l | ZVD, target l | ZVD, mean l | scheduled ZVD |")
        print("| --- | --- | --- | --- | --- | --- |")
        for label, *vals in scheduled_table(shape_l):
            print(f"| {label} | " + " | ".join(f"{v:.2e}" for v in vals) + " |")


if __name__ == "__main__":
    main()
