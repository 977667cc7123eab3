"""Scene atoms as linear constraints that hold over a whole slice (property P1, Example 2).

Every atom reduces to linear relations ``sum(c * attribute) + c0 >= 0`` over actor attributes. Such
a relation holds on the whole slice if it holds at every control point of the combined Bezier
curve, with each bounding-box or speed term replaced by its lower or upper bound according to the
sign of its coefficient. Speed bounds (degree n - 1) are elevated exactly to the degree n of the
positions before they are combined.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

import z3

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.expr import apply_matrix, linear
from tscenv.geometry.bezier import elevation_matrix
from tscenv.geometry.body import inner_box_rational, outer_box_rational
from tscenv.geometry.road import Polygon
from tscenv.spec.road import Box
from tscenv.spec.scene import (
    AheadOf,
    All,
    Any,
    Atom,
    Formula,
    Headway,
    InRegion,
    Linear,
    NoOverlap,
    Reversing,
    Speed,
    Stopped,
    TimeGap,
)
from tscenv.spec.vehicle import VehicleParams

Expr: TypeAlias = z3.ArithRef | Fraction
Coefficient = Fraction | float | int


@dataclass(frozen=True, slots=True)
class StaticActor:
    """A parked obstacle: a fixed body whose attributes are constants."""

    name: str
    params: VehicleParams
    x: float
    """ Reference point x [m] """
    y: float
    """ Reference point y [m] """
    heading: float
    """ Heading [rad] """

    def box(self) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        """Return the (outer, inner) rational boxes of the fixed body."""
        return (
            outer_box_rational(self.params, self.heading, self.heading),
            inner_box_rational(self.params, self.heading, self.heading),
        )


AnyActor = ActorEncoding | StaticActor


class SceneEncoder:
    """Encodes atoms of one scenario on given slices.

    Args:
        actors: Every actor by name (moving ones as ActorEncoding, parked ones as StaticActor).
        regions: Named regions (lanes, arms, bays, user regions).
        degree: Bezier degree n.
        ctx: z3 context.
    """

    def __init__(
        self,
        actors: dict[str, AnyActor],
        regions: dict[str, Box],
        *,
        degree: int,
        ctx: z3.Context,
    ) -> None:
        self.actors = actors
        self.regions = regions
        self.degree = degree
        self.ctx = ctx
        self._bounds: dict[tuple[str, str, int], tuple[list[Expr], list[Expr]]] = {}
        self._static_boxes = {
            name: a.box() for name, a in actors.items() if isinstance(a, StaticActor)
        }

    # -- attribute bounds ----------------------------------------------------------------

    def bounds(self, term_actor: str, attribute: str, i: int) -> tuple[list[Expr], list[Expr]]:
        """Return (lower, upper) control points (degree n) of ``actor.attribute`` on slice ``i``."""
        key = (term_actor, attribute, i)
        cached = self._bounds.get(key)
        if cached is None:
            cached = self._bounds[key] = self._compute_bounds(term_actor, attribute, i)
        return cached

    def _compute_bounds(
        self, term_actor: str, attribute: str, i: int
    ) -> tuple[list[Expr], list[Expr]]:
        actor = self.actors[term_actor]
        n = self.degree
        if isinstance(actor, StaticActor):
            outer, inner = self._static_boxes[term_actor]
            x, y = Fraction(actor.x), Fraction(actor.y)
            table: dict[str, tuple[Fraction, Fraction]] = {
                "x": (x, x),
                "y": (y, y),
                "rear": (x + outer[0], x + inner[0]),
                "front": (x + inner[1], x + outer[1]),
                "right": (y + outer[2], y + inner[2]),
                "left": (y + inner[3], y + outer[3]),
                "v": (Fraction(0), Fraction(0)),
            }
            lo, hi = table[attribute]
            return [lo] * (n + 1), [hi] * (n + 1)
        sv = actor.slices[i]
        if attribute == "v":
            matrix = elevation_matrix(n - 1, 1)
            return (
                list(apply_matrix(matrix, sv.v_lo, self.ctx)),
                list(apply_matrix(matrix, sv.v_hi, self.ctx)),
            )
        xs, ys = list(sv.x), list(sv.y)
        if attribute == "x":
            return list(xs), list(xs)
        if attribute == "y":
            return list(ys), list(ys)
        base, lo_off, hi_off = {
            "rear": (xs, sv.box[0], sv.inner[0]),
            "front": (xs, sv.inner[1], sv.box[1]),
            "right": (ys, sv.box[2], sv.inner[2]),
            "left": (ys, sv.inner[3], sv.box[3]),
        }[attribute]
        return [p + lo_off for p in base], [p + hi_off for p in base]

    # -- linear relations ----------------------------------------------------------------

    def nonnegative(
        self, terms: Sequence[tuple[Coefficient, str, str]], constant: Coefficient, i: int
    ) -> list[z3.BoolRef]:
        """Constraints making sum(c * actor.attribute) + constant >= 0 on the whole of slice ``i``.

        Coefficients and the constant are taken exactly (floats at their binary value).
        """
        rows: list[list[tuple[Fraction, Expr]]] = [[] for _ in range(self.degree + 1)]
        for coefficient, actor, attribute in terms:
            c = Fraction(coefficient)
            if c == 0:
                continue
            lower, upper = self.bounds(actor, attribute, i)
            chosen = lower if c > 0 else upper
            for k in range(self.degree + 1):
                rows[k].append((c, chosen[k]))
        out: list[z3.BoolRef] = []
        for row in rows:
            symbolic = [(c, e) for c, e in row if not isinstance(e, Fraction)]
            offset = Fraction(constant) + sum(
                (c * e for c, e in row if isinstance(e, Fraction)), Fraction(0)
            )
            if not symbolic:
                out.append(z3.BoolVal(offset >= 0, self.ctx))
            else:
                out.append(linear(symbolic, self.ctx, offset=offset) >= 0)
        return out

    def relation(self, atom: Linear, i: int) -> z3.BoolRef:
        """The linear atom on slice ``i`` (``>=``, ``<=``; ``==`` only in time constraints)."""
        sign = 1 if atom.op == ">=" else -1
        terms = [(sign * t.coefficient, t.actor, t.attribute) for t in atom.terms]
        return z3.And(self.nonnegative(terms, sign * atom.constant, i))

    def _ge(
        self, i: int, constant: Coefficient, *terms: tuple[Coefficient, str, str]
    ) -> z3.BoolRef:
        return z3.And(self.nonnegative(terms, constant, i))

    # -- atoms ---------------------------------------------------------------------------

    def atom(self, atom: Atom, i: int) -> z3.BoolRef:
        """Return the constraint that ``atom`` holds during all of slice ``i``."""
        if isinstance(atom, Linear):
            return self.relation(atom, i)
        if isinstance(atom, InRegion):
            return self.in_box(atom.actor, self.regions[atom.region], i)
        if isinstance(atom, AheadOf):
            a, b, g = atom.a, atom.b, -atom.gap
            if atom.axis == "x":
                return self._ge(i, g, (1, a, "rear"), (-1, b, "front"))
            if atom.axis == "-x":
                return self._ge(i, g, (1, b, "rear"), (-1, a, "front"))
            if atom.axis == "y":
                return self._ge(i, g, (1, a, "right"), (-1, b, "left"))
            return self._ge(i, g, (1, b, "right"), (-1, a, "left"))
        if isinstance(atom, (TimeGap, Headway)):
            a, b, t = atom.a, atom.b, atom.seconds
            behind = self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front"))
            closing = [(-t, a, "v")] + ([(t, b, "v")] if isinstance(atom, TimeGap) else [])
            return z3.And(behind, self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front"), *closing))
        if isinstance(atom, Speed):
            return z3.And(
                self._ge(i, -atom.lo, (1, atom.actor, "v")),
                self._ge(i, atom.hi, (-1, atom.actor, "v")),
            )
        if isinstance(atom, Stopped):
            return self.stopped(atom.actor, i)
        if isinstance(atom, Reversing):
            actor = self.actors[atom.actor]
            if isinstance(actor, StaticActor):
                return z3.BoolVal(False, self.ctx)
            return z3.And(actor.slices[i].reverse, z3.Not(self.stopped(atom.actor, i)))
        assert isinstance(atom, NoOverlap)
        return self.no_overlap(atom.a, atom.b, i)

    def formula(self, formula: Formula, i: int) -> z3.BoolRef:
        """Return the constraint that ``formula`` holds during all of slice ``i``."""
        if isinstance(formula, All):
            return z3.And([self.formula(f, i) for f in formula.items])
        if isinstance(formula, Any):
            return z3.Or([self.formula(f, i) for f in formula.items])
        return self.atom(formula, i)

    def stopped(self, name: str, i: int) -> z3.BoolRef:
        """All control points coincide: the actor stands still on the whole slice."""
        actor = self.actors[name]
        if isinstance(actor, StaticActor):
            return z3.BoolVal(True, self.ctx)
        sv = actor.slices[i]
        return z3.And(
            [z3.And(x == sv.x[0], y == sv.y[0]) for x, y in zip(sv.x[1:], sv.y[1:], strict=True)]
        )

    def in_box(self, name: str, box: Box, i: int) -> z3.BoolRef:
        """The actor's body lies inside ``box`` during all of slice ``i``."""
        parts = []
        for attr, bound, sign in (
            ("rear", box.xlo, 1),
            ("front", box.xhi, -1),
            ("right", box.ylo, 1),
            ("left", box.yhi, -1),
        ):
            if abs(bound) != float("inf"):
                parts.append(self._ge(i, -sign * bound, (sign, name, attr)))
        return z3.And(parts)

    def in_polygon(self, name: str, polygon: Polygon, i: int) -> z3.BoolRef:
        """The actor's body lies inside the convex polygon during all of slice ``i``."""
        parts = []
        for a, b, c in polygon:
            # c - a X - b Y >= 0 with X the body's extreme in the direction of a (same for Y).
            terms: list[tuple[Coefficient, str, str]] = []
            if a:
                terms.append((-a, name, "front" if a > 0 else "rear"))
            if b:
                terms.append((-b, name, "left" if b > 0 else "right"))
            parts.append(self._ge(i, c, *terms))
        return z3.And(parts)

    def no_overlap(self, a: str, b: str, i: int) -> z3.BoolRef:
        """The bounding boxes of ``a`` and ``b`` are separated along x or y on all of slice i."""
        return z3.Or(
            self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front")),
            self._ge(i, 0.0, (1, a, "rear"), (-1, b, "front")),
            self._ge(i, 0.0, (1, b, "right"), (-1, a, "left")),
            self._ge(i, 0.0, (1, a, "right"), (-1, b, "left")),
        )
