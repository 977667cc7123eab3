"""Vehicle body geometry and bounding-box extremes over heading intervals, by dense sampling."""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tscenv.geometry.body import (
    BoxExtremes,
    axis_aligned_box,
    bbox_extremes,
    bbox_inner_extremes,
    body_corners,
    body_polygon,
    inner_box_rational,
    outer_box_rational,
)
from tscenv.geometry.rational import RESOLUTION
from tscenv.spec.vehicle import VehicleParams

FloatArray = np.ndarray
Envelope = Callable[[FloatArray], FloatArray]

TABLE_1 = VehicleParams()

vehicles = st.builds(
    VehicleParams,
    wheelbase=st.floats(0.5, 6.0),
    front_overhang=st.floats(0.0, 2.0),
    rear_overhang=st.floats(0.0, 2.0),
    width=st.floats(0.5, 3.0),
)

intervals = st.tuples(
    st.floats(-math.pi, math.pi, allow_nan=False),
    st.one_of(st.just(0.0), st.floats(0.0, 1.5, allow_nan=False)),
).map(lambda ce: (ce[0] - ce[1], ce[0] + ce[1]))


def _radius(params: VehicleParams) -> float:
    return float(np.hypot(*np.abs(body_corners(params)).T).max())


def _coordinates(params: VehicleParams, thetas: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Corner x and y offsets, shape (len(thetas), 4), straight from the rotation formula."""
    a, b = body_corners(params).T
    c, s = np.cos(thetas)[:, None], np.sin(thetas)[:, None]
    return a * c - b * s, a * s + b * c


def _envelopes(params: VehicleParams) -> dict[str, Envelope]:
    return {
        "xmin": lambda t: _coordinates(params, t)[0].min(axis=1),
        "xmax": lambda t: _coordinates(params, t)[0].max(axis=1),
        "ymin": lambda t: _coordinates(params, t)[1].min(axis=1),
        "ymax": lambda t: _coordinates(params, t)[1].max(axis=1),
    }


def _dense_max(f: Envelope, lo: float, hi: float, slope: float) -> tuple[float, float]:
    """Return (max over a 4001-sample grid, max after refining every near-best local maximum).

    Each round keeps the sampled local maxima within two grid steps' worth of slope of the best,
    and samples 2001 points around each; three rounds reach steps of about 1e-8 rad.
    """
    brackets = [(lo, hi, 4001)]
    coarse = best = -math.inf
    for depth in range(3):
        grids = []
        for a, b, n in brackets:
            t = np.linspace(a, b, n)
            grids.append((t, f(t)))
        best = max(best, max(float(v.max()) for _, v in grids))
        if depth == 0:
            coarse = best
        brackets = []
        for t, v in grids:
            step = float(t[1] - t[0]) if len(t) > 1 else 0.0
            padded = np.concatenate(([-math.inf], v, [-math.inf]))
            peaks = np.flatnonzero((v > padded[:-2]) & (v >= padded[2:]))  # one per plateau
            for i in peaks[v[peaks] >= best - 2 * slope * step - 1e-12][:10]:
                brackets.append((t[max(i - 2, 0)], t[min(i + 2, len(t) - 1)], 2001))
    return coarse, best


def _check_extreme(
    f: Envelope, lo: float, hi: float, slope: float, value: float, *, maximize: bool
) -> None:
    sign = 1.0 if maximize else -1.0
    coarse, refined = _dense_max(lambda t: sign * f(t), lo, hi, slope)
    assert coarse <= sign * value + 1e-9, "a sample goes beyond the reported extreme"
    assert sign * value <= refined + 1e-6, "the reported extreme is not attained"


@settings(deadline=None)
@given(vehicles, intervals)
def test_outer_extremes_are_exact(params: VehicleParams, bounds: tuple[float, float]) -> None:
    lo, hi = bounds
    box = bbox_extremes(params, lo, hi)
    slope, f = _radius(params), _envelopes(params)
    _check_extreme(f["xmin"], lo, hi, slope, box.xmin, maximize=False)
    _check_extreme(f["xmax"], lo, hi, slope, box.xmax, maximize=True)
    _check_extreme(f["ymin"], lo, hi, slope, box.ymin, maximize=False)
    _check_extreme(f["ymax"], lo, hi, slope, box.ymax, maximize=True)


@settings(deadline=None)
@given(vehicles, intervals)
def test_inner_extremes_are_exact(params: VehicleParams, bounds: tuple[float, float]) -> None:
    lo, hi = bounds
    box = bbox_inner_extremes(params, lo, hi)
    slope, f = _radius(params), _envelopes(params)
    _check_extreme(f["xmin"], lo, hi, slope, box.xmin, maximize=True)
    _check_extreme(f["xmax"], lo, hi, slope, box.xmax, maximize=False)
    _check_extreme(f["ymin"], lo, hi, slope, box.ymin, maximize=True)
    _check_extreme(f["ymax"], lo, hi, slope, box.ymax, maximize=False)
    assert box.xmin <= 0 <= box.xmax
    assert box.ymin <= 0 <= box.ymax


@settings(deadline=None)
@given(vehicles, intervals)
def test_outer_rational_box_holds_every_sampled_corner(
    params: VehicleParams, bounds: tuple[float, float]
) -> None:
    lo, hi = bounds
    xmin, xmax, ymin, ymax = outer_box_rational(params, lo, hi)
    xs, ys = _coordinates(params, np.linspace(lo, hi, 2001))
    assert float(xmin) <= xs.min()
    assert xs.max() <= float(xmax)
    assert float(ymin) <= ys.min()
    assert ys.max() <= float(ymax)
    box = bbox_extremes(params, lo, hi)
    for rational, value, outward in (
        (xmin, box.xmin, -1),
        (xmax, box.xmax, 1),
        (ymin, box.ymin, -1),
        (ymax, box.ymax, 1),
    ):
        assert (rational * RESOLUTION).denominator == 1
        assert 0 < outward * (rational - Fraction(value)) <= Fraction(2, RESOLUTION)


@settings(deadline=None)
@given(vehicles, intervals)
def test_inner_rational_box_lies_in_every_sampled_aabb(
    params: VehicleParams, bounds: tuple[float, float]
) -> None:
    lo, hi = bounds
    xmin, xmax, ymin, ymax = inner_box_rational(params, lo, hi)
    xs, ys = _coordinates(params, np.linspace(lo, hi, 2001))
    assert xs.min(axis=1).max() <= float(xmin)
    assert float(xmax) <= xs.max(axis=1).min()
    assert ys.min(axis=1).max() <= float(ymin)
    assert float(ymax) <= ys.max(axis=1).min()
    box = bbox_inner_extremes(params, lo, hi)
    for rational, value, inward in (
        (xmin, box.xmin, 1),
        (xmax, box.xmax, -1),
        (ymin, box.ymin, 1),
        (ymax, box.ymax, -1),
    ):
        assert (rational * RESOLUTION).denominator == 1
        assert 0 < inward * (rational - Fraction(value)) <= Fraction(2, RESOLUTION)


def test_corners_span_the_body() -> None:
    corners = body_corners(TABLE_1)
    assert corners.shape == (4, 2)
    assert corners[:, 0].min() == -0.7
    assert corners[:, 0].max() == pytest.approx(3.6, abs=1e-15)
    assert corners[:, 1].min() == -0.9
    assert corners[:, 1].max() == 0.9
    x, y = corners.T
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert area == pytest.approx(TABLE_1.length * TABLE_1.width)  # positive: counter-clockwise


@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(-math.pi, math.pi, allow_nan=False))
def test_polygon_is_the_body_turned_and_moved(x: float, y: float, theta: float) -> None:
    polygon = body_polygon(TABLE_1, x, y, theta)
    corners = body_corners(TABLE_1)
    sides = np.linalg.norm(np.roll(polygon, -1, axis=0) - polygon, axis=1)
    expected = np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)
    np.testing.assert_allclose(sides, expected, atol=1e-9)
    center = polygon.mean(axis=0)
    heading = np.array([math.cos(theta), math.sin(theta)])
    np.testing.assert_allclose(center, [x, y] + TABLE_1.center_offset * heading, atol=1e-9)
    front_left = polygon[0] - [x, y]
    leftward = heading[0] * front_left[1] - heading[1] * front_left[0]
    assert float(leftward) == pytest.approx(TABLE_1.width / 2)


def test_polygon_at_quarter_turn() -> None:
    polygon = body_polygon(TABLE_1, 1.0, 2.0, math.pi / 2)
    expected = [[1.0 - b, 2.0 + a] for a, b in body_corners(TABLE_1)]
    np.testing.assert_allclose(polygon, expected, atol=1e-15)


@given(vehicles, st.floats(-4, 4))
def test_single_heading_extremes_are_the_aabb(params: VehicleParams, theta: float) -> None:
    aabb = axis_aligned_box(params, theta)
    polygon = body_polygon(params, 0.0, 0.0, theta)
    assert aabb == BoxExtremes(
        xmin=float(polygon[:, 0].min()),
        xmax=float(polygon[:, 0].max()),
        ymin=float(polygon[:, 1].min()),
        ymax=float(polygon[:, 1].max()),
    )
    for box in (bbox_extremes(params, theta, theta), bbox_inner_extremes(params, theta, theta)):
        for name in ("xmin", "xmax", "ymin", "ymax"):
            assert getattr(box, name) == pytest.approx(getattr(aabb, name), abs=1e-12)


def test_straight_ahead_box_is_the_body() -> None:
    box = bbox_extremes(TABLE_1, 0.0, 0.0)
    assert (box.xmin, box.ymin, box.ymax) == (-0.7, -0.9, 0.9)
    assert box.xmax == pytest.approx(3.6, abs=1e-15)
    assert outer_box_rational(TABLE_1, 0.0, 0.0) == (
        Fraction(-700000001, RESOLUTION),
        Fraction(3600000001, RESOLUTION),
        Fraction(-900000001, RESOLUTION),
        Fraction(900000001, RESOLUTION),
    )


def test_quarter_turn_reaches_the_corner_radius() -> None:
    box = bbox_extremes(TABLE_1, 0.0, math.pi / 2)
    radius = math.hypot(3.6, 0.9)
    assert box.xmax == pytest.approx(radius, abs=1e-12)
    assert box.ymax == pytest.approx(radius, abs=1e-12)
    assert box.xmin == pytest.approx(-math.hypot(0.7, 0.9), abs=1e-12)
    inner = bbox_inner_extremes(TABLE_1, 0.0, math.pi / 2)
    assert inner.xmax == pytest.approx(0.9, abs=1e-12)  # at 90 deg the body reaches W / 2 in x
    assert inner.ymin == pytest.approx(-0.7, abs=1e-12)


def test_symmetric_interval_gives_a_symmetric_box() -> None:
    outer = bbox_extremes(TABLE_1, -0.4, 0.4)
    inner = bbox_inner_extremes(TABLE_1, -0.4, 0.4)
    assert outer.ymin == pytest.approx(-outer.ymax, abs=1e-12)
    assert inner.ymin == pytest.approx(-inner.ymax, abs=1e-12)


def test_invalid_intervals_are_rejected() -> None:
    with pytest.raises(ValueError):
        bbox_extremes(TABLE_1, 0.2, 0.1)
    with pytest.raises(ValueError):
        bbox_inner_extremes(TABLE_1, math.nan, 0.1)
    with pytest.raises(ValueError):
        outer_box_rational(TABLE_1, 0.0, math.inf)
