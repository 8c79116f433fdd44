"""``offshore-crane swing``: a swinging load simulated three ways and checked against theory."""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from .. import __version__
from ..integrate import integrate_forces, integrate_prescribed_motion
from ..model import CraneParams, energy
from .options import bounded, command


def _zero_crossing_period(t: np.ndarray, v: np.ndarray) -> float:
    up = np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]
    crossings = t[up] - v[up] * (t[up + 1] - t[up]) / (v[up + 1] - v[up])
    return float((crossings[-1] - crossings[0]) / (len(crossings) - 1))


def swing(args: argparse.Namespace) -> int:
    """A 20 t container swinging on a 10 m rope, simulated three ways."""
    p = CraneParams()
    l0, sway0, dt, duration = 10.0, args.sway_deg * np.pi / 180.0, 1e-3, args.duration
    steps = round(duration / dt)
    g = p.gravity
    print(
        f"offshore-crane {__version__}: a {p.payload_mass / 1000:.0f} t load on a {l0:.0f} m rope, "
        f"released at {args.sway_deg:g} deg of lateral sway, still water, RK4 at dt = {dt * 1e3:g} ms\n"
    )

    # 1. Crane held still: a spherical pendulum, period 2 pi sqrt(l/g) (plus an amplitude term).
    hold = np.tile([0.0, 0.0, l0], (2 * steps + 1, 1))
    zero = np.zeros_like(hold)
    started = time.perf_counter()
    held = integrate_prescribed_motion(p, hold, zero, zero, dt, sway0=[sway0, 0.0])
    elapsed = time.perf_counter() - started
    small = 2 * np.pi * np.sqrt(l0 / g)
    large = small * (1 + sway0**2 / 16)
    print("gantry, trolley and hoist held:")
    print(
        f"  period {_zero_crossing_period(held.t, held.lateral_sway):.4f} s; small-angle theory "
        f"{small:.4f} s, with the amplitude correction (1 + a^2/16) {large:.4f} s"
    )
    print(
        f"  hoist force {held.u[:, 2].min() / 1e3:.1f} to {held.u[:, 2].max() / 1e3:.1f} kN "
        f"(m_p g = {p.payload_mass * g / 1e3:.1f} kN)"
    )

    # 2. Gantry and trolley free, the hoist pulling with the load's weight. A constant force
    #    is no brake: the sway's centripetal pull makes the rope creep out (second order in
    #    the amplitude), so this runs at a tenth of the amplitude for three periods.
    fl = -p.payload_mass * g
    coupled = 2 * np.pi * np.sqrt(p.trolley_mass * l0 / (g * (p.trolley_mass + p.payload_mass)))
    n_free = round(3 * coupled / dt)
    u = np.tile([0.0, 0.0, fl], (n_free, 1))
    q0 = [0.0, 0.0, l0, sway0 / 10, 0.0]
    free = integrate_forces(p, q0, np.zeros(5), u, dt)
    e = energy(p, free.q, free.qd) - fl * (free.rope_length - l0)
    print(f"gantry and trolley free, hoist force -m_p g, {args.sway_deg / 10:g} deg:")
    print(
        f"  period {_zero_crossing_period(free.t, free.lateral_sway):.4f} s; theory "
        f"2 pi sqrt(m_t l / (g (m_t + m_p))) = {coupled:.4f} s"
    )
    print(
        f"  the gantry swings {np.ptp(free.x) * 1e3:.1f} mm peak to peak against the load; "
        f"the rope creeps out by {(free.rope_length[-1] - l0) * 1e3:.2f} mm"
    )
    print(f"  energy minus the hoist's work drifts by {np.abs(e / e[0] - 1).max():.1e} (relative)")

    # 3. Nothing holds the rope: the load falls while it swings.
    fall = integrate_forces(p, [0.0, 0.0, l0, sway0, 0.0], np.zeros(5), np.zeros((2000, 3)), dt)
    e = np.asarray(energy(p, fall.q, fall.qd))  # one energy per sample
    print("nothing holds the rope (u = 0), 2 s:")
    print(
        f"  rope pays out to {fall.rope_length[-1]:.2f} m (free fall: {l0 + 0.5 * g * 4:.2f} m); "
        f"energy drift {np.abs(e / e[0] - 1).max():.1e}"
    )
    print(
        f"\n{duration:g} s of simulated time with the crane held took {elapsed * 1e3:.1f} ms "
        f"({duration / elapsed:,.0f}x real time)"
    )
    return 0


SUMMARY = "simulate a swinging load three ways and check it against theory"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = (
    (swing.__doc__ or "")
    + """

example:
  offshore-crane swing --sway-deg 5 --duration 30"""
)
"""What ``offshore-crane swing --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``swing`` command."""
    p = command(commands, "swing", swing, SUMMARY, DESCRIPTION)
    p.add_argument(
        "--sway-deg",
        type=bounded(0.1, 60.0, "degrees", magnitude=True),
        default=5.0,
        help="initial lateral sway, degrees: 0.1 to 60 in magnitude (default 5)",
    )
    p.add_argument(
        "--duration",
        type=bounded(15.0, 600.0, "s"),
        default=30.0,
        help="simulated time, s: 15 (two periods, to measure one) to 600 (default 30)",
    )
