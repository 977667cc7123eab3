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

import z3

from tscenv.encoding.cond import AllOf, AnyOf, Cond, Expr, Lit, Rows, rows
from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.expr import apply_matrix, const, linear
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

Coefficient = Fraction | float | int

FIXED_SPEED = "v_fixed"
""" The speed with bounds fixed by the control points (``SliceVars.v_cap``): what a condition
read as a function of the trajectory uses in place of ``v`` """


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
        margin: The class-key margin (``EncodingConfig.key_margin``) by which a condition that
            the encoding reads as false must be violated [m or m/s].
        hull: A box that holds every moving actor's body on every slice (the road's hull when
            the actors stay on the road), or None.
    """

    def __init__(
        self,
        actors: dict[str, AnyActor],
        regions: dict[str, Box],
        *,
        degree: int,
        ctx: z3.Context,
        margin: Fraction = Fraction(0),
        hull: Box | None = None,
    ) -> None:
        self.actors = actors
        self.regions = regions
        self.degree = degree
        self.ctx = ctx
        self.margin = margin
        self.hull = hull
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
            return self._static_bounds(actor, attribute)
        sv = actor.slices[i]
        if attribute in ("v", FIXED_SPEED):
            matrix = elevation_matrix(n - 1, 1)
            return (
                list(apply_matrix(matrix, sv.v_lo, self.ctx)),
                list(apply_matrix(matrix, sv.v_hi if attribute == "v" else sv.v_cap, self.ctx)),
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

    def _static_bounds(self, actor: StaticActor, attribute: str) -> tuple[list[Expr], list[Expr]]:
        """Return the constant (lower, upper) control points of a parked actor's attribute."""
        n = self.degree
        outer, inner = self._static_boxes[actor.name]
        x, y = Fraction(actor.x), Fraction(actor.y)
        table: dict[str, tuple[Fraction, Fraction]] = {
            "x": (x, x),
            "y": (y, y),
            "rear": (x + outer[0], x + inner[0]),
            "front": (x + inner[1], x + outer[1]),
            "right": (y + outer[2], y + inner[2]),
            "left": (y + inner[3], y + outer[3]),
            "v": (Fraction(0), Fraction(0)),
            FIXED_SPEED: (Fraction(0), Fraction(0)),
        }
        lo, hi = table[attribute]
        return [lo] * (n + 1), [hi] * (n + 1)

    # -- linear relations ----------------------------------------------------------------

    def row_exprs(
        self, terms: Sequence[tuple[Coefficient, str, str]], constant: Coefficient, i: int
    ) -> list[Expr]:
        """Return the rows of sum(c * actor.attribute) + constant >= 0 on slice ``i``.

        One row per control point of the combined curve; a Fraction where every term is a
        constant. Coefficients and the constant are taken exactly (floats at their binary value).
        """
        table = self._control_point_terms(terms, i)
        return [self._row_expr(row, constant) for row in table]

    def _control_point_terms(
        self, terms: Sequence[tuple[Coefficient, str, str]], i: int
    ) -> list[list[tuple[Fraction, Expr]]]:
        """Per control point, each nonzero term with the bound its coefficient's sign selects."""
        table: list[list[tuple[Fraction, Expr]]] = [[] for _ in range(self.degree + 1)]
        for coefficient, actor, attribute in terms:
            c = Fraction(coefficient)
            if c == 0:
                continue
            lower, upper = self.bounds(actor, attribute, i)
            chosen = lower if c > 0 else upper
            for k in range(self.degree + 1):
                table[k].append((c, chosen[k]))
        return table

    def _row_expr(self, row: Sequence[tuple[Fraction, Expr]], constant: Coefficient) -> Expr:
        """One control point's row ``sum(c * bound) + constant``, a Fraction if all are constant."""
        symbolic = [(c, e) for c, e in row if not isinstance(e, Fraction)]
        offset = Fraction(constant) + sum(
            (c * e for c, e in row if isinstance(e, Fraction)), Fraction(0)
        )
        return linear(symbolic, self.ctx, offset=offset) if symbolic else offset

    def nonnegative(
        self, terms: Sequence[tuple[Coefficient, str, str]], constant: Coefficient, i: int
    ) -> list[z3.BoolRef]:
        """Constraints making sum(c * actor.attribute) + constant >= 0 on all of slice ``i``."""
        return [
            z3.BoolVal(e >= 0, self.ctx) if isinstance(e, Fraction) else e >= 0
            for e in self.row_exprs(terms, constant, i)
        ]

    def _ge(self, i: int, constant: Coefficient, *terms: tuple[Coefficient, str, str]) -> Rows:
        return rows(self.row_exprs(terms, constant, i))

    # -- atoms ---------------------------------------------------------------------------

    def atom_cond(self, atom: Atom, i: int, *, fixed: bool = False) -> Cond:
        """Return ``atom`` on slice ``i`` as a condition (holds on all of the slice, P1).

        With ``fixed`` the speed's bounds are those fixed by the control points
        (:data:`FIXED_SPEED`), so that the condition's truth is a function of the trajectory.
        """
        v = FIXED_SPEED if fixed else "v"
        if isinstance(atom, Linear):
            return self._linear_cond(atom, i, v)
        if isinstance(atom, InRegion):
            return self.in_box_cond(atom.actor, self.regions[atom.region], i)
        if isinstance(atom, AheadOf):
            return self._ahead_cond(atom, i)
        if isinstance(atom, (TimeGap, Headway)):
            return self._gap_cond(atom, i, v)
        if isinstance(atom, Speed):
            return self._speed_cond(atom, i, v)
        return self._state_cond(atom, i)

    def _linear_cond(self, atom: Linear, i: int, v: str) -> Cond:
        """A linear atom ``sum(c * actor.attribute) + c0 >= 0`` (or ``<= 0``) on slice ``i``."""
        sign = 1 if atom.op == ">=" else -1
        terms = [
            (sign * t.coefficient, t.actor, v if t.attribute == "v" else t.attribute)
            for t in atom.terms
        ]
        return rows(self.row_exprs(terms, sign * atom.constant, i))

    def _ahead_cond(self, atom: AheadOf, i: int) -> Cond:
        """``a`` is at least ``gap`` ahead of ``b`` along the atom's axis on slice ``i``."""
        a, b, g = atom.a, atom.b, -atom.gap
        if atom.axis == "x":
            return self._ge(i, g, (1, a, "rear"), (-1, b, "front"))
        if atom.axis == "-x":
            return self._ge(i, g, (1, b, "rear"), (-1, a, "front"))
        if atom.axis == "y":
            return self._ge(i, g, (1, a, "right"), (-1, b, "left"))
        return self._ge(i, g, (1, b, "right"), (-1, a, "left"))

    def _gap_cond(self, atom: TimeGap | Headway, i: int, v: str) -> Cond:
        """``a`` is behind ``b`` and closes the gap in no less than ``seconds`` on slice ``i``.

        A time gap counts both speeds, a headway only the follower's.
        """
        a, b, t = atom.a, atom.b, atom.seconds
        behind = self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front"))
        closing = [(-t, a, v)] + ([(t, b, v)] if isinstance(atom, TimeGap) else [])
        return AllOf((behind, self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front"), *closing)))

    def _speed_cond(self, atom: Speed, i: int, v: str) -> Cond:
        """The actor's speed lies in [lo, hi] on slice ``i``."""
        return AllOf(
            (
                self._ge(i, -atom.lo, (1, atom.actor, v)),
                self._ge(i, atom.hi, (-1, atom.actor, v)),
            )
        )

    def _state_cond(self, atom: Stopped | Reversing | NoOverlap, i: int) -> Cond:
        """An atom on whether actors stand, reverse or touch on slice ``i``."""
        if isinstance(atom, Stopped):
            return self.stopped_cond(atom.actor, i)
        if isinstance(atom, Reversing):
            return self._reversing_cond(atom.actor, i)
        assert isinstance(atom, NoOverlap)
        return self.no_overlap_cond(atom.a, atom.b, i)

    def _reversing_cond(self, name: str, i: int) -> Cond:
        """The actor's reverse flag is set and it moves on slice ``i`` (never for a parked one)."""
        actor = self.actors[name]
        if isinstance(actor, StaticActor):
            return rows([Fraction(-1)])
        return AllOf((Lit(actor.slices[i].reverse), self.moving_cond(name, i)))

    def cond(self, formula: Formula, i: int, *, fixed: bool = False) -> Cond:
        """Return ``formula`` on slice ``i`` as a condition (``fixed``: see :meth:`atom_cond`)."""
        if isinstance(formula, All):
            return AllOf(tuple(self.cond(f, i, fixed=fixed) for f in formula.items))
        if isinstance(formula, Any):
            return AnyOf(tuple(self.cond(f, i, fixed=fixed) for f in formula.items))
        return self.atom_cond(formula, i, fixed=fixed)

    def atom(self, atom: Atom, i: int) -> z3.BoolRef:
        """Return the constraint that ``atom`` holds during all of slice ``i``."""
        return self.atom_cond(atom, i).holds(self.ctx)

    def formula(self, formula: Formula, i: int) -> z3.BoolRef:
        """Return the constraint that ``formula`` holds during all of slice ``i``."""
        return self.cond(formula, i).holds(self.ctx)

    def stopped_cond(self, name: str, i: int) -> Cond:
        """All control points coincide: the actor stands still on the whole slice."""
        actor = self.actors[name]
        if isinstance(actor, StaticActor):
            return rows([])
        sv = actor.slices[i]
        diffs = [
            d for x, y in zip(sv.x[1:], sv.y[1:], strict=True) for d in (x - sv.x[0], y - sv.y[0])
        ]
        return rows([*diffs, *(-d for d in diffs)])

    def moving_cond(self, name: str, i: int) -> Cond:
        """Some control point lies at least the class-key margin away from the first one.

        The negation of :meth:`stopped_cond` with a margin on the side of motion, so that both
        hold their meaning when read back from floats (``tscenv.encoding.cond``).
        """
        actor = self.actors[name]
        if isinstance(actor, StaticActor):
            return rows([Fraction(-1)])
        sv, margin = actor.slices[i], const(self.margin, self.ctx)
        return AnyOf(
            tuple(
                rows([d - margin])
                for x, y in zip(sv.x[1:], sv.y[1:], strict=True)
                for e in (x - sv.x[0], y - sv.y[0])
                for d in (e, -e)
            )
        )

    def stopped(self, name: str, i: int) -> z3.BoolRef:
        """All control points coincide: the actor stands still on the whole slice."""
        return self.stopped_cond(name, i).holds(self.ctx)

    def in_box_cond(self, name: str, box: Box, i: int) -> Cond:
        """The actor's body lies inside ``box`` during all of slice ``i``.

        A side of the box that the road's hull already keeps every body within (``hull``:
        the actors stay on the road) is left out: it cannot fail, and a condition's negation
        then names only the sides that can.
        """
        hull = None if isinstance(self.actors[name], StaticActor) else self.hull
        implied = hull_implies(box, hull)
        parts: list[Cond] = []
        for (attr, bound, sign), skip in zip(
            (
                ("rear", box.xlo, 1),
                ("front", box.xhi, -1),
                ("right", box.ylo, 1),
                ("left", box.yhi, -1),
            ),
            implied,
            strict=True,
        ):
            if abs(bound) != float("inf") and not skip:
                parts.append(self._ge(i, -sign * bound, (sign, name, attr)))
        return AllOf(tuple(parts))

    def in_box(self, name: str, box: Box, i: int) -> z3.BoolRef:
        """The actor's body lies inside ``box`` during all of slice ``i``."""
        return self.in_box_cond(name, box, i).holds(self.ctx)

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
        return AllOf(tuple(parts)).holds(self.ctx)

    def no_overlap_cond(self, a: str, b: str, i: int) -> Cond:
        """The bounding boxes of ``a`` and ``b`` are separated along x or y on all of slice i."""
        return AnyOf(
            (
                self._ge(i, 0.0, (1, b, "rear"), (-1, a, "front")),
                self._ge(i, 0.0, (1, a, "rear"), (-1, b, "front")),
                self._ge(i, 0.0, (1, b, "right"), (-1, a, "left")),
                self._ge(i, 0.0, (1, a, "right"), (-1, b, "left")),
            )
        )

    def no_overlap(self, a: str, b: str, i: int) -> z3.BoolRef:
        """The bounding boxes of ``a`` and ``b`` are separated along x or y on all of slice i."""
        return self.no_overlap_cond(a, b, i).holds(self.ctx)


def hull_implies(box: Box, hull: Box | None) -> tuple[bool, bool, bool, bool]:
    """Which sides of ``box`` (xlo, xhi, ylo, yhi) the hull already keeps every body within."""
    if hull is None:
        return (False, False, False, False)
    return (
        box.xlo <= hull.xlo,
        box.xhi >= hull.xhi,
        box.ylo <= hull.ylo,
        box.yhi >= hull.yhi,
    )
