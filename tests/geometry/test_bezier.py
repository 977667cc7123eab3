"""Bezier identities in the standard Bernstein basis, for degrees 2 to 5."""

from __future__ import annotations

from fractions import Fraction
from math import comb

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tscenv.geometry.bezier import (
    bernstein,
    derivative,
    derivative_matrix,
    elevate,
    elevation_matrix,
    evaluate,
    hull_bounds,
)

FloatArray = np.ndarray

coordinates = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False)


@st.composite
def curves(draw: st.DrawFn, degrees: tuple[int, int] = (2, 5)) -> FloatArray:
    n = draw(st.integers(*degrees))
    d = draw(st.integers(1, 3))
    return draw(hnp.arrays(np.float64, (n + 1, d), elements=coordinates))


INTERIOR = np.linspace(0.05, 0.95, 37)
DENSE = np.linspace(0.0, 1.0, 1001)


def _exact_point(points: list[list[Fraction]], s: Fraction) -> list[Fraction]:
    """p(s) = sum_k C(n, k) (1 - s)^(n - k) s^k p_k in exact arithmetic."""
    n = len(points) - 1
    return [
        sum(
            (comb(n, k) * (1 - s) ** (n - k) * s**k * points[k][j] for k in range(n + 1)),
            Fraction(0),
        )
        for j in range(len(points[0]))
    ]


def _apply(
    matrix: tuple[tuple[Fraction, ...], ...] | tuple[tuple[int, ...], ...],
    points: list[list[Fraction]],
) -> list[list[Fraction]]:
    return [
        [sum((row[k] * points[k][j] for k in range(len(row))), Fraction(0)) for j in range(2)]
        for row in matrix
    ]


@given(curves())
def test_curve_starts_at_first_and_ends_at_last_control_point(points: FloatArray) -> None:
    assert np.array_equal(evaluate(points, 0.0), points[0])
    assert np.array_equal(evaluate(points, 1.0), points[-1])


@given(curves())
def test_de_casteljau_matches_the_bernstein_sum(points: FloatArray) -> None:
    n = points.shape[0] - 1
    basis = np.stack([bernstein(n, k, DENSE) for k in range(n + 1)], axis=1)
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(evaluate(points, DENSE), basis @ points, atol=1e-9)


@given(curves())
def test_derivative_matches_finite_differences(points: FloatArray) -> None:
    h = 1e-6
    numeric = (evaluate(points, INTERIOR + h) - evaluate(points, INTERIOR - h)) / (2 * h)
    np.testing.assert_allclose(evaluate(derivative(points), INTERIOR), numeric, atol=1e-5)
    first = derivative(points)
    numeric2 = (evaluate(first, INTERIOR + h) - evaluate(first, INTERIOR - h)) / (2 * h)
    np.testing.assert_allclose(evaluate(derivative(points, 2), INTERIOR), numeric2, atol=1e-4)
    np.testing.assert_allclose(derivative(points, 2), derivative(first), atol=1e-9)


@given(curves(degrees=(2, 2)))
def test_quadratic_has_a_constant_second_derivative(points: FloatArray) -> None:
    second = derivative(points, 2)
    assert second.shape == (1, points.shape[1])
    np.testing.assert_allclose(second[0], 2 * (points[2] - 2 * points[1] + points[0]), atol=1e-9)


@given(curves(), st.integers(1, 3))
def test_elevation_preserves_the_curve(points: FloatArray, times: int) -> None:
    raised = elevate(points, times)
    assert raised.shape == (points.shape[0] + times, points.shape[1])
    np.testing.assert_allclose(evaluate(raised, DENSE), evaluate(points, DENSE), atol=1e-9)
    np.testing.assert_allclose(raised[[0, -1]], points[[0, -1]], atol=1e-12)


@given(curves())
def test_hull_bounds_contain_the_curve(points: FloatArray) -> None:
    lower, upper = hull_bounds(points)
    samples = evaluate(points, DENSE)
    assert np.all(samples >= lower - 1e-9)
    assert np.all(samples <= upper + 1e-9)


@given(curves(), st.data())
def test_derivative_matrix_agrees_with_derivative(points: FloatArray, data: st.DataObject) -> None:
    n = points.shape[0] - 1
    order = data.draw(st.integers(0, n))
    matrix = np.array(derivative_matrix(n, order), dtype=np.float64).reshape(-1, n + 1)
    assert matrix.shape == (n + 1 - order, n + 1)
    np.testing.assert_allclose(matrix @ points, derivative(points, order), atol=1e-7)


@given(curves(), st.integers(0, 3))
def test_elevation_matrix_agrees_with_elevate(points: FloatArray, times: int) -> None:
    n = points.shape[0] - 1
    matrix = elevation_matrix(n, times)
    assert all(sum(row) == 1 for row in matrix)
    np.testing.assert_allclose(
        np.array(matrix, dtype=np.float64) @ points, elevate(points, times), atol=1e-9
    )


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("times", [1, 2, 3])
def test_elevation_matrix_is_exact(n: int, times: int) -> None:
    points = [[Fraction(3 * k - 2, 7), Fraction(k * k, 3)] for k in range(n + 1)]
    raised = _apply(elevation_matrix(n, times), points)
    for s in (Fraction(0), Fraction(1, 3), Fraction(5, 7), Fraction(1)):
        assert _exact_point(raised, s) == _exact_point(points, s)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_derivative_matrix_gives_exact_control_points(n: int) -> None:
    points = [[Fraction(k * k - 1, 5), Fraction(2 - k, 3)] for k in range(n + 1)]
    first = _apply(derivative_matrix(n, 1), points)
    assert first == [[n * (points[k + 1][j] - points[k][j]) for j in range(2)] for k in range(n)]
    second = _apply(derivative_matrix(n, 2), points)
    assert second == [
        [n * (n - 1) * (points[k + 2][j] - 2 * points[k + 1][j] + points[k][j]) for j in range(2)]
        for k in range(n - 1)
    ]


def test_scalar_curves_and_parameter_shapes() -> None:
    scalar = np.array([0.0, 1.0, 4.0])
    assert evaluate(scalar, 0.5) == pytest.approx(1.5)
    assert evaluate(scalar, np.zeros((2, 3))).shape == (2, 3)
    assert evaluate(np.ones((3, 2)), np.zeros((2, 3))).shape == (2, 3, 2)
    assert derivative(scalar).shape == (2,)
    assert elevate(scalar).shape == (4,)


def test_impossible_derivatives_are_rejected() -> None:
    with pytest.raises(ValueError):
        derivative(np.zeros((1, 2)))
    with pytest.raises(ValueError):
        derivative_matrix(2, 3)
    with pytest.raises(ValueError):
        elevation_matrix(-1, 1)
