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
from tscenv.verify.overlap import body_corners, corner_major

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
        window = SampledActor(
            params=self.params,
            t=self.t[part],
            x=self.x[part],
            y=self.y[part],
            heading=self.heading[part],
            speed=self.speed[part],
            signed_speed=self.signed_speed[part],
        )
        if self._corners is not None:  # the same corners, not computed again
            object.__setattr__(window, "_corners", self._corners[part])
        return window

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


def box_depth(points: FloatArray, box: Box) -> FloatArray:
    """How deep points (..., 2) lie inside ``box`` (negative: outside by that much) [m]."""
    return _box_depth_xy(points[..., 0], points[..., 1], box)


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
    parts = [
        _road_margin_of(corners[lo : lo + _ROAD_CHUNK], boxes, fillets)
        for lo in range(0, len(actor), _ROAD_CHUNK)
    ]
    return np.asarray(np.concatenate(parts) if parts else np.zeros(0), dtype=np.float64)


_ROAD_CHUNK = 200
""" Samples :func:`road_margin` takes at a time: its temporary arrays (32 points per body for
each sample) then stay below the 128 KiB above which glibc hands freed memory back to the
system, after which every call pays for fresh pages (12 ns per element against 0.6 on the
2-core machine) """


def _road_margin_of(
    corners: FloatArray,
    boxes: tuple[Box, ...],
    fillets: tuple[tuple[FloatArray, float], ...],
) -> FloatArray:
    """:func:`road_margin` of the bodies with ``corners`` (n, 4, 2), points first in memory.

    Each coordinate is a (corner or point, sample) array, so that the least over a body's
    points is one reduction over the first axis for all samples at once.
    """
    x, y = corner_major(corners)
    ex, ey = np.roll(x, -1, axis=0) - x, np.roll(y, -1, axis=0) - y
    fractions = _EDGE_FRACTIONS[None, :, None]
    px = (x[:, None, :] + fractions * ex[:, None, :]).reshape(-1, x.shape[1])
    py = (y[:, None, :] + fractions * ey[:, None, :]).reshape(-1, x.shape[1])
    depth = _box_depth_xy(px, py, boxes[0])
    for box in boxes[1:]:
        depth = np.maximum(depth, _box_depth_xy(px, py, box))
    margin = depth.min(axis=0)
    if fillets:
        squared = ex * ex + ey * ey
    for centre, radius in fillets:
        u = ((centre[0] - x) * ex + (centre[1] - y) * ey) / squared
        u = np.clip(u, 0.0, 1.0)
        dx, dy = x + u * ex - centre[0], y + u * ey - centre[1]
        distance = np.sqrt(dx * dx + dy * dy).min(axis=0)
        margin = np.minimum(margin, distance - radius)
    return np.asarray(margin, dtype=np.float64)


def _box_depth_xy(x: FloatArray, y: FloatArray, box: Box) -> FloatArray:
    """:func:`box_depth` of the points with coordinates ``x`` and ``y``."""
    return np.asarray(
        np.minimum(np.minimum(x - box.xlo, box.xhi - x), np.minimum(y - box.ylo, box.yhi - y)),
        dtype=np.float64,
    )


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
