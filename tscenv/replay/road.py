"""highway-env road networks built from a concrete scenario's road, in the scenario's coordinates.

Every lane is placed where the RoadSpec's regions put it, mirrored into highway-env's frame
(``tscenv.replay.frame``: y_hw = -y). Within one road edge the lanes are indexed as highway-env
expects, 0 the leftmost lane in the direction of travel, so that ``LANE_LEFT`` moves left.

- ``straight``: one edge ``a -> b`` with one StraightLane per lane, outer lines continuous, the
  lines between lanes striped.
- ``crossing``: per arm (``west``, ``south``, ``east``, ``north``) an incoming edge
  ``o_<arm> -> ir_<arm>`` and an outgoing edge ``il_<arm> -> o_<arm>``, both ending at distance
  half_width + corner_radius from the centre, where the rounded corners begin. Inside, an edge
  ``ir_<a> -> il_<b>`` per movement: straight on (StraightLane), right turn from the rightmost lane
  (a CircularLane about the corner's centre whose inner border is the rounded kerb of radius
  corner_radius) and left turn from the leftmost lane (a wider arc, no markings). A vehicle routed
  with ``plan_route_to("o_north")`` from the west arm turns left.
- ``parking``: the driving lanes as for ``straight``; the strip of bays on the right is an edge
  ``row_a -> row_b`` of the bays' depth with a continuous kerb, and the bay boundaries are drawn
  by thin cross lanes ``bay<j>_a -> bay<j>_b`` (marks only: nothing drives on them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, LineType, StraightLane
from highway_env.road.road import Road, RoadNetwork

from tscenv.errors import FormatError
from tscenv.replay.frame import to_hw
from tscenv.spec.road import RoadSpec

SPEED_LIMIT = 40.0
""" Speed limit written on every lane; highway-env's controllers do not use it [m/s] """

MARK_WIDTH = 0.12
""" Width of the thin lanes that draw the bay boundaries of a parking row [m] """

ARMS: Mapping[str, tuple[float, float]] = {
    "west": (-1.0, 0.0),
    "south": (0.0, -1.0),
    "east": (1.0, 0.0),
    "north": (0.0, 1.0),
}
""" Unit vector from the crossing's centre along each arm, scenario frame """

_N, _S, _C = LineType.NONE, LineType.STRIPED, LineType.CONTINUOUS


def road_spec_from_dict(data: Mapping[str, Any]) -> RoadSpec:
    """Return the RoadSpec recorded in a concrete scenario's ``road`` field.

    Raises:
        FormatError: A field is missing or has the wrong type.
    """
    return RoadSpec.from_json_dict(data)


def build_network(road: RoadSpec) -> RoadNetwork:
    """Return the highway-env lane graph of ``road`` (see the module doc for its edges)."""
    net = RoadNetwork()
    if road.kind == "crossing":
        _add_crossing(net, road)
    else:
        _add_parallel_lanes(net, road)
        if road.kind == "parking":
            _add_parking_row(net, road)
    return net


def build_road(
    road: RoadSpec, np_random: np.random.Generator, *, record_history: bool = False
) -> Road:
    """Return a highway-env Road on the network of ``road``, with no vehicles yet."""
    return Road(network=build_network(road), np_random=np_random, record_history=record_history)


def _straight(
    start: tuple[float, float],
    end: tuple[float, float],
    width: float,
    line_types: tuple[int, int],
) -> StraightLane:
    """A StraightLane between two scenario-frame points."""
    return StraightLane(
        to_hw(*start), to_hw(*end), width=width, line_types=line_types, speed_limit=SPEED_LIMIT
    )


def _arc(
    centre: tuple[float, float],
    radius: float,
    start_angle: float,
    turn: float,
    width: float,
    line_types: tuple[int, int],
) -> CircularLane:
    """A CircularLane from scenario angle ``start_angle`` turning by ``turn`` (> 0: left) [rad]."""
    return CircularLane(
        to_hw(*centre),
        radius,
        -start_angle,
        -(start_angle + turn),
        clockwise=turn < 0,
        width=width,
        line_types=line_types,
        speed_limit=SPEED_LIMIT,
    )


def _add_parallel_lanes(net: RoadNetwork, road: RoadSpec) -> None:
    """Lanes of a straight or parking road: lane k (0 = rightmost) spans y in [(k-1)w, kw]."""
    w, n = road.lane_width, road.lanes
    x0, x1 = road.x_start, road.x_start + road.length
    for j in range(n):  # highway-env index: 0 is the leftmost lane
        k = n - 1 - j
        y = (k - 0.5) * w
        left = _C if j == 0 else _S
        right = _C if j == n - 1 and road.kind == "straight" else _N
        if j == n - 1 and road.kind == "parking":
            right = _S
        net.add_lane("a", "b", _straight((x0, y), (x1, y), w, (left, right)))


def _add_parking_row(net: RoadNetwork, road: RoadSpec) -> None:
    """The strip of bays to the right of the driving lanes, and the bays' boundary marks."""
    w, depth = road.lane_width, road.bay_width
    x0, x1 = road.x_start, road.x_start + road.length
    y = -w - depth / 2.0
    net.add_lane("row_a", "row_b", _straight((x0, y), (x1, y), depth, (_N, _C)))
    for j in range(road.bays + 1):
        x = road.bays_start + j * road.bay_length
        net.add_lane(
            f"bay{j}_a",
            f"bay{j}_b",
            _straight((x, -w), (x, -w - depth), MARK_WIDTH, (_C, _N)),
        )


def _rotate_right(u: tuple[float, float]) -> tuple[float, float]:
    """The unit vector 90 deg clockwise of ``u`` (the right-hand side of a heading u)."""
    return (u[1], -u[0])


def _add_crossing(net: RoadNetwork, road: RoadSpec) -> None:
    """Arms, straight movements and turns of a crossing centred at the origin."""
    w, n, h, r = road.lane_width, road.lanes, road.half_width, road.corner_radius
    inner, far = h + r, h + road.arm_length
    if inner >= far:
        raise FormatError(
            f"crossing arms of {road.arm_length} m end inside the rounded corners ({r} m)"
        )
    names = list(ARMS)
    for index, arm in enumerate(names):
        u = ARMS[arm]
        travel_in = (-u[0], -u[1])
        right_in, right_out = _rotate_right(travel_in), _rotate_right(u)
        for j in range(n):  # 0 is the leftmost lane, next to the centre line
            k = n - 1 - j
            off = h - (k + 0.5) * w  # distance of the lane centre from the centre line
            a = (u[0] * far + right_in[0] * off, u[1] * far + right_in[1] * off)
            b = (u[0] * inner + right_in[0] * off, u[1] * inner + right_in[1] * off)
            lines_in = (_C if j == 0 else _S, _C if j == n - 1 else _N)
            net.add_lane(f"o_{arm}", f"ir_{arm}", _straight(a, b, w, lines_in))
            c = (u[0] * inner + right_out[0] * off, u[1] * inner + right_out[1] * off)
            d = (u[0] * far + right_out[0] * off, u[1] * far + right_out[1] * off)
            lines_out = (_N if j == 0 else _S, _C if j == n - 1 else _N)
            net.add_lane(f"il_{arm}", f"o_{arm}", _straight(c, d, w, lines_out))
            opposite = names[(index + 2) % 4]
            e = (-u[0] * inner + right_in[0] * off, -u[1] * inner + right_in[1] * off)
            net.add_lane(f"ir_{arm}", f"il_{opposite}", _straight(b, e, w, (_N, _N)))
        right_arm, left_arm = names[(index + 1) % 4], names[(index - 1) % 4]
        _add_turn(net, road, arm, right_arm, right=True)
        _add_turn(net, road, arm, left_arm, right=False)


def _add_turn(net: RoadNetwork, road: RoadSpec, arm: str, to: str, *, right: bool) -> None:
    """One turning lane from ``arm`` into ``to``: rightmost lane turning right, leftmost left."""
    w, h, r = road.lane_width, road.half_width, road.corner_radius
    u, v = ARMS[arm], ARMS[to]
    inner = h + r
    centre = ((u[0] + v[0]) * inner, (u[1] + v[1]) * inner)
    travel_in = (-u[0], -u[1])
    right_in = _rotate_right(travel_in)
    off = h - 0.5 * w if right else 0.5 * w
    start = (u[0] * inner + right_in[0] * off, u[1] * inner + right_in[1] * off)
    radius = math.hypot(start[0] - centre[0], start[1] - centre[1])
    angle = math.atan2(start[1] - centre[1], start[0] - centre[0])
    lines = (_N, _C) if right else (_N, _N)
    turn = -math.pi / 2.0 if right else math.pi / 2.0
    net.add_lane(f"ir_{arm}", f"il_{to}", _arc(centre, radius, angle, turn, w, lines))


def arm_of(road: RoadSpec, x: float, y: float) -> str | None:
    """Return the crossing arm whose box holds the scenario point (x, y), None inside the box."""
    regions = road.regions()
    for arm in ARMS:
        box = regions[arm]
        if box.xlo <= x <= box.xhi and box.ylo <= y <= box.yhi:
            return arm
    return None


def lane_centres(net: RoadNetwork, samples: int = 11) -> dict[tuple[str, str, int], np.ndarray]:
    """Return sampled centre points of every lane, in the scenario frame, by lane index."""
    out: dict[tuple[str, str, int], np.ndarray] = {}
    for _from, targets in net.graph.items():
        for _to, lanes in targets.items():
            for _id, lane in enumerate(lanes):
                points = _sample_lane(lane, samples)
                out[(_from, _to, _id)] = points
    return out


def _sample_lane(lane: AbstractLane, samples: int) -> np.ndarray:
    s = np.linspace(0.0, float(lane.length), samples)
    points = np.array([lane.position(float(si), 0.0) for si in s], dtype=np.float64)
    points[:, 1] *= -1.0
    return points


__all__ = [
    "ARMS",
    "arm_of",
    "build_network",
    "build_road",
    "lane_centres",
    "road_spec_from_dict",
]
