"""The bounds a class key reads an actor's attributes with, recomputed in floats from the file.

A scenario's class key is a function of its trajectory (``docs/encoding.md``, class keys): every
scene atom and binned feature reads an attribute through bounds that the control points and the
slice's heading interval fix. This module recomputes them, written from the definitions and not
from the encoding's code:

- ``x``, ``y``: the control points themselves (exact).
- ``v``: lower ``X'_m / D`` and upper ``sec(eta) X'_m / D`` (``X'_m / D`` on a straight slice),
  with ``X'_m`` the derivative control points ``n (p_{m+1} - p_m)`` turned into the frame of the
  interval's centre and negated on a reverse slice; degree n - 1, elevated to degree n.
- ``front``, ``rear``, ``left``, ``right``: the reference point plus the extremes of the body's
  axis-aligned box over every heading of the interval. The lower bound of ``front`` (the largest
  x of the body) is the *inner* extreme, the least largest x over the interval; its upper bound
  the *outer* one, the largest x at any heading of it. ``rear`` is the other way round.

The body spans ``[-rear_overhang, wheelbase + front_overhang]`` along the heading and
``[-width / 2, width / 2]`` across it. Turned by t, a corner (a, b) lies at
``a cos t - b sin t`` along x and ``a sin t + b cos t`` along y: sinusoids, whose extremes over an
interval lie at its ends or at their stationary points. The largest x over the corners switches
corner only where cos t or sin t changes sign (it is ``max_a(a cos t) + (W / 2) |sin t|``), so
every extreme of the box over an interval lies at an end, at a multiple of pi / 2, or at a
stationary point of a corner: :func:`body_box` evaluates the box at all of them.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tscenv.scenario.concrete import ActorTrajectory
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.overlap import body_corners

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

BOUNDED = ("x", "y", "front", "rear", "left", "right", "v")
""" The attributes an atom or a feature reads """

TOUCH_TOLERANCE = 1e-12
""" Two intervals whose gap is at most this share a heading [rad] (float noise of their ends) """

ANGLE_SLACK = 1e-12
""" A candidate angle this far outside an interval is clamped to its end [rad] """


@dataclass(frozen=True, slots=True)
class HeadingRange:
    """A heading interval [lo, hi] as a concrete scenario records it (there in degrees) [rad]."""

    lo: float
    """ Lower end [rad] """
    hi: float
    """ Upper end [rad] """

    @classmethod
    def from_degrees(cls, bounds: tuple[float, float]) -> HeadingRange:
        """Return the interval of a recorded ``[lo, hi]`` in degrees."""
        return cls(math.radians(bounds[0]), math.radians(bounds[1]))

    @property
    def centre(self) -> float:
        """The primary heading, the frame the slice is read in [rad]."""
        return (self.lo + self.hi) / 2

    @property
    def eta(self) -> float:
        """The deviation, half the width [rad]."""
        return (self.hi - self.lo) / 2

    @property
    def straight(self) -> bool:
        """Whether the interval is a single heading."""
        return self.eta == 0.0

    def overlaps(self, other: HeadingRange) -> bool:
        """Whether the two intervals share a heading (touching counts)."""
        gap = abs(math.remainder(self.centre - other.centre, 2 * math.pi))
        return gap <= self.eta + other.eta + TOUCH_TOLERANCE

    def rotated(self, d: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return (X', Y'): vectors ``d`` (..., 2) in the frame turned by the centre."""
        c, s = math.cos(self.centre), math.sin(self.centre)
        dx, dy = d[..., 0], d[..., 1]
        return c * dx + s * dy, -s * dx + c * dy


@dataclass(frozen=True, slots=True, kw_only=True)
class BodyBox:
    """The body's axis-aligned box over a heading interval, relative to the reference point [m]."""

    outer: tuple[float, float, float, float]
    """ (xmin, xmax, ymin, ymax): the box that holds the body at every heading of the interval """
    inner: tuple[float, float, float, float]
    """ (max xmin, min xmax, max ymin, min ymax): what the box reaches at every heading of it """


def aabb(params: VehicleParams, theta: FloatArray) -> FloatArray:
    """Return the body's box (xmin, xmax, ymin, ymax) at each heading ``theta``, shape (m, 4)."""
    corners = body_corners(np.zeros((len(theta), 2)), theta, params)
    x, y = corners[..., 0], corners[..., 1]
    return np.stack([x.min(axis=1), x.max(axis=1), y.min(axis=1), y.max(axis=1)], axis=1)


def _in_interval(base: float, period: float, lo: float, hi: float) -> list[float]:
    """Return base + m period for every integer m in [lo, hi] (clamped, with a little slack)."""
    first = math.ceil((lo - ANGLE_SLACK - base) / period)
    last = math.floor((hi + ANGLE_SLACK - base) / period)
    return [min(max(base + m * period, lo), hi) for m in range(first, last + 1)]


def box_candidates(params: VehicleParams, lo: float, hi: float) -> FloatArray:
    """Return every heading in [lo, hi] where an extreme of the body's box can lie (module doc)."""
    angles = [lo, hi, *_in_interval(0.0, math.pi / 2, lo, hi)]
    for a in (params.wheelbase + params.front_overhang, -params.rear_overhang):
        for b in (params.width / 2, -params.width / 2):
            # p cos t + q sin t is stationary at atan2(q, p) + m pi: x has (a, -b), y (b, a).
            angles += _in_interval(math.atan2(-b, a), math.pi, lo, hi)
            angles += _in_interval(math.atan2(a, b), math.pi, lo, hi)
    return np.array(angles, dtype=np.float64)


@functools.lru_cache(maxsize=1024)
def body_box(params: VehicleParams, lo: float, hi: float) -> BodyBox:
    """Return the outer and inner boxes of the body over headings [lo, hi] [rad] (cached)."""
    boxes = aabb(params, box_candidates(params, lo, hi))
    low, high = boxes.min(axis=0), boxes.max(axis=0)
    return BodyBox(
        outer=(float(low[0]), float(high[1]), float(low[2]), float(high[3])),
        inner=(float(high[0]), float(low[1]), float(high[2]), float(low[3])),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class ActorBounds:
    """One actor's attribute bounds on every slice: control points of degree n, (N, n + 1)."""

    points: FloatArray
    """ Control points of the reference point, (N, n + 1, 2) [m] """
    reverse: BoolArray
    """ The reverse flag of every slice, (N,) """
    static: bool
    """ A parked obstacle (speed 0, its one heading) """
    lower: Mapping[str, FloatArray]
    """ Lower control points of each attribute of :data:`BOUNDED`, (N, n + 1) """
    upper: Mapping[str, FloatArray]
    """ Upper control points of each attribute, (N, n + 1) """
    speed_lo: FloatArray
    """ The lower speed bound before elevation, degree n - 1, (N, n) [m/s] """
    speed_hi: FloatArray
    """ The upper speed bound before elevation, degree n - 1, (N, n) [m/s] """

    @property
    def displacement(self) -> FloatArray:
        """``p_m - p_0`` for m = 1..n on every slice, (N, n, 2) [m]."""
        return np.asarray(self.points[:, 1:, :] - self.points[:, :1, :], dtype=np.float64)


def elevate(v: FloatArray) -> FloatArray:
    """Elevate Bernstein coefficients (..., n) of degree n - 1 to degree n, (..., n + 1)."""
    n = v.shape[-1]
    k = np.arange(n + 1) / n
    below = np.concatenate([v[..., :1], v], axis=-1)  # v_{k-1}, with v_{-1} unused at k = 0
    above = np.concatenate([v, v[..., -1:]], axis=-1)  # v_k, with v_n unused at k = n
    return np.asarray(k * below + (1 - k) * above, dtype=np.float64)


def actor_bounds(traj: ActorTrajectory, slice_duration: float, *, static: bool) -> ActorBounds:
    """Return the bounds of one actor's attributes, each slice read in its recorded interval.

    Args:
        traj: The actor's trajectory.
        slice_duration: Slice length D [s].
        static: Treat the actor as a parked obstacle (speed 0).
    """
    points = traj.control_points()
    n_slices, n = points.shape[0], points.shape[1] - 1
    ranges = [HeadingRange.from_degrees(c.heading_interval_deg) for c in traj.slices]
    reverse = np.array([c.reverse for c in traj.slices], dtype=bool)
    boxes = [body_box(traj.params, r.lo, r.hi) for r in ranges]
    outer = np.array([b.outer for b in boxes])  # (N, 4)
    inner = np.array([b.inner for b in boxes])
    if static:
        speed_lo = speed_hi = np.zeros((n_slices, n))
    else:
        speed_lo, speed_hi = _speed_bounds(points, ranges, reverse, slice_duration)
    x, y = points[..., 0], points[..., 1]
    lower = _attributes(x, y, outer, inner, speed_lo)
    upper = _attributes(x, y, inner, outer, speed_hi)
    return ActorBounds(
        points=points,
        reverse=reverse,
        static=static,
        lower=lower,
        upper=upper,
        speed_lo=np.asarray(speed_lo, dtype=np.float64),
        speed_hi=np.asarray(speed_hi, dtype=np.float64),
    )


def _speed_bounds(
    points: FloatArray, ranges: Sequence[HeadingRange], reverse: BoolArray, slice_duration: float
) -> tuple[FloatArray, FloatArray]:
    """The speed's lower and upper Bernstein coefficients (N, n) of a moving actor [m/s].

    The forward derivative ``X'`` along each slice's centre heading, over D, is the lower bound;
    times ``1 / cos(eta)`` of a curved interval, the upper one.
    """
    n = points.shape[1] - 1
    d = n * (points[:, 1:, :] - points[:, :-1, :])
    centre = np.array([r.centre for r in ranges])[:, None]
    fwd = np.cos(centre) * d[..., 0] + np.sin(centre) * d[..., 1]  # X', (N, n)
    fwd = np.where(reverse[:, None], -fwd, fwd)
    sec = np.array([[1.0 if r.straight else 1.0 / math.cos(r.eta)] for r in ranges])
    return fwd / slice_duration, sec * fwd / slice_duration


def _attributes(
    x: FloatArray, y: FloatArray, near: FloatArray, far: FloatArray, speed: FloatArray
) -> dict[str, FloatArray]:
    """One side's control points of every attribute of :data:`BOUNDED`.

    Rear and right take ``near``'s xmin and ymin columns, front and left ``far``'s xmax and ymax:
    the lower bounds take (outer, inner) boxes, the upper bounds (inner, outer).
    """
    return {
        "x": x,
        "y": y,
        "rear": x + near[:, 0:1],
        "front": x + far[:, 1:2],
        "right": y + near[:, 2:3],
        "left": y + far[:, 3:4],
        "v": elevate(speed),
    }


__all__ = [
    "ActorBounds",
    "BodyBox",
    "HeadingRange",
    "aabb",
    "actor_bounds",
    "body_box",
    "box_candidates",
    "elevate",
]
