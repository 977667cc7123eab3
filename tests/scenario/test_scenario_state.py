from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tscenv.scenario.concrete import ActorTrajectory, SliceCurve
from tscenv.scenario.state import actor_state, sample_slices
from tscenv.spec.vehicle import VehicleParams

PARAMS = VehicleParams()


def actor(*slices: SliceCurve) -> ActorTrajectory:
    return ActorTrajectory(params=PARAMS, slices=slices)


def curve(
    points: list[list[float]], reverse: bool = False, interval: tuple[float, float] = (0.0, 0.0)
) -> SliceCurve:
    return SliceCurve(
        points=np.array(points, dtype=float), reverse=reverse, heading_interval_deg=interval
    )


def test_straight_line_at_constant_speed() -> None:
    # Degree 3, 2 s slices, 20 m/s along x: control points 40/3 m apart.
    traj = actor(*(curve([[40.0 * i + 40.0 * k / 3, 1.0] for k in range(4)]) for i in range(3)))
    t = np.linspace(0.0, 6.0, 61)
    st_ = actor_state(traj, 2.0, t)
    np.testing.assert_allclose(st_.x, 20.0 * t, atol=1e-12)
    np.testing.assert_array_equal(st_.y, 1.0)
    np.testing.assert_allclose(st_.speed, 20.0, rtol=1e-14)
    np.testing.assert_allclose(st_.signed_speed, 20.0, rtol=1e-14)
    np.testing.assert_allclose(st_.acceleration, 0.0, atol=1e-12)
    np.testing.assert_array_equal(st_.heading, 0.0)
    np.testing.assert_array_equal(st_.curvature, 0.0)
    np.testing.assert_array_equal(st_.steering, 0.0)


def test_constant_acceleration_is_exact() -> None:
    # x(t) = 5 t + 0.5 t^2 on [0, 2]: x(s) = 10 s + 2 s^2, control points 0, 5, 12.
    traj = actor(curve([[0.0, 0.0], [5.0, 0.0], [12.0, 0.0]]))
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    st_ = actor_state(traj, 2.0, t)
    assert st_.x.tolist() == (5 * t + 0.5 * t**2).tolist()
    assert st_.signed_speed.tolist() == (5 + t).tolist()
    assert st_.acceleration.tolist() == [1.0] * 5
    assert st_.signed_acceleration.tolist() == [1.0] * 5


def test_braking_gives_negative_acceleration() -> None:
    traj = actor(curve([[0.0, 0.0], [20.0, 0.0], [28.0, 0.0]]))  # 20 m/s to 8 m/s in 2 s
    st_ = actor_state(traj, 2.0, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(st_.speed, [20.0, 14.0, 8.0])
    np.testing.assert_allclose(st_.acceleration, -6.0)


def test_left_turn_has_positive_curvature_and_steering() -> None:
    # Quarter-circle-like quadratic from heading 0 to 90 deg, turning left.
    traj = actor(curve([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], interval=(0.0, 90.0)))
    st_ = actor_state(traj, 2.0, np.linspace(0.0, 2.0, 11))
    assert np.all(st_.curvature > 0)
    assert np.all(st_.steering > 0)
    assert np.all(st_.yaw_rate > 0)
    assert np.all(st_.lateral_acceleration > 0)
    # At s = 0: p' = (20, 0), p'' = (-20, 20): k = 20 * 20 / 20^3.
    assert st_.curvature[0] == pytest.approx(0.05)
    assert st_.steering[0] == pytest.approx(math.atan(PARAMS.wheelbase * 0.05))
    assert st_.heading[0] == 0.0
    assert st_.heading[-1] == pytest.approx(math.pi / 2)
    mirrored = actor(curve([[0.0, 0.0], [10.0, 0.0], [10.0, -10.0]], interval=(-90.0, 0.0)))
    assert np.all(actor_state(mirrored, 2.0, [0.0, 1.0]).curvature < 0)


def test_curvature_of_a_circle_approximation() -> None:
    # Cubic Bezier approximation of a quarter circle of radius 50 m (kappa ~ 1 / 50).
    c = 0.5522847498 * 50.0
    traj = actor(
        curve([[0.0, 0.0], [c, 0.0], [50.0, 50.0 - c], [50.0, 50.0]], interval=(0.0, 90.0))
    )
    st_ = actor_state(traj, 4.0, np.linspace(0.0, 4.0, 41))
    np.testing.assert_allclose(st_.curvature, 1.0 / 50.0, rtol=0.025)
    # Exact at s = 0: k = (n - 1) / n |d0 x d1| / |d0|^3 with d0 = p1 - p0, d1 = p2 - p1.
    assert st_.curvature[0] == pytest.approx(2 / 3 * c * (50.0 - c) / c**3, rel=1e-12)
    np.testing.assert_allclose(st_.yaw_rate, st_.curvature * st_.speed)


def test_reversing_heading_and_signed_speed() -> None:
    # Reversing along -x at 2 m/s, body pointing along +x.
    traj = actor(curve([[0.0, 0.0], [-2.0, 0.0], [-4.0, 0.0]], reverse=True, interval=(-5.0, 5.0)))
    st_ = actor_state(traj, 2.0, np.linspace(0.0, 2.0, 5))
    np.testing.assert_allclose(st_.heading, 0.0, atol=1e-15)
    np.testing.assert_allclose(st_.speed, 2.0)
    np.testing.assert_allclose(st_.signed_speed, -2.0)
    # Heading = direction of velocity + pi.
    np.testing.assert_allclose(np.cos(st_.heading), -st_.vx / st_.speed, atol=1e-15)


def test_reversing_while_turning_steers_the_other_way() -> None:
    # Backing up along -x while the path curves to the left of travel (towards -y).
    traj = actor(
        curve([[0.0, 0.0], [-10.0, 0.0], [-10.0, -10.0]], reverse=True, interval=(0.0, 90.0))
    )
    st_ = actor_state(traj, 4.0, np.linspace(0.0, 4.0, 9))
    assert np.all(st_.curvature > 0)  # left of the direction of travel
    assert np.all(st_.yaw_rate > 0)  # the heading turns counter-clockwise: 0 -> 90 deg
    assert st_.heading[-1] == pytest.approx(math.pi / 2)
    # theta' = v tan(delta) / L with v < 0, so delta < 0.
    assert np.all(st_.steering < 0)
    np.testing.assert_allclose(
        st_.yaw_rate, st_.signed_speed * np.tan(st_.steering) / PARAMS.wheelbase, rtol=1e-12
    )


def test_reverse_acceleration_speeding_up_backwards() -> None:
    # From rest, reversing along -x with 0.5 m/s^2: speed grows, signed speed falls.
    traj = actor(curve([[0.0, 0.0], [0.0, 0.0], [-1.0, 0.0]], reverse=True, interval=(0.0, 0.0)))
    st_ = actor_state(traj, 2.0, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(st_.signed_speed, [0.0, -0.5, -1.0])
    np.testing.assert_allclose(st_.acceleration, 0.5)
    np.testing.assert_allclose(st_.signed_acceleration, -0.5)
    assert st_.heading.tolist() == [0.0, 0.0, 0.0]


def test_standstill_heading_rules() -> None:
    # A degenerate interval gives the heading of a standing car.
    parked = actor(curve([[3.0, 4.0]] * 3, interval=(30.0, 30.0)))
    assert actor_state(parked, 1.0, [0.0, 0.5]).heading == pytest.approx(math.radians(30.0))
    # Otherwise the direction it drives off with (p'' at s = 0) ...
    start = actor(curve([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]], interval=(0.0, 90.0)))
    assert actor_state(start, 1.0, [0.0]).heading[0] == pytest.approx(math.pi / 4)
    # ... or, at the very end of a slice, the direction it came with.
    stop = actor(curve([[0.0, 0.0], [1.0, -1.0], [1.0, -1.0]], interval=(-90.0, 0.0)))
    assert actor_state(stop, 1.0, [1.0]).heading[0] == pytest.approx(-math.pi / 4)
    # Standing still all slice long with a wide interval: its centre.
    wide = actor(curve([[0.0, 0.0]] * 3, interval=(10.0, 30.0)))
    assert actor_state(wide, 1.0, [0.5]).heading[0] == pytest.approx(math.radians(20.0))
    assert actor_state(wide, 1.0, [0.5]).curvature[0] == 0.0


def test_heading_is_wrapped_near_the_interval() -> None:
    traj = actor(curve([[0.0, 0.0], [-10.0, -0.1], [-20.0, -0.4]], interval=(170.0, 190.0)))
    heading = actor_state(traj, 1.0, np.linspace(0, 1, 5)).heading
    assert np.all((heading > math.radians(170)) & (heading < math.radians(190)))


def test_boundary_time_uses_next_slice_except_at_the_end() -> None:
    first = curve([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    second = curve([[20.0, 0.0], [30.0, 0.0], [50.0, 0.0]])  # C0 but speeds 20 -> 20, acc 10
    st_ = actor_state(actor(first, second), 1.0, [1.0, 2.0])
    assert st_.slice_index.tolist() == [1, 1]
    assert st_.acceleration.tolist() == [20.0, 20.0]  # slice 2's acceleration, not slice 1's 0
    assert st_.x.tolist() == [20.0, 50.0]


def test_times_outside_range_are_rejected_and_shape_kept() -> None:
    traj = actor(curve([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]))
    with pytest.raises(ValueError, match="times must lie"):
        actor_state(traj, 1.0, [1.5])
    with pytest.raises(ValueError, match="finite"):
        actor_state(traj, 1.0, [math.nan])
    grid = actor_state(traj, 1.0, np.full((2, 3), 0.5))
    assert grid.x.shape == (2, 3) and grid.position.shape == (2, 3, 2)
    assert actor_state(traj, 1.0, 0.25).x.shape == ()


def test_sample_slices_includes_both_ends() -> None:
    traj = actor(
        *(curve([[20.0 * i, 0.0], [20.0 * i + 10, 0.0], [20.0 * i + 20, 0.0]]) for i in range(3))
    )
    st_ = sample_slices(traj, 2.0, 5)
    assert st_.t.shape == (15,)
    assert st_.t[4] == st_.t[5] == 2.0
    assert st_.slice_index.tolist() == [0] * 5 + [1] * 5 + [2] * 5
    assert st_.x[-1] == 60.0
    with pytest.raises(ValueError):
        sample_slices(traj, 2.0, 1)


@given(
    v0=st.floats(0.0, 40.0),
    v1=st.floats(0.0, 40.0),
    heading=st.floats(-math.pi, math.pi),
    delta=st.floats(0.1, 10.0),
)
def test_straight_rotated_speed_profile(v0: float, v1: float, heading: float, delta: float) -> None:
    u = np.array([math.cos(heading), math.sin(heading)])
    pts = [np.zeros(2), u * v0 * delta / 2, u * (v0 + v1) * delta / 2]
    deg = math.degrees(heading)
    traj = actor(curve([list(p) for p in pts], interval=(deg, deg)))
    st_ = actor_state(traj, delta, [0.0, delta / 2, delta])
    np.testing.assert_allclose(st_.speed, [v0, (v0 + v1) / 2, v1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(st_.acceleration, (v1 - v0) / delta, rtol=1e-9, atol=1e-9)
    moving = st_.speed > 1e-6
    np.testing.assert_allclose(np.cos(st_.heading[moving] - heading), 1.0, atol=1e-12)
