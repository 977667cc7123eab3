"""Body overlap of two actors: real rotated rectangles, separating axis theorem, vectorised.

A body spans ``[-rear_overhang, wheelbase + front_overhang]`` along the heading and
``[-width/2, width/2]`` across it, around the rear-axle reference point.
"""

from __future__ import annotations

import numpy as np

from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.config import VerifyConfig
from tscenv.verify.report import Violation
from tscenv.verify.sampling import ActorSamples, FloatArray


def body_corners(position: FloatArray, heading: FloatArray, params: VehicleParams) -> FloatArray:
    """Return the four corners of the body, shape ``heading.shape + (4, 2)``, counter-clockwise.

    Args:
        position: Rear-axle positions, shape ``heading.shape + (2,)`` [m].
        heading: Headings [rad].
        params: The vehicle's dimensions.
    """
    back, front = -params.rear_overhang, params.wheelbase + params.front_overhang
    half = params.width / 2.0
    along = np.array([back, front, front, back])
    across = np.array([-half, -half, half, half])
    c, s = np.cos(heading)[..., None], np.sin(heading)[..., None]
    x = position[..., 0:1] + along * c - across * s
    y = position[..., 1:2] + along * s + across * c
    return np.stack([x, y], axis=-1)


def separation(corners_a: FloatArray, corners_b: FloatArray) -> FloatArray:
    """Largest gap between two rectangles' projections over their four edge normals.

    Positive: the bodies are apart by at least that much (a lower bound of their distance). Zero:
    they touch. Negative: they overlap, and minus the value is the penetration depth (the
    shortest push along a separating axis that parts them).

    Args:
        corners_a: Corners of rectangle A, shape (..., 4, 2), in order around the rectangle.
        corners_b: Corners of rectangle B, same shape.
    """
    shape = corners_a.shape[:-2]
    xa, ya = corner_major(corners_a)
    xb, yb = corner_major(corners_b)
    best = np.full(shape, -np.inf).reshape(-1)
    for x, y in ((xa, ya), (xb, yb)):
        for edge in (0, 1):
            dx, dy = x[edge + 1] - x[edge], y[edge + 1] - y[edge]
            norm = np.sqrt(dx * dx + dy * dy)
            norm = np.where(norm > 0, norm, 1.0)
            ux, uy = dx / norm, dy / norm
            pa = xa * ux + ya * uy
            pb = xb * ux + yb * uy
            gap = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
            best = np.maximum(best, gap)
    return best.reshape(shape)


def corner_major(corners: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The x and y of corners (..., 4, 2) as two contiguous (4, n) arrays, samples flattened.

    :func:`separation` and the road test reduce over a body's corners: along the first axis
    of a contiguous array numpy does that for all samples at once, along the last axis of
    (n, 4) it loops over the samples (9 times slower for 1400 samples on the 2-core machine).
    """
    flat = corners.reshape(-1, 4, 2)
    return (
        np.ascontiguousarray(flat[:, :, 0].T),
        np.ascontiguousarray(flat[:, :, 1].T),
    )


def check_overlaps(
    actors: list[ActorSamples], config: VerifyConfig
) -> tuple[list[Violation], float | None]:
    """Flag every sample time where two bodies overlap by more than their corners' noise.

    Touching is allowed. A corner is trusted to the position noise of its slice plus the
    body's reach times the heading's noise (``VerifyConfig``: the heading of motion is known
    to ``heading_tol + dv / |v|``; a stopped body's heading is its interval's, exact).
    Returns the violations (one per pair and slice: the first
    overlapping time and the deepest penetration)
    and the smallest gap over all pairs and samples (None with fewer than two actors).
    """
    corners = [body_corners(a.position, a.body_heading(config.min_speed), a.params) for a in actors]
    noise = [_corner_noise(a, config) for a in actors]
    violations: list[Violation] = []
    smallest: float | None = None
    for ia in range(len(actors)):
        for ib in range(ia + 1, len(actors)):
            gap = separation(corners[ia], corners[ib])
            low = float(gap.min())
            smallest = low if smallest is None else min(smallest, low)
            depth = -gap - noise[ia] - noise[ib]
            for i in np.flatnonzero(np.any(depth > 0, axis=1)):
                j = int(np.argmax(depth[i]))
                first = int(np.argmax(depth[i] > 0))
                violations.append(
                    Violation(
                        actor=actors[ia].name,
                        other=actors[ib].name,
                        slice=int(i),
                        time=float(actors[ia].t[i, first]),
                        quantity="overlap",
                        value=float(-gap[i, j]),
                        limit=0.0,
                        count=int(np.sum(depth[i] > 0)),
                    )
                )
    return violations, smallest


def _corner_noise(a: ActorSamples, config: VerifyConfig) -> FloatArray:
    """How far each sample's body corners may be off, (N, m) [m] (``check_overlaps``)."""
    dp, dv, _ = config.noise(a.points, a.duration)
    p = a.params
    reach = float(np.hypot(max(p.wheelbase + p.front_overhang, p.rear_overhang), p.width / 2))
    speed = a.speed
    moving = speed > config.min_speed
    turn = np.where(moving, config.heading_tol + dv[:, None] / np.where(moving, speed, 1.0), 0.0)
    return np.asarray(dp[:, None] + reach * turn, dtype=np.float64)
