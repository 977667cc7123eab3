from __future__ import annotations

import itertools
import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify import VerifyConfig, VerifyReport, verify_scenario

PARAMS = VehicleParams()


def curve(
    points: Any, reverse: bool = False, interval: tuple[float, float] = (0.0, 0.0)
) -> SliceCurve:
    return SliceCurve(
        points=np.array(points, dtype=float), reverse=reverse, heading_interval_deg=interval
    )


def scenario(
    *slices: SliceCurve,
    delta: float = 2.0,
    params: VehicleParams = PARAMS,
    **others: ActorTrajectory,
) -> ConcreteScenario:
    actors = {"ego": ActorTrajectory(params=params, slices=slices), **others}
    return ConcreteScenario(
        id="t",
        abstract="t",
        degree=slices[0].degree,
        slice_duration=delta,
        n_slices=len(slices),
        actors=actors,
    )


def straight_slices(
    n: int = 3, speed: float = 20.0, y: float = 0.0, delta: float = 2.0, x0: float = 0.0
) -> list[SliceCurve]:
    step = speed * delta
    return [
        curve([[x0 + step * i, y], [x0 + step * (i + 0.5), y], [x0 + step * (i + 1), y]])
        for i in range(n)
    ]


def lane_change() -> list[SliceCurve]:
    # 20 m/s along x; y'' = +0.5 m/s^2 on slice 0, -0.5 on slice 1, then straight (2 m offset).
    return [
        curve([[0, 0], [20, 0], [40, 1]], interval=(-5.0, 5.0)),
        curve([[40, 1], [60, 2], [80, 2]], interval=(-5.0, 5.0)),
        curve([[80, 2], [100, 2], [120, 2]]),
    ]


def quantities(report: VerifyReport) -> set[str]:
    return {v.quantity for v in report.violations}


# ---------------------------------------------------------------- valid trajectories pass


def test_straight_at_20_mps_passes_with_exact_margins() -> None:
    report = verify_scenario(scenario(*straight_slices()))
    assert report.ok, report.summary()
    # Ratios subtract the numeric tolerance (1e-9 m/s here) before dividing.
    assert report.max_ratio["speed"] == pytest.approx(20.0 / PARAMS.v_max, rel=1e-9)
    assert report.max_ratio["curvature"] == 0.0
    assert report.max_ratio["acceleration"] == 0.0
    assert report.n_samples == 300 and report.n_actors == 1
    assert "heading" not in report.max_ratio  # only degenerate intervals
    assert "OK" in report.summary()


def test_lane_change_passes_with_computed_limits() -> None:
    report = verify_scenario(scenario(*lane_change()))
    assert report.ok, report.summary()
    # Lateral acceleration |v x a| / |v| is largest where |v| = 20 m/s: 20 * 0.5 / 20.
    assert report.max_ratio["lateral_acceleration"] == pytest.approx(
        0.5 / PARAMS.a_lat_max, rel=1e-6
    )
    # Curvature 20 * 0.5 / 20^3 at the slice ends.
    assert report.max_ratio["curvature"] == pytest.approx(0.00125 / PARAMS.max_curvature, rel=1e-6)
    # Speed sqrt(20^2 + 1) at the end of slice 0; d(speed)/dt = v_y a_y / |v| there.
    assert report.max_ratio["speed"] == pytest.approx(math.hypot(20, 1) / PARAMS.v_max, rel=1e-9)
    assert report.max_ratio["acceleration"] == pytest.approx(
        0.5 / math.hypot(20, 1) / PARAMS.a_max, rel=1e-6
    )
    # Heading atan(1/20) = 2.86 deg of the +-5 deg interval.
    assert report.max_ratio["heading"] == pytest.approx(
        math.degrees(math.atan(1 / 20)) / 5.0, rel=1e-6
    )


def test_stop_then_reverse_passes() -> None:
    # Brake from 10 m/s to rest in 4 s, then back up to 2.5 m/s: the flag changes at rest.
    report = verify_scenario(
        scenario(
            curve([[0, 0], [20, 0], [20, 0]]),
            curve([[20, 0], [20, 0], [15, 0]], reverse=True),
            delta=4.0,
        )
    )
    assert report.ok, report.summary()
    # Braking 2.5 of 5 m/s^2, then speeding up backwards 0.625 of 1 m/s^2.
    assert report.max_ratio["acceleration"] == pytest.approx(0.625)


def test_reversing_within_limits_passes() -> None:
    back = [curve([[0, 0], [-4, 0], [-8, 0]], reverse=True, interval=(-3.0, 3.0))]
    assert verify_scenario(scenario(*back)).ok


def test_limit_reached_exactly_passes() -> None:
    # Exactly a_max = 1 m/s^2 and exactly v_max at the end.
    v1 = PARAMS.v_max
    v0 = v1 - 2.0
    report = verify_scenario(scenario(curve([[0, 0], [v0, 0], [v0 + v1, 0]])))
    assert report.ok, report.summary()
    assert report.max_ratio["speed"] == pytest.approx(1.0)
    assert report.max_ratio["acceleration"] == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(
    speeds=st.lists(st.floats(0.0, 33.0), min_size=2, max_size=5),
    heading=st.floats(-180.0, 180.0),
    delta=st.floats(0.5, 5.0),
)
def test_random_valid_straight_profiles_pass(
    speeds: list[float], heading: float, delta: float
) -> None:
    # Consecutive speeds change by at most the allowed acceleration.
    v = [speeds[0]]
    for target in speeds[1:]:
        v.append(
            float(
                np.clip(
                    target,
                    v[-1] + PARAMS.a_min * delta * 0.999,
                    v[-1] + PARAMS.a_max * delta * 0.999,
                )
            )
        )
    u = np.array([math.cos(math.radians(heading)), math.sin(math.radians(heading))])
    x = np.zeros(2)
    slices = []
    for a, b in itertools.pairwise(v):
        p1 = x + u * a * delta / 2
        p2 = p1 + u * b * delta / 2
        slices.append(curve([x, p1, p2], interval=(heading, heading)))
        x = p2
    report = verify_scenario(scenario(*slices, delta=delta))
    assert report.ok, report.summary()


# ---------------------------------------------------------------- mutations are flagged


def test_kink_breaks_c1() -> None:
    s = straight_slices(n=2)
    s[1] = curve([[40, 0], [50, 0], [60, 0]])  # on at 10 m/s after ending slice 0 at 20 m/s
    report = verify_scenario(scenario(*s))
    assert quantities(report) == {"continuity_c1"}
    assert [(v.slice, v.time) for v in report.violations] == [(1, 2.0)]
    assert report.violations[0].value == pytest.approx(10.0)


def test_direction_kink_at_equal_speed_breaks_c1() -> None:
    s = [
        curve([[0, 0], [20, 0], [40, 0]], interval=(-10, 10)),
        curve(
            [
                [40, 0],
                [40 + 20 * math.cos(0.1), 20 * math.sin(0.1)],
                [40 + 40 * math.cos(0.1), 40 * math.sin(0.1)],
            ],
            interval=(-10, 10),
        ),
    ]
    report = verify_scenario(scenario(*s))
    assert quantities(report) == {"continuity_c1"}


def test_over_speed() -> None:
    report = verify_scenario(scenario(*straight_slices(speed=40.0)))
    assert quantities(report) == {"speed"}
    assert report.violations[0].value == pytest.approx(40.0)
    assert report.violations[0].limit == PARAMS.v_max
    assert report.violations[0].count == 100
    assert len(report.violations) == 3  # one per slice


def test_reverse_over_its_own_speed_limit() -> None:
    back = [curve([[0, 0], [-8, 0], [-16, 0]], reverse=True)]  # 8 m/s > 5.56 m/s backwards
    assert quantities(verify_scenario(scenario(*back))) == {"speed"}


def test_position_jump_breaks_c0() -> None:
    s = straight_slices()
    s[2] = curve(np.asarray(s[2].points) + np.array([0.5, 0.0]))
    report = verify_scenario(scenario(*s))
    assert quantities(report) == {"continuity_c0"}
    assert report.violations[0].value == pytest.approx(0.5)
    assert report.violations[0].slice == 2


def test_curvature_above_steering_limit() -> None:
    # p' = 2 (1 - s, s), p'' = (-2, 2): k = 4 / |p'|^3 from 0.5 at the ends to sqrt(2) at
    # s = 1/2, all above tan(45 deg) / 2.8 = 0.357; speeds ~1 m/s keep accelerations small.
    report = verify_scenario(scenario(curve([[0, 0], [1, 0], [1, 1]], interval=(0.0, 90.0))))
    assert quantities(report) == {"curvature"}
    worst = report.violations[0]
    assert worst.value == pytest.approx(math.sqrt(2.0), rel=1e-3)  # s = 1/2 is not sampled
    assert worst.count == 100 and worst.time == 0.0
    assert worst.limit == pytest.approx(PARAMS.max_curvature)


def test_lateral_acceleration_above_limit() -> None:
    # 30 m/s with a_y = 5 m/s^2 > 3.92 m/s^2 for one second; heading stays under 10 deg.
    report = verify_scenario(
        scenario(curve([[0, 0], [15, 0], [30, 2.5]], interval=(-10.0, 10.0)), delta=1.0)
    )
    assert quantities(report) == {"lateral_acceleration"}
    assert report.violations[0].value == pytest.approx(5.0, rel=1e-6)


def test_braking_harder_than_a_min() -> None:
    report = verify_scenario(scenario(curve([[0, 0], [20, 0], [28, 0]])))  # -6 m/s^2
    assert quantities(report) == {"acceleration"}
    assert report.violations[0].value == pytest.approx(-6.0)
    assert report.violations[0].limit == PARAMS.a_min


def test_speeding_up_faster_than_a_max_reversing() -> None:
    back = [curve([[0, 0], [0, 0], [-4, 0]], reverse=True)]  # 2 m/s^2 backwards from rest
    report = verify_scenario(scenario(*back))
    assert quantities(report) == {"acceleration"}
    assert report.violations[0].value == pytest.approx(2.0)


def test_heading_outside_interval() -> None:
    s = straight_slices()
    s[1] = curve(s[1].points, interval=(10.0, 20.0))
    report = verify_scenario(scenario(*s))
    assert quantities(report) == {"heading"}
    assert report.violations[0].slice == 1
    assert report.violations[0].value == pytest.approx(math.radians(15.0))


def test_headings_compare_modulo_two_pi() -> None:
    west = [
        curve([[0, 0], [-20, 0], [-40, 0]], interval=(170.0, 190.0)),
        curve([[-40, 0], [-60, 0], [-80, 0]], interval=(-190.0, -170.0)),
    ]
    assert verify_scenario(scenario(*west)).ok


def test_motion_against_the_reverse_flag() -> None:
    s = straight_slices(n=1)
    report = verify_scenario(scenario(curve(s[0].points, reverse=True)))
    assert "direction" in quantities(report)
    assert "heading" not in quantities(report)


def test_direction_flip_while_moving() -> None:
    s = straight_slices(n=2, speed=4.0)  # slow enough for the reverse speed limit
    s[1] = curve(s[1].points, reverse=True, interval=(180.0, 180.0))
    report = verify_scenario(scenario(*s))
    flips = [v for v in report.violations if v.quantity == "direction_flip"]
    assert len(flips) == 1 and flips[0].slice == 1
    assert flips[0].value == pytest.approx(4.0)


def test_turning_on_the_spot_while_stopped() -> None:
    # Stop heading east, drive off heading north: the single-track model cannot do that.
    report = verify_scenario(
        scenario(
            curve([[0, 0], [20, 0], [20, 0]]),
            curve([[20, 0], [20, 0], [20, 2]], interval=(90.0, 90.0)),
            delta=4.0,
        )
    )
    assert quantities(report) == {"standstill_turn"}
    assert report.violations[0].value == pytest.approx(math.pi / 2)


def test_turning_on_the_spot_with_wide_intervals() -> None:
    report = verify_scenario(
        scenario(
            curve([[0, 0], [20, 0], [20, 0]], interval=(-30, 30)),
            curve([[20, 0], [20, 0], [22, 2]], interval=(15, 75)),
            delta=4.0,
        )
    )
    assert quantities(report) == {"standstill_turn"}
    assert report.violations[0].value == pytest.approx(math.pi / 4)


def test_static_actor_that_moves() -> None:
    moving = ActorTrajectory(params=PARAMS, slices=tuple(straight_slices(n=2, y=10.0)), static=True)
    parked = ActorTrajectory(
        params=PARAMS, slices=(curve([[5, 20]] * 3), curve([[5, 20]] * 3)), static=True
    )
    report = verify_scenario(scenario(*straight_slices(n=2), a=moving, b=parked))
    assert {(v.actor, v.quantity) for v in report.violations} == {("a", "static_motion")}


def test_tolerances_are_configurable() -> None:
    s = straight_slices()
    s[1] = curve(np.asarray(s[1].points) + np.array([1e-7, 0.0]))
    assert quantities(verify_scenario(scenario(*s))) == {"continuity_c0"}
    assert verify_scenario(scenario(*s), VerifyConfig(position_tol=1e-6)).ok


def test_sampling_density_catches_short_violations() -> None:
    # Curvature exceeds the limit only near s = 0.5 of a symmetric hairpin-ish curve.
    sc = scenario(curve([[0, 0], [2, 0], [2, 2], [0, 2]], interval=(0.0, 180.0)))
    dense = verify_scenario(sc, VerifyConfig(samples_per_slice=200))
    assert "curvature" in quantities(dense)
    assert dense.violations[0].count > 1


def test_config_is_validated() -> None:
    from tscenv.errors import SpecError

    with pytest.raises(SpecError, match="samples_per_slice"):
        VerifyConfig(samples_per_slice=1)
    with pytest.raises(SpecError, match="rel_tol"):
        VerifyConfig(rel_tol=-1.0)
    with pytest.raises(SpecError, match="min_speed"):
        VerifyConfig(min_speed=math.nan)
    assert replace(VerifyConfig(), samples_per_slice=7).samples_per_slice == 7
