"""Exact rational rotations and the heading intervals that cover the requested ones."""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tscenv.geometry.rotation import (
    ROTATION_TOLERANCE,
    START_DENOMINATOR,
    CoveringInterval,
    RationalRotation,
    covering_interval,
    rational_rotation,
)

angles = st.floats(-10.0, 10.0, allow_nan=False)


def _wrapped_error(angle: float, theta: float) -> float:
    return abs(math.remainder(angle - theta, 2 * math.pi))


def _true_angle(rotation: RationalRotation, near: float) -> mpmath.mpf:
    """The rotation's exact angle (50 digits), on the 2 pi branch nearest ``near``."""
    angle = mpmath.atan2(
        mpmath.mpf(rotation.sin.numerator) / rotation.sin.denominator,
        mpmath.mpf(rotation.cos.numerator) / rotation.cos.denominator,
    )
    turns = mpmath.nint((mpmath.mpf(near) - angle) / (2 * mpmath.pi))
    return angle + turns * 2 * mpmath.pi


@given(angles)
def test_rotation_is_on_the_unit_circle_exactly(theta: float) -> None:
    rotation = rational_rotation(theta)
    assert isinstance(rotation.cos, Fraction)
    assert isinstance(rotation.sin, Fraction)
    assert rotation.cos**2 + rotation.sin**2 == 1


@given(angles)
def test_rotation_angle_is_within_tolerance(theta: float) -> None:
    rotation = rational_rotation(theta)
    assert _wrapped_error(rotation.angle, theta) <= ROTATION_TOLERANCE <= 1e-7
    with mpmath.workdps(50):
        assert abs(_true_angle(rotation, theta) - mpmath.mpf(theta)) <= ROTATION_TOLERANCE + 1e-15


@given(angles)
def test_a_tighter_tolerance_is_met(theta: float) -> None:
    assert _wrapped_error(rational_rotation(theta, tolerance=1e-12).angle, theta) <= 1e-12


@pytest.mark.parametrize("quarters", range(-8, 9))
def test_multiples_of_ninety_degrees_are_exact(quarters: int) -> None:
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarters % 4]
    expected = (Fraction(c), Fraction(s))
    for theta in (math.radians(90 * quarters), quarters * (math.pi / 2)):
        rotation = rational_rotation(theta)
        assert (rotation.cos, rotation.sin) == expected


@pytest.mark.parametrize("degrees", [30, 45, 60, -30, 10, 120])
def test_common_headings_keep_small_coefficients(degrees: int) -> None:
    rotation = rational_rotation(math.radians(degrees)).quarter_turn(-round(degrees / 90))
    half_tangent = rotation.sin / (1 + rotation.cos)
    assert half_tangent.denominator <= START_DENOMINATOR


def test_rotation_off_the_circle_is_rejected() -> None:
    with pytest.raises(ValueError):
        RationalRotation(cos=Fraction(1, 2), sin=Fraction(1, 2))
    with pytest.raises(ValueError):
        rational_rotation(math.inf)


def test_quarter_turns_compose() -> None:
    rotation = rational_rotation(0.3)
    assert rotation.quarter_turn(4) == rotation
    assert rotation.quarter_turn(1).quarter_turn(-1) == rotation
    assert _wrapped_error(rotation.quarter_turn(1).angle, rotation.angle + math.pi / 2) < 1e-15


intervals = st.tuples(
    st.floats(-math.pi, math.pi, allow_nan=False),
    st.floats(0.0, 1.5, allow_nan=False),
).map(lambda ce: (ce[0] - ce[1], ce[0] + ce[1]))


@given(intervals)
def test_covering_interval_covers(bounds: tuple[float, float]) -> None:
    lo, hi = bounds
    cover = covering_interval(lo, hi)
    if lo == hi:
        return
    assert cover.lo <= lo
    assert cover.hi >= hi
    assert cover.eta - (hi - lo) / 2 <= ROTATION_TOLERANCE + 1e-11
    with mpmath.workdps(50):
        center = _true_angle(cover.rotation, (lo + hi) / 2)
        assert center - mpmath.mpf(cover.eta) <= mpmath.mpf(lo)
        assert center + mpmath.mpf(cover.eta) >= mpmath.mpf(hi)


@given(st.floats(-math.pi, math.pi, allow_nan=False))
def test_straight_interval_keeps_eta_zero(heading: float) -> None:
    cover = covering_interval(heading, heading)
    assert cover.eta == 0
    assert cover.is_straight
    assert cover.lo == cover.hi == cover.center
    assert abs(cover.center - heading) <= ROTATION_TOLERANCE
    assert _wrapped_error(cover.center, cover.rotation.angle) == 0


def test_interval_around_pi_rotates_by_exactly_half_a_turn() -> None:
    cover = covering_interval(math.radians(170), math.radians(190))
    assert (cover.rotation.cos, cover.rotation.sin) == (Fraction(-1), Fraction(0))
    assert cover.center == pytest.approx(math.pi, abs=1e-15)
    assert cover.lo <= math.radians(170)
    assert cover.hi >= math.radians(190)


def test_invalid_intervals_are_rejected() -> None:
    with pytest.raises(ValueError):
        covering_interval(0.2, 0.1)
    with pytest.raises(ValueError):
        covering_interval(-math.pi / 2, math.pi / 2)
    with pytest.raises(ValueError):
        covering_interval(math.nan, 0.0)
    with pytest.raises(ValueError):
        CoveringInterval(rotation=rational_rotation(0.0), center=0.0, eta=-0.1)
