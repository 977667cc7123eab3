"""Steering-continuous trajectories: ``continuity: C2`` is encoded soundly and checked."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tscenv.errors import SpecError
from tscenv.scenario.state import actor_state
from tscenv.solve.scenario import solve_scenario
from tscenv.spec.config import EncodingConfig, SolverConfig
from tscenv.spec.loader import parse_scenario
from tscenv.verify import verify_scenario
from tscenv.verify.monitor import monitor_scenario

# y = -1.2, not the lane centre -1.5: the body's box over [-10, 10] deg is 3.02 m wide, so on
# a curved slice the rear axle must stay 1.51 m inside the road edge (y >= -1.49).
LANE_CHANGE = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 600.0}
time: {slice_duration: 2.0, slices: 6}
encoding: {degree: 3, continuity: %s}
actors:
  ego:
    heading_intervals_deg: [[0, 0], [-10, 10]]
    initial: {x: 10, y: -1.2, heading_deg: 0, speed: 15}
scenes:
  - {name: right, all: ["in_lane(ego, right)"]}
  - {name: change, all: ["speed(ego, 5, 30)"]}
  - {name: left, all: ["in_lane(ego, left)"]}
"""


def _steering_jumps(sc: object) -> list[float]:
    traj = sc.actors["ego"]  # type: ignore[attr-defined]
    d = sc.slice_duration  # type: ignore[attr-defined]
    out = []
    for i in range(1, sc.n_slices):  # type: ignore[attr-defined]
        before = actor_state(traj, d, np.array([i * d - 1e-7]))
        after = actor_state(traj, d, np.array([i * d + 1e-7]))
        out.append(abs(float(before.steering[0] - after.steering[0])))
    return out


def test_c2_needs_degree_three() -> None:
    with pytest.raises(SpecError, match="C2 needs degree >= 3"):
        EncodingConfig(degree=2, continuity="C2")
    with pytest.raises(SpecError, match=r"encoding.*C2 needs degree >= 3"):
        parse_scenario(LANE_CHANGE.replace("degree: 3", "degree: 2") % "C2")


def test_c2_lane_change_has_continuous_steering_and_c1_does_not() -> None:
    jumps = {}
    for mode in ("C1", "C2"):
        spec = parse_scenario(LANE_CHANGE % mode, name=f"lane_change_{mode}")
        sc = solve_scenario(spec, SolverConfig(seed=0, timeout=120)).scenario
        assert sc.extra.get("continuity") == ("C2" if mode == "C2" else None)
        report = verify_scenario(sc)
        assert report.ok, report.summary()
        assert monitor_scenario(spec, sc).ok
        jumps[mode] = max(_steering_jumps(sc))
    assert jumps["C2"] < math.radians(0.01)
    assert jumps["C1"] > math.radians(0.1)  # the C1 solution kinks its steering somewhere


def test_verifier_flags_a_steering_kink_in_a_scenario_that_claims_c2() -> None:
    spec = parse_scenario(LANE_CHANGE % "C1", name="lane_change")
    sc = solve_scenario(spec, SolverConfig(seed=0, timeout=120)).scenario
    claimed = dataclasses.replace(sc, extra={"continuity": "C2"})
    report = verify_scenario(claimed)
    assert not report.ok
    assert {v.quantity for v in report.violations} >= {"continuity_c2", "steering_jump"}


RATE = LANE_CHANGE.replace(
    "continuity: %s}", "continuity: C2, steering_rate_max_deg: %s, turn_speed_min: 10}"
)


def test_steering_rate_needs_c2() -> None:
    with pytest.raises(SpecError, match="needs 'continuity: C2'"):
        EncodingConfig(degree=3, steering_rate_max=0.1)


@pytest.mark.parametrize("limit_deg", [5.0, 1.0])
def test_steering_rate_bound_holds_on_dense_samples(limit_deg: float) -> None:
    spec = parse_scenario(RATE % limit_deg, name="lane_change_rate")
    sc = solve_scenario(spec, SolverConfig(seed=0, timeout=120)).scenario
    assert sc.extra["steering_rate_max_deg"] == pytest.approx(limit_deg)
    report = verify_scenario(sc)
    assert report.ok, report.summary()
    assert 0 < report.max_ratio["steering_rate"] <= 1
    # Independently of the verifier's formula: finite differences of the steering angle.
    t = np.linspace(0, sc.duration, 40001)
    steering = actor_state(sc.actors["ego"], sc.slice_duration, t).steering
    rate = np.abs(np.diff(steering)) / np.diff(t)
    assert rate.max() <= math.radians(limit_deg) * 1.001


def test_verifier_flags_a_steering_rate_above_the_claimed_limit() -> None:
    spec = parse_scenario(LANE_CHANGE % "C2", name="lane_change")
    sc = solve_scenario(spec, SolverConfig(seed=0, timeout=120)).scenario
    claimed = dataclasses.replace(sc, extra={**sc.extra, "steering_rate_max_deg": 0.1})
    report = verify_scenario(claimed)
    assert "steering_rate" in {v.quantity for v in report.violations}
    assert report.max_ratio["steering_rate"] > 1
