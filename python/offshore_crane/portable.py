"""Elementary functions that give the same bits on every CPU.

numpy picks its ``exp``, ``log``, ``power``, ``tanh`` and complex-product kernels for the CPU
at run time: AVX-512 on one machine, AVX2 with fused multiply-adds on another, the SSE
baseline on a third. They differ in the last bits (measured: the amplitudes of a Sea State
III sea and its ship-motion coefficients changed between the three), and a run fed by them
would differ too. Every number that decides a run (spectra, wave components, RAOs, shapers,
campaign designs, measured-record splines) is computed here instead, with the core's
``libm`` (plain Rust, no CPU dispatch, no fused multiply-add contraction). Real ``+ - * /``
and ``sqrt`` are correctly rounded in IEEE arithmetic whatever the kernel, so numpy's are
kept; complex products and quotients are spelled out in them.

Each function takes a float or an array-like and returns a float or an array of its shape.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from . import _core

__all__ = ["exp", "log", "sin", "cos", "tanh", "power", "cis", "complex_multiply", "complex_reciprocal"]

Real = float | int


def _unary(f: Callable[[np.ndarray], np.ndarray], x: ArrayLike) -> float | np.ndarray:
    a = np.asarray(x, dtype=float)
    out = f(a)
    return float(out) if a.ndim == 0 else out


@overload
def exp(x: Real) -> float: ...
@overload
def exp(x: ArrayLike) -> np.ndarray: ...
def exp(x: ArrayLike) -> float | np.ndarray:
    """e^x."""
    return _unary(_core.portable_exp, x)


@overload
def log(x: Real) -> float: ...
@overload
def log(x: ArrayLike) -> np.ndarray: ...
def log(x: ArrayLike) -> float | np.ndarray:
    """The natural logarithm (NaN below 0, -inf at 0)."""
    return _unary(_core.portable_log, x)


@overload
def sin(x: Real) -> float: ...
@overload
def sin(x: ArrayLike) -> np.ndarray: ...
def sin(x: ArrayLike) -> float | np.ndarray:
    """sin x, x in rad."""
    return _unary(_core.portable_sin, x)


@overload
def cos(x: Real) -> float: ...
@overload
def cos(x: ArrayLike) -> np.ndarray: ...
def cos(x: ArrayLike) -> float | np.ndarray:
    """cos x, x in rad."""
    return _unary(_core.portable_cos, x)


@overload
def tanh(x: Real) -> float: ...
@overload
def tanh(x: ArrayLike) -> np.ndarray: ...
def tanh(x: ArrayLike) -> float | np.ndarray:
    """tanh x."""
    return _unary(_core.portable_tanh, x)


@overload
def power(x: Real, y: Real) -> float: ...
@overload
def power(x: ArrayLike, y: ArrayLike) -> np.ndarray: ...
def power(x: ArrayLike, y: ArrayLike) -> float | np.ndarray:
    """x^y, broadcast as numpy broadcasts."""
    a, b = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = _core.portable_pow(np.asarray(a, order="C"), np.asarray(b, order="C"))
    return float(out) if a.ndim == 0 else out


def cis(x: ArrayLike) -> np.ndarray:
    """e^{i x} = cos x + i sin x, complex."""
    a = np.asarray(x, dtype=float)
    out = np.empty(a.shape, dtype=complex)
    out.real = _core.portable_cos(a)
    out.imag = _core.portable_sin(a)
    return out


def complex_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """a b = (Re a Re b - Im a Im b) + i (Re a Im b + Im a Re b), from real products and sums
    (numpy's complex product fuses them into multiply-adds on some CPUs and not on others)."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    ar, ai, br, bi = a.real, a.imag, b.real, b.imag
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=complex)
    out.real = ar * br - ai * bi
    out.imag = ar * bi + ai * br
    return out


def complex_reciprocal(a: ArrayLike) -> np.ndarray:
    """1 / a = (Re a - i Im a) / |a|^2, for a well away from 0 and from overflow (the squares
    must not overflow: |a| < 1e154)."""
    a = np.asarray(a, dtype=complex)
    square = a.real * a.real + a.imag * a.imag
    out = np.empty(a.shape, dtype=complex)
    out.real = a.real / square
    out.imag = -a.imag / square
    return out
