"""Exact rational rotations, and heading intervals widened to be covered by one.

Construction 1 projects control points onto a frame turned by the primary heading theta_bar, which
needs cos(theta_bar) and sin(theta_bar) as exact rationals. Rational points exist on the unit circle
near every angle: for rational t, ``c = (1 - t^2) / (1 + t^2)`` and ``s = 2 t / (1 + t^2)`` satisfy
``c^2 + s^2 = 1`` exactly and make the angle ``2 atan(t)``. We pick t close to ``tan(theta / 2)``,
rotate by that angle exactly, and widen the deviation eta by the difference so that the interval
used still covers the one asked for (DESIGN.md, "The encoding").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

Angle = TypeVar("Angle", float, NDArray[np.float64])

ROTATION_TOLERANCE = 1e-7
""" Largest difference between a requested angle and its rational rotation [rad] """

START_DENOMINATOR = 10**4
""" Denominator bound tried first for t = tan(theta / 2); raised tenfold until within tolerance """

_LAST_DENOMINATOR = 10**12
""" Beyond this bound t is used exactly as the float tan(theta / 2) gives it """

COVER_MARGIN = 1e-12
""" Extra widening of eta that absorbs float rounding of the covering computation [rad] """

_HALF_PI = math.pi / 2


@dataclass(frozen=True, slots=True, kw_only=True)
class RationalRotation:
    """A rotation by an angle whose cosine and sine are exact rationals with cos^2 + sin^2 = 1."""

    cos: Fraction
    """ Cosine of the rotation angle, exact """
    sin: Fraction
    """ Sine of the rotation angle, exact """

    def __post_init__(self) -> None:
        if not isinstance(self.cos, Fraction) or not isinstance(self.sin, Fraction):
            raise TypeError("cos and sin must be Fractions")
        if self.cos**2 + self.sin**2 != 1:
            raise ValueError(f"({self.cos}, {self.sin}) is not on the unit circle")

    @property
    def angle(self) -> float:
        """Rotation angle atan2(sin, cos) in (-pi, pi] [rad], to float precision."""
        return math.atan2(float(self.sin), float(self.cos))

    def quarter_turn(self, k: int) -> RationalRotation:
        """Return this rotation followed by ``k`` exact quarter turns (k * 90 deg)."""
        c, s = self.cos, self.sin
        for _ in range(k % 4):
            c, s = -s, c
        return RationalRotation(cos=c, sin=s)


def _from_half_tangent(t: Fraction) -> RationalRotation:
    denominator = 1 + t * t
    return RationalRotation(cos=(1 - t * t) / denominator, sin=2 * t / denominator)


def wrap_angle(angle: Angle) -> Angle:
    """Return ``angle`` (a float or an array) shifted by a multiple of 2 pi into [-pi, pi).

    The one angle wrap outside the verifier, which keeps its own.
    """
    return (angle + math.pi) % (2 * math.pi) - math.pi


def rational_rotation(theta: float, *, tolerance: float = ROTATION_TOLERANCE) -> RationalRotation:
    """Return an exact rational rotation whose angle is within ``tolerance`` of ``theta``.

    Multiples of 90 deg are exact: the angle is split into ``k`` quarter turns (done exactly) and a
    remainder r in [-45, 45] deg, and a zero remainder gives the identity. Otherwise t =
    tan(r / 2) is approximated by the best fraction with denominator at most ``START_DENOMINATOR``
    (so the coefficients stay small for the solver), and the bound is raised tenfold while the
    angle is off by more than ``tolerance``. Near directions with rational slopes of small height
    (such as 0) rational points are sparse, and larger denominators are needed there.

    Args:
        theta: The requested angle [rad]; any finite value (taken modulo 2 pi).
        tolerance: Largest accepted angle error [rad]; must be positive.

    Returns:
        The rotation; its ``angle`` differs from ``theta`` (modulo 2 pi) by at most ``tolerance``.

    Raises:
        ValueError: If ``theta`` is not finite or ``tolerance`` is not positive.
    """
    if not math.isfinite(theta):
        raise ValueError(f"angle must be finite, got {theta!r}")
    if not tolerance > 0:
        raise ValueError(f"tolerance must be positive, got {tolerance!r}")
    theta = wrap_angle(theta)
    quarters = round(theta / _HALF_PI)
    remainder = theta - quarters * _HALF_PI
    if remainder == 0:
        return RationalRotation(cos=Fraction(1), sin=Fraction(0)).quarter_turn(quarters)
    exact_t = Fraction(math.tan(remainder / 2))
    bound = START_DENOMINATOR
    while True:
        t = exact_t if bound > _LAST_DENOMINATOR else exact_t.limit_denominator(bound)
        rotation = _from_half_tangent(t).quarter_turn(quarters)
        if bound > _LAST_DENOMINATOR or abs(wrap_angle(rotation.angle - theta)) <= tolerance:
            return rotation
        bound *= 10


@dataclass(frozen=True, slots=True, kw_only=True)
class CoveringInterval:
    """A heading interval [center - eta, center + eta] whose primary heading is a rational rotation.

    It covers the interval it was built for (see :func:`covering_interval`).
    """

    rotation: RationalRotation
    """ Exact rotation by the primary heading theta_bar """
    center: float
    """ Angle of ``rotation``, on the 2 pi branch nearest the requested interval [rad] """
    eta: float
    """ Widened heading deviation; 0 for a straight interval [rad] """

    def __post_init__(self) -> None:
        if not (math.isfinite(self.eta) and 0 <= self.eta < _HALF_PI):
            raise ValueError(f"eta must lie in [0, pi/2), got {self.eta!r}")

    @property
    def lo(self) -> float:
        """Lower bound of the heading interval actually used [rad]."""
        return self.center - self.eta

    @property
    def hi(self) -> float:
        """Upper bound of the heading interval actually used [rad]."""
        return self.center + self.eta

    @property
    def is_straight(self) -> bool:
        """Whether the interval is a single heading (eta = 0)."""
        return self.eta == 0


def covering_interval(
    lo: float, hi: float, *, tolerance: float = ROTATION_TOLERANCE
) -> CoveringInterval:
    """Return the interval around a rational rotation near (lo + hi) / 2 that covers [lo, hi].

    The deviation becomes eta = (hi - lo) / 2 + |center - (lo + hi) / 2| + ``COVER_MARGIN``, so
    [center - eta, center + eta] contains [lo, hi] although the rotation's angle is not exactly the
    requested centre. A straight interval (lo == hi) keeps eta = 0: its heading moves to the
    rotation's angle, by at most ``tolerance`` (1e-7 rad by default, 1 mm of lateral drift per
    10 km driven).

    Args:
        lo: Lower heading bound [rad].
        hi: Upper heading bound [rad]; ``hi - lo`` must be below pi.
        tolerance: Largest accepted difference between the rotation and the requested centre [rad].

    Returns:
        The covering interval.

    Raises:
        ValueError: If a bound is not finite, ``hi < lo``, or the widened eta reaches pi/2.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"heading bounds must be finite, got [{lo!r}, {hi!r}]")
    if hi < lo:
        raise ValueError(f"heading interval [{lo!r}, {hi!r}] has hi < lo")
    requested = (lo + hi) / 2
    rotation = rational_rotation(requested, tolerance=tolerance)
    turns = round((requested - rotation.angle) / (2 * math.pi))
    center = rotation.angle + turns * 2 * math.pi
    if lo == hi:
        return CoveringInterval(rotation=rotation, center=center, eta=0.0)
    margin = COVER_MARGIN
    eta = (hi - lo) / 2 + abs(center - requested) + margin
    while center - eta > lo or center + eta < hi:  # float rounding beyond the margin: never seen
        margin *= 2
        eta = (hi - lo) / 2 + abs(center - requested) + margin
    if eta >= _HALF_PI:
        raise ValueError(
            f"heading interval [{lo!r}, {hi!r}] widens to eta = {eta!r} >= pi/2; split it"
        )
    return CoveringInterval(rotation=rotation, center=center, eta=eta)
