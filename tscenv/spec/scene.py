"""The scene language's data types: atoms over actor attributes and their monotone combinations.

An atom is written as a call, ``in_lane(ego, right)``, or as a linear relation over actor
attributes, ``ego.front - other.rear >= 2``. Attributes: ``x``, ``y`` (the rear-axle reference
point), ``front``, ``rear``, ``left``, ``right`` (the body's bounding-box extremes in the road
frame: max x, min x, max y, min y) and ``v`` (speed). In time constraints every attribute carries a
time, ``other.v@0`` or ``ego.x@end``. A named quantity (the scenario's ``quantities:``, e.g.
``gap: other.rear - ego.front``) stands for its linear expression wherever an attribute may,
with a time where attributes take one: ``gap >= 5`` in a scene, ``gap@0 >= 10`` in a constraint.
The text is parsed into these frozen dataclasses by :mod:`tscenv.spec.scene_parser`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

ATTRIBUTES = ("x", "y", "front", "rear", "left", "right", "v")
""" Attributes a linear atom may use """

Axis = Literal["x", "y", "-x", "-y"]
AXES: tuple[Axis, ...] = ("x", "y", "-x", "-y")


@dataclass(frozen=True, slots=True)
class Term:
    """``coefficient * actor.attribute`` (at ``time`` seconds, or the end for ``math.inf``)."""

    coefficient: float
    actor: str
    attribute: str
    time: float | None = None


BOUNDARY_TOL = 1e-9
""" How far from a whole number of slices a time may be and still name that boundary [slices] """


def slice_boundary(t: float, slice_duration: float) -> int | None:
    """The index of the slice boundary at ``t`` seconds, or None if ``t`` is not one.

    The one conversion of a timed attribute's time (``ego.x@4``) to a boundary, used by the spec's
    checks and the encoding alike; ``t`` must be finite (``@end`` is ``math.inf``, the caller's).
    """
    k = t / slice_duration
    return round(k) if t >= 0 and abs(k - round(k)) <= BOUNDARY_TOL else None


@dataclass(frozen=True, slots=True)
class Linear:
    """``sum(terms) + constant  op  0`` with op one of ``>=``, ``<=``, ``==``."""

    terms: tuple[Term, ...]
    constant: float
    op: Literal[">=", "<=", "=="]
    text: str


@dataclass(frozen=True, slots=True)
class InRegion:
    """The actor's whole body lies in the named region (a lane is a region)."""

    actor: str
    region: str
    text: str


@dataclass(frozen=True, slots=True)
class AheadOf:
    """``a``'s trailing edge is at least ``gap`` ahead of ``b``'s leading edge along ``axis``."""

    a: str
    b: str
    gap: float
    axis: Axis
    text: str


@dataclass(frozen=True, slots=True)
class TimeGap:
    """``b`` is ahead of ``a`` along x and gap >= seconds * (a.v - b.v) (Example 2 of the paper)."""

    a: str
    b: str
    seconds: float
    text: str


@dataclass(frozen=True, slots=True)
class Headway:
    """``b`` is ahead of ``a`` along x and gap >= seconds * a.v (Example 1's time headway)."""

    a: str
    b: str
    seconds: float
    text: str


@dataclass(frozen=True, slots=True)
class Speed:
    """The actor's speed stays within [lo, hi] m/s."""

    actor: str
    lo: float
    hi: float
    text: str


@dataclass(frozen=True, slots=True)
class Stopped:
    """The actor stands still during the whole slice."""

    actor: str
    text: str


@dataclass(frozen=True, slots=True)
class Reversing:
    """The actor drives backwards (it moves, and only backwards) during the slice."""

    actor: str
    text: str


@dataclass(frozen=True, slots=True)
class NoOverlap:
    """The two actors' bodies do not overlap."""

    a: str
    b: str
    text: str


Atom = Linear | InRegion | AheadOf | TimeGap | Headway | Speed | Stopped | Reversing | NoOverlap


@dataclass(frozen=True, slots=True)
class All:
    """Every item holds."""

    items: tuple[Formula, ...]


@dataclass(frozen=True, slots=True)
class Any:
    """At least one item holds."""

    items: tuple[Formula, ...]


Formula = Atom | All | Any


def atoms_of(formula: Formula) -> list[Atom]:
    """Return the atoms of ``formula`` in order."""
    if isinstance(formula, (All, Any)):
        return [a for item in formula.items for a in atoms_of(item)]
    return [formula]


def actors_of(atom: Atom) -> tuple[str, ...]:
    """Return the actors an atom mentions."""
    if isinstance(atom, Linear):
        return tuple(dict.fromkeys(t.actor for t in atom.terms))
    if isinstance(atom, (AheadOf, TimeGap, Headway, NoOverlap)):
        return (atom.a, atom.b)
    return (atom.actor,)
