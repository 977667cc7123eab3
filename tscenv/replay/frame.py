"""Conversions between the scenario's road frame and highway-env's frame.

The scenario frame has x along the road and y to the left, headings counter-clockwise (the
mathematical convention). highway-env draws y downwards, so a map in its frame is the mirror image
unless y is negated: the replay uses x_hw = x, y_hw = -y and heading_hw = -heading, and the steering
angle changes sign with the heading. Kinematics are unchanged by the mirror (a vehicle moving along
its heading in one frame moves along its heading in the other).

The scenario references a vehicle by its rear-axle centre, highway-env by the centre of its body;
the body spans [-rear_overhang, wheelbase + front_overhang] along the heading, so its centre lies
(wheelbase + front_overhang - rear_overhang) / 2 ahead of the rear axle
(``VehicleParams.center_offset``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tscenv.spec.vehicle import VehicleParams

FloatArray = NDArray[np.float64]


def to_hw(x: float, y: float) -> FloatArray:
    """Return the highway-env position of the scenario point (x, y)."""
    return np.array([x, -y], dtype=np.float64)


def from_hw(position: FloatArray) -> tuple[float, float]:
    """Return the scenario point of the highway-env position."""
    return float(position[0]), -float(position[1])


def pose_to_hw(
    x: float, y: float, heading: float, params: VehicleParams
) -> tuple[FloatArray, float]:
    """Return the highway-env body centre and heading of a rear-axle pose in the scenario frame."""
    d = params.center_offset
    return to_hw(x + d * math.cos(heading), y + d * math.sin(heading)), -heading


def pose_from_hw(
    position: FloatArray, heading_hw: float, params: VehicleParams
) -> tuple[float, float, float]:
    """Return the scenario rear-axle pose (x, y, heading) of a highway-env body centre."""
    heading = -heading_hw
    d = params.center_offset
    cx, cy = from_hw(position)
    return cx - d * math.cos(heading), cy - d * math.sin(heading), heading


__all__ = [
    "from_hw",
    "pose_from_hw",
    "pose_to_hw",
    "to_hw",
]
