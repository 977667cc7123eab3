"""Safe rational rounding of irrational constants (tan, sin, cos, bounding-box extremes).

Every irrational constant enters the solver as a ``Fraction`` on a grid of ``1 / RESOLUTION``,
rounded in the direction that is safe for the constraint it appears in (DESIGN.md, "The encoding").
The float ``x`` handed to :func:`round_up` or :func:`round_down` is taken to approximate some real
value ``v`` (``tan`` of a float angle, say); the result bounds ``v`` itself, not only ``x``.

Why the margin is enough. A float result of ``math.sin``, ``math.cos`` or ``math.tan`` (the
platform's C libm) is within a few units in the last place (ulps) of the exact value at the float
argument; glibc's table of known maximum errors lists at most a couple of ulps for these doubles.
One ulp of a normal double ``y`` is at most ``|y| * 2**-52``, so the relative margin
``|x| * 2**-40`` is 4096 ulps, three orders of magnitude more than any libm error. Zero and
subnormal results have ulps of at most ``2**-1074``, which the absolute margin ``2**-60`` covers.

A value computed by a short float expression (a few products and sums, such as
``a cos t - b sin t``) is off by a few ulps of its *operands*, which can dwarf an ulp of a result
that cancels towards zero. The ``scale`` argument names the operands' magnitude, and the margin
becomes ``(|x| + scale) * 2**-40 + 2**-60``.

After widening, the value is rounded outward to the ``1e-9`` grid, which keeps the bound on the
safe side and adds at most ``1e-9``: for moderate magnitudes (``|x| + scale < 1000``) the result is
within ``2e-9`` of the true value.

The trigonometric helpers bound the function at the float argument as given (``math.radians(45)``
is not exactly pi/4; the bound is for the float). They return the exact value where the function is
rational at a float argument (``tan(0) = sin(0) = 0``, ``cos(0) = 1``), and clamp sine and cosine
bounds to ``[-1, 1]``.
"""

from __future__ import annotations

import math
from fractions import Fraction

RESOLUTION = 10**9
""" Denominator of every rounded constant: the grid step is 1e-9 """

RELATIVE_MARGIN = Fraction(1, 2**40)
""" Widening relative to the magnitude of the float and its operands (4096 ulps) """

ABSOLUTE_MARGIN = Fraction(1, 2**60)
""" Widening that covers results at or near zero """

_ONE = Fraction(1)


def _margin(x: float, scale: float) -> Fraction:
    if not math.isfinite(x):
        raise ValueError(f"cannot round a non-finite value {x!r}")
    if not math.isfinite(scale) or scale < 0:
        raise ValueError(f"scale must be a finite non-negative magnitude, got {scale!r}")
    return (abs(Fraction(x)) + Fraction(scale)) * RELATIVE_MARGIN + ABSOLUTE_MARGIN


def round_up(x: float, *, scale: float = 0.0) -> Fraction:
    """Return a rational on the 1e-9 grid that is >= the real value the float ``x`` approximates.

    Args:
        x: A float within a few ulps of some real value (of itself, and of operands of magnitude
            up to ``scale``).
        scale: Magnitude of the operands ``x`` was computed from, when cancellation may have made
            ``x`` much smaller than them; 0 for a single correctly-rounded-ish libm result.

    Returns:
        ``ceil((x + margin) * RESOLUTION) / RESOLUTION``, computed exactly.

    Raises:
        ValueError: If ``x`` or ``scale`` is not finite, or ``scale`` is negative.
    """
    margin = _margin(x, scale)
    widened = Fraction(x) + margin
    return Fraction(math.ceil(widened * RESOLUTION), RESOLUTION)


def round_down(x: float, *, scale: float = 0.0) -> Fraction:
    """Return a rational on the 1e-9 grid that is <= the real value the float ``x`` approximates.

    Args:
        x: A float within a few ulps of some real value (of itself, and of operands of magnitude
            up to ``scale``).
        scale: Magnitude of the operands ``x`` was computed from (see :func:`round_up`).

    Returns:
        ``floor((x - margin) * RESOLUTION) / RESOLUTION``, computed exactly.

    Raises:
        ValueError: If ``x`` or ``scale`` is not finite, or ``scale`` is negative.
    """
    margin = _margin(x, scale)
    widened = Fraction(x) - margin
    return Fraction(math.floor(widened * RESOLUTION), RESOLUTION)


def tan_up(a: float) -> Fraction:
    """Return a rational >= tan(a) for the float angle ``a`` [rad]; exactly 0 at 0."""
    if a == 0:
        return Fraction(0)
    return round_up(math.tan(a))


def tan_down(a: float) -> Fraction:
    """Return a rational <= tan(a) for the float angle ``a`` [rad]; exactly 0 at 0."""
    if a == 0:
        return Fraction(0)
    return round_down(math.tan(a))


def sin_up(a: float) -> Fraction:
    """Return a rational >= sin(a), at most 1, for the float angle ``a`` [rad]; exactly 0 at 0."""
    if a == 0:
        return Fraction(0)
    return min(round_up(math.sin(a)), _ONE)


def sin_down(a: float) -> Fraction:
    """Return a rational <= sin(a), at least -1, for the float angle ``a`` [rad]; exactly 0 at 0."""
    if a == 0:
        return Fraction(0)
    return max(round_down(math.sin(a)), -_ONE)


def cos_up(a: float) -> Fraction:
    """Return a rational >= cos(a), at most 1, for the float angle ``a`` [rad]; exactly 1 at 0."""
    if a == 0:
        return _ONE
    return min(round_up(math.cos(a)), _ONE)


def cos_down(a: float) -> Fraction:
    """Return a rational <= cos(a), at least -1, for the float angle ``a`` [rad]; exactly 1 at 0."""
    if a == 0:
        return _ONE
    return max(round_down(math.cos(a)), -_ONE)


def sec_up(a: float) -> Fraction:
    """Return a rational >= 1 / cos(a) for a float angle with |a| < pi / 2 [rad]; 1 at 0.

    Raises:
        ValueError: cos(a) is not safely positive.
    """
    low = cos_down(a)
    if low <= 0:
        raise ValueError(f"1 / cos({a!r}) has no positive bound: |a| must be below pi / 2")
    return _ONE / low
