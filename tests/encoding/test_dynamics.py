"""The dynamics encoding (Construction 2): known answers at the limits of the vehicle model."""

from __future__ import annotations

import math

import pytest

from tscenv.errors import UnsatisfiableError
from tscenv.solve.single import Manoeuvre, intervals_from_degrees, solve_manoeuvre
from tscenv.spec.config import EncodingConfig, SolverConfig
from tscenv.verify import verify_scenario

SOLVER = SolverConfig(timeout=30.0)
LANE_CHANGE_INTERVALS = intervals_from_degrees([(0, 0), (-10, 10)])
TURN_INTERVALS = intervals_from_degrees([(0, 0), (0, 45), (45, 90), (90, 90)])


def lane_change(n_slices: int, degree: int = 2) -> Manoeuvre:
    # Start in the middle of the right lane at 20 m/s, end 3 m to the left, heading straight ahead.
    return Manoeuvre(
        intervals=LANE_CHANGE_INTERVALS,
        n_slices=n_slices,
        slice_duration=2.0,
        start=(0.0, -1.5, 0.0, 20.0),
        final_reference=((-math.inf, math.inf), (1.5, 1.5)),
        final_interval=0,
    )


@pytest.mark.parametrize("degree", [2, 3])
def test_lane_change_3m_at_20ms_in_three_slices_is_sat(degree: int) -> None:
    sc = solve_manoeuvre(lane_change(3), encoding=EncodingConfig(degree=degree), solver=SOLVER)
    report = verify_scenario(sc)
    assert report.ok, report.summary()
    end = sc.actors["ego"].slices[-1].points[-1]
    assert end[1] == pytest.approx(1.5, abs=1e-9)
    assert sc.actors["ego"].slices[-1].heading_interval_deg == (0.0, 0.0)


def test_lane_change_needs_more_than_one_slice() -> None:
    # The last slice must be straight (heading 0 at the end), and a straight slice cannot move
    # sideways: with one slice the 3 m are out of reach.
    with pytest.raises(UnsatisfiableError):
        solve_manoeuvre(lane_change(1), solver=SOLVER)


@pytest.mark.parametrize("acc_bound", ["paper", "tight"])
def test_90_deg_turn_within_5m_of_travel_at_30ms_is_unsat(acc_bound: str) -> None:
    # 4 slices of 0.04 s: at 30 m/s the vehicle covers at least 4.7 m, so the 5 m corridor alone is
    # feasible; turning to 90 deg on that distance is not (lateral acceleration, curvature).
    m = Manoeuvre(
        intervals=TURN_INTERVALS,
        n_slices=4,
        slice_duration=0.04,
        start=(0.0, 0.0, 0.0, 30.0),
        corridor=((-5.0, 5.0), (-5.0, 5.0)),
        final_interval=3,
    )
    config = EncodingConfig(acc_bound="paper" if acc_bound == "paper" else "tight")
    with pytest.raises(UnsatisfiableError) as info:
        solve_manoeuvre(m, encoding=config, solver=SOLVER)
    assert "final heading" in info.value.core
    straight = Manoeuvre(
        intervals=TURN_INTERVALS,
        n_slices=4,
        slice_duration=0.04,
        start=(0.0, 0.0, 0.0, 30.0),
        corridor=((-5.0, 5.0), (-5.0, 5.0)),
    )
    assert verify_scenario(solve_manoeuvre(straight, encoding=config, solver=SOLVER)).ok


def test_90_deg_turn_at_low_speed_is_sat() -> None:
    m = Manoeuvre(
        intervals=TURN_INTERVALS,
        n_slices=4,
        slice_duration=3.0,
        start=(0.0, 0.0, 0.0, 3.0),
        final_interval=3,
    )
    sc = solve_manoeuvre(m, solver=SOLVER)
    report = verify_scenario(sc)
    assert report.ok, report.summary()
    assert sc.actors["ego"].slices[-1].heading_interval_deg == (90.0, 90.0)


def braking(n_slices: int) -> Manoeuvre:
    return Manoeuvre(
        intervals=LANE_CHANGE_INTERVALS,
        n_slices=n_slices,
        slice_duration=2.0,
        start=(0.0, 0.0, 0.0, 30.0),
        final_speed=0.0,
    )


def test_stop_from_30ms_within_2s_is_unsat() -> None:
    with pytest.raises(UnsatisfiableError) as info:
        solve_manoeuvre(braking(1), solver=SOLVER)
    assert set(info.value.core) == {"dynamics:ego", "final speed", "initial"}


def test_stop_from_30ms_in_6s_is_sat_at_exactly_the_braking_limit() -> None:
    # 30 m/s at -5 m/s^2 takes exactly 6 s: the limit is attained, not exceeded.
    sc = solve_manoeuvre(braking(3), solver=SOLVER)
    report = verify_scenario(sc)
    assert report.ok, report.summary()


def test_stop_from_30ms_in_5_9s_is_unsat() -> None:
    m = Manoeuvre(
        intervals=LANE_CHANGE_INTERVALS,
        n_slices=2,
        slice_duration=2.95,
        start=(0.0, 0.0, 0.0, 30.0),
        final_speed=0.0,
    )
    with pytest.raises(UnsatisfiableError):
        solve_manoeuvre(m, solver=SOLVER)


def test_reverse_speed_limit_is_enforced() -> None:
    # 20 km/h reverse limit: starting backwards at 6 m/s is impossible.
    m = Manoeuvre(
        intervals=LANE_CHANGE_INTERVALS,
        n_slices=2,
        slice_duration=2.0,
        start=(0.0, 0.0, 0.0, 6.0),
        reverse_start=True,
    )
    with pytest.raises(UnsatisfiableError):
        solve_manoeuvre(m, solver=SOLVER)
    ok = solve_manoeuvre(
        Manoeuvre(
            intervals=LANE_CHANGE_INTERVALS,
            n_slices=2,
            slice_duration=2.0,
            start=(0.0, 0.0, 0.0, 5.0),
            reverse_start=True,
        ),
        solver=SOLVER,
    )
    assert all(c.reverse for c in ok.actors["ego"].slices[:1])
    assert verify_scenario(ok).ok
