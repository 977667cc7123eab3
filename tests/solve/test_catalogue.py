"""Small scenarios with known answers, through the whole pipeline (load, encode, solve, verify).

SAT cases must solve, pass the verifier and the scene monitor; UNSAT cases must raise
``UnsatisfiableError`` whose minimised core is exactly the named set of groups (each of these
small specs has a single minimal conflict; ``scene order`` is in each, as it puts the first
scene on slice 0 and the last on slice N-1), and the CLI must exit 2 naming them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.errors import UnsatisfiableError
from tscenv.solve.scenario import solve_scenario
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.verify import verify_scenario
from tscenv.verify.monitor import monitor_scenario

ROAD = "road: {type: straight, lanes: 2, lane_width: 3.0, length: 400.0}\n"
EGO = "  ego:\n    heading_intervals_deg: [[0, 0], [-10, 10]]\n"

LANE_CHANGE = (
    ROAD
    + """time: {slice_duration: 2.0, slices: {min: 2, max: 4}}
actors:
"""
    + EGO
    + """    initial: {x: 10, heading_deg: 0, speed: 15}
scenes:
  - {name: right, all: ["in_lane(ego, right)"]}
  - {name: left, all: ["in_lane(ego, left)"]}
"""
)

SAT = {
    "lane_change": ROAD
    + """time: {slice_duration: 2.0, slices: {min: 2, max: 4}}
actors:
"""
    + EGO
    + """    initial: {x: 10, heading_deg: 0, speed: 15}
scenes:
  - {name: right, all: ["in_lane(ego, right)"]}
  - {name: change, all: ["speed(ego, 0, 40)"]}
  - {name: left, all: ["in_lane(ego, left)"]}
""",
    "stop_in_time": ROAD
    + """time: {slice_duration: 2.0, slices: 3}
actors:
"""
    + EGO
    + """    initial: {x: 10, y: -1.5, heading_deg: 0, speed: 20}
scenes:
  - {name: drive, all: ["in_lane(ego, right)"]}
  - {name: halt, all: ["stopped(ego)", "in_lane(ego, right)"]}
""",
    "follow_then_lead": ROAD
    + """time: {slice_duration: 2.0, slices: {min: 4, max: 8}}
actors:
"""
    + EGO
    + """    initial: {x: 10, heading_deg: 0}
  other:
    heading_intervals_deg: [[0, 0], [-10, 10]]
always:
  - speed(other, 8, 12)
  - speed(ego, 5, 30)
scenes:
  - {name: behind, all: ["in_lane(ego, right)", "in_lane(other, right)", "ahead_of(other, ego, 5)"]}
  - {name: out, all: ["in_lane(other, right)", "ahead_of(other, ego, 0)"]}
  - {name: beside, all: ["in_lane(ego, left)", "in_lane(other, right)"]}
  - {name: in, all: ["in_lane(other, right)", "ahead_of(ego, other, 0)"]}
  - {name: ahead, all: ["in_lane(ego, right)", "in_lane(other, right)", "ahead_of(ego, other, 5)"]}
""",
}

UNSAT = {
    # Atoms hold on closed slices: at the boundary between the two scenes the body would have to
    # lie in both lanes at once. A lane change needs a scene in between (see SAT "lane_change").
    "adjacent_disjoint_scenes": (
        LANE_CHANGE,
        {
            "dynamics:ego",
            "scene order",
            "scene right: in_lane(ego, right)",
            "scene left: in_lane(ego, left)",
        },
    ),
    # Braking from 30 m/s takes 6 s at -5 m/s^2; one 2 s slice is not enough.
    "stop_too_soon": (
        ROAD
        + """time: {slice_duration: 2.0, slices: 2}
actors:
"""
        + EGO
        + """    initial: {x: 10, y: -1.5, heading_deg: 0, speed: 30}
scenes:
  - {name: drive, all: ["in_lane(ego, right)"]}
  - {name: halt, all: ["stopped(ego)"]}
""",
        {"dynamics:ego", "initial:ego", "scene order", "scene halt: stopped(ego)"},
    ),
    # The first scene puts ego in the left lane, its initial state in the right one.
    "wrong_start_lane": (
        ROAD
        + """time: {slice_duration: 2.0, slices: 2}
actors:
"""
        + EGO
        + """    initial: {x: 10, y: -1.5, heading_deg: 0, speed: 10}
scenes:
  - {name: start, all: ["in_lane(ego, left)"]}
  - {name: go, all: ["speed(ego, 0, 40)"]}
""",
        {"dynamics:ego", "initial:ego", "scene order", "scene start: in_lane(ego, left)"},
    ),
    # A scene demands a speed that the always-bound forbids.
    "speed_conflict": (
        ROAD
        + """time: {slice_duration: 2.0, slices: 2}
actors:
"""
        + EGO
        + """    initial: {x: 10, heading_deg: 0}
always:
  - speed(ego, 0, 10)
scenes:
  - {name: slow, all: ["in_lane(ego, right)"]}
  - {name: fast, all: ["speed(ego, 20, 30)"]}
""",
        {
            "dynamics:ego",
            "scene order",
            "always: speed(ego, 0, 10)",
            "scene fast: speed(ego, 20, 30)",
        },
    ),
}


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("name", sorted(SAT))
def test_known_sat(name: str, tmp_path: Path) -> None:
    spec = load_scenario(_write(tmp_path, name, SAT[name]))
    result = solve_scenario(spec, SolverConfig(seed=0, timeout=60.0))
    sc = result.scenario
    assert verify_scenario(sc).ok, verify_scenario(sc).summary()
    report = monitor_scenario(spec, sc)
    assert report.ok, report.summary()
    assert report.scenes_realised == tuple(s.name for s in spec.scenes)


@pytest.mark.parametrize("name", sorted(UNSAT))
def test_known_unsat_names_its_core(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, core = UNSAT[name]
    path = _write(tmp_path, name, text)
    with pytest.raises(UnsatisfiableError) as info:
        solve_scenario(load_scenario(path), SolverConfig(seed=0, timeout=60.0))
    assert set(info.value.core) == core
    assert main(["solve", str(path), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert all(group in err for group in core)
    assert "Traceback" not in err
    assert not (tmp_path / "x.json").exists()
