"""Scripted baselines: random, idle and highway-env's IDM/MOBIL driver, with SB3's ``predict``.

Each works in the env's own action space. ``DiscreteMetaAction`` (the default of the straight
and crossing scenarios) and ``ContinuousAction`` (parking, and what the oracle needs) are
supported; other highway-env action types raise :class:`~agents.registry.AgentError` when
the agent is made.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
from highway_env import utils
from highway_env.envs.common.action import ContinuousAction, DiscreteMetaAction
from highway_env.vehicle.behavior import IDMVehicle

from tscenv.errors import TscenvError
from tscenv.replay.road import arm_of
from tscenv.spec.vehicle import VehicleParams


class AgentError(TscenvError):
    """An agent cannot be made: unknown name, missing or unreadable model, unsupported env."""


def _action_type(env: Any) -> Any:
    kind = env.unwrapped.action_type
    if not isinstance(kind, DiscreteMetaAction | ContinuousAction):
        raise AgentError(
            f"unsupported action type {type(kind).__name__}: use DiscreteMetaAction or "
            "ContinuousAction"
        )
    if isinstance(kind, ContinuousAction) and kind.size != 2:
        raise AgentError("ContinuousAction needs both acceleration and steering")
    return kind


class RandomAgent:
    """Uniform samples of the env's action space from its own seeded generator.

    Args:
        env: The environment.
        seed: Seed of the agent's generator (independent of the env's).
    """

    def __init__(self, env: Any, seed: int = 0) -> None:
        self.space = copy.deepcopy(env.action_space)
        """ A copy of the env's action space, seeded """
        self.space.seed(seed)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return a random action (``deterministic`` is ignored: this agent is random)."""
        return self.space.sample(), state


class IdleAgent:
    """Keeps the lane and the target speed: meta-action ``IDLE``, or zero acceleration and steering.

    Args:
        env: The environment.
    """

    def __init__(self, env: Any) -> None:
        kind = _action_type(env)
        self.action: Any
        """ The constant action """
        if isinstance(kind, DiscreteMetaAction):
            self.action = int(kind.actions_indexes["IDLE"])
        else:
            self.action = np.zeros(kind.size, dtype=np.float32)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return the idle action."""
        return self.action, state


class _LaneStrictRoad:
    """A view of a road whose ``neighbour_vehicles`` counts a car in a lane by its centre alone.

    A vehicle is in a lane when its centre is within the lane's width; highway-env's own search
    adds a 1 m margin, which on the bundled 3 m lanes puts a car in both lanes of a two-lane
    road, so MOBIL would never see a free lane beside it.
    """

    def __init__(self, road: Any) -> None:
        self.road = road

    def __getattr__(self, name: str) -> Any:
        return getattr(self.road, name)

    def neighbour_vehicles(self, vehicle: Any, lane_index: Any = None) -> tuple[Any, Any]:
        """Return the nearest vehicles ahead and behind ``vehicle`` in the lane (None if none)."""
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        lane = self.road.network.get_lane(lane_index)
        s = lane.local_coordinates(vehicle.position)[0]
        cars = self._cars_in_lane(lane, vehicle)
        return _nearest_ahead(cars, s), _nearest_behind(cars, s)

    def _cars_in_lane(self, lane: Any, vehicle: Any) -> list[tuple[float, Any]]:
        """(longitudinal position on ``lane``, vehicle) of every other vehicle centred in it."""
        cars = []
        for v in self.road.vehicles:
            if v is vehicle:
                continue
            s_v, lat_v = lane.local_coordinates(v.position)
            if lane.on_lane(v.position, s_v, lat_v, margin=0):
                cars.append((s_v, v))
        return cars


def _nearest_ahead(cars: list[tuple[float, Any]], s: float) -> Any:
    """The car nearest ahead of position ``s`` or level with it (the last of equals), or None."""
    front, s_front = None, 0.0
    for s_v, v in cars:
        if s <= s_v and (front is None or s_v <= s_front):
            front, s_front = v, s_v
    return front


def _nearest_behind(cars: list[tuple[float, Any]], s: float) -> Any:
    """The car nearest behind position ``s`` (the first of equals), or None."""
    rear, s_rear = None, 0.0
    for s_v, v in cars:
        if s_v < s and (rear is None or s_v > s_rear):
            rear, s_rear = v, s_v
    return rear


class _RearAxleIDM(IDMVehicle):  # type: ignore[misc]
    """highway-env's IDM/MOBIL vehicle whose steering is computed for a rear-axle single track.

    Used as the planner of :class:`IDMAgent`: it is never stepped or added to the road.

    Args:
        road: The road (a :class:`_LaneStrictRoad` view).
        params: The ego's dimensions and limits (wheelbase, max_steering).
        **kwargs: ``IDMVehicle``'s arguments.
    """

    def __init__(self, road: Any, params: VehicleParams, **kwargs: Any) -> None:
        super().__init__(road, **kwargs)
        self.params = params
        """ The ego's dimensions and limits """

    def steering_control(self, target_lane_index: Any) -> float:
        """Follow the lane centre: highway-env's cascade, delta = atan(L omega / v)."""
        lane = self.road.network.get_lane(target_lane_index)
        s, d = lane.local_coordinates(self.position)
        future_heading = lane.heading_at(s + self.speed * self.TAU_PURSUIT)
        lateral_speed = -self.KP_LATERAL * d
        heading_command = np.arcsin(np.clip(lateral_speed / utils.not_zero(self.speed), -1, 1))
        heading_ref = future_heading + np.clip(heading_command, -np.pi / 4, np.pi / 4)
        rate = self.KP_HEADING * utils.wrap_to_pi(heading_ref - self.heading)
        steering = math.atan(self.params.wheelbase * rate / utils.not_zero(self.speed))
        return self.params.clip_steering(steering)


class IDMAgent:
    """highway-env's IDM (longitudinal) and MOBIL (lane changes) deciding for the ego.

    A planner :class:`~highway_env.vehicle.behavior.IDMVehicle` is put at the ego's state before
    every decision, in the ego's place on the road (so its neighbours are the ego's), and asked
    for its action; a vehicle counts in a lane when its centre is within the lane's width (not
    highway-env's 1 m margin, which on 3 m lanes puts a car in both lanes of a two-lane road).
    With ``ContinuousAction`` its acceleration and steering (rear-axle
    steering, clipped to the ego's max_steering) are the action. With ``DiscreteMetaAction``
    a lane MOBIL chooses becomes ``LANE_LEFT`` / ``LANE_RIGHT``, else the IDM acceleration
    becomes ``FASTER`` above ``deadband``, ``SLOWER`` below ``-deadband``, ``IDLE`` between.
    In a crossing the planner follows the route to the arm where the ego's plan ends.

    Args:
        env: The environment.
        target_speed: IDM's desired speed [m/s]; default the ego's v_max.
        deadband: Acceleration band mapped to ``IDLE`` under meta-actions [m/s^2].
    """

    DEADBAND = 0.5
    """ Default acceleration band mapped to IDLE under meta-actions [m/s^2] """

    def __init__(
        self, env: Any, target_speed: float | None = None, deadband: float = DEADBAND
    ) -> None:
        self.env = env.unwrapped
        self.kind = _action_type(env)
        self.target_speed = target_speed
        self.deadband = deadband
        self._planner: _RearAxleIDM | None = None
        self._ego: Any = None

    def _new_planner(self, ego: Any) -> _RearAxleIDM:
        env = self.env
        params = env.scenario.actors["ego"].params
        target = self.target_speed if self.target_speed is not None else params.v_max
        # The ego's route pins its lane ids; MOBIL would never leave them, so keep the roads only.
        route = [(a, b, None) for a, b, _ in ego.route] if getattr(ego, "route", None) else None
        planner = _RearAxleIDM(
            _LaneStrictRoad(env.road),
            params,
            position=np.array(ego.position, dtype=float),
            heading=float(ego.heading),
            speed=float(ego.speed),
            target_lane_index=ego.lane_index,
            target_speed=target,
            route=route,
        )
        road = env.road_spec
        if route is None and road.kind == "crossing":
            end = env.scenario.actors["ego"].slices[-1].points[-1]
            arm = arm_of(road, float(end[0]), float(end[1]))
            if arm is not None:
                planner.plan_route_to(f"o_{arm}")
        return planner

    def _decide(self) -> tuple[dict[str, float], _RearAxleIDM]:
        env = self.env
        ego = env.vehicle
        if self._planner is None or ego is not self._ego:
            self._planner, self._ego = self._new_planner(ego), ego
        planner = self._planner
        planner.position = np.array(ego.position, dtype=float)
        planner.heading = float(ego.heading)
        planner.speed = float(ego.speed)
        planner.on_state_update()
        if isinstance(self.kind, DiscreteMetaAction):
            planner.target_lane_index = ego.target_lane_index
        planner.timer += 1.0 / float(env.config["policy_frequency"])
        vehicles = env.road.vehicles
        index = vehicles.index(ego)
        vehicles[index] = planner
        try:
            planner.act()
        finally:
            vehicles[index] = ego
        return {k: float(v) for k, v in planner.action.items()}, planner

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return IDM/MOBIL's action for the env's current state (the observation is not used)."""
        decision, planner = self._decide()
        kind = self.kind
        if isinstance(kind, ContinuousAction):
            lo, hi = kind.acceleration_range
            s_lo, s_hi = kind.steering_range
            out = np.array(
                [
                    2.0 * (decision["acceleration"] - lo) / (hi - lo) - 1.0,
                    2.0 * (decision["steering"] - s_lo) / (s_hi - s_lo) - 1.0,
                ],
                dtype=np.float32,
            )
            return np.clip(out, -1.0, 1.0), state
        ego = self.env.vehicle
        lane, target = ego.target_lane_index, planner.target_lane_index
        if target[:2] == lane[:2] and target[2] != lane[2]:
            label = "LANE_LEFT" if target[2] < lane[2] else "LANE_RIGHT"
        elif decision["acceleration"] > self.deadband:
            label = "FASTER"
        elif decision["acceleration"] < -self.deadband:
            label = "SLOWER"
        else:
            label = "IDLE"
        return int(kind.actions_indexes[label]), state


__all__ = ["AgentError", "IDMAgent", "IdleAgent", "RandomAgent"]
