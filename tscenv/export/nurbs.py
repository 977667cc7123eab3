"""A Bezier spline written exactly as a NURBS curve, and NURBS evaluation (Cox-de Boor, de Boor).

A spline of N Bezier slices of degree n, slice i on t in [i D, (i + 1) D] with s = (t - i D) / D,
is the clamped B-spline of order n + 1 (degree n) with unit weights whose knot vector is

    0 (n + 1 times), D (n times), 2 D (n times), ..., (N - 1) D (n times), N D (n + 1 times)

and whose control points are the slices' control points in order, the point shared by two
consecutive slices written once: N n + 1 points, N n + n + 2 = points + order knots. A knot of
multiplicity n in a degree-n B-spline leaves only C0 continuity there, so every knot span is one
polynomial piece; with Bezier end conditions (clamped ends, interior knots of full multiplicity)
the B-spline basis on span [i D, (i + 1) D] is exactly the Bernstein basis of s, so the NURBS at
parameter u = t *is* the spline at time t (Piegl & Tiller, The NURBS Book, section 5.6, Bezier
decomposition, read backwards). If two consecutive slices do not share their boundary point
exactly, that boundary gets multiplicity n + 1 and both points are written (still exact).

Knots are in seconds, so the curve parameter is the scenario time. OpenSCENARIO also gives each
control point a time, interpolated with the same basis functions as the positions; the time of
point k of slice i is (i n + k) D / n, and because Bernstein polynomials reproduce linear
functions (sum_k B_k^n(s) k / n = s), the NURBS's time coordinate is exactly t(u) = u: the
position at simulation time t is the spline's position at t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tscenv.export import ExportError
from tscenv.scenario.concrete import ActorTrajectory

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class NurbsCurve:
    """A NURBS curve as OpenSCENARIO writes it: order, control points with weights and times, knots.

    Raises:
        ExportError: The arrays do not form a valid NURBS (counts, order, monotonicity, weights).
    """

    order: int
    """ Order = degree + 1 """
    control_points: FloatArray
    """ Control points, shape (m, d) [m] """
    weights: FloatArray
    """ Weights, shape (m,), all positive (1 for a polynomial spline) """
    knots: FloatArray
    """ Non-decreasing knot vector, shape (m + order,) [s] """
    times: FloatArray
    """ OpenSCENARIO time of each control point, non-decreasing, shape (m,) [s] """

    def __post_init__(self) -> None:
        points = np.asarray(self.control_points, dtype=np.float64)
        weights = np.asarray(self.weights, dtype=np.float64)
        knots = np.asarray(self.knots, dtype=np.float64)
        times = np.asarray(self.times, dtype=np.float64)
        _check_shapes(self.order, points, weights, knots, times)
        _check_values(points, weights, knots, times)
        arrays = (points, weights, knots, times)
        for name, array in zip(
            ("control_points", "weights", "knots", "times"), arrays, strict=True
        ):
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def degree(self) -> int:
        """Degree = order - 1."""
        return self.order - 1

    @property
    def domain(self) -> tuple[float, float]:
        """Parameter interval [knots[degree], knots[m]] on which the curve is defined [s]."""
        m = self.control_points.shape[0]
        return float(self.knots[self.degree]), float(self.knots[m])


def _check_shapes(
    order: int, points: FloatArray, weights: FloatArray, knots: FloatArray, times: FloatArray
) -> None:
    """Raise ExportError unless the order and the array shapes make a NURBS curve."""
    if order < 2:
        raise ExportError(f"a NURBS curve needs order >= 2, got {order}")
    if points.ndim != 2 or points.shape[0] < order:
        raise ExportError(
            f"order {order} needs at least {order} control points of shape (m, d), "
            f"got {points.shape}"
        )
    m = points.shape[0]
    if weights.shape != (m,) or times.shape != (m,):
        raise ExportError(f"weights and times need shape ({m},)")
    if knots.shape != (m + order,):
        raise ExportError(
            f"{m} control points of order {order} need {m + order} knots, got {knots.shape[0]}"
        )


def _check_values(
    points: FloatArray, weights: FloatArray, knots: FloatArray, times: FloatArray
) -> None:
    """Raise ExportError unless all is finite, knots and times non-decreasing, weights positive."""
    if not all(np.all(np.isfinite(a)) for a in (points, weights, knots, times)):
        raise ExportError("NURBS control points, weights, knots and times must be finite")
    if np.any(np.diff(knots) < 0):
        raise ExportError("NURBS knots must be non-decreasing")
    if np.any(np.diff(times) < 0):
        raise ExportError("NURBS control point times must be non-decreasing")
    if np.any(weights <= 0):
        raise ExportError("NURBS weights must be positive")


def spline_to_nurbs(points: ArrayLike, slice_duration: float) -> NurbsCurve:
    """Return the NURBS that equals the Bezier spline ``points`` exactly (module docstring).

    Args:
        points: Control points of every slice, shape (N, n + 1, d), slice i on [i D, (i + 1) D].
        slice_duration: Slice length D [s].

    Raises:
        ExportError: The shape or the duration is invalid.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[0] < 1 or p.shape[1] < 2:
        raise ExportError(f"spline control points need shape (N, n + 1, d), got {p.shape}")
    delta = float(slice_duration)
    if not (math.isfinite(delta) and delta > 0):
        raise ExportError(f"slice_duration must be positive, got {slice_duration!r}")
    rows, times, knots = _bspline_of(p, delta)
    control = np.array(rows)
    return NurbsCurve(
        order=p.shape[1],
        control_points=control,
        weights=np.ones(control.shape[0]),
        knots=np.array(knots),
        times=np.array(times),
    )


def _bspline_of(p: FloatArray, delta: float) -> tuple[list[FloatArray], list[float], list[float]]:
    """The control points, their times and the knots of the clamped B-spline of slices ``p``."""
    n_slices, n = p.shape[0], p.shape[1] - 1
    rows = [p[0, 0]]
    times = [0.0]
    knots = [0.0] * (n + 1)
    for i in range(n_slices):
        if i > 0:
            # Multiplicity n keeps the shared point once; n + 1 splits the curve at a jump.
            shared = bool(np.array_equal(p[i, 0], p[i - 1, n]))
            knots += [i * delta] * (n if shared else n + 1)
            if not shared:
                rows.append(p[i, 0])
                times.append(i * n * delta / n)
        for k in range(1, n + 1):
            rows.append(p[i, k])
            times.append((i * n + k) * delta / n)
    knots += [n_slices * delta] * (n + 1)
    return rows, times, knots


def actor_nurbs(traj: ActorTrajectory, slice_duration: float) -> NurbsCurve:
    """Return the exact NURBS of an actor's rear-axle spline (``spline_to_nurbs``)."""
    return spline_to_nurbs(traj.control_points(), slice_duration)


def find_span(knots: ArrayLike, degree: int, u: ArrayLike) -> NDArray[np.int64]:
    """Return, per parameter, the knot span index j with knots[j] <= u < knots[j + 1].

    The span is clipped to [degree, m - 1] (m control points), so the end of the domain belongs
    to the last non-empty span (Piegl & Tiller, algorithm A2.1).
    """
    k = np.asarray(knots, dtype=np.float64)
    m = k.shape[0] - degree - 1
    span = np.searchsorted(k, np.asarray(u, dtype=np.float64), side="right") - 1
    return np.clip(span, degree, m - 1).astype(np.int64)


def basis_functions(
    knots: ArrayLike, degree: int, u: ArrayLike
) -> tuple[NDArray[np.int64], FloatArray]:
    """Return the spans and the non-zero B-spline basis values N_{span-p..span, p}(u).

    Cox-de Boor recursion in the triangular form of Piegl & Tiller, algorithm A2.2, vectorised over
    the parameters.

    Returns:
        ``(span, values)``: span of shape (U,), values of shape (U, degree + 1).
    """
    k = np.asarray(knots, dtype=np.float64)
    uu = np.asarray(u, dtype=np.float64).reshape(-1)
    span = find_span(k, degree, uu)
    values = np.zeros((uu.shape[0], degree + 1))
    values[:, 0] = 1.0
    left = np.zeros((uu.shape[0], degree + 1))
    right = np.zeros((uu.shape[0], degree + 1))
    for j in range(1, degree + 1):
        left[:, j] = uu - k[span + 1 - j]
        right[:, j] = k[span + j] - uu
        saved = np.zeros(uu.shape[0])
        for r in range(j):
            temp = values[:, r] / (right[:, r + 1] + left[:, j - r])
            values[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        values[:, j] = saved
    return span, values


def evaluate(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Evaluate a NURBS curve at parameters ``u`` by its basis functions (Cox-de Boor).

    C(u) = sum_i N_{i,p}(u) w_i P_i / sum_i N_{i,p}(u) w_i.

    Returns:
        Points of shape ``u.shape + (d,)``.
    """
    u_arr = np.asarray(u, dtype=np.float64)
    homogeneous = _homogeneous(curve, curve.control_points)
    span, values = basis_functions(curve.knots, curve.degree, u_arr)
    index = span[:, None] - curve.degree + np.arange(curve.degree + 1)[None, :]
    h = np.einsum("uj,ujd->ud", values, homogeneous[index])
    return _project(h, u_arr.shape)


def evaluate_de_boor(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Evaluate a NURBS curve at ``u`` by de Boor's algorithm in homogeneous coordinates.

    An independent evaluation (corner cutting, no basis functions), vectorised over ``u``.

    Returns:
        Points of shape ``u.shape + (d,)``.
    """
    u_arr = np.asarray(u, dtype=np.float64)
    flat = u_arr.reshape(-1)
    p = curve.degree
    k = curve.knots
    homogeneous = _homogeneous(curve, curve.control_points)
    span = find_span(k, p, flat)
    d = homogeneous[span[:, None] - p + np.arange(p + 1)[None, :]].copy()
    for r in range(1, p + 1):
        for j in range(p, r - 1, -1):
            lo = k[j + span - p]
            hi = k[j + 1 + span - r]
            alpha = ((flat - lo) / (hi - lo))[:, None]
            d[:, j] = (1.0 - alpha) * d[:, j - 1] + alpha * d[:, j]
    return _project(d[:, p], u_arr.shape)


def evaluate_time(curve: NurbsCurve, u: ArrayLike) -> FloatArray:
    """Evaluate the time coordinate of the NURBS (its control point times, same basis) at ``u``."""
    u_arr = np.asarray(u, dtype=np.float64)
    timed = NurbsCurve(
        order=curve.order,
        control_points=curve.times[:, None],
        weights=curve.weights,
        knots=curve.knots,
        times=curve.times,
    )
    return evaluate(timed, u_arr)[..., 0]


def _homogeneous(curve: NurbsCurve, points: FloatArray) -> FloatArray:
    w = curve.weights[:, None]
    return np.concatenate([points * w, w], axis=1)


def _project(h: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    out = h[:, :-1] / h[:, -1:]
    return np.asarray(out.reshape(*shape, out.shape[-1]), dtype=np.float64)


__all__ = [
    "NurbsCurve",
    "actor_nurbs",
    "basis_functions",
    "evaluate",
    "evaluate_de_boor",
    "evaluate_time",
    "find_span",
    "spline_to_nurbs",
]
