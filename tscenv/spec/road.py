"""Road specifications and the named regions they define (lanes, arms, the crossing box, bays).

Coordinates: x along the road, y to the left; the line y = 0 is the left edge of the rightmost lane
(the paper's Example 1 puts the dashed marking there). Every region is an axis-aligned box; the
drivable area is a union of boxes plus, for the crossing, the rounded corner fillets.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from tscenv.errors import SpecError
from tscenv.spec.limits import (
    MAX_BAYS,
    MAX_LANES,
    MAX_MAGNITUDE,
    MAX_ROAD_LENGTH,
    MIN_ROAD_DIMENSION,
    number_text,
    over_limit,
)

_JSON_FIELDS = (
    "lanes",
    "lane_width",
    "length",
    "x_start",
    "corner_radius",
    "arm_length",
    "bay_length",
    "bay_width",
    "bays",
    "bays_start",
)
""" The numeric fields of a road record """

_DIMENSIONS = ("lane_width", "length", "corner_radius", "arm_length", "bay_length", "bay_width")
""" The lengths of a road record, each in [MIN_ROAD_DIMENSION, MAX_ROAD_LENGTH] """

RoadKind = Literal["straight", "crossing", "parking"]


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box [xlo, xhi] x [ylo, yhi]; infinite sides are allowed [m]."""

    xlo: float
    xhi: float
    ylo: float
    yhi: float

    def __post_init__(self) -> None:
        if not (self.xlo < self.xhi and self.ylo < self.yhi):
            raise SpecError(f"region box {self} is empty")

    def to_json(self) -> list[float]:
        """Return [xlo, xhi, ylo, yhi]."""
        return [self.xlo, self.xhi, self.ylo, self.yhi]


@dataclass(frozen=True, slots=True)
class Fillet:
    """A rounded corner of the crossing: the part of ``box`` outside the disc (cx, cy, radius)."""

    box: Box
    """ The square between the two roads' edges at this corner """
    cx: float
    """ Centre of the corner arc, x [m] """
    cy: float
    """ Centre of the corner arc, y [m] """
    radius: float
    """ Corner radius [m] """
    corner: tuple[float, float]
    """ The square's corner where both road edges meet (the fillet is at this corner) """


@dataclass(frozen=True, slots=True, kw_only=True)
class RoadSpec:
    """A road: straight a crossing of two straight roads, or a road with parking bays."""

    kind: RoadKind = "straight"
    """ ``straight``, ``crossing`` or ``parking`` """
    lanes: int = 2
    """ Lanes (straight, parking: driving lanes; crossing: lanes per direction) """
    lane_width: float = 3.0
    """ Width of every lane [m] """
    length: float = 2000.0
    """ Length of a straight or parking road [m] """
    x_start: float = 0.0
    """ Where a straight or parking road begins [m] """
    corner_radius: float = 6.0
    """ Radius of the crossing's rounded corners [m] """
    arm_length: float = 60.0
    """ Length of each crossing arm beyond the crossing box [m] """
    bay_length: float = 7.0
    """ Length of a parking bay along the road [m] """
    bay_width: float = 2.5
    """ Depth of a parking bay across the road [m] """
    bays: int = 6
    """ Number of parking bays """
    bays_start: float = 20.0
    """ x of the first bay's start [m] """

    def __post_init__(self) -> None:
        if self.kind not in ("straight", "crossing", "parking"):
            raise SpecError(
                f"unknown road type {self.kind!r}; allowed: straight, crossing, parking", key="type"
            )
        _check_counts(self)
        if self.lanes < 1:
            raise SpecError(f"needs at least one lane, got {self.lanes}", key="lanes")
        for name in _DIMENSIONS:
            _check_dimension(name, getattr(self, name))
        for name in ("x_start", "bays_start"):
            _check_coordinate(name, getattr(self, name))
        if self.kind == "parking":
            self._check_bays()

    def _check_bays(self) -> None:
        """A parking road has at least one bay, all of them on the road."""
        if self.bays < 1:
            raise SpecError(f"needs at least one bay, got {self.bays}", key="bays")
        end = self.bays_start + self.bays * self.bay_length
        if self.bays_start < self.x_start or end > self.x_start + self.length:
            raise SpecError(
                f"the bays [{self.bays_start}, {end}] m must lie on the road "
                f"[{self.x_start}, {self.x_start + self.length}] m",
                key="bays_start",
            )

    @property
    def half_width(self) -> float:
        """Half the width of a crossing road (lanes in both directions) [m]."""
        return self.lanes * self.lane_width

    def regions(self) -> dict[str, Box]:
        """Return every named region of the road, by name."""
        w = self.lane_width
        out: dict[str, Box] = {}
        if self.kind in ("straight", "parking"):
            x0, x1 = self.x_start, self.x_start + self.length
            for k in range(self.lanes):
                out[str(k)] = Box(x0, x1, (k - 1) * w, k * w)
            out["right"] = out["0"]
            out["left"] = out[str(self.lanes - 1)]
            out["road"] = Box(x0, x1, -w, (self.lanes - 1) * w)
            if self.kind == "parking":
                y0, y1 = -w - self.bay_width, -w
                for j in range(self.bays):
                    a = self.bays_start + j * self.bay_length
                    out[f"bay{j}"] = Box(a, a + self.bay_length, y0, y1)
                out["parking_row"] = Box(
                    self.bays_start, self.bays_start + self.bays * self.bay_length, y0, y1
                )
            return out
        h, far = self.half_width, self.half_width + self.arm_length
        out["crossing"] = Box(-h, h, -h, h)
        out["west"] = Box(-far, -h, -h, h)
        out["east"] = Box(h, far, -h, h)
        out["south"] = Box(-h, h, -far, -h)
        out["north"] = Box(-h, h, h, far)
        # Right-hand traffic: "in" lanes lead into the crossing, "out" lanes away from it.
        out["west_in"] = Box(-far, -h, -h, 0.0)
        out["west_out"] = Box(-far, -h, 0.0, h)
        out["east_in"] = Box(h, far, 0.0, h)
        out["east_out"] = Box(h, far, -h, 0.0)
        out["south_in"] = Box(0.0, h, -far, -h)
        out["south_out"] = Box(-h, 0.0, -far, -h)
        out["north_in"] = Box(-h, 0.0, h, far)
        out["north_out"] = Box(0.0, h, h, far)
        out["horizontal"] = Box(-far, far, -h, h)
        out["vertical"] = Box(-h, h, -far, far)
        return out

    def lane_regions(self) -> list[str]:
        """Return the regions a lane feature tells apart (lanes and bays; a crossing's lanes)."""
        regions = self.regions()
        if self.kind == "crossing":
            return [k for k in regions if k.endswith(("_in", "_out"))] + ["crossing"]
        names = [str(k) for k in range(self.lanes)]
        if self.kind == "parking":
            names += [k for k in regions if k.startswith("bay")]
        return names

    def drivable_boxes(self) -> list[Box]:
        """Return the boxes whose union (with :meth:`fillets`) is the drivable area."""
        regions = self.regions()
        if self.kind == "straight":
            return [regions["road"]]
        if self.kind == "parking":
            road = regions["road"]
            return [Box(road.xlo, road.xhi, road.ylo - self.bay_width, road.yhi)]
        return [regions["horizontal"], regions["vertical"]]

    def fillets(self) -> list[Fillet]:
        """Return the crossing's four rounded corners (empty for other roads)."""
        if self.kind != "crossing":
            return []
        h, r = self.half_width, self.corner_radius
        out = []
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                xs = sorted((sx * h, sx * (h + r)))
                ys = sorted((sy * h, sy * (h + r)))
                out.append(
                    Fillet(
                        box=Box(xs[0], xs[1], ys[0], ys[1]),
                        cx=sx * (h + r),
                        cy=sy * (h + r),
                        radius=r,
                        corner=(sx * h, sy * h),
                    )
                )
        return out

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> RoadSpec:
        """Return the road a concrete scenario records (:meth:`to_json_dict`; regions ignored).

        Raises:
            FormatError: The record is empty, a value is missing or has the wrong type.
        """
        from tscenv.errors import FormatError

        if not data:
            raise FormatError("the scenario records no road")
        if "type" not in data:
            raise FormatError("the scenario's road is malformed: field 'type' is missing")
        kwargs: dict[str, Any] = {"kind": data["type"]}
        for name in _JSON_FIELDS:
            if name in data:
                kwargs[name] = _json_field(name, data[name])
        try:
            return cls(**kwargs)
        except SpecError as exc:
            raise FormatError(f"the scenario's road is malformed: {exc}") from None

    def to_json_dict(self) -> dict[str, Any]:
        """Return the road as a concrete scenario records it (``type`` plus every field)."""
        data: dict[str, Any] = {
            "type": self.kind,
            "lanes": self.lanes,
            "lane_width": self.lane_width,
        }
        if self.kind in ("straight", "parking"):
            data.update(length=self.length, x_start=self.x_start)
        if self.kind == "crossing":
            data.update(corner_radius=self.corner_radius, arm_length=self.arm_length)
        if self.kind == "parking":
            data.update(
                bay_length=self.bay_length,
                bay_width=self.bay_width,
                bays=self.bays,
                bays_start=self.bays_start,
            )
        data["regions"] = {name: box.to_json() for name, box in self.regions().items()}
        return data


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _json_field(name: str, value: Any) -> int | float:
    """A recorded road's field ``name``: a number (a whole one for a count) within its limit.

    Raises:
        FormatError: The value is not such a number.
    """
    from tscenv.errors import FormatError

    whole = name in ("lanes", "bays")
    if not _is_json_number(value, whole=whole):
        kind = "a whole number" if whole else "a number"
        raise FormatError(
            f"the scenario's road is malformed: {name}: must be {kind}, got {value!r}"
        )
    if abs(value) > MAX_MAGNITUDE:  # int() of a huge float is a huge int
        most = {"lanes": MAX_LANES, "bays": MAX_BAYS}.get(name, MAX_MAGNITUDE)
        limit = f"MAX_{name.upper()}" if whole else "MAX_MAGNITUDE"
        raise FormatError(
            f"the scenario's road is malformed: {name}: "
            + over_limit(number_text(value), most, limit)
        )
    return int(value) if whole else float(value)


def _is_json_number(value: Any, *, whole: bool) -> bool:
    """Whether ``value`` is a number, and with ``whole`` one of a whole value."""
    fraction = whole and isinstance(value, float) and not value.is_integer()
    return _is_number(value) and not fraction


def _check_counts(road: RoadSpec) -> None:
    """``lanes`` and ``bays`` are whole numbers under their limits."""
    for name, most in (("lanes", MAX_LANES), ("bays", MAX_BAYS)):
        value = getattr(road, name)
        if not isinstance(value, numbers.Integral) or isinstance(value, bool):
            raise SpecError(f"must be a whole number, got {value!r}", key=name)
        if int(value) > most:
            raise SpecError(over_limit(f"{value} {name}", most, f"MAX_{name.upper()}"), key=name)


def _check_dimension(name: str, value: Any) -> None:
    """A road dimension is a positive number of metres within the limits."""
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        raise SpecError(f"must be a positive number, got {value!r}", key=name)
    if value > MAX_ROAD_LENGTH:
        raise SpecError(
            over_limit(f"{number_text(value)} m", MAX_ROAD_LENGTH, "MAX_ROAD_LENGTH", "m"), key=name
        )
    if value < MIN_ROAD_DIMENSION:
        raise SpecError(
            f"{value:g} m is below the least road dimension {MIN_ROAD_DIMENSION:g} m "
            "(MIN_ROAD_DIMENSION, see Limits in docs/scenario-language.md)",
            key=name,
        )


def _check_coordinate(name: str, value: Any) -> None:
    """A road coordinate is a finite number of metres within MAX_MAGNITUDE."""
    if not (_is_number(value) and math.isfinite(value)):
        raise SpecError(f"must be a finite number, got {value!r}", key=name)
    if abs(value) > MAX_MAGNITUDE:
        raise SpecError(
            over_limit(f"|{number_text(value)}| m", MAX_MAGNITUDE, "MAX_MAGNITUDE", "m"), key=name
        )
