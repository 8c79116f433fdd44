"""What a closed-loop run returns: :class:`SimulationResult` and its :class:`Metrics`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ._core import InvalidInputError
from .integrate import CoordinateViews
from .landing import LandingReport
from .scenario import Scenario, signal_values
from .trajectory import Reference

__all__ = ["SimulationResult", "Metrics", "METRICS", "METRIC_UNITS", "STATUSES", "FINISHED", "COLUMNS"]

STATUSES = ("completed", "landed", "diverged", "stopped")
"""How a run can end: every step taken; ended at the container's touchdown (a scenario's
``transfer``); a step failed (the model became singular or the state non-finite); stopped by
Ctrl-C."""

FINISHED = ("completed", "landed")
"""The statuses of a run that ended as planned: every step taken, or ended at the container's
touchdown (a scenario's ``transfer`` with ``on_touchdown = "end"``)."""


@dataclass(frozen=True)
class Metrics:
    """The quantities of the paper's Table 3 and more; see :meth:`SimulationResult.metrics`."""

    rmse_x: float
    rmse_y: float
    max_lateral_sway: float
    max_longitudinal_sway: float
    max_fx: float
    max_fy: float
    max_fl: float
    residual_lateral_sway: float
    residual_longitudinal_sway: float
    settling_time: float
    rmse_after_arrival_x: float
    rmse_after_arrival_y: float
    rmse_after_arrival_l: float
    energy: float

    def as_dict(self) -> dict[str, float]:
        """The metrics by name."""
        return dict(self.__dict__)


METRICS = tuple(Metrics.__dataclass_fields__)
"""The names of the metrics, in order (a campaign's row holds each as a column)."""


COLUMNS: tuple[tuple[str, str], ...] = (
    ("t", "s"),
    ("x", "m"),
    ("y", "m"),
    ("l", "m"),
    ("delta", "rad"),
    ("theta", "rad"),
    ("dx", "m/s"),
    ("dy", "m/s"),
    ("dl", "m/s"),
    ("ddelta", "rad/s"),
    ("dtheta", "rad/s"),
    ("fx", "N"),
    ("fy", "N"),
    ("fl", "N"),
    ("x_ref", "m"),
    ("y_ref", "m"),
    ("l_ref", "m"),
    ("s_x", "m/s"),
    ("s_y", "m/s"),
    ("s_l", "m/s"),
    ("gain_x", "N"),
    ("gain_y", "N"),
    ("gain_l", "N"),
    ("z", "m"),
    ("dz", "m/s"),
    ("ddz", "m/s^2"),
    ("phi", "rad"),
    ("dphi", "rad/s"),
    ("ddphi", "rad/s^2"),
    ("psi", "rad"),
    ("dpsi", "rad/s"),
    ("ddpsi", "rad/s^2"),
    ("payload_fx", "N"),
    ("payload_fy", "N"),
    ("payload_fz", "N"),
)
"""A run's recorded columns and their units, in the order of :meth:`SimulationResult.columns`
(the data files' columns). ``delta > 0`` swings the load towards -x, ``theta > 0`` towards +y
(angles from the vertical, measured in the inertial frame, not the ship's: docs/model.md); ``s`` and ``gain`` are a law's
sliding variable and switching gain (HSMC's s is in rad/s on x and y); ``z, phi, psi`` and
their rates are the ship's heave, roll and pitch (:data:`~offshore_crane.SHIP_FIELDS`) and
``payload_f*`` the external force on the payload in the inertial frame, at the recorded times."""

METRIC_UNITS: dict[str, str] = {
    name: "s"
    if name == "settling_time"
    else "J"
    if name == "energy"
    else "N"
    if name.startswith("max_f")
    else "rad"
    if "sway" in name
    else "m"
    for name in METRICS
}
"""Each metric's unit: RMSEs in m, sways in rad, peak forces in N, the settling time in s, the
drives' energy in J."""


@dataclass(frozen=True)
class SimulationResult(CoordinateViews):
    """A closed-loop run's outcome: its status, its metrics, and the arrays it recorded.

    Attributes
    ----------
    scenario : Scenario
    status : str
        "completed", "landed" (ended at the container's touchdown), "diverged" or "stopped"
        (:data:`STATUSES`).
    t : (K,) s
        The recorded times: every ``scenario.record_every``-th step and the last one (none
        for a metrics-only run).
    q, qd : (K, 5)
        ``[x, y, l, delta, theta]`` and rates.
    u : (K, 3) N
        The commanded control in force at each time (held between samples of a digital
        controller).
    sliding : (K, 3) m/s
        The sliding variable s (zeros for TP-PD and Python controllers).
    gain : (K, 3) N
        The switching gain (K of TP-SMC, ASMC's adaptive K(t)).
    arrival_time : float
        When the planned reference reaches the target, s.
    stop_reason : str
        "completed", or what stopped the run, when and in which state.
    final_time : float
        Time of the last state reached, s; ``final_q`` and ``final_qd`` are that state
        (kept even when nothing else is recorded).
    applied : (K, 3) N or None
        The force the drives applied over the step from each time: the command ``u`` itself on
        the ideal crane, what the scenario's drives and actuation delay made of it otherwise
        (None for a Python-controlled run, whose drives are ideal).
    landing : LandingReport or None
        With a scenario's ``transfer``: the touchdown the core found inside the run, and in a
        held run the re-lift and re-contact (:class:`~offshore_crane.landing.LandingReport`).
    """

    scenario: Scenario
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    sliding: np.ndarray
    gain: np.ndarray
    arrival_time: float
    status: str
    stop_reason: str
    final_time: float
    final_q: np.ndarray
    final_qd: np.ndarray
    streamed_metrics: dict[str, float] | None = field(default=None, repr=False)
    applied: np.ndarray | None = field(default=None, repr=False)
    landing: LandingReport | None = field(default=None, repr=False)

    @property
    def complete(self) -> bool:
        """Whether every step was taken."""
        return self.status == "completed"

    @property
    def finished(self) -> bool:
        """Whether the run ended as planned: every step taken, or ended at touchdown."""
        return self.status in FINISHED

    def __repr__(self) -> str:
        name = f"{self.scenario.name!r}, " if self.scenario.name else ""
        controller = getattr(self.scenario.controller, "name", type(self.scenario.controller).__name__)
        span = f"t = {self.t[0]:g} to {self.t[-1]:g} s" if len(self.t) else "no samples"
        return (
            f"SimulationResult({name}{controller}, {self.status}, {span} ({len(self.t)} samples), "
            f"final_q = {np.array2string(np.asarray(self.final_q), precision=4)})"
        )

    def columns(self) -> tuple[list[str], np.ndarray]:
        """The recorded arrays side by side: the names of :data:`COLUMNS` and a (K, 35) array
        (the state, the control, the reference, the law's s and gain, the ship's motion and the
        payload force)."""
        data = np.column_stack(
            [
                self.t,
                self.q,
                self.qd,
                self.u,
                self.reference.position,
                self.sliding,
                self.gain,
                self.ship,
                self.payload_force,
            ]
        )
        return [name for name, _ in COLUMNS], data

    @cached_property
    def ship(self) -> np.ndarray:
        """(K, 9): the ship's motion at ``t`` (:data:`~offshore_crane.SHIP_FIELDS`; zeros in
        still water), evaluated when first asked for."""
        return _at(self.scenario.ship, self.t, 9, self.scenario)

    @cached_property
    def payload_force(self) -> np.ndarray:
        """(K, 3) N: the external force on the payload at ``t`` (inertial frame; zeros without
        one), evaluated when first asked for."""
        return _at(self.scenario.payload_force, self.t, 3, self.scenario)

    def plot(self, fig: Any = None) -> Any:
        """The paper's five panels (gantry, trolley, rope, both sways) and the three forces of
        this run with its planned reference dashed, as ``offshore-crane simulate --plot`` draws
        them; returns the figure (matplotlib, imported when called)."""
        from .forces import impacts
        from .viz.plotting import plot_comparison

        label = self.scenario.name or getattr(self.scenario.controller, "name", "run")
        marks = [(p.time, "impact") for p in impacts(self.scenario.payload_force)]
        return plot_comparison([self], [label], title=label, reference=self.reference, fig=fig, marks=marks)

    def to_pandas(self) -> Any:
        """The recorded arrays as a pandas DataFrame, one column per :data:`COLUMNS` entry and
        one row per recorded time; ``frame.attrs["units"]`` maps each column to its unit."""
        import pandas as pd

        names, data = self.columns()
        frame = pd.DataFrame(data, columns=names)
        frame.attrs["units"] = dict(COLUMNS)
        return frame

    @cached_property
    def reference(self) -> Reference:
        """The planned (shaped) reference at ``t``, evaluated when first asked for."""
        plan = self.scenario.planned
        return plan.sample(self.t) if len(self.t) else Reference(self.t, *(np.zeros((0, 3)),) * 3)

    @property
    def stop_summary(self) -> str:
        """Either "completed" or when and why the run stopped, in one short line."""
        if self.complete:
            return "completed"
        if self.status == "landed" and self.landing is not None and self.landing.touchdown is not None:
            return f"landed at {self.landing.touchdown.time:.3f} s"
        reason = self.stop_reason
        if "): " in reason:
            reason = reason.split("): ", 1)[1]
        return f"stopped at {self.final_time:.3f} s: {reason.split(';')[0]}"

    def measures(self) -> dict[str, float]:
        """:meth:`metrics` as a dict and, with a scenario's ``transfer``, the landing's
        (:data:`~offshore_crane.landing.LANDING_METRICS`): what the tables, metrics.json and a
        campaign's rows hold of a run."""
        out = self.metrics().as_dict()
        if self.landing is not None:
            out.update(self.landing.metrics())
        return out

    def metrics(
        self, position_tolerance: float | None = None, sway_tolerance: float | None = None
    ) -> Metrics:
        """Performance measures over every step of the run (accumulated in Rust as it ran):

        * ``rmse_x``, ``rmse_y``: ``sqrt(mean((x - x_ref)^2))`` over the whole run against the
          planned shaped reference (the paper's Table 3 RMSE), m;
        * ``max_lateral_sway``, ``max_longitudinal_sway``: ``max |delta|``, ``max |theta|``, rad;
        * ``max_fx``, ``max_fy``, ``max_fl``: ``max |u_i|``, N;
        * ``residual_lateral_sway``, ``residual_longitudinal_sway``: ``max |delta|``,
          ``max |theta|`` over ``t >= arrival_time`` (NaN if the run ends before), rad;
        * ``settling_time``: time from the move's start to the first instant after which, to the
          end of the run, every actuated axis stays within ``position_tolerance`` (m) of the
          target and both sway angles within ``sway_tolerance`` (rad); 0 if that holds from
          before the move starts; NaN if that never holds or the run did not complete;
        * ``rmse_after_arrival_x/_y/_l``: ``sqrt(mean((q_i - target_i)^2))`` over
          ``t >= arrival_time``, m (NaN if the run ends before);
        * ``energy``: the drives' work with braking counted as spent (no regeneration),
          ``integral(|F_x x'| + |F_y y'| + |F_l l'|) dt`` with ``F`` the applied force, summed
          as ``sum_k sum_i |F_i,k (q_i,k+1 - q_i,k)|``: the work of the force applied over each
          step (held over it when sampled: exact while no velocity changes sign within a step;
          first order in dt under continuous control), J. The hoist's part carries the
          payload's weight (about ``m_p g |l_end - l_start|`` on any law that follows the move);
          the horizontal parts are where laws differ.

        The tolerances default to the scenario's. Other tolerances are computed from the
        recorded arrays, which needs a run that recorded every step (``record_every = 1``).
        """
        s = self.scenario
        ptol = (
            s.position_tolerance
            if position_tolerance is None
            else _tolerance("position_tolerance", position_tolerance)
        )
        stol = s.sway_tolerance if sway_tolerance is None else _tolerance("sway_tolerance", sway_tolerance)
        if self.streamed_metrics is not None and (ptol, stol) == (s.position_tolerance, s.sway_tolerance):
            return Metrics(**self.streamed_metrics)
        if s.record_every != 1 and self.streamed_metrics is not None:
            raise InvalidInputError(
                f"metrics with position_tolerance = {ptol!r}, sway_tolerance = {stol!r} need every step, but the run "
                f"recorded every {s.record_every} (0: none): set them in the Scenario, or record every step"
            )
        return metrics_from_arrays(self, ptol, stol)


def _tolerance(name: str, value: object) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not (math.isfinite(float(value)) and float(value) >= 0)
    ):
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must be a finite number >= 0")
    return float(value)


def metrics_from_arrays(r: SimulationResult, position_tolerance: float, sway_tolerance: float) -> Metrics:
    """:meth:`SimulationResult.metrics` computed from a run's full arrays with numpy (the
    streamed metrics are tested against this)."""
    target = np.asarray(r.scenario.move.target, dtype=float)
    after = r.t >= r.arrival_time - 1e-12

    def rms(v: np.ndarray) -> float:
        return float(np.sqrt(np.mean(v**2))) if v.size else math.nan

    def peak(v: np.ndarray) -> float:
        return float(np.max(np.abs(v))) if v.size else math.nan

    inside = (np.abs(r.q[:, :3] - target) <= position_tolerance).all(axis=1) & (
        np.abs(r.q[:, 3:]) <= sway_tolerance
    ).all(axis=1)
    outside = np.nonzero(~inside)[0]
    if not r.complete or not inside.size or not inside[-1]:
        settling = math.nan
    else:
        first = 0 if outside.size == 0 else outside[-1] + 1
        settling = max(0.0, float(r.t[first] - r.scenario.move.start_time))
    e = r.q[:, :3] - r.reference.position
    force = r.u if r.applied is None else r.applied
    work = np.abs(force[:-1] * np.diff(r.q[:, :3], axis=0)).sum() if len(r.t) else math.nan
    energy = float(work)
    return Metrics(
        rmse_x=rms(e[:, 0]),
        rmse_y=rms(e[:, 1]),
        max_lateral_sway=peak(r.q[:, 3]),
        max_longitudinal_sway=peak(r.q[:, 4]),
        max_fx=peak(r.u[:, 0]),
        max_fy=peak(r.u[:, 1]),
        max_fl=peak(r.u[:, 2]),
        residual_lateral_sway=peak(r.q[after, 3]),
        residual_longitudinal_sway=peak(r.q[after, 4]),
        settling_time=settling,
        rmse_after_arrival_x=rms(r.q[after, 0] - target[0]),
        rmse_after_arrival_y=rms(r.q[after, 1] - target[1]),
        rmse_after_arrival_l=rms(r.q[after, 2] - target[2]),
        energy=energy,
    )


def _at(source: Any, t: np.ndarray, width: int, scenario: Scenario) -> np.ndarray:
    """A scenario's signal (None, a generated source, a callable, fixed values, or an array
    sampled at the run's half steps) at times ``t`` as (len(t), width). The sea and measured
    ship motion are read through the core's generator, as the run read them (the same bits on
    every CPU); a payload force of :mod:`~offshore_crane.forces` by its own ``sample`` (numpy,
    within rounding of what the core generated)."""
    if source is None or not len(t):
        return np.zeros((len(t), width))
    half_steps = 2 * scenario.steps + 1
    if isinstance(source, np.ndarray) and source.shape == (half_steps, width):
        # Sampled at every half step t0 + k dt / 2: the recorded times are whole steps.
        k = np.rint(2.0 * (t - scenario.t0) / scenario.dt).astype(int)
        return np.array(source[np.clip(k, 0, half_steps - 1)], dtype=float)
    return np.array(np.broadcast_to(signal_values(source, t), (len(t), width)))
