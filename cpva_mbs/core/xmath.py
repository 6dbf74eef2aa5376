"""Math backends for physics kernels that must run both on NumPy and inside Exudyn.

Physics kernels (excitation, contact force, friction, arc-spring torque, ...) are written once
against a small namespace ``xm`` and evaluated either

* with :data:`NUMPY` -- plain floats or arrays, for unit tests, analysis and plots, or
* with the symbolic backend of :mod:`cpva_mbs.run.exudyn.symbolic`, which records an Exudyn
  expression tree that runs in C++ during the simulation (no Python per step).

A kernel may use only: ``+ - * / **``, comparisons, and ``xm.sin, cos, tan, atan, sqrt, exp,
log, abs, sign, minimum, maximum, where, atan2, real``. ``where(cond, a, b)`` replaces Python
``if`` (both branches are evaluated; keep them finite).
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _np_real(x: float) -> float:
    return float(x)


NUMPY = SimpleNamespace(
    name="numpy",
    sin=np.sin,
    cos=np.cos,
    tan=np.tan,
    atan=np.arctan,
    atan2=np.arctan2,
    sqrt=np.sqrt,
    exp=np.exp,
    log=np.log,
    abs=np.abs,
    sign=np.sign,
    minimum=np.minimum,
    maximum=np.maximum,
    where=np.where,
    real=_np_real,
    pi=math.pi,
)
"""NumPy backend: kernels evaluate on floats or arrays."""


def _py_where(cond, a, b):
    return a if cond else b


def _py_sign(x):
    return (x > 0) - (x < 0)


PYMATH = SimpleNamespace(
    name="python",
    sin=math.sin,
    cos=math.cos,
    tan=math.tan,
    atan=math.atan,
    atan2=math.atan2,
    sqrt=math.sqrt,
    exp=math.exp,
    log=math.log,
    abs=abs,
    sign=_py_sign,
    minimum=min,
    maximum=max,
    where=_py_where,
    real=float,
    pi=math.pi,
)
"""Plain-Python backend on floats: kernels as a Python user function (no NumPy overhead)."""


def cubic_step(xm, x, x0: float, h0, x1: float, h1):
    """Smooth cubic step of docs/theory.md §4 / the papers' eq. (5).

    ``h0`` for ``x <= x0``, ``h1`` for ``x >= x1`` and ``h0 + (h1-h0) z^2 (3-2z)`` with
    ``z = (x-x0)/(x1-x0)`` in between. ``x0 < x1`` are plain numbers.
    """
    if not x1 > x0:
        raise ValueError(f"cubic_step needs x0 < x1, got x0={x0}, x1={x1}")
    z = (x - x0) / (x1 - x0)
    zc = xm.minimum(xm.maximum(z, xm.real(0.0)), xm.real(1.0))
    return h0 + (h1 - h0) * zc * zc * (3.0 - 2.0 * zc)


def _in_powers_of(coefficients, centre: float, half: float) -> np.ndarray:
    """Power series in x of ``sum c_k u^k`` with ``u = (x - centre) / half``: Horner's rule on
    coefficient vectors (the same float operations as numpy's ``Polynomial(c)(u(x))``, without
    its per-operation object overhead)."""
    c = np.asarray(coefficients, float)
    x = np.array([-centre / half, 1.0 / half])
    acc = np.array([c[-1]])
    for ck in c[-2::-1]:
        acc = np.convolve(acc, x)
        acc[0] += ck
    nonzero = np.flatnonzero(acc)  # trailing zeros trimmed, as numpy's polynomial arithmetic does
    return acc[: nonzero[-1] + 1] if nonzero.size else acc[:1]


def power_series_fit(values, lo: float, hi: float, tolerance: float, max_degree: int, what: str, *,
                     relative: bool = False, check_points: int = 1201):
    """Chebyshev interpolation of ``values(x) -> (k, ...)`` (vectorised over x) on [lo, hi],
    converted to power series in x (lowest order first). The degree rises (6, 8, ...) until
    every row's error on a ``check_points`` grid is below ``tolerance`` (``relative``: times
    that row's largest magnitude). Returns ``(tuple of k coefficient tuples, error)``; raises
    ValueError naming ``what`` when ``max_degree`` is not enough."""
    from numpy.polynomial import chebyshev as cheb

    centre, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    check = np.linspace(lo, hi, check_points)
    exact = np.asarray(values(check), float)
    scale = np.maximum(np.abs(exact).max(axis=1), 1e-300) if relative else np.ones(len(exact))
    check_u = (check - centre) / half
    error = float("inf")
    for degree in range(6, max_degree + 1, 2):
        nodes = np.cos(np.pi * (np.arange(degree + 1) + 0.5) / (degree + 1))
        at = np.asarray(values(centre + half * nodes), float)
        series = [cheb.chebfit(nodes, row, degree) for row in at]
        # The Chebyshev series is the cheap test; converting to powers of x (a polynomial
        # composition, ~20x dearer) is only done for a degree that may pass.
        approx = np.array([cheb.chebval(check_u, c) for c in series])
        error = float((np.abs(approx - exact).max(axis=1) / scale).max())
        if error >= 2.0 * tolerance:
            continue
        power = [_in_powers_of(cheb.cheb2poly(c), centre, half) for c in series]
        approx = np.array([np.polynomial.polynomial.polyval(check, c) for c in power])
        error = float((np.abs(approx - exact).max(axis=1) / scale).max())
        if error < tolerance:
            return tuple(tuple(float(x) for x in c) for c in power), error
    raise ValueError(f"{what} not resolved to {tolerance:g} by degree {max_degree} (error {error:.2g})")
