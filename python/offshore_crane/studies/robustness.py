"""What real hardware does to each controller: the paper's future work, measured.

The Fig. 5 experiment (TP-SMC, ASMC and TP-PD in Sea State III, the shipped
``fig5_sea_state_3.toml``, and the MPC on TP-SMC's run) over several sea realizations, with one
addition at a time:

* a measurement delay of 0 to 300 ms (the sensors' reading reaches the controller late);
* Gaussian noise of 0 to 0.01 rad on both sway angles (the inclinometer or camera);
* a force limit on the gantry and trolley drives from 100 % down to 30 % of the peak force the
  ideal run of the same controller and sea used (the hoist keeps its full force: below the
  load's weight it cannot hold it, which says nothing about control); the MPC is told the
  limits, as a law that plans within its drives is.

A run *completes* if it runs to the end without diverging, and *places* the load if, after the
shaped reference arrives, the load is within 0.25 m RMS of the target in x and y
(``rmse_after_arrival_x``, ``_y``). For each controller and level: the shares of seas that
complete and that place, and the median and 5-95 % of RMSE x, y, the residual sway and the peak
commanded forces. The largest delay or noise, and the smallest force limit, at which every sea
completes (or places) is each controller's margin.

    offshore-crane robustness --out robustness --seeds 8

writes ``robustness.csv`` (one row per run), ``robustness_summary.csv`` and the figures;
``docs/robustness.md`` has the results and what they mean.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..config import SCENARIO_DIR, load_scenario
from ..control import MPC
from ..hardware import Drive, Hardware, Sensors
from ..io.files import save_figure, write_csv
from ..runs import simulate_batch
from ..scenario import Scenario

__all__ = ["DELAYS", "NOISE", "SATURATION", "PLACED", "study", "summarize", "margins", "plot"]

DELAYS = (0.0, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3)
"""Measurement delays, s (whole controller samples at 1 kHz)."""
NOISE = (0.0, 0.001, 0.002, 0.005, 0.0075, 0.01)
"""Sway-sensor noise, std in rad on delta and theta."""
SATURATION = (1.0, 0.9, 0.75, 0.6, 0.45, 0.3)
"""Gantry and trolley force limits, as a share of the ideal run's peak |fx|, |fy|."""
PLACED = 0.25
"""The RMS distance from the target after arrival within which the load counts as placed, m."""
SCENARIO = SCENARIO_DIR / "fig5_sea_state_3.toml"


@dataclass(frozen=True)
class Point:
    study: str
    level: float
    label: str
    seed: int
    scenario: Scenario


def _seas(seeds: int) -> list[list[tuple[str, Scenario]]]:
    """The Fig. 5 runs in each sea realization (seeds 1..N), metrics only, and the MPC (not in
    the paper) on TP-SMC's run."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10 (tomllib is new in 3.11)
        import tomli as tomllib

    ship = tomllib.loads(SCENARIO.read_text())["ship"]
    out = []
    for seed in range(1, seeds + 1):
        e = load_scenario(SCENARIO, {"ship": {**ship, "seed": seed}})
        runs = [(label, s.replace(record_every=0)) for label, s in e.runs]
        runs.append(("MPC", dict(runs)["TP-SMC"].replace(controller=MPC())))
        out.append(runs)
    return out


def _limited(s: Scenario, fx: float, fy: float) -> Scenario:
    """``s`` with the gantry's and trolley's drives limited to ``fx``, ``fy`` (N); an MPC is told
    those limits (it plans within its drives'), its hoist keeping its own."""
    drives = (Drive(force_limit=fx), Drive(force_limit=fy), Drive())
    s = s.replace(hardware=Hardware(drives=drives))
    if isinstance(s.controller, MPC):
        s = s.replace(controller=replace(s.controller, force_limit=(fx, fy, s.controller.force_limit[2])))
    return s


def study(seeds: int = 8, threads: int | None = None, progress: bool | None = False) -> Any:
    """Every run of the three studies (a pandas DataFrame: study, level, label, seed, status
    and the metrics). The saturation study first runs the ideal crane to find each
    controller's peak forces in each sea."""
    import pandas as pd

    seas = _seas(seeds)
    # The ideal crane once per controller and sea: the zero delay and zero noise of those
    # studies, and the peak forces the saturation study's limits are shares of.
    ideal = simulate_batch([s for runs in seas for _, s in runs], threads=threads, progress=progress)
    points: list[Point] = []
    for seed, runs in enumerate(seas, start=1):
        for label, s in runs:
            for d in DELAYS:
                if d:
                    points.append(
                        Point("delay", d, label, seed, s.replace(hardware=Hardware(measurement_delay=d)))
                    )
            for sigma in NOISE:
                if sigma:
                    points.append(
                        Point(
                            "noise",
                            sigma,
                            label,
                            seed,
                            s.replace(hardware=Hardware(sensors=Sensors.sway_noise(sigma, seed))),
                        )
                    )
    peaks = iter(ideal)
    for seed, runs in enumerate(seas, start=1):
        for label, s in runs:
            m = next(peaks).metrics()
            for share in SATURATION:
                limited = _limited(s, share * m.max_fx, share * m.max_fy)
                points.append(Point("saturation", share, label, seed, limited))
    results = simulate_batch([p.scenario for p in points], threads=threads, progress=progress)
    unperturbed = iter(ideal)
    for seed, runs in enumerate(seas, start=1):
        for label, s in runs:
            r = next(unperturbed)
            for study_, zero in (("delay", 0.0), ("noise", 0.0)):
                points.append(Point(study_, zero, label, seed, s))
                results.append(r)
    rows: list[dict[str, Any]] = []
    for p, r in zip(points, results, strict=True):
        values = r.metrics().as_dict()
        placed = (
            r.complete
            and values["rmse_after_arrival_x"] <= PLACED
            and values["rmse_after_arrival_y"] <= PLACED
        )
        rows.append(
            {
                "study": p.study,
                "level": p.level,
                "label": p.label,
                "seed": p.seed,
                "status": r.status,
                "placed": bool(placed),
                **values,
            }
        )
    # In the order of the studies, their levels, the scenario's runs and the seas.
    levels = {"delay": DELAYS, "noise": NOISE, "saturation": SATURATION}
    labels = [label for label, _ in seas[0]]
    rows.sort(
        key=lambda r: (
            list(levels).index(r["study"]),
            levels[r["study"]].index(r["level"]),
            labels.index(r["label"]),
            r["seed"],
        )
    )
    return pd.DataFrame(rows)


SHOWN = ("rmse_x", "rmse_y", "residual_lateral_sway", "residual_longitudinal_sway", "max_fx", "max_fy")


def summarize(table: Any) -> Any:
    """Per study, level and controller: the share of seas placed, and median [5 %, 95 %] of
    the shown metrics over the completed runs."""
    import pandas as pd

    rows = []
    for (study_, level, label), g in table.groupby(["study", "level", "label"], sort=False):
        ok = g[g["status"] == "completed"]
        row: dict[str, Any] = {
            "study": study_,
            "level": level,
            "label": label,
            "runs": len(g),
            "placed": float(g["placed"].mean()),
            "completed": float((g["status"] == "completed").mean()),
        }
        for m in SHOWN:
            v = ok[m].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            q = np.quantile(v, (0.05, 0.5, 0.95)) if v.size else [math.nan] * 3
            row.update({f"{m}_q05": q[0], f"{m}_median": q[1], f"{m}_q95": q[2]})
        rows.append(row)
    return pd.DataFrame(rows)


def margins(summary: Any, criterion: str = "placed") -> dict[str, dict[str, float]]:
    """Per controller: the largest delay and noise, and the smallest force share, up to which
    every sea meets ``criterion`` ("placed", or "completed": no divergence), walking from the
    ideal end; NaN if already the ideal fails."""
    out: dict[str, dict[str, float]] = {}
    for label in dict.fromkeys(summary["label"]):
        out[label] = {}
        for study_, levels in (("delay", DELAYS), ("noise", NOISE), ("saturation", SATURATION)):
            good = math.nan
            for level in levels:
                row = summary[
                    (summary["study"] == study_) & (summary["label"] == label) & (summary["level"] == level)
                ]
                if row.empty or row[criterion].iloc[0] < 1.0:
                    break
                good = level
            out[label][study_] = good
    return out


def plot(summary: Any, folder: Path) -> list[Path]:
    """One figure per study: the share placed, and the median RMSE y, residual longitudinal
    sway and peak commanded trolley force against the level, per controller (shaded: 5-95 %)."""
    from ..viz.plotting import pyplot

    plt = pyplot()
    written = []
    titles = {
        "delay": ("measurement delay (ms)", 1e3),
        "noise": ("sway-sensor noise std (mrad)", 1e3),
        "saturation": ("gantry and trolley force limit (% of the ideal peak)", 100),
    }
    for study_, (xlabel, scale) in titles.items():
        part = summary[summary["study"] == study_]
        fig, axes = plt.subplots(1, 4, figsize=(16, 3.6))
        for label, g in part.groupby("label", sort=False):
            x = g["level"].to_numpy() * scale
            axes[0].plot(x, 100 * g["placed"], "o-", label=label)
            for ax, m in zip(axes[1:], ("rmse_y", "residual_longitudinal_sway", "max_fy"), strict=True):
                (line,) = ax.plot(x, g[f"{m}_median"], "o-", label=label)
                ax.fill_between(x, g[f"{m}_q05"], g[f"{m}_q95"], color=line.get_color(), alpha=0.15)
        axes[0].set_ylabel("seas placed (%)")
        axes[1].set_ylabel("RMSE y (m)")
        axes[2].set_ylabel("residual theta (rad)")
        axes[3].set_ylabel("peak commanded fy (N)")
        for ax in axes:
            ax.set_xlabel(xlabel)
            ax.grid(True, alpha=0.3)
            if study_ == "saturation":
                ax.invert_xaxis()
        for ax in axes[1:]:
            ax.set_yscale("log")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Sea State III, {int(part['runs'].iloc[0])} seas per point: {study_}", fontsize=10)
        fig.tight_layout()
        path = save_figure(folder, f"robustness_{study_}.png", fig)
        plt.close(fig)
        written.append(path)
    return written


def format_margins(m: dict[str, dict[str, float]], what: str) -> list[str]:
    """The margins as printed lines."""

    def show(v: float, scale: float, unit: str) -> str:
        return "not even ideal" if math.isnan(v) else f"{scale * v:g} {unit}"

    lines = [f"every sea {what} up to:"]
    for label, v in m.items():
        lines.append(
            f"  {label:>7}: delay {show(v['delay'], 1e3, 'ms')}, sway noise {show(v['noise'], 1e3, 'mrad')}, "
            f"force limit down to {show(v['saturation'], 100, '%')} of its ideal peak"
        )
    return lines


def run(
    out: Path, seeds: int, threads: int | None, figures: bool = True, progress: bool | None = True
) -> list[str]:
    """The command: every study, the tables and figures in ``out``; returns the printed lines."""
    table = study(seeds, threads, progress)
    write_csv(out, "robustness.csv", table)
    s = summarize(table)
    write_csv(out, "robustness_summary.csv", s)
    lines = format_margins(margins(s, "completed"), "completed (no divergence)")
    lines += format_margins(
        margins(s, "placed"), f"placed (the load within {PLACED} m RMS of the target after arrival)"
    )
    for study_ in ("delay", "noise", "saturation"):
        part = s[s["study"] == study_]
        lines.append(f"\n{study_}: level: share placed, median RMSE y (m), residual theta (rad), max fy (kN)")
        for label, g in part.groupby("label", sort=False):
            cells = ", ".join(
                f"{lv:g}: {100 * p:.0f} % {ry:.3g} {rt:.3g} {fy / 1e3:.3g}"
                for lv, p, ry, rt, fy in zip(
                    g["level"],
                    g["placed"],
                    g["rmse_y_median"],
                    g["residual_longitudinal_sway_median"],
                    g["max_fy_median"],
                    strict=True,
                )
            )
            lines.append(f"  {label:>7}  {cells}")
    if figures:
        plot(s, out)
    return lines
