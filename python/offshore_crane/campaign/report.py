"""A finished campaign's tables (printed and CSV) and figures (PNG), in its output folder.

* ``summary.csv``: per controller and grid cell, each metric's n, mean, std, 5/50/95 % quantiles;
* ``exceedance.csv``: per controller and grid cell, the probability of exceeding each limit
  and any, with 95 % Wilson intervals (when the campaign has ``limits``);
* ``comparison.csv``: the first ``[[run]]`` against each other on the same seas;
* ``limits.csv`` and ``limit_diagram_*.png``: with ``ship.hs`` and ``ship.tp`` grid axes and
  limits, the probability of exceedance per (Hs, Tp) and the limiting Hs per Tp, per
  controller and heading; ``workability.csv`` with the campaign's ``scatter``;
* ``paired_*.png``: the distributions of the paired differences.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io.files import save_figure, write_csv
from ..results import FINISHED, METRICS
from .design import Campaign
from .limits import HS_AXIS, TP_AXIS, limit_diagram, read_scatter, workability
from .statistics import compare, exceedance, group_columns, paired_runs, summary

__all__ = ["write_report", "paper_percentiles", "format_paper_percentiles", "SHOWN_METRICS"]

SHOWN_METRICS = (
    "rmse_x",
    "rmse_y",
    "max_lateral_sway",
    "max_longitudinal_sway",
    "residual_lateral_sway",
    "residual_longitudinal_sway",
    "rmse_after_arrival_x",
    "rmse_after_arrival_y",
    "settling_time",
    "max_fx",
    "max_fy",
    "max_fl",
)
"""The metrics the printed tables show (the CSV files have all): the paper's, and the peak forces
the drives must deliver."""

LANDED_SHOWN = (
    "touchdown_speed",
    "touchdown_offset",
    "touchdown_time",
    "deck_velocity",
    "relift_time",
    "bounce",
)
"""What the printed tables of a landing campaign show first."""

LANDED_COMPARED = ("touchdown_speed", "touchdown_offset", "bounce")
"""The landing's metrics a paired comparison takes (smaller is better)."""


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def _g(v: float) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.4g}"


REPORT_TABLES = ("summary.csv", "exceedance.csv", "comparison.csv", "limits.csv", "workability.csv")
"""The tables a report writes (those that apply to the campaign)."""

REPORT_FIGURES = ("paired_*.png", "limit_diagram_*.png")
"""The figures a report draws, as patterns of their names."""


def _report_files(folder: Path) -> dict[str, tuple[int, int]]:
    """The report's files in the folder now, by name: each one's inode and modification time
    (links not followed), which a rewrite changes (files are replaced, not written over)."""
    names = [n for n in REPORT_TABLES if (folder / n).is_symlink() or (folder / n).exists()]
    names += [p.name for pattern in REPORT_FIGURES for p in folder.glob(pattern)]
    marks = {}
    for name in names:
        st = os.lstat(folder / name)
        marks[name] = (st.st_ino, st.st_mtime_ns)
    return marks


def write_report(campaign: Campaign, table: Any, folder: Path, plot: bool = True) -> list[str]:
    """Writes the tables and figures, each replacing its earlier version whole; then removes the
    earlier report's files that this one did not write (a limit since removed, figures under
    --no-plots), so that none outlives the campaign it described. Returns the lines to print."""
    folder = Path(folder)
    earlier = _report_files(folder)
    lines = _write_report(campaign, table, folder, plot)
    now = _report_files(folder)
    gone = sorted(name for name, mark in earlier.items() if now.get(name) == mark)
    for name in gone:
        (folder / name).unlink()
    if gone:
        lines.append(f"\nremoved an earlier report's {', '.join(gone)}: this report does not write them")
    return lines


def _write_report(campaign: Campaign, table: Any, folder: Path, plot: bool) -> list[str]:
    finished = int(table["status"].isin(FINISHED).sum())
    lines = [f"{campaign.title}: {len(table)} runs, {finished} finished (completed or landed)"]
    grid = [a.key for a in campaign.grid]
    by = group_columns(table, grid)
    metrics = campaign.metric_names
    write_csv(folder, "summary.csv", summary(table, by, metrics))
    # A landing campaign shows how the box met the deck before how the crane moved.
    shown = (LANDED_SHOWN if "transfer" in campaign.document else ()) + SHOWN_METRICS
    overall = summary(table, ["label"], shown)
    lines.append(
        "\nmedian [5 %, 95 %] over each controller's finished runs that have the metric (n of them; "
        "nan: none has it)"
    )
    if "transfer" in campaign.document:
        lines.append(
            "(a run ended at touchdown has no settling time, no metric after the planned arrival if it landed "
            "before it, and no relift_time or bounce unless it held on: transfer.on_touchdown = 'hold')"
        )
    width = max(len(m) for m in shown)
    labels = list(dict.fromkeys(table["label"]))
    lines.append(" " * width + "".join(f"  {label:>38}" for label in labels))
    for m in shown:
        cells = []
        for label in labels:
            r = overall[(overall["label"] == label) & (overall["metric"] == m)].iloc[0]
            cells.append(f"{_g(r['median'])} [{_g(r['q05'])}, {_g(r['q95'])}] n={r['n']}")
        lines.append(f"{m:<{width}}" + "".join(f"  {c:>38}" for c in cells))
    if campaign.limits:
        write_csv(folder, "exceedance.csv", exceedance(table, campaign.limits, by))
        e = exceedance(table, campaign.limits, ["label"])
        limits = ", ".join(f"{m} > {v:g}" for m, v in campaign.limits.items())
        lines.append(f"\nprobability of exceeding a limit ({limits}; or not finishing), 95 % Wilson interval")
        for _, r in e.iterrows():
            lines.append(
                f"  {r['label']:>20}: {r['p_any']:.3f} [{r['p_any_low']:.3f}, {r['p_any_high']:.3f}] of {r['n']} runs"
            )
    # Paired on what is smaller-is-better: a landing's speed, offset and bounce, not its time or
    # its (signed) deck velocity.
    compared = METRICS + (LANDED_COMPARED if "transfer" in campaign.document else ())
    # A controller axis's cells meet the same seas with other gains: compared cell by cell.
    gains = [a.key for a in campaign.grid if a.controller]
    # Gains drawn at random with no situation drawn beside them meet each sea once per draw:
    # the pairs would repeat it (with a situation axis drawn too, every draw is its own sea).
    random_gains = [a.key for a in campaign.random_axes if a.controller]
    if any(not a.controller for a in campaign.random_axes):
        random_gains = []
    comparable = campaign.paired and not random_gains
    comparisons = (
        [compare(table, labels[0], other, compared, by=gains) for other in labels[1:]] if comparable else []
    )
    if not campaign.paired and len(labels) > 1:
        lines.append(
            "\nno paired comparison: the campaign has paired = false, so the controllers met different seas"
        )
    elif random_gains and len(labels) > 1:
        lines.append(
            f"\nno paired comparison: {', '.join(random_gains)} is drawn at random and nothing of the sea is, so "
            "each sea meets several gain sets (and a controller without the key meets it once per draw); make it "
            "a grid axis to compare per cell, or draw a sea axis too"
        )
    if comparisons:
        import pandas as pd

        both = pd.concat(comparisons, ignore_index=True)
        write_csv(folder, "comparison.csv", both)
        for c in comparisons:
            first, second = c["first"].iloc[0], c["second"].iloc[0]
            lines.append(
                f"\n{first} against {second} on the same seas (d = {second} - {first}; > 0: {first} lower; "
                f"the % is the median of d / {second}'s value: how much lower {first} is, negative when higher)"
            )
            name = f"paired_{_slug(first)}_vs_{_slug(second)}"
            if not gains:
                lines += _comparison_lines(c, first, second, shown, width)
                if plot:
                    _plot_pairs(table, first, second, folder, f"{name}.png")
                continue
            # One block (and one figure) per cell of the controller axes.
            runs = dict(iter(table.groupby(gains, sort=False, dropna=False)))
            for i, (key, group) in enumerate(c.groupby(gains, sort=False, dropna=False)):
                where = ", ".join(
                    f"{k} = {v}"
                    for k, v in zip(gains, key if isinstance(key, tuple) else (key,), strict=True)
                )
                lines.append(f"  {where}")
                lines += _comparison_lines(group, first, second, shown, width)
                if plot:
                    _plot_pairs(runs[key], first, second, folder, f"{name}_{i}.png", where)
    if campaign.limits and HS_AXIS in grid and TP_AXIS in grid:
        lines += _limits(campaign, table, folder, plot)
    return lines


def _comparison_lines(c: Any, first: str, second: str, shown: Sequence[str], width: int) -> list[str]:
    """One group's comparison: a line per shown metric, and the seas a controller did not finish."""
    lines = []
    for _, r in (
        c.set_index("metric").reindex([m for m in shown if m in set(c["metric"])]).reset_index().iterrows()
    ):
        interval = (
            f"[{_g(r['difference_low'])}, {_g(r['difference_high'])}]"
            if math.isfinite(r["difference_low"])
            else "[no 95 % interval below 6 pairs]"
        )
        lines.append(
            f"  {r['metric']:<{width}} median d {_g(r['difference_median'])} {interval}, "
            f"{_g(100 * r['improvement_median'])} %; {first} lower in "
            f"{_g(100 * r['first_wins'])} % of {r['pairs']} seas; Wilcoxon p = {_g(r['wilcoxon_p'])}"
        )
    r = c.iloc[0]
    for label, column in ((first, "first_unfinished"), (second, "second_unfinished")):
        if r[column]:
            lines.append(
                f"  ({label} did not finish {r[column]} of the {r['seas']} seas: they are not in the pairs)"
            )
    return lines


def _limits(campaign: Campaign, table: Any, folder: Path, plot: bool) -> list[str]:
    import pandas as pd

    others = [a.key for a in campaign.grid if a.key not in (HS_AXIS, TP_AXIS)]
    diagrams = limit_diagram(table, campaign.limits, campaign.acceptable_probability, others)
    scatter = read_scatter(campaign.scatter) if campaign.scatter else None
    lines = [
        f"\nlimiting Hs (m) per Tp (s): the largest Hs up to which P(exceed) <= {campaign.acceptable_probability:g}"
    ]
    rows, work = [], []
    if campaign.random_axes:
        lines.append(
            "  (each cell pools the random design's axes: "
            + ", ".join(a.key for a in campaign.random_axes)
            + ")"
        )
    for d in diagrams:
        where = ", ".join([d.label] + [f"{k} = {v}" for k, v in d.where])
        lines.append(
            f"  {where}: " + ", ".join(f"Tp {t:g}: {_g(h)}" for t, h in zip(d.tp, d.limit, strict=True))
        )
        lines.append(
            f"  {' ' * len(where)}  shown with 95 % confidence (each cell's Wilson upper bound, "
            f"{int(d.runs.min())} to {int(d.runs.max())} runs a cell): "
            + ", ".join(f"Tp {t:g}: {_g(h)}" for t, h in zip(d.tp, d.confident_limit, strict=True))
        )
        for i, h in enumerate(d.hs):
            for j, t in enumerate(d.tp):
                rows.append(
                    {
                        "label": d.label,
                        **dict(d.where),
                        # Named as in summary.csv and the results: the axes' own paths.
                        "ship.hs": h,
                        "ship.tp": t,
                        "runs": int(d.runs[i, j]),
                        "p_exceed": d.probability[i, j],
                        "p_exceed_high": d.probability_high[i, j],
                        "limiting_hs": d.limit[j],
                        "limiting_hs_confident": d.confident_limit[j],
                    }
                )
        if scatter is not None:
            share, sure = workability(d, scatter), workability(d, scatter, confident=True)
            work.append(
                {
                    "label": d.label,
                    **dict(d.where),
                    "workability": share,
                    "workability_confident": sure,
                    "scatter": scatter.source,
                }
            )
            lines.append(
                f"  {where}: workable {100 * share:.1f} % of the time at the site of {Path(scatter.source).name} "
                f"({100 * sure:.1f} % on the confident limits)"
            )
        if plot:
            name = "_".join(
                ["limit_diagram", _slug(d.label)] + [_slug(f"{k.split('.')[-1]}_{v}") for k, v in d.where]
            )
            _plot_diagram(d, folder, f"{name}.png")
    write_csv(folder, "limits.csv", pd.DataFrame(rows))
    if work:
        write_csv(folder, "workability.csv", pd.DataFrame(work))
    return lines


def _plot_diagram(d: Any, folder: Path, name: str) -> None:
    from ..viz.plotting import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    hs_edges = _edges(d.hs)
    mesh = ax.pcolormesh(
        _edges(d.tp), hs_edges, d.probability, vmin=0, vmax=1, cmap="RdYlGn_r", shading="flat"
    )
    fig.colorbar(mesh, ax=ax, label="P(limits exceeded)")
    # The boundary of the workable cells: the upper edge of the limiting Hs's cell per Tp column
    # (the lower edge of the grid where no Hs is workable).
    top = np.array(
        [hs_edges[0] if math.isnan(h) else hs_edges[int(np.searchsorted(d.hs, h)) + 1] for h in d.limit]
    )
    ax.stairs(
        top, _edges(d.tp), baseline=None, color="k", lw=2, label=f"workable below (P <= {d.acceptable:g})"
    )
    ax.set_xlabel("Tp (s)")
    ax.set_ylabel("Hs (m)")
    where = "".join(f", {k} = {v}" for k, v in d.where)
    ax.set_title(f"operational limits: {d.label}{where}", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save_figure(folder, name, fig)
    plt.close(fig)


def _edges(centres: np.ndarray) -> np.ndarray:
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[:-1] + c[1:]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _plot_pairs(table: Any, first: str, second: str, folder: Path, name: str, where: str = "") -> None:
    from ..viz.plotting import pyplot

    plt = pyplot()
    shown = ("rmse_x", "rmse_y", "max_longitudinal_sway", "residual_longitudinal_sway")
    if "touchdown_speed" in table.columns:
        # A landing campaign: how the box met the deck, and how the crane moved before it.
        shown = ("touchdown_speed", "touchdown_offset", "rmse_x", "rmse_y")
    a, b, pairs = paired_runs(table, first, second)
    fig, axes = plt.subplots(1, len(shown), figsize=(12, 3.2))
    for ax, m in zip(axes, shown, strict=True):
        d = (b.loc[pairs, m] - a.loc[pairs, m]).to_numpy(dtype=float)
        d = d[np.isfinite(d)]
        ax.hist(d, bins=min(30, max(5, d.size // 5)), color="C0")
        ax.axvline(0, color="k", lw=0.8)
        ax.set_title(m, fontsize=9)
        ax.set_xlabel(f"{second} - {first}")
    cell = f" ({where})" if where else ""
    fig.suptitle(
        f"{first} against {second} on {len(pairs)} shared seas{cell} (> 0: {first} lower)", fontsize=10
    )
    fig.tight_layout()
    save_figure(folder, name, fig)
    plt.close(fig)


def paper_percentiles(table: Any, paper: dict[str, dict[str, float]], by: Sequence[str] = ("label",)) -> Any:
    """Per group (controller, and e.g. heading) and metric of the paper's table: median, 5 and
    95 % quantiles over the completed runs, the paper's value, and the percentile at which it
    falls (the share of runs at or below it, in %)."""
    import pandas as pd

    rows = []
    done = table[table["status"].isin(FINISHED)]
    for key, group in done.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        label = dict(zip(by, key, strict=True))["label"]
        for metric, value in (paper.get(label) or {}).items():
            v = group[metric].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            q = np.quantile(v, (0.05, 0.5, 0.95)) if v.size else [math.nan] * 3
            rows.append(
                {
                    **dict(zip(by, key, strict=True)),
                    "metric": metric,
                    "n": int(v.size),
                    "q05": q[0],
                    "median": q[1],
                    "q95": q[2],
                    "paper": value,
                    "paper_percentile": 100 * float(np.mean(v <= value)) if v.size else math.nan,
                }
            )
    return pd.DataFrame(rows)


def format_paper_percentiles(frame: Any, by: Sequence[str]) -> list[str]:
    """The table :func:`paper_percentiles` returns, one block per group."""
    lines = []
    for key, group in frame.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        lines.append(
            "\n"
            + ", ".join(
                f"{k} = {v:g}" if isinstance(v, float) else f"{v}" for k, v in zip(by, key, strict=True)
            )
            + f" ({group['n'].iloc[0]} seas)"
        )
        lines.append(f"  {'metric':<22} {'median [5 %, 95 %]':>32} {'paper':>10} {'percentile':>10}")
        for _, r in group.iterrows():
            lines.append(
                f"  {r['metric']:<22} {_g(r['median']) + ' [' + _g(r['q05']) + ', ' + _g(r['q95']) + ']':>32} "
                f"{_g(r['paper']):>10} {r['paper_percentile']:>9.0f}%"
            )
    return lines
