"""Operational limit diagrams and workability, the way offshore lifts are planned.

A campaign over a grid of significant wave height Hs (``ship.hs``) and peak period Tp
(``ship.tp``) gives, per controller and heading, the probability that a run exceeds the
campaign's limits in each (Hs, Tp) cell (:func:`limit_diagram`). The *limiting Hs* at a Tp is
the largest Hs of the grid up to which every cell's probability is at most the acceptable
probability (NaN when already the smallest Hs is not acceptable): the sea states below it are
the operation's weather window. A cell's probability is a share of its runs, and few runs say
little (none of 10 exceeding is P <= 0.28 with 95 % confidence): the *confident limiting Hs*
takes each cell's Wilson upper bound instead (the top of its two-sided 95 % interval, so a
one-sided bound at 97.5 %), the largest Hs up to which the runs show the
probability acceptable with 95 % confidence (it needs 35 runs a cell without an exceedance to
show P <= 0.1).

*Workability* (:func:`workability`) is the share of time a site's sea allows the operation:
the occurrences of a wave scatter diagram (:func:`read_scatter`) whose Hs is at most the
limiting Hs at its Tp, over all occurrences. Between the diagram's Tp values the limiting Hs is
interpolated linearly (a Tp with no acceptable Hs counts as a limit of 0); a scatter column
outside the diagram's Tp range counts as not workable, since nothing was computed there.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..config import ScenarioError
from .statistics import exceeded, wilson_interval

__all__ = [
    "LimitDiagram",
    "limit_diagram",
    "limiting_hs",
    "read_scatter",
    "Scatter",
    "workability",
    "HS_AXIS",
    "TP_AXIS",
    "HEADING_AXIS",
    "EXAMPLE_SCATTER",
]

HS_AXIS, TP_AXIS, HEADING_AXIS = "ship.hs", "ship.tp", "ship.heading_deg"
EXAMPLE_SCATTER = Path(__file__).resolve().parent.parent / "data" / "example_wave_scatter.csv"
"""An illustrative scatter diagram made by the project (``examples/make_wave_scatter.py``), not a
measured site; a campaign names it with ``scatter = "example"``."""


@dataclass(frozen=True)
class LimitDiagram:
    """One controller's diagram at one value of each other grid axis (``where``: (axis, value)
    pairs, e.g. the heading): ``probability[i, j]`` of exceeding the limits at ``hs[i]``,
    ``tp[j]`` over ``runs[i, j]`` runs, ``limit[j]``, the limiting Hs at ``tp[j]``, and the same
    on each cell's 95 % Wilson upper bound (``probability_high``, ``confident_limit``)."""

    label: str
    where: tuple[tuple[str, Any], ...]
    hs: np.ndarray
    tp: np.ndarray
    probability: np.ndarray
    runs: np.ndarray
    limit: np.ndarray
    acceptable: float
    probability_high: np.ndarray
    confident_limit: np.ndarray

    @property
    def heading(self) -> float:
        """The ``ship.heading_deg`` of the diagram (NaN if that is not a grid axis)."""
        return float(dict(self.where).get(HEADING_AXIS, math.nan))


def limiting_hs(hs: ArrayLike, probability: Any, acceptable: float) -> np.ndarray:
    """Per column of ``probability`` (rows: ascending ``hs``), the largest hs up to which every
    probability is <= acceptable; NaN where the first row already exceeds it."""
    levels = np.asarray(hs, dtype=float)
    p = np.asarray(probability, dtype=float)
    ok = np.cumprod(p <= acceptable, axis=0).astype(bool)  # acceptable from the smallest Hs up to this one
    count = ok.sum(axis=0)
    limit: np.ndarray = np.where(count > 0, levels[np.maximum(count - 1, 0)], math.nan)
    return limit


def limit_diagram(
    table: Any, limits: dict[str, float], acceptable: float, by: Sequence[str] = ()
) -> list[LimitDiagram]:
    """The diagrams of a campaign with ``ship.hs`` and ``ship.tp`` grid axes: one per label and
    per value of each other grid axis in ``by`` (the heading, a gain, a mass: a diagram pools
    only the repetitions, and any random axes)."""
    for axis in (HS_AXIS, TP_AXIS):
        if axis not in table.columns:
            raise ScenarioError(
                "limit diagram", [f"needs a campaign.grid axis {axis!r} (the campaign has none)"]
            )
    work = table.assign(_bad=exceeded(table, limits))
    hs = np.sort(work[HS_AXIS].unique())
    tp = np.sort(work[TP_AXIS].unique())
    others = [a for a in by if a not in (HS_AXIS, TP_AXIS)]
    out = []
    for key, part in work.groupby(["label", *others], sort=False):
        key = key if isinstance(key, tuple) else (key,)
        label, where = key[0], tuple(zip(others, key[1:], strict=True))
        grouped = part.groupby([HS_AXIS, TP_AXIS])["_bad"].agg(["sum", "count"])
        p = np.full((hs.size, tp.size), math.nan)
        n = np.zeros((hs.size, tp.size), dtype=int)
        for (h, t), row in grouped.iterrows():
            i, j = np.searchsorted(hs, h), np.searchsorted(tp, t)
            p[i, j], n[i, j] = row["sum"] / row["count"], row["count"]
        high = np.where(n > 0, wilson_interval(np.nan_to_num(p) * n, np.maximum(n, 1))[1], math.nan)
        out.append(
            LimitDiagram(
                str(label),
                where,
                hs,
                tp,
                p,
                n,
                limiting_hs(hs, p, acceptable),
                acceptable,
                high,
                limiting_hs(hs, high, acceptable),
            )
        )
    return out


@dataclass(frozen=True)
class Scatter:
    """A wave scatter diagram: ``occurrence[i, j]`` of sea states with Hs ``hs[i]`` (m) and Tp
    ``tp[j]`` (s), as counts or shares (only the proportions matter)."""

    hs: np.ndarray
    tp: np.ndarray
    occurrence: np.ndarray
    source: str = ""


def read_scatter(path: str | Path) -> Scatter:
    """Reads a scatter CSV: ``#`` lines are comments; the first row is any label and then the Tp
    bin centres in s; each further row is an Hs bin centre in m and then the occurrences, >= 0::

        # Hs (m) down, Tp (s) across: hours per year
        hs/tp, 5, 7, 9
        0.5, 120, 310, 80
        1.5, 40, 260, 150
    """
    path = Path(path)
    source = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = [r for r in csv.reader(line for line in f if not line.lstrip().startswith("#")) if r]
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(source, [f"cannot be read: {e}"]) from None
    problems = []
    if len(rows) < 2 or len(rows[0]) < 2:
        raise ScenarioError(
            source,
            ["a scatter needs a header row of Tp values and at least one row of an Hs and occurrences"],
        )

    def number(text: str, where: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            problems.append(f"{where} = {text!r}: must be a finite number")
        return v

    tp = np.array([number(v, f"row 1, column {j + 2} (Tp)") for j, v in enumerate(rows[0][1:])])
    hs, occ = [], []
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(rows[0]):
            problems.append(f"row {i} has {len(row)} values; the header has {len(rows[0])}")
            continue
        hs.append(number(row[0], f"row {i}, column 1 (Hs)"))
        occ.append([number(v, f"row {i}, column {j + 2}") for j, v in enumerate(row[1:])])
    if problems:
        raise ScenarioError(source, problems)
    o = np.array(occ, dtype=float)
    h = np.array(hs)
    with np.errstate(over="ignore"):
        total = float(o.sum())
    if np.any(o < 0) or not total > 0:
        problems.append("occurrences must be >= 0 and not all zero")
    elif not math.isfinite(total):
        problems.append(
            f"the occurrences add up to {total!r}: their total must be finite (give counts, shares or hours)"
        )
    if np.any(np.diff(tp) <= 0) or np.any(np.diff(h) <= 0) or np.any(tp <= 0) or np.any(h <= 0):
        problems.append("Tp (header) and Hs (first column) must be > 0 and increasing")
    if problems:
        raise ScenarioError(source, problems)
    return Scatter(h, tp, o, source)


def workability(diagram: LimitDiagram, scatter: Scatter, confident: bool = False) -> float:
    """The share of the scatter's occurrences that the diagram's limiting Hs allows (its
    confident limiting Hs with ``confident``)."""
    chosen = diagram.confident_limit if confident else diagram.limit
    limit = np.where(np.isnan(chosen), 0.0, chosen)
    at = np.interp(scatter.tp, diagram.tp, limit)
    inside = (scatter.tp >= diagram.tp[0]) & (scatter.tp <= diagram.tp[-1])
    allowed = (scatter.hs[:, None] <= at[None, :] + 1e-12) & inside[None, :]
    return float(scatter.occurrence[allowed].sum() / scatter.occurrence.sum())
