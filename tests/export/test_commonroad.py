from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.vehicle import VehicleParams

pytest.importorskip("commonroad")

from commonroad.common.file_reader import CommonRoadFileReader

from tscenv.export.commonroad import (
    OBSTACLE_ID_START,
    SampledActor,
    build_commonroad,
    export_commonroad,
    sample_actor,
)

DT = 0.1
""" Time step of the exported trajectories [s] """


@pytest.fixture(scope="session")
def exported(
    scenarios: list[ConcreteScenario], tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("commonroad")
    return {sc.id: export_commonroad(sc, folder, dt=DT) for sc in scenarios}


def test_files_validate_against_the_commonroad_schema(exported: dict[str, Path]) -> None:
    import commonroad
    from lxml import etree

    xsd = (
        Path(commonroad.__file__).parent
        / "scenario_definition"
        / "xml_definition_files"
        / "XML_commonRoad_XSD.xsd"
    )
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    for path in exported.values():
        assert schema.validate(etree.parse(str(path))), (path, schema.error_log)


def written_states(obstacle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    states = [obstacle.initial_state]
    if getattr(obstacle, "prediction", None) is not None:
        states += obstacle.prediction.trajectory.state_list
    return (
        np.array([s.time_step for s in states]),
        np.array([s.position for s in states]),
        np.array([s.orientation for s in states]),
        np.array([s.velocity for s in states]),
    )


def test_reads_back_equal(exported: dict[str, Path], scenarios: list[ConcreteScenario]) -> None:
    for sc in scenarios:
        scenario, problems = CommonRoadFileReader(str(exported[sc.id])).open()
        original, original_problems = build_commonroad(sc, dt=DT)
        assert scenario.dt == DT
        traffic = [name for name in sc.actors if name != "ego"]
        assert sorted(o.obstacle_id for o in scenario.obstacles) == [
            OBSTACLE_ID_START + k for k in range(len(traffic))
        ]
        assert len(scenario.lanelet_network.lanelets) == len(original.lanelet_network.lanelets)
        for name, written in zip(
            traffic, sorted(scenario.obstacles, key=lambda o: o.obstacle_id), strict=True
        ):
            before = original.obstacle_by_id(written.obstacle_id)
            assert written.obstacle_type == before.obstacle_type
            assert written.obstacle_shape.length == sc.actors[name].params.length
            assert written.obstacle_shape.width == sc.actors[name].params.width
            for a, b in zip(written_states(written), written_states(before), strict=True):
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
            sampled = sample_actor(name, sc.actors[name], sc.slice_duration, DT)
            steps, position, orientation, velocity = written_states(written)
            if sc.actors[name].static:
                assert steps.tolist() == [0]
                np.testing.assert_allclose(position[0], sampled.center[0], atol=1e-12)
                continue
            assert steps.tolist() == list(range(len(sampled.time_step)))
            np.testing.assert_allclose(position, sampled.center, rtol=0, atol=1e-12)
            np.testing.assert_allclose(orientation, sampled.orientation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(velocity, sampled.velocity, rtol=0, atol=1e-12)
        problem = problems.planning_problem_dict[1]
        expected = original_problems.planning_problem_dict[1]
        np.testing.assert_allclose(
            problem.initial_state.position, expected.initial_state.position, atol=1e-12
        )
        assert problem.initial_state.velocity == pytest.approx(expected.initial_state.velocity)
        goal = problem.goal.state_list[0]
        ego = sample_actor("ego", sc.actors["ego"], sc.slice_duration, DT)
        assert goal.position.contains_point(ego.center[-1])
        assert goal.time_step.end == ego.time_step[-1]


def test_positions_are_body_centres(scenarios: list[ConcreteScenario]) -> None:
    sc = scenarios[0]
    sampled = sample_actor("other", sc.actors["other"], sc.slice_duration, DT)
    rear = sampled.state.position
    offset = sc.actors["other"].params.center_offset
    heading = sampled.orientation
    np.testing.assert_allclose(
        sampled.center - rear, offset * np.stack([np.cos(heading), np.sin(heading)], 1), atol=1e-12
    )


def test_lanelet_networks(exported: dict[str, Path], scenarios: list[ConcreteScenario]) -> None:
    by_kind = {sc.road["type"]: sc for sc in scenarios}
    straight, _ = CommonRoadFileReader(str(exported[by_kind["straight"].id])).open()
    lanes = sorted(straight.lanelet_network.lanelets, key=lambda lane: lane.center_vertices[0, 1])
    w = by_kind["straight"].road["lane_width"]
    assert len(lanes) == by_kind["straight"].road["lanes"]
    for k, lane in enumerate(lanes):
        np.testing.assert_allclose(lane.right_vertices[:, 1], (k - 1) * w)
        np.testing.assert_allclose(lane.left_vertices[:, 1], k * w)
    assert lanes[0].adj_left == lanes[1].lanelet_id and lanes[0].adj_left_same_direction
    assert lanes[1].adj_right == lanes[0].lanelet_id
    crossing, _ = CommonRoadFileReader(str(exported[by_kind["crossing"].id])).open()
    net = crossing.lanelet_network
    incoming = [
        lane for lane in net.lanelets if len(lane.successor) == 3
    ]  # straight, right and left turn
    assert by_kind["crossing"].road["lanes"] == 1 and len(incoming) == 4
    for lanelet in net.lanelets:
        for succ in lanelet.successor:
            after = net.find_lanelet_by_id(succ)
            np.testing.assert_allclose(
                lanelet.center_vertices[-1], after.center_vertices[0], atol=1e-9
            )
    parking, _ = CommonRoadFileReader(str(exported[by_kind["parking"].id])).open()
    bays = [
        lane
        for lane in parking.lanelet_network.lanelets
        if "parking" in {t.value for t in lane.lanelet_type}
    ]
    assert len(bays) == by_kind["parking"].road["bays"]


@pytest.mark.parametrize("lanes", [1, 2, 3])
def test_crossing_lanelets_connect(lanes: int) -> None:
    from tscenv.export.commonroad import lanelet_network
    from tscenv.spec.road import RoadSpec

    net = lanelet_network(RoadSpec(kind="crossing", lanes=lanes, lane_width=3.5, arm_length=40.0))
    # Per arm: lanes in, lanes out; per entry: lanes straight on, one right and one left turn.
    assert len(net.lanelets) == 4 * 2 * lanes + 4 * (lanes + 2)
    for lanelet in net.lanelets:
        for succ in lanelet.successor:
            after = net.find_lanelet_by_id(succ)
            for side in ("left_vertices", "center_vertices", "right_vertices"):
                np.testing.assert_allclose(
                    getattr(lanelet, side)[-1], getattr(after, side)[0], atol=1e-9
                )


def numeric_feasibility(
    sampled: SampledActor, params: VehicleParams, dt: float
) -> dict[str, float]:
    """Worst ratio to its limit of every kinematic single-track quantity of a sampled trajectory.

    From the written states only: the rear axle (centre - (L+F-G)/2 heading), its displacement
    per step against the heading (no side slip), the curvature Delta heading / arc length against
    tan(delta_max) / L, speeds against v_max / v_max_reverse, mean accelerations (Delta |v| / dt)
    against [a_min, a_max], lateral acceleration kappa v^2 against a_lat_max. A ratio <= 1 passes.
    """
    h = sampled.orientation
    rear = sampled.center - params.center_offset * np.stack([np.cos(h), np.sin(h)], 1)
    step = np.diff(rear, axis=0)
    v = sampled.velocity
    speed = np.abs(v)
    arc = 0.5 * (speed[1:] + speed[:-1]) * dt
    dh = np.diff(h)
    moving = arc > 1e-6
    curvature = np.abs(dh[moving]) / arc[moving]
    mean_h = 0.5 * (h[1:] + h[:-1])
    lateral_slip = np.abs(-step[:, 0] * np.sin(mean_h) + step[:, 1] * np.cos(mean_h))
    accel = np.diff(speed) / dt
    v_mid = 0.5 * (speed[1:] + speed[:-1])[moving]
    return {
        "curvature": float(curvature.max(initial=0.0) / params.max_curvature),
        "speed": float(
            max(v.max(initial=0.0) / params.v_max, -v.min(initial=0.0) / params.v_max_reverse)
        ),
        "acceleration": float(max(accel.max() / params.a_max, accel.min() / params.a_min)),
        "lateral_acceleration": float((curvature * v_mid**2).max(initial=0.0) / params.a_lat_max),
        # Side slip of the rear axle per step, relative to 1 cm (the model has none).
        "side_slip": float(lateral_slip.max() / 0.01),
    }


def test_numeric_single_track_feasibility(scenarios: list[ConcreteScenario]) -> None:
    worst: dict[str, float] = {}
    for sc in scenarios:
        for name, traj in sc.actors.items():
            if traj.static:
                continue
            ratios = numeric_feasibility(
                sample_actor(name, traj, sc.slice_duration, DT), traj.params, DT
            )
            for key, value in ratios.items():
                worst[key] = max(worst.get(key, -math.inf), value)
    print("worst ratio to the limit:", {k: round(v, 4) for k, v in worst.items()})
    # Finite differences over 0.1 s: a small allowance for the discretisation.
    assert all(value <= 1.0 + 1e-3 for value in worst.values()), worst


def commonroad_ks(params: VehicleParams, steering_rate: float) -> Any:
    """CommonRoad's KS dynamics with the actor's own parameters (Ford Escort for the rest).

    KS places its state at the centre and its rear axle b behind it: b = (L+F-G)/2, a = L - b.
    CommonRoad limits acceleration symmetrically: a_max = max(a_max, -a_min); v_switch = v_max
    (no power limit); tscenv has no steering-rate limit, so ``steering_rate`` is a parameter.
    """
    from commonroad.common.solution import VehicleType
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics

    dynamics = VehicleDynamics.KS(VehicleType.FORD_ESCORT)
    p = dynamics.parameters
    p.b = params.center_offset
    p.a = params.wheelbase - params.center_offset
    p.l, p.w = params.length, params.width
    p.steering.min, p.steering.max = -params.max_steering, params.max_steering
    p.steering.v_min, p.steering.v_max = -steering_rate, steering_rate
    p.longitudinal.v_min, p.longitudinal.v_max = -params.v_max_reverse, params.v_max
    p.longitudinal.v_switch = params.v_max
    p.longitudinal.a_max = max(params.a_max, -params.a_min)
    return dynamics


@pytest.mark.slow
@pytest.mark.parametrize("steering_rate", [100.0, 0.4])
def test_commonroad_drivability_checker(
    libraries: dict[str, list[ConcreteScenario]], exported: dict[str, Path], steering_rate: float
) -> None:
    pytest.importorskip("commonroad_dc")
    from commonroad.scenario.state import KSState
    from commonroad.scenario.trajectory import Trajectory
    from commonroad_dc.feasibility.feasibility_checker import trajectory_feasibility

    results = {}
    for library in libraries.values():
        sc = library[0]
        scenario, problems = CommonRoadFileReader(str(exported[sc.id])).open()
        actors = {"ego": problems.planning_problem_dict[1]}
        for actor_name, obstacle in zip(
            [n for n in sc.actors if n != "ego"],
            sorted(scenario.obstacles, key=lambda o: o.obstacle_id),
            strict=True,
        ):
            actors[actor_name] = obstacle
        for actor_name, traj in sc.actors.items():
            if traj.static:
                continue
            sampled = sample_actor(actor_name, traj, sc.slice_duration, DT)
            if actor_name == "ego":
                position, orientation, velocity = (
                    sampled.center,
                    sampled.orientation,
                    sampled.velocity,
                )
            else:
                _, position, orientation, velocity = written_states(actors[actor_name])
            states = [
                KSState(
                    position=position[k],
                    steering_angle=float(sampled.state.steering[k]),
                    velocity=float(velocity[k]),
                    orientation=float(orientation[k]),
                    time_step=k,
                )
                for k in range(len(position))
            ]
            feasible, inputs = trajectory_feasibility(
                Trajectory(0, states), commonroad_ks(traj.params, steering_rate), DT
            )
            results[f"{sc.id}.{actor_name}"] = (feasible, len(inputs.state_list), len(states) - 1)
    print(f"CommonRoad KS feasibility (steering rate <= {steering_rate} rad/s):", results)
    assert all(feasible for feasible, _, _ in results.values()), results
