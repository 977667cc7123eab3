"""Coverage features: the projection whose joint value is a concrete scenario's class key.

A feature is written as text, in a scenario's ``coverage:`` list or on the command line
(``--feature``):

- ``scenes``: the scene of every slice;
- ``headings(ACTOR)``: the heading interval the encoding chose for ACTOR on every slice;
- ``reverse(ACTOR)``: ACTOR's driving direction on every slice;
- ``lane(ACTOR)@T``: the lanes or regions of the road containing ACTOR's reference point (rear
  axle) at T seconds (a slice boundary, or ``end``): on straight and parking roads the lanes
  (and bays), on a crossing its in/out lanes and the crossing box;
- ``lanes(ACTOR)``: the same at every slice boundary, from t = 0 to the end: when ACTOR changes
  lanes;
- ``EXPR in LO:HI:WIDTH``: a linear expression over timed attributes, in bins of WIDTH from LO
  to HI (values below LO and from HI on fall in two open bins), e.g. ``other.v@0 in 0:40:2`` or
  ``other.rear@0 - ego.front@0 in 0:100:5``.

Two scenarios are distinct when their class keys differ, i.e. some feature takes another value.
Every feature is a function of the trajectory (``docs/encoding.md``, class keys), so distinct
keys mean distinct motion. Without a ``coverage:`` list the features are
:func:`default_features`: the scene timing, the driving directions of actors that may reverse,
and the initial speeds, gaps and named quantities in bins.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, Literal

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_BINS, MAX_MAGNITUDE, over_limit
from tscenv.spec.scene import Linear, slice_boundary
from tscenv.spec.scene_parser import parse_atom

_ACTOR_FEATURE = re.compile(r"\s*(headings|reverse|lanes)\s*\(\s*([A-Za-z_]\w*)\s*\)\s*\Z")
_LANE_FEATURE = re.compile(r"\s*lane\s*\(\s*([A-Za-z_]\w*)\s*\)\s*@\s*(\S+)\s*\Z")
_BINS = re.compile(r"(.+?)\s+in\s+(\S+)\s*\Z")

FORMS = (
    "scenes, headings(ACTOR), reverse(ACTOR), lanes(ACTOR), lane(ACTOR)@T, or EXPR in LO:HI:WIDTH "
    "(e.g. 'other.v@0 in 0:40:2')"
)
""" The feature forms, for error messages """


@dataclass(frozen=True, slots=True)
class _Named:
    text: str
    """ The feature as written (normalised spaces); its name in class keys and ``features`` """


@dataclass(frozen=True, slots=True)
class _OfActor(_Named):
    actor: str
    """ The actor it is about """


@dataclass(frozen=True, slots=True)
class ScenesFeature(_Named):
    """``scenes``: the scene of every slice."""

    kind: ClassVar[Literal["scenes"]] = "scenes"


@dataclass(frozen=True, slots=True)
class HeadingsFeature(_OfActor):
    """``headings(ACTOR)``: the heading interval of ACTOR on every slice."""

    kind: ClassVar[Literal["headings"]] = "headings"


@dataclass(frozen=True, slots=True)
class ReverseFeature(_OfActor):
    """``reverse(ACTOR)``: ACTOR's driving direction on every slice."""

    kind: ClassVar[Literal["reverse"]] = "reverse"


@dataclass(frozen=True, slots=True)
class LanesFeature(_OfActor):
    """``lanes(ACTOR)``: the lanes or regions containing ACTOR at every slice boundary."""

    kind: ClassVar[Literal["lanes"]] = "lanes"


@dataclass(frozen=True, slots=True)
class LaneFeature(_OfActor):
    """``lane(ACTOR)@T``: the lanes or regions containing ACTOR at one time."""

    time: float
    """ The time [s] (``math.inf``: the end) """
    kind: ClassVar[Literal["lane"]] = "lane"


@dataclass(frozen=True, slots=True)
class BinsFeature(_Named):
    """``EXPR in LO:HI:WIDTH``: a linear expression at given times, in bins."""

    expr: Linear
    """ The expression: ``sum(terms) + constant`` """
    lo: float
    """ Lower end of the first bin """
    hi: float
    """ Upper end of the last bin """
    width: float
    """ Bin width """
    kind: ClassVar[Literal["bins"]] = "bins"

    def edges(self) -> list[float]:
        """Return the bin edges lo, lo + width, ..., hi."""
        return range_edges(self.lo, self.hi, self.width)


Feature = (
    ScenesFeature | HeadingsFeature | ReverseFeature | LanesFeature | LaneFeature | BinsFeature
)
""" One coverage feature (module doc): a class per kind, told apart by ``kind`` """


_ACTOR_FEATURES: dict[str, type[HeadingsFeature | ReverseFeature | LanesFeature]] = {
    "headings": HeadingsFeature,
    "reverse": ReverseFeature,
    "lanes": LanesFeature,
}
""" The features of one actor, by the name they are written with """


def range_edges(lo: float, hi: float, step: float) -> list[float]:
    """Return lo, lo + step, ..., hi for a range that :func:`parse_range` accepted."""
    n = round((hi - lo) / step)
    return [lo + k * step for k in range(n)] + [hi]


def parse_range(text: str) -> tuple[float, float, float]:
    """Parse ``LO:HI:STEP`` (numbers, LO < HI, STEP > 0, HI - LO a multiple of STEP).

    Raises:
        SpecError: The text is not such a range.
    """
    lo, hi, step = _range_numbers(text)
    _check_range_bounds(text, lo, hi, step)
    _check_range_bins(text, (hi - lo) / step)
    return lo, hi, step


def _range_numbers(text: str) -> tuple[float, float, float]:
    """The three numbers of ``LO:HI:STEP``, unchecked."""
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, step = (float(p) for p in parts)
    except ValueError:
        raise SpecError(
            f"{text!r} is not a range LO:HI:STEP of three numbers, e.g. 0:40:2"
        ) from None
    return lo, hi, step


def _check_range_bounds(text: str, lo: float, hi: float, step: float) -> None:
    """The range's numbers are finite, LO < HI, STEP > 0, and LO and HI within MAX_MAGNITUDE."""
    if not all(math.isfinite(v) for v in (lo, hi, step)) or step <= 0 or hi <= lo:
        raise SpecError(f"range {text!r} needs LO < HI and STEP > 0, e.g. 0:40:2")
    if max(abs(lo), abs(hi)) > MAX_MAGNITUDE:
        raise SpecError(
            f"range {text!r}: " + over_limit("", MAX_MAGNITUDE, "MAX_MAGNITUDE").lstrip()
        )


def _check_range_bins(text: str, count: float) -> None:
    """The range's ``count`` of steps is a whole number of at most MAX_BINS bins."""
    if not math.isfinite(count) or count > MAX_BINS + 1:
        raise SpecError(over_limit(f"range {text!r} with {count:.3g} bins", MAX_BINS, "MAX_BINS"))
    if abs(count - round(count)) > 1e-9 * max(1.0, count):
        raise SpecError(f"range {text!r}: HI - LO must be a multiple of STEP")
    if round(count) > MAX_BINS:
        raise SpecError(
            over_limit(f"range {text!r} with {round(count)} bins", MAX_BINS, "MAX_BINS")
        )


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
    f = _FeatureText(" ".join(text.split()), actors, end_time, slice_duration)
    if f.norm == "scenes":
        return ScenesFeature(f.norm)
    m = _ACTOR_FEATURE.match(f.norm)
    if m:
        return _ACTOR_FEATURES[m.group(1)](f.norm, f.known(m.group(2)))
    m = _LANE_FEATURE.match(f.norm)
    if m:
        t = f.lane_time(m.group(2))
        return LaneFeature(f.norm, f.known(m.group(1)), t)
    m = _BINS.match(f.norm)
    if m:
        return _bins_feature(f, m.group(1), m.group(2), quantities)
    raise SpecError(f"{f.norm!r} is not a feature; features are {FORMS}")


def _bins_feature(
    f: _FeatureText, expression: str, bins: str, quantities: Mapping[str, Linear] | None
) -> BinsFeature:
    """``EXPR in LO:HI:WIDTH``, its actors known and its times checked."""
    expr = parse_expression(expression, quantities)
    for term in expr.terms:
        f.known(term.actor)
        if term.time is not None:
            f.check_time(term.time)
    lo, hi, width = parse_range(bins)
    return BinsFeature(f.norm, expr, lo, hi, width)


@dataclass(frozen=True, slots=True)
class _FeatureText:
    """A feature's text (white space folded) and what its actors and times are checked against."""

    norm: str
    actors: tuple[str, ...]
    end_time: float | None
    slice_duration: float | None

    def known(self, actor: str) -> str:
        """``actor``, one of the scenario's."""
        if actor not in self.actors:
            known = ", ".join(self.actors)
            raise SpecError(f"unknown actor {actor!r} in feature {self.norm!r}; actors: {known}")
        return actor

    def lane_time(self, stamp: str) -> float:
        """The time of ``lane(ACTOR)@T``: seconds >= 0 at a slice boundary, or ``end`` (inf)."""
        try:
            t = math.inf if stamp == "end" else float(stamp)
        except ValueError:
            raise SpecError(
                f"time {stamp!r} in feature {self.norm!r} must be seconds or 'end'"
            ) from None
        if t < 0 or math.isnan(t):
            raise SpecError(f"time {stamp!r} in feature {self.norm!r} must be >= 0")
        self.check_time(t)
        return t

    def check_time(self, t: float) -> None:
        """A finite ``t`` is a slice boundary no later than the end."""
        if not math.isfinite(t):
            return
        if self.end_time is not None and t > self.end_time + 1e-9:
            raise SpecError(
                f"time {t:g} s in feature {self.norm!r} is after the end ({self.end_time:g} s)"
            )
        if self.slice_duration is not None and slice_boundary(t, self.slice_duration) is None:
            raise SpecError(
                f"time {t:g} s in feature {self.norm!r} is not a slice boundary: use a multiple "
                f"of the slice duration {self.slice_duration:g} s, or 'end'"
            )


SPEED_BIN = 2.0
""" Width of the default features' speed bins [m/s] """

GAP_BIN = 10.0
""" Width of the default features' gap and length bins [m] """


@dataclass(frozen=True, slots=True, kw_only=True)
class DefaultInputs:
    """What the default projection is made of, read off a scenario (``ScenarioSpec.features``)."""

    moving: tuple[str, ...]
    """ The moving actors, in order """
    reversing: tuple[str, ...] = ()
    """ The actors that may drive backwards """
    speed_ranges: Mapping[str, tuple[float, float]]
    """ Per moving actor, the range its speed at t = 0 can take [m/s] """
    x_range: tuple[float, float]
    """ The road's extent along x [m] """
    y_range: tuple[float, float]
    """ The road's extent along y [m] """
    quantities: Mapping[str, Linear]
    """ The named quantities """


def default_features(inputs: DefaultInputs) -> tuple[Feature, ...]:
    """Return the default projection (``docs/scenario-language.md``, class keys).

    What the vehicles do, as a person comparing two plots would tell them apart: the scene of
    every slice (scene timing), every moving actor's lane at every slice boundary
    (``lanes(A)``), the driving direction of every actor that may reverse, and the quantities a
    test engineer varies at t = 0: every moving actor's speed in :data:`SPEED_BIN` bins over its
    speed range, every named quantity in :data:`GAP_BIN` bins (:data:`SPEED_BIN` for one of
    speeds only) over the range the road allows, and the longitudinal offset ``B.x@0 - A.x@0``
    of every pair of moving actors that no named quantity already measures (one that subtracts
    one actor's x, front or rear from the other's), in :data:`GAP_BIN` bins.
    """
    out: list[Feature] = [ScenesFeature("scenes")]
    out += [LanesFeature(f"lanes({a})", a) for a in inputs.moving]
    out += [ReverseFeature(f"reverse({a})", a) for a in inputs.reversing]
    texts = [f"{a}.v@0 in {_bins(*inputs.speed_ranges[a], SPEED_BIN)}" for a in inputs.moving]
    texts += [
        f"{name}@0 in {_bins(*_reach(expr, inputs), _bin_width(expr))}"
        for name, expr in inputs.quantities.items()
    ]
    texts += _offset_texts(inputs)
    names = (*inputs.moving,)
    out += [parse_feature(t, names, quantities=inputs.quantities) for t in dict.fromkeys(texts)]
    return tuple(out)


def _bin_width(expr: Linear) -> float:
    """A quantity's default bin: :data:`SPEED_BIN` for one of speeds only, else :data:`GAP_BIN`."""
    return SPEED_BIN if all(t.attribute == "v" for t in expr.terms) else GAP_BIN


def _offset_texts(inputs: DefaultInputs) -> list[str]:
    """``B.x@0 - A.x@0`` of every pair of moving actors that no named quantity measures."""
    measured = {pair for expr in inputs.quantities.values() if (pair := gap_pair(expr))}
    size = inputs.x_range[1] - inputs.x_range[0]
    return [
        f"{b}.x@0 - {a}.x@0 in {_bins(-size, size, GAP_BIN)}"
        for ia, a in enumerate(inputs.moving)
        for b in inputs.moving[ia + 1 :]
        if frozenset((a, b)) not in measured
    ]


LONGITUDINAL = ("x", "front", "rear")
""" The attributes that measure a position along the road """


def gap_pair(expr: Linear) -> frozenset[str] | None:
    """Return the two actors whose longitudinal gap ``expr`` measures, if any.

    ``b.rear - a.front`` does, as does any difference of one actor's x, front or rear and
    another's, with opposite coefficients.
    """
    if len(expr.terms) != 2:
        return None
    s, t = expr.terms
    if s.actor == t.actor or s.coefficient != -t.coefficient:
        return None
    if s.attribute not in LONGITUDINAL or t.attribute not in LONGITUDINAL:
        return None
    return frozenset((s.actor, t.actor))


def _reach(expr: Linear, inputs: DefaultInputs) -> tuple[float, float]:
    """The range a linear expression can take: positions on the road, speeds in their ranges."""
    lo = hi = expr.constant
    for t in expr.terms:
        if t.attribute == "v":
            a, b = inputs.speed_ranges.get(t.actor, (0.0, 0.0))
        else:
            a, b = inputs.x_range if t.attribute in LONGITUDINAL else inputs.y_range
        lo += min(t.coefficient * a, t.coefficient * b)
        hi += max(t.coefficient * a, t.coefficient * b)
    return lo, hi


def _bins(lo: float, hi: float, width: float) -> str:
    """``LO:HI:WIDTH`` with LO and HI moved out to multiples of WIDTH (one bin at least).

    A range of more than :data:`~tscenv.spec.limits.MAX_BINS` bins takes bins ten times as wide
    (as often as needed), and one beyond ``MAX_MAGNITUDE`` is clipped to it.
    """
    lo, hi = max(lo, -MAX_MAGNITUDE), min(hi, MAX_MAGNITUDE)
    while True:
        first = math.floor(lo / width) * width
        last = max(math.ceil(hi / width) * width, first + width)
        if round((last - first) / width) <= MAX_BINS:
            return f"{_num(first)}:{_num(last)}:{_num(width)}"
        width *= 10.0


def _num(value: float) -> str:
    """``value`` as ``:g`` writes it, or with every digit where ``:g`` would round it."""
    short = f"{value:g}"
    return short if float(short) == value else repr(value)
