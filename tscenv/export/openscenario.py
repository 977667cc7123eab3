"""OpenSCENARIO 1.2 (``.xosc``) and OpenDRIVE 1.7 (``.xodr``) files of a concrete scenario.

Built with scenariogeneration (``pip install 'tscenv[export]'``). Coordinates are the scenario's
road frame unchanged: OpenDRIVE and OpenSCENARIO are right-handed with x along the road, y to the
left and headings counter-clockwise from x, as tscenv is. Each actor is a ``Vehicle`` whose
reference point is the centre of its rear axle (the OpenSCENARIO convention, and tscenv's): the
bounding box centre lies (L + F - G) / 2 ahead of it, the front axle at the wheelbase L.

The storyboard's Init teleports every actor to its state at t = 0 (``WorldPosition`` x, y, h) and
sets its signed speed; one event per moving actor starts at simulation time 0 a
``FollowTrajectoryAction`` (following mode ``position``, timing domain ``absolute``, scale 1,
offset 0) on the actor's rear-axle trajectory, written as

- ``nurbs`` (default): the exact NURBS of the Bezier spline (``tscenv.export.nurbs``): order
  n + 1, unit weights, knots in seconds, control point times (i n + k) D / n, so the position at
  simulation time t is the spline's position at t. A control point's ``h`` is the body heading at
  the point's time (exact at slice ends; at an inner control point it is only a hint, as the
  point does not lie on the curve).
- ``polyline``: a ``Polyline`` of the dense states at times 0, dt, 2 dt, ..., and the end time
  (position, body heading, time), for simulators without NURBS support.

Headings are unwrapped along the trajectory so that no vertex jumps by 2 pi. The storyboard stops
at the scenario's end time.
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from tscenv.export import ExportError, output_path, require, road_spec, sample_count
from tscenv.export.nurbs import NurbsCurve, actor_nurbs
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario
from tscenv.scenario.io import atomic_path
from tscenv.scenario.state import actor_state
from tscenv.spec.road import RoadSpec

if TYPE_CHECKING:
    from tscenv.spec.vehicle import VehicleParams

Shape = Literal["nurbs", "polyline"]

OSC_MINOR_VERSION = 2
""" OpenSCENARIO version written: 1.2 """

ODR_MINOR_VERSION = 7
""" OpenDRIVE version written: 1.7 """

VEHICLE_HEIGHT = 1.5
""" Height of every exported body; tscenv vehicles are flat [m] """

WHEEL_DIAMETER = 0.65
""" Wheel diameter of every exported axle [m] """

JUNCTION_ID = 100
""" OpenDRIVE id of the crossing's junction; its connecting roads are numbered from it """

CREATION_DATE = datetime.datetime(2024, 1, 1)
""" FileHeader date written, fixed so that one scenario always gives the same bytes """


@dataclass(frozen=True, slots=True)
class OpenScenarioFiles:
    """The files written for one scenario."""

    xosc: Path
    """ The OpenSCENARIO file """
    xodr: Path
    """ The OpenDRIVE file it references (same folder) """


def export_openscenario(
    sc: ConcreteScenario, out_dir: str | Path, *, shape: Shape = "nurbs", dt: float = 0.1
) -> OpenScenarioFiles:
    """Write ``<id>.xosc`` and ``<id>.xodr`` for ``sc`` into ``out_dir`` (created if needed).

    Each file is written under a temporary name in ``out_dir`` and renamed when complete, so an
    interrupted export leaves no partial file under a final name. Everything is checked (the
    id is a safe file name, the polyline's sample count within ``MAX_EXPORT_SAMPLES``) and
    built before the first byte is written.

    Args:
        sc: The scenario.
        out_dir: Output folder.
        shape: Trajectory shape, ``nurbs`` (exact) or ``polyline`` (sampled every ``dt``).
        dt: Sampling step of ``polyline`` [s].

    Raises:
        MissingDependencyError: scenariogeneration is not installed.
        ExportError: An argument is invalid, the id is not a safe file name, or the polyline
            would have too many samples.
        FormatError: The scenario's road is malformed.
    """
    if shape not in ("nurbs", "polyline"):
        raise ExportError(f"unknown trajectory shape {shape!r}; allowed: nurbs, polyline")
    if not (math.isfinite(dt) and dt > 0):
        raise ExportError(f"dt must be a positive number of seconds, got {dt!r}")
    if shape == "polyline":
        sample_count(sc.duration, dt)  # within MAX_EXPORT_SAMPLES, before any work
    road = road_spec(sc.road)
    out = Path(out_dir)
    files = OpenScenarioFiles(
        xosc=output_path(out, sc.id, ".xosc"), xodr=output_path(out, sc.id, ".xodr")
    )
    odr = build_opendrive(road, sc.id)
    osc = build_scenario(sc, files.xodr.name, shape=shape, dt=dt)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(files.xodr) as tmp:
        odr.write_xml(str(tmp))
    with atomic_path(files.xosc) as tmp:
        osc.write_xml(str(tmp))
    return files


def build_scenario(sc: ConcreteScenario, road_file: str, *, shape: Shape, dt: float) -> Any:
    """Return the ``xosc.Scenario`` of ``sc``; ``road_file`` is the .xodr path it references."""
    xosc = require("scenariogeneration.xosc", "export")
    entities = xosc.Entities()
    init = xosc.Init()
    story = xosc.Story(f"{sc.id}_story")
    act = xosc.Act(f"{sc.id}_act", _time_trigger(xosc, "act_start", 0.0))
    for name, traj in sc.actors.items():
        entities.add_scenario_object(name, _vehicle(xosc, name, traj.params))
        start = actor_state(traj, sc.slice_duration, np.array([0.0]))
        position = xosc.WorldPosition(
            x=float(start.x[0]), y=float(start.y[0]), z=0.0, h=float(start.heading[0])
        )
        init.add_init_action(name, xosc.TeleportAction(position))
        step = xosc.TransitionDynamics(xosc.DynamicsShapes.step, xosc.DynamicsDimension.time, 0.0)
        init.add_init_action(name, xosc.AbsoluteSpeedAction(float(start.signed_speed[0]), step))
        if traj.static:
            continue
        trajectory = xosc.Trajectory(f"{name}_trajectory", False)
        if shape == "nurbs":
            trajectory.add_shape(nurbs_shape(xosc, traj, sc.slice_duration))
        else:
            trajectory.add_shape(polyline_shape(xosc, traj, sc.slice_duration, dt))
        follow = xosc.FollowTrajectoryAction(
            trajectory, xosc.FollowingMode.position, xosc.ReferenceContext.absolute, 1.0, 0.0
        )
        event = xosc.Event(f"{name}_follow", xosc.Priority.override)
        event.add_action(f"{name}_follow_trajectory", follow)
        event.add_trigger(_time_trigger(xosc, f"{name}_start", 0.0))
        maneuver = xosc.Maneuver(f"{name}_maneuver")
        maneuver.add_event(event)
        group = xosc.ManeuverGroup(f"{name}_group")
        group.add_actor(name)
        group.add_maneuver(maneuver)
        act.add_maneuver_group(group)
    story.add_act(act)
    stop = xosc.ValueTrigger(
        "scenario_end",
        0.0,
        xosc.ConditionEdge.none,
        xosc.SimulationTimeCondition(float(sc.duration), xosc.Rule.greaterOrEqual),
        "stop",
    )
    board = xosc.StoryBoard(init, stop)
    if act.maneuvergroup:
        board.add_story(story)
    return xosc.Scenario(
        sc.id,
        "tscenv",
        xosc.ParameterDeclarations(),
        entities,
        board,
        xosc.RoadNetwork(roadfile=road_file),
        xosc.Catalog(),
        osc_minor_version=OSC_MINOR_VERSION,
        creation_date=CREATION_DATE,
    )


def nurbs_shape(xosc: Any, traj: ActorTrajectory, slice_duration: float) -> Any:
    """Return the ``xosc.Nurbs`` that equals the actor's spline exactly (module docstring)."""
    curve = actor_nurbs(traj, slice_duration)
    heading = _headings(traj, slice_duration, curve.times)
    nurbs = xosc.Nurbs(curve.order)
    for point, time, weight, h in zip(
        curve.control_points, curve.times, curve.weights, heading, strict=True
    ):
        position = xosc.WorldPosition(x=float(point[0]), y=float(point[1]), z=0.0, h=float(h))
        nurbs.add_control_point(xosc.ControlPoint(position, float(time), float(weight)))
    nurbs.add_knots([float(k) for k in curve.knots])
    return nurbs


def polyline_shape(xosc: Any, traj: ActorTrajectory, slice_duration: float, dt: float) -> Any:
    """Return a ``xosc.Polyline`` of the actor's states every ``dt`` and at the end time."""
    times = sample_times(len(traj.slices) * slice_duration, dt)
    state = actor_state(traj, slice_duration, times)
    heading = np.unwrap(state.heading)
    positions = [
        xosc.WorldPosition(x=float(x), y=float(y), z=0.0, h=float(h))
        for x, y, h in zip(state.x, state.y, heading, strict=True)
    ]
    return xosc.Polyline([float(t) for t in times], positions)


def sample_times(duration: float, dt: float) -> NDArray[np.float64]:
    """Return 0, dt, 2 dt, ... up to ``duration``, with ``duration`` itself as the last time [s].

    A last step shorter than dt / 1000 is dropped, so that rounding does not add a near-duplicate.

    Raises:
        ExportError: ``dt`` is invalid or gives more than ``MAX_EXPORT_SAMPLES`` times.
    """
    count = sample_count(duration, dt) - 1
    times = np.arange(count + 1) * dt
    times = times[times < duration - min(dt, duration) * 1e-3]  # t = 0 always stays
    return np.append(times, duration)


def build_opendrive(road: RoadSpec, name: str) -> Any:
    """Return the ``xodr.OpenDrive`` road network of ``road`` (docs/export.md, Roads).

    - ``straight``: one road, reference line on the road's left edge y = (lanes - 1) w from
      x_start to x_start + length, ``lanes`` right (driving) lanes of width w; right lane -j is
      tscenv lane ``lanes - j``.
    - ``parking``: the same, plus an outer right lane of type ``parking`` and the bays' depth
      along the whole road (the drivable strip of tscenv's parking road), and a ``parkingSpace``
      object per bay.
    - ``crossing``: four arm roads of arm_length from the crossing box's edge outwards, ``lanes``
      lanes each way (right lanes lead into the crossing), joined by a junction whose connecting
      roads scenariogeneration builds (straight on, and clothoid turns between the arms' ends;
      they do not reproduce the corner radius exactly).
    """
    xodr = require("scenariogeneration.xodr", "export")
    odr = xodr.OpenDrive(name, revMinor=str(ODR_MINOR_VERSION))
    if road.kind in ("straight", "parking"):
        odr.add_road(_straight_road(xodr, road))
    else:
        _add_crossing(xodr, odr, road)
    odr.adjust_roads_and_lanes()
    return odr


def _straight_road(xodr: Any, road: RoadSpec) -> Any:
    """The one road of a ``straight`` or ``parking`` road: its lanes, and a parking lane's bays."""
    w = road.lane_width
    planview = xodr.PlanView(road.x_start, (road.lanes - 1) * w, 0.0)
    planview.add_geometry(xodr.Line(road.length))
    center = xodr.Lane()
    center.add_roadmark(xodr.RoadMark(xodr.RoadMarkType.solid))
    section = xodr.LaneSection(0, center)
    for j in range(road.lanes):
        lane = xodr.Lane(a=w)
        last = j == road.lanes - 1
        mark = xodr.RoadMarkType.solid if last else xodr.RoadMarkType.broken
        lane.add_roadmark(xodr.RoadMark(mark))
        section.add_right_lane(lane)
    if road.kind == "parking":
        section.add_right_lane(xodr.Lane(lane_type=xodr.LaneType.parking, a=road.bay_width))
    lanes = xodr.Lanes()
    lanes.add_lanesection(section)
    main = xodr.Road(1, planview, lanes)
    if road.kind == "parking":
        _add_bays(xodr, main, road)
    return main


def _add_bays(xodr: Any, main: Any, road: RoadSpec) -> None:
    """A ``parkingSpace`` object per bay, centred in the parking lane."""
    t = -(road.lanes * road.lane_width + road.bay_width / 2.0)
    for j in range(road.bays):
        s = road.bays_start - road.x_start + (j + 0.5) * road.bay_length
        main.add_object(
            xodr.Object(
                s,
                t,
                Type=xodr.ObjectType.parkingSpace,
                name=f"bay{j}",
                length=road.bay_length,
                width=road.bay_width,
            )
        )


def _add_crossing(xodr: Any, odr: Any, road: RoadSpec) -> None:
    """Add a crossing's four arm roads to ``odr`` and the junction that joins them."""
    h, arm = road.half_width, road.arm_length
    junction = xodr.CommonJunctionCreator(JUNCTION_ID, "crossing", startnum=JUNCTION_ID)
    # (end x, end y, heading into the crossing) of the west, east, south and north arms.
    ends = [(-h, 0.0, 0.0), (h, 0.0, math.pi), (0.0, -h, math.pi / 2), (0.0, h, -math.pi / 2)]
    for k, (x, y, heading) in enumerate(ends):
        arm_road = xodr.create_road(
            xodr.Line(arm),
            id=k + 1,
            left_lanes=road.lanes,
            right_lanes=road.lanes,
            lane_width=road.lane_width,
        )
        if k == 0:
            arm_road.planview.set_start_point(-h - arm, 0.0, 0.0)
        odr.add_road(arm_road)
        junction.add_incoming_road_cartesian_geometry(arm_road, x, y, heading, "successor")
    for a, b in ((1, 2), (3, 4), (1, 3), (1, 4), (2, 3), (2, 4)):
        junction.add_connection(a, b)
    odr.add_junction_creator(junction)


def _headings(
    traj: ActorTrajectory, slice_duration: float, times: NDArray[np.float64]
) -> NDArray[np.float64]:
    return np.asarray(np.unwrap(actor_state(traj, slice_duration, times).heading))


def _vehicle(xosc: Any, name: str, params: VehicleParams) -> Any:
    box = xosc.BoundingBox(
        params.width,
        params.length,
        VEHICLE_HEIGHT,
        params.center_offset,
        0.0,
        VEHICLE_HEIGHT / 2.0,
    )
    front = xosc.Axle(
        params.max_steering, WHEEL_DIAMETER, params.width, params.wheelbase, WHEEL_DIAMETER / 2.0
    )
    rear = xosc.Axle(0.0, WHEEL_DIAMETER, params.width, 0.0, WHEEL_DIAMETER / 2.0)
    vehicle = xosc.Vehicle(
        name,
        xosc.VehicleCategory.car,
        box,
        front,
        rear,
        params.v_max,
        params.a_max,
        -params.a_min,
    )
    vehicle.add_property("tscenv_reference_point", "rear_axle_centre")
    return vehicle


def _time_trigger(xosc: Any, name: str, time: float) -> Any:
    return xosc.ValueTrigger(
        name,
        0.0,
        xosc.ConditionEdge.none,
        xosc.SimulationTimeCondition(time, xosc.Rule.greaterOrEqual),
    )


__all__ = [
    "OSC_MINOR_VERSION",
    "NurbsCurve",
    "OpenScenarioFiles",
    "build_opendrive",
    "build_scenario",
    "export_openscenario",
    "nurbs_shape",
    "polyline_shape",
    "sample_times",
]
