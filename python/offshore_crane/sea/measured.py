"""Measured ship motion from a CSV file: validated, converted to the model's conventions, and
differentiated with smoothing splines.

The model's conventions (paper, eq. 1): heave z up (m), roll phi about x_s positive starboard
down (port up), pitch psi about y_s positive bow down, angles in radians. Files differ: angles
in degrees, heave in centimetres, roll or pitch or heave of the opposite sign. Every such
choice is an argument of :func:`read_ship_motion_csv`.

Derivatives come from a cubic smoothing spline per channel: the natural cubic spline f that
minimises ``sum (y_i - f(t_i))^2 + lam int f''(t)^2 dt``. For samples dt apart this is a
low-pass filter with gain ``1 / (1 + lam dt omega^4)``, so the default sets lam from a cutoff
frequency, ``lam = 1 / (dt (2 pi f_c)^4)`` with ``cutoff_frequency`` f_c = 1 Hz: ship motion
(periods of seconds) passes, sensor noise above it does not. ``smoothing`` overrides it: a
number is lam itself (s^3), ``"gcv"`` chooses lam by generalised cross-validation
(``scipy.interpolate.make_smoothing_spline``; adapts to the noise, but is slow: about a second
per thousand samples, and, as it runs on LAPACK, its record may differ in the last bits from
one CPU to another). With a given lam the spline is computed here by Reinsch's algorithm,
one banded (pentadiagonal) solve per channel in the Rust core (the same bits on every CPU),
so time and memory grow linearly with the
number of samples (``docs/sea.md`` gives the measured cost; it equals scipy's spline for the
same lam to rounding, ``tests/test_sea.py``). If rate columns are given, the rate is the
spline of the measured rate and the acceleration its derivative; otherwise both come from the
value's spline. A smoothing spline is natural: its second derivative vanishes at the ends of
the record, so the ship accelerations in the first and last second or so are biased towards
zero; start the simulation a little inside the record (``start_time`` of
:class:`MeasuredShipMotion`).
"""

from __future__ import annotations

import csv
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # scipy is imported where a record is read: it doubles the import's memory
    from scipy.interpolate import PPoly

from .. import portable
from .._core import InvalidInputError, ShipRecord, solve_symmetric_five_band
from ..errors import MotionFileError

__all__ = [
    "MotionFileError",
    "MeasuredShipMotion",
    "read_ship_motion_csv",
    "EXAMPLE_FILE",
    "DEFAULT_SENTINELS",
]

EXAMPLE_FILE = Path(__file__).resolve().parents[1] / "data" / "example_ship_motion.csv"
"""A small record made by the project (``tools/make_example_motion.py``): 120 s of the
built-in vessel in Sea State III at 10 Hz, heave in cm, roll and pitch in degrees with roll
positive port-down, and sensor noise."""

DEFAULT_SENTINELS = (-9999.0, 9999.0, -999.0)
"""Values that mark a missing sample in the motion columns by default (never in the time
column: t = 9999 s is a time)."""

MAX_ANGLE_DEG = 90.0
"""The largest roll or pitch accepted, degrees: beyond 90 degrees the deck faces down, so such
a value is a unit or column mix-up, not a ship's motion."""

_CHUNK = 65536  # rows converted to floats at once: bounds the memory of the text cells


@dataclass(frozen=True)
class MeasuredShipMotion:
    """A measured record as splines: ``sample(t)`` gives the nine columns of ship motion.

    ``splines`` holds, per degree of freedom (heave, roll, pitch), callables ``f(t)`` of the
    value, the rate and the acceleration (derivatives of piecewise cubics,
    :class:`scipy.interpolate.PPoly`, which they share: ``f.spline``, ``f.nu``). Times are
    shifted so that the record starts at ``t = 0`` (``start_time`` holds the file's first
    time). Sampling outside ``[0, duration]`` raises (nothing is extrapolated).
    """

    splines: tuple[tuple[Any, Any, Any], ...]
    duration: float
    start_time: float
    source: str

    def __getstate__(self) -> dict[str, Any]:
        # The generator is a cache of the Rust core's view (not picklable): rebuilt on demand.
        state = dict(self.__dict__)
        state.pop("generator", None)
        return state

    @cached_property
    def generator(self) -> ShipRecord:
        """The record as the Rust core reads it inside a run: the splines' values and
        derivatives at their knots, interpolated between them (cubic Hermite on value and
        rate, on rate and acceleration, linear in acceleration), which reproduces a cubic
        spline exactly (``docs/runs.md``). Built once and shared by every run that uses it."""
        return ShipRecord(self.knots, self.sample(self.knots))

    @property
    def knots(self) -> np.ndarray:
        """The splines' knots in ``[0, duration]``: where a cubic piece ends (s)."""
        knots = np.unique(
            np.concatenate([np.asarray(channel[0].spline.x, dtype=float) for channel in self.splines])
        )
        out: np.ndarray = knots[(knots >= 0.0) & (knots <= self.duration)]
        return out

    def sample(self, t: ArrayLike) -> np.ndarray:
        """``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at times t, shape (len(t), 9)."""
        try:
            times = np.atleast_1d(np.asarray(t, dtype=float))
        except (TypeError, ValueError):
            raise InvalidInputError(f"t = {t!r} is not allowed: must be numbers (s)") from None
        if times.ndim != 1:
            raise InvalidInputError(f"t must be a number or a 1-D array of times; got shape {times.shape}")
        if not np.all(np.isfinite(times)):
            raise InvalidInputError(
                f"t holds {int(np.sum(~np.isfinite(times)))} value(s) that are not finite: times must be finite"
            )
        tol = 1e-9 * max(1.0, self.duration)
        if times.size and (times.min() < -tol or times.max() > self.duration + tol):
            raise InvalidInputError(
                f"the measured record {self.source!r} covers 0 to {self.duration:g} s; "
                f"asked for {times.min():g} to {times.max():g} s"
            )
        times = np.clip(times, 0.0, self.duration)
        with np.errstate(all="ignore"):
            out = (
                np.column_stack([f(times) for channel in self.splines for f in channel])
                if times.size
                else np.empty((0, 9))
            )
        if not np.all(np.isfinite(out)):
            i, j = np.argwhere(~np.isfinite(out))[0]
            raise InvalidInputError(
                f"the measured record {self.source!r} gives a value that is not finite at t = {times[i]:g} s "
                f"(column {j} of [z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]): its values are too large for floating point"
            )
        return out


@dataclass(frozen=True)
class SplineDerivative:
    """The ``nu``-th derivative of a piecewise polynomial, evaluated without storing a copy."""

    spline: PPoly
    nu: int = 0

    def __call__(self, t: ArrayLike) -> np.ndarray:
        values: np.ndarray = self.spline(t, self.nu)
        return values

    def derivative(self) -> SplineDerivative:
        return SplineDerivative(self.spline, self.nu + 1)


def _fail(source: str, where: str, what: str) -> MotionFileError:
    return MotionFileError(f"{source}{', ' + where if where else ''}: {what}")


def _real(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _positive(name: str, v: Any, unit: str) -> float:
    if not (_real(v) and math.isfinite(v) and v > 0):
        raise InvalidInputError(
            f"{name} = {v!r} is not allowed: must be a finite number > 0{' ' + unit if unit else ''}"
        )
    return float(v)


def smoothing_spline(t: np.ndarray, y: np.ndarray, lam: float) -> PPoly:
    """The cubic smoothing spline of samples ``y`` at increasing times ``t`` (at least 5) for
    ``lam``: the natural cubic spline f minimising ``sum (y_i - f(t_i))^2 + lam int f''^2``,
    as a :class:`~scipy.interpolate.PPoly` with a piece between each two samples.

    Reinsch's algorithm (Green and Silverman 1994, ch. 2): with h_i the sample spacing, Q the
    (n, n-2) second-divided-difference matrix and R the (n-2, n-2) tridiagonal matrix of
    ``int f''^2 = gamma^T R gamma``, the second derivatives at the inner samples solve
    ``(R + lam Q^T Q) gamma = Q^T y`` (symmetric positive definite, five bands) and the values
    are ``g = y - lam Q gamma``. O(n) time and memory."""
    from scipy.interpolate import PPoly

    n = len(t)
    h = np.diff(t)
    inv = 1.0 / h
    a, c = inv[:-1], inv[1:]  # Q[j, j] and Q[j + 2, j] of the column j of Q
    b = -(a + c)  # Q[j + 1, j]
    bands = np.zeros((3, n - 2))
    bands[2] = (h[:-1] + h[1:]) / 3.0 + lam * (a * a + b * b + c * c)
    bands[1, 1:] = h[1:-1] / 6.0 + lam * (b[:-1] * a[1:] + c[:-1] * b[1:])
    bands[0, 2:] = lam * c[:-2] * a[2:]
    slope = np.diff(y) * inv
    gamma = np.zeros(n)
    # The core's banded Cholesky, not LAPACK's: LAPACK runs on BLAS kernels chosen for the CPU,
    # whose results differ in the last bits, and a record decides every run that replays it.
    gamma[1:-1] = solve_symmetric_five_band(bands, slope[1:] - slope[:-1])
    del bands, slope
    inner = gamma[1:-1]
    g = y.copy()
    g[:-2] -= lam * a * inner
    g[1:-1] -= lam * b * inner
    g[2:] -= lam * c * inner
    del b
    # The natural cubic through g with second derivatives gamma, piece by piece.
    coefficients = np.empty((4, n - 1))
    np.subtract(gamma[1:], gamma[:-1], out=coefficients[0])
    coefficients[0] *= inv / 6.0
    np.multiply(gamma[:-1], 0.5, out=coefficients[1])
    coefficients[2] = np.diff(g) * inv - h * (2.0 * gamma[:-1] + gamma[1:]) / 6.0
    coefficients[3] = g[:-1]
    return PPoly(coefficients, t)


def read_ship_motion_csv(
    path: str | Path,
    *,
    time: str = "time",
    heave: str = "heave",
    roll: str = "roll",
    pitch: str = "pitch",
    heave_rate: str | None = None,
    roll_rate: str | None = None,
    pitch_rate: str | None = None,
    angle_unit: str = "deg",
    length_unit: str = "m",
    time_unit: str = "s",
    roll_positive: str = "starboard-down",
    pitch_positive: str = "bow-down",
    heave_positive: str = "up",
    sentinels: Sequence[float] = DEFAULT_SENTINELS,
    max_gap: float = 1.0,
    min_samples: int = 10,
    cutoff_frequency: float = 1.0,
    smoothing: float | str | None = None,
) -> MeasuredShipMotion:
    """Reads a CSV of measured motion (a header line, then one line per sample; blank lines
    are skipped).

    Parameters
    ----------
    path : str or Path
        A UTF-8 text file (a byte-order mark is allowed).
    time, heave, roll, pitch : str
        Column names, each present once in the header.
    heave_rate, roll_rate, pitch_rate : str, optional
        Columns of measured rates (same length and angle units per second).
    angle_unit : "deg" or "rad"
    length_unit : "m" or "cm"
    time_unit : "s" or "ms"
    roll_positive : "starboard-down" (= port-up, the model's) or "port-down"
    pitch_positive : "bow-down" (the model's) or "bow-up"
    heave_positive : "up" (the model's) or "down"
    sentinels : numbers
        Values that mark a missing sample in the heave, roll, pitch and rate columns
        (rejected, with the line and column); never applied to the time column. Default
        -9999, 9999, -999; ``()`` for none.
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
        A missing or unreadable file, text that is not UTF-8, a missing or repeated column, an
        empty or truncated file, a value that is not a number, NaN or a sentinel, a roll or
        pitch beyond +-90 degrees, times that do not increase, a gap longer than ``max_gap``,
        or too few samples. The message names the file, the line (as numbered in the file,
        blank lines included, the first line being 1) and the column.
    InvalidInputError
        An argument outside its allowed values.
    """
    choices = {
        "angle_unit": (angle_unit, {"deg": math.pi / 180, "rad": 1.0}),
        "length_unit": (length_unit, {"m": 1.0, "cm": 0.01}),
        "time_unit": (time_unit, {"s": 1.0, "ms": 1e-3}),
        "roll_positive": (
            roll_positive,
            {"starboard-down": 1.0, "port-up": 1.0, "port-down": -1.0, "starboard-up": -1.0},
        ),
        "pitch_positive": (pitch_positive, {"bow-down": 1.0, "bow-up": -1.0}),
        "heave_positive": (heave_positive, {"up": 1.0, "down": -1.0}),
    }
    factors = {}
    for name, (value, allowed) in choices.items():
        if not isinstance(value, str) or value not in allowed:
            raise InvalidInputError(f"{name} = {value!r} is not allowed: must be one of {', '.join(allowed)}")
        factors[name] = allowed[value]
    if not (
        isinstance(min_samples, numbers.Integral) and not isinstance(min_samples, bool) and min_samples >= 5
    ):
        raise InvalidInputError(f"min_samples = {min_samples!r} is not allowed: must be an integer >= 5")
    min_samples = int(min_samples)
    max_gap = _positive("max_gap", max_gap, "s")
    cutoff_frequency = _positive("cutoff_frequency", cutoff_frequency, "Hz")
    if (
        smoothing is not None
        and not (isinstance(smoothing, str) and smoothing == "gcv")
        and not (_real(smoothing) and math.isfinite(smoothing) and smoothing > 0)
    ):
        raise InvalidInputError(
            f"smoothing = {smoothing!r} is not allowed: must be a number > 0 (s^3) or 'gcv'"
        )
    if isinstance(sentinels, (str, bytes)) or not hasattr(sentinels, "__iter__"):
        raise InvalidInputError(f"sentinels = {sentinels!r} is not allowed: must be a list of finite numbers")
    bad = []
    for s in sentinels:
        if not (_real(s) and math.isfinite(s)):
            raise InvalidInputError(
                f"sentinels = {sentinels!r} is not allowed: must be a list of finite numbers ({s!r} is not)"
            )
        bad.append(float(s))

    wanted = {"time": time, "heave": heave, "roll": roll, "pitch": pitch}
    for key, col in (("heave_rate", heave_rate), ("roll_rate", roll_rate), ("pitch_rate", pitch_rate)):
        if col is not None:
            wanted[key] = col
    for key, col in wanted.items():
        if not isinstance(col, str) or not col.strip():
            raise InvalidInputError(
                f"{key} = {col!r} is not allowed: must be a column name (a non-empty string)"
            )
    roles: dict[str, str] = {}
    for key, col in wanted.items():
        if col.strip() in roles:
            raise InvalidInputError(
                f"{roles[col.strip()]} and {key} both name the column {col!r}: each must read its own column"
            )
        roles[col.strip()] = key

    try:
        path = Path(path)
    except TypeError:
        raise InvalidInputError(
            f"path = {path!r} is not allowed: must be a file name (str or Path)"
        ) from None
    source = str(path)
    if not path.exists():
        raise _fail(source, "", "the file does not exist")
    if not path.is_file():
        raise _fail(source, "", "is not a file")
    angle_limit = {"deg": MAX_ANGLE_DEG, "rad": math.radians(MAX_ANGLE_DEG)}[angle_unit]
    data, lines = _read(path, source, wanted, bad, angle_limit, angle_unit)
    if len(lines) < min_samples:
        raise _fail(source, "", f"{len(lines)} samples; at least {min_samples} are needed")

    t = data["time"] * factors["time_unit"]
    step = np.diff(t)
    back = np.nonzero(~(step > 0))[0]
    if back.size:
        i = back[0]
        raise _fail(
            source,
            f"line {lines[i + 1]}, column {time!r}",
            f"time {t[i + 1]:g} s does not come after {t[i]:g} s (line {lines[i]})",
        )
    wide = np.nonzero(step > max_gap)[0]
    if wide.size:
        i = wide[0]
        raise _fail(
            source,
            f"lines {lines[i]}-{lines[i + 1]}, column {time!r}",
            f"a gap of {step[i]:g} s between {t[i]:g} s and {t[i + 1]:g} s exceeds max_gap = {max_gap:g} s",
        )

    start = float(t[0])
    t = t - start
    if not np.all(np.diff(t) > 0):
        # Times so large that subtracting the first loses their spacing (e.g. 1e17 s at 0.1 s).
        raise _fail(
            source,
            f"column {time!r}",
            f"the times from {start:g} s are too large to resolve their spacing of {np.median(step):g} s",
        )
    scale = {
        "heave": factors["length_unit"] * factors["heave_positive"],
        "roll": factors["angle_unit"] * factors["roll_positive"],
        "pitch": factors["angle_unit"] * factors["pitch_positive"],
    }
    if smoothing is None:
        spacing = float(np.median(np.diff(t)))
        with np.errstate(all="ignore"):
            lam: float | None = float(
                1.0 / (np.float64(spacing) * portable.power(2 * np.pi * cutoff_frequency, 4.0))
            )
        if not (math.isfinite(lam) and lam > 0):
            raise InvalidInputError(
                f"cutoff_frequency = {cutoff_frequency!r} Hz is not allowed for samples {spacing:g} s apart: the smoothing's "
                f"lam = 1 / (dt (2 pi f_c)^4) = {lam!r} must be a finite number > 0 (a cutoff of seconds to minutes, 1 Hz by default)"
            )
    elif smoothing == "gcv":
        lam = None
    else:
        lam = float(smoothing)

    def fit(key: str, y: np.ndarray) -> SplineDerivative:
        with np.errstate(all="ignore"):
            try:
                if lam is None:
                    from scipy.interpolate import PPoly, make_smoothing_spline

                    f = PPoly.from_spline(make_smoothing_spline(t, y))
                else:
                    f = smoothing_spline(t, y, lam)
            except (np.linalg.LinAlgError, ValueError) as e:
                gaps = np.diff(t)
                raise _fail(
                    source,
                    f"column {wanted[key]!r}",
                    f"its smoothing spline cannot be computed ({e}): the samples are {gaps.min():g} to {gaps.max():g} s "
                    "apart, too uneven (or lam too large) for floating point",
                ) from None
        if not np.all(np.isfinite(f.c)):
            raise _fail(
                source,
                f"column {wanted[key]!r}",
                "its smoothing spline is not finite (values or lam too large for floating point)",
            )
        return SplineDerivative(f)

    channels = []
    for dof in ("heave", "roll", "pitch"):
        value = fit(dof, data[dof] * scale[dof])
        rate = (
            fit(f"{dof}_rate", data[f"{dof}_rate"] * scale[dof])
            if f"{dof}_rate" in data
            else value.derivative()
        )
        channels.append((value, rate, rate.derivative()))
    return MeasuredShipMotion(tuple(channels), float(t[-1]), start, source)


def _not_utf8(path: Path, source: str) -> MotionFileError:
    raw = path.read_bytes()
    try:
        raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        return _fail(
            source,
            f"line {line}",
            f"not UTF-8 text (byte 0x{raw[e.start]:02x} at byte offset {e.start}); save the file as UTF-8",
        )
    return _fail(
        source, "", "not UTF-8 text; save the file as UTF-8"
    )  # pragma: no cover - decoding failed before


def _read(
    path: Path,
    source: str,
    wanted: dict[str, str],
    sentinels: list[float],
    angle_limit: float,
    angle_unit: str,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The wanted columns as float arrays and the file line of each sample, every value checked."""
    try:
        f = path.open(newline="", encoding="utf-8-sig")
    except OSError as e:
        raise _fail(source, "", f"cannot be read: {e.strerror or e}") from None
    parts: dict[str, list[np.ndarray]] = {key: [] for key in wanted}
    line_parts: list[np.ndarray] = []
    reader = csv.reader(f)
    try:
        with f:
            header = None
            for row in reader:
                if "".join(row).strip():
                    header = [h.strip() for h in row]
                    break
            if header is None:
                raise _fail(source, "", "the file is empty")
            header_line = reader.line_num
            index = {}
            for key, col in wanted.items():
                found = [j for j, h in enumerate(header) if h == col.strip()]
                if not found:
                    raise _fail(
                        source,
                        f"line {header_line}",
                        f"no column {col!r} (for {key}); the header has {', '.join(map(repr, header))}",
                    )
                if len(found) > 1:
                    raise _fail(
                        source,
                        f"line {header_line}",
                        f"the column {col!r} (for {key}) appears {len(found)} times (fields {', '.join(str(j + 1) for j in found)}): "
                        "the columns read must have unique names",
                    )
                index[key] = found[0]
            width = len(header)
            cells: dict[str, list[str]] = {key: [] for key in wanted}
            lines: list[int] = []

            def flush() -> None:
                if lines:
                    converted = _convert(source, cells, lines, wanted, sentinels, angle_limit, angle_unit)
                    for key in wanted:
                        parts[key].append(converted[key])
                        cells[key].clear()
                    line_parts.append(np.array(lines, dtype=np.int64))
                    lines.clear()

            for row in reader:
                if not "".join(row).strip():
                    continue
                if len(row) != width:
                    flush()  # a problem earlier in the file is reported first
                    raise _fail(
                        source,
                        f"line {reader.line_num}",
                        f"{len(row)} fields but the header has {width} (truncated or malformed)",
                    )
                lines.append(reader.line_num)
                for key, j in index.items():
                    cells[key].append(row[j])
                if len(lines) >= _CHUNK:
                    flush()
            flush()
    except UnicodeDecodeError:
        raise _not_utf8(path, source) from None
    except csv.Error as e:
        raise _fail(source, f"line {reader.line_num}", f"not readable as CSV: {e}") from None
    if not line_parts:
        return {key: np.empty(0) for key in wanted}, np.empty(0, dtype=np.int64)
    columns = {}
    for key in wanted:
        columns[key] = np.concatenate(parts[key])
        parts[key].clear()
    return columns, np.concatenate(line_parts)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except (ValueError, OverflowError):
        return False
    return True


def _convert(
    source: str,
    cells: dict[str, list[str]],
    lines: list[int],
    wanted: dict[str, str],
    sentinels: list[float],
    angle_limit: float,
    angle_unit: str,
) -> dict[str, np.ndarray]:
    """One chunk of text cells as floats; the earliest bad cell (by line, then column) raises."""
    out: dict[str, np.ndarray] = {}
    problems: list[tuple[int, int, str, str]] = []  # (row in chunk, column order, column, what)
    for order, (key, col) in enumerate(wanted.items()):
        raw = cells[key]
        try:
            v = np.array(raw, dtype=float)
        except (ValueError, OverflowError):
            first = next(i for i, cell in enumerate(raw) if not _is_number(cell))
            problems.append((first, order, col, f"{raw[first].strip()!r} is not a number"))
            v = np.array(raw[:first], dtype=float)  # the cells before it are checked too
        out[key] = v
        finite = np.isfinite(v)
        if not finite.all():
            i = int(np.argmin(finite))
            problems.append((i, order, col, f"{raw[i].strip()!r} is not finite"))
        if key != "time" and sentinels:
            hit = np.nonzero(np.isin(v, sentinels))[0]
            if hit.size:
                i = int(hit[0])
                problems.append(
                    (
                        i,
                        order,
                        col,
                        f"{raw[i].strip()} is a missing-data sentinel (sentinels: {', '.join(f'{s:g}' for s in sentinels)})",
                    )
                )
        if key in ("roll", "pitch"):
            beyond = np.nonzero(np.abs(v) > angle_limit)[0]
            if beyond.size:
                i = int(beyond[0])
                problems.append(
                    (
                        i,
                        order,
                        col,
                        (
                            f"{raw[i].strip()} {angle_unit} is beyond +-{MAX_ANGLE_DEG:g} degrees: {key} must lie within "
                            f"+-{angle_limit:.10g} {angle_unit} (is angle_unit = {angle_unit!r} right?)"
                        ),
                    )
                )
    if problems:
        i, _, col, what = min(problems, key=lambda p: (p[0], p[1]))
        raise _fail(source, f"line {lines[i]}, column {col!r}", what)
    return out
