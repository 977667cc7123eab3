"""Dense sampling of an actor's spline, implemented here from scratch (Bernstein basis, numpy).

The verifier must not trust the code it checks, so it evaluates Bezier curves itself instead of
using ``tscenv.geometry`` or ``tscenv.scenario.state``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tscenv.scenario.concrete import ActorTrajectory
from tscenv.spec.vehicle import VehicleParams

FloatArray = NDArray[np.float64]


def bernstein_matrix(n: int, s: FloatArray) -> FloatArray:
    """Return B[j, k] = C(n, k) (1 - s_j)^(n - k) s_j^k, shape (len(s), n + 1)."""
    k = np.arange(n + 1)
    binomial = np.array([math.comb(n, int(i)) for i in k], dtype=np.float64)
    return np.asarray(binomial * (1.0 - s[:, None]) ** (n - k) * s[:, None] ** k, dtype=np.float64)


def derivative_points(points: FloatArray) -> FloatArray:
    """Control points n (p_{k+1} - p_k) of the derivative, along the second-to-last axis."""
    n = points.shape[-2] - 1
    return np.asarray(n * (points[..., 1:, :] - points[..., :-1, :]), dtype=np.float64)


def evaluate_curves(points: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate curves with control points (N, n + 1, 2) at s: result (N, len(s), 2)."""
    basis = bernstein_matrix(points.shape[-2] - 1, s)
    return np.asarray(np.einsum("jk,ikd->ijd", basis, points), dtype=np.float64)


@dataclass(frozen=True, slots=True, kw_only=True)
class ActorSamples:
    """One actor sampled on every slice; arrays have shape (N, m) or (N, m, 2)."""

    name: str
    """ Actor name """
    params: VehicleParams
    """ The actor's dimensions and limits """
    static: bool
    """ Whether the file marks the actor as a parked obstacle """
    points: FloatArray
    """ Control points, (N, n + 1, 2) [m] """
    duration: float
    """ Slice length Delta [s] """
    t: FloatArray
    """ Sample times, (N, m) [s] """
    position: FloatArray
    """ Rear-axle positions, (N, m, 2) [m] """
    velocity: FloatArray
    """ Velocities p'(s) / Delta, (N, m, 2) [m/s] """
    acceleration: FloatArray
    """ Acceleration vectors p''(s) / Delta^2, (N, m, 2) [m/s^2] """
    reverse: NDArray[np.bool_]
    """ Reverse flag per slice, (N,) """
    interval: FloatArray
    """ Heading interval [lo, hi] per slice, (N, 2) [rad] """

    @property
    def speed(self) -> FloatArray:
        """Speeds |v|, (N, m) [m/s]."""
        return np.asarray(np.hypot(self.velocity[..., 0], self.velocity[..., 1]))

    def motion_heading(self) -> FloatArray:
        """Heading implied by the velocity: atan2(v), + pi on reverse slices, (N, m) [rad]."""
        flip = np.where(self.reverse, math.pi, 0.0)[:, None]
        return np.asarray(np.arctan2(self.velocity[..., 1], self.velocity[..., 0]) + flip)

    def body_heading(self, min_speed: float) -> FloatArray:
        """Heading used to place the body at every sample, also at a standstill, (N, m) [rad].

        Moving samples use ``motion_heading``. A stopped sample uses its slice's heading interval
        if that is a single angle, else the heading of the nearest moving sample of the same
        slice, else the interval's centre.
        """
        heading = self.motion_heading()
        moving = self.speed > min_speed
        for i in range(heading.shape[0]):
            lo, hi = self.interval[i]
            stopped = np.flatnonzero(~moving[i])
            moving_at = np.flatnonzero(moving[i])
            if stopped.size == 0:
                continue
            if lo == hi or moving_at.size == 0:
                heading[i, stopped] = (lo + hi) / 2.0
                continue
            nearest = np.abs(moving_at[None, :] - stopped[:, None]).argmin(axis=1)
            heading[i, stopped] = heading[i, moving_at[nearest]]
        return heading


def sample_actor(
    name: str, traj: ActorTrajectory, slice_duration: float, samples_per_slice: int
) -> ActorSamples:
    """Sample ``traj`` at s = linspace(0, 1, samples_per_slice) on every slice."""
    points = np.stack([np.asarray(c.points, dtype=np.float64) for c in traj.slices])
    n_slices = points.shape[0]
    s = np.linspace(0.0, 1.0, samples_per_slice)
    first = derivative_points(points)
    second = derivative_points(first)
    return ActorSamples(
        name=name,
        params=traj.params,
        static=traj.static,
        points=points,
        duration=slice_duration,
        t=(np.arange(n_slices)[:, None] + s[None, :]) * slice_duration,
        position=evaluate_curves(points, s),
        velocity=evaluate_curves(first, s) / slice_duration,
        acceleration=evaluate_curves(second, s) / slice_duration**2,
        reverse=np.array([c.reverse for c in traj.slices], dtype=bool),
        interval=np.radians(np.array([c.heading_interval_deg for c in traj.slices], dtype=float)),
    )


def wrap_angle(angle: FloatArray) -> FloatArray:
    """Wrap angles into [-pi, pi)."""
    return np.asarray(np.mod(np.asarray(angle) + math.pi, 2.0 * math.pi) - math.pi)
