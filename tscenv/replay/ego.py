"""The agent's vehicle: highway-env's controlled vehicles on the rear-axle single-track model.

Both classes integrate the model of ``tscenv.replay.vehicle`` with the scenario ego's wheelbase,
body size and limits instead of highway-env's centre-referenced bicycle: acceleration is clipped
to [a_min, a_max] (a_max when speeding up, a_min when slowing down, forwards and backwards), a
brake that would cross zero speed within a step stops the vehicle instead (so that ``stopped``
can hold and reversing is a decision of its own), steering to +-max_steering, the signed speed to
[-v_max_reverse, v_max] (0 if the scenario never reverses). Steering and headings in actions are
in highway-env's frame (positive steering turns clockwise on screen, i.e. to the right). Every
simulation step whose lateral acceleration |v^2 tan(delta) / L| exceeds a_lat_max is counted in
``lat_acc_breaches``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from highway_env import utils
from highway_env.road.road import Road
from highway_env.vehicle.controller import MDPVehicle
from highway_env.vehicle.kinematics import Vehicle

from tscenv.replay.frame import pose_to_hw
from tscenv.replay.vehicle import RearAxleBody
from tscenv.spec.vehicle import VehicleParams

SUBSTEPS = 4
""" Integration sub-steps per simulation step """


def _advance(vehicle: Any, body: RearAxleBody, reverse: bool, dt: float) -> int:
    """Integrate ``body`` over dt under the vehicle's current action; return breaches (0/1)."""
    p = body.params
    steering, accel = _command(vehicle, body)
    steering = p.clip_steering(steering)
    v_low = -p.v_max_reverse if reverse else 0.0
    breach = 0
    h = dt / SUBSTEPS
    for _ in range(SUBSTEPS):
        body.advance(steering, _limited_acceleration(p, body.speed, accel, v_low, h), h)
        if abs(body.speed) < 1e-9:
            body.speed = 0.0
    lateral = body.speed**2 * abs(math.tan(steering)) / p.wheelbase
    if lateral > p.a_lat_max * (1.0 + 1e-9):
        breach = 1
    _take_impact(vehicle, body)
    body.sync(vehicle)
    vehicle.on_state_update()
    return breach


def _command(vehicle: Any, body: RearAxleBody) -> tuple[float, float]:
    """The steering (scenario frame) and acceleration asked of ``body``: braking once crashed."""
    if vehicle.crashed:
        p = body.params
        return 0.0, -math.copysign(-p.a_min, body.speed) if body.speed else 0.0
    action = vehicle.action
    return -float(action["steering"]), float(action["acceleration"])


def _limited_acceleration(
    p: VehicleParams, v: float, accel: float, v_low: float, h: float
) -> float:
    """``accel`` within the limits, stopping at zero and keeping speed in [v_low, v_max] over h."""
    slowing = v * accel < 0.0
    a = min(abs(accel), -p.a_min if slowing else p.a_max)
    a = math.copysign(a, accel)
    if slowing and abs(a) * h >= abs(v):
        return -v / h  # stop exactly at zero within this sub-step
    if v + a * h > p.v_max:
        return (p.v_max - v) / h
    if v + a * h < v_low:
        return (v_low - v) / h
    return a


def _take_impact(vehicle: Any, body: RearAxleBody) -> None:
    """Move ``body`` by a collision's impact, if any, marking the vehicle crashed; clear it."""
    if vehicle.impact is not None and np.any(vehicle.impact):
        body.x += float(vehicle.impact[0])
        body.y -= float(vehicle.impact[1])
        vehicle.crashed = True
    vehicle.impact = None


def _take_body(
    vehicle: Vehicle, params: VehicleParams, x: float, y: float, heading: float, speed: float
) -> tuple[RearAxleBody, int]:
    """Size ``vehicle`` as the scenario's ego; return its rear-axle state and breach count.

    The state is the ego's rear-axle pose in the scenario frame; the count, of simulation steps
    with lateral acceleration above a_lat_max, starts at 0.
    """
    vehicle.LENGTH = params.length
    vehicle.WIDTH = params.width
    return RearAxleBody(params=params, x=x, y=y, heading=heading, speed=speed), 0


class EgoVehicle(Vehicle):  # type: ignore[misc]
    """The agent's vehicle under continuous actions (acceleration, steering).

    Args:
        road: The highway-env road.
        params: The scenario ego's dimensions and limits.
        x: Rear-axle x, scenario frame [m].
        y: Rear-axle y, scenario frame [m].
        heading: Heading, scenario frame [rad].
        speed: Signed speed [m/s].
        reverse: Whether the vehicle may drive backwards.
    """

    def __init__(
        self,
        road: Road,
        params: VehicleParams,
        *,
        x: float,
        y: float,
        heading: float,
        speed: float,
        reverse: bool = False,
    ) -> None:
        self.body, self.lat_acc_breaches = _take_body(self, params, x, y, heading, speed)
        self.reverse = reverse
        """ Whether negative speeds are allowed """
        position, heading_hw = pose_to_hw(x, y, heading, params)
        super().__init__(road, position, heading_hw, speed)
        self.MIN_SPEED = -params.v_max_reverse if reverse else 0.0
        self.MAX_SPEED = params.v_max

    def step(self, dt: float) -> None:
        """Integrate the rear-axle model under the current action (module doc)."""
        self.lat_acc_breaches += _advance(self, self.body, self.reverse, dt)


class EgoMDPVehicle(MDPVehicle):  # type: ignore[misc]
    """The agent's vehicle under meta-actions: highway-env's lane and speed controllers.

    The heading-rate command of highway-env's lateral controller is turned into a steering angle
    with the rear-axle model, delta = atan(L omega / v).

    Args:
        road: The highway-env road.
        params: The scenario ego's dimensions and limits.
        x: Rear-axle x, scenario frame [m].
        y: Rear-axle y, scenario frame [m].
        heading: Heading, scenario frame [rad].
        speed: Speed [m/s].
        target_speeds: Speeds FASTER and SLOWER choose from [m/s].
    """

    def __init__(
        self,
        road: Road,
        params: VehicleParams,
        *,
        x: float,
        y: float,
        heading: float,
        speed: float,
        target_speeds: Any,
    ) -> None:
        self.body, self.lat_acc_breaches = _take_body(self, params, x, y, heading, speed)
        self.MAX_STEERING_ANGLE = params.max_steering
        position, heading_hw = pose_to_hw(x, y, heading, params)
        super().__init__(
            road, position, heading_hw, speed, target_speed=speed, target_speeds=target_speeds
        )

    def steering_control(self, target_lane_index: Any) -> float:
        """Follow the lane centre: highway-env's cascade, steering from the rear-axle model."""
        lane = self.road.network.get_lane(target_lane_index)
        s, d = lane.local_coordinates(self.position)
        future_heading = lane.heading_at(s + self.speed * self.TAU_PURSUIT)
        lateral_speed = -self.KP_LATERAL * d
        heading_command = np.arcsin(np.clip(lateral_speed / utils.not_zero(self.speed), -1, 1))
        heading_ref = future_heading + np.clip(heading_command, -np.pi / 4, np.pi / 4)
        rate = self.KP_HEADING * utils.wrap_to_pi(heading_ref - self.heading)
        steering = math.atan(self.body.params.wheelbase * rate / utils.not_zero(self.speed))
        return self.body.params.clip_steering(steering)

    def step(self, dt: float) -> None:
        """Integrate the rear-axle model under the controllers' action (module doc)."""
        self.lat_acc_breaches += _advance(self, self.body, False, dt)


def continuous_action(params: VehicleParams) -> dict[str, Any]:
    """Return the ``ContinuousAction`` config of an ego with these limits.

    Acceleration in +-max(-a_min, a_max), steering in +-max_steering: the env's own action for
    a scenario that reverses, and the one the oracle agent asks for.
    """
    a = max(-params.a_min, params.a_max)
    return {
        "type": "ContinuousAction",
        "acceleration_range": (-a, a),
        "steering_range": (-params.max_steering, params.max_steering),
    }


__all__ = ["SUBSTEPS", "EgoMDPVehicle", "EgoVehicle", "continuous_action"]
