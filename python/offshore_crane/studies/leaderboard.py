"""Every law of the core over the operating envelope, each paired against the paper's TP-SMC.

A **cell** is a sea state (III, IV or V: WMO codes 3 to 5, JONSWAP with their Hs and Tp) and a
hardware condition: ideal drives and sensors; a measurement delay of 50 ms; the gantry's and
trolley's drives limited to 75 % or 60 % of TP-SMC's ideal peak force in that sea state (the
median over the ideal cell's completed TP-SMC runs, so one limit per sea state; the MPC is told
the limits); or
Gaussian noise of 2 mrad on both sway angles. Within a cell the conditions span the envelope on
a grid: Tp at 0.8, 1 and 1.2 times the sea state's, waves from 90 (beam), 135 and 180 (head)
degrees, the laws' payload belief 5 % light, exact and 5 % heavy, and the move ending on a short
(4 m) or a long (16 m) rope; ``seeds`` seas each. Every law meets the same seas in the same
conditions (the campaign's pairing), so each of its runs has TP-SMC's run as its pair.
The MPC is also told the sea state's peak period (``wave_period``), with which it predicts the
measured disturbance; in the grid's shifted seas that period is 20 % off.

Each cell is a campaign (``offshore_crane.campaign``) stored in ``OUT/parts/NAME/``: resumable,
and run on a Dask cluster with ``client``. The ideal cells run first (the drive limits come from
them). The report: per cell and law the share of runs placed (within 0.25 m RMS of the target
after the planned arrival in x, y and the rope length, ``docs/robustness.md``'s criterion with the
hoist added) with a 95 % interval from resampling the seas, the median and 95 % range of the
paper's metrics and the peak forces over the completed runs, and the paired win rate against
TP-SMC (the share of pairs in which the law's largest RMSE after arrival, of x, y and l, is
smaller; a run that does not complete loses to one that does; ties, mostly both failing, count
half, and their share is given); overall, the same over every cell, and a figure of laws by
cells coloured by the win rate.

    offshore-crane leaderboard --out leaderboard --seeds 2
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._core import InvalidInputError
from ..campaign import campaign_from_document, run_campaign
from ..campaign.statistics import wilson_interval
from ..campaign.store import MANIFEST
from ..io.files import save_figure, write_atomic, write_csv
from ..sea.spectra import sea_state

__all__ = [
    "LAWS",
    "REFERENCE",
    "HARDWARE",
    "SEA_STATES",
    "PLACED",
    "Envelope",
    "FULL",
    "run_parts",
    "summarize",
    "rank",
    "record",
    "BETTER",
    "NO_LARGER",
    "plot",
    "markdown",
    "run",
]

REFERENCE = "TP-SMC"
"""The law every other is paired against: the paper's TP-SMC with its Table 2 gains."""

LAWS: dict[str, dict[str, Any]] = {
    REFERENCE: {"kind": "tp-smc"},
    "TP-SMC tuned (Sea State IV)": {"kind": "tp-smc", "preset": "sea-state-4"},
    "TP-SMC tuned (envelope)": {"kind": "tp-smc", "preset": "envelope"},
    "ASMC": {"kind": "asmc"},
    "TP-PD": {"kind": "tp-pd"},
    "ST-SMC": {"kind": "st-smc"},
    "LQI": {"kind": "lqi"},
    "HSMC": {"kind": "hsmc"},
    "MPC": {"kind": "mpc"},
    "DPF": {"kind": "dpf"},
}
"""Every law, by its label, as a scenario file's controller table (each law's default preset, and
TP-SMC's two tuned presets: for Sea State IV, and over this envelope)."""

HARDWARE = ("ideal", "delay 50 ms", "drives 75 %", "drives 60 %", "sway noise 2 mrad")
"""The hardware conditions of the cells."""

SEA_STATES = (3, 4, 5)
"""The WMO sea state codes of the cells."""

PLACED = 0.25
"""The RMS distance from the target after arrival within which a run places the load, m."""

MPC_HOIST_LIMIT = 400e3
"""The MPC's hoist force limit when it is told the drives' limits (the hoist is not limited), N."""


@dataclass(frozen=True)
class Envelope:
    """The conditions inside every cell (a full grid), and the cells."""

    tp_factors: tuple[float, ...] = (0.8, 1.0, 1.2)
    headings_deg: tuple[float, ...] = (90.0, 135.0, 180.0)
    payload_beliefs: tuple[float, ...] = (0.95, 1.0, 1.05)
    target_ropes: tuple[float, ...] = (4.0, 16.0)
    sea_states: tuple[int, ...] = SEA_STATES
    hardware: tuple[str, ...] = HARDWARE
    laws: tuple[str, ...] = tuple(LAWS)

    @property
    def conditions(self) -> int:
        """Conditions per cell."""
        return (
            len(self.tp_factors) * len(self.headings_deg) * len(self.payload_beliefs) * len(self.target_ropes)
        )


FULL = Envelope()
"""The documented leaderboard (docs/leaderboard.md)."""

PAYLOAD = 20000.0
"""The plant's payload, kg (the laws believe 5 % less or more)."""


def _document(
    env: Envelope, code: int, hardware: str, seeds: int, limits: tuple[float, float] | None
) -> dict[str, Any]:
    """The campaign file of one cell, as ``tomllib`` would read it."""
    s = sea_state(code)
    doc: dict[str, Any] = {
        "title": f"leaderboard: Sea State {code}, {hardware}",
        "duration": 40.0,
        "dt": 0.001,
        "motion_reference_unit": True,
        "plant": {"trolley_mass": 6000.0, "payload_mass": PAYLOAD, "height": 10.0, "gravity": 9.81},
        "move": {
            "start": [0.0, 0.0, 10.0],
            "target": [5.0, 10.0, 8.0],
            "duration": 15.0,
            "shaper": "zvd",
            "frequency_from": "mean",
            "damping_ratio": 0.02,
        },
        "ship": {
            "kind": "jonswap",
            "hs": s.hs,
            "tp": s.tp,
            "gamma": 3.3,
            "heading_deg": 100.0,
            "n_components": 200,
        },
        "run": [],
        "campaign": {
            "seed": 2300 + code,
            "repetitions": seeds,
            "grid": {
                "ship.tp": [round(f * s.tp, 6) for f in env.tp_factors],
                "ship.heading_deg": list(env.headings_deg),
                "controller.model.payload_mass": [b * PAYLOAD for b in env.payload_beliefs],
                "move.target[2]": list(env.target_ropes),
            },
        },
    }
    for label in env.laws:
        controller = dict(LAWS[label])
        if LAWS[label]["kind"] != "tp-pd":
            controller["model"] = {"payload_mass": PAYLOAD}  # the axis sets the belief
        if controller["kind"] == "mpc":
            # Told the sea state's peak period, as a forecast gives it: the grid's Tp is up to
            # 20 % off it (docs/control.md, the wave predictor).
            controller["wave_period"] = s.tp
            if limits is not None:
                controller["force_limit"] = [limits[0], limits[1], MPC_HOIST_LIMIT]
        doc["run"].append({"label": label, "controller": controller})
    if hardware == "delay 50 ms":
        doc["hardware"] = {"measurement_delay": 0.05}
    elif hardware == "sway noise 2 mrad":
        doc["hardware"] = {"position_noise_std": [0.0, 0.0, 0.0, 0.002, 0.002], "seed": 23}
    elif hardware.startswith("drives"):
        if limits is None:
            raise ValueError(f"the cell {hardware!r} needs the drive limits")
        doc["hardware"] = {"force_limit": [limits[0], limits[1], math.inf]}
    return doc


def _share(hardware: str) -> float | None:
    """The drive limit's share of TP-SMC's ideal peak of a hardware condition (None: none)."""
    return float(hardware.split()[1]) / 100 if hardware.startswith("drives") else None


def part_name(code: int, hardware: str) -> str:
    """The folder name of a cell's campaign."""
    return f"ss{code}-" + hardware.replace(" %", "pct").replace(" ", "-")


def check_envelope(env: Envelope) -> None:
    """Refuses an envelope the leaderboard cannot run, before any run: a law it does not know,
    one without TP-SMC (every law is paired against it), a hardware condition or sea state it
    does not know, an empty axis, and drive-limited cells without the ideal ones (their limits
    are shares of TP-SMC's ideal peaks).

    Raises
    ------
    InvalidInputError
        Naming the field, the value and what is allowed.
    """
    for name, values, allowed in (
        ("laws", env.laws, tuple(LAWS)),
        ("hardware", env.hardware, HARDWARE),
        ("sea_states", env.sea_states, SEA_STATES),
    ):
        if not values:
            raise InvalidInputError(f"{name} = {values!r} is not allowed: give at least one of {allowed!r}")
        unknown = [v for v in values if v not in allowed]
        if unknown:
            raise InvalidInputError(f"{name} = {values!r} is not allowed: {unknown!r} not among {allowed!r}")
        if len(set(values)) != len(values):
            raise InvalidInputError(f"{name} = {values!r} is not allowed: each may be named once")
    if REFERENCE not in env.laws or len(env.laws) < 2:
        raise InvalidInputError(
            f"laws = {env.laws!r} is not allowed: every law is paired against {REFERENCE!r}, so a board needs it "
            "and at least one other"
        )
    for name in ("tp_factors", "headings_deg", "payload_beliefs", "target_ropes"):
        if not getattr(env, name):
            raise InvalidInputError(f"{name} = () is not allowed: a cell needs at least one value")
    if any(_share(h) is not None for h in env.hardware) and "ideal" not in env.hardware:
        raise InvalidInputError(
            f"hardware = {env.hardware!r} is not allowed: the drive-limited cells need 'ideal' (their limits are "
            "shares of TP-SMC's ideal peak forces)"
        )


def run_parts(
    out: Path,
    seeds: int,
    env: Envelope = FULL,
    threads: int | None = None,
    client: Any = None,
    progress: bool | None = None,
    say: Callable[[str], None] = print,
) -> Any:
    """Runs (or resumes) every cell's campaign into ``out/parts`` and returns all their rows (a
    pandas DataFrame with the columns ``sea_state`` and ``hardware`` added)."""
    import pandas as pd

    check_envelope(env)
    tables = []
    order = [h for h in env.hardware if _share(h) is None] + [
        h for h in env.hardware if _share(h) is not None
    ]
    peaks: dict[int, tuple[float, float]] = {}
    for hardware in order:
        for code in env.sea_states:
            share = _share(hardware)
            limits = None if share is None else (share * peaks[code][0], share * peaks[code][1])
            c = campaign_from_document(
                _document(env, code, hardware, seeds, limits), out / f"{part_name(code, hardware)}.toml"
            )
            folder = out / "parts" / part_name(code, hardware)
            resume = (folder / MANIFEST).is_file()
            if resume:
                _check_stored_part(folder, c.runs, seeds)
            say(f"{c.title}: {c.runs} runs" + (" (resuming)" if resume else ""))
            table = run_campaign(
                c, folder, workers=threads, client=client, resume=resume, progress=progress
            ).results()
            table.insert(0, "hardware", hardware)
            table.insert(0, "sea_state", code)
            if hardware == "ideal":
                ref = table[(table["label"] == REFERENCE) & (table["status"] == "completed")]
                if ref.empty:
                    raise ValueError(
                        f"Sea State {code}: no ideal TP-SMC run completed, so the drive-limited cells have no "
                        "peak force to take a share of"
                    )
                peaks[code] = (float(ref["max_fx"].median()), float(ref["max_fy"].median()))
            tables.append(table)
    return pd.concat(tables, ignore_index=True)


def _check_stored_part(folder: Path, runs: int, seeds: int) -> None:
    """A stored cell of another size was run with another ``seeds`` (or envelope): say so, not
    that a campaign file changed (the cells' files exist only in memory)."""
    import json

    try:
        stored = json.loads((folder / MANIFEST).read_text(encoding="utf-8")).get("runs")
    except (OSError, ValueError, AttributeError):
        return  # the store's own checks name a damaged manifest
    if isinstance(stored, int) and stored != runs:
        raise InvalidInputError(
            f"{folder} holds {stored} runs and this leaderboard's cell has {runs} (seeds = {seeds}): the folder "
            "was run with another --seeds or envelope; give those again to resume it, or choose another --out"
        )


SHOWN = (
    "rmse_after_arrival_x",
    "rmse_after_arrival_y",
    "rmse_after_arrival_l",
    "residual_lateral_sway",
    "residual_longitudinal_sway",
    "max_fx",
    "max_fy",
    "max_fl",
    "energy",
    "energy_difference",
)
"""The metrics the summary gives the median and 95 % interval of (``energy_difference``: each
run's drive energy minus its TP-SMC pair's, J)."""


def _scored(table: Any) -> Any:
    """The table with ``placed`` and ``score`` (the largest RMSE after arrival of x, y and the
    rope length l; infinite for a run that did not complete, so that it loses every pair)."""
    t = table.copy()
    done = t["status"] == "completed"
    axes = [t[f"rmse_after_arrival_{a}"].to_numpy(float) for a in "xyl"]
    worst = np.maximum(np.maximum(axes[0], axes[1]), axes[2])
    t["score"] = np.where(done & np.isfinite(worst), worst, np.inf)
    t["placed"] = t["score"] <= PLACED
    return t


def _paired(t: Any) -> Any:
    """Each run's score beside its TP-SMC pair's (the same cell, condition and sea; every run
    must have one), and its drive energy less the pair's (``energy_difference``)."""
    keys = ["sea_state", "hardware", "cell", "repetition"]
    ref = t[t["label"] == REFERENCE][[*keys, "score", "energy"]].rename(
        columns={"score": "reference_score", "energy": "reference_energy"}
    )
    out = t.merge(ref, on=keys, how="left", validate="many_to_one")
    if out["reference_score"].isna().any():
        raise ValueError(
            f"some runs have no {REFERENCE} run in the same cell, condition and sea to pair with"
        )
    out["energy_difference"] = out["energy"] - out["reference_energy"]
    return out


BOOTSTRAP = 2000
"""Resamples of the seas for the intervals."""


def _cluster_interval(numerator: np.ndarray, denominator: np.ndarray) -> tuple[float, float]:
    """The 95 % percentile interval of sum(numerator) / sum(denominator) when the seas (one
    entry each, integer counts) are resampled with replacement: runs that share a sea (the five
    hardware conditions of a sea state, the payload beliefs) are not independent, so the seas are
    what is resampled, not the runs. Integer sums: the same bits on every CPU.

    When every sea has the same share (all placed, or none; every pair won) no resample differs
    and the bootstrap's interval has no width, which is no measure of what the seas can say: the
    interval is then Wilson's for that share over the seas, each sea one trial."""
    if len(numerator) == 0 or denominator.sum() == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(2300)
    pick = rng.integers(0, len(numerator), size=(BOOTSTRAP, len(numerator)))
    ratio = numerator[pick].sum(axis=1) / denominator[pick].sum(axis=1)
    lo, hi = np.quantile(ratio, (0.025, 0.975))
    if lo == hi:
        share = numerator.sum() / denominator.sum()
        low, high = wilson_interval(share * len(numerator), len(numerator))
        return (float(low), float(high))
    return (float(lo), float(hi))


def _group_row(g: Any, paired: Any) -> dict[str, Any]:
    n, k = len(g), int(g["placed"].sum())
    seas = g.assign(
        won2=2 * (g["score"] < g["reference_score"]) + (g["score"] == g["reference_score"]),
        one=1,
    ).groupby(["sea_state", "seed"])
    placed_by_sea = seas["placed"].sum().to_numpy(dtype=np.int64)
    runs_by_sea = seas["one"].sum().to_numpy(dtype=np.int64)
    won2_by_sea = seas["won2"].sum().to_numpy(dtype=np.int64)
    lo, hi = _cluster_interval(placed_by_sea, runs_by_sea)
    row: dict[str, Any] = {
        "runs": n,
        "seas": len(runs_by_sea),
        "placed": k / n,
        "placed_low": lo,
        "placed_high": hi,
    }
    wins = paired["score"] < paired["reference_score"]
    ties = paired["score"] == paired["reference_score"]
    row["win_rate"] = (int(wins.sum()) + 0.5 * int(ties.sum())) / len(paired) if len(paired) else math.nan
    row["tie_rate"] = int(ties.sum()) / len(paired) if len(paired) else math.nan
    # Against itself (every pair a tie) the rate is 1/2 by construction, not an estimate.
    row["win_low"], row["win_high"] = (
        (0.5, 0.5) if g["label"].iloc[0] == REFERENCE else _cluster_interval(won2_by_sea, 2 * runs_by_sea)
    )
    ok = g[g["status"] == "completed"]
    for m in SHOWN:
        v = ok[m].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        q = np.quantile(v, (0.025, 0.5, 0.975)) if v.size else [math.nan] * 3
        row.update({f"{m}_q025": q[0], f"{m}_median": q[1], f"{m}_q975": q[2]})
    return row


def summarize(table: Any) -> Any:
    """Per cell (sea state, hardware) and law: placement with its interval, the win rate against
    TP-SMC with its interval, and the median and 95 % interval of the shown metrics."""
    import pandas as pd

    t = _paired(_scored(table))
    rows = []
    for (code, hardware, label), g in t.groupby(["sea_state", "hardware", "label"], sort=False):
        rows.append({"sea_state": code, "hardware": hardware, "label": label, **_group_row(g, g)})
    return pd.DataFrame(rows)


def rank(table: Any) -> Any:
    """Per law over every cell: the same as :func:`summarize`, and the cells in which it places
    fewer seas than TP-SMC; sorted by the share placed, then the win rate."""
    import pandas as pd

    t = _paired(_scored(table))
    per_cell = summarize(table)
    rows = []
    for label, g in t.groupby("label", sort=False):
        cells = per_cell[per_cell["label"] == label].set_index(["sea_state", "hardware"])["placed"]
        ref = per_cell[per_cell["label"] == REFERENCE].set_index(["sea_state", "hardware"])["placed"]
        fewer = [f"SS{c} {h}" for (c, h), p in cells.items() if p < ref.get((c, h), math.nan)]
        rows.append({"label": label, **_group_row(g, g), "places_fewer_than_tp_smc_in": "; ".join(fewer)})
    out = pd.DataFrame(rows)
    return out.sort_values(["placed", "win_rate"], ascending=False, ignore_index=True)


BETTER = (
    "rmse_after_arrival_x",
    "rmse_after_arrival_y",
    "rmse_after_arrival_l",
    "residual_lateral_sway",
    "residual_longitudinal_sway",
)
"""The metrics a law must lower against TP-SMC to beat it in a cell (its placement and its
residual sways)."""

NO_LARGER = ("max_fx", "max_fy")
"""The peaks it must not raise. Not the hoist's: its peak is the payload's weight and a few
per cent, and a law that holds a payload it believes 5 % light must exceed the peak of TP-SMC,
which lets that payload fall (``docs/leaderboard.md``)."""


def record(table: Any, label: str) -> Any:
    """Per cell, ``label``'s median paired difference against TP-SMC in each metric of
    :data:`BETTER` and :data:`NO_LARGER` (its run's value less its pair's; a run that did not
    complete counts as infinitely large, two such runs as equal), whether it beats TP-SMC
    (``beats``: every difference of BETTER below zero, every one of NO_LARGER at most zero),
    and, where it does not, which metrics it loses on (``loses_on``). A completed run with a NaN
    metric counts as one that did not complete. Every run of ``label`` must have its pair."""
    import pandas as pd

    t = table.copy()
    done = t["status"] == "completed"
    for m in (*BETTER, *NO_LARGER):
        v = t[m].to_numpy(dtype=float)
        t[m] = np.where(done & np.isfinite(v), v, np.inf)
    keys = ["sea_state", "hardware", "cell", "repetition"]
    ours = t[t["label"] == label]
    if ours.empty:
        raise ValueError(
            f"no run of {label!r} in the table (its laws: {', '.join(dict.fromkeys(t['label']))})"
        )
    pairs = ours.merge(
        t[t["label"] == REFERENCE], on=keys, how="left", suffixes=("", "_reference"), validate="one_to_one"
    )
    if pairs["label_reference"].isna().any():
        raise ValueError(
            f"some runs of {label!r} have no {REFERENCE} run in the same cell, condition and sea"
        )
    rows = []
    for (code, hardware), g in pairs.groupby(["sea_state", "hardware"], sort=False):
        row: dict[str, Any] = {"sea_state": code, "hardware": hardware, "label": label, "pairs": len(g)}
        losses = []
        for m in (*BETTER, *NO_LARGER):
            a, b = g[m].to_numpy(), g[f"{m}_reference"].to_numpy()
            with np.errstate(invalid="ignore"):
                d = np.where(np.isinf(a) & np.isinf(b) & (a == b), 0.0, a - b)
            # +-inf as +-1e300 (no metric comes near), so that the median between a lost and a
            # won pair is their mean, 0 (a tie), not inf - inf; back to +-inf after.
            median = float(np.median(np.clip(d, -1e300, 1e300)))
            median = math.copysign(math.inf, median) if abs(median) >= 1e300 else median
            row[f"{m}_difference"] = median
            if not (median < 0 if m in BETTER else median <= 0):
                losses.append(m)
        row["beats"] = not losses
        row["loses_on"] = ", ".join(losses)
        rows.append(row)
    return pd.DataFrame(rows)


def _losses(row: Any) -> str:
    """What a law loses a cell on: its metrics with their median paired differences, or, when
    every one of them is infinite, that most of its runs did not complete."""
    metrics = row["loses_on"].split(", ")
    differences = [row[f"{m}_difference"] for m in metrics]
    if all(math.isinf(d) for d in differences):
        return "over half its runs did not complete"
    return ", ".join(f"{m} {d:+.3g}" for m, d in zip(metrics, differences, strict=True))


def plot(summary: Any, folder: Path) -> Path:
    """Laws by cells, coloured by the paired win rate against TP-SMC, each square labelled with
    the share of runs placed."""
    from ..viz.plotting import pyplot

    plt = pyplot()
    cells = list(dict.fromkeys(zip(summary["sea_state"], summary["hardware"], strict=True)))
    laws = list(dict.fromkeys(summary["label"]))
    win = np.full((len(laws), len(cells)), np.nan)
    placed = np.full_like(win, np.nan)
    for _, r in summary.iterrows():
        i, j = laws.index(r["label"]), cells.index((r["sea_state"], r["hardware"]))
        win[i, j], placed[i, j] = r["win_rate"], r["placed"]
    fig, ax = plt.subplots(figsize=(1.0 + 0.9 * len(cells), 1.2 + 0.45 * len(laws)))
    image = ax.imshow(win, cmap="RdBu", vmin=0.0, vmax=1.0, aspect="auto")
    for i in range(len(laws)):
        for j in range(len(cells)):
            if np.isfinite(placed[i, j]):
                ax.text(j, i, f"{100 * placed[i, j]:.0f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(cells)), [f"SS{c}\n{h}" for c, h in cells], fontsize=7, rotation=90)
    ax.set_yticks(range(len(laws)), laws, fontsize=8)
    fig.colorbar(image, ax=ax, label="paired win rate against TP-SMC")
    ax.set_title("runs placed (%) in each cell; colour: wins against the paper's TP-SMC", fontsize=9)
    fig.tight_layout()
    path = save_figure(folder, "leaderboard.png", fig)
    plt.close(fig)
    return path


def format_ranking(ranking: Any) -> list[str]:
    """The ranking as printed lines."""
    lines = [
        "law: runs placed [95 %], paired win rate against TP-SMC [95 %], median RMSE after arrival x, y (m)"
    ]
    for _, r in ranking.iterrows():
        lines.append(
            f"  {r['label']:>28}: {100 * r['placed']:5.1f} % [{100 * r['placed_low']:.1f}, {100 * r['placed_high']:.1f}], "
            f"{100 * r['win_rate']:5.1f} % [{100 * r['win_low']:.1f}, {100 * r['win_high']:.1f}], "
            f"{r['rmse_after_arrival_x_median']:.3f}, {r['rmse_after_arrival_y_median']:.3f}"
        )
    return lines


def markdown(ranking: Any, summary: Any, records: Any = None) -> str:
    """The ranking, the placements per cell and (with ``records``, :func:`record` of the laws)
    the cells in which each law beats TP-SMC, as Markdown tables (docs/leaderboard.md quotes them
    as this writes them)."""
    lines = [
        (
            "| law | runs placed [95 %] | paired win rate against TP-SMC [95 %] (ties) "
            "| median RMSE after arrival x, y, l (m) "
            "| median residual sway lateral, longitudinal (rad) | median peak fx, fy (kN) "
            "| median drive energy (MJ), less TP-SMC's (kJ) |"
        ),
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in ranking.iterrows():
        lines.append(
            f"| {r['label']} | {100 * r['placed']:.1f} % [{100 * r['placed_low']:.1f}, {100 * r['placed_high']:.1f}] "
            f"| {100 * r['win_rate']:.1f} % [{100 * r['win_low']:.1f}, {100 * r['win_high']:.1f}] "
            f"({100 * r['tie_rate']:.0f} %) "
            f"| {r['rmse_after_arrival_x_median']:.3f}, {r['rmse_after_arrival_y_median']:.3f}, "
            f"{r['rmse_after_arrival_l_median']:.3f} "
            f"| {r['residual_lateral_sway_median']:.4f}, {r['residual_longitudinal_sway_median']:.4f} "
            f"| {r['max_fx_median'] / 1e3:.1f}, {r['max_fy_median'] / 1e3:.1f} "
            f"| {r['energy_median'] / 1e6:.3f}, {r['energy_difference_median'] / 1e3:+.1f} |"
        )
    cells = list(dict.fromkeys(zip(summary["sea_state"], summary["hardware"], strict=True)))
    laws = list(ranking["label"])
    lines += ["", "| runs placed (%) | " + " | ".join(laws) + " |", "| --- |" + " --- |" * len(laws)]
    placed = summary.set_index(["sea_state", "hardware", "label"])["placed"]
    for code, hardware in cells:
        values = [f"{100 * placed.get((code, hardware, law), math.nan):.0f}" for law in laws]
        lines.append(f"| SS{code} {hardware} | " + " | ".join(values) + " |")
    if records is not None and len(records):
        lines += [
            "",
            "| law | cells in which it beats TP-SMC | the cells it does not, and on what (median paired difference) |",
            "| --- | --- | --- |",
        ]
        for law in laws:
            r = records[records["label"] == law]
            if r.empty:
                continue
            lost = [
                f"SS{x['sea_state']} {x['hardware']}: " + _losses(x)
                for _, x in r[~r["beats"].astype(bool)].iterrows()
            ]
            lines.append(f"| {law} | {int(r['beats'].sum())} of {len(r)} | {'; '.join(lost)} |")
    return "\n".join(lines) + "\n"


def run(
    out: Path,
    seeds: int,
    env: Envelope = FULL,
    threads: int | None = None,
    client: Any = None,
    figures: bool = True,
    progress: bool | None = True,
    say: Callable[[str], None] = print,
) -> list[str]:
    """The command: every cell (resumed where stored), the tables and the figure in ``out``;
    returns the printed ranking."""
    table = run_parts(out, seeds, env, threads, client, progress, say)
    write_csv(out, "leaderboard_runs.csv", table)
    summary = summarize(table)
    write_csv(out, "leaderboard_cells.csv", summary)
    ranking = rank(table)
    write_csv(out, "leaderboard.csv", ranking)
    import pandas as pd

    records = pd.concat(
        [record(table, law) for law in dict.fromkeys(table["label"]) if law != REFERENCE], ignore_index=True
    )
    write_csv(out, "leaderboard_record.csv", records)
    text = markdown(ranking, summary, records).encode()
    write_atomic(out, "leaderboard.md", lambda f: f.write(text))
    if figures:
        plot(summary, out)
    return format_ranking(ranking)


def cells_of(envelope: Envelope) -> Sequence[tuple[int, str]]:
    """The cells of an envelope, in the report's order."""
    return [(c, h) for h in envelope.hardware for c in envelope.sea_states]
