"""The vehicle body around its rear-axle reference point, and its bounding boxes over headings.

The body spans ``[-G, L + F]`` along the heading and ``[-W / 2, W / 2]`` across (DESIGN.md,
"Geometry and units"). Turned by theta, a corner (a, b) of the body lies at
``x(theta) = a cos(theta) - b sin(theta)`` and ``y(theta) = a sin(theta) + b cos(theta)`` from the
reference point: each a sinusoid ``p cos(theta) + q sin(theta) = R cos(theta - atan2(q, p))`` with
``R = hypot(a, b)``. The axis-aligned bounding box (AABB) at theta has ``bbxmin(theta)``, the
minimum of the four x sinusoids, and so on. Over a heading interval I this module computes exactly

- the outer extremes ``min_I bbxmin``, ``max_I bbxmax``, ``min_I bbymin``, ``max_I bbymax``: the
  box that holds the body at every heading in I (``Phi_BB`` of Construction 2);
- the inner extremes ``max_I bbxmin``, ``min_I bbxmax``, ``max_I bbymin``, ``min_I bbymax``: the
  intersection of the AABBs over I, the range the body's AABB reaches at every heading in I (for
  atoms that must hold surely, such as "the bounding boxes overlap").

An extreme over I of a minimum (or maximum) of sinusoids lies at an end of I, at a stationary
point of one sinusoid (theta = atan2(q, p) + m pi), or where two of them cross (their difference
is again a sinusoid, zero at its phase + pi / 2 + m pi). Evaluating the envelope at all these
candidates and taking the best is therefore exact up to float rounding.

Rounding. Each candidate angle is off by a few ulps of an angle of at most a few pi (below
``2**-48``) and the envelope's slope is at most ``R_max``, the largest corner radius; evaluating
``p cos + q sin`` adds a few ulps of ``R_max``. Both stay far below the margin
``R_max * 2**-40`` that :func:`~tscenv.geometry.rational.round_up` adds with ``scale=R_max``,
so the rational boxes are safe: the outer one rounded outward, the inner one inward. Candidates
within ``CANDIDATE_SLACK`` outside I are clamped to its ends, so none is lost to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np

from tscenv.geometry.bezier import FloatArray
from tscenv.geometry.rational import round_down, round_up
from tscenv.spec.vehicle import VehicleParams

CANDIDATE_SLACK = 1e-12
""" Candidate angles this far outside the interval are clamped to its ends [rad] """

_Sinusoid = tuple[float, float]
""" (p, q) for p cos(theta) + q sin(theta) """

RationalBox = tuple[Fraction, Fraction, Fraction, Fraction]
""" (xmin, xmax, ymin, ymax) as exact rationals [m] """


@dataclass(frozen=True, slots=True, kw_only=True)
class BoxExtremes:
    """An axis-aligned box relative to the vehicle's reference point."""

    xmin: float
    """ Smallest x offset [m] """
    xmax: float
    """ Largest x offset [m] """
    ymin: float
    """ Smallest y offset [m] """
    ymax: float
    """ Largest y offset [m] """


def body_corners(params: VehicleParams) -> FloatArray:
    """Return the body's corners in the vehicle frame, counter-clockwise from front-left.

    Args:
        params: The vehicle's dimensions.

    Returns:
        Array of shape (4, 2): front-left, rear-left, rear-right, front-right; x along the heading,
        y to the left, relative to the centre of the rear axle [m].
    """
    return np.array(params.corners(), dtype=np.float64)


def body_polygon(params: VehicleParams, x: float, y: float, theta: float) -> FloatArray:
    """Return the body's corners in the road frame, with the reference point at (x, y).

    Args:
        params: The vehicle's dimensions.
        x: Reference point (centre of the rear axle), road x [m].
        y: Reference point, road y [m].
        theta: Heading, counter-clockwise from the road's x axis [rad].

    Returns:
        Array of shape (4, 2) in the corner order of :func:`body_corners` [m].
    """
    return np.array(params.corners(x, y, theta), dtype=np.float64)


def axis_aligned_box(params: VehicleParams, theta: float) -> BoxExtremes:
    """Return the AABB of the body at heading ``theta``, relative to the reference point."""
    corners = body_polygon(params, 0.0, 0.0, theta)
    return BoxExtremes(
        xmin=float(corners[:, 0].min()),
        xmax=float(corners[:, 0].max()),
        ymin=float(corners[:, 1].min()),
        ymax=float(corners[:, 1].max()),
    )


def _sinusoids(params: VehicleParams) -> tuple[list[_Sinusoid], list[_Sinusoid]]:
    """Return the (p, q) of every corner's x and y coordinate as a function of the heading."""
    corners = [(float(a), float(b)) for a, b in body_corners(params)]
    return [(a, -b) for a, b in corners], [(b, a) for a, b in corners]


def _radius(params: VehicleParams) -> float:
    """Return the largest distance of a corner from the reference point [m]."""
    front = params.wheelbase + params.front_overhang
    return math.hypot(max(front, params.rear_overhang), params.width / 2)


def _check_interval(lo: float, hi: float) -> None:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"heading bounds must be finite, got [{lo!r}, {hi!r}]")
    if hi < lo:
        raise ValueError(f"heading interval [{lo!r}, {hi!r}] has hi < lo")


def _angles_in(base: float, lo: float, hi: float) -> list[float]:
    """Return base + m pi for every integer m that lands in [lo, hi], up to the clamping slack."""
    first = math.ceil((lo - CANDIDATE_SLACK - base) / math.pi)
    last = math.floor((hi + CANDIDATE_SLACK - base) / math.pi)
    return [min(max(base + m * math.pi, lo), hi) for m in range(first, last + 1)]


def _candidates(sinusoids: Sequence[_Sinusoid], lo: float, hi: float) -> list[float]:
    """Return every angle in [lo, hi] where an extreme of an envelope of ``sinusoids`` can lie."""
    angles = [lo, hi]
    for p, q in sinusoids:
        angles += _angles_in(math.atan2(q, p), lo, hi)
    for (p1, q1), (p2, q2) in combinations(sinusoids, 2):
        if (p1, q1) != (p2, q2):
            angles += _angles_in(math.atan2(q1 - q2, p1 - p2) + math.pi / 2, lo, hi)
    return angles


def _envelope(
    sinusoids: Sequence[_Sinusoid],
    angles: Sequence[float],
    across: Callable[[list[float]], float],
    along: Callable[[list[float]], float],
) -> float:
    """Return ``along`` over the angles of ``across`` over the sinusoids' values there."""
    values = []
    for theta in angles:
        c, s = math.cos(theta), math.sin(theta)
        values.append(across([p * c + q * s for p, q in sinusoids]))
    return along(values)


def bbox_extremes(params: VehicleParams, lo: float, hi: float) -> BoxExtremes:
    """Return the outer extremes of the body's AABB over headings in [lo, hi].

    Args:
        params: The vehicle's dimensions.
        lo: Lower heading bound [rad].
        hi: Upper heading bound [rad].

    Returns:
        ``min bbxmin``, ``max bbxmax``, ``min bbymin``, ``max bbymax`` over theta in [lo, hi]:
        the smallest box relative to the reference point that holds the body at every such heading.

    Raises:
        ValueError: If a bound is not finite or ``hi < lo``.
    """
    return _extremes(params, lo, hi, min, max)


def bbox_inner_extremes(params: VehicleParams, lo: float, hi: float) -> BoxExtremes:
    """Return the intersection of the body's AABBs over headings in [lo, hi].

    ``max bbxmin``, ``min bbxmax``, ``max bbymin``, ``min bbymax`` over theta in [lo, hi]: the
    box the AABB reaches at every such heading. It always holds the reference point, which lies
    on the body. Arguments and errors as for :func:`bbox_extremes`.
    """
    return _extremes(params, lo, hi, max, min)


def _extremes(
    params: VehicleParams,
    lo: float,
    hi: float,
    low: Callable[[Sequence[float]], float],
    high: Callable[[Sequence[float]], float],
) -> BoxExtremes:
    """Return the box of ``low`` over the headings of xmin and ymin, ``high`` of xmax and ymax.

    (min, max) gives the outer box, (max, min) the inner one.
    """
    _check_interval(lo, hi)
    xs, ys = _sinusoids(params)
    x_angles, y_angles = _candidates(xs, lo, hi), _candidates(ys, lo, hi)
    return BoxExtremes(
        xmin=_envelope(xs, x_angles, min, low),
        xmax=_envelope(xs, x_angles, max, high),
        ymin=_envelope(ys, y_angles, min, low),
        ymax=_envelope(ys, y_angles, max, high),
    )


def outer_box_rational(params: VehicleParams, lo: float, hi: float) -> RationalBox:
    """Return rationals (xmin, xmax, ymin, ymax) of a box holding the body at every heading in I.

    The safe direction is outward: xmin and ymin are rounded down, xmax and ymax up, so the box
    is a valid ``bound^l`` / ``bound^u`` pair of ``Phi_BB`` (Construction 2).

    Args:
        params: The vehicle's dimensions.
        lo: Lower heading bound [rad].
        hi: Upper heading bound [rad].

    Returns:
        The box relative to the reference point [m], on the 1e-9 grid.

    Raises:
        ValueError: If a bound is not finite or ``hi < lo``.
    """
    return _rounded(bbox_extremes(params, lo, hi), _radius(params), round_down, round_up)


def inner_box_rational(params: VehicleParams, lo: float, hi: float) -> RationalBox:
    """Return rationals (xmin, xmax, ymin, ymax) of a box the AABB reaches at every heading in I.

    The safe direction is inward: xmin and ymin are rounded up, xmax and ymax down, so the AABB
    at every heading in [lo, hi] contains the box (for "surely overlaps" atoms). Arguments,
    result and errors as for :func:`outer_box_rational`.
    """
    return _rounded(bbox_inner_extremes(params, lo, hi), _radius(params), round_up, round_down)


def _rounded(
    box: BoxExtremes,
    scale: float,
    low: Callable[..., Fraction],
    high: Callable[..., Fraction],
) -> RationalBox:
    """(xmin, ymin rounded by ``low``; xmax, ymax by ``high``), as rationals on the grid."""
    return (
        low(box.xmin, scale=scale),
        high(box.xmax, scale=scale),
        low(box.ymin, scale=scale),
        high(box.ymax, scale=scale),
    )
