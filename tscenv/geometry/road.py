"""The drivable area of a road as convex polygons with exact rational half-planes.

Each polygon is a list of half-planes ``a x + b y <= c`` whose coefficients are rationals; every
point of every polygon lies on the road. The crossing's rounded corners (square minus disc) are
not convex: each contributes one convex polygon, the central box extended towards the corner up
to the tangent of its arc at 45 deg, with the tangent's offset rounded inward.
"""

from __future__ import annotations

import math
from fractions import Fraction

from tscenv.geometry.rational import round_down
from tscenv.spec.road import Box, RoadSpec

HalfPlane = tuple[Fraction, Fraction, Fraction]
""" (a, b, c) for a x + b y <= c """

Polygon = tuple[HalfPlane, ...]


def box_polygon(box: Box) -> Polygon:
    """Return the half-planes of an axis-aligned box (infinite sides are left out)."""
    one, zero = Fraction(1), Fraction(0)
    out: list[HalfPlane] = []
    if math.isfinite(box.xhi):
        out.append((one, zero, Fraction(box.xhi)))
    if math.isfinite(box.xlo):
        out.append((-one, zero, -Fraction(box.xlo)))
    if math.isfinite(box.yhi):
        out.append((zero, one, Fraction(box.yhi)))
    if math.isfinite(box.ylo):
        out.append((zero, -one, -Fraction(box.ylo)))
    return tuple(out)


def drivable_polygons(road: RoadSpec) -> list[Polygon]:
    """Return convex polygons whose union lies inside the road's drivable area."""
    polygons = [box_polygon(b) for b in road.drivable_boxes()]
    h = Fraction(road.half_width)
    for fillet in road.fillets():
        sx = Fraction(1 if fillet.cx > 0 else -1)
        sy = Fraction(1 if fillet.cy > 0 else -1)
        r = road.corner_radius
        # Tangent of the arc at 45 deg: sx x + sy y <= 2 (h + r) - r sqrt 2, rounded down (inward).
        offset = round_down(
            2.0 * (road.half_width + r) - r * math.sqrt(2.0), scale=road.half_width + r
        )
        far = h + Fraction(road.arm_length)
        polygons.append(
            (
                (-sx, Fraction(0), h),
                (Fraction(0), -sy, h),
                (sx, Fraction(0), far),
                (Fraction(0), sy, far),
                (sx, sy, offset),
            )
        )
    return polygons
