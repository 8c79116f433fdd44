"""Tuning a controller's gains over many seas: :func:`tune`.

The gains of TP-SMC, ASMC or TP-PD are searched by scipy's differential evolution within
bounds (by default the ranges the stability conditions of ``docs/control.md`` leave, e.g.
k1 > 0 and k2 < 0 for TP-SMC's surface). Each generation's whole population meets every
training scenario in one parallel batch in Rust (``vectorized``), and the controller's own
gains are put in the first population, so the result is never worse on the training set than
where it started. The tuned and the initial controller are then evaluated on held-out
scenarios (other seas), reported separately: a gain set that only fits its training seas
shows there.

The objective is a weighted sum of mean metrics over the scenarios (``weights``; by default the
placement after arrival, ``rmse_after_arrival_x + rmse_after_arrival_y``, plus 10 m/rad times
the residual sway, a sway's displacement at a 10 m rope), with a penalty of 1000 for a run
that diverges or has a NaN metric, and of 1000 times the excess for a peak force beyond
``force_limits``. A run whose weighted sum is not finite counts as a run that failed. The
penalty is 1000, or 1000 times the initial controller's worst finite run where that is larger
(weights on forces in N give sums of 1e5): a failed or overflowing run then ranks below every
run that works, whatever the weights' scale.

With ``objective = "relative"`` each run's metric is taken against the initial controller's in the
same scenario: the weighted mean of ``log(max(m, f) / max(m0, f))`` (the weights > 0; by default
1 on each metric of :data:`DEFAULT_WEIGHTS`: its 10 m/rad is a unit, not a preference), the floor
``f`` a hundredth of the initial controller's median of that metric over the set and at least its
:data:`RESOLUTION` (where its own run failed, m0 is that median). Every sea then counts alike, the mildest as much as the
roughest (an absolute sum is led by the rough seas' metres); the initial controller scores 0
where its runs complete, and -0.1 is a weighted geometric mean about 10 % smaller. A failed run
costs :data:`PENALTY`, a peak force over its limit PENALTY times its relative excess. The floor
bounds how much one metric can improve, log(100) = 4.6 (getting worse is not bounded): a metric
the initial controller already holds near zero (the rope's RMSE on an exact model) can still
lead it.
If the search ends worse on the training set than where it started (it cannot with the start in
the first population, but bounds as wide as 1e-300 to 1e300 lose the start's last digits in
differential evolution's scaling), the initial gains are returned.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._core import InvalidInputError
from ..config.schema import Check, Invalid, Reader, integer, number, text
from ..control import (
    ASMC,
    DPF,
    HSMC,
    LQI,
    MPC,
    STSMC,
    TPPD,
    TPSMC,
    CoreController,
    field_of,
    is_core_controller,
)
from ..io.progress import Progress
from ..results import METRIC_UNITS, METRICS
from ..runs import describe, simulate_batch
from ..scenario import Scenario

__all__ = [
    "tune",
    "minimize",
    "Minimum",
    "objective_of",
    "failure_penalty",
    "TuningResult",
    "DEFAULT_BOUNDS",
    "DEFAULT_WEIGHTS",
    "PENALTY",
    "OBJECTIVES",
    "relative_objective_of",
    "relative_reference",
    "check_weights",
    "effective_weights",
]

Controller = CoreController

DEFAULT_WEIGHTS = {
    "rmse_after_arrival_x": 1.0,
    "rmse_after_arrival_y": 1.0,
    "residual_lateral_sway": 10.0,
    "residual_longitudinal_sway": 10.0,
}
"""The default objective's weights (m, and m/rad for the sway)."""
OBJECTIVES = ("absolute", "relative")
"""How the metrics enter the objective: as they are, or against the initial controller's in the
same scenario (the module docs)."""
RELATIVE_FLOOR = 0.01
"""The relative objective's floor under a metric, as a share of the initial controller's median
of it over the set: a metric the initial controller nearly zeroes (the rope's RMSE with an exact
model) is not a ratio to noise."""
RESOLUTION = {"m": 1e-9, "rad": 1e-9, "N": 1e-3, "J": 1.0, "s": 1e-3}
"""The relative objective's absolute floor under a metric, by its unit (``results.METRIC_UNITS``):
a metric whose median is round-off (a force on an axis the move never drives, 1e-12 N) is no ratio
either."""
PENALTY = 1000.0
"""Added for a run that diverges or whose weighted metric is NaN or infinite (at least; see
:func:`failure_penalty`)."""

TUNING_DIR = Path(__file__).resolve().parent.parent / "tunings"
"""Where the shipped tuning files live (``offshore-crane tune NAME`` names one without a path)."""

MIN_FORCE_LIMIT = 1.0
"""The smallest force a limit is divided by, N: an initial run that used almost no force on an
axis (1e-300 N) would make p / limit overflow."""

_SMC = {
    "lambda_gains[0]": (0.2, 5.0),
    "lambda_gains[1]": (0.2, 5.0),
    "lambda_gains[2]": (0.2, 5.0),
    "k1": (0.5, 60.0),
    "k2": (-60.0, -0.5),
    "boundary_layer": (0.002, 0.2),
}
DEFAULT_BOUNDS: dict[type, dict[str, tuple[float, float]]] = {
    TPSMC: {
        **_SMC,
        "switching_gain[0]": (500.0, 20000.0),
        "switching_gain[1]": (500.0, 20000.0),
        "switching_gain[2]": (500.0, 20000.0),
    },
    ASMC: {**_SMC, "gamma[0]": (10.0, 1000.0), "gamma[1]": (10.0, 1000.0), "gamma[2]": (10.0, 2000.0)},
    TPPD: {
        "kp[0]": (1e3, 3e5),
        "kp[1]": (1e3, 3e5),
        "kd[0]": (1e3, 3e5),
        "kd[1]": (1e3, 3e5),
        "ku1": (-2e6, 0.0),
        "ku2": (-2e6, 2e6),
    },
    STSMC: {
        **{k: v for k, v in _SMC.items() if k != "boundary_layer"},
        "alpha[0]": (2e3, 2e5),
        "alpha[1]": (2e3, 2e5),
        "beta[0]": (1e3, 1e5),
        "beta[1]": (1e3, 1e5),
    },
    LQI: {
        "horizontal_position_weight": (10.0, 1e4),
        "horizontal_velocity_weight": (0.0, 1e3),
        "horizontal_integral_weight": (1.0, 1e4),
        "sway_weight": (1e2, 1e6),
        "sway_rate_weight": (0.0, 1e5),
        "horizontal_force_weight": (1e-10, 1e-8),
    },
    HSMC: {
        "alpha": (0.05, 3.0),
        "lambda_gains[0]": (0.05, 2.0),
        "lambda_gains[1]": (0.05, 2.0),
        "sway_gain": (2.5, 15.0),
        "reaching_rate[0]": (0.5, 10.0),
        "reaching_rate[1]": (0.5, 10.0),
    },
    DPF: {
        "gain": (0.05, 1.5),
        "delay_phase": (0.2, 3.0),
        "servo_frequency[0]": (1.0, 10.0),
        "servo_frequency[1]": (1.0, 10.0),
        "servo_damping": (0.3, 2.0),
    },
    MPC: {
        "position_weight[0]": (10.0, 1e4),
        "position_weight[1]": (10.0, 1e4),
        "velocity_weight[0]": (0.0, 1e3),
        "velocity_weight[1]": (0.0, 1e3),
        "sway_weight": (0.0, 1e6),
        "sway_rate_weight": (0.0, 1e5),
        "force_weight[0]": (1e-10, 1e-8),
        "force_weight[1]": (1e-10, 1e-8),
    },
}
"""The search ranges by controller: inside the stability conditions (TP-SMC, ASMC and ST-SMC
need lambda > 0, k1 > 0, k2 < 0, K > 0, mu > 0; TP-PD's k_u1 < 0 on the derived model; HSMC
alpha > 0 and c2 > c1 > 0, which its ranges keep apart (c1 at most 2, c2 at least 2.5); LQI any weights its validation accepts, its Riccati design being
stable by construction; the MPC its cost weights, not its limits, horizon or budget, which are the
drives' and the firmware's; DPF its gain, its delay's phase inside (0, pi), where sin > 0 damps,
and its horizontal servo). LQI's and ST-SMC's are searched on the horizontal axes only, as the
others' mostly are."""
_TUNABLE = ", ".join(law.__name__ for law in DEFAULT_BOUNDS)
"""The laws that have search ranges, for messages."""

_GAIN = re.compile(r"([a-z_0-9]+)(?:\[(\d)\])?")


def _canonical(key: str) -> str:
    """A gain's key in the dataclass's terms: the scenario file's ``lambda[0]`` is
    ``lambda_gains[0]`` (both are accepted)."""
    m = _GAIN.fullmatch(key)
    if not m:
        return key
    return field_of(m.group(1)) + (f"[{m.group(2)}]" if m.group(2) is not None else "")


def _get(controller: Controller, key: str) -> float:
    m = _GAIN.fullmatch(_canonical(key))
    if not m or not hasattr(controller, m.group(1)) or m.group(1) in ("model", "name"):
        names = _gain_names(controller)
        # The files' spelling beside the dataclass's where they differ (the only one: lambda).
        field = field_of("lambda")
        spelled = any(n == field or n.startswith(field + "[") for n in names)
        raise InvalidInputError(
            f"gain {key!r} is not allowed: {type(controller).__name__} has no such gain; its gains are "
            + ", ".join(names)
            + (f" ({field} is a scenario file's lambda: either is read)" if spelled else "")
        )
    value = getattr(controller, m.group(1))
    if m.group(2) is not None:
        if not isinstance(value, tuple) or int(m.group(2)) >= len(value):
            raise InvalidInputError(f"gain {key!r} is not allowed: {m.group(1)} is not a list of that length")
        value = value[int(m.group(2))]
    elif isinstance(value, tuple):
        raise InvalidInputError(
            f"gain {key!r} is not allowed: {m.group(1)} has {len(value)} values; name one, e.g. {key}[0]"
        )
    return float(value)


def _gain_names(controller: Controller) -> list[str]:
    """The keys a gain of ``controller`` is named by (``k1``, ``lambda_gains[0]``, ...)."""
    names: list[str] = []
    if not is_dataclass(controller):
        return names
    for f in fields(controller):
        if f.name in ("model", "name"):
            continue
        value = getattr(controller, f.name)
        names += [f"{f.name}[{i}]" for i in range(len(value))] if isinstance(value, tuple) else [f.name]
    return names


def with_gains(controller: Controller, gains: dict[str, float]) -> Controller:
    """The controller with some gains changed (``"k1"``, ``"switching_gain[1]"``)."""
    changes: dict[str, Any] = {}
    for key, value in gains.items():
        _get(controller, key)
        m = _GAIN.fullmatch(_canonical(key))
        assert m is not None
        name, index = m.group(1), m.group(2)
        if index is None:
            changes[name] = float(value)
        else:
            current = list(changes.get(name, getattr(controller, name)))
            current[int(index)] = float(value)
            changes[name] = tuple(current)
    return replace(controller, **changes)


def failure_penalty(results: Sequence[Any], weights: dict[str, float]) -> float:
    """What a failed run costs: :data:`PENALTY`, or PENALTY times the largest finite weighted
    sum of ``results`` (the initial controller's runs) where that is larger."""
    worst = 1.0
    for r in results:
        if r.complete:
            m = r.metrics()
            with np.errstate(over="ignore"):
                value = sum(w * getattr(m, k) for k, w in weights.items())
            if math.isfinite(value):
                worst = max(worst, abs(value))
    return PENALTY * worst


def objective_of(
    results: Sequence[Any],
    weights: dict[str, float],
    force_limits: Sequence[Any] | None = None,
    penalty: float = PENALTY,
) -> float:
    """The objective of one controller's runs (see the module docs). ``force_limits`` is one
    triple [fx, fy, fl] for every run, or one triple per run; ``penalty`` what a failed run
    costs (:func:`failure_penalty`)."""
    total = 0.0
    per_run = force_limits is not None and _per_run(force_limits, results)
    for i, r in enumerate(results):
        limits = force_limits[i] if per_run and force_limits is not None else force_limits
        # A run's limits may be None (no limit: the initial controller's own run did not finish).
        if not r.complete:
            total += penalty
            continue
        m = r.metrics()
        with np.errstate(over="ignore"):
            value = sum(w * getattr(m, k) for k, w in weights.items())
        total += value if math.isfinite(value) else penalty  # an overflow is a failure, not a number
        total += _force_penalty(m, limits, penalty)
    return total / max(len(results), 1)


def _per_run(force_limits: Sequence[Any], results: Sequence[Any]) -> bool:
    """Whether ``force_limits`` is one triple per run (else one triple for all)."""
    return len(force_limits) == len(results) and all(
        lim is None or isinstance(lim, (tuple, list, np.ndarray)) for lim in force_limits
    )


def _force_penalty(m: Any, limits: Sequence[float] | None, penalty: float) -> float:
    """``penalty`` times each peak force's relative excess over its limit (None: no limit)."""
    if limits is None:
        return 0.0
    total = 0.0
    for p, lim in zip((m.max_fx, m.max_fy, m.max_fl), limits, strict=False):
        if lim > 0:
            total += penalty * max(0.0, p / max(lim, MIN_FORCE_LIMIT) - 1.0)
        elif p > 0:
            total += penalty  # a limit of 0 N (the initial run used no force there): any force exceeds it
    return total


def effective_weights(weights: dict[str, float] | None, objective: str = "absolute") -> dict[str, float]:
    """The weights a search scores with: ``weights`` itself, or for None the default metrics,
    each with weight 1 for the relative objective and :data:`DEFAULT_WEIGHTS` for the
    absolute one."""
    if weights is None:
        return dict.fromkeys(DEFAULT_WEIGHTS, 1.0) if objective == "relative" else dict(DEFAULT_WEIGHTS)
    return dict(weights)


def check_weights(weights: dict[str, float], objective: str = "absolute") -> None:
    """Refuses a weight on an unknown metric, one that is not a finite real number, a negative one
    (every metric is smaller-is-better: a negative weight rewards a worse run), with the relative
    objective one that is not above 0 (its log ratios), and weights that are all 0 (nothing to
    minimize).

    Raises
    ------
    InvalidInputError
        Naming the metric, the weight and what is allowed.
    """
    for k, w in weights.items():
        if k not in METRICS:
            raise InvalidInputError(
                f"weights[{k!r}] is not allowed: not a metric; the metrics are {', '.join(METRICS)}"
            )
        if isinstance(w, bool) or not isinstance(w, numbers.Real) or not math.isfinite(float(w)):
            raise InvalidInputError(f"weights[{k!r}] = {w!r} is not allowed: must be a finite number")
        if objective == "relative" and not float(w) > 0:
            raise InvalidInputError(
                f"weights[{k!r}] = {w!r} is not allowed with objective = 'relative': must be above 0"
            )
        if float(w) < 0:
            raise InvalidInputError(
                f"weights[{k!r}] = {w!r} is not allowed: must be >= 0 (every metric is smaller-is-better, so a "
                "negative weight rewards a worse run)"
            )
    if not any(float(w) > 0 for w in weights.values()):
        raise InvalidInputError(
            f"weights = {weights!r} is not allowed: no weight is above 0, so every candidate scores 0; give one "
            "above 0 (or None for the defaults)"
        )


def relative_reference(
    initial: Sequence[Any], weights: dict[str, float], where: str = "the set"
) -> dict[str, float]:
    """The initial controller's median of each weighted metric over its completed runs of a set,
    which the relative objective floors and stands in with (the module docs).

    Raises
    ------
    InvalidInputError
        For a weight :func:`check_weights` refuses, no weights, no completed initial run in the
        set, or a metric whose median is not above its :data:`RESOLUTION` (no ratio weighs it);
        ``where`` names the set.
    """
    if not weights:
        raise InvalidInputError(
            "weights = {} is not allowed with objective = 'relative': give at least one metric"
        )
    check_weights(weights, "relative")
    reference = [r.metrics() for r in initial if r.complete]
    if not reference:
        raise InvalidInputError(
            f"objective = 'relative' has nothing to compare against in {where}: the initial controller "
            f"completed none of its {len(initial)} runs"
        )
    typical: dict[str, float] = {}
    for k in weights:
        own = [v for m in reference if math.isfinite(v := float(getattr(m, k)))]
        typical[k] = float(np.median(own)) if own else math.nan
        if not typical[k] > RESOLUTION[METRIC_UNITS[k]]:
            raise InvalidInputError(
                f"objective = 'relative' cannot weigh {k}: the initial controller's median of it over "
                f"{where} is {typical[k]!r} (must be above {RESOLUTION[METRIC_UNITS[k]]:g} "
                f"{METRIC_UNITS[k]}, its resolution); drop it from the weights or use 'absolute'"
            )
    return typical


def relative_objective_of(
    results: Sequence[Any],
    initial: Sequence[Any],
    weights: dict[str, float],
    force_limits: Sequence[Any] | None = None,
) -> float:
    """The relative objective (the module docs) of one controller's ``results`` against the
    ``initial`` controller's runs of the same scenarios, in the same order: per run the weighted
    mean of the metrics' log ratios, plus :data:`PENALTY` times each peak force's relative excess
    over ``force_limits`` (as :func:`objective_of` takes them); a run that fails, or has a
    metric that is not a number, costs :data:`PENALTY`.

    Raises
    ------
    InvalidInputError
        For unpaired runs, and as :func:`relative_reference`.
    """
    if len(results) != len(initial):
        raise InvalidInputError(
            f"relative_objective_of: {len(results)} runs against {len(initial)} initial ones: must be paired"
        )
    return _relative_score(results, initial, weights, force_limits, relative_reference(initial, weights))


def _relative_score(
    results: Sequence[Any],
    initial: Sequence[Any],
    weights: dict[str, float],
    force_limits: Sequence[Any] | None,
    typical: dict[str, float],
) -> float:
    """:func:`relative_objective_of` with the initial medians ``typical`` already taken (a search
    takes them once per set, not once per candidate)."""
    total_weight = sum(weights.values())
    per_run = force_limits is not None and _per_run(force_limits, results)
    total = 0.0
    for i, (r, r0) in enumerate(zip(results, initial, strict=True)):
        if not r.complete:
            total += PENALTY
            continue
        m, m0 = r.metrics(), r0.metrics() if r0.complete else None
        value = 0.0
        for k, w in weights.items():
            v = float(getattr(m, k))
            if math.isnan(v):
                value = math.nan
                break
            floor = max(RELATIVE_FLOOR * typical[k], RESOLUTION[METRIC_UNITS[k]])
            v0 = math.nan if m0 is None else float(getattr(m0, k))
            v0 = v0 if math.isfinite(v0) else typical[k]  # its own run failed: a typical one
            value += w * math.log(max(v, floor) / max(v0, floor))
        total += value / total_weight if math.isfinite(value) else PENALTY  # not a number: a failure
        limits = force_limits[i] if per_run and force_limits is not None else force_limits
        total += _force_penalty(m, limits, PENALTY)
    return total / max(len(results), 1)


@dataclass(frozen=True)
class TuningResult:
    """What :func:`tune` found: the tuned controller, and the objective of the initial and of
    the tuned controller on the training scenarios, the held-out seas and the held-out
    conditions (NaN without any), the best objective after each generation, and the number of
    runs."""

    controller: Controller
    initial: Controller
    gains: dict[str, float]
    train_initial: float
    train_tuned: float
    held_out_initial: float
    held_out_tuned: float
    history: tuple[float, ...]
    runs: int
    held_out_conditions_initial: float = math.nan
    held_out_conditions_tuned: float = math.nan
    population: int = 0
    """The candidates of each generation (differential evolution runs popsize per gain, at
    least 5)."""
    stopped: str = ""
    """Why the search stopped before ``maxiter`` generations (empty when it ran them all)."""


class Minimum(NamedTuple):
    """What :func:`minimize` found: the best point and its value, the best value after each
    generation, the candidates of a generation, and why the search stopped before ``maxiter``
    generations (empty when it ran them all)."""

    x: np.ndarray
    fun: float
    history: list[float]
    population: int
    stopped: str


Checkpoint = dict[str, Any]
"""A search after a generation, as JSON holds it: ``generation`` (how many are done),
``evaluations`` (every call of the objective so far: its candidates and their values, in call
order) and ``history`` (the best value after each generation)."""


def minimize(
    func: Callable[[np.ndarray], np.ndarray],
    bounds: Sequence[tuple[float, float]],
    *,
    x0: Sequence[float] | None = None,
    maxiter: int = 20,
    popsize: int = 8,
    seed: int = 0,
    progress: bool | None = None,
    checkpoint: Callable[[Checkpoint], None] | None = None,
    resume: Checkpoint | None = None,
) -> Minimum:
    """Differential evolution of a vectorized ``func`` (columns of x are candidates, returns one
    value per column) within ``bounds``; ``x0`` joins the first population. Returns the best
    point, its value, the best value after each generation, the population's size and why the
    search stopped early, if it did: every candidate of a generation scored the same (scipy's
    convergence test at ``tol = 0``).

    ``checkpoint`` is called with the search's state after every generation; ``resume`` (such a
    state) continues it. The search is replayed from its seed with the stored values in place of
    ``func`` (the same candidates come back, bit for bit, so no run is repeated), then goes on
    computing: the result is the uninterrupted search's to the bit. (Restarting scipy's solver
    from its last population instead would not be: it keeps a shuffled index between
    generations that its interface does not expose.)"""
    from scipy.optimize import differential_evolution

    done = int(resume.get("generation", 0)) if resume is not None else 0
    if done > maxiter:
        # Replaying fewer generations than were run would hand back an earlier search's best
        # as this one's, silently.
        raise InvalidInputError(
            f"resume: the checkpoint has run {done} generations and maxiter = {maxiter} asks for fewer: "
            f"give maxiter >= {done} to continue it, or start a new search"
        )
    evaluations: list[tuple[list[Any], list[float]]] = [
        (x, f) for x, f in (resume["evaluations"] if resume is not None else [])
    ]
    stored: dict[tuple[tuple[int, ...], bytes], np.ndarray] = {}
    for x, f in evaluations:
        key = np.asarray(x, dtype=float)
        stored[(key.shape, key.tobytes())] = np.asarray(f, dtype=float)
    history: list[float] = []
    bar = Progress(maxiter, "generation", "tuning", progress)

    def evaluate(x: np.ndarray) -> np.ndarray:
        key = np.ascontiguousarray(x, dtype=float)
        known = stored.get((key.shape, key.tobytes()))
        if known is not None:
            return np.array(known, dtype=float)
        values = np.asarray(func(x), dtype=float)
        evaluations.append((key.tolist(), values.tolist()))
        return values

    def callback(intermediate_result: Any) -> None:
        history.append(float(intermediate_result.fun))
        bar.update(1, f"best {intermediate_result.fun:.4g}")
        if checkpoint is not None:
            checkpoint({"generation": len(history), "evaluations": evaluations, "history": list(history)})

    try:
        r = differential_evolution(
            evaluate,
            bounds,
            x0=x0,
            maxiter=maxiter,
            popsize=popsize,
            rng=np.random.default_rng(seed),
            polish=False,
            vectorized=True,
            updating="deferred",
            tol=0.0,
            callback=callback,
        )
    finally:
        bar.close()
    stopped = (
        ""
        if len(history) >= maxiter
        else f"every candidate of generation {len(history)} scored the same ({r.message})"
    )
    return Minimum(np.asarray(r.x), float(r.fun), history, len(r.population), stopped)


def tune(
    controller: Controller,
    scenarios: Sequence[Scenario],
    *,
    gains: dict[str, tuple[float, float]] | None = None,
    held_out: Sequence[Scenario] = (),
    held_out_conditions: Sequence[Scenario] = (),
    weights: dict[str, float] | None = None,
    force_limits: str | Sequence[float | str] | None = None,
    maxiter: int = 20,
    popsize: int = 8,
    seed: int = 0,
    threads: int | None = None,
    progress: bool | None = None,
    force_tolerance: float = 0.0,
    checkpoint: Callable[[Checkpoint], None] | None = None,
    resume: Checkpoint | None = None,
    objective: str = "absolute",
) -> TuningResult:
    """Tunes ``controller``'s gains (``gains``: key to (low, high); default
    :data:`DEFAULT_BOUNDS` for its kind) to minimize the objective over ``scenarios`` (each run
    with the controller replaced; metrics only), and evaluates it on ``held_out`` (other seas
    of the training conditions) and on ``held_out_conditions`` (conditions it was not trained
    in), each reported apart.

    ``force_limits`` penalizes peak forces above [fx, fy, fl] (N), or, with ``"initial"``, above
    the initial controller's own peaks in the same scenario (no more force than it, sea by sea),
    each limit raised by the relative ``force_tolerance`` (>= 0). The three may mix: ``["initial",
    "initial", 2.5e5]`` holds the horizontal peaks to the initial controller's and the hoist to
    250 kN.

    ``objective`` is ``"absolute"`` (the weighted metrics as they are) or ``"relative"`` (each
    against the initial controller's in the same scenario; the module docs).

    ``checkpoint`` gets the search's state after every generation and ``resume`` continues from
    one (:func:`minimize`): ``offshore-crane tune --out DIR`` stores it, ``--resume`` reads it.

    Raises
    ------
    InvalidInputError
        For an unknown gain, bounds that are not low < high, initial gains outside them, no
        scenarios, an unknown ``objective``, or, with ``"relative"``, what
        :func:`relative_reference` refuses in any of the three sets (before the search).
    """
    if not (is_core_controller(controller) and type(controller) in DEFAULT_BOUNDS):
        raise InvalidInputError(f"controller = {controller!r} is not allowed: must be one of {_TUNABLE}")
    scenarios = [s.replace(record_every=0) for s in scenarios]
    held = [s.replace(record_every=0) for s in held_out]
    unseen = [s.replace(record_every=0) for s in held_out_conditions]
    if not scenarios:
        raise InvalidInputError("tune needs at least one training scenario")
    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective = {objective!r} is not allowed: must be one of {OBJECTIVES}")
    for option, given in (("maxiter", maxiter), ("popsize", popsize), ("seed", seed)):
        # The [tune] table's own checks, so that a call and a file accept the same numbers.
        check = TUNE_SCHEMA[option]
        assert check is not None
        try:
            check(int(given) if isinstance(given, np.integer) else given)
        except Invalid as e:
            raise InvalidInputError(f"{option} = {given!r} is not allowed: {e}") from None
    bounds = dict(gains if gains is not None else DEFAULT_BOUNDS[type(controller)])
    for key, pair in bounds.items():
        # Any two real numbers: a tuple, a list or a numpy array of them, numpy's scalars too.
        if not (
            isinstance(pair, (tuple, list, np.ndarray))
            and len(pair) == 2
            and all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in pair)
        ):
            raise InvalidInputError(
                f"gains[{key!r}] = {pair!r} is not allowed: must be (low, high), two finite numbers with low < high"
            )
        bounds[key] = (float(pair[0]), float(pair[1]))
    weights = effective_weights(weights, objective)
    check_weights(weights, objective)
    keys = list(bounds)
    x0 = []
    for key in keys:
        lo, hi = bounds[key]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InvalidInputError(
                f"gains[{key!r}] = {bounds[key]!r} is not allowed: must be finite (low, high) with low < high"
            )
        v = _get(controller, key)
        if not lo <= v <= hi:
            raise InvalidInputError(
                f"the controller's {key} = {v!r} lies outside its bounds {bounds[key]!r}: widen them"
            )
        # Each gain's allowed values are an interval: both ends of the bounds must be allowed,
        # else a candidate inside fails where scipy hides the reason ("map-like callable").
        for end in (lo, hi):
            try:
                describe(scenarios[0].replace(controller=with_gains(controller, {key: end})))
            except InvalidInputError as e:
                raise InvalidInputError(
                    f"gains[{key!r}] = {bounds[key]!r} is not allowed: {key} = {end!r} is not a valid gain ({e})"
                ) from None
        x0.append(v)
    runs = [0]
    spec = _limit_spec(force_limits)

    if (
        isinstance(force_tolerance, bool)
        or not isinstance(force_tolerance, (int, float))
        or not (math.isfinite(force_tolerance) and force_tolerance >= 0)
    ):
        raise InvalidInputError(
            f"force_tolerance = {force_tolerance!r} is not allowed: must be a finite number >= 0"
        )
    if force_tolerance and force_limits is None:
        raise InvalidInputError(
            "force_tolerance is given without force_limits: it raises the limits, so give them too"
        )

    # The initial controller's runs of each set, once: they give the penalty's scale, the peaks
    # of force_limits = "initial" and the initial objective.
    initial_of: dict[str, list[Any]] = {}

    def initial(cases: list[Scenario], which: str) -> list[Any]:
        if which not in initial_of:
            initial_of[which] = simulate_batch(
                [s.replace(controller=controller) for s in cases], threads=threads
            )
            runs[0] += len(cases)
        return initial_of[which]

    def peaks(results: list[Any]) -> list[tuple[float, ...]]:
        # Each scenario's limits: the initial controller's peak force there where the limit is
        # "initial" (no limit where its own run did not finish: nothing to hold the candidates
        # to), the fixed limit elsewhere; each raised by the tolerance.
        assert spec is not None
        scale = 1.0 + force_tolerance
        out: list[tuple[float, ...]] = []
        for r in results:
            m = r.metrics()
            own = (m.max_fx, m.max_fy, m.max_fl)
            ok = r.complete and all(math.isfinite(p) for p in own)
            out.append(
                tuple(
                    (p if ok else math.inf) * scale if limit == "initial" else float(limit) * scale
                    for p, limit in zip(own, spec, strict=True)
                )
            )
        return out

    penalty = failure_penalty(initial(scenarios, "train"), weights)
    # The relative objective's reference of every set, taken (and checked) before the search:
    # a set it cannot weigh is refused now, not found wanting after the search.
    references: dict[str, dict[str, float]] = {}
    if objective == "relative":
        for cases, which, name in (
            (scenarios, "train", "the training seas"),
            (held, "held", "the held-out seas"),
            (unseen, "unseen", "the held-out conditions"),
        ):
            if cases:
                references[which] = relative_reference(initial(cases, which), weights, name)

    def limits(cases: list[Scenario], which: str) -> Any:
        if spec is None:
            return None
        if "initial" not in spec:
            return [float(v) * (1.0 + force_tolerance) for v in spec]
        return peaks(initial(cases, which))

    def evaluate(candidates: list[Controller], cases: list[Scenario], which: str) -> list[float]:
        batch = [s.replace(controller=c) for c in candidates for s in cases]
        results = simulate_batch(batch, threads=threads)
        runs[0] += len(batch)
        n = len(cases)
        return [score(results[i * n : (i + 1) * n], cases, which) for i in range(len(candidates))]

    def score(results: list[Any], cases: list[Scenario], which: str) -> float:
        if objective == "relative":
            return _relative_score(
                results, initial(cases, which), weights, limits(cases, which), references[which]
            )
        return objective_of(results, weights, limits(cases, which), penalty)

    def initial_objective(cases: list[Scenario], which: str) -> float:
        return score(initial(cases, which), cases, which)

    def func(x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x.T).T if x.ndim == 1 else x
        candidates = [with_gains(controller, dict(zip(keys, column, strict=True))) for column in x.T]
        return np.asarray(evaluate(candidates, scenarios, "train"))

    # A checkpoint carries the objective and weights it was scored with: its stored values are
    # not this search's under others (the command line also hashes the whole file).
    search = {"objective": objective, "weights": weights}
    for key, value in search.items():
        if resume is not None and key in resume and resume[key] != value:
            raise InvalidInputError(
                f"resume: the checkpoint's {key} = {resume[key]!r} is not this search's {value!r}: "
                "a search resumes with the objective and weights it was stored with"
            )

    def store(state: Checkpoint) -> None:
        if checkpoint is not None:
            checkpoint({**state, **search})

    best, _, history, population, stopped = minimize(
        func,
        [bounds[k] for k in keys],
        x0=x0,
        maxiter=maxiter,
        popsize=popsize,
        seed=seed,
        progress=progress,
        checkpoint=None if checkpoint is None else store,
        resume=resume,
    )
    # Differential evolution's scaling of very wide bounds can put the best a rounding error
    # outside them.
    best = np.clip(best, [bounds[k][0] for k in keys], [bounds[k][1] for k in keys])
    tuned = with_gains(controller, dict(zip(keys, best, strict=True)))
    train_initial, (train_tuned,) = (
        initial_objective(scenarios, "train"),
        evaluate([tuned], scenarios, "train"),
    )
    if not train_tuned <= train_initial:
        best, tuned, train_tuned = np.asarray(x0, dtype=float), controller, train_initial
    held_initial, held_tuned = (
        (initial_objective(held, "held"), evaluate([tuned], held, "held")[0])
        if held
        else (math.nan, math.nan)
    )
    unseen_initial, unseen_tuned = (
        (initial_objective(unseen, "unseen"), evaluate([tuned], unseen, "unseen")[0])
        if unseen
        else (math.nan, math.nan)
    )
    return TuningResult(
        tuned,
        controller,
        dict(zip(keys, map(float, best), strict=True)),
        train_initial,
        train_tuned,
        held_initial,
        held_tuned,
        tuple(history),
        runs[0],
        unseen_initial,
        unseen_tuned,
        population,
        stopped,
    )


def _range(v: Any) -> tuple[float, float]:
    if not (isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v)):
        raise Invalid("must be [low, high]")
    return float(v[0]), float(v[1])


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


LIMITS_ALLOWED = (
    f"must be 'initial' (the initial controller's peaks, sea by sea), or 3 limits [fx, fy, fl], each a finite "
    f"force >= {MIN_FORCE_LIMIT:g} N or 'initial'"
)


def _limit_spec(v: Any) -> tuple[float | str, ...] | None:
    """force_limits as 3 entries, each a force or "initial" (None: no limits)."""
    if v is None:
        return None
    if isinstance(v, str):
        if v != "initial":
            raise InvalidInputError(f"force_limits = {v!r} is not allowed: {LIMITS_ALLOWED}")
        return ("initial",) * 3
    entries = list(v) if isinstance(v, (list, tuple, np.ndarray)) else None
    if entries is None or len(entries) != 3:
        raise InvalidInputError(f"force_limits = {v!r} is not allowed: {LIMITS_ALLOWED}")
    out: list[float | str] = []
    for x in entries:
        if isinstance(x, str) and x == "initial":
            out.append(x)
        elif (
            isinstance(x, (int, float, np.integer, np.floating))
            and not isinstance(x, bool)
            and MIN_FORCE_LIMIT <= float(x) < math.inf
        ):
            out.append(float(x))
        else:
            raise InvalidInputError(f"force_limits = {v!r} is not allowed: {LIMITS_ALLOWED}")
    return tuple(out)


def _force_limits(v: Any) -> tuple[float | str, ...]:
    try:
        spec = _limit_spec(v)
    except InvalidInputError:
        raise Invalid(LIMITS_ALLOWED) from None
    assert spec is not None
    return spec


TUNE_SCHEMA: dict[str, Check | None] = {
    "seed": integer(0, 2**63 - 1),
    "train_seeds": integer(1, 10_000),
    "held_out_seeds": integer(0, 10_000),
    "maxiter": integer(1, 10_000),
    "popsize": integer(2, 1000),
    "gains": None,  # a table of gain = [low, high], read against the controller's gains below
    "weights": None,  # a table of metric = weight
    "force_limits": _force_limits,
    "force_tolerance": number(0),  # relative to the initial controller's peaks
    "conditions": None,  # a table of key = { low, high }, read as a campaign's random axes below
    "held_out_conditions": integer(0, 10_000),
    "objective": text(OBJECTIVES),
}
"""The ``[tune]`` table's keys and their checks (docs/control.md, "Tuning")."""

TUNE_DEFAULTS: dict[str, Any] = {
    "seed": 0,
    "train_seeds": 8,
    "held_out_seeds": 8,
    "maxiter": 20,
    "popsize": 8,
    "gains": None,
    "weights": None,
    "force_limits": None,
    "force_tolerance": 0.0,
    "conditions": None,
    "held_out_conditions": 0,
    "objective": "absolute",
}


@dataclass(frozen=True)
class TuningFile:
    """A loaded tuning file: the controller to tune, the training scenarios, the held-out seas
    (in the training conditions) and the held-out conditions (each scenario one sea), and the
    options of :func:`tune`."""

    source: str
    label: str
    controller: Controller
    train: tuple[Scenario, ...]
    held_out: tuple[Scenario, ...]
    options: dict[str, Any]
    held_out_conditions: tuple[Scenario, ...] = ()


def load_tuning(path: Any) -> TuningFile:
    """Reads a tuning file: a scenario file with one ``[[run]]`` (the controller to tune) in a
    random sea, and a ``[tune]`` table (``docs/control.md``, "Tuning"). Training seas draw their
    seeds from ``SeedSequence(seed, spawn_key=(0, i))``, held-out ones from ``(1, i)``.

    With ``[tune.conditions]`` (ranges of scenario keys, as a campaign's random axes: ``"ship.hs"
    = { low = 1.0, high = 3.0 }``), training scenario ``i`` is also in condition ``i`` of a Latin
    hypercube of ``train_seeds`` points; held-out sea ``j`` is in training condition
    ``j mod train_seeds``; and ``held_out_conditions`` more scenarios are in the points of a
    second hypercube (their seas from ``(2, j)``): conditions the search never saw.

    Raises
    ------
    ScenarioError
        With every problem, naming the file, the key and the value.
    """
    import copy

    from ..config import ScenarioError, load_document, read_toml

    path = Path(path)
    source = str(path)
    data = read_toml(path, "tuning")
    table = data.pop("tune", None)
    if not isinstance(table, dict):
        raise ScenarioError(source, ["a tuning file needs a [tune] table (seeds, gains, ...)"])
    r = Reader(source)
    o = {**TUNE_DEFAULTS, **r.fields("tune", table, TUNE_SCHEMA)}
    if "gains" in table:
        g = table["gains"]
        if not isinstance(g, dict) or not g:
            r.add(f"tune.gains = {g!r}: must be a table of gain = [low, high]")
            o["gains"] = None
        else:
            o["gains"] = r.fields("tune.gains", g, dict.fromkeys(g, _range))
    if "weights" in table:
        w = table["weights"]
        if not isinstance(w, dict) or not w:
            r.add(f"tune.weights = {w!r}: must be a table of metric = weight")
            o["weights"] = None
        else:
            # Smaller is better for every metric: a negative weight would reward a worse run.
            # (the relative objective's own check, below, says more: above 0, for its log ratios.)
            floor = None if o["objective"] == "relative" else 0
            o["weights"] = r.fields("tune.weights", w, dict.fromkeys(METRICS, number(floor)))
            given = o["weights"] or {}
            if o["objective"] == "relative":
                for k, v in given.items():
                    if isinstance(v, (int, float)) and not v > 0:
                        r.add(f"tune.weights.{k} = {v!r}: must be above 0 with objective = 'relative'")
            elif given and not any(v > 0 for v in given.values()):
                r.add(
                    f"tune.weights = {w!r}: every weight is 0, so every candidate scores 0; give one above 0"
                )
    runs = data.get("run")
    if not isinstance(runs, list) or len(runs) != 1:
        r.add("a tuning file needs exactly one [[run]]: the controller to tune")
    ship = data.get("ship")
    if not (isinstance(ship, dict) and ship.get("kind") in ("sea-state", "jonswap")):
        r.add(
            "a tuning file needs a random sea ([ship] kind = 'sea-state' or 'jonswap'): the seeds draw its seas"
        )
    elif "seed" in ship:
        r.add(
            f"ship.seed = {ship['seed']!r}: a tuning file's seas are drawn from tune.seed (train_seeds and "
            "held_out_seeds of them), which would replace this one; remove it"
        )
    r.raise_problems()
    seed, n_train, n_held = o["seed"], o["train_seeds"], o["held_out_seeds"]
    gains, weights = o["gains"], o["weights"]
    limits = o["force_limits"]
    if isinstance(limits, tuple) and limits == ("initial",) * 3:
        limits = "initial"
    elif isinstance(limits, tuple):
        limits = list(limits)
    n_conditions = o["held_out_conditions"]
    conditions = table.get("conditions")
    if n_conditions and conditions is None:
        raise ScenarioError(
            source,
            [f"tune.held_out_conditions = {n_conditions}: needs a [tune.conditions] table to draw them from"],
        )
    designs = (
        (
            _condition_documents(data, conditions, seed, 0, n_train, path),
            _condition_documents(data, conditions, seed, 2, n_conditions, path),
        )
        if conditions is not None
        else None
    )
    names = {0: "training", 1: "held-out", 2: "held-out condition"}

    def scenarios(group: int, n: int) -> tuple[Scenario, ...]:
        out = []
        for i in range(n):
            if designs is None:
                doc = copy.deepcopy(data)
            else:
                points = designs[1] if group == 2 else designs[0]
                doc = copy.deepcopy(points[i if group == 2 else i % n_train])
            doc["ship"]["seed"] = int(np.random.SeedSequence(seed, spawn_key=(group, i)).generate_state(1)[0])
            e = load_document(doc, f"{source} ({names[group]} sea {i})", path.parent, path.stem)
            out.append(e.runs[0][1])
        return tuple(out)

    train = scenarios(0, n_train)
    label, first = load_document(copy.deepcopy(data), source, path.parent, path.stem).runs[0]
    controller = first.controller
    if not (is_core_controller(controller) and type(controller) in DEFAULT_BOUNDS):
        raise ScenarioError(source, [f"run {label!r}: its controller cannot be tuned (only {_TUNABLE})"])
    options = {
        "gains": gains,
        "weights": weights,
        "force_limits": limits,
        "force_tolerance": float(o["force_tolerance"]),
        "maxiter": o["maxiter"],
        "popsize": o["popsize"],
        "seed": seed,
        "objective": o["objective"],
    }
    if gains is not None:
        bad = []
        for k, (lo, hi) in gains.items():
            try:
                v = _get(controller, k)
            except InvalidInputError as e:
                bad.append(f"tune.gains.{k}: {e}")
                continue
            if not (lo < hi and lo <= v <= hi):
                bad.append(
                    f"tune.gains.{k} = [{lo:g}, {hi:g}]: must be a range low < high that holds the controller's "
                    f"{k} = {v!r}"
                )
                continue
            # Both ends must be gains the law accepts (checked here, with the file's name, not
            # after the search has started).
            for end in (lo, hi):
                try:
                    with_gains(controller, {k: end}).core(first.plant)
                except InvalidInputError as e:
                    bad.append(f"tune.gains.{k} = [{lo:g}, {hi:g}]: {k} = {end:g} is not a valid gain ({e})")
        if bad:
            raise ScenarioError(source, bad)
    return TuningFile(
        source, label, controller, train, scenarios(1, n_held), options, scenarios(2, n_conditions)
    )


def _condition_documents(
    data: dict[str, Any], conditions: Any, seed: int, group: int, n: int, path: Path
) -> list[dict[str, Any]]:
    """The scenario documents of ``n`` conditions drawn from ``[tune.conditions]``: the points of
    a Latin hypercube over its ranges (``key = { low, high }``), made and checked by the campaign
    machinery (a campaign with these random axes and one repetition), its seed
    ``SeedSequence(seed, spawn_key=(group, 2**32))`` (the training and the held-out conditions are
    different designs). A key given a list of values (``key = [a, b]``: a choice, such as a delay
    that must be a whole number of periods) takes them in turn, condition ``i`` the value
    ``i mod len`` of each such key: the campaign's grid axes, of which each condition takes one
    cell. Everything else, the hardware's noise seed and a wind's seed among them, is the file's
    in every condition; only the sea's seed is drawn per scenario."""
    from ..campaign import CampaignError, campaign_from_document

    if n == 0:
        return []
    if not isinstance(conditions, dict) or not conditions:
        raise CampaignError(
            str(path),
            [
                f'tune.conditions = {conditions!r}: must be a table of ranges, e.g. "ship.hs" = {{ low = 1.0, high = 3.0 }}'
            ],
        )
    controller_keys = [k for k in conditions if isinstance(k, str) and k.startswith("controller.")]
    if controller_keys:
        raise CampaignError(
            str(path),
            [
                f"tune.conditions.{k!r}: the search gives every run its candidate controller, so a controller key "
                "cannot vary with the condition; vary the plant instead (a payload believed 5 % light is a plant "
                "5 % heavier than the law's model: 'plant.payload_mass')"
                for k in controller_keys
            ],
        )
    design_seed = int(np.random.SeedSequence(seed, spawn_key=(group, 2**32)).generate_state(1)[0])
    choices = {k: v for k, v in conditions.items() if isinstance(v, list)}
    ranges = {k: v for k, v in conditions.items() if not isinstance(v, list)}
    table: dict[str, Any] = {"seed": design_seed, "repetitions": 1}
    if ranges:
        table["random"] = {"method": "lhs", "samples": n, "axes": ranges}
    if choices:
        table["grid"] = choices
    document = {**data, "campaign": table}
    try:
        campaign = campaign_from_document(document, path)
    except CampaignError as e:
        # The campaign names the keys where it reads them (campaign.random.axes for ranges,
        # campaign.grid for choices): named here as the tuning file writes them.
        def renamed(problem: str) -> str:
            return problem.replace("campaign.random.axes", "tune.conditions").replace(
                "campaign.grid", "tune.conditions"
            )

        raise CampaignError(str(path), [renamed(p) for p in e.problems]) from None
    # Cell c is grid point c // samples (unravelled over the choices in their order) with random
    # point c % samples: condition i takes value i mod len_k of every choice k, and random point i.
    samples = n if ranges else 1
    shape = [len(a.values) for a in campaign.grid]

    def cell(i: int) -> int:
        grid_index = int(np.ravel_multi_index([i % k for k in shape], shape)) if shape else 0
        return grid_index * samples + (i if ranges else 0)

    return [campaign.document_for(cell(i)) for i in range(n)]
