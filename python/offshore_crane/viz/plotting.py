"""Figures: wave spectra, ship motion (the paper's Fig. 4) and run comparisons (Figs. 3, 5-8).

matplotlib is imported when a function is called, so that importing offshore_crane does not
need a display; the CLI selects the Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "plot_spectrum",
    "plot_ship_motion",
    "plot_comparison",
    "plot_landing",
    "PANEL_TITLES",
    "FORCE_TITLES",
]

PANEL_TITLES = (
    "(a) Gantry movement x",
    "(b) Trolley movement y",
    "(c) Rope length l",
    "(d) Lateral sway angle delta",
    "(e) Longitudinal sway angle theta",
)
"""The panels of the paper's Figs. 3 and 5-8."""

FORCE_TITLES = ("(f) Gantry force fx", "(g) Trolley force fy", "(h) Hoist force fl")
"""The force panels drawn beside them (the control each run applied)."""


def pyplot() -> ModuleType:
    """matplotlib.pyplot, imported when something is first drawn (it doubles the import's
    memory and time)."""
    import matplotlib.pyplot as plt

    return plt


def _thin(n: int, limit: int = 6000) -> slice:
    """Every k-th sample so that a line has at most ``limit`` points: a 40 s run at 1 kHz is
    drawn from 4000 points, which no screen or PNG can tell from 40 000."""
    return slice(None, None, max(1, -(-n // limit)))


def plot_spectrum(omega: ArrayLike, density: ArrayLike, label: str = "", ax: Any = None) -> Any:
    """Draws a one-sided wave spectrum S(omega); returns the axes."""
    plt = pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(omega, density, label=label or None)
    ax.set_xlabel("omega (rad/s)")
    ax.set_ylabel("S(omega) (m$^2$ s/rad)")
    ax.grid(True, alpha=0.3)
    if label:
        ax.legend()
    return ax


def plot_ship_motion(t: ArrayLike, motion: ArrayLike, title: str = "", fig: Any = None) -> Any:
    """The paper's Fig. 4: (a) roll and (b) pitch in degrees, (c) heave in metres, against
    time. ``motion`` has the nine columns of ship motion. Returns the figure."""
    plt = pyplot()
    m = np.asarray(motion)
    k = _thin(len(m))
    t, m = np.asarray(t)[k], m[k]
    if fig is None:
        fig = plt.figure(figsize=(7, 6.5))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, column, name, scale, unit in (
        (axes[0], 3, "(a) Roll angle", 180 / np.pi, "deg"),
        (axes[1], 6, "(b) Pitch angle", 180 / np.pi, "deg"),
        (axes[2], 0, "(c) Heave displacement", 1.0, "m"),
    ):
        ax.plot(t, m[:, column] * scale, lw=0.9)
        ax.set_title(name, loc="left", fontsize=10)
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=11)
    # Fixed margins: tight_layout measures every text and costs more than drawing.
    fig.subplots_adjust(left=0.1, right=0.97, top=0.9, bottom=0.08, hspace=0.35)
    return fig


def plot_comparison(
    runs: Sequence[Any],
    labels: Sequence[str],
    title: str = "",
    reference: Any | None = None,
    fig: Any = None,
    marks: Sequence[tuple[float, str]] = (),
) -> Any:
    """The paper's five panels, (a) gantry, (b) trolley, (c) rope length, (d) lateral and
    (e) longitudinal sway, with the runs overlaid, and beside them the three forces each run
    applied ((f) to (h), kN) when every run has ``u``. Each run has ``t`` and ``q`` (and
    optionally the planned ``reference``, drawn dashed once). ``marks`` are (time, name) drawn
    as dotted vertical lines on every panel (an impact). Returns the figure."""
    plt = pyplot()
    forces = all(getattr(run, "u", None) is not None for run in runs) and len(runs) > 0
    rows = 4 if forces else 3
    if fig is None:
        fig = plt.figure(figsize=(11, 10.5 if forces else 8))
    grid = fig.add_gridspec(rows, 2)
    panels = 8 if forces else 5
    axes = [fig.add_subplot(grid[i // 2, i % 2]) for i in range(panels)]
    units = ("m", "m", "m", "rad", "rad", "kN", "kN", "kN")
    for run, label in zip(runs, labels, strict=False):
        k = _thin(len(run.t))
        for i, ax in enumerate(axes[:5]):
            ax.plot(run.t[k], run.q[k, i], lw=1.0, label=label)
        for i, ax in enumerate(axes[5:]):
            ax.plot(run.t[k], np.asarray(run.u)[k, i] / 1e3, lw=1.0, label=label)
    named = set()
    for time, name in marks:
        for ax in axes:
            # One legend entry per kind of mark, however many there are.
            first = ax is axes[0] and name not in named
            ax.axvline(time, color="0.4", ls=":", lw=0.9, label=name if first else None)
        named.add(name)
    if reference is not None:
        k = _thin(len(reference.t))
        for i in range(3):
            axes[i].plot(reference.t[k], reference.position[k, i], "k--", lw=0.8, label="reference")
    for ax, name, unit in zip(axes, (*PANEL_TITLES, *FORCE_TITLES)[:panels], units[:panels], strict=True):
        ax.set_title(name, loc="left", fontsize=10)
        ax.set_ylabel(unit)
        ax.set_xlabel("time (s)")
        ax.grid(True, alpha=0.3)
    handles, names = axes[0].get_legend_handles_labels()
    if forces:
        # Eight panels fill the grid: the legend goes above them, one row of entries.
        fig.legend(handles, names, loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=6, fontsize=9)
    else:
        fig.legend(handles, names, loc="lower right", bbox_to_anchor=(0.95, 0.08), fontsize=9)
    if title:
        fig.suptitle(title, fontsize=11)
    top = 0.9 if forces else 0.91
    fig.subplots_adjust(left=0.085, right=0.98, top=top, bottom=0.06, hspace=0.6, wspace=0.25)
    return fig


def plot_landing(
    runs: Sequence[Any], labels: Sequence[str], clearances: Sequence[Any], title: str = ""
) -> Any:
    """The container's clearance above the landing deck against time, one line per run
    (``clearances``: ``transfer.deck_clearance`` of each), each run's touchdown marked with its
    closing speed, and a held run's re-lift and re-contact. Returns the figure."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for i, (run, label, clearance) in enumerate(zip(runs, labels, clearances, strict=True)):
        k = _thin(len(run.t))
        (line,) = ax.plot(run.t[k], np.asarray(clearance)[k], lw=1.0, label=label)
        report: Any = getattr(run, "landing", None)
        touchdown = None if report is None else report.touchdown
        if report is not None and touchdown is not None:
            ax.plot([touchdown.time], [0.0], "o", color=line.get_color(), ms=5)
            ax.annotate(
                f"{touchdown.closing_speed:.2f} m/s",
                (touchdown.time, 0.0),
                textcoords="offset points",
                xytext=(-40, 8 + 12 * i),  # one above the other when the touchdowns are close
                fontsize=8,
                color=line.get_color(),
            )
            if report.relift_time is not None:
                ax.plot([report.relift_time], [0.0], "^", color=line.get_color(), ms=5)
            if report.recontact is not None:
                ax.plot([report.recontact.time], [0.0], "x", color=line.get_color(), ms=6)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("clearance above the deck (m)")
    ax.set_title(
        "the container's bottom above the landing deck (o touchdown with its closing speed, "
        "^ re-lift, x re-contact)",
        loc="left",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
