"""Actors' states on samples: the body, its scene attributes, separation and road margin.

An actor's state at a sample is its rear-axle point (x, y), body heading, speed (>= 0) and signed
speed (negative when driving backwards). Its body is the real rotated rectangle spanning
``[-rear_overhang, wheelbase + front_overhang]`` along the heading and ``[-width/2, width/2]``
across it; the attributes ``front``, ``rear``, ``left``, ``right`` are the max x, min x, max y and
min y of its four corners. The scene semantics (``tscenv.verify.semantics``) judge atoms on these
arrays; the replay stage builds them from simulated states.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.overlap import body_corners

FloatArray = NDArray[np.float64]

EDGE_POINTS = 8
""" Points checked per body edge (corners included) for the on-road test """


@dataclass(frozen=True, slots=True, kw_only=True)
class SampledActor:
    """An actor's states at a sequence of samples; every array has shape (m,)."""

    params: VehicleParams
    """ Dimensions of the actor """
    t: FloatArray
    """ Sample times [s] """
    x: FloatArray
    """ Rear-axle x, road frame [m] """
    y: FloatArray
    """ Rear-axle y, road frame [m] """
    heading: FloatArray
    """ Body heading [rad] """
    speed: FloatArray
    """ Speed, >= 0 [m/s] """
    signed_speed: FloatArray
    """ Velocity along the heading, negative when driving backwards [m/s] """
    _corners: FloatArray | None = field(default=None, init=False, repr=False, compare=False)
    """ The body's corners, computed at the first :meth:`corners` (every atom of a formula on
    the body, and the road test, reads the same ones) """

    def __post_init__(self) -> None:
        shape = None
        for name in ("t", "x", "y", "heading", "speed", "signed_speed"):
            value = np.atleast_1d(np.asarray(getattr(self, name), dtype=np.float64))
            if value.ndim != 1 or (shape is not None and value.shape != shape):
                raise ValueError(f"SampledActor.{name} must have shape {shape}, got {value.shape}")
            shape = value.shape
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def of(
        cls,
        params: VehicleParams,
        *,
        t: ArrayLike,
        x: ArrayLike,
        y: ArrayLike,
        heading: ArrayLike,
        speed: ArrayLike,
        signed_speed: ArrayLike | None = None,
    ) -> SampledActor:
        """Build from numbers or arrays, broadcast to one shape (signed speed: forwards)."""
        values = (t, x, y, heading, speed, speed if signed_speed is None else signed_speed)
        a = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, np.float64)) for v in values))
        return cls(
            params=params, t=a[0], x=a[1], y=a[2], heading=a[3], speed=a[4], signed_speed=a[5]
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def window(self, start: int, stop: int) -> SampledActor:
        """Return the samples ``start`` to ``stop - 1``."""
        part = slice(start, stop)
        return SampledActor(
            params=self.params,
            t=self.t[part],
            x=self.x[part],
            y=self.y[part],
            heading=self.heading[part],
            speed=self.speed[part],
            signed_speed=self.signed_speed[part],
        )

    def corners(self) -> FloatArray:
        """Return the body's corners, shape (m, 4, 2), counter-clockwise from rear right.

        Computed once per actor (read-only): the attributes, regions, overlaps and the road test
        all read them.
        """
        if self._corners is None:
            corners = body_corners(np.stack([self.x, self.y], axis=-1), self.heading, self.params)
            corners.setflags(write=False)
            object.__setattr__(self, "_corners", corners)
        assert self._corners is not None
        return self._corners


def attribute(actor: SampledActor, name: str) -> FloatArray:
    """Return the scene attribute ``name`` (x, y, front, rear, left, right, v) per sample."""
    if name in ("x", "y"):
        return actor.x if name == "x" else actor.y
    if name == "v":
        return actor.speed
    corners = actor.corners()
    axis = 0 if name in ("front", "rear") else 1
    if name in ("front", "left"):
        return np.asarray(corners[..., axis].max(axis=-1), dtype=np.float64)
    if name in ("rear", "right"):
        return np.asarray(corners[..., axis].min(axis=-1), dtype=np.float64)
    raise ValueError(f"unknown attribute {name!r}")


def separation(a: FloatArray, b: FloatArray) -> FloatArray:
    """Separating-axis gap of two rectangles given by corners (m, 4, 2), in order around them.

    Positive: apart by at least that much; 0: touching; negative: overlapping (minus the value is
    the penetration depth along the best axis).
    """
    best = np.full(a.shape[0], -np.inf)
    for rect in (a, b):
        for edge in (0, 1):
            d = rect[:, edge + 1] - rect[:, edge]
            axis = d / np.linalg.norm(d, axis=-1, keepdims=True)
            pa = np.einsum("mkd,md->mk", a, axis)
            pb = np.einsum("mkd,md->mk", b, axis)
            gap = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1))
            best = np.maximum(best, gap)
    return best


def box_depth(points: FloatArray, box: Box) -> FloatArray:
    """How deep points (..., 2) lie inside ``box`` (negative: outside by that much) [m]."""
    x, y = points[..., 0], points[..., 1]
    return np.asarray(
        np.minimum(np.minimum(x - box.xlo, box.xhi - x), np.minimum(y - box.ylo, box.yhi - y)),
        dtype=np.float64,
    )


def road_margin(actor: SampledActor, road: RoadSpec) -> FloatArray:
    """How deep the body lies inside the drivable area, per sample (negative: off the road) [m].

    The drivable area is the union of ``road.drivable_boxes()`` and the crossing's fillets (each
    fillet's square minus its corner disc). It is not convex, so ``EDGE_POINTS`` points per body
    edge are each tested against every box and fillet square; each edge is also tested exactly
    against every corner disc (the distance of the segment from the disc's centre must be at least
    the radius). The discs lie off the road entirely, so that part of the test is exact.
    """
    boxes, fillets = _road_shapes(road)
    corners = actor.corners()
    edge = np.roll(corners, -1, axis=1) - corners
    points = corners[:, :, None, :] + _EDGE_FRACTIONS[:, None] * edge[:, :, None, :]
    points = points.reshape(len(actor), -1, 2)
    depth = box_depth(points, boxes[0])
    for box in boxes[1:]:
        depth = np.maximum(depth, box_depth(points, box))
    margin = depth.min(axis=-1)
    if fillets:
        squared = np.einsum("mkd,mkd->mk", edge, edge)
    for centre, radius in fillets:
        u = np.einsum("mkd,mkd->mk", centre - corners, edge) / squared
        closest = corners + np.clip(u, 0.0, 1.0)[..., None] * edge
        distance = np.linalg.norm(closest - centre, axis=-1).min(axis=-1)
        margin = np.minimum(margin, distance - radius)
    return np.asarray(margin, dtype=np.float64)


_EDGE_FRACTIONS = np.arange(EDGE_POINTS) / EDGE_POINTS
""" Where :func:`road_margin`'s points lie along each body edge, as fractions of the edge """


@lru_cache(maxsize=64)
def _road_shapes(road: RoadSpec) -> tuple[tuple[Box, ...], tuple[tuple[FloatArray, float], ...]]:
    """The boxes of :func:`road_margin` and each corner disc's centre and radius, once per road.

    The boxes are the drivable ones, then the fillets'.

    :func:`road_margin` takes the boxes one at a time: stacking them made one array of every
    box's depths, past the 128 KiB above which glibc hands freed memory back to the system, so
    that every call paid for fresh pages (12 ns per element against 0.6 on the 2-core machine).
    """
    boxes = (*road.drivable_boxes(), *(fillet.box for fillet in road.fillets()))
    discs = []
    for f in road.fillets():
        centre = np.array([f.cx, f.cy])
        centre.setflags(write=False)
        discs.append((centre, f.radius))
    return boxes, tuple(discs)
