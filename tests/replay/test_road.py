from __future__ import annotations

import math

import numpy as np
import pytest

from tscenv.data import bundled_scenario
from tscenv.replay.road import ARMS, build_network, lane_centres, road_spec_from_dict
from tscenv.spec.loader import load_scenario
from tscenv.spec.road import Box, RoadSpec


def inside(points: np.ndarray, box: Box, tol: float = 1e-9) -> bool:
    x, y = points[:, 0], points[:, 1]
    return bool(
        np.all(
            (x >= box.xlo - tol)
            & (x <= box.xhi + tol)
            & (y >= box.ylo - tol)
            & (y <= box.yhi + tol)
        )
    )


def centre_of(box: Box) -> float:
    return (box.ylo + box.yhi) / 2.0


@pytest.mark.parametrize("lanes", [1, 2, 3])
def test_straight_lanes_lie_in_their_regions(lanes: int) -> None:
    road = RoadSpec(kind="straight", lanes=lanes, lane_width=3.5, length=300.0, x_start=-50.0)
    centres = lane_centres(build_network(road))
    regions = road.regions()
    assert len(centres) == lanes
    for j in range(lanes):  # highway-env index 0 is the leftmost lane
        points = centres[("a", "b", j)]
        box = regions[str(lanes - 1 - j)]
        assert inside(points, box)
        np.testing.assert_allclose(points[:, 1], centre_of(box))
        assert points[0, 0] == pytest.approx(-50.0) and points[-1, 0] == pytest.approx(250.0)


def test_road_dict_round_trip() -> None:
    spec = load_scenario(bundled_scenario("parking"))
    assert road_spec_from_dict(spec.road.to_json_dict()) == spec.road


@pytest.mark.parametrize("lanes", [1, 2])
def test_crossing_arms_and_turns(lanes: int) -> None:
    road = RoadSpec(
        kind="crossing", lanes=lanes, lane_width=3.0, corner_radius=6.0, arm_length=60.0
    )
    net = build_network(road)
    centres = lane_centres(net)
    regions = road.regions()
    h, r = road.half_width, road.corner_radius
    for arm in ARMS:
        for j in range(lanes):
            assert inside(centres[(f"o_{arm}", f"ir_{arm}", j)], regions[f"{arm}_in"])
            assert inside(centres[(f"il_{arm}", f"o_{arm}", j)], regions[f"{arm}_out"])
    # West -> south (right) and west -> north (left) end in the outgoing lanes of those arms.
    right = centres[("ir_west", "il_south", 0)]
    left = centres[("ir_west", "il_north", 0)]
    assert inside(right[-1:], regions["south_out"]) and inside(left[-1:], regions["north_out"])
    # The right turn's inner border is the rounded kerb: radius r about the fillet centre.
    lane = net.get_lane(("ir_west", "il_south", 0))
    assert lane.radius - lane.width / 2 == pytest.approx(r)
    np.testing.assert_allclose(lane.center, [-(h + r), h + r])  # highway-env frame: y mirrored
    # Every turn point stays on the drivable area (inside the outer box, outside every corner disc).
    for key, points in centres.items():
        assert np.all(np.abs(points) <= h + road.arm_length + 1e-9), key
        for fillet in road.fillets():
            d = np.hypot(points[:, 0] - fillet.cx, points[:, 1] - fillet.cy)
            assert np.all(d >= fillet.radius - 1e-9), key


def test_route_through_the_crossing() -> None:
    road = RoadSpec(kind="crossing", lanes=1, lane_width=3.0, corner_radius=6.0, arm_length=60.0)
    net = build_network(road)
    assert net.shortest_path("ir_west", "o_north") == ["ir_west", "il_north", "o_north"]
    assert net.shortest_path("ir_west", "o_south") == ["ir_west", "il_south", "o_south"]
    lane = net.get_lane(("ir_west", "il_north", 0))
    heading = lane.heading_at(lane.length)
    assert math.isclose(-heading, math.pi / 2, abs_tol=1e-9)  # ends heading north


def test_parking_row_and_bays() -> None:
    road = load_scenario(bundled_scenario("parking")).road
    centres = lane_centres(build_network(road))
    row = road.regions()["parking_row"]
    strip = Box(road.x_start, road.x_start + road.length, row.ylo, row.yhi)
    assert inside(centres[("row_a", "row_b", 0)], strip)
    for j in range(road.bays + 1):
        marks = centres[(f"bay{j}_a", f"bay{j}_b", 0)]
        np.testing.assert_allclose(marks[:, 0], road.bays_start + j * road.bay_length)
        np.testing.assert_allclose(marks[[0, -1], 1], [row.yhi, row.ylo])
