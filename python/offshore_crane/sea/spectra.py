"""Wave spectra and sea-state presets.

Both spectra are one-sided densities ``S(omega)`` in m^2 s/rad over the angular frequency
omega in rad/s, in the form of DNV-RP-C205 (2019), section 3.5.5, and IEC TS 62600-2:

    S_PM(omega) = 5/16 Hs^2 omega_p^4 omega^-5 exp(-5/4 (omega / omega_p)^-4)
    S_J(omega)  = A_gamma S_PM(omega) gamma^exp(-(omega - omega_p)^2 / (2 sigma^2 omega_p^2))

with ``omega_p = 2 pi / Tp``, ``sigma = 0.07`` for omega <= omega_p and 0.09 above, and the
normalization ``A_gamma = 1 - 0.287 ln(gamma)``, so that the zeroth moment is
``m0 = int S d omega = Hs^2 / 16`` (exactly for Pierson-Moskowitz, to a fraction of a percent
for JONSWAP with 1 <= gamma <= 7). gamma = 1 is Pierson-Moskowitz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import portable
from .._checks import positive
from .._core import InvalidInputError

__all__ = [
    "pierson_moskowitz_spectrum",
    "jonswap_spectrum",
    "SeaState",
    "WMO_SEA_STATES",
    "sea_state",
    "PAPER_SEA_STATE_III",
    "PAPER_SEA_STATE_IV",
]


def _omega(omega: ArrayLike) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidInputError("omega must be finite and >= 0 rad/s")
    return w


def pierson_moskowitz_spectrum(omega: ArrayLike, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectrum S(omega), m^2 s/rad, for significant wave height ``hs`` (m)
    and peak period ``tp`` (s). Zero at omega = 0."""
    w = _omega(omega)
    hs = positive("hs", hs, "m")
    wp = 2 * np.pi / positive("tp", tp, "s")
    out = np.zeros_like(w)
    pos = w > 0
    r = w[pos] / wp
    # Powers and exponentials from offshore_crane.portable: a spectrum decides a run's sea,
    # and numpy's kernels for them differ in the last bits from one CPU to the next.
    out[pos] = (
        5.0
        / 16.0
        * (hs * hs)
        * portable.power(wp, 4.0)
        * portable.power(w[pos], -5.0)
        * portable.exp(-1.25 * portable.power(r, -4.0))
    )
    return out


def jonswap_spectrum(omega: ArrayLike, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectrum S(omega), m^2 s/rad (DNV-RP-C205 3.5.5.2), peak enhancement
    ``gamma`` in [1, 7] (3.3 is the JONSWAP mean; 1 gives Pierson-Moskowitz)."""
    gamma = float(gamma)
    if not np.isfinite(gamma) or not 1.0 <= gamma <= 7.0:
        raise InvalidInputError(f"gamma = {gamma!r} is not allowed: must be in [1, 7]")
    w = _omega(omega)
    wp = 2 * np.pi / positive("tp", tp, "s")
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = portable.power(gamma, portable.exp(-((w - wp) ** 2) / (2 * sigma * sigma * (wp * wp))))
    spectrum: np.ndarray = (1 - 0.287 * portable.log(gamma)) * pierson_moskowitz_spectrum(w, hs, tp) * peak
    return spectrum


@dataclass(frozen=True)
class SeaState:
    """A sea state by WMO code: the significant wave height range and a representative
    significant height and peak period (m, s)."""

    code: int
    name: str
    hs_range: tuple[float, float]
    hs: float
    tp: float

    def spectrum(self, omega: ArrayLike, gamma: float = 3.3) -> np.ndarray:
        """The JONSWAP spectrum of this sea state's representative Hs and Tp."""
        if self.hs == 0:
            return np.zeros_like(np.asarray(omega, dtype=float))
        return jonswap_spectrum(omega, self.hs, self.tp, gamma)


# WMO sea state code (WMO No. 306, code table 3700): the Hs ranges. Representative Hs and the
# most probable modal (peak) period for open-ocean North Atlantic seas from Lee and Bales
# (1984), as tabulated for NATO STANAG 4194 and in Fossen (2011), "Handbook of Marine Craft
# Hydrodynamics and Motion Control", table 8.3. Codes 0-1 have no meaningful peak period;
# their Tp is that of code 2, for completeness.
WMO_SEA_STATES: dict[int, SeaState] = {
    0: SeaState(0, "calm (glassy)", (0.0, 0.0), 0.0, 7.5),
    1: SeaState(1, "calm (rippled)", (0.0, 0.1), 0.05, 7.5),
    2: SeaState(2, "smooth (wavelets)", (0.1, 0.5), 0.3, 7.5),
    3: SeaState(3, "slight", (0.5, 1.25), 0.88, 7.5),
    4: SeaState(4, "moderate", (1.25, 2.5), 1.88, 8.8),
    5: SeaState(5, "rough", (2.5, 4.0), 3.25, 9.7),
    6: SeaState(6, "very rough", (4.0, 6.0), 5.0, 12.4),
}


def sea_state(code: int) -> SeaState:
    """The preset of a WMO sea state code, 0 to 6."""
    if code not in WMO_SEA_STATES:
        raise InvalidInputError(f"sea state code = {code!r} is not allowed: must be an integer 0 to 6")
    return WMO_SEA_STATES[code]


PAPER_SEA_STATE_III = WMO_SEA_STATES[3]
"""What the reproduction uses for the paper's Sea State III: Hs = 0.88 m, Tp = 7.5 s, JONSWAP
gamma = 3.3 (the paper generated its seas with the MSS toolbox and gives no parameters)."""

PAPER_SEA_STATE_IV = WMO_SEA_STATES[4]
"""What the reproduction uses for the paper's Sea State IV: Hs = 1.88 m, Tp = 8.8 s."""
