"""A curved heading interval has a speed floor that grows with the degree; unsat answers name it."""

from __future__ import annotations

import math

import pytest

from tscenv.errors import UnsatisfiableError
from tscenv.solve.scenario import solve_scenario, turn_speed_floor
from tscenv.spec.loader import parse_scenario
from tscenv.spec.scenario import ScenarioSpec

TEXT = """
road: {type: straight, lanes: 2, length: 200.0}
time: {slice_duration: 1.0, slices: {min: 2, max: 2}}
encoding: {degree: DEGREE}
actors:
  ego:
    heading_intervals_deg: [[0, 20]]
scenes:
  - {name: slow, all: ["speed(ego, 0.1, TOP)"]}
"""


def _spec(degree: int, top: float) -> ScenarioSpec:
    text = TEXT.replace("DEGREE", str(degree)).replace("TOP", f"{top:.4f}")
    return parse_scenario(text, name="floor")


@pytest.mark.parametrize("degree", [2, 3])
def test_the_floor_is_the_least_speed_the_solver_allows_on_a_curved_interval(degree: int) -> None:
    floor = turn_speed_floor(_spec(degree, 1.0), "ego", 0.0, math.radians(20))
    assert floor == pytest.approx(0.987 * (degree - 1), rel=1e-3)  # 2 (n-1) L tan(10°)/tan(δ)/Δ
    solve_scenario(_spec(degree, floor * 1.02))  # just above: a scenario
    with pytest.raises(UnsatisfiableError) as info:
        solve_scenario(_spec(degree, floor * 0.98))  # just below: none
    message = str(info.value)
    assert "dynamics:ego" in message
    assert f"speed floor that grows with the degree (degree {degree}" in message
    assert f"ego: {floor:.3g} m/s in [0, 20] deg" in message


def test_no_hint_when_the_dynamics_are_not_in_the_core() -> None:
    text = TEXT.replace("DEGREE", "2").replace("TOP", "20") + 'always: ["speed(ego, 0, 3)"]\n'
    text = text.replace("speed(ego, 0.1, 20)", "speed(ego, 5, 20)")
    with pytest.raises(UnsatisfiableError) as info:
        solve_scenario(parse_scenario(text, name="floor"))
    assert "speed floor" not in str(info.value)
