from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify import VerifyConfig, verify_scenario
from tscenv.verify.overlap import body_corners, separation

PARAMS = VehicleParams()


def corners(x: float, y: float, heading: float, params: VehicleParams = PARAMS) -> np.ndarray:
    return body_corners(np.array([[x, y]]), np.array([heading]), params)


def gap(a: np.ndarray, b: np.ndarray) -> float:
    return float(separation(a, b)[0])


def test_body_corners_follow_the_design() -> None:
    c = corners(0.0, 0.0, 0.0)[0]
    np.testing.assert_allclose(c, [[-0.7, -0.9], [3.6, -0.9], [3.6, 0.9], [-0.7, 0.9]])
    turned = corners(1.0, 2.0, math.pi / 2)[0]
    np.testing.assert_allclose(turned, [[1.9, 1.3], [1.9, 5.6], [0.1, 5.6], [0.1, 1.3]], atol=1e-15)


def test_separation_values() -> None:
    a = corners(0.0, 0.0, 0.0)
    assert gap(a, a) == pytest.approx(-1.8)  # pushed apart sideways by one width
    assert gap(a, corners(0.0, 1.8, 0.0)) == pytest.approx(0.0, abs=1e-15)  # side by side: touch
    assert gap(a, corners(4.3, 0.0, 0.0)) == pytest.approx(0.0, abs=1e-15)  # nose to tail: touch
    assert gap(a, corners(0.0, 3.0, 0.0)) == pytest.approx(1.2)
    assert gap(a, corners(0.0, 1.79, 0.0)) == pytest.approx(-0.01)


def test_rotated_rectangles_are_not_axis_aligned_boxes() -> None:
    # B turned by 45 deg off A's front-left corner: their axis-aligned boxes overlap, they do not.
    a = corners(0.0, 0.0, 0.0)
    b = corners(4.4, 1.4, math.pi / 4)
    box_a, box_b = a[0], b[0]
    assert box_b[:, 0].min() < box_a[:, 0].max() and box_b[:, 1].min() < box_a[:, 1].max()
    # Along B's heading (1, 1)/sqrt(2): its rear edge is at 5.8/sqrt(2) - 0.7, A's corner
    # at 4.5/sqrt(2).
    assert gap(a, b) == pytest.approx(1.3 / math.sqrt(2) - 0.7)
    assert intersection_area(box_a, box_b) == 0.0


def intersection_area(a: np.ndarray, b: np.ndarray) -> float:
    """Area of the intersection of two convex counter-clockwise polygons (Sutherland-Hodgman)."""
    poly = [tuple(p) for p in a]
    for k in range(len(b)):
        e0, e1 = b[k], b[(k + 1) % len(b)]

        def side(p: tuple[float, float], e0: np.ndarray = e0, e1: np.ndarray = e1) -> float:
            return float((e1[0] - e0[0]) * (p[1] - e0[1]) - (e1[1] - e0[1]) * (p[0] - e0[0]))

        out: list[tuple[float, float]] = []
        for i in range(len(poly)):
            p, q = poly[i], poly[(i + 1) % len(poly)]
            sp, sq = side(p), side(q)
            if sp >= 0:
                out.append(p)
            if sp * sq < 0:
                w = sp / (sp - sq)
                out.append((p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1])))
        poly = out
        if not poly:
            return 0.0
    xs, ys = np.array([p[0] for p in poly]), np.array([p[1] for p in poly])
    return float(abs(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1))) / 2)


@given(
    x=st.floats(-8.0, 8.0),
    y=st.floats(-5.0, 5.0),
    h1=st.floats(-math.pi, math.pi),
    h2=st.floats(-math.pi, math.pi),
)
def test_separating_axis_agrees_with_polygon_clipping(
    x: float, y: float, h1: float, h2: float
) -> None:
    a = corners(0.0, 0.0, h1)
    b = corners(x, y, h2)
    g = gap(a, b)
    assume(abs(g) > 1e-3)  # near touching, clipping round-off decides, not geometry
    assert (g < 0) == (intersection_area(a[0], b[0]) > 1e-9)
    assert g == pytest.approx(gap(b, a))


def two_actor_scenario(
    y_other: float, x_other: float = 0.0, other_speed: float = 20.0
) -> ConcreteScenario:
    def straight(y: float, x0: float, v: float) -> ActorTrajectory:
        step = v * 2.0
        return ActorTrajectory(
            params=PARAMS,
            slices=tuple(
                SliceCurve(
                    points=np.array(
                        [[x0 + step * i, y], [x0 + step * (i + 0.5), y], [x0 + step * (i + 1), y]]
                    ),
                    heading_interval_deg=(0.0, 0.0),
                )
                for i in range(3)
            ),
        )

    return ConcreteScenario(
        id="pair",
        abstract="pair",
        degree=2,
        slice_duration=2.0,
        n_slices=3,
        actors={"ego": straight(0.0, 0.0, 20.0), "other": straight(y_other, x_other, other_speed)},
    )


def test_side_by_side_touching_is_allowed() -> None:
    report = verify_scenario(two_actor_scenario(1.8))
    assert report.ok, report.summary()
    assert report.min_gap == pytest.approx(0.0, abs=1e-12)


def test_overlapping_bodies_are_flagged() -> None:
    report = verify_scenario(two_actor_scenario(1.5))
    assert {v.quantity for v in report.violations} == {"overlap"}
    first = report.violations[0]
    assert (first.actor, first.other) == ("ego", "other")
    assert first.value == pytest.approx(0.3)
    assert report.min_gap == pytest.approx(-0.3)


def test_overlap_only_while_passing() -> None:
    # Other starts 30 m ahead at 10 m/s in the same lane: ego (20 m/s) drives into it at t = 2.57 s.
    report = verify_scenario(two_actor_scenario(0.0, x_other=30.0, other_speed=10.0))
    overlaps = [v for v in report.violations if v.quantity == "overlap"]
    assert overlaps and overlaps[0].slice == 1
    # Bodies first meet when 30 + 10 t - 20 t = 4.3 m (nose to tail): t = 2.57 s.
    assert overlaps[0].time == pytest.approx(2.57, abs=2.0 / 99)
    assert overlaps[0].time > 2.57


def test_static_obstacle_on_the_path() -> None:
    parked = ActorTrajectory(
        params=PARAMS,
        slices=tuple(
            SliceCurve(points=np.array([[60.0, 0.5]] * 3), heading_interval_deg=(0.0, 0.0))
            for _ in range(3)
        ),
        static=True,
    )
    sc = two_actor_scenario(3.5)
    sc = ConcreteScenario(
        id="p",
        abstract="p",
        degree=2,
        slice_duration=2.0,
        n_slices=3,
        actors={**sc.actors, "parked": parked},
    )
    report = verify_scenario(sc)
    assert {(v.actor, v.other, v.quantity) for v in report.violations} == {
        ("ego", "parked", "overlap")
    }
    assert verify_scenario(sc, VerifyConfig(check_overlap=False)).ok
