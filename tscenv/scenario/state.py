"""Dense evaluation of an actor's kinematic state at any times t, from its Bezier spline.

Conventions (rear-axle single-track model, paper Definition 2 and eq. (1)-(2)):

- Time t lies in [0, N Delta]. On slice i (0-based), s = (t - i Delta) / Delta; a boundary time
  t = i Delta belongs to slice i (the paper's slice i + 1, eq. (1)), except t = N Delta, which is
  the end of the last slice. Velocity is p'(s) / Delta, the acceleration vector p''(s) / Delta^2.
- The heading theta is the direction of the body. Moving forwards it is the direction of the
  velocity; on a ``reverse`` slice it is that direction + pi. It is wrapped into
  (c - pi, c + pi] around the centre c of the slice's heading interval, so the heading of a valid
  trajectory lies numerically inside the interval.
- At a standstill (speed <= ``stop_speed``) the velocity has no direction. The heading is then the
  slice's heading interval if that is a single angle (the encoding demands this wherever the
  vehicle can stop); otherwise the one-sided limit of the moving heading at that instant: the
  direction of the first non-vanishing higher derivative of p, taken on the side where the vehicle
  moves on within the slice (after the instant, or before it at the slice's very end); if the
  vehicle stands still for the whole slice, the interval's centre. This rule depends only on the
  curve, not on which times are asked for.
- ``signed_speed`` is the velocity along the heading (negative when reversing), ``speed`` its
  magnitude. ``signed_acceleration`` = d(signed_speed)/dt is the acceleration along the heading;
  ``acceleration`` = d(speed)/dt (positive when speeding up, forwards and backwards alike). At a
  standstill both are the one-sided derivatives that belong to the heading chosen above.
- ``curvature`` is that of the path in the direction of travel, (x'y'' - y'x'') / |p'|^3, 0 at a
  standstill. The yaw rate is theta' = curvature * speed; the model's steering angle follows from
  theta' = v tan(delta) / L with signed v: delta = atan(L curvature) forwards and
  delta = atan(-L curvature) in reverse (a reversing car steering left, delta > 0, turns its
  heading clockwise). ``lateral_acceleration`` = theta' * signed_speed is the acceleration to the
  left of the body; its magnitude is the paper's a_lat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tscenv.geometry.bezier import derivative, evaluate
from tscenv.geometry.rotation import wrap_angle
from tscenv.scenario.concrete import ActorTrajectory, SliceCurve

FloatArray = NDArray[np.float64]

STOP_SPEED = 1e-9
""" Speed at or below which a vehicle counts as standing still [m/s] """


@dataclass(frozen=True, slots=True, kw_only=True)
class ActorState:
    """An actor's state at a set of times; every field is an array of the shape of ``t``."""

    t: FloatArray
    """ Time [s] """
    slice_index: NDArray[np.int64]
    """ 0-based slice each time was evaluated on """
    x: FloatArray
    """ Rear-axle x, road frame [m] """
    y: FloatArray
    """ Rear-axle y, road frame [m] """
    vx: FloatArray
    """ Velocity x component [m/s] """
    vy: FloatArray
    """ Velocity y component [m/s] """
    heading: FloatArray
    """ Body heading, counter-clockwise from the x axis [rad] """
    speed: FloatArray
    """ Magnitude of the velocity, >= 0 [m/s] """
    signed_speed: FloatArray
    """ Velocity along the heading, negative when reversing [m/s] """
    acceleration: FloatArray
    """ Longitudinal acceleration d(speed)/dt [m/s^2] """
    signed_acceleration: FloatArray
    """ d(signed_speed)/dt: acceleration along the heading [m/s^2] """
    curvature: FloatArray
    """ Signed path curvature in the direction of travel, 0 at a standstill [1/m] """
    yaw_rate: FloatArray
    """ d(heading)/dt [rad/s] """
    steering: FloatArray
    """ Steering angle of the single-track model, delta = atan(L theta' / v) [rad] """
    lateral_acceleration: FloatArray
    """ Acceleration to the left of the body, theta' * signed_speed [m/s^2] """

    @property
    def position(self) -> FloatArray:
        """Rear-axle positions, shape ``t.shape + (2,)`` [m]."""
        return np.stack([self.x, self.y], axis=-1)


def actor_state(
    traj: ActorTrajectory, slice_duration: float, t: ArrayLike, *, stop_speed: float = STOP_SPEED
) -> ActorState:
    """Evaluate ``traj`` at times ``t`` (any shape) in [0, N Delta].

    Args:
        traj: The actor's spline trajectory.
        slice_duration: Length Delta of every slice [s].
        t: Times [s]; values within 1e-9 Delta outside [0, N Delta] are clamped.
        stop_speed: Speed at or below which the actor counts as standing still [m/s].

    Raises:
        ValueError: A time is not finite or lies outside [0, N Delta].
    """
    delta = _check_duration(slice_duration)
    times = np.asarray(t, dtype=np.float64)
    n_slices = len(traj.slices)
    end = n_slices * delta
    if not np.all(np.isfinite(times)):
        raise ValueError("times must be finite")
    slack = 1e-9 * delta
    if times.size and (times.min() < -slack or times.max() > end + slack):
        raise ValueError(
            f"times must lie in [0, {end!r}] s, got [{times.min()!r}, {times.max()!r}]"
        )
    flat = np.clip(times.reshape(-1), 0.0, end)
    index = np.clip(np.floor(flat / delta), 0, n_slices - 1).astype(np.int64)
    s = np.clip((flat - index * delta) / delta, 0.0, 1.0)
    state = _evaluate(traj, delta, index, s, flat, stop_speed)
    return _reshape(state, times.shape)


def sample_slices(
    traj: ActorTrajectory,
    slice_duration: float,
    samples_per_slice: int = 100,
    *,
    stop_speed: float = STOP_SPEED,
) -> ActorState:
    """Evaluate every slice at s = linspace(0, 1, samples_per_slice), endpoints included.

    The result is flat, slice after slice (N * samples_per_slice entries); a boundary time appears
    twice, as the end of one slice and the start of the next (see ``slice_index``).

    Raises:
        ValueError: ``samples_per_slice`` is below 2.
    """
    delta = _check_duration(slice_duration)
    if samples_per_slice < 2:
        raise ValueError(f"samples_per_slice must be >= 2, got {samples_per_slice}")
    n_slices = len(traj.slices)
    grid = np.linspace(0.0, 1.0, samples_per_slice)
    s = np.tile(grid, n_slices)
    index = np.repeat(np.arange(n_slices, dtype=np.int64), samples_per_slice)
    return _evaluate(traj, delta, index, s, (index + s) * delta, stop_speed)


def _check_duration(slice_duration: float) -> float:
    delta = float(slice_duration)
    if not (math.isfinite(delta) and delta > 0):
        raise ValueError(f"slice_duration must be positive, got {slice_duration!r}")
    return delta


def _evaluate(
    traj: ActorTrajectory,
    delta: float,
    index: NDArray[np.int64],
    s: FloatArray,
    t: FloatArray,
    stop_speed: float,
) -> ActorState:
    size = s.shape[0]
    pos, vel, acc = (np.zeros((size, 2)) for _ in range(3))
    heading = np.zeros(size)
    sign = np.ones(size)
    for i in np.unique(index):
        curve = traj.slices[int(i)]
        mask = index == i
        si = s[mask]
        d1 = derivative(curve.points, 1)
        pos[mask] = evaluate(curve.points, si)
        vel[mask] = evaluate(d1, si) / delta
        acc[mask] = evaluate(derivative(curve.points, 2), si) / delta**2
        sign[mask] = -1.0 if curve.reverse else 1.0
        heading[mask] = _slice_heading(curve, si, vel[mask], stop_speed)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    moving = speed > stop_speed
    cross = vel[:, 0] * acc[:, 1] - vel[:, 1] * acc[:, 0]
    curvature = np.zeros(size)
    curvature[moving] = cross[moving] / speed[moving] ** 3
    signed_acc = acc[:, 0] * np.cos(heading) + acc[:, 1] * np.sin(heading)
    yaw_rate = curvature * speed
    signed_speed = sign * speed
    return ActorState(
        t=t,
        slice_index=index,
        x=pos[:, 0],
        y=pos[:, 1],
        vx=vel[:, 0],
        vy=vel[:, 1],
        heading=heading,
        speed=speed,
        signed_speed=signed_speed,
        acceleration=sign * signed_acc,
        signed_acceleration=signed_acc,
        curvature=curvature,
        yaw_rate=yaw_rate,
        steering=np.arctan(traj.params.wheelbase * sign * curvature),
        lateral_acceleration=yaw_rate * signed_speed,
    )


def _slice_heading(
    curve: SliceCurve, s: FloatArray, vel: FloatArray, stop_speed: float
) -> FloatArray:
    """Heading on one slice: velocity direction (+ pi reversing), standstill rule of the module."""
    lo, hi = (math.radians(v) for v in curve.heading_interval_deg)
    centre = (lo + hi) / 2.0
    flip = math.pi if curve.reverse else 0.0
    speed = np.hypot(vel[:, 0], vel[:, 1])
    heading = np.arctan2(vel[:, 1], vel[:, 0]) + flip
    stopped = speed <= stop_speed
    if np.any(stopped):
        if lo == hi:
            heading[stopped] = lo
        else:
            heading[stopped] = _standstill_direction(curve.points, s[stopped], centre - flip) + flip
    return centre + _wrap(heading - centre)


def _standstill_direction(points: FloatArray, s: FloatArray, fallback: float) -> FloatArray:
    """Direction of travel just after s (just before, at s = 1) where p'(s) vanishes.

    Near a zero of p' at s0, p'(s) ~ p^(m)(s0) (s - s0)^(m-1) / (m-1)! for the first m >= 2 with
    p^(m)(s0) != 0, so the direction after s0 is that of p^(m)(s0), and before s0 it is multiplied
    by (-1)^(m-1).
    """
    out = np.full(s.shape, fallback)
    open_ = np.ones(s.shape, dtype=bool)
    scale = max(1.0, float(np.max(np.abs(points))))
    d = derivative(points, 1)
    for m in range(2, points.shape[0]):
        d = derivative(d, 1)
        value = evaluate(d, s)
        found = open_ & (np.hypot(value[:, 0], value[:, 1]) > 1e-12 * scale)
        side = np.where(s >= 1.0, (-1.0) ** (m - 1), 1.0)
        out[found] = np.arctan2(side[found] * value[found, 1], side[found] * value[found, 0])
        open_ &= ~found
    return out


def _wrap(angle: FloatArray) -> FloatArray:
    """Wrap angles into (-pi, pi]."""
    wrapped = wrap_angle(angle)
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def _reshape(state: ActorState, shape: tuple[int, ...]) -> ActorState:
    return ActorState(
        **{name: getattr(state, name).reshape(shape) for name in ActorState.__dataclass_fields__}
    )


__all__ = ["STOP_SPEED", "ActorState", "actor_state", "sample_slices"]
