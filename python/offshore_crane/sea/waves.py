"""Irregular long-crested or short-crested waves as a sum of sinusoids.

The frequency range is split into N equal bins, one frequency is drawn uniformly inside each
bin (so the record never repeats, unlike equally spaced frequencies), and each component gets

    a_i = sqrt(2 S(omega_i) d_omega),   a uniform random phase,   a direction

where the direction is the mean heading, or drawn from the cos^2s spreading function
``D(beta) ~ cos^(2s)((beta - beta_0) / 2)`` (Longuet-Higgins et al. 1963) when a spreading
exponent s is given. Frequencies, phases and directions come from one
``numpy.random.Generator`` seeded by the caller, in that order: the same seed gives the same
sea, bit for bit.

Heading convention: ``heading_deg`` is the direction the waves travel towards, measured from
the ship's x_s axis (its bow) towards y_s (port): 0 is a following sea, 180 a head sea, 90 a
beam sea travelling from starboard to port. The elevation at a point (x, y) of the ship frame
is ``eta = sum a cos(omega t - k (x cos beta + y sin beta) + eps)`` with the deep-water
dispersion relation ``k = omega^2 / g``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import portable
from .._checks import positive
from .._core import InvalidInputError
from .spectra import SeaState, jonswap_spectrum

__all__ = ["WaveComponents", "irregular_waves", "sea_state_waves"]


@dataclass(frozen=True)
class WaveComponents:
    """The sinusoids of an irregular sea: angular frequency (rad/s), amplitude (m), phase
    (rad) and direction of travel (rad, from the ship's x_s axis), each of shape (N,)."""

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    direction: np.ndarray
    gravity: float = 9.81

    @property
    def wavenumber(self) -> np.ndarray:
        """k = omega^2 / g (deep water), rad/m."""
        return np.asarray(self.omega**2 / self.gravity)

    def elevation(self, t: ArrayLike, x: float = 0.0, y: float = 0.0) -> np.ndarray:
        """Surface elevation at ship-frame point (x, y), m, at times t."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = self.wavenumber
        spatial = k * (x * np.cos(self.direction) + y * np.sin(self.direction))
        out = np.empty(len(t))
        for start in range(0, len(t), 4096):
            chunk = t[start : start + 4096]
            out[start : start + 4096] = (
                np.cos(np.outer(chunk, self.omega) - spatial + self.phase) @ self.amplitude
            )
        return out

    @property
    def significant_height(self) -> float:
        """4 sqrt(m0) of the discrete spectrum, m."""
        return float(4 * np.sqrt(0.5 * np.sum(self.amplitude**2)))


def _spreading_directions(rng: np.random.Generator, n: int, mean: float, s: float) -> np.ndarray:
    """Directions drawn from D(beta) ~ cos^(2s)((beta - mean) / 2) by inverting its CDF."""
    grid = np.linspace(-np.pi, np.pi, 4001)
    density = portable.power(portable.cos(grid / 2), 2 * s)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))])
    cdf /= cdf[-1]
    return mean + np.interp(rng.uniform(size=n), cdf, grid)


def irregular_waves(
    spectrum: Callable[[np.ndarray], np.ndarray],
    omega_min: float,
    omega_max: float,
    seed: int,
    n_components: int = 200,
    heading_deg: float = 180.0,
    spreading: float | None = None,
    gravity: float = 9.81,
) -> WaveComponents:
    """Waves with the one-sided spectrum ``spectrum(omega)`` (m^2 s/rad) between omega_min
    and omega_max (rad/s), from the random generator seeded with ``seed``.

    Parameters
    ----------
    spectrum : callable
        S(omega) for an array of omega.
    omega_min, omega_max : float
        The frequency range, rad/s (0 < omega_min < omega_max).
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same waves.
    n_components : int
        Number of bins (and sinusoids), >= 1.
    heading_deg : float
        Mean direction of travel from the ship's bow, degrees (see the module docs).
    spreading : float, optional
        The exponent s of cos^2s directional spreading (s >= 1; typical wind seas 2 to 15).
        None gives long-crested waves.
    """
    lo = positive("omega_min", omega_min, "rad/s")
    hi = positive("omega_max", omega_max, "rad/s")
    if hi <= lo:
        raise InvalidInputError(f"omega_max = {hi!r} is not allowed: must be > omega_min = {lo!r} rad/s")
    n = int(n_components)
    if n < 1 or n != n_components:
        raise InvalidInputError(f"n_components = {n_components!r} is not allowed: must be an integer >= 1")
    if not np.isfinite(heading_deg):
        raise InvalidInputError(f"heading_deg = {heading_deg!r} is not allowed: must be finite")
    if spreading is not None and (not np.isfinite(spreading) or spreading < 1):
        raise InvalidInputError(f"spreading = {spreading!r} is not allowed: must be >= 1 (or None)")
    from ..forces import check_seed

    rng = np.random.default_rng(check_seed(seed))
    width = (hi - lo) / n
    omega = lo + width * (np.arange(n) + rng.uniform(size=n))
    phase = rng.uniform(0.0, 2 * np.pi, size=n)
    mean = np.deg2rad(heading_deg)
    direction = np.full(n, mean) if spreading is None else _spreading_directions(rng, n, mean, spreading)
    density = np.asarray(spectrum(omega), dtype=float)
    if density.shape != omega.shape or not np.all(np.isfinite(density)) or np.any(density < 0):
        raise InvalidInputError(
            "spectrum(omega) must return finite, non-negative densities, one per frequency"
        )
    return WaveComponents(
        omega, np.sqrt(2 * density * width), phase, direction, positive("gravity", gravity, "m/s^2")
    )


def sea_state_waves(
    state: SeaState,
    seed: int,
    gamma: float = 3.3,
    n_components: int = 200,
    heading_deg: float = 180.0,
    spreading: float | None = None,
    gravity: float = 9.81,
) -> WaveComponents:
    """JONSWAP waves of a sea state between 0.5 and 5 times the peak frequency (the
    spectrum outside holds under 0.3 % of the energy)."""
    wp = 2 * np.pi / state.tp
    if state.hs == 0:
        raise InvalidInputError(f"sea state {state.code} ({state.name}) has no waves")
    return irregular_waves(
        lambda w: jonswap_spectrum(w, state.hs, state.tp, gamma),
        0.5 * wp,
        5.0 * wp,
        seed,
        n_components,
        heading_deg,
        spreading,
        gravity,
    )
