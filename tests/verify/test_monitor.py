from __future__ import annotations

import ast
import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

import tscenv.verify.monitor as monitor_module
import tscenv.verify.semantics as semantics_module
from tscenv.data import bundled_scenario
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.solve.scenario import solve_scenario
from tscenv.spec.loader import load_scenario
from tscenv.spec.road import RoadSpec
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Any
from tscenv.spec.scene_parser import parse_atom
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.monitor import monitor_scenario, sample_scenario, sample_slice
from tscenv.verify.semantics import SceneTracker, evaluate_formula
from tscenv.verify.states import EDGE_POINTS, SampledActor, attribute, box_depth, road_margin

PARAMS = VehicleParams()
L, F, G, W = PARAMS.wheelbase, PARAMS.front_overhang, PARAMS.rear_overhang, PARAMS.width


def spec_of(name: str) -> ScenarioSpec:
    return load_scenario(bundled_scenario(name))


@pytest.fixture(scope="module")
def overtake() -> tuple[ScenarioSpec, ConcreteScenario]:
    spec = spec_of("overtake")
    return spec, solve_scenario(spec).scenario


@pytest.fixture(scope="module")
def parking() -> tuple[ScenarioSpec, ConcreteScenario]:
    spec = spec_of("parking")
    return spec, solve_scenario(spec).scenario


def shifted(traj: ActorTrajectory, slices: Sequence[int], dx: float, dy: float) -> ActorTrajectory:
    """Return ``traj`` with the given slices moved by (dx, dy)."""
    new = [
        dataclasses.replace(c, points=c.points + np.array([dx, dy])) if i in slices else c
        for i, c in enumerate(traj.slices)
    ]
    return dataclasses.replace(traj, slices=tuple(new))


def with_actor(sc: ConcreteScenario, name: str, traj: ActorTrajectory) -> ConcreteScenario:
    return dataclasses.replace(sc, actors={**sc.actors, name: traj})


def car(**values: object) -> SampledActor:
    return SampledActor.of(
        PARAMS, **{"t": 0.0, "x": 0.0, "y": 0.0, "heading": 0.0, "speed": 0.0, **values}
    )  # type: ignore[arg-type]


# --------------------------------------------------------------------------- solved scenarios


def test_solved_overtake_passes(overtake: tuple[ScenarioSpec, ConcreteScenario]) -> None:
    spec, sc = overtake
    report = monitor_scenario(spec, sc)
    assert report.ok, report.summary()
    assert report.scenes_realised == tuple(s.name for s in spec.scenes)
    assert {"scene", "always", "road", "collision", "constraint"} <= set(report.min_margin)
    assert "OK" in report.summary()


def test_solved_parking_passes(parking: tuple[ScenarioSpec, ConcreteScenario]) -> None:
    spec, sc = parking
    report = monitor_scenario(spec, sc, samples_per_slice=400)
    assert report.ok, report.summary()
    assert report.scenes_realised == tuple(s.name for s in spec.scenes)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["left_turn", "right_turn"])
def test_solved_crossings_pass(name: str) -> None:
    spec = spec_of(name)
    sc = solve_scenario(spec).scenario
    report = monitor_scenario(spec, sc)
    assert report.ok, report.summary()
    assert report.scenes_realised == tuple(s.name for s in spec.scenes)
    tracker = SceneTracker(spec)
    tracker.update(sample_scenario(sc, 50))
    assert tracker.completed, tracker.violation


# --------------------------------------------------------------------------- mutations


def test_other_moved_onto_ego_is_a_collision(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    spec, sc = overtake
    onto = dataclasses.replace(sc.actors["other"], slices=sc.actors["ego"].slices)
    onto = shifted(onto, range(sc.n_slices), 1.0, 0.0)
    report = monitor_scenario(spec, with_actor(sc, "other", onto))
    collisions = [f for f in report.failures if f.kind == "collision"]
    assert len(collisions) == sc.n_slices
    assert collisions[0].actors == ("ego", "other")
    assert collisions[0].margin is not None and collisions[0].margin < -1.0
    assert "collision" in report.summary()


def test_ego_out_of_lane_in_follow_fails_that_atom(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    spec, sc = overtake
    assert sc.scene_of_slice[0] == "follow"
    ego = sc.actors["ego"]
    first = ego.slices[0]
    # Slide the first slice sideways into the left lane: rear axle at y = 1, heading 0.
    moved = dataclasses.replace(first, points=first.points * [1.0, 0.0] + [0.0, 1.0])
    ego = dataclasses.replace(ego, slices=(moved, *ego.slices[1:]))
    report = monitor_scenario(spec, with_actor(sc, "ego", ego))
    assert report.kinds() == {"scene"}, report.summary()
    (failure,) = report.failures
    assert (failure.scene, failure.slice, failure.time) == ("follow", 0, 0.0)
    assert failure.atom == "in_lane(ego, right)"
    assert failure.actors == ("ego",)
    assert failure.margin == pytest.approx(-(1.0 + W / 2), abs=1e-9)


def test_swapped_scene_order_is_an_order_failure(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    spec, sc = overtake
    n = sc.n_slices
    order = ("follow",) * (n - 4) + ("pull_out", "cut_in", "pass", "lead")
    report = monitor_scenario(spec, dataclasses.replace(sc, scene_of_slice=order))
    assert [f.slice for f in report.failures if f.kind == "order"] == [n - 3, n - 2, n - 1]
    # Not starting with the first scene and not ending with the last: both ends fail.
    order = ("pull_out", *sc.scene_of_slice[1:-1], "cut_in")
    report = monitor_scenario(spec, dataclasses.replace(sc, scene_of_slice=order))
    assert {f.slice for f in report.failures if f.kind == "order"} >= {0, sc.n_slices - 1}


def test_body_pushed_off_the_road_is_a_road_failure(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    spec, sc = overtake
    i = sc.scene_of_slice.index("pass")
    ego = sc.actors["ego"]
    # Slide that slice to y = 2.5: the body's left side at 3.4 m, 0.4 m beyond the road's edge.
    moved = dataclasses.replace(ego.slices[i], points=ego.slices[i].points * [1.0, 0.0] + [0, 2.5])
    ego = dataclasses.replace(ego, slices=(*ego.slices[:i], moved, *ego.slices[i + 1 :]))
    report = monitor_scenario(spec, with_actor(sc, "ego", ego))
    road = [f for f in report.failures if f.kind == "road"]
    assert [(f.slice, f.actors) for f in road] == [(i, ("ego",))]
    assert road[0].margin == pytest.approx(-0.4, abs=1e-9)
    off = monitor_scenario(dataclasses.replace(spec, on_road=False), with_actor(sc, "ego", ego))
    assert "road" not in off.kinds()


def test_shifted_start_breaks_the_time_constraint(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    spec, sc = overtake
    moved = {name: shifted(a, range(sc.n_slices), 1.0, 0.0) for name, a in sc.actors.items()}
    report = monitor_scenario(spec, dataclasses.replace(sc, actors=moved))
    assert report.kinds() == {"constraint"}, report.summary()
    assert report.failures[0].atom == "ego.x@0 == 20"
    assert report.failures[0].margin == pytest.approx(-1.0)


def test_parking_without_reversing_fails(parking: tuple[ScenarioSpec, ConcreteScenario]) -> None:
    spec, sc = parking
    ego = sc.actors["ego"]
    forward = tuple(dataclasses.replace(c, reverse=False) for c in ego.slices)
    report = monitor_scenario(spec, with_actor(sc, "ego", dataclasses.replace(ego, slices=forward)))
    failed = [f.slice for f in report.failures if f.atom == "reversing(ego)"]
    assert failed == [i for i, c in enumerate(ego.slices) if c.reverse], report.summary()
    assert failed == [i for i, name in enumerate(sc.scene_of_slice) if name == "reverse"]


def test_tracker_follows_solved_scenarios(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
    parking: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    for spec, sc in (overtake, parking):
        tracker = SceneTracker(spec)
        assert tracker.update(sample_scenario(sc, 50)) == len(spec.scenes) - 1
        assert tracker.completed and tracker.violation is None
    spec, sc = overtake
    tracker = SceneTracker(spec)
    tracker.update(
        sample_scenario(with_actor(sc, "ego", shifted(sc.actors["ego"], [0], 0, 1.0)), 50)
    )
    assert not tracker.completed and tracker.violation_time == 0.0 and tracker.reached == -1


def _blocks(actors: dict[str, SampledActor], size: int) -> list[dict[str, SampledActor]]:
    m = len(next(iter(actors.values())))
    return [
        {k: a.window(j, min(j + size, m)) for k, a in actors.items()} for j in range(0, m, size)
    ]


def test_tracker_fed_in_blocks_judges_as_sample_by_sample(
    overtake: tuple[ScenarioSpec, ConcreteScenario],
    parking: tuple[ScenarioSpec, ConcreteScenario],
) -> None:
    # The replay feeds the samples of a policy step at once; every sample is still a window of
    # its own (parking: ``reversing`` at each instant), so the verdict cannot depend on that.
    spec, sc = overtake
    ego = sc.actors["ego"]
    still = dataclasses.replace(
        ego.slices[9], points=ego.slices[9].points * 0 + ego.slices[9].points[0]
    )
    stopped = dataclasses.replace(ego, slices=(*ego.slices[:9], still, *ego.slices[10:]))
    broken = with_actor(sc, "ego", stopped)  # stands still in slice 9: below its least speed
    cases = [(spec, sc), (spec, broken), parking]
    seen = set()
    for spec, scenario in cases:
        samples = sample_scenario(scenario, 20)
        states = []
        for size in (1, 3, 7, len(samples["ego"])):
            tracker = SceneTracker(spec)
            for block in _blocks(samples, size):
                tracker.update(block)
            states.append(
                (tracker.reached, tracker.reachable, tracker.violation, tracker.violation_time)
            )
        assert len(set(states)) == 1, states
        seen.add(states[0][2] is None)
        if scenario is broken:
            assert states[0][3] == pytest.approx(9 * sc.slice_duration, abs=0.5), states
    assert seen == {True, False}  # the cases include a run that passes and one that fails


# --------------------------------------------------------------------------- sampling


def de_casteljau(points: np.ndarray, s: float) -> np.ndarray:
    p = points.copy()
    while len(p) > 1:
        p = (1 - s) * p[:-1] + s * p[1:]
    return p[0]


def test_sample_slice_evaluates_bezier_and_velocity() -> None:
    pts = np.array([[0.0, 0.0], [2.0, 1.0], [3.0, -1.0], [5.0, 2.0]])
    s = np.linspace(0, 1, 11)
    out = sample_slice(SliceCurve(points=pts), PARAMS, start=4.0, duration=2.0, s=s)
    expected = np.array([de_casteljau(pts, v) for v in s])
    np.testing.assert_allclose(np.c_[out.x, out.y], expected, atol=1e-12)
    np.testing.assert_allclose(out.t, 4.0 + 2.0 * s)
    h = 1e-6
    step = (de_casteljau(pts, 0.5 + h) - de_casteljau(pts, 0.5 - h)) / (2 * h) / 2.0
    assert out.speed[5] == pytest.approx(np.hypot(*step), rel=1e-6)
    assert out.heading[5] == pytest.approx(math.atan2(step[1], step[0]), abs=1e-6)


def test_heading_at_a_standstill() -> None:
    pts = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    s = np.linspace(0, 1, 5)
    wide = sample_slice(
        SliceCurve(points=pts, heading_interval_deg=(0, 60)), PARAMS, start=0, duration=1, s=s
    )
    assert wide.speed[0] == 0 and np.allclose(wide.heading, math.pi / 4)
    back = SliceCurve(points=-pts, reverse=True, heading_interval_deg=(0, 60))
    rev = sample_slice(back, PARAMS, start=0, duration=1, s=s)
    assert np.allclose(rev.heading, math.pi / 4) and np.all(rev.signed_speed[1:] < 0)
    still = np.zeros((3, 2))
    rest = sample_slice(
        SliceCurve(points=still, heading_interval_deg=(0, 60)), PARAMS, start=0, duration=1, s=s
    )
    assert np.allclose(rest.heading, math.pi / 6)
    static = sample_slice(
        SliceCurve(points=pts, heading_interval_deg=(90, 90)),
        PARAMS,
        start=0,
        duration=1,
        s=s,
        static=True,
    )
    assert np.all(static.speed == 0) and np.allclose(static.heading, math.pi / 2)


# --------------------------------------------------------------------------- atoms


def holds(text: str, spec: ScenarioSpec | None = None, **actors: SampledActor) -> list[bool]:
    atom = parse_atom(text)
    return evaluate_formula(atom, actors, spec or spec_of("overtake")).tolist()


def test_attributes_of_a_rotated_body() -> None:
    up = car(x=10.0, y=5.0, heading=math.pi / 2)
    got = {name: float(attribute(up, name)[0]) for name in ("front", "rear", "left", "right")}
    assert got == pytest.approx({"front": 10.9, "rear": 9.1, "left": 5 + L + F, "right": 5 - G})
    assert holds("ego.left - ego.y >= 3.6", ego=up) == [True]
    assert holds("ego.left - ego.y >= 3.61", ego=up) == [False]


def test_ahead_of_on_every_axis() -> None:
    ego, other = car(x=10.0), car(x=3.0)
    gap = (10 - G) - (3 + L + F)  # 2.7
    assert holds(f"ahead_of(ego, other, {gap})", ego=ego, other=other) == [True]
    assert holds(f"ahead_of(ego, other, {gap + 0.01})", ego=ego, other=other) == [False]
    assert holds("ahead_of(other, ego)", ego=ego, other=other) == [False]
    assert holds(f"ahead_of(other, ego, {gap}, -x)", ego=ego, other=other) == [True]
    left, right = car(y=5.0), car(y=1.0)
    assert holds("ahead_of(ego, other, 2.2, y)", ego=left, other=right) == [True]
    assert holds("ahead_of(ego, other, 2.3, y)", ego=left, other=right) == [False]
    assert holds("ahead_of(other, ego, 2.2, -y)", ego=left, other=right) == [True]


def test_headway_and_time_gap() -> None:
    # ego front at 3.6, other rear at 14.3: a gap of 10.7 m.
    ego = car(speed=[10.0, 11.0, 10.0])
    other = car(x=15.0, speed=[5.0, 6.0, 4.0])
    assert holds("headway(ego, other, 1)", ego=ego, other=other) == [True, False, True]
    assert holds("time_gap(ego, other, 2)", ego=ego, other=other) == [True, True, False]
    fast = car(x=[15.0, -15.0], speed=[20.0, 20.0])
    slow = car(x=[0.0, 0.0], speed=[10.0, 10.0])
    assert holds("time_gap(ego, other, 100)", ego=slow, other=fast) == [True, False]


def test_speed_stopped_and_reversing() -> None:
    ego = car(speed=[4.9, 5.0, 10.0, 10.1])
    assert holds("speed(ego, 5, 10)", ego=ego) == [False, True, True, False]
    assert holds("stopped(ego)", ego=car(speed=[0.0, 1e-7, 1e-3])) == [True, True, False]
    back = car(speed=[0.0, 1.0, 2.0, 0.0], signed_speed=[0.0, -1.0, -2.0, 0.0])
    assert holds("reversing(ego)", ego=back) == [True] * 4
    assert holds("reversing(ego)", ego=car(speed=[0.0, 0.0])) == [False, False]
    mixed = car(speed=[0.0, 1.0, 1.0], signed_speed=[0.0, 1.0, -1.0])
    assert holds("reversing(ego)", ego=mixed) == [True, False, True]


def test_in_region_uses_the_rotated_body() -> None:
    assert holds("in_lane(ego, right)", ego=car(x=100.0, y=-1.5)) == [True]
    assert holds("in_lane(ego, right)", ego=car(x=100.0, y=-1.5, heading=math.radians(30))) == [
        False
    ]
    assert holds("in_lane(ego, right)", ego=car(x=100.0, y=-1.5 + 0.6)) == [True]
    assert holds("in_lane(ego, right)", ego=car(x=100.0, y=-1.5 + 0.61)) == [False]


def test_no_overlap_of_rotated_rectangles() -> None:
    # Side by side at 45 deg, 2 m apart: the axis-aligned boxes overlap, the bodies do not.
    d = math.pi / 4
    normal = np.array([-math.sin(d), math.cos(d)]) * 2.0
    a, b = car(heading=d), car(x=normal[0], y=normal[1], heading=d)
    assert holds("no_overlap(ego, other)", ego=a, other=b) == [True]
    assert holds("ego.right - other.left >= 0", ego=b, other=a) == [False]
    # Crosswise: apart if other pointed along x, overlapping once it is turned by -90 deg.
    ego = car()
    assert holds("no_overlap(ego, other)", ego=ego, other=car(x=1.5, y=2.5)) == [True]
    assert holds("no_overlap(ego, other)", ego=ego, other=car(x=1.5, y=2.5, heading=-d * 2)) == [
        False
    ]
    # Touching end to end is allowed.
    assert holds("no_overlap(ego, other)", ego=ego, other=car(x=L + F + G)) == [True]
    assert holds("no_overlap(ego, other)", ego=ego, other=car(x=L + F + G - 1e-3)) == [False]


def test_any_is_evaluated_per_sample() -> None:
    ego = car(speed=[0.5, 5.5, 3.0])
    formula = Any((parse_atom("speed(ego, 0, 1)"), parse_atom("speed(ego, 5, 6)")))
    assert evaluate_formula(formula, {"ego": ego}, spec_of("overtake")).tolist() == [
        True,
        True,
        False,
    ]


def test_road_margin_tests_the_corner_discs_exactly() -> None:
    road = RoadSpec(kind="crossing", lanes=1, lane_width=3.0, corner_radius=6.0)
    assert road_margin(car(x=-20.0, y=-1.5), road)[0] == pytest.approx(0.6)
    assert road_margin(car(x=-20.0, y=-2.0), road)[0] == pytest.approx(0.1)
    # A body just inside the NE corner whose left edge cuts 3 mm into the corner disc between two
    # of the edge's test points: every test point is on the road, the edge is not.
    fillet = next(f for f in road.fillets() if f.cx > 0 and f.cy > 0)
    centre, heading = np.array([fillet.cx, fillet.cy]), -math.pi / 4
    u, n = np.array([1.0, -1.0]) / math.sqrt(2), np.array([1.0, 1.0]) / math.sqrt(2)
    edge = L + F + G
    rear = centre - (fillet.radius - 3e-3 + W / 2) * n - ((L + F - G) / 2 + edge / 16) * u
    body = car(x=rear[0], y=rear[1], heading=heading)
    corners = body.corners()
    f = np.arange(EDGE_POINTS) / EDGE_POINTS
    points = np.concatenate(
        [
            c + f[:, None] * (d - c)
            for c, d in zip(corners[0], np.roll(corners[0], -1, 0), strict=True)
        ]
    )
    boxes = [*road.drivable_boxes(), *(x.box for x in road.fillets())]
    assert np.max([box_depth(points, b) for b in boxes], axis=0).min() > 0
    assert np.linalg.norm(points - centre, axis=1).min() > fillet.radius
    assert road_margin(body, road)[0] == pytest.approx(-3e-3, abs=1e-9)


# --------------------------------------------------------------------------- scene tracker


TRACKED = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 500.0}
time: {slice_duration: 1.0, slices: 3}
actors:
  ego: {heading_intervals_deg: [[0, 0]]}
always:
  - speed(ego, 0, 30)
scenes:
  - name: cruise
    all: ["speed(ego, 0, 10)"]
  - name: target
    all: ["speed(ego, 5, 6)"]
  - name: crawl
    all: ["speed(ego, 0, 1)"]
"""


@pytest.fixture()
def tracked(tmp_path: Path) -> ScenarioSpec:
    path = tmp_path / "tracked.yaml"
    path.write_text(TRACKED, encoding="utf-8")
    return load_scenario(path)


def run(spec: ScenarioSpec, speeds: Sequence[float]) -> SceneTracker:
    tracker = SceneTracker(spec)
    for k, v in enumerate(speeds):
        tracker.update({"ego": car(t=float(k), y=-1.5, speed=v)})
    return tracker


def test_tracker_does_not_commit_to_a_scene_too_early(tracked: ScenarioSpec) -> None:
    # 5.5 satisfies cruise and target; 8 only cruise, so a greedy move to target would fail.
    tracker = run(tracked, [3.0, 5.5, 8.0, 5.5])
    assert tracker.reachable == {0, 1} and tracker.current == 1 and not tracker.completed
    tracker.update({"ego": car(t=4.0, y=-1.5, speed=0.5)})
    assert tracker.reachable == {0, 2} and tracker.completed and tracker.reached == 2


def test_tracker_reports_violations(tracked: ScenarioSpec) -> None:
    broken = run(tracked, [3.0, 5.5, 12.0, 0.5])
    assert broken.violation_time == 2.0 and broken.reached == 1
    assert not broken.completed and broken.current == -1
    assert "cruise" in (broken.violation or "") and "target" in (broken.violation or "")
    skipped = run(tracked, [0.5])
    assert skipped.reached == 0 and not skipped.completed
    never = run(tracked, [20.0])
    assert never.reached == -1 and never.violation_time == 0.0
    fast = run(tracked, [3.0, 5.5, 0.5, 40.0])
    assert fast.violation is not None and fast.violation.startswith("always")


# --------------------------------------------------------------------------- independence


@pytest.mark.parametrize("module", [monitor_module, semantics_module])
def test_monitor_imports_no_solver_or_shared_geometry(module: object) -> None:
    path = Path(str(getattr(module, "__file__", "")))
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    forbidden = ("tscenv.encoding", "tscenv.solve", "tscenv.geometry", "tscenv.scenario.state")
    assert not [n for n in names if n.startswith(forbidden)]
    assert all(
        n.startswith(("tscenv.spec", "tscenv.scenario", "tscenv.verify", "tscenv.errors"))
        for n in names
        if n.startswith("tscenv")
    )
