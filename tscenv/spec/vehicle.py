"""Vehicle limits of the single-track model and heading intervals, validated at construction."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_ACCELERATION, MAX_SPEED, MAX_VEHICLE_DIMENSION, over_limit

GRAVITY = 9.80665
""" Standard gravity [m/s^2] """

KMH = 1.0 / 3.6
""" One kilometre per hour [m/s] """


_UPPER_BOUNDS = (
    (
        ("wheelbase", "front_overhang", "rear_overhang", "width"),
        MAX_VEHICLE_DIMENSION,
        "m",
        "MAX_VEHICLE_DIMENSION",
    ),
    (("v_max", "v_max_reverse"), MAX_SPEED, "m/s", "MAX_SPEED"),
    (("a_max", "a_min", "a_lat_max"), MAX_ACCELERATION, "m/s^2", "MAX_ACCELERATION"),
)
""" Upper bounds on the magnitudes of the parameters (``tscenv.spec.limits``) """


def _positive(value: float) -> str | None:
    return None if value > 0 else f"must be positive, got {value!r}"


def _non_negative(value: float) -> str | None:
    return None if value >= 0 else f"must be >= 0, got {value!r}"


def _steering_range(value: float) -> str | None:
    if 0 < value < math.pi / 2:
        return None
    return f"must lie strictly between 0 and 90 deg, got {math.degrees(value):g} deg"


def _braking(value: float) -> str | None:
    if value < 0:
        return None
    return f"is the strongest braking and must be negative, got {value!r} m/s^2"


_LOWER_BOUNDS: tuple[tuple[str, str, Callable[[float], str | None]], ...] = (
    ("wheelbase", "wheelbase", _positive),
    ("width", "width", _positive),
    ("v_max", "v_max", _positive),
    ("v_max_reverse", "v_max_reverse", _positive),
    ("a_max", "a_max", _positive),
    ("front_overhang", "front_overhang", _non_negative),
    ("rear_overhang", "rear_overhang", _non_negative),
    ("max_steering", "max_steering_deg", _steering_range),
    ("a_min", "a_min", _braking),
    ("a_lat_max", "a_lat_max", _positive),
)
""" Per parameter, in the order checked: the key its error names and why a finite value is
refused (None: it is not) """


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleParams:
    """Dimensions and limits of one vehicle (Table 1 and section 6 of the paper).

    The reference point is the centre of the rear axle; the body spans
    ``[-rear_overhang, wheelbase + front_overhang]`` along the heading and ``[-width/2, width/2]``
    across it.
    """

    wheelbase: float = 2.8
    """ Distance between the axles, L [m] """
    front_overhang: float = 0.8
    """ Body length ahead of the front axle, F [m] """
    rear_overhang: float = 0.7
    """ Body length behind the rear axle, G [m] """
    width: float = 1.8
    """ Body width, W [m] """
    max_steering: float = math.radians(45.0)
    """ Maximum Ackermann steering angle, delta_max [rad] """
    v_max: float = 120.0 * KMH
    """ Maximum forward speed [m/s] """
    v_max_reverse: float = 20.0 * KMH
    """ Maximum reverse speed (a magnitude) [m/s] """
    a_max: float = 1.0
    """ Maximum rate of speeding up in the direction of travel [m/s^2] """
    a_min: float = -5.0
    """ Strongest braking, a negative rate of change of the speed magnitude [m/s^2] """
    a_lat_max: float = 0.4 * GRAVITY
    """ Maximum lateral acceleration |theta' v| [m/s^2] """

    def __post_init__(self) -> None:
        for name, key, problem in _LOWER_BOUNDS:
            value = getattr(self, name)
            _require_finite(name, value)
            text = problem(value)
            if text:
                raise SpecError(text, key=key)
        for names, most, unit, limit in _UPPER_BOUNDS:
            for name in names:
                value = abs(getattr(self, name))
                if value > most:
                    raise SpecError(over_limit(f"{value:g} {unit}", most, limit, unit), key=name)

    @property
    def length(self) -> float:
        """Body length G + L + F [m]."""
        return self.rear_overhang + self.wheelbase + self.front_overhang

    @property
    def center_offset(self) -> float:
        """Distance from the rear axle forward to the body centre, (L + F - G) / 2 [m]."""
        return (self.wheelbase + self.front_overhang - self.rear_overhang) / 2.0

    def corners(
        self, x: float = 0.0, y: float = 0.0, heading: float = 0.0
    ) -> list[tuple[float, float]]:
        """Return the body's corners for the rear-axle pose (x, y, heading) [m, m, rad].

        Counter-clockwise from front-left: front-left, rear-left, rear-right, front-right; at the
        default pose, in the vehicle frame (x along the heading, y to the left). The one
        computation of the body outside the verifier (``tscenv.geometry.body``, the replay, the
        static actors' check), which keeps its own.
        """
        front, rear, half = (
            self.wheelbase + self.front_overhang,
            -self.rear_overhang,
            self.width / 2,
        )
        c, s = math.cos(heading), math.sin(heading)
        local = ((front, half), (rear, half), (rear, -half), (front, -half))
        return [(x + u * c - v * s, y + u * s + v * c) for u, v in local]

    def clip_steering(self, steering: float) -> float:
        """Return ``steering`` clipped to +-max_steering [rad]."""
        return min(max(steering, -self.max_steering), self.max_steering)

    @property
    def max_curvature(self) -> float:
        """Largest curvature the steering allows, tan(delta_max) / L [1/m]."""
        return math.tan(self.max_steering) / self.wheelbase

    def to_json_dict(self) -> dict[str, float]:
        """Return the ``params`` object of format ``tscenv.concrete/1`` (degrees for steering)."""
        data = asdict(self)
        data["max_steering_deg"] = math.degrees(data.pop("max_steering"))
        return {key: float(value) for key, value in data.items()}

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> VehicleParams:
        """Build from a ``params`` object; unknown keys raise ``SpecError``."""
        values = dict(data)
        for key, value in values.items():
            _check_json_number(key, value)
        if "max_steering_deg" in values:
            values["max_steering"] = math.radians(float(values.pop("max_steering_deg")))
        allowed = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise SpecError(
                f"unknown vehicle parameter(s) {unknown}; allowed: "
                f"{sorted((allowed - {'max_steering'}) | {'max_steering_deg'})}"
            )
        return cls(**{key: float(value) for key, value in values.items()})


@dataclass(frozen=True, slots=True)
class HeadingInterval:
    """A closed interval of headings [lo, hi] (radians, counter-clockwise from the road's x axis).

    The paper writes it as [theta_bar - eta, theta_bar + eta] with primary heading theta_bar and
    deviation eta in [0, pi/2).
    """

    lo: float
    """ Lower heading bound [rad] """
    hi: float
    """ Upper heading bound [rad] """
    label: str = field(default="", compare=False)
    """ How the user wrote it, for messages (e.g. ``[0, 45] deg``) """

    def __post_init__(self) -> None:
        _require_finite("heading interval", self.lo)
        _require_finite("heading interval", self.hi)
        if self.hi < self.lo:
            raise SpecError(
                f"heading interval {self.describe()} has its upper bound below its lower bound; "
                "write [low, high]"
            )
        if self.hi - self.lo >= math.pi:
            raise SpecError(
                f"heading interval {self.describe()} has deviation eta = "
                f"{math.degrees(self.eta):.6g} deg; eta must be below 90 deg (split the interval)"
            )
        if abs(self.center) > math.pi + 1e-12:
            raise SpecError(
                f"heading interval {self.describe()} has its centre outside [-180, 180] deg"
            )

    @classmethod
    def from_degrees(cls, lo: float, hi: float) -> HeadingInterval:
        """Build from bounds in degrees, as YAML writes them; ``[a, b]`` with a > b is swapped."""
        lo, hi = float(lo), float(hi)
        lo, hi = min(lo, hi), max(lo, hi)
        return cls(math.radians(lo), math.radians(hi), label=f"[{lo:g}, {hi:g}] deg")

    @property
    def center(self) -> float:
        """Primary heading theta_bar [rad]."""
        return (self.lo + self.hi) / 2.0

    @property
    def eta(self) -> float:
        """Heading deviation eta = (hi - lo) / 2 [rad]."""
        return (self.hi - self.lo) / 2.0

    @property
    def is_straight(self) -> bool:
        """Whether the interval is a single heading (eta = 0): a straight segment."""
        return self.hi == self.lo

    def degrees(self) -> tuple[float, float]:
        """Return (lo, hi) in degrees."""
        return (math.degrees(self.lo), math.degrees(self.hi))

    def describe(self) -> str:
        """Return the interval as the user wrote it, or in degrees."""
        if self.label:
            return self.label
        lo, hi = self.degrees()
        return f"[{lo:g}, {hi:g}] deg"


def _check_json_number(key: str, value: Any) -> None:
    """The ``params`` value at ``key`` is a finite number (not a boolean)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"must be a number, got {value!r}", key=key)
    try:
        if not math.isfinite(float(value)):
            raise SpecError(f"must be a finite number, got {value!r}", key=key)
    except OverflowError:
        raise SpecError("is too large for a number", key=key) from None


def _require_finite(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise SpecError(f"must be a finite number, got {value!r}", key=name)
