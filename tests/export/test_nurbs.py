from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from tscenv.export import ExportError
from tscenv.export.nurbs import (
    NurbsCurve,
    actor_nurbs,
    evaluate,
    evaluate_de_boor,
    evaluate_time,
    spline_to_nurbs,
)
from tscenv.geometry.bezier import evaluate as bezier
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario

TOLERANCE = 1e-9
""" Largest allowed distance between the NURBS and the Bezier spline [m] """


def spline_reference(
    points: NDArray[np.float64], delta: float, t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The spline at times t with tscenv's own Bezier evaluation (slice i on [i D, (i + 1) D])."""
    index = np.clip(np.floor(t / delta).astype(int), 0, points.shape[0] - 1)
    out = np.empty((t.shape[0], points.shape[2]))
    for i in np.unique(index):
        mask = index == i
        out[mask] = bezier(points[i], t[mask] / delta - i)
    return out


@st.composite
def splines(draw: st.DrawFn) -> tuple[NDArray[np.float64], float]:
    """C0 splines: N slices of degree n whose boundary points are shared exactly."""
    n = draw(st.integers(2, 5))
    n_slices = draw(st.integers(1, 6))
    delta = draw(st.sampled_from([0.5, 1.0, 2.0, 2.5, 0.3]))
    coord = st.floats(-1000.0, 1000.0, allow_nan=False)
    flat = draw(st.lists(coord, min_size=2 * (n_slices * n + 1), max_size=2 * (n_slices * n + 1)))
    chain = np.array(flat).reshape(-1, 2)
    points = np.stack([chain[i * n : i * n + n + 1] for i in range(n_slices)])
    return points, delta


def check_structure(curve: NurbsCurve, n_slices: int, n: int) -> None:
    m = curve.control_points.shape[0]
    assert curve.order == n + 1
    assert m == n_slices * n + 1
    assert curve.knots.shape[0] == m + curve.order
    assert np.all(np.diff(curve.knots) >= 0)
    assert np.all(np.diff(curve.times) >= 0)
    np.testing.assert_array_equal(curve.weights, 1.0)


@settings(max_examples=60, deadline=None)
@given(splines())
def test_nurbs_reproduces_the_bezier_spline(spline: tuple[NDArray[np.float64], float]) -> None:
    points, delta = spline
    n_slices, n = points.shape[0], points.shape[1] - 1
    curve = spline_to_nurbs(points, delta)
    check_structure(curve, n_slices, n)
    t = np.linspace(0.0, n_slices * delta, 50 * n_slices + 1)
    reference = spline_reference(points, delta, t)
    scale = max(1.0, float(np.abs(points).max()))
    for value in (evaluate(curve, t), evaluate_de_boor(curve, t)):
        assert np.abs(value - reference).max() <= TOLERANCE * scale / 1000.0
    # The time coordinate is the parameter itself: the position at time t is the spline at t.
    np.testing.assert_allclose(evaluate_time(curve, t), t, rtol=0, atol=1e-12 * max(1.0, t[-1]))


def test_knot_vector_has_full_multiplicity_at_slice_boundaries() -> None:
    points = np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [[2.0, 0.0], [3.0, 1.0], [4.0, 1.0]]])
    curve = spline_to_nurbs(points, 2.0)
    np.testing.assert_array_equal(curve.knots, [0, 0, 0, 2, 2, 4, 4, 4])
    np.testing.assert_array_equal(curve.times, [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(curve.control_points, [[0, 0], [1, 0], [2, 0], [3, 1], [4, 1]])
    assert curve.domain == (0.0, 4.0)


def test_a_jump_at_a_boundary_splits_the_curve_and_stays_exact() -> None:
    points = np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [[2.5, 0.0], [3.0, 1.0], [4.0, 1.0]]])
    curve = spline_to_nurbs(points, 1.0)
    assert curve.control_points.shape[0] == 6
    np.testing.assert_array_equal(curve.knots, [0, 0, 0, 1, 1, 1, 2, 2, 2])
    t = np.linspace(0.0, 2.0, 201)
    assert np.abs(evaluate(curve, t) - spline_reference(points, 1.0, t)).max() < 1e-12


def test_bundled_scenarios_are_reproduced(scenarios: list[ConcreteScenario]) -> None:
    worst = 0.0
    for sc in scenarios:
        t = np.linspace(0.0, sc.duration, 200 * sc.n_slices + 1)
        for traj in sc.actors.values():
            curve = actor_nurbs(traj, sc.slice_duration)
            check_structure(curve, sc.n_slices, sc.degree)
            reference = spline_reference(traj.control_points(), sc.slice_duration, t)
            worst = max(worst, float(np.abs(evaluate(curve, t) - reference).max()))
    assert worst <= TOLERANCE
    print(f"largest NURBS - spline distance over {len(scenarios)} scenarios: {worst:.3g} m")


def test_cubic_scenario_is_reproduced(cubic: ConcreteScenario) -> None:
    sc = cubic
    traj: ActorTrajectory = sc.actors["ego"]
    curve = actor_nurbs(traj, sc.slice_duration)
    check_structure(curve, 3, 3)
    t = np.linspace(0.0, sc.duration, 1201)
    reference = spline_reference(traj.control_points(), sc.slice_duration, t)
    assert np.abs(evaluate_de_boor(curve, t) - reference).max() <= 1e-12


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"knots": np.zeros(6)}, "need 8 knots"),
        ({"knots": np.array([0.0, 0, 0, 2, 1, 4, 4, 4])}, "non-decreasing"),
        ({"times": np.array([0.0, 2, 1, 3, 4])}, "times must be non-decreasing"),
        ({"weights": np.array([1.0, 1, 0, 1, 1])}, "positive"),
        ({"order": 1}, "order >= 2"),
    ],
)
def test_invalid_curves_are_rejected(change: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {
        "order": 3,
        "control_points": np.zeros((5, 2)),
        "weights": np.ones(5),
        "knots": np.array([0.0, 0, 0, 2, 2, 4, 4, 4]),
        "times": np.arange(5.0),
    }
    fields.update(change)
    with pytest.raises(ExportError, match=message):
        NurbsCurve(**fields)  # type: ignore[arg-type]
