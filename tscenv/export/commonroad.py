"""CommonRoad XML scenarios (commonroad-io 2024.3) of concrete scenarios.

Built with commonroad-io (``pip install 'tscenv[commonroad]'``). Coordinates are the scenario's
road frame unchanged (CommonRoad is right-handed, orientations counter-clockwise from x).
CommonRoad positions an obstacle by the centre of its shape, so every state is converted from
tscenv's rear-axle reference: centre = rear axle + (L + F - G) / 2 (cos h, sin h).

- Traffic: every moving actor other than the ego is a ``DynamicObstacle`` (type ``car``,
  ``Rectangle(G + L + F, W)``) whose initial state is its state at t = 0 and whose
  ``TrajectoryPrediction`` holds the states at time steps 1 .. K, K = floor(T / dt), where
  T = N D is the scenario's duration. A state has the centre ``position``, the body heading as
  ``orientation`` (unwrapped along the trajectory), the signed ``velocity`` (negative when
  reversing) and ``time_step``. A ``static`` actor is a ``StaticObstacle`` (``parkedVehicle``).
- Ego: the ``PlanningProblem`` 1, initial state from t = 0; goal region: the ego's state at
  step K, a rectangle of the body grown by ``GOAL_MARGIN`` on every side, orientation within
  ``GOAL_HEADING_TOLERANCE`` and time steps within the last ``GOAL_TIME_WINDOW``.
- Road: a lanelet network (``lanelet_network``). Numbers are written with full float precision
  (``DECIMAL_PRECISION``), so the file reads back to the same floats.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tscenv.export import ExportError, output_path, require, road_spec, sample_count
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario
from tscenv.scenario.io import atomic_path
from tscenv.scenario.state import ActorState, actor_state
from tscenv.spec.road import RoadSpec

FloatArray = NDArray[np.float64]

DECIMAL_PRECISION = 17
""" Digits after the point that commonroad-io's writer keeps: all of a float's ``repr`` """

GOAL_MARGIN = 1.0
""" Goal rectangle: the ego's body at its final state grown by this on every side [m] """

GOAL_HEADING_TOLERANCE = math.radians(15.0)
""" Goal orientation: the ego's final heading +- this [rad] """

GOAL_TIME_WINDOW = 1.0
""" Goal time: the last this many seconds of the scenario [s] """

LANELET_STEP = 5.0
""" Largest distance between consecutive vertices of a straight lanelet's polylines [m] """

ARC_STEP = math.radians(5.0)
""" Largest angle between consecutive vertices of a turning lanelet [rad] """

LANELET_ID_START = 100
""" First lanelet id; obstacles are numbered from ``OBSTACLE_ID_START`` """

OBSTACLE_ID_START = 1000
""" First obstacle id (CommonRoad ids are unique across lanelets and obstacles) """

PLANNING_PROBLEM_ID = 1
""" Id of the ego's planning problem """


@dataclass(frozen=True, slots=True, kw_only=True)
class SampledActor:
    """An actor's states at the CommonRoad time steps, as they are written."""

    name: str
    """ Actor name in the scenario """
    time_step: NDArray[np.int64]
    """ Time steps 0 .. K """
    center: FloatArray
    """ Centre of the body, shape (K + 1, 2) [m] """
    orientation: FloatArray
    """ Body heading, unwrapped [rad] """
    velocity: FloatArray
    """ Signed speed along the heading [m/s] """
    state: ActorState
    """ The full tscenv state at the same times (rear axle, curvature, ...) """


def sample_actor(
    name: str, traj: ActorTrajectory, slice_duration: float, dt: float
) -> SampledActor:
    """Return the actor's states at t = k dt, k = 0 .. floor(N D / dt) (module docstring)."""
    duration = len(traj.slices) * slice_duration
    steps = np.arange(time_steps(duration, dt) + 1, dtype=np.int64)
    times = np.minimum(steps * dt, duration)
    state = actor_state(traj, slice_duration, times)
    heading = np.unwrap(state.heading)
    offset = traj.params.center_offset
    center = np.stack([state.x + offset * np.cos(heading), state.y + offset * np.sin(heading)], 1)
    return SampledActor(
        name=name,
        time_step=steps,
        center=center,
        orientation=heading,
        velocity=state.signed_speed,
        state=state,
    )


def time_steps(duration: float, dt: float) -> int:
    """Return K = floor(duration / dt), tolerant of rounding (3 s / 0.1 s gives 30).

    Raises:
        ExportError: ``dt`` is invalid, longer than the scenario (no time step after 0), or
            gives more than ``MAX_EXPORT_SAMPLES`` states.
    """
    steps = sample_count(duration, dt) - 1
    if steps < 1:
        raise ExportError(
            f"dt {dt:g} s is longer than the scenario ({duration:g} s): a CommonRoad trajectory "
            "needs at least one time step after t = 0"
        )
    return steps


def export_commonroad(
    sc: ConcreteScenario, out_dir: str | Path, *, dt: float = 0.1, ego: str = "ego"
) -> Path:
    """Write ``<id>.xml`` for ``sc`` into ``out_dir`` (created if needed); return its path.

    The file is written under a temporary name and renamed when complete (an interrupted
    export leaves no partial file under its name), after every check and the whole build.

    Args:
        sc: The scenario.
        out_dir: Output folder.
        dt: Time step of the sampled trajectories [s].
        ego: The actor that becomes the planning problem.

    Raises:
        MissingDependencyError: commonroad-io is not installed.
        ExportError: ``dt`` is invalid (or gives too many states), the ego is missing or
            static, or the id is not a safe file name.
        FormatError: The scenario's road is malformed.
    """
    out = Path(out_dir)
    path = output_path(out, sc.id, ".xml")
    scenario, problems = build_commonroad(sc, dt=dt, ego=ego)
    writer_module = require("commonroad.common.file_writer", "commonroad")
    out.mkdir(parents=True, exist_ok=True)
    cr_scenario = require("commonroad.scenario.scenario", "commonroad")
    writer = writer_module.CommonRoadFileWriter(
        scenario,
        problems,
        author="tscenv",
        affiliation="tscenv",
        source=f"tscenv concrete scenario {sc.id}",
        tags={cr_scenario.Tag.SIMULATED},
        location=cr_scenario.Location(),
        decimal_precision=DECIMAL_PRECISION,
    )
    # Written under a temporary name and renamed when complete: no partial file under its name.
    with atomic_path(path) as tmp:
        writer.write_to_file(str(tmp), writer_module.OverwriteExistingFile.ALWAYS)
    return path


def build_commonroad(sc: ConcreteScenario, *, dt: float = 0.1, ego: str = "ego") -> tuple[Any, Any]:
    """Return ``(Scenario, PlanningProblemSet)`` of ``sc`` (module docstring).

    Raises:
        MissingDependencyError: commonroad-io is not installed.
        ExportError: ``dt`` is invalid, the ego is missing or static.
    """
    if ego not in sc.actors:
        raise ExportError(f"scenario {sc.id} has no actor {ego!r} for the planning problem")
    if sc.actors[ego].static:
        raise ExportError(f"the ego {ego!r} of scenario {sc.id} is static: nothing to plan")
    time_steps(sc.duration, dt)
    cr_scenario = require("commonroad.scenario.scenario", "commonroad")
    obstacle = require("commonroad.scenario.obstacle", "commonroad")
    state_module = require("commonroad.scenario.state", "commonroad")
    shape_module = require("commonroad.geometry.shape", "commonroad")
    prediction = require("commonroad.prediction.prediction", "commonroad")
    trajectory_module = require("commonroad.scenario.trajectory", "commonroad")
    planning = require("commonroad.planning.planning_problem", "commonroad")
    map_name = re.sub(r"[^A-Za-z0-9]", "", sc.abstract.title()) or "Tscenv"
    scenario = cr_scenario.Scenario(
        dt,
        scenario_id=cr_scenario.ScenarioID(
            country_id="ZAM", map_name=map_name, map_id=1, configuration_id=sc.index + 1
        ),
    )
    scenario.add_objects(lanelet_network(road_spec(sc.road)))
    next_id = OBSTACLE_ID_START
    for name, traj in sc.actors.items():
        if name == ego:
            continue
        sampled = sample_actor(name, traj, sc.slice_duration, dt)
        shape = shape_module.Rectangle(traj.params.length, traj.params.width)
        initial = _initial_state(state_module, sampled, 0)
        if traj.static:
            scenario.add_objects(
                obstacle.StaticObstacle(
                    next_id, obstacle.ObstacleType.PARKED_VEHICLE, shape, initial
                )
            )
        else:
            states = [
                state_module.CustomState(
                    position=sampled.center[k].copy(),
                    orientation=float(sampled.orientation[k]),
                    velocity=float(sampled.velocity[k]),
                    time_step=int(sampled.time_step[k]),
                )
                for k in range(1, len(sampled.time_step))
            ]
            predicted = prediction.TrajectoryPrediction(
                trajectory_module.Trajectory(1, states), shape
            )
            scenario.add_objects(
                obstacle.DynamicObstacle(
                    next_id, obstacle.ObstacleType.CAR, shape, initial, predicted
                )
            )
        next_id += 1
    problem = _planning_problem(sc.actors[ego], ego, sc.slice_duration, dt)
    return scenario, planning.PlanningProblemSet([problem])


def _initial_state(state_module: Any, sampled: SampledActor, k: int) -> Any:
    return state_module.InitialState(
        time_step=int(sampled.time_step[k]),
        position=sampled.center[k].copy(),
        orientation=float(sampled.orientation[k]),
        velocity=float(sampled.velocity[k]),
        acceleration=float(sampled.state.signed_acceleration[k]),
        yaw_rate=float(sampled.state.yaw_rate[k]),
        slip_angle=0.0,
    )


def _planning_problem(traj: ActorTrajectory, name: str, slice_duration: float, dt: float) -> Any:
    state_module = require("commonroad.scenario.state", "commonroad")
    shape_module = require("commonroad.geometry.shape", "commonroad")
    goal_module = require("commonroad.planning.goal", "commonroad")
    planning = require("commonroad.planning.planning_problem", "commonroad")
    util = require("commonroad.common.util", "commonroad")
    sampled = sample_actor(name, traj, slice_duration, dt)
    last = len(sampled.time_step) - 1
    heading = float(sampled.orientation[last])
    # AngleInterval needs its ends within (-2 pi, 2 pi): wrap the unwrapped heading first.
    heading = math.remainder(heading, 2.0 * math.pi)
    window = min(last, max(0, math.floor(GOAL_TIME_WINDOW / dt)))
    goal_state = state_module.CustomState(
        position=shape_module.Rectangle(
            traj.params.length + 2.0 * GOAL_MARGIN,
            traj.params.width + 2.0 * GOAL_MARGIN,
            center=sampled.center[last].copy(),
            orientation=heading,
        ),
        orientation=util.AngleInterval(
            heading - GOAL_HEADING_TOLERANCE, heading + GOAL_HEADING_TOLERANCE
        ),
        time_step=util.Interval(last - window, last),
    )
    return planning.PlanningProblem(
        PLANNING_PROBLEM_ID,
        _initial_state(state_module, sampled, 0),
        goal_module.GoalRegion([goal_state]),
    )


def lanelet_network(road: RoadSpec) -> Any:
    """Return the CommonRoad ``LaneletNetwork`` of ``road`` (docs/export.md, Roads).

    - ``straight``: one lanelet per lane over the road's length, left/right adjacency (same
      direction), dashed markings between lanes and solid outer ones.
    - ``parking``: the same, plus one ``parking`` lanelet per bay (the bay's box, along +x, each
      the successor of the previous bay; not adjacent to the driving lane).
    - ``crossing``: per arm, ``lanes`` incoming and ``lanes`` outgoing lanelets (right-hand
      traffic, the inner ones adjacent in opposite directions) that end where the rounded corners
      begin (half_width + corner_radius from the centre); inside, ``intersection`` lanelets for
      straight on (every lane), the right turn from the rightmost lane (an arc about the corner's
      centre whose inner border is the kerb of radius corner_radius) and the left turn from the
      leftmost lane (an arc about the opposite corner's centre), linked as successors.
    """
    lanelet_module = require("commonroad.scenario.lanelet", "commonroad")
    builder = _Lanelets(lanelet_module)
    if road.kind in ("straight", "parking"):
        _straight_lanelets(builder, road)
    else:
        _crossing_lanelets(builder, road)
    return builder.network()


def _straight_lanelets(builder: _Lanelets, road: RoadSpec) -> None:
    """The lanes of a straight or parking road, and the parking bays (:func:`lanelet_network`)."""
    w = road.lane_width
    x0, x1 = road.x_start, road.x_start + road.length
    ids = []
    for k in range(road.lanes):
        outer_left, outer_right = k == road.lanes - 1, k == 0
        ids.append(
            builder.straight(
                (x0, (k - 0.5) * w),
                (x1, (k - 0.5) * w),
                w,
                types={"mainCarriageWay"},
                left_solid=outer_left,
                right_solid=outer_right,
            )
        )
    for k in range(road.lanes - 1):
        builder.adjacent(ids[k], left=ids[k + 1])
    if road.kind == "parking":
        y = -w - road.bay_width / 2.0
        previous = None
        for j in range(road.bays):
            a = road.bays_start + j * road.bay_length
            bay = builder.straight(
                (a, y),
                (a + road.bay_length, y),
                road.bay_width,
                types={"parking"},
                left_solid=True,
                right_solid=True,
            )
            if previous is not None:
                builder.link(previous, bay)
            previous = bay


def _crossing_lanelets(builder: _Lanelets, road: RoadSpec) -> None:
    """The arms of a crossing and the lanelets inside it (:func:`lanelet_network`)."""
    w = road.lane_width
    h, r = road.half_width, road.corner_radius
    far = h + road.arm_length
    if road.arm_length <= r:
        raise ExportError(
            f"crossing arms of {road.arm_length} m are not longer than the corner radius {r} m"
        )
    edge = h + r
    incoming, outgoing = _crossing_arms(builder, road, edge, far)
    for k in range(4):
        rot = k * math.pi / 2.0
        through = []
        for j in range(road.lanes):
            y = -h + (j + 0.5) * w
            lane = builder.straight(
                _rotate((-edge, y), rot),
                _rotate((edge, y), rot),
                w,
                types={"intersection"},
                left_solid=False,
                right_solid=False,
            )
            builder.link(incoming[k][j], lane)
            builder.link(lane, outgoing[(k + 2) % 4][j])
            through.append(lane)
        for j in range(road.lanes - 1):
            builder.adjacent(through[j], left=through[j + 1])
        # Right turn about the corner (-edge, -edge): centre-line radius r + w / 2.
        right = builder.arc(
            _rotate((-edge, -edge), rot), r + w / 2.0, w, rot + math.pi / 2.0, rot, clockwise=True
        )
        builder.link(incoming[k][0], right)
        builder.link(right, outgoing[(k + 1) % 4][0])
        # Left turn about the corner (-edge, edge): centre-line radius edge + w / 2.
        left = builder.arc(
            _rotate((-edge, edge), rot),
            edge + w / 2.0,
            w,
            rot - math.pi / 2.0,
            rot,
            clockwise=False,
        )
        builder.link(incoming[k][-1], left)
        builder.link(left, outgoing[(k + 3) % 4][-1])


def _crossing_arms(
    builder: _Lanelets, road: RoadSpec, edge: float, far: float
) -> tuple[list[list[int]], list[list[int]]]:
    """Per arm, the incoming and the outgoing lanelets, from its end to the corners' start."""
    w, h = road.lane_width, road.half_width
    incoming: list[list[int]] = []
    outgoing: list[list[int]] = []
    # Arm k (west, south, east, north) is the west arm turned by k * 90 deg.
    for k in range(4):
        rot = k * math.pi / 2.0
        inc, out = [], []
        for j in range(road.lanes):
            inc.append(_arm_lane(builder, rot, w, j, (-far, -edge), -h + (j + 0.5) * w))
            out.append(_arm_lane(builder, rot, w, j, (-edge, -far), h - (j + 0.5) * w))
        for j in range(road.lanes - 1):
            builder.adjacent(inc[j], left=inc[j + 1])
            builder.adjacent(out[j], left=out[j + 1])
        builder.opposite(inc[-1], out[-1])
        incoming.append(inc)
        outgoing.append(out)
    return incoming, outgoing


def _arm_lane(
    builder: _Lanelets, rot: float, w: float, j: int, xs: tuple[float, float], y: float
) -> int:
    """Lane ``j`` of a crossing arm: the west arm's from x = xs[0] to xs[1] at y, turned by rot."""
    return builder.straight(
        _rotate((xs[0], y), rot),
        _rotate((xs[1], y), rot),
        w,
        types={"urban"},
        left_solid=False,
        right_solid=j == 0,
    )


class _Lanelets:
    """Collects lanelets with consecutive ids and their links, then builds the network."""

    def __init__(self, module: Any) -> None:
        self.module = module
        self.next_id = LANELET_ID_START
        self.lanelets: dict[int, dict[str, Any]] = {}

    def _add(
        self,
        center: FloatArray,
        normal: FloatArray,
        width: float,
        types: set[str],
        left_solid: bool,
        right_solid: bool,
    ) -> int:
        lanelet_id = self.next_id
        self.next_id += 1
        self.lanelets[lanelet_id] = {
            "left_vertices": center + normal * (width / 2.0),
            "center_vertices": center,
            "right_vertices": center - normal * (width / 2.0),
            "lanelet_id": lanelet_id,
            "predecessor": [],
            "successor": [],
            "line_marking_left_vertices": _marking(self.module, left_solid),
            "line_marking_right_vertices": _marking(self.module, right_solid),
            "lanelet_type": {self.module.LaneletType(t) for t in types},
        }
        return lanelet_id

    def straight(
        self,
        start: tuple[float, float],
        end: tuple[float, float],
        width: float,
        *,
        types: set[str],
        left_solid: bool,
        right_solid: bool,
    ) -> int:
        a, b = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
        length = float(np.hypot(*(b - a)))
        count = max(2, math.ceil(length / LANELET_STEP) + 1)
        s = np.linspace(0.0, 1.0, count)[:, None]
        center = a + s * (b - a)
        direction = (b - a) / length
        normal = np.array([-direction[1], direction[0]])
        return self._add(center, normal, width, types, left_solid, right_solid)

    def arc(
        self,
        centre: tuple[float, float],
        radius: float,
        width: float,
        start_angle: float,
        end_angle: float,
        *,
        clockwise: bool,
    ) -> int:
        sweep = abs(end_angle - start_angle)
        count = max(2, math.ceil(sweep / ARC_STEP) + 1)
        angles = np.linspace(start_angle, end_angle, count)
        radial = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        center = np.asarray(centre, dtype=np.float64) + radius * radial
        # Left of the direction of travel: outwards when turning clockwise, inwards otherwise.
        normal = radial if clockwise else -radial
        return self._add(center, normal, width, {"intersection"}, False, False)

    def link(self, before: int, after: int) -> None:
        self.lanelets[before]["successor"].append(after)
        self.lanelets[after]["predecessor"].append(before)

    def adjacent(self, lanelet: int, *, left: int) -> None:
        self.lanelets[lanelet].update(adjacent_left=left, adjacent_left_same_direction=True)
        self.lanelets[left].update(adjacent_right=lanelet, adjacent_right_same_direction=True)

    def opposite(self, a: int, b: int) -> None:
        self.lanelets[a].update(adjacent_left=b, adjacent_left_same_direction=False)
        self.lanelets[b].update(adjacent_left=a, adjacent_left_same_direction=False)

    def network(self) -> Any:
        net = self.module.LaneletNetwork()
        for data in self.lanelets.values():
            net.add_lanelet(self.module.Lanelet(**data))
        return net


def _marking(module: Any, solid: bool) -> Any:
    return module.LineMarking.SOLID if solid else module.LineMarking.DASHED


def _rotate(point: tuple[float, float], angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    x, y = point
    return (c * x - s * y, s * x + c * y)


__all__ = [
    "DECIMAL_PRECISION",
    "SampledActor",
    "build_commonroad",
    "export_commonroad",
    "lanelet_network",
    "sample_actor",
    "time_steps",
]
