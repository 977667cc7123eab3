"""The rational constants of Construction 2 for one heading interval, each rounded safely.

Every irrational number the encoding needs (tan, sin, the bounding-box extremes) enters z3 as a
rational. A constant that limits the vehicle is rounded so that the limit becomes stricter; a
constant that bounds a quantity is rounded so that the bound becomes looser (still valid):

========================  ==========================================  ==================
constant                  used in                                     safe direction
========================  ==========================================  ==================
``cos``, ``sin``          Construction 1 rotation                     exact (rational
                                                                      point on the circle)
``tan_eta``               Phi_H: |Y'_k| <= X'_k tan(eta)              down (narrower cone)
``min_dx``                Phi_valid: X'_k >= 2(n-1) L tan(eta)/tan(d) up (faster minimum)
``tan_half_eta``          Phi_v: v^u >= (X' + tan(eta/2)|Y'|) / D     up (looser upper
                                                                      speed bound)
``sec_eta``               scene atoms' speed bound X' / (D cos(eta))  up (looser upper
                                                                      speed bound)
``acc_factor``            Phi_acc: |acc| <= f |Y''| / D^2             up (f = 1 for
                                                                      ``paper``, sin(eta)
                                                                      for ``tight``)
``box``                   Phi_BB: outer bounding box over I           outward
``inner``                 lower bound of max x etc. over I (atoms)    inward
========================  ==========================================  ==================

``min_dx`` is computed from the already rounded ``tan_eta``: Lemma 2 bounds |Y''| with the cone
that Phi_H actually enforces, so the rounded cone is the right one to use; ``tan(delta_max)`` is
rounded down in it, which makes ``min_dx`` larger.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from tscenv.geometry.body import inner_box_rational, outer_box_rational
from tscenv.geometry.rational import sec_up, sin_up, tan_down, tan_up
from tscenv.geometry.rotation import covering_interval
from tscenv.spec.config import EncodingConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams

RESOLUTION = 10**9
""" Denominator to which derived constants are rounded (1e-9 of their unit) """

HEADING_SLACK = 1e-7
""" Widening of a curved interval's eta [rad], so that its cone, tan(eta) rounded down, still
contains the interval the user asked for: two intervals that meet at a heading (0 and [0, 45])
must both admit it, or no slice could pass from one to the other. Headings may therefore exceed
a curved interval by up to this angle (6e-6 deg) """


@dataclass(frozen=True, slots=True, kw_only=True)
class IntervalConstants:
    """Rational constants of Construction 2 for one actor, heading interval and degree."""

    interval: HeadingInterval
    """ The interval the user asked for """
    cos: Fraction
    """ cos of the rational primary heading (exact) """
    sin: Fraction
    """ sin of the rational primary heading (exact) """
    lo: float
    """ Lower bound of the heading interval actually encoded (covers ``interval``) [rad] """
    hi: float
    """ Upper bound of the heading interval actually encoded [rad] """
    straight: bool
    """ Whether eta = 0 (a straight slice, on which speed may change) """
    tan_eta: Fraction
    """ tan(eta) rounded down (Phi_H's cone) """
    tan_half_eta: Fraction
    """ tan(eta / 2) rounded up (Phi_v's upper speed bound) """
    sec_eta: Fraction
    """ 1 / cos(eta) rounded up: |p'| <= X' / cos(eta) in the cone, the upper speed bound of the
    scene atoms and features, a linear function of the trajectory (class keys) """
    min_dx: Fraction
    """ Least X'_k on a curved slice, 2(n-1) L tan_eta / tan(delta_max) rounded up [m] """
    acc_factor: Fraction
    """ Factor f of |acc| <= f |Y''| / D^2 on curved slices, rounded up """
    box: tuple[Fraction, Fraction, Fraction, Fraction]
    """ Outer bounding box (xmin, xmax, ymin, ymax) of the body over the interval [m] """
    inner: tuple[Fraction, Fraction, Fraction, Fraction]
    """ Box (xmin, xmax, ymin, ymax) the body's AABB reaches at every heading of it [m] """

    @property
    def degrees(self) -> tuple[float, float]:
        """The encoded interval in degrees, as a concrete scenario records it."""
        return (math.degrees(self.lo), math.degrees(self.hi))


def interval_constants(
    params: VehicleParams, interval: HeadingInterval, config: EncodingConfig
) -> IntervalConstants:
    """Compute the safely rounded constants of Construction 2 for ``interval``.

    Args:
        params: The actor's dimensions and limits.
        interval: The heading interval as the user asked for it.
        config: Degree and acceleration bound.

    Returns:
        The constants; the encoded interval covers ``interval`` (DESIGN.md, primary headings).
    """
    cover = covering_interval(interval.lo, interval.hi)
    straight = cover.eta == 0.0
    n = config.degree
    eta = 0.0 if straight else cover.eta + HEADING_SLACK
    lo, hi = cover.center - eta, cover.center + eta
    if straight:
        tan_eta = tan_half = min_dx = acc_factor = Fraction(0)
        sec_eta = Fraction(1)
    else:
        tan_eta = tan_down(eta)
        tan_half = tan_up(eta / 2.0)
        sec_eta = sec_up(eta)
        exact_min = (
            2 * (n - 1) * Fraction(params.wheelbase) * tan_eta / tan_down(params.max_steering)
        )
        min_dx = Fraction(math.ceil(exact_min * RESOLUTION), RESOLUTION)
        acc_factor = Fraction(1) if config.acc_bound == "paper" else min(Fraction(1), sin_up(eta))
    return IntervalConstants(
        interval=interval,
        cos=cover.rotation.cos,
        sin=cover.rotation.sin,
        lo=lo,
        hi=hi,
        straight=straight,
        tan_eta=tan_eta,
        tan_half_eta=tan_half,
        sec_eta=sec_eta,
        min_dx=min_dx,
        acc_factor=acc_factor,
        box=outer_box_rational(params, lo, hi),
        inner=inner_box_rational(params, lo, hi),
    )
