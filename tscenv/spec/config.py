"""Tunables of the encoding and of the solver, as frozen dataclasses validated on construction."""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from typing import Literal, get_args

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_DEGREE, MAX_SIBLINGS, over_limit

AccBound = Literal["paper", "tight"]
Continuity = Literal["C1", "C2"]


def choice_problem(value: object, choices: Collection[str]) -> str | None:
    """Why ``value`` is none of ``choices`` (``must be 'paper' or 'tight', got ...``), or None."""
    if value in choices:
        return None
    return f"must be {' or '.join(repr(c) for c in choices)}, got {value!r}"


MAX_KEY_MARGIN = 0.1
""" Largest class-key margin accepted [m, m/s]: a wider band excludes visible motion """


@dataclass(frozen=True, slots=True, kw_only=True)
class EncodingConfig:
    """How trajectories are encoded (section 4 of the paper, with DESIGN.md's corrections)."""

    degree: int = 2
    """ Bezier degree n of every slice (n >= 2) """
    acc_bound: AccBound = "tight"
    """ Bound on |acc| on curved slices: ``paper`` |Y''|/D^2, or ``tight`` sin(eta)|Y''|/D^2 """
    continuity: Continuity = "C1"
    """ Across slice boundaries: ``C1`` (the paper; curvature, hence steering, may jump) or
    ``C2`` (second derivatives equal too, so curvature and steering are continuous; degree >= 3) """
    steering_rate_max: float | None = None
    """ Bound on |d(steering angle)/dt| of every moving actor [rad/s]; needs ``C2`` (None: none) """
    turn_speed_min: float = 2.0
    """ With ``steering_rate_max``: the least speed along a curved slice's axis [m/s], which
    makes the rate bound linear (curvature changes fastest at low speed) """
    key_margin: float = 1e-5
    """ Class-key margin [m, m/s]: a condition the encoding reads as false (a scene on a slice,
    a narrower heading interval, a bin of a feature) is violated by at least this much, so that
    the labels and the class key are functions of the trajectory, decided alike by a checker
    reading floats (``docs/encoding.md``) """

    def __post_init__(self) -> None:
        self._check_degree()
        self._check_choices()
        self._check_continuity()
        self._check_margins()

    def _check_degree(self) -> None:
        """The degree is an integer from 2 to MAX_DEGREE."""
        if not isinstance(self.degree, int) or isinstance(self.degree, bool) or self.degree < 2:
            raise SpecError(f"must be an integer >= 2, got {self.degree!r}", key="degree")
        if self.degree > MAX_DEGREE:
            raise SpecError(
                over_limit(f"degree {self.degree}", MAX_DEGREE, "MAX_DEGREE"), key="degree"
            )

    def _check_choices(self) -> None:
        """``acc_bound`` and ``continuity`` are among their choices."""
        for key, choices in (("acc_bound", AccBound), ("continuity", Continuity)):
            problem = choice_problem(getattr(self, key), get_args(choices))
            if problem:
                raise SpecError(problem, key=key)

    def _check_continuity(self) -> None:
        """C2 has a degree of 3 or more; a steering-rate bound is valid (and has C2)."""
        if self.continuity == "C2" and self.degree < 3:
            raise SpecError(
                f"C2 needs degree >= 3 (a quadratic slice has a constant second derivative, so C2 "
                f"would make the whole trajectory one parabola), got degree {self.degree}; "
                "add 'degree: 3'",
                key="continuity",
            )
        if self.steering_rate_max is not None:
            self._check_steering_rate(self.steering_rate_max)

    def _check_margins(self) -> None:
        """``turn_speed_min`` is positive and ``key_margin`` lies in (0, MAX_KEY_MARGIN]."""
        if not self.turn_speed_min > 0 or not math.isfinite(self.turn_speed_min):
            raise SpecError(
                f"must be a positive number, got {self.turn_speed_min!r}", key="turn_speed_min"
            )
        if not 0 < self.key_margin <= MAX_KEY_MARGIN:
            raise SpecError(
                f"must be a number in (0, {MAX_KEY_MARGIN:g}], got {self.key_margin!r}",
                key="key_margin",
            )

    def _check_steering_rate(self, rate: float) -> None:
        """A steering-rate bound is a positive number, and needs C2 continuity."""
        if not rate > 0 or not math.isfinite(rate):
            raise SpecError(f"must be a positive number, got {rate!r}", key="steering_rate_max_deg")
        if self.continuity != "C2":
            raise SpecError(
                "a steering-rate bound needs 'continuity: C2' (with C1 the steering angle "
                "jumps at slice boundaries, an infinite rate)",
                key="steering_rate_max_deg",
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class SolverConfig:
    """Knobs of one solver run."""

    seed: int = 0
    """ z3 random seed: the same seed gives the same models """
    timeout: float = 60.0
    """ Wall-clock limit per check [s]; reaching it raises SolverTimeout, never 'unsat' """
    quick_checks: bool = False
    """ Enumeration: checks after the first without arithmetic bound propagation, under a work
    budget (``tscenv.solve.solver.QuickChecker``). About 1.4 times the models per second on
    the overtaking, as complete and deterministic, but another search: the library of a seed
    differs from the default one (which the default environment libraries are made with) """

    siblings: int = 0
    """ Enumeration: after each model, up to this many more classes from its convex cell, on a
    small solver of their own (``tscenv.solve.cell``): the same scenes, scene timing and heading
    labels, other speeds, gaps and lanes over time. Several times the models per second, as
    sound and deterministic; another library than the default 0 (which the environment
    libraries are made with) """

    blends: int = 0
    """ Enumeration, with siblings: after each cell's siblings, up to this many more classes
    blended from the cell's models, convex combinations that need no check
    (``tscenv.solve.blend``): the same scenes and scene timing, speeds, gaps and lanes over
    time between the models' """

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise SpecError(f"must be a non-negative integer, got {self.seed!r}", key="seed")
        for key, value in (("siblings", self.siblings), ("blends", self.blends)):
            if (
                not isinstance(value, int)
                or isinstance(value, bool)
                or not 0 <= value <= MAX_SIBLINGS
            ):
                raise SpecError(
                    f"must be an integer from 0 to {MAX_SIBLINGS}, got {value!r}", key=key
                )
        if self.blends and not self.siblings:
            raise SpecError(
                f"blends mix a cell's models: {self.blends} blends need siblings (give "
                "--siblings K with K >= 1 as well)",
                key="blends",
            )
        if not self.timeout > 0:
            raise SpecError(f"must be positive, got {self.timeout!r}", key="timeout")

    @property
    def timeout_ms(self) -> int:
        """The timeout in whole milliseconds, as z3 takes it."""
        return max(1, round(self.timeout * 1000))
