from __future__ import annotations

import itertools
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tscenv.export import MissingDependencyError
from tscenv.export.nurbs import NurbsCurve, evaluate, evaluate_de_boor
from tscenv.geometry.bezier import evaluate as bezier
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.state import actor_state

sg = pytest.importorskip("scenariogeneration")
xmlschema = pytest.importorskip("xmlschema")

from tscenv.export.openscenario import export_openscenario, sample_times  # noqa: E402

SCHEMAS = Path(sg.__file__).parent.parent / "schemas"
""" The XSD files that the scenariogeneration wheel installs beside its package """

TOLERANCE = 1e-9
""" Largest allowed distance between the written NURBS and the spline [m] """


@pytest.fixture(scope="session")
def osc_schema() -> Any:
    return xmlschema.XMLSchema(str(SCHEMAS / "OpenSCENARIO_1_2.xsd"))


@pytest.fixture(scope="session")
def odr_schema() -> Any:
    return xmlschema.XMLSchema(str(SCHEMAS / "opendrive_17_core.xsd"))


@pytest.fixture(scope="session")
def exported(
    scenarios: list[ConcreteScenario], tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    """Every bundled scenario written with both shapes: folder per shape."""
    out = {}
    for shape in ("nurbs", "polyline"):
        folder = tmp_path_factory.mktemp(shape)
        for sc in scenarios:
            export_openscenario(sc, folder, shape=shape, dt=0.1)  # type: ignore[arg-type]
        out[shape] = folder
    return out


def schema_errors(schema: Any, path: Path) -> list[str]:
    return [str(e)[:500] for e in schema.iter_errors(str(path))]


def read_nurbs(element: ET.Element) -> NurbsCurve:
    """The NURBS of a Trajectory element, read with the standard library only."""
    nurbs = element.find("Shape/Nurbs")
    assert nurbs is not None
    points, times, weights = [], [], []
    for cp in nurbs.findall("ControlPoint"):
        pos = cp.find("Position/WorldPosition")
        assert pos is not None
        points.append([float(pos.attrib["x"]), float(pos.attrib["y"])])
        times.append(float(cp.attrib["time"]))
        weights.append(float(cp.attrib["weight"]))
    knots = [float(k.attrib["value"]) for k in nurbs.findall("Knot")]
    # The schema does not check these: knot count = points + order, monotone knots and times.
    order = int(nurbs.attrib["order"])
    assert len(knots) == len(points) + order
    assert all(b >= a for a, b in itertools.pairwise(knots))
    assert all(b >= a for a, b in itertools.pairwise(times))
    return NurbsCurve(
        order=order,
        control_points=np.array(points),
        weights=np.array(weights),
        knots=np.array(knots),
        times=np.array(times),
    )


def trajectories(root: ET.Element) -> dict[str, ET.Element]:
    out = {}
    for group in root.iter("ManeuverGroup"):
        actor = group.find("Actors/EntityRef")
        trajectory = group.find(".//FollowTrajectoryAction/TrajectoryRef/Trajectory")
        if trajectory is None:
            trajectory = group.find(".//FollowTrajectoryAction/Trajectory")
        assert actor is not None and trajectory is not None
        out[actor.attrib["entityRef"]] = trajectory
    return out


def test_every_file_validates_against_the_schemas(
    exported: dict[str, Path], scenarios: list[ConcreteScenario], osc_schema: Any, odr_schema: Any
) -> None:
    checked = 0
    for folder in exported.values():
        for sc in scenarios:
            xosc, xodr = folder / f"{sc.id}.xosc", folder / f"{sc.id}.xodr"
            assert schema_errors(osc_schema, xosc) == []
            assert schema_errors(odr_schema, xodr) == []
            header = ET.parse(xosc).getroot().find("FileHeader")
            assert header is not None
            assert (header.attrib["revMajor"], header.attrib["revMinor"]) == ("1", "2")
            checked += 2
    assert checked == 4 * len(scenarios)


def test_written_nurbs_reproduce_the_spline(
    exported: dict[str, Path], scenarios: list[ConcreteScenario]
) -> None:
    worst = 0.0
    for sc in scenarios:
        root = ET.parse(exported["nurbs"] / f"{sc.id}.xosc").getroot()
        written = trajectories(root)
        moving = {name for name, traj in sc.actors.items() if not traj.static}
        assert set(written) == moving
        t = np.linspace(0.0, sc.duration, 200 * sc.n_slices + 1)
        for name in moving:
            traj = sc.actors[name]
            curve = read_nurbs(written[name])
            assert curve.order == sc.degree + 1
            assert curve.control_points.shape[0] == sc.n_slices * sc.degree + 1
            np.testing.assert_array_equal(curve.weights, 1.0)
            index = np.clip(np.floor(t / sc.slice_duration).astype(int), 0, sc.n_slices - 1)
            reference = np.array(
                [
                    bezier(traj.slices[i].points, tt / sc.slice_duration - i)
                    for i, tt in zip(index, t, strict=True)
                ]
            )
            for value in (evaluate(curve, t), evaluate_de_boor(curve, t)):
                worst = max(worst, float(np.abs(value - reference).max()))
    assert worst <= TOLERANCE
    print(f"written NURBS vs tscenv's Bezier evaluation: largest error {worst:.3g} m")


def test_polyline_holds_the_dense_states(
    exported: dict[str, Path], scenarios: list[ConcreteScenario]
) -> None:
    for sc in scenarios:
        root = ET.parse(exported["polyline"] / f"{sc.id}.xosc").getroot()
        for name, element in trajectories(root).items():
            vertices = element.findall("Shape/Polyline/Vertex")
            times = np.array([float(v.attrib["time"]) for v in vertices])
            assert times[0] == 0.0 and times[-1] == sc.duration
            assert np.all(np.diff(times) > 0)
            np.testing.assert_allclose(np.diff(times)[:-1], 0.1, atol=1e-9)
            state = actor_state(sc.actors[name], sc.slice_duration, times)
            pos = np.array(
                [
                    [float(p.attrib[k]) for k in ("x", "y", "h")]
                    for p in (v.find("Position/WorldPosition") for v in vertices)
                    if p is not None
                ]
            )
            np.testing.assert_array_equal(pos[:, 0], state.x)
            np.testing.assert_array_equal(pos[:, 1], state.y)
            np.testing.assert_allclose(np.cos(pos[:, 2]), np.cos(state.heading), atol=1e-12)
            np.testing.assert_allclose(np.sin(pos[:, 2]), np.sin(state.heading), atol=1e-12)
            assert np.all(np.abs(np.diff(pos[:, 2])) < math.pi)  # unwrapped


def test_entities_init_and_timing(
    exported: dict[str, Path], scenarios: list[ConcreteScenario]
) -> None:
    for sc in scenarios:
        root = ET.parse(exported["nurbs"] / f"{sc.id}.xosc").getroot()
        for name, traj in sc.actors.items():
            p = traj.params
            vehicle = root.find(f"Entities/ScenarioObject[@name='{name}']/Vehicle")
            assert vehicle is not None
            centre = vehicle.find("BoundingBox/Center")
            size = vehicle.find("BoundingBox/Dimensions")
            front = vehicle.find("Axles/FrontAxle")
            rear = vehicle.find("Axles/RearAxle")
            assert centre is not None and size is not None and front is not None
            assert rear is not None
            assert float(centre.attrib["x"]) == pytest.approx(
                (p.wheelbase + p.front_overhang - p.rear_overhang) / 2, abs=1e-12
            )
            assert float(size.attrib["length"]) == pytest.approx(p.length, abs=1e-12)
            assert float(size.attrib["width"]) == p.width
            assert float(front.attrib["positionX"]) == p.wheelbase
            assert float(rear.attrib["positionX"]) == 0.0
            assert float(front.attrib["maxSteering"]) == p.max_steering
            private = root.find(f"Storyboard/Init/Actions/Private[@entityRef='{name}']")
            assert private is not None
            pos = private.find(".//TeleportAction/Position/WorldPosition")
            speed = private.find(".//AbsoluteTargetSpeed")
            assert pos is not None and speed is not None
            start = actor_state(traj, sc.slice_duration, np.array([0.0]))
            assert float(pos.attrib["x"]) == start.x[0]
            assert float(pos.attrib["y"]) == start.y[0]
            assert float(pos.attrib["h"]) == start.heading[0]
            assert float(speed.attrib["value"]) == start.signed_speed[0]
        for action in root.iter("FollowTrajectoryAction"):
            mode = action.find("TrajectoryFollowingMode")
            timing = action.find("TimeReference/Timing")
            assert mode is not None and timing is not None
            assert mode.attrib["followingMode"] == "position"
            assert timing.attrib == {
                "domainAbsoluteRelative": "absolute",
                "scale": "1.0",
                "offset": "0.0",
            }


def test_straight_road_lanes(exported: dict[str, Path], scenarios: list[ConcreteScenario]) -> None:
    sc = next(s for s in scenarios if s.road["type"] == "straight")
    root = ET.parse(exported["nurbs"] / f"{sc.id}.xodr").getroot()
    roads = root.findall("road")
    assert len(roads) == 1
    geometry = roads[0].find("planView/geometry")
    assert geometry is not None
    w, lanes = sc.road["lane_width"], sc.road["lanes"]
    assert float(geometry.attrib["x"]) == sc.road["x_start"]
    assert float(geometry.attrib["y"]) == (lanes - 1) * w  # the road's left edge
    assert float(geometry.attrib["length"]) == sc.road["length"]
    right = roads[0].findall("lanes/laneSection/right/lane")
    assert [lane.attrib["type"] for lane in right] == ["driving"] * lanes
    assert all(float(lane.find("width").attrib["a"]) == w for lane in right)  # type: ignore[union-attr]
    assert roads[0].findall("lanes/laneSection/left/lane") == []


def test_crossing_and_parking_roads(
    exported: dict[str, Path], scenarios: list[ConcreteScenario]
) -> None:
    crossing = next(s for s in scenarios if s.road["type"] == "crossing")
    root = ET.parse(exported["nurbs"] / f"{crossing.id}.xodr").getroot()
    h = crossing.road["lanes"] * crossing.road["lane_width"]
    arms = [r for r in root.findall("road") if r.attrib["junction"] == "-1"]
    assert len(arms) == 4 and len(root.findall("junction")) == 1
    ends = []
    for road in arms:
        g = road.find("planView/geometry")
        assert g is not None
        x, y, hdg, length = (float(g.attrib[k]) for k in ("x", "y", "hdg", "length"))
        ends.append((round(x + length * math.cos(hdg), 6), round(y + length * math.sin(hdg), 6)))
    assert sorted(ends) == sorted([(-h, 0.0), (h, 0.0), (0.0, -h), (0.0, h)])
    parking = next(s for s in scenarios if s.road["type"] == "parking")
    root = ET.parse(exported["nurbs"] / f"{parking.id}.xodr").getroot()
    right = root.findall("road/lanes/laneSection/right/lane")
    assert [lane.attrib["type"] for lane in right][-1] == "parking"
    assert len(root.findall("road/objects/object[@type='parkingSpace']")) == parking.road["bays"]


def test_cubic_scenario_with_reversing(
    cubic: ConcreteScenario, tmp_path: Path, osc_schema: Any
) -> None:
    files = export_openscenario(cubic, tmp_path)
    assert schema_errors(osc_schema, files.xosc) == []
    curve = read_nurbs(trajectories(ET.parse(files.xosc).getroot())["ego"])
    assert curve.order == 4 and curve.control_points.shape[0] == 10
    t = np.linspace(0.0, cubic.duration, 601)
    state = actor_state(cubic.actors["ego"], cubic.slice_duration, t)
    assert np.abs(evaluate(curve, t) - state.position).max() < 1e-12


def test_sample_times_end_exactly() -> None:
    np.testing.assert_allclose(sample_times(1.0, 0.3), [0.0, 0.3, 0.6, 0.9, 1.0])
    assert sample_times(3.0, 0.1).shape == (31,)
    assert sample_times(3.0, 0.1)[-1] == 3.0


def test_missing_package_names_the_extra(
    cubic: ConcreteScenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "scenariogeneration.xodr", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'tscenv\[export\]'"):
        export_openscenario(cubic, tmp_path)


def test_importing_the_package_needs_no_optional_dependency() -> None:
    code = (
        "import sys, tscenv.export, tscenv.export.nurbs, tscenv.export.command, "
        "tscenv.export.openscenario, tscenv.export.commonroad, tscenv.cli; "
        "tscenv.cli.build_parser(); "
        "optional = ('scenariogeneration', 'commonroad'); "
        "bad = [m for m in sys.modules if m.split('.')[0] in optional]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
