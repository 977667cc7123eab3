from __future__ import annotations

import math

import numpy as np
import pytest

from tscenv.replay.frame import pose_from_hw, pose_to_hw
from tscenv.replay.road import build_road, road_spec_from_dict
from tscenv.replay.vehicle import TrajectoryVehicle
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.vehicle import VehicleParams

NAMES = ("overtake", "left_turn", "right_turn", "parking")

# Measured maxima over the cached demos are below 0.1 cm and 0.02 deg (docs/replay.md); the bounds
# are the targets, well below the paper's CARLA figures (Table 3).
LATERAL, LONGITUDINAL, HEADING_DEG, BOUNDS = 0.01, 0.02, 0.2, 0.03


def test_pose_conversion_round_trip() -> None:
    params = VehicleParams()
    position, heading = pose_to_hw(1.0, 2.0, 0.3, params)
    assert heading == -0.3
    offset = (params.wheelbase + params.front_overhang - params.rear_overhang) / 2
    np.testing.assert_allclose(
        position, [1 + offset * math.cos(0.3), -(2 + offset * math.sin(0.3))]
    )
    np.testing.assert_allclose(pose_from_hw(position, heading, params), (1.0, 2.0, 0.3))


def replay(sc: ConcreteScenario, frequency: int = 15) -> dict[str, TrajectoryVehicle]:
    road = build_road(road_spec_from_dict(sc.road), np.random.default_rng(0))
    vehicles = {
        name: TrajectoryVehicle(road, traj, sc.slice_duration, dt=1 / frequency, name=name)
        for name, traj in sc.actors.items()
    }
    road.vehicles.extend(vehicles.values())
    for _ in range(round(sc.duration * frequency)):
        road.act()
        road.step(1 / frequency)
    return vehicles


@pytest.mark.parametrize("name", NAMES)
def test_follower_tracks_every_demo(
    name: str, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    for sc in libraries[name]:
        for actor, v in replay(sc).items():
            e = v.errors
            assert v.time == pytest.approx(sc.duration)
            assert not v.crashed, (sc.id, actor)
            assert e.lateral < LATERAL and e.longitudinal < LONGITUDINAL, (sc.id, actor, e)
            assert math.degrees(e.heading) < HEADING_DEG and e.bounds < BOUNDS, (sc.id, actor, e)


def test_follower_body_and_reverse(libraries: dict[str, list[ConcreteScenario]]) -> None:
    sc = libraries["parking"][0]
    v = replay(sc)["ego"]
    params = sc.actors["ego"].params
    assert pytest.approx(params.width, abs=0.02) == v.WIDTH
    assert pytest.approx(params.length, abs=0.02) == v.LENGTH
    static = replay(sc)["other"]
    assert static.static and static.speed == 0.0
