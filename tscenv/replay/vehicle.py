"""Traffic that follows its scenario trajectory: a rear-axle kinematic single-track follower.

A :class:`TrajectoryVehicle` integrates the model of the paper (Definition 2), referenced at the
rear-axle centre, with its actor's wheelbase:

    x' = v cos(theta),  y' = v sin(theta),  theta' = v tan(delta) / L,  v' = a

with signed speed v (negative when reversing). The inputs are feed-forward from the spline plus
feedback on the errors expressed in the reference's frame (longitudinal e_s, lateral e_d, heading
e_theta, speed e_v):

    a      = a_ref - k_v e_v - k_s e_s
    omega  = omega_ref - k_theta e_theta - w_d^2 e_d / v_eff,   delta = atan(L omega / v)

where omega_ref = kappa v_ref is the reference yaw rate (so that delta_ref = atan(L kappa)) and
v_eff = sign(v) max(|v|, v_floor). For the lateral error e_d' = v e_theta, so the closed loop is
e_d'' + k_theta e_d' + w_d^2 (v / v_eff) e_d = 0: stable forwards and in reverse, critically damped
with the default gains above v_floor. At a standstill the steering holds the feed-forward angle.
Each simulation step is split into ``substeps``; each sub-step holds the inputs and integrates the
model with the midpoint rule. The state lives in the scenario frame; after each step the
highway-env attributes (body centre ``position``, ``heading``, ``speed``) are set through
``tscenv.replay.frame``, so collisions, observations and rendering work unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from highway_env.road.road import Road
from highway_env.vehicle.kinematics import Vehicle
from numpy.typing import NDArray

from tscenv.geometry.rotation import wrap_angle
from tscenv.replay.frame import pose_to_hw
from tscenv.scenario.concrete import ActorTrajectory
from tscenv.scenario.state import actor_state
from tscenv.spec.vehicle import VehicleParams

FloatArray = NDArray[np.float64]

COLLISION_TOLERANCE = 0.01
""" How much shorter and narrower than the actor's body a follower's collision box is [m]: the
solver's trajectories may touch exactly (gap 0), which a follower's sub-millimetre tracking error
would otherwise turn into a crash """


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingGains:
    """Feedback gains of the trajectory follower (module doc)."""

    k_speed: float = 3.0
    """ Speed error gain k_v [1/s] """
    k_position: float = 2.25
    """ Longitudinal position error gain k_s [1/s^2] """
    k_heading: float = 3.0
    """ Heading error gain k_theta [1/s] """
    omega_lateral: float = 1.5
    """ Natural frequency w_d of the lateral error loop [rad/s] """
    v_floor: float = 1.0
    """ Speed below which the lateral gain is scaled down, v_floor [m/s] """
    substeps: int = 4
    """ Integration sub-steps per simulation step """

    def __post_init__(self) -> None:
        for name in ("k_speed", "k_position", "k_heading", "omega_lateral", "v_floor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"TrackingGains.{name} must be a number >= 0, got {value!r}")
        if self.v_floor <= 0:
            raise ValueError(f"TrackingGains.v_floor must be positive, got {self.v_floor!r}")
        if self.substeps < 1:
            raise ValueError(f"TrackingGains.substeps must be >= 1, got {self.substeps}")


@dataclass(slots=True)
class TrackingErrors:
    """Largest deviation of a follower from its planned trajectory so far."""

    lateral: float = 0.0
    """ Rear-axle distance across the planned heading [m] """
    longitudinal: float = 0.0
    """ Rear-axle distance along the planned heading [m] """
    heading: float = 0.0
    """ Heading error [rad] """
    bounds: float = 0.0
    """ Largest distance between a planned and an actual body corner [m] """

    def as_dict(self) -> dict[str, float]:
        """Return the errors by name, the heading in degrees."""
        return {
            "lateral": self.lateral,
            "longitudinal": self.longitudinal,
            "heading_deg": math.degrees(self.heading),
            "bounds": self.bounds,
        }


@dataclass(slots=True)
class RearAxleBody:
    """A rear-axle single-track state in the scenario frame, with the vehicle's dimensions."""

    params: VehicleParams
    """ Dimensions and limits """
    x: float
    """ Rear-axle x [m] """
    y: float
    """ Rear-axle y [m] """
    heading: float
    """ Body heading, counter-clockwise [rad] """
    speed: float
    """ Signed speed along the heading [m/s] """

    def advance(self, steering: float, acceleration: float, dt: float) -> None:
        """Integrate the model over ``dt`` with constant inputs (midpoint rule).

        Args:
            steering: Front-wheel angle, positive to the left (scenario frame) [rad].
            acceleration: d(signed speed)/dt [m/s^2].
            dt: Duration [s].
        """
        v_mid = self.speed + 0.5 * acceleration * dt
        turn = v_mid * math.tan(steering) / self.params.wheelbase * dt
        mid = self.heading + 0.5 * turn
        self.x += v_mid * math.cos(mid) * dt
        self.y += v_mid * math.sin(mid) * dt
        self.heading += turn
        self.speed += acceleration * dt

    def corners(self) -> FloatArray:
        """Return the body's corners, shape (4, 2), scenario frame."""
        return np.array(self.params.corners(self.x, self.y, self.heading), dtype=np.float64)

    def sync(self, vehicle: Vehicle) -> None:
        """Write this state into the highway-env vehicle (body centre, mirrored heading, speed)."""
        vehicle.position, vehicle.heading = pose_to_hw(self.x, self.y, self.heading, self.params)
        vehicle.speed = self.speed


@dataclass(frozen=True, slots=True)
class _Reference:
    """The planned states on a regular time grid."""

    step: float
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    speed: FloatArray
    acceleration: FloatArray
    yaw_rate: FloatArray
    steering: FloatArray


def _reference(traj: ActorTrajectory, slice_duration: float, step: float) -> _Reference:
    duration = slice_duration * len(traj.slices)
    count = math.floor(duration / step + 1e-9) + 1
    t = np.minimum(np.arange(count, dtype=np.float64) * step, duration)
    state = actor_state(traj, slice_duration, t)
    return _Reference(
        step=step,
        x=state.x,
        y=state.y,
        heading=state.heading,
        speed=state.signed_speed,
        acceleration=state.signed_acceleration,
        yaw_rate=state.yaw_rate,
        steering=state.steering,
    )


class TrajectoryVehicle(Vehicle):  # type: ignore[misc]
    """A highway-env vehicle that follows one actor's scenario trajectory (module doc).

    Its ``LENGTH`` and ``WIDTH`` are those of the actor's body less ``COLLISION_TOLERANCE``;
    ``position`` is the body centre.
    Traffic ignores the agent's actions; a crashed follower brakes to a standstill.

    Args:
        road: The highway-env road.
        traj: The actor's trajectory.
        slice_duration: Slice length of the scenario [s].
        dt: Simulation step the env will call :meth:`step` with [s].
        name: Actor name, for display and info.
        gains: Follower gains and sub-steps.
    """

    def __init__(
        self,
        road: Road,
        traj: ActorTrajectory,
        slice_duration: float,
        *,
        dt: float,
        name: str = "",
        gains: TrackingGains | None = None,
    ) -> None:
        self.LENGTH = traj.params.length - COLLISION_TOLERANCE
        self.WIDTH = traj.params.width - COLLISION_TOLERANCE
        self.traj = traj
        """ The planned trajectory """
        self.name = name
        """ Actor name """
        self.gains = gains or TrackingGains()
        """ Follower gains """
        self.slice_duration = slice_duration
        """ Slice length [s] """
        self.duration = slice_duration * len(traj.slices)
        """ End of the planned trajectory [s] """
        self.time = 0.0
        """ Time since the start of the scenario [s] """
        self._ref = _reference(traj, slice_duration, dt / self.gains.substeps)
        start = actor_state(traj, slice_duration, 0.0)
        self.body = RearAxleBody(
            params=traj.params,
            x=float(start.x),
            y=float(start.y),
            heading=float(start.heading),
            speed=0.0 if traj.static else float(start.signed_speed),
        )
        """ The rear-axle state, scenario frame """
        self.errors = TrackingErrors()
        """ Largest tracking errors so far """
        position, heading = pose_to_hw(self.body.x, self.body.y, self.body.heading, traj.params)
        super().__init__(road, position, heading, self.body.speed)

    @property
    def static(self) -> bool:
        """Whether the actor is a parked obstacle."""
        return bool(self.traj.static)

    def act(self, action: dict[str, float] | str | None = None) -> None:
        """Ignore high-level actions: the trajectory decides."""

    def step(self, dt: float) -> None:
        """Advance by ``dt``: sub-steps of feed-forward plus feedback control (module doc)."""
        if self.static:
            self.time += dt
            return
        h = dt / self.gains.substeps
        for _ in range(self.gains.substeps):
            self._substep(h)
        self.impact = None
        self.body.sync(self)
        self.on_state_update()

    def _substep(self, h: float) -> None:
        p, g, body = self.traj.params, self.gains, self.body
        if self.crashed:
            stop = -math.copysign(min(abs(p.a_min), abs(body.speed) / h), body.speed)
            body.advance(0.0, stop, h)
            self.time += h
            return
        ref = self._reference_at(self.time)
        xr, yr, hr, vr, ar, wr, dr = ref
        c, s = math.cos(hr), math.sin(hr)
        ex, ey = body.x - xr, body.y - yr
        e_lon, e_lat = ex * c + ey * s, -ex * s + ey * c
        e_head = wrap_angle(body.heading - hr)
        accel = ar - g.k_speed * (body.speed - vr) - g.k_position * e_lon
        v = body.speed
        if abs(v) > 1e-3:
            v_eff = math.copysign(max(abs(v), g.v_floor), v)
            omega = wr - g.k_heading * e_head - g.omega_lateral**2 * e_lat / v_eff
            steering = math.atan(p.wheelbase * omega / v)
        else:
            steering = dr
        body.advance(p.clip_steering(steering), accel, h)
        self.time += h
        self._record(self._reference_at(self.time))

    def _reference_at(self, t: float) -> tuple[float, float, float, float, float, float, float]:
        """Planned (x, y, heading, signed speed, signed acceleration, yaw rate, steering) at t."""
        ref = self._ref
        k = round(t / ref.step)
        if abs(k * ref.step - t) < 1e-9 * max(1.0, t) and k < len(ref.x):
            i = int(k)
            return (
                float(ref.x[i]),
                float(ref.y[i]),
                float(ref.heading[i]),
                float(ref.speed[i]),
                float(ref.acceleration[i]),
                float(ref.yaw_rate[i]),
                float(ref.steering[i]),
            )
        st = actor_state(self.traj, self.slice_duration, min(max(t, 0.0), self.duration))
        at_end = t >= self.duration
        return (
            float(st.x),
            float(st.y),
            float(st.heading),
            float(st.signed_speed),
            0.0 if at_end else float(st.signed_acceleration),
            0.0 if at_end else float(st.yaw_rate),
            float(st.steering),
        )

    def _record(self, ref: tuple[float, float, float, float, float, float, float]) -> None:
        if self.time > self.duration + 1e-9:
            return
        xr, yr, hr = ref[0], ref[1], ref[2]
        body, e = self.body, self.errors
        c, s = math.cos(hr), math.sin(hr)
        ex, ey = body.x - xr, body.y - yr
        e.longitudinal = max(e.longitudinal, abs(ex * c + ey * s))
        e.lateral = max(e.lateral, abs(-ex * s + ey * c))
        e.heading = max(e.heading, abs(wrap_angle(body.heading - hr)))
        # Corner k lies at p + R(h) (along_k, across_k); planned minus actual, without arrays.
        p = self.traj.params
        ca, sa = math.cos(body.heading), math.sin(body.heading)
        dc, ds = ca - c, sa - s
        half = p.width / 2.0
        for along in (-p.rear_overhang, p.wheelbase + p.front_overhang):
            for across in (-half, half):
                gx = ex + along * dc - across * ds
                gy = ey + along * ds + across * dc
                e.bounds = max(e.bounds, math.hypot(gx, gy))


__all__ = [
    "COLLISION_TOLERANCE",
    "RearAxleBody",
    "TrackingErrors",
    "TrackingGains",
    "TrajectoryVehicle",
]
