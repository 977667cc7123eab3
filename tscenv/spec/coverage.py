"""Coverage features: the projection whose joint value is a concrete scenario's class key.

A feature is written as text, in a scenario's ``coverage:`` list or on the command line
(``--feature``):

- ``scenes``: the scene of every slice;
- ``headings(ACTOR)``: the heading interval the encoding chose for ACTOR on every slice;
- ``reverse(ACTOR)``: ACTOR's driving direction on every slice;
- ``lane(ACTOR)@T``: the lanes or regions of the road containing ACTOR's reference point (rear
  axle) at T seconds (a slice boundary, or ``end``): on straight and parking roads the lanes,
  on a crossing its in/out lanes and the crossing box;
- ``EXPR in LO:HI:WIDTH``: a linear expression over timed attributes, in bins of WIDTH from LO
  to HI (values below LO and from HI on fall in two open bins), e.g. ``other.v@0 in 0:40:2`` or
  ``other.rear@0 - ego.front@0 in 0:100:5``.

Two scenarios are distinct when their class keys differ, i.e. some feature takes another value.
Without a ``coverage:`` list the features are the scenes, and the heading intervals and (for
actors that may reverse) the driving directions of every moving actor.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from tscenv.errors import SpecError
from tscenv.spec.scene import Linear, parse_atom

FeatureKind = Literal["scenes", "headings", "reverse", "lane", "bins"]

_ACTOR_FEATURE = re.compile(r"\s*(headings|reverse)\s*\(\s*([A-Za-z_]\w*)\s*\)\s*\Z")
_LANE_FEATURE = re.compile(r"\s*lane\s*\(\s*([A-Za-z_]\w*)\s*\)\s*@\s*(\S+)\s*\Z")
_BINS = re.compile(r"(.+?)\s+in\s+(\S+)\s*\Z")

FORMS = (
    "scenes, headings(ACTOR), reverse(ACTOR), lane(ACTOR)@T, or EXPR in LO:HI:WIDTH "
    "(e.g. 'other.v@0 in 0:40:2')"
)
""" The feature forms, for error messages """


@dataclass(frozen=True, slots=True)
class Feature:
    """One coverage feature (module doc)."""

    kind: FeatureKind
    text: str
    """ The feature as written (normalised spaces); its name in class keys and ``features`` """
    actor: str | None = None
    """ The actor of ``headings``, ``reverse`` and ``lane`` """
    time: float | None = None
    """ Time of ``lane`` [s] (``math.inf``: the end) """
    expr: Linear | None = None
    """ The expression of ``bins``: ``sum(terms) + constant`` """
    lo: float = 0.0
    """ Lower end of the first bin of ``bins`` """
    hi: float = 0.0
    """ Upper end of the last bin of ``bins`` """
    width: float = 0.0
    """ Bin width of ``bins`` """

    def edges(self) -> list[float]:
        """Return the bin edges lo, lo + width, ..., hi of a ``bins`` feature."""
        return range_edges(self.lo, self.hi, self.width)


def range_edges(lo: float, hi: float, step: float) -> list[float]:
    """Return lo, lo + step, ..., hi for a range that :func:`parse_range` accepted."""
    n = round((hi - lo) / step)
    return [lo + k * step for k in range(n)] + [hi]


def parse_range(text: str) -> tuple[float, float, float]:
    """Parse ``LO:HI:STEP`` (numbers, LO < HI, STEP > 0, HI - LO a multiple of STEP).

    Raises:
        SpecError: The text is not such a range.
    """
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, step = (float(p) for p in parts)
    except ValueError:
        raise SpecError(
            f"{text!r} is not a range LO:HI:STEP of three numbers, e.g. 0:40:2"
        ) from None
    if not all(math.isfinite(v) for v in (lo, hi, step)) or step <= 0 or hi <= lo:
        raise SpecError(f"range {text!r} needs LO < HI and STEP > 0, e.g. 0:40:2")
    count = (hi - lo) / step
    if abs(count - round(count)) > 1e-9 * max(1.0, count):
        raise SpecError(f"range {text!r}: HI - LO must be a multiple of STEP")
    if round(count) > 10_000:
        raise SpecError(f"range {text!r} has {round(count)} bins; at most 10000")
    return lo, hi, step


def parse_expression(text: str, quantities: Mapping[str, Linear] | None = None) -> Linear:
    """Parse a linear expression over timed attributes (``other.rear@0 - ego.front@0``).

    Named ``quantities`` may stand for their expressions, with a time: ``gap@0``.

    Raises:
        SpecError: The text is not such an expression.
    """
    if any(op in text for op in (">", "<", "=")):
        raise SpecError(f"{text!r} must be an expression, not a relation (no >=, <=, ==)")
    atom = parse_atom(f"{text} >= 0", timed=True, quantities=quantities)
    assert isinstance(atom, Linear)
    return Linear(atom.terms, atom.constant, atom.op, text.strip())


def parse_feature(
    text: str,
    actors: tuple[str, ...],
    *,
    end_time: float | None = None,
    slice_duration: float | None = None,
    quantities: Mapping[str, Linear] | None = None,
) -> Feature:
    """Parse one feature (module doc), checking its actors and times.

    Args:
        text: The feature text.
        actors: The scenario's actor names.
        end_time: The latest time of the scenario [s] (the max slices times the duration).
        slice_duration: The slice duration [s]; times must be multiples of it.
        quantities: The scenario's named quantities, usable in binned expressions (``gap@0``).

    Raises:
        SpecError: The text is no feature, names an unknown actor or a time after the end.
    """
    if not isinstance(text, str) or not text.strip():
        raise SpecError(f"a feature must be a non-empty string: {FORMS}")
    norm = " ".join(text.split())

    def known(actor: str) -> str:
        if actor not in actors:
            raise SpecError(
                f"unknown actor {actor!r} in feature {norm!r}; actors: {', '.join(actors)}"
            )
        return actor

    def check_time(t: float) -> None:
        if not math.isfinite(t):
            return
        if end_time is not None and t > end_time + 1e-9:
            raise SpecError(f"time {t:g} s in feature {norm!r} is after the end ({end_time:g} s)")
        if slice_duration is not None:
            k = t / slice_duration
            if abs(k - round(k)) > 1e-9:
                raise SpecError(
                    f"time {t:g} s in feature {norm!r} is not a slice boundary: use a multiple "
                    f"of the slice duration {slice_duration:g} s, or 'end'"
                )

    if norm == "scenes":
        return Feature("scenes", norm)
    m = _ACTOR_FEATURE.match(norm)
    if m:
        kind: FeatureKind = "headings" if m.group(1) == "headings" else "reverse"
        return Feature(kind, norm, actor=known(m.group(2)))
    m = _LANE_FEATURE.match(norm)
    if m:
        stamp = m.group(2)
        try:
            t = math.inf if stamp == "end" else float(stamp)
        except ValueError:
            raise SpecError(
                f"time {stamp!r} in feature {norm!r} must be seconds or 'end'"
            ) from None
        if t < 0 or math.isnan(t):
            raise SpecError(f"time {stamp!r} in feature {norm!r} must be >= 0")
        check_time(t)
        return Feature("lane", norm, actor=known(m.group(1)), time=t)
    m = _BINS.match(norm)
    if m:
        expr = parse_expression(m.group(1), quantities)
        for term in expr.terms:
            known(term.actor)
            if term.time is not None:
                check_time(term.time)
        lo, hi, width = parse_range(m.group(2))
        return Feature("bins", norm, expr=expr, lo=lo, hi=hi, width=width)
    raise SpecError(f"{norm!r} is not a feature; features are {FORMS}")


def default_features(moving: tuple[str, ...], reversing: tuple[str, ...]) -> tuple[Feature, ...]:
    """Return the default projection: scenes, every moving actor's headings, reverse flags."""
    out = [Feature("scenes", "scenes")]
    out += [Feature("headings", f"headings({a})", actor=a) for a in moving]
    out += [Feature("reverse", f"reverse({a})", actor=a) for a in reversing]
    return tuple(out)
