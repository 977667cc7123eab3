"""Safe rounding: every bound lies on the safe side of the true value and close to it."""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import mpmath
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tscenv.geometry.rational import (
    ABSOLUTE_MARGIN,
    RELATIVE_MARGIN,
    RESOLUTION,
    cos_down,
    cos_up,
    round_down,
    round_up,
    sin_down,
    sin_up,
    tan_down,
    tan_up,
)

Bound = Callable[[float], Fraction]

TRIG = [
    pytest.param(mpmath.tan, tan_up, tan_down, 1.5, id="tan"),
    pytest.param(mpmath.sin, sin_up, sin_down, 100.0, id="sin"),
    pytest.param(mpmath.cos, cos_up, cos_down, 100.0, id="cos"),
]


def _mp(value: Fraction) -> mpmath.mpf:
    return mpmath.mpf(value.numerator) / value.denominator


def _on_grid(value: Fraction) -> bool:
    return (value * RESOLUTION).denominator == 1


@pytest.mark.parametrize(("exact", "up", "down", "limit"), TRIG)
@given(data=st.data())
def test_trig_bounds_bracket_the_true_value(
    exact: Callable[[mpmath.mpf], mpmath.mpf],
    up: Bound,
    down: Bound,
    limit: float,
    data: st.DataObject,
) -> None:
    a = data.draw(st.floats(-limit, limit, allow_nan=False))
    with mpmath.workdps(50):
        true = exact(mpmath.mpf(a))
        hi, lo = _mp(up(a)), _mp(down(a))
        assert lo <= true <= hi
        assert hi - true <= mpmath.mpf("2e-9")
        assert true - lo <= mpmath.mpf("2e-9")
    assert _on_grid(up(a))
    assert _on_grid(down(a))


@pytest.mark.parametrize(("exact", "up", "down", "limit"), TRIG)
def test_trig_bounds_near_the_poles_and_peaks(
    exact: Callable[[mpmath.mpf], mpmath.mpf], up: Bound, down: Bound, limit: float
) -> None:
    for a in (math.pi / 4, math.pi / 2, -math.pi / 2, math.pi, 1e-300, -5e-324, 1.5, 1e-8):
        with mpmath.workdps(60):
            true = exact(mpmath.mpf(a))
            assert _mp(down(a)) <= true <= _mp(up(a))


@pytest.mark.parametrize("zero", [0.0, -0.0])
def test_trig_is_exact_at_zero(zero: float) -> None:
    assert tan_up(zero) == tan_down(zero) == 0
    assert sin_up(zero) == sin_down(zero) == 0
    assert cos_up(zero) == cos_down(zero) == 1


def test_sine_and_cosine_bounds_are_clamped_to_the_unit_range() -> None:
    assert cos_up(1e-10) == 1
    assert sin_up(math.pi / 2) == 1
    assert sin_down(-math.pi / 2) == -1
    assert cos_down(math.pi) == -1


@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_round_up_widens_then_rounds_up_to_the_grid(x: float) -> None:
    widened = Fraction(x) + abs(Fraction(x)) * RELATIVE_MARGIN + ABSOLUTE_MARGIN
    result = round_up(x)
    assert _on_grid(result)
    assert widened <= result < widened + Fraction(1, RESOLUTION)


@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_round_down_mirrors_round_up(x: float) -> None:
    assert round_down(x) == -round_up(-x)
    assert round_down(x) < Fraction(x) < round_up(x)


@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_rounding_stays_within_two_grid_steps(x: float) -> None:
    assert round_up(x) - Fraction(x) <= Fraction(2, RESOLUTION)
    assert Fraction(x) - round_down(x) <= Fraction(2, RESOLUTION)


def test_scale_widens_for_values_that_cancel() -> None:
    assert round_up(0.0) == Fraction(1, RESOLUTION)
    assert round_up(0.0, scale=1e4) >= 1e4 * RELATIVE_MARGIN
    assert round_up(0.0, scale=1e4) > round_up(0.0)
    assert round_down(0.0, scale=1e4) <= -1e4 * RELATIVE_MARGIN


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_rejected(bad: float) -> None:
    with pytest.raises(ValueError):
        round_up(bad)
    with pytest.raises(ValueError):
        round_down(bad)
    with pytest.raises(ValueError):
        tan_up(bad)


def test_negative_scale_is_rejected() -> None:
    with pytest.raises(ValueError):
        round_up(1.0, scale=-1.0)
