"""What a campaign's runs say: distributions per group, probabilities of exceeding limits with
confidence intervals, and paired comparisons of controllers on the same seas.

Every function takes the runs' table (:func:`~offshore_crane.campaign.read_results`, one row per
run) and returns a pandas DataFrame.

* Distributions (:func:`summary`) are over the runs that finished (completed, or ended at a
  landing's touchdown: :data:`~offshore_crane.results.FINISHED`); ``n`` counts them.
* Probabilities of exceedance (:func:`exceedance`) are over every run: a run that did not
  complete, or whose metric is NaN (residual sway of a run that ended before arrival, say),
  counts as exceeding, since the operation did not demonstrably stay within its limits.
  The interval is Wilson's score interval, which keeps its coverage near p = 0 and 1 where
  the normal approximation fails (and is what an analyst would compute with statsmodels'
  ``proportion_confint(method="wilson")``).
* Paired comparisons (:func:`compare`) pair the runs of two controllers that met the same sea
  (same cell and repetition), within each group of ``by`` (a ``controller.*`` grid axis, whose
  cells meet the same seas with other gains). The median difference has the distribution-free
  interval of the binomial order statistics; the test is scipy's Wilcoxon signed-rank test.
  Pairs that would meet one sea twice are refused, and the seas a controller did not finish
  are counted (they cannot be in the pairs: they have no metrics).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._core import InvalidInputError
from ..results import FINISHED, METRICS

__all__ = [
    "summary",
    "exceedance",
    "compare",
    "wilson_interval",
    "median_interval",
    "group_columns",
    "QUANTILES",
]

QUANTILES = (0.05, 0.5, 0.95)


def group_columns(table: Any, grid_axes: Sequence[str]) -> list[str]:
    """The default grouping: the controller (``label``) and each grid axis. Random axes are
    pooled (each of their values is a cell of its own)."""
    return ["label"] + [a for a in grid_axes if a in table.columns]


def wilson_interval(k: Any, n: Any, confidence: float = 0.95) -> tuple[Any, Any]:
    """Wilson's score interval for k successes in n trials (arrays broadcast)."""
    from scipy.stats import norm

    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    z = norm.ppf(0.5 + confidence / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denominator = 1 + z**2 / n
        centre = (p + z**2 / (2 * n)) / denominator
        half = z / denominator * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


def median_interval(values: Any, confidence: float = 0.95) -> tuple[float, float]:
    """A distribution-free interval for the median: ``[x_(j), x_(n+1-j)]`` of the sorted values,
    with the largest j for which ``P(Binomial(n, 1/2) < j) <= (1 - confidence) / 2``; its
    coverage is at least ``confidence``. NaN for fewer than 6 values (no such j at 95 %)."""
    from scipy.stats import binom

    x = np.sort(np.asarray(values, dtype=float))
    n = len(x)
    alpha = 1 - confidence
    j = 0
    while j + 1 <= n // 2 and binom.cdf(j, n, 0.5) <= alpha / 2:
        j += 1
    if j == 0:
        return math.nan, math.nan
    return float(x[j - 1]), float(x[n - j])


def _check_columns(table: Any, names: Sequence[str], what: str) -> None:
    """An InvalidInputError naming the columns a table lacks (a campaign's columns are its
    identity, axes, status and metrics)."""
    missing = [n for n in names if n not in table.columns]
    if missing:
        raise InvalidInputError(
            f"{what} = {list(names)!r}: the table has no column {', '.join(map(repr, missing))}; its columns are "
            + ", ".join(map(str, table.columns))
        )


def summary(table: Any, by: Sequence[str] | None = None, metrics: Sequence[str] = METRICS) -> Any:
    """Per group and metric, over the completed runs: n, mean, std (n - 1), the 5, 50 and 95 %
    quantiles (numpy's default, linear interpolation: the runs' spread), and the median's 95 %
    distribution-free interval (``median_low``, ``median_high``: how well the runs fix the
    median; NaN below 6 runs)."""
    import pandas as pd

    by = list(by) if by is not None else ["label"]
    _check_columns(table, by, "by")
    _check_columns(table, metrics, "metrics")
    rows = []
    for key, group in table.groupby(by, sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        ok = group[group["status"].isin(FINISHED)]
        for m in metrics:
            v = ok[m].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            q = np.quantile(v, QUANTILES) if v.size else [math.nan] * 3
            low, high = median_interval(v)
            rows.append(
                {
                    **dict(zip(by, key, strict=True)),
                    "metric": m,
                    "runs": len(group),
                    "n": int(v.size),
                    "mean": float(v.mean()) if v.size else math.nan,
                    "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
                    "q05": float(q[0]),
                    "median": float(q[1]),
                    "q95": float(q[2]),
                    "median_low": low,
                    "median_high": high,
                }
            )
    return pd.DataFrame(rows)


def exceeded(table: Any, limits: dict[str, float]) -> Any:
    """Per run, whether it exceeded any limit (or did not complete, or has a NaN metric)."""
    bad = ~table["status"].isin(FINISHED)
    for m, limit in limits.items():
        v = table[m].to_numpy(dtype=float)
        bad = bad | ~(v <= limit)
    return bad


def exceedance(
    table: Any, limits: dict[str, float], by: Sequence[str] | None = None, confidence: float = 0.95
) -> Any:
    """Per group: the probability that a run exceeds each limit and any of them, with Wilson
    intervals (``p_any``, ``p_any_low``, ``p_any_high``; ``p_<metric>`` and its interval)."""
    import pandas as pd

    by = list(by) if by is not None else ["label"]
    _check_columns(table, by, "by")
    _check_columns(table, list(limits), "limits")
    work = table.copy()
    work["_any"] = exceeded(table, limits)
    for m, limit in limits.items():
        work[f"_{m}"] = exceeded(table, {m: limit})
    rows = []
    for key, group in work.groupby(by, sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        n = len(group)
        row: dict[str, Any] = {**dict(zip(by, key, strict=True)), "n": n}
        for name, column in [("any", "_any")] + [(m, f"_{m}") for m in limits]:
            k = int(group[column].sum())
            lo, hi = wilson_interval(k, n, confidence)
            row.update({f"p_{name}": k / n, f"p_{name}_low": float(lo), f"p_{name}_high": float(hi)})
        rows.append(row)
    return pd.DataFrame(rows)


def paired_runs(table: Any, first: str, second: str) -> tuple[Any, Any, Any]:
    """The completed runs of two controllers indexed by (cell, repetition), and the pairs both
    have. Raises if a label is unknown or the pairs did not meet the same sea (``paired =
    false``: a paired test would then be wrong)."""
    from ..config import ScenarioError

    labels = list(dict.fromkeys(table["label"]))
    for label in (first, second):
        if label not in labels:
            raise ScenarioError(
                "compare",
                [f"label {label!r} is not in the table; its labels: {', '.join(map(repr, labels))}"],
            )
    a = table[(table["label"] == first) & (table["status"].isin(FINISHED))].set_index(["cell", "repetition"])
    b = table[(table["label"] == second) & (table["status"].isin(FINISHED))].set_index(["cell", "repetition"])
    pairs = a.index.intersection(b.index)
    if (
        "seed" in table.columns
        and not (a.loc[pairs, "seed"].to_numpy() == b.loc[pairs, "seed"].to_numpy()).all()
    ):
        raise ScenarioError(
            "compare",
            [
                (
                    f"{first!r} and {second!r} did not meet the same seas (the campaign has paired = false): a paired "
                    "comparison needs paired = true"
                )
            ],
        )
    return a, b, pairs


def compare(
    table: Any,
    first: str,
    second: str,
    metrics: Sequence[str] = METRICS,
    confidence: float = 0.95,
    by: Sequence[str] = (),
) -> Any:
    """Controller ``first`` against ``second`` on the seas both met (pairs with the same cell
    and repetition, both completed, both metrics finite), within each group of the ``by``
    columns (one set of rows per group, with its values). A ``controller.*`` grid axis belongs
    in ``by``: its cells meet the same seas with other gains, and a controller without the key
    meets each sea once per cell; pooled, they would count one sea several times (refused: a
    seed that recurs among the pairs) and mix the gain sets. Per metric (all are
    smaller-is-better):

    * ``difference_median`` and its interval (``_low``, ``_high``) of ``d = second - first``:
      positive when ``first`` does better;
    * ``improvement_median``: the median of ``d / second`` (the share by which ``first`` lowers it);
    * ``first_wins``, ``second_wins``: the share of seas where each is strictly lower;
    * ``wilcoxon_p``: the two-sided p-value of scipy's Wilcoxon signed-rank test of d (NaN for
      fewer than 2 pairs or all differences zero);
    * ``seas``: the seas both met; ``first_unfinished``, ``second_unfinished``: how many of
      them each did not finish (diverged, stopped): not in the pairs, and not wins or losses.
    """
    import pandas as pd

    by = list(by)
    _check_columns(table, metrics, "metrics")
    _check_columns(table, by, "by")
    if not by:
        return pd.DataFrame(_compare_group(table, first, second, metrics, confidence))
    # The labels and the pairing checked on the whole table first: an unknown label is named
    # against all of the table's, not one group's.
    paired_runs(table, first, second)
    frames = []
    for key, group in table.groupby(by, sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        rows = _compare_group(group, first, second, metrics, confidence)
        frames.append(pd.DataFrame([{**dict(zip(by, key, strict=True)), **r} for r in rows]))
    return pd.concat(frames, ignore_index=True)


def _compare_group(
    table: Any, first: str, second: str, metrics: Sequence[str], confidence: float
) -> list[dict[str, Any]]:
    """:func:`compare`'s rows for one group."""
    from scipy.stats import wilcoxon

    a, b, pairs = paired_runs(table, first, second)
    if "seed" in table.columns:
        seeds = a.loc[pairs, "seed"]
        if seeds.duplicated().any():
            repeated = seeds[seeds.duplicated(keep=False)]
            axes = [c for c in table.columns if str(c).startswith("controller.")]
            raise InvalidInputError(
                f"compare({first!r}, {second!r}): {repeated.nunique()} seas recur among the {len(pairs)} pairs "
                f"(seed {repeated.iloc[0]} in cells {sorted(set(repeated.index.get_level_values('cell')))}), so "
                "pooled they would count as independent seas: compare within the cells of the controller "
                f"axes, by={axes or ['<the axis>']!r}"
            )
    met = (
        table[table["label"] == first]
        .set_index(["cell", "repetition"])
        .index.intersection(table[table["label"] == second].set_index(["cell", "repetition"]).index)
    )
    unfinished = {
        name: int(
            (
                ~table[table["label"] == label]
                .set_index(["cell", "repetition"])
                .loc[met, "status"]
                .isin(FINISHED)
            ).sum()
        )
        for name, label in (("first_unfinished", first), ("second_unfinished", second))
    }
    rows = []
    for m in metrics:
        x, y = a.loc[pairs, m].to_numpy(dtype=float), b.loc[pairs, m].to_numpy(dtype=float)
        keep = np.isfinite(x) & np.isfinite(y)
        d = y[keep] - x[keep]
        n = int(d.size)
        lo, hi = median_interval(d, confidence)
        with np.errstate(invalid="ignore", divide="ignore"):
            relative = d / y[keep]
        p = math.nan
        if n >= 2 and np.any(d != 0):
            p = float(wilcoxon(d).pvalue)
        rows.append(
            {
                "metric": m,
                "first": first,
                "second": second,
                "pairs": n,
                "difference_median": float(np.median(d)) if n else math.nan,
                "difference_low": lo,
                "difference_high": hi,
                "improvement_median": float(np.median(relative[np.isfinite(relative)]))
                if np.isfinite(relative).any()
                else math.nan,
                "first_wins": float(np.mean(d > 0)) if n else math.nan,
                "second_wins": float(np.mean(d < 0)) if n else math.nan,
                "wilcoxon_p": p,
                "seas": len(met),
                **unfinished,
            }
        )
    return rows
