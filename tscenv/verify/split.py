"""The truth of every scene on every slice, as the class key reads it, and the canonical split.

A scene's formula holds on a slice, for the key, in the conservative semantics of the encoding
(property P1 of the paper, Example 2): a linear relation ``sum(c * attribute) + c0 >= 0`` holds
when every row ``k = 0..n`` of it, ``sum(c * bound_k) + c0`` with each attribute's lower bound
where ``c > 0`` and its upper bound where ``c < 0`` (``tscenv.verify.bounds``), is >= 0; atoms
are conjunctions or disjunctions of such relations; ``all`` and ``any`` combine them. The
encoding decides every truth it reads with a band: true means every row >= 0, false that some
row is <= -mu. Here a relation holds when every row is >= -mu / 2.

The atoms, in relations (``a``, ``b`` actors, ``g`` a gap, ``t`` seconds):

- ``in_lane`` / ``in_region``: ``rear >= xlo``, ``xhi >= front``, ``right >= ylo``,
  ``yhi >= left`` for the finite sides of the region's box, leaving out, for a moving actor when
  the actors stay on the road, the sides that the road's hull already implies;
- ``ahead_of(a, b, g, x)``: ``a.rear - b.front - g >= 0`` (and likewise along ``-x``, ``y``,
  ``-y``); ``headway(a, b, t)``: ``b.rear - a.front >= 0`` and ``b.rear - a.front - t a.v >= 0``;
  ``time_gap`` adds ``+ t b.v`` to the second; ``speed(a, lo, hi)``: ``a.v - lo >= 0`` and
  ``hi - a.v >= 0``;
- ``stopped(a)``: every ``+-(p_m - p_0)`` coordinate ``>= 0`` (a parked obstacle: true);
  ``reversing(a)``: the reverse flag and some ``+-(p_m - p_0)`` coordinate ``- mu >= 0`` (a
  parked obstacle: false); ``no_overlap(a, b)``: any of the four separations ``>= 0``.

The split is then the lexicographically least valid one: each slice in the earliest scene that a
valid split of the whole run allows (:func:`canonical_split`).
"""

from __future__ import annotations

import typing
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from tscenv.spec.road import Box, RoadSpec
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
from tscenv.verify.bounds import ActorBounds, BoolArray, FloatArray

LinearTerm = tuple[float, str, str]
""" (coefficient, actor, attribute) of a linear relation """


def road_hull(road: RoadSpec) -> Box:
    """The smallest box around the drivable area (its boxes and the crossing's fillets)."""
    boxes = road.drivable_boxes() + [f.box for f in road.fillets()]
    return Box(
        min(b.xlo for b in boxes),
        max(b.xhi for b in boxes),
        min(b.ylo for b in boxes),
        max(b.yhi for b in boxes),
    )


def implied_sides(box: Box, hull: Box | None) -> tuple[bool, bool, bool, bool]:
    """Which sides of ``box`` (xlo, xhi, ylo, yhi) lie beyond ``hull``'s (none without a hull).

    A body the road keeps inside the hull cannot cross such a side, so a test leaves it out.
    """
    if hull is None:
        return False, False, False, False
    return box.xlo <= hull.xlo, box.xhi >= hull.xhi, box.ylo <= hull.ylo, box.yhi >= hull.yhi


class SceneTruth:
    """Truth of formulas on every slice of one scenario, from its actors' bounds (module doc).

    Args:
        bounds: Every actor's bounds, by name.
        regions: Named regions (the road's and the spec's own).
        margin: The key margin mu [m, m/s].
        hull: A box the road keeps every moving body in, or None (actors may leave the road).
    """

    def __init__(
        self,
        bounds: Mapping[str, ActorBounds],
        regions: Mapping[str, Box],
        *,
        margin: float,
        hull: Box | None,
    ) -> None:
        self.bounds = bounds
        self.regions = regions
        self.margin = margin
        self.hull = hull
        first = next(iter(bounds.values()))
        self.n_slices, self.width = first.points.shape[0], first.points.shape[1]

    def rows(self, terms: Sequence[LinearTerm], constant: float) -> FloatArray:
        """Return the rows (N, n + 1) of ``sum(c * actor.attribute) + constant >= 0``."""
        total = np.full((self.n_slices, self.width), float(constant))
        for c, actor, attribute in terms:
            if c == 0:
                continue
            b = self.bounds[actor]
            total += c * (b.lower[attribute] if c > 0 else b.upper[attribute])
        return total

    def holds(self, rows: FloatArray) -> BoolArray:
        """Per slice: every row of ``rows`` (N, m) is >= -mu / 2."""
        return np.asarray(np.all(rows >= -self.margin / 2, axis=1), dtype=bool)

    def relation(self, constant: float, *terms: LinearTerm) -> BoolArray:
        """Per slice: the relation ``sum(terms) + constant >= 0`` holds."""
        return self.holds(self.rows(terms, constant))

    def formula(self, f: Formula) -> BoolArray:
        """Per slice: ``f`` holds on the whole slice."""
        if isinstance(f, All):
            out = np.ones(self.n_slices, dtype=bool)
            for item in f.items:
                out &= self.formula(item)
            return out
        if isinstance(f, Any):
            out = np.zeros(self.n_slices, dtype=bool)
            for item in f.items:
                out |= self.formula(item)
            return out
        return self.atom(f)

    def atom(self, atom: Atom) -> BoolArray:
        """Per slice: ``atom`` holds on the whole slice."""
        return _ATOM_TRUTH[type(atom)](self, atom)

    def _linear(self, atom: Linear) -> BoolArray:
        """Per slice: the linear relation holds (``<=`` read as ``>=`` of the negation)."""
        sign = 1.0 if atom.op == ">=" else -1.0
        terms = [(sign * t.coefficient, t.actor, t.attribute) for t in atom.terms]
        return self.relation(sign * atom.constant, *terms)

    def _in_region(self, atom: InRegion) -> BoolArray:
        """Per slice: the actor's body lies in the named region."""
        return self.in_box(atom.actor, self.regions[atom.region])

    def _ahead_of(self, atom: AheadOf) -> BoolArray:
        """Per slice: ``a``'s trailing edge is ``gap`` ahead of ``b``'s leading one on the axis."""
        a, b, g = atom.a, atom.b, -atom.gap
        edges = {
            "x": ((a, "rear"), (b, "front")),
            "-x": ((b, "rear"), (a, "front")),
            "y": ((a, "right"), (b, "left")),
            "-y": ((b, "right"), (a, "left")),
        }[atom.axis]
        (plus, plus_edge), (minus, minus_edge) = edges
        return self.relation(g, (1.0, plus, plus_edge), (-1.0, minus, minus_edge))

    def _time_gap(self, atom: TimeGap | Headway) -> BoolArray:
        """Per slice: ``b`` is ahead of ``a`` and the gap covers the time gap or headway."""
        a, b, t = atom.a, atom.b, atom.seconds
        gap: list[LinearTerm] = [(1.0, b, "rear"), (-1.0, a, "front")]
        closing: list[LinearTerm] = [(-t, a, "v")]
        if isinstance(atom, TimeGap):
            closing.append((t, b, "v"))
        return self.relation(0.0, *gap) & self.relation(0.0, *gap, *closing)

    def _speed(self, atom: Speed) -> BoolArray:
        """Per slice: the actor's speed lies in [lo, hi]."""
        v = atom.actor
        return self.relation(-atom.lo, (1.0, v, "v")) & self.relation(atom.hi, (-1.0, v, "v"))

    def _stopped(self, atom: Stopped) -> BoolArray:
        """Per slice: the actor stands still (a parked obstacle always does)."""
        actor = self.bounds[atom.actor]
        if actor.static:
            return np.ones(self.n_slices, dtype=bool)
        d = actor.displacement.reshape(self.n_slices, -1)
        return self.holds(np.concatenate([d, -d], axis=1))

    def _reversing(self, atom: Reversing) -> BoolArray:
        """Per slice: the actor moves with its reverse flag set (a parked obstacle never does)."""
        actor = self.bounds[atom.actor]
        if actor.static:
            return np.zeros(self.n_slices, dtype=bool)
        return np.asarray(actor.reverse & self.moving(atom.actor), dtype=bool)

    def _no_overlap(self, atom: NoOverlap) -> BoolArray:
        """Per slice: one of the four separations of the two bodies holds."""
        a, b = atom.a, atom.b
        return (
            self.relation(0.0, (1.0, b, "rear"), (-1.0, a, "front"))
            | self.relation(0.0, (1.0, a, "rear"), (-1.0, b, "front"))
            | self.relation(0.0, (1.0, b, "right"), (-1.0, a, "left"))
            | self.relation(0.0, (1.0, a, "right"), (-1.0, b, "left"))
        )

    def moving(self, name: str) -> BoolArray:
        """Per slice: some coordinate of some ``p_m - p_0`` is at least mu / 2 from zero.

        The row ``|p_m - p_0| - mu >= 0`` read with mu / 2, as every relation is.
        """
        d = np.abs(self.bounds[name].displacement.reshape(self.n_slices, -1))
        return np.asarray(np.any(d - self.margin >= -self.margin / 2, axis=1), dtype=bool)

    def in_box(self, name: str, box: Box) -> BoolArray:
        """Per slice: the body of ``name`` lies in ``box`` (sides the hull implies left out)."""
        hull = None if self.bounds[name].static else self.hull
        out = np.ones(self.n_slices, dtype=bool)
        for (attribute, bound, sign), implied in zip(
            (
                ("rear", box.xlo, 1.0),
                ("front", box.xhi, -1.0),
                ("right", box.ylo, 1.0),
                ("left", box.yhi, -1.0),
            ),
            implied_sides(box, hull),
            strict=True,
        ):
            if abs(bound) != float("inf") and not implied:
                out &= self.relation(-sign * bound, (sign, name, attribute))
        return out


_ATOM_TRUTH: dict[type[Atom], Callable[[SceneTruth, typing.Any], BoolArray]] = {
    Linear: SceneTruth._linear,
    InRegion: SceneTruth._in_region,
    AheadOf: SceneTruth._ahead_of,
    TimeGap: SceneTruth._time_gap,
    Headway: SceneTruth._time_gap,
    Speed: SceneTruth._speed,
    Stopped: SceneTruth._stopped,
    Reversing: SceneTruth._reversing,
    NoOverlap: SceneTruth._no_overlap,
}
""" The reader of each kind of atom """


def canonical_split(truth: BoolArray) -> list[int] | None:
    """Return the lexicographically least valid scene split, or None when there is none.

    A split gives each slice a scene: the first slice the first scene, the last slice the last
    one, each next slice the same scene or the next, and the scene holds on its slice.

    Args:
        truth: ``truth[i, j]``: scene j holds on slice i, shape (N, number of scenes).

    Returns:
        The scene index of every slice: each in the earliest scene a valid split allows.
    """
    n_slices, n_scenes = truth.shape
    last = n_scenes - 1
    # ok[i, j]: a valid split of slices i.. starts in scene j.
    ok = np.zeros((n_slices, n_scenes + 1), dtype=bool)
    ok[n_slices - 1, last] = truth[n_slices - 1, last]
    for i in range(n_slices - 2, -1, -1):
        ok[i, :n_scenes] = truth[i] & (ok[i + 1, :n_scenes] | ok[i + 1, 1:])
    if not ok[0, 0]:
        return None
    split = [0]
    for i in range(1, n_slices):
        split.append(split[-1] if ok[i, split[-1]] else split[-1] + 1)
    return split


__all__ = ["SceneTruth", "canonical_split", "implied_sides", "road_hull"]
