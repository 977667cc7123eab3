"""Bezier algebra in the standard Bernstein basis: evaluation, derivatives, elevation, hull bounds.

Numeric functions take control points as an array of shape (n + 1, d). The ``*_matrix`` functions
return exact ``Fraction`` matrices that map control points linearly, so the encoding can apply the
same algebra to solver expressions without rounding.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def bernstein(n: int, k: int, s: ArrayLike) -> FloatArray:
    """Return B_k^n(s) = C(n, k) (1 - s)^(n - k) s^k, the standard Bernstein basis polynomial."""
    s = np.asarray(s, dtype=np.float64)
    return np.asarray(comb(n, k) * (1.0 - s) ** (n - k) * s**k, dtype=np.float64)


def evaluate(points: ArrayLike, s: ArrayLike) -> FloatArray:
    """Evaluate a Bezier curve at parameters ``s`` in [0, 1] by de Casteljau's algorithm.

    Args:
        points: Control points, shape (n + 1, d) (or (n + 1,) for a scalar curve).
        s: Parameter values, any shape.

    Returns:
        Curve values of shape ``s.shape + (d,)`` (or ``s.shape`` for a scalar curve).
    """
    p = np.asarray(points, dtype=np.float64)
    scalar = p.ndim == 1
    if scalar:
        p = p[:, None]
    s_arr = np.asarray(s, dtype=np.float64)
    flat = s_arr.reshape(-1, 1)
    work = np.broadcast_to(p, (flat.shape[0], *p.shape)).copy()
    for r in range(p.shape[0] - 1, 0, -1):
        work = (1.0 - flat[:, :, None]) * work[:, :r] + flat[:, :, None] * work[:, 1 : r + 1]
    out = work[:, 0].reshape(*s_arr.shape, p.shape[1])
    return np.asarray(out[..., 0] if scalar else out, dtype=np.float64)


def derivative(points: ArrayLike, order: int = 1) -> FloatArray:
    """Return the exact control points of the ``order``-th derivative (degree n - order).

    The first derivative has control points n (p_{k+1} - p_k); the second
    n (n - 1) (p_{k+2} - 2 p_{k+1} + p_k).
    """
    p = np.asarray(points, dtype=np.float64)
    for _ in range(order):
        n = p.shape[0] - 1
        if n < 1:
            raise ValueError("cannot differentiate a constant curve further")
        p = n * np.diff(p, axis=0)
    return p


def elevate(points: ArrayLike, times: int = 1) -> FloatArray:
    """Return the control points of the same curve written with degree n + ``times``."""
    p = np.asarray(points, dtype=np.float64)
    matrix = np.array(elevation_matrix(p.shape[0] - 1, times), dtype=np.float64)
    return np.tensordot(matrix, p, axes=(1, 0))


def hull_bounds(points: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Return (lower, upper) bounds per coordinate that hold on the whole curve (property P1)."""
    p = np.asarray(points, dtype=np.float64)
    return p.min(axis=0), p.max(axis=0)


@cache
def elevation_matrix(n: int, times: int = 1) -> tuple[tuple[Fraction, ...], ...]:
    """Exact matrix E with q = E p mapping degree-n control points p to degree n + ``times``.

    Row j holds C(n, k) C(times, j - k) / C(n + times, j) in column k.
    """
    if n < 0 or times < 0:
        raise ValueError("degree and elevation must be non-negative")
    m = n + times
    rows = []
    for j in range(m + 1):
        rows.append(
            tuple(
                Fraction(comb(n, k) * comb(times, j - k), comb(m, j))
                if 0 <= j - k <= times
                # A zero where the binomial C(times, j - k) vanishes.
                else Fraction(0)
                for k in range(n + 1)
            )
        )
    return tuple(rows)


@cache
def derivative_matrix(n: int, order: int = 1) -> tuple[tuple[int, ...], ...]:
    """Exact integer matrix D with d = D p: the ``order``-th derivative's control points."""
    if n < 0 or not 0 <= order <= n:
        raise ValueError(f"a degree-{n} curve has no derivative of order {order}")
    rows: list[list[int]] = [[int(i == j) for j in range(n + 1)] for i in range(n + 1)]
    degree = n
    for _ in range(order):
        rows = [
            [degree * (rows[i + 1][j] - rows[i][j]) for j in range(n + 1)] for i in range(degree)
        ]
        degree -= 1
    return tuple(tuple(r) for r in rows)
