"""Each irrational constant of Construction 2 is rounded in its safe direction (50 digits)."""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tscenv.encoding.constants import interval_constants
from tscenv.geometry.body import bbox_extremes
from tscenv.spec.config import EncodingConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams

mpmath.mp.dps = 50


def exact(x: Fraction) -> mpmath.mpf:
    return mpmath.mpf(x.numerator) / x.denominator


intervals = st.builds(
    lambda c, h: HeadingInterval.from_degrees(c - h, c + h),
    st.floats(-170.0, 170.0),
    st.floats(0.5, 60.0),
)


@settings(max_examples=200, deadline=None)
@given(interval=intervals, degree=st.sampled_from([2, 3, 4]))
def test_every_constant_rounds_the_safe_way(interval: HeadingInterval, degree: int) -> None:
    params = VehicleParams()
    c = interval_constants(params, interval, EncodingConfig(degree=degree))
    eta = mpmath.mpf(c.hi - c.lo) / 2
    # Construction 1: an exact point on the unit circle; the encoded interval covers the asked one.
    assert c.cos**2 + c.sin**2 == 1
    assert c.lo <= interval.lo and c.hi >= interval.hi
    # Phi_H cone: rounded down (narrower), but not by more than the rounding resolution.
    assert exact(c.tan_eta) <= mpmath.tan(eta)
    assert mpmath.tan(eta) - exact(c.tan_eta) < mpmath.mpf("2e-9")
    # Phi_valid minimum X': up (from the rounded cone and tan(delta_max) rounded down).
    needed = 2 * (degree - 1) * mpmath.mpf(params.wheelbase) * exact(c.tan_eta)
    needed /= mpmath.tan(mpmath.mpf(params.max_steering))
    assert exact(c.min_dx) >= needed
    # Phi_v upper bound factor: up.
    assert exact(c.tan_half_eta) >= mpmath.tan(eta / 2)
    # Phi_acc (tight): up.
    assert exact(c.acc_factor) >= mpmath.sin(eta)
    # Phi_BB: outward of the float extremes, which dense sampling confirms (tests/geometry).
    box = bbox_extremes(params, c.lo, c.hi)
    assert c.box[0] <= Fraction(box.xmin) and c.box[2] <= Fraction(box.ymin)
    assert c.box[1] >= Fraction(box.xmax) and c.box[3] >= Fraction(box.ymax)


def test_paper_bound_uses_factor_one_and_straight_intervals_are_exact() -> None:
    params = VehicleParams()
    curved = HeadingInterval.from_degrees(-10, 10)
    assert interval_constants(params, curved, EncodingConfig(acc_bound="paper")).acc_factor == 1
    tight = interval_constants(params, curved, EncodingConfig(acc_bound="tight")).acc_factor
    # Curved intervals are widened by HEADING_SLACK (1e-7 rad) before rounding.
    assert exact(tight) >= mpmath.sin(mpmath.radians(10))
    assert exact(tight) == pytest.approx(math.sin(math.radians(10)), abs=2e-7)
    straight = interval_constants(params, HeadingInterval.from_degrees(90, 90), EncodingConfig())
    assert straight.straight
    assert (straight.cos, straight.sin) == (0, 1)
    assert straight.tan_eta == straight.min_dx == 0
    # A straight body at 90 deg: the box is exact up to rounding outward.
    assert straight.box[2] <= -Fraction(params.rear_overhang)
    assert float(straight.box[2]) == pytest.approx(-params.rear_overhang, abs=2e-9)
    front = params.wheelbase + params.front_overhang
    assert straight.box[3] >= Fraction(front)
    assert float(straight.box[3]) == pytest.approx(front, abs=2e-9)
