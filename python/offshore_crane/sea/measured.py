"""Measured ship motion from a CSV file: validated, converted to the model's conventions, and
differentiated with smoothing splines.

The model's conventions (paper, eq. 1): heave z up (m), roll phi about x_s positive starboard
down (port up), pitch psi about y_s positive bow down, angles in radians. Files differ: angles
in degrees, heave in centimetres, roll or pitch or heave of the opposite sign. Every such
choice is an argument of :func:`read_ship_motion_csv`.

Derivatives come from a cubic smoothing spline per channel (``scipy.interpolate.
make_smoothing_spline``): it minimises ``sum (y_i - f(t_i))^2 + lam int f''(t)^2 dt``. For
samples dt apart this is a low-pass filter with gain ``1 / (1 + lam dt omega^4)``, so the
default sets lam from a cutoff frequency, ``lam = 1 / (dt (2 pi f_c)^4)`` with
``cutoff_frequency`` f_c = 1 Hz: ship motion (periods of seconds) passes, sensor noise above
it does not. ``smoothing`` overrides it: a number is lam itself (s^3), ``"gcv"`` chooses lam by
generalised cross-validation (adapts to the noise, but is slow: about a second per thousand
samples). If rate columns are given, the rate is the spline of the measured rate and the
acceleration its derivative; otherwise both come from the value's spline. A smoothing spline
is natural: its second derivative vanishes at the ends of the record, so the ship
accelerations in the first and last second or so are biased towards zero; start the
simulation a little inside the record (``start_time`` of :class:`MeasuredShipMotion`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline, make_smoothing_spline

from .._core import InvalidInputError

__all__ = ["MotionFileError", "MeasuredShipMotion", "read_ship_motion_csv", "EXAMPLE_FILE"]

EXAMPLE_FILE = Path(__file__).resolve().parents[1] / "data" / "example_ship_motion.csv"
"""A small record made by the project (``tools/make_example_motion.py``): 120 s of the
built-in vessel in Sea State III at 10 Hz, heave in cm, roll and pitch in degrees with roll
positive port-down, and sensor noise."""


class MotionFileError(InvalidInputError):
    """A measured-motion file that cannot be used; the message names the file, the row and
    the column."""


@dataclass(frozen=True)
class MeasuredShipMotion:
    """A measured record as splines: ``sample(t)`` gives the nine columns of ship motion.

    Times are shifted so that the record starts at ``t = 0`` (``start_time`` holds the file's
    first time). Sampling outside ``[0, duration]`` raises (nothing is extrapolated).
    """

    splines: tuple[tuple[BSpline, BSpline, BSpline], ...]
    duration: float
    start_time: float
    source: str

    def sample(self, t: ArrayLike) -> np.ndarray:
        """``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at times t, shape (len(t), 9)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tol = 1e-9 * max(1.0, self.duration)
        if t.size and (t.min() < -tol or t.max() > self.duration + tol):
            raise InvalidInputError(
                f"the measured record {self.source!r} covers 0 to {self.duration:g} s; "
                f"asked for {t.min():g} to {t.max():g} s"
            )
        t = np.clip(t, 0.0, self.duration)
        return np.column_stack([f(t) for channel in self.splines for f in channel])


def _fail(source: str, where: str, what: str) -> MotionFileError:
    return MotionFileError(f"{source}{', ' + where if where else ''}: {what}")


def read_ship_motion_csv(
    path: Union[str, Path],
    *,
    time: str = "time",
    heave: str = "heave",
    roll: str = "roll",
    pitch: str = "pitch",
    heave_rate: Optional[str] = None,
    roll_rate: Optional[str] = None,
    pitch_rate: Optional[str] = None,
    angle_unit: str = "deg",
    length_unit: str = "m",
    time_unit: str = "s",
    roll_positive: str = "starboard-down",
    pitch_positive: str = "bow-down",
    heave_positive: str = "up",
    sentinels: Sequence[float] = (-9999.0, 9999.0, -999.0),
    max_gap: float = 1.0,
    min_samples: int = 10,
    cutoff_frequency: float = 1.0,
    smoothing: Union[float, str, None] = None,
) -> MeasuredShipMotion:
    """Reads a CSV of measured motion (a header row, then one row per sample).

    Parameters
    ----------
    path : str or Path
    time, heave, roll, pitch : str
        Column names.
    heave_rate, roll_rate, pitch_rate : str, optional
        Columns of measured rates (same length and angle units per second).
    angle_unit : "deg" or "rad"
    length_unit : "m" or "cm"
    time_unit : "s" or "ms"
    roll_positive : "starboard-down" (= port-up, the model's) or "port-down"
    pitch_positive : "bow-down" (the model's) or "bow-up"
    heave_positive : "up" (the model's) or "down"
    sentinels : numbers
        Values that mark a missing sample (rejected, with the row and column).
    max_gap : float
        Largest allowed time between samples, s.
    min_samples : int
        Fewest samples accepted (at least 5, what a cubic smoothing spline needs).
    cutoff_frequency : float
        f_c of the smoothing, Hz (see the module docs).
    smoothing : float or "gcv", optional
        The smoothing spline's lam itself, or "gcv" to choose it by cross-validation;
        overrides ``cutoff_frequency``.

    Raises
    ------
    MotionFileError
        A missing file or column, an empty or truncated file, a value that is not a number,
        NaN or a sentinel, times that do not increase, a gap longer than ``max_gap``, or too
        few samples. The message names the file, the row (as counted in the file, the header
        being row 1) and the column.
    InvalidInputError
        An argument outside its allowed values.
    """
    choices = {
        "angle_unit": (angle_unit, {"deg": math.pi / 180, "rad": 1.0}),
        "length_unit": (length_unit, {"m": 1.0, "cm": 0.01}),
        "time_unit": (time_unit, {"s": 1.0, "ms": 1e-3}),
        "roll_positive": (roll_positive, {"starboard-down": 1.0, "port-up": 1.0, "port-down": -1.0, "starboard-up": -1.0}),
        "pitch_positive": (pitch_positive, {"bow-down": 1.0, "bow-up": -1.0}),
        "heave_positive": (heave_positive, {"up": 1.0, "down": -1.0}),
    }
    factors = {}
    for name, (value, allowed) in choices.items():
        if value not in allowed:
            raise InvalidInputError(f"{name} = {value!r} is not allowed: must be one of {', '.join(allowed)}")
        factors[name] = allowed[value]
    if not (isinstance(min_samples, int) and min_samples >= 5):
        raise InvalidInputError(f"min_samples = {min_samples!r} is not allowed: must be an integer >= 5")
    if not (np.isfinite(max_gap) and max_gap > 0):
        raise InvalidInputError(f"max_gap = {max_gap!r} is not allowed: must be finite and > 0 s")
    if not (np.isfinite(cutoff_frequency) and cutoff_frequency > 0):
        raise InvalidInputError(f"cutoff_frequency = {cutoff_frequency!r} is not allowed: must be finite and > 0 Hz")
    if smoothing is not None and smoothing != "gcv":
        if isinstance(smoothing, str) or not (np.isfinite(smoothing) and smoothing > 0):
            raise InvalidInputError(f"smoothing = {smoothing!r} is not allowed: must be a number > 0 or 'gcv'")

    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise _fail(source, "", "the file does not exist")
    with path.open(newline="", encoding="utf-8-sig") as f:
        rows = list(csv.reader(f))
    rows = [r for r in rows if r and any(cell.strip() for cell in r)]
    if not rows:
        raise _fail(source, "", "the file is empty")
    header = [h.strip() for h in rows[0]]
    wanted = {"time": time, "heave": heave, "roll": roll, "pitch": pitch}
    for key, col in (("heave_rate", heave_rate), ("roll_rate", roll_rate), ("pitch_rate", pitch_rate)):
        if col is not None:
            wanted[key] = col
    index = {}
    for key, col in wanted.items():
        if col not in header:
            raise _fail(source, "row 1", f"no column {col!r} (for {key}); the header has {', '.join(header)}")
        index[key] = header.index(col)
    body = rows[1:]
    if len(body) < min_samples:
        raise _fail(source, "", f"{len(body)} samples; at least {min_samples} are needed")
    data = {key: np.empty(len(body)) for key in wanted}
    bad = set(float(s) for s in sentinels)
    for n, row in enumerate(body):
        row_no = n + 2
        if len(row) != len(header):
            raise _fail(source, f"row {row_no}", f"{len(row)} fields but the header has {len(header)} (truncated or malformed)")
        for key, j in index.items():
            raw = row[j].strip()
            try:
                v = float(raw)
            except ValueError:
                raise _fail(source, f"row {row_no}, column {wanted[key]!r}", f"{raw!r} is not a number") from None
            if not math.isfinite(v):
                raise _fail(source, f"row {row_no}, column {wanted[key]!r}", f"{raw!r} is not finite")
            if v in bad:
                raise _fail(source, f"row {row_no}, column {wanted[key]!r}", f"{raw} is a missing-data sentinel")
            data[key][n] = v

    t = data["time"] * factors["time_unit"]
    step = np.diff(t)
    back = np.nonzero(step <= 0)[0]
    if back.size:
        i = back[0]
        raise _fail(source, f"row {i + 3}, column {time!r}", f"time {t[i + 1]:g} s does not come after {t[i]:g} s (row {i + 2})")
    wide = np.nonzero(step > max_gap)[0]
    if wide.size:
        i = wide[0]
        raise _fail(
            source,
            f"rows {i + 2}-{i + 3}, column {time!r}",
            f"a gap of {step[i]:g} s between {t[i]:g} s and {t[i + 1]:g} s exceeds max_gap = {max_gap:g} s",
        )

    start = t[0]
    t = t - start
    scale = {
        "heave": factors["length_unit"] * factors["heave_positive"],
        "roll": factors["angle_unit"] * factors["roll_positive"],
        "pitch": factors["angle_unit"] * factors["pitch_positive"],
    }
    if smoothing == "gcv":
        lam = None
    elif smoothing is None:
        lam = 1.0 / (float(np.median(step)) * (2 * np.pi * cutoff_frequency) ** 4)
    else:
        lam = float(smoothing)
    channels = []
    for dof in ("heave", "roll", "pitch"):
        value = make_smoothing_spline(t, data[dof] * scale[dof], lam=lam)
        if f"{dof}_rate" in data:
            rate = make_smoothing_spline(t, data[f"{dof}_rate"] * scale[dof], lam=lam)
        else:
            rate = value.derivative()
        channels.append((value, rate, rate.derivative()))
    return MeasuredShipMotion(tuple(channels), float(t[-1]), float(start), source)
