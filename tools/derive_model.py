"""Derive the offshore-crane equations of motion from the paper's kinematics and energies.

This is the reproducible derivation behind ``rust/core/src/model.rs`` and ``docs/model.md``.
It starts from nothing but the paper's eqs. (1), (2), (4) and (5):

* trolley position ``p_t`` (eq. 1) and payload position ``p_l`` (eq. 2) in the inertial frame,
  with the ship's heave z(t), roll phi(t) and pitch psi(t) prescribed functions of time;
* kinetic energy ``T = m_t |dp_t/dt|^2 / 2 + m_p |dp_l/dt|^2 / 2`` (eq. 4);
* potential energy ``V`` exactly as printed in eq. (5);

and applies Lagrange's equations ``d/dt dL/dqd_i - dL/dq_i = Q_i`` with
q = [x, y, l, delta, theta].  The result is written as

    M(q, t) qdd + h(q, qd, t) = Q,

and split the way the paper prints it, ``h = C(q, qd, t) qd + G(q, t)``, with

* ``G = h(qd = 0)``: everything that does not multiply a crane velocity;
* ``C`` = Christoffel symbols of M (the crane-velocity products, the only choice that makes
  ``dM/dt - 2C`` skew-symmetric for the crane part) plus the unique coefficients of the terms
  linear in qd (the Coriolis terms of the ship's rotation, and dM/dt through psi and phi).

Run ``python tools/derive_model.py`` to print the derived entries and the table of printed
entries of section 2.2 that differ from the derivation (the table in docs/model.md).
``tests/test_derivation.py`` evaluates the same expressions numerically and compares them
with the Rust core, so the code cannot drift from the derivation.

Requires sympy (a development dependency: ``pip install .[dev]``).
"""

from __future__ import annotations

import functools
import random
import sys

import sympy as sp

t = sp.Symbol("t", real=True)
m_t, m_p, h_c, g = sp.symbols("m_t m_p h g", positive=True)

# Generalized coordinates and the ship motion, as functions of time.
_Q_NAMES = ("x", "y", "l", "delta", "theta")
_SHIP_NAMES = ("z", "phi", "psi")
_qf = [sp.Function(n, real=True)(t) for n in _Q_NAMES]
_sf = [sp.Function(n, real=True)(t) for n in _SHIP_NAMES]

# Plain symbols that replace the functions and their derivatives after differentiation.
q = sp.symbols("x y l delta theta", real=True)
qd = sp.symbols("xd yd ld deltad thetad", real=True)
qdd = sp.symbols("xdd ydd ldd deltadd thetadd", real=True)
z, phi, psi = sp.symbols("z phi psi", real=True)
zd, phid, psid = sp.symbols("zd phid psid", real=True)
zdd, phidd, psidd = sp.symbols("zdd phidd psidd", real=True)
SHIP = (z, zd, zdd, phi, phid, phidd, psi, psid, psidd)
"""Ship-motion symbols in the order the Python API uses: [z, dz, ddz, phi, dphi, ddphi, ...]."""


def _to_symbols(expr: sp.Expr) -> sp.Expr:
    """Replace f(t), f'(t), f''(t) by plain symbols (second derivatives first)."""
    subs = {}
    for f, s, sd, sdd in zip(_qf, q, qd, qdd, strict=True):
        subs[f.diff(t, 2)] = sdd
        subs[f.diff(t)] = sd
        subs[f] = s
    for f, s, sd, sdd in zip(_sf, (z, phi, psi), (zd, phid, psid), (zdd, phidd, psidd), strict=True):
        subs[f.diff(t, 2)] = sdd
        subs[f.diff(t)] = sd
        subs[f] = s
    # Second derivatives first, then first derivatives, then the functions themselves, so
    # that f(t) is never replaced inside an unevaluated Derivative.
    out = expr.subs({k: v for k, v in subs.items() if k.is_Derivative and k.derivative_count == 2})
    out = out.subs({k: v for k, v in subs.items() if k.is_Derivative and k.derivative_count == 1})
    return out.subs({k: v for k, v in subs.items() if not k.is_Derivative})


def positions() -> tuple[sp.Matrix, sp.Matrix]:
    """Trolley and payload positions in the inertial frame, eqs. (1) and (2), as printed."""
    x, y, l, de, th = _qf
    zz, ph, ps = _sf
    sin, cos = sp.sin, sp.cos
    p_t = sp.Matrix(
        [
            x * cos(ps) + y * sin(ph) * sin(ps) + h_c * cos(ph) * sin(ps),
            y * cos(ph) - h_c * sin(ph),
            zz - x * sin(ps) + y * sin(ph) * cos(ps) + h_c * cos(ph) * cos(ps),
        ]
    )
    p_l = p_t + sp.Matrix([-l * cos(th) * sin(de), l * sin(th), -l * cos(th) * cos(de)])
    return p_t, p_l


def energies() -> tuple[sp.Expr, sp.Expr]:
    """Kinetic energy (eq. 4) and potential energy (eq. 5, as printed) in terms of f(t)."""
    x, y, l, de, th = _qf
    zz, ph, ps = _sf
    p_t, p_l = positions()
    v_t = p_t.diff(t)
    v_l = p_l.diff(t)
    kinetic = m_t * (v_t.T * v_t)[0] / 2 + m_p * (v_l.T * v_l)[0] / 2
    potential = (m_t + m_p) * g * (
        zz - x * sp.sin(ps) + y * sp.sin(ph) * sp.cos(ps) + h_c * sp.cos(ps) * sp.cos(ph)
    ) - m_p * g * l * sp.cos(de) * sp.cos(th)
    return kinetic, potential


@functools.lru_cache(maxsize=1)
def derive() -> tuple[sp.Matrix, sp.Matrix]:
    """Lagrange's equations: returns (M, h) with M(q, t) qdd + h(q, qd, t) = Q."""
    kinetic, potential = energies()
    lagrangian = kinetic - potential
    eoms = []
    for f in _qf:
        fd = f.diff(t)
        eom = lagrangian.diff(fd).diff(t) - lagrangian.diff(f)
        eoms.append(sp.expand(_to_symbols(eom)))
    mass = sp.Matrix(5, 5, lambda i, j: sp.expand(eoms[i].diff(qdd[j])))
    rest = sp.Matrix([sp.expand(eoms[i] - sum(mass[i, j] * qdd[j] for j in range(5))) for i in range(5)])
    return mass, rest


@functools.lru_cache(maxsize=1)
def split_c_g() -> tuple[sp.Matrix, sp.Matrix]:
    """The paper's split h = C qd + G, with C = Christoffel(M) + linear-in-qd coefficients."""
    mass, rest = derive()
    zero = {v: 0 for v in qd}
    gravity = sp.Matrix([sp.expand(rest[i].subs(zero)) for i in range(5)])
    coriolis = sp.zeros(5, 5)
    for i in range(5):
        for j in range(5):
            christoffel = (
                sum(
                    (mass[i, j].diff(q[k]) + mass[i, k].diff(q[j]) - mass[j, k].diff(q[i])) * qd[k]
                    for k in range(5)
                )
                / 2
            )
            linear = rest[i].diff(qd[j]).subs(zero)
            coriolis[i, j] = sp.expand(christoffel + linear)
    return coriolis, gravity


def paper_printed() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """The entries of M, C and G exactly as printed in section 2.2 of the paper."""
    x, y, l, de, th = q
    _, _, ld, ded, thd = qd  # the gantry's and trolley's rates do not enter M, C or G
    sin, cos = sp.sin, sp.cos
    sdp, cdp = sin(de - psi), cos(de - psi)
    st, ct, sph, cph = sin(th), cos(th), sin(phi), cos(phi)
    mtp = m_t + m_p

    mm = sp.zeros(5, 5)
    mm[0, 0] = mm[1, 1] = mtp
    mm[0, 2] = mm[2, 0] = -m_p * ct * sdp
    mm[0, 3] = mm[3, 0] = -m_p * l * ct * cdp
    mm[0, 4] = mm[4, 0] = m_p * l * st * sdp
    mm[1, 2] = mm[2, 1] = m_p * (-sph * cdp * ct + st * cph)
    mm[1, 3] = mm[3, 1] = m_p * l * sph * ct * sdp
    mm[1, 4] = mm[4, 1] = m_p * l * (st * sph * cdp + ct * cph)
    mm[2, 2] = m_p
    mm[3, 3] = m_p * l**2 * ct**2
    mm[4, 4] = m_p * l**2

    c = sp.zeros(5, 5)
    c[0, 1] = 2 * mtp * psid * sph
    c[0, 2] = m_p * (thd * st * sdp - ded * ct * cdp)
    c[0, 3] = m_p * (-l * ct * cdp + l * thd * st * cdp + l * ded * ct * sdp)
    c[0, 4] = m_p * thd * (l * st * sdp + l * ded * ct * sdp + l * ded * st * cdp)
    c[1, 0] = -2 * mtp * psid * sph
    c[1, 2] = m_p * (thd * sph * st * cdp + thd * cph * ct + ded * sph * ct * sdp)
    c[1, 3] = m_p * (l * sph * ct * sdp - l * thd * sph * st * sdp + l * ded * sph * ct * cdp)
    c[1, 4] = m_p * (
        l * sph * st * cdp
        + l * thd * cph * ct
        + l * ded * sph * ct * cdp
        - l * thd * cph * st
        - l * ded * sph * st * sdp
    )
    c[2, 0] = 2 * m_p * psid * ct * cdp
    c[2, 1] = -2 * m_p * (phid * cph * ct * cdp + phid * sph * st + psid * sph * ct * sdp)
    c[2, 3] = -m_p * l * ded * ct**2
    c[2, 4] = -m_p * l * thd
    c[3, 0] = -2 * m_p * l * psid * ct * sdp
    c[3, 1] = 2 * m_p * l * ct * (phid * cph * sdp - psid * sph * cdp)
    c[3, 2] = m_p * l * ded * ct**2
    c[3, 3] = m_p * l * ct * (l * ct - l * thd * st)
    c[3, 4] = -m_p * l**2 * ded * st * ct
    c[4, 0] = -2 * m_p * l * psid * st * cdp
    c[4, 1] = 2 * m_p * l * (phid * cph * st * cdp - phid * sph * ct + psid * sph * st * sdp)
    c[4, 2] = m_p * l * thd
    c[4, 3] = m_p * l**2 * ded * st * ct
    c[4, 4] = m_p * l * ld

    gz = zdd + g
    gg = sp.zeros(5, 1)
    gg[0] = mtp * (
        -x * psid**2
        + y * psidd * sph
        + 2 * y * phid * psid * cph
        + h_c * psidd * cph
        - 2 * h_c * phid * psid * sph
        - gz * sin(psi)
    )
    gg[1] = mtp * (
        -x * psid * sph
        - h_c * phidd
        - y * psid**2 * sph**2
        - h_c * psid**2 * sph * cph
        - y * phid**2
        + gz * sph * cos(psi)
    )
    gg[2] = m_p * (
        x * psid * ct * cdp
        + x * psid**2 * ct * sdp
        + (2 * h_c * phid * psid - y * psidd) * sph * ct * sdp
        - (2 * y * phid * psid + h_c * psidd) * cph * ct * sdp
        + (y * (psid**2 + phid**2) + h_c * phidd) * sph * ct * cdp
        + (h_c * (phid**2 + psid**2) - y * phidd) * cph * ct * cdp
        + (h_c * phid**2 - y * phidd) * sph * st
        - (y * phid**2 + h_c * phidd) * cph * st
        - gz * ct * cos(de)
    )
    gg[3] = (
        m_p
        * l
        * (
            -x * psid * ct * sdp
            + x * psid**2 * ct * cdp
            + (2 * h_c * phid * psid - y * psidd) * sph * ct * cdp
            - (h_c * psidd + 2 * y * phid * psid) * cph * ct * cdp
            - (y * (phid**2 + psid**2) + h_c * phidd) * sph * ct * sdp
            + (y * phidd - h_c * (phid**2 + psid**2)) * cph * ct * sdp
            + gz * ct * sin(de)
        )
    )
    gg[4] = (
        m_p
        * l
        * (
            -x * psid * st * cdp
            - x * psid**2 * st * sdp
            + (y * psidd - 2 * h_c * phid * psid) * sph * st * sdp
            + (2 * y * phid * psid + h_c * psidd) * cph * st * sdp
            - (y * (phid**2 + psid**2) + h_c * phidd) * sph * st * cdp
            + (y * phidd - h_c * (phid**2 + psid**2)) * cph * st * cdp
            + (h_c * phid**2 - y * phidd) * sph * ct
            - (y * phid**2 + h_c * phidd) * cph * ct
            + gz * st * cos(de)
        )
    )
    return mm, c, gg


ALL_SYMBOLS = (m_t, m_p, h_c, g, *q, *qd, *SHIP)


def random_point(rng: random.Random) -> dict[sp.Symbol, float]:
    """A random physical state with ship motion, for numerical comparison of expressions."""
    vals = {m_t: rng.uniform(1e3, 1e4), m_p: rng.uniform(1e3, 3e4), h_c: rng.uniform(5, 20), g: 9.81}
    ranges = [(-5, 5), (-5, 5), (2, 15), (-0.6, 0.6), (-0.6, 0.6)]
    for s, (lo, hi) in zip(q, ranges, strict=True):
        vals[s] = rng.uniform(lo, hi)
    for s in qd:
        vals[s] = rng.uniform(-1, 1)
    for s in SHIP:
        vals[s] = rng.uniform(-0.5, 0.5)
    return vals


def _differs(a: sp.Expr, b: sp.Expr, points: list[dict]) -> bool:
    """Numerical inequality test at random points (robust where simplify() is slow)."""
    fa = sp.lambdify(ALL_SYMBOLS, a, "math")
    fb = sp.lambdify(ALL_SYMBOLS, b, "math")
    for p in points:
        args = [p[s] for s in ALL_SYMBOLS]
        va, vb = float(fa(*args)), float(fb(*args))
        if abs(va - vb) > 1e-9 * max(1.0, abs(va), abs(vb)):
            return True
    return False


_PRETTY = {
    "deltad": "δ̇",
    "thetad": "θ̇",
    "xd": "ẋ",
    "yd": "ẏ",
    "ld": "l̇",
    "psid": "ψ̇",
    "phid": "φ̇",
    "zdd": "z̈",
    "psidd": "ψ̈",
    "phidd": "φ̈",
    "delta": "δ",
    "theta": "θ",
    "psi": "ψ",
    "phi": "φ",
    "m_p": "m_p",
    "m_t": "m_t",
}


def pretty(expr: sp.Expr) -> str:
    """A compact one-line rendering for the docs table."""
    text = sp.sstr(sp.factor_terms(sp.trigsimp(expr)))
    for key in sorted(_PRETTY, key=len, reverse=True):
        text = text.replace(key, _PRETTY[key])
    return text.replace("**", "^")


def _entries() -> list[tuple[str, sp.Expr, sp.Expr]]:
    """Every entry of M, C and G: (name, printed, derived)."""
    mass, _ = derive()
    coriolis, gravity = split_c_g()
    pm, pc, pg = paper_printed()
    out = []
    for i in range(5):
        for j in range(5):
            out.append((f"m{i + 1}{j + 1}", pm[i, j], mass[i, j]))
    for i in range(5):
        for j in range(5):
            out.append((f"c{i + 1}{j + 1}", pc[i, j], coriolis[i, j]))
    for i in range(5):
        out.append((f"g{i + 1}", pg[i], gravity[i]))
    return out


def _differing() -> list[tuple[str, sp.Expr, sp.Expr]]:
    rng = random.Random(7)
    points = [random_point(rng) for _ in range(4)]
    return [e for e in _entries() if _differs(e[1], e[2], points)]


def differing_entry_names() -> list[str]:
    """Names of the printed entries of section 2.2 that differ from the derivation."""
    return [name for name, _, _ in _differing()]


def paper_differences() -> list[tuple[str, str, str, str]]:
    """Printed entries that differ: (name, printed, derived, derived - printed), rendered."""
    return [
        (name, pretty(printed), pretty(derived), pretty(sp.expand(derived - printed)))
        for name, printed, derived in _differing()
    ]


def row_sums_differ() -> list[int]:
    """Rows i where the printed (C qd + G)_i differs from the derived h_i (1-based)."""
    rng = random.Random(11)
    points = [random_point(rng) for _ in range(4)]
    _, rest = derive()
    _, pc, pg = paper_printed()
    out = []
    for i in range(5):
        printed = sum(pc[i, j] * qd[j] for j in range(5)) + pg[i]
        if _differs(rest[i], printed, points):
            out.append(i + 1)
    return out


def main() -> int:
    mass, _ = derive()
    coriolis, gravity = split_c_g()
    print("# Derived from eqs. (1), (2), (4), (5) by Lagrange's method\n")
    for i in range(5):
        for j in range(i, 5):
            if sp.trigsimp(mass[i, j]) != 0:
                print(f"m{i + 1}{j + 1} = {pretty(mass[i, j])}")
    print()
    for i in range(5):
        for j in range(5):
            if coriolis[i, j] != 0:
                print(f"c{i + 1}{j + 1} = {pretty(coriolis[i, j])}")
    print()
    for i in range(5):
        print(f"g{i + 1} = {pretty(gravity[i])}")
    print("\n# Printed entries of section 2.2 that differ from the derivation\n")
    print("| entry | printed | derived | derived - printed |")
    print("| --- | --- | --- | --- |")
    for name, printed, derived, difference in paper_differences():
        print(f"| {name} | `{printed}` | `{derived}` | `{difference}` |")
    print(f"\nRows whose printed C qd + G differs from the derived h: {row_sums_differ()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
