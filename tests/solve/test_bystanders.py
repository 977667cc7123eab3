"""Bystanders: actors only kept clear of, placed after the others in a first check."""

from __future__ import annotations

import pytest

from tscenv.data import bundled_scenario
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import UnsatisfiableError
from tscenv.solve.scenario import solve_scenario
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import parse_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import accepts

FREE_CAR = "  car3:\n    heading_intervals_deg: [[0, 0], [-10, 10]]\n"


def overtaking(slices: int, *, extra_always: str = "", scenes: str | None = None) -> ScenarioSpec:
    """The bundled overtaking with a car no scene or formula names (and ``extra_always``)."""
    text = bundled_scenario("overtake").read_text(encoding="utf-8")
    text = text.replace("  slices: 20\n", f"  slices: {slices}\n")
    text = text.replace("quantities:\n", FREE_CAR + "quantities:\n", 1)
    text = text.replace("always:\n", "always:\n" + extra_always, 1)
    if scenes is not None:
        text = text[: text.index("scenes:\n")] + scenes
    return parse_scenario(text, name="free_car")


def test_bystanders_are_the_moving_actors_nothing_names() -> None:
    assert ScenarioEncoding(overtaking(6), 6).bystanders == ("car3",)
    named = overtaking(6, extra_always="  - speed(car3, 0, 30)\n")
    assert ScenarioEncoding(named, 6).bystanders == ()
    bundled = parse_scenario(bundled_scenario("overtake").read_text(encoding="utf-8"))
    assert ScenarioEncoding(bundled, 6).bystanders == ()


def test_the_encoding_splits_off_what_is_about_the_bystanders() -> None:
    enc = ScenarioEncoding(overtaking(6), 6)
    first, rest = enc.without(enc.bystanders)
    assert len(first) + len(rest) == len(enc.assertions())
    theirs = [g for g, actors in enc.group_actors.items() if "car3" in actors]
    assert sorted(theirs) == sorted(
        [
            "dynamics:car3",
            "road:car3",
            "labels:car3",
            "no collision:ego/car3",
            "no collision:other/car3",
        ]
    )
    assert len(rest) == sum(len(enc.groups[g]) for g in theirs)


def test_a_scenario_with_a_bystander_is_solved_verified_and_canonical() -> None:
    spec = overtaking(10)
    result = solve_scenario(spec, SolverConfig(seed=0, timeout=120))
    assert result.canonical
    assert set(result.scenario.actors) == {"ego", "other", "car3"}
    assert accepts(spec, result.scenario)


def test_an_unsatisfiable_scenario_with_a_bystander_names_its_own_conflict() -> None:
    # Ego both 50 m ahead of other and behind it, on the only scene: no trajectory exists.
    scenes = (
        "scenes:\n  - name: both\n    all:\n      - ahead_of(ego, other, 50)\n"
        "      - ahead_of(other, ego, 0)\n"
    )
    spec = overtaking(4, scenes=scenes)
    with pytest.raises(UnsatisfiableError) as info:
        solve_scenario(spec, SolverConfig(seed=0, timeout=120))
    core = info.value.core
    assert core and not any(name.startswith(("labels:", "scene split")) for name in core)
    assert any("ahead_of" in name for name in core)
