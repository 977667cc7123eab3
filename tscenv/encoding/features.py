"""Coverage features as z3 literals: the projection of a model onto its class key.

Every feature (``tscenv.spec.coverage``) becomes one or more *positions* (a slice, or one
instant), each with labelled literals whose truth the model fixes: the scene and heading-interval
Booleans of the encoding, the reverse flags, and fresh indicator Booleans defined as equivalent
to "the reference point lies in region r" or "the expression lies in bin k". A model's class key
is the labels of its true literals; blocking the key means asserting that some literal of the
projection takes another value.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import z3

from tscenv.encoding.cond import Rows, rows
from tscenv.encoding.expr import const
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.encoding.scenes import hull_implies
from tscenv.errors import FormatError
from tscenv.spec.classkey import class_key, number
from tscenv.spec.coverage import (
    BinsFeature,
    Feature,
    HeadingsFeature,
    LaneFeature,
    LanesFeature,
    ReverseFeature,
    ScenesFeature,
)
from tscenv.spec.scene import Linear, Term


@dataclass(frozen=True, slots=True)
class Position:
    """One position of a feature: labelled literals, at least one true in every model."""

    labels: tuple[str, ...]
    literals: tuple[z3.BoolRef, ...]


@dataclass(frozen=True, slots=True)
class EncodedFeature:
    """A feature with its positions (one per slice, or a single one)."""

    feature: Feature
    positions: tuple[Position, ...]
    bounds: tuple[tuple[float | None, float | None], ...] = ()
    """ For ``bins``: the (lo, hi) of each label, None for an open end """


class FeatureEncoding:
    """The projection of ``enc`` onto ``features``: definitions, class keys, blocking clauses.

    Args:
        enc: The scenario encoding.
        features: The coverage features.
    """

    def __init__(self, enc: ScenarioEncoding, features: tuple[Feature, ...]) -> None:
        self.enc = enc
        self.ctx = enc.ctx
        self.definitions: list[z3.BoolRef] = []
        self.features = tuple(self._encode(f) for f in features)
        self.literals: tuple[z3.BoolRef, ...] = tuple(
            lit for ef in self.features for p in ef.positions for lit in p.literals
        )
        """ Every literal, feature by feature and position by position: the order of a truth """
        self._starts = _position_starts(self.features)
        """ Per feature and position, the index in ``literals`` of its first literal """
        self._negations: list[z3.BoolRef | None] = [None] * len(self.literals)
        """ ``Not(literal)``, made once, when a blocking clause first needs it """

    # -- construction -------------------------------------------------------------------

    def _encode(self, f: Feature) -> EncodedFeature:
        """Encode one feature as its positions, by kind."""
        if f.kind == "scenes":
            return self._scenes(f)
        if f.kind == "headings":
            return self._headings(f)
        if f.kind == "reverse":
            return self._reverse(f)
        if f.kind == "lane":
            return self._lane(f)
        if f.kind == "lanes":
            return self._lanes(f)
        return self._bins(f)

    def _scenes(self, f: ScenesFeature) -> EncodedFeature:
        """Per slice, the scene Booleans of the encoding."""
        enc = self.enc
        names = tuple(s.name for s in enc.spec.scenes)
        return EncodedFeature(
            f, tuple(Position(names, tuple(enc.active[i])) for i in range(enc.n_slices))
        )

    def _headings(self, f: HeadingsFeature) -> EncodedFeature:
        """Per slice, the actor's heading-interval Booleans."""
        actor = self.enc.actors[f.actor]
        labels = tuple(str(j) for j in range(len(actor.constants)))
        return EncodedFeature(f, tuple(Position(labels, tuple(sv.heading)) for sv in actor.slices))

    def _reverse(self, f: ReverseFeature) -> EncodedFeature:
        """Per slice, the actor's direction: forwards (not reverse) or reverse."""
        actor = self.enc.actors[f.actor]
        return EncodedFeature(
            f,
            tuple(Position(("F", "R"), (z3.Not(sv.reverse), sv.reverse)) for sv in actor.slices),
        )

    def _lane(self, f: LaneFeature) -> EncodedFeature:
        """The lane regions that hold the actor's reference point at one instant."""
        x = self.enc.point_value(_single(f.actor, "x", f.time))
        y = self.enc.point_value(_single(f.actor, "y", f.time))
        return EncodedFeature(f, (self._lane_at(f, x, y, f.text),))

    def _lanes(self, f: LanesFeature) -> EncodedFeature:
        """The lane regions that hold the actor's reference point at every slice boundary."""
        points = self._boundary_points(f.actor)
        return EncodedFeature(
            f,
            tuple(self._lane_at(f, x, y, f"{f.text}@{k}") for k, (x, y) in enumerate(points)),
        )

    def _boundary_points(self, name: str) -> list[tuple[z3.ArithRef, z3.ArithRef]]:
        """The reference point of ``name`` at every slice boundary, t = 0 to the end."""
        actor = self.enc.actors.get(name)
        if actor is None:  # a static obstacle: its pose, as constants
            static = self.enc.static[name]
            point = (const(static.x, self.ctx), const(static.y, self.ctx))
            return [point] * (self.enc.n_slices + 1)
        points = [(sv.x[0], sv.y[0]) for sv in actor.slices]
        return [*points, (actor.slices[-1].x[-1], actor.slices[-1].y[-1])]

    def _fresh(self, name: str, definition: z3.BoolRef) -> z3.BoolRef:
        b = z3.Bool(name, self.ctx)
        self.definitions.append(b == definition)
        return b

    def _lane_at(
        self, f: LaneFeature | LanesFeature, x: z3.ArithRef, y: z3.ArithRef, name: str
    ) -> Position:
        """The position "which regions hold the point (x, y)" (a point on a border: several)."""
        regions = self.enc.spec.road.regions()
        names = self.enc.spec.road.lane_regions()
        hull = self.enc.scenes.hull if f.actor in self.enc.actors else None
        literals = []
        for region in names:
            box = regions[region]
            sides = [
                x - const(box.xlo, self.ctx),
                const(box.xhi, self.ctx) - x,
                y - const(box.ylo, self.ctx),
                const(box.yhi, self.ctx) - y,
            ]
            # Sides that the road's hull implies (the actor stays on the road) cannot fail.
            implied = hull_implies(box, hull)
            kept = rows([e for e, skip in zip(sides, implied, strict=True) if not skip])
            literals.append(self._truth(f"feature.{name}.{region}", kept))
        outside = self._fresh(f"feature.{name}.none", z3.Not(z3.Or(literals)))
        return Position((*names, "none"), (*literals, outside))

    def _bins(self, f: BinsFeature) -> EncodedFeature:
        e = self.enc.point_value(f.expr)
        edges = [Fraction(v) for v in f.edges()]
        labels: list[str] = []
        literals: list[z3.BoolRef] = []
        bounds: list[tuple[float | None, float | None]] = []
        cells: list[tuple[Fraction | None, Fraction | None]] = [(None, edges[0])]
        cells += list(itertools.pairwise(edges))
        cells.append((edges[-1], None))
        for lo, hi in cells:
            if lo is None:
                label, name = f"<{number(float(edges[0]))}", "below"
            elif hi is None:
                label, name = f">={number(float(edges[-1]))}", "above"
            else:
                label = name = f"[{number(float(lo))},{number(float(hi))})"
            labels.append(label)
            literals.append(self._bin(f"feature.{f.text}.{name}", e, lo, hi))
            bounds.append((None if lo is None else float(lo), None if hi is None else float(hi)))
        self.definitions.append(_or(literals, self.ctx))
        return EncodedFeature(f, (Position(tuple(labels), tuple(literals)),), tuple(bounds))

    def _bin(
        self, name: str, e: z3.ArithRef, lo: Fraction | None, hi: Fraction | None
    ) -> z3.BoolRef:
        """A bin's literal: true only in [lo, hi - margin] (one bin holds; module doc).

        A value on an edge belongs to the bin above it, as the bins are closed below; a value
        within the margin below an edge belongs to no bin, so that the bin of every model is
        decided alike from floats. (Values pinned on an edge, such as a speed of 0 at the
        start, stay feasible.)
        """
        b = z3.Bool(name, self.ctx)
        mu = self.enc.margin
        if lo is not None:
            self.definitions.append(z3.Implies(b, e >= const(lo, self.ctx)))
        if hi is not None:
            self.definitions.append(z3.Implies(b, e <= const(hi - mu, self.ctx)))
        return b

    def _truth(self, name: str, cond: Rows) -> z3.BoolRef:
        """A literal that is true where ``cond`` holds, false where it is violated by the margin."""
        b = z3.Bool(name, self.ctx)
        self.definitions += [
            z3.Implies(b, cond.holds(self.ctx)),
            z3.Implies(z3.Not(b), cond.violated(self.ctx, self.enc.margin)),
        ]
        return b

    # -- models -------------------------------------------------------------------------

    def truth(self, model: z3.ModelRef) -> list[bool]:
        """Return the truth value of every literal in ``model`` (unconstrained ones are false).

        A caller that reads models in bulk may compute the same list itself, in the order of
        :attr:`literals`.
        """
        return [bool(z3.is_true(model.eval(lit, model_completion=True))) for lit in self.literals]

    def values(self, truth: Sequence[bool]) -> list[tuple[EncodedFeature, list[list[int]]]]:
        """Return, per feature and position, the indices of the true literals of ``truth``."""
        return [
            (
                ef,
                [
                    [k for k in range(len(p.literals)) if truth[start + k]]
                    for p, start in zip(ef.positions, starts, strict=True)
                ],
            )
            for ef, starts in zip(self.features, self._starts, strict=True)
        ]

    def key(self, truth: Sequence[bool]) -> tuple[str, dict[str, object]]:
        """Return the class key of a model (text) and the feature values for the record.

        Args:
            truth: The model's :meth:`truth`.
        """
        record: dict[str, object] = {}
        for ef, per in self.values(truth):
            f = ef.feature
            labels = [[p.labels[k] for k in ks] for p, ks in zip(ef.positions, per, strict=True)]
            if f.kind in _RECORDED:
                record[f.text] = _RECORDED[f.kind](labels)
            else:
                (ks,) = per
                record[f.text] = list(ef.bounds[ks[0]]) if ks else None
        kinds = [(ef.feature.kind, ef.feature.text) for ef in self.features]
        return class_key(kinds, record), record

    def blocking(self, truth: Sequence[bool], *, only: Collection[int] | None = None) -> z3.BoolRef:
        """Return the clause "some literal of the projection differs from a model".

        Args:
            truth: The model's :meth:`truth`.
            only: The features to compare (indices); all if None.
        """
        differ: list[z3.BoolRef] = []
        for i, (_, per) in enumerate(self.values(truth)):
            if only is None or i in only:
                differ += self._differ(i, [set(ks) for ks in per])
        return _or(differ, self.ctx)

    def bins(self, truth: Sequence[bool], binned: Sequence[int]) -> list[int | None]:
        """Return the bin index a model takes in each of the ``binned`` features."""
        values = self.values(truth)
        out: list[int | None] = []
        for i in binned:
            (ks,) = values[i][1]
            out.append(ks[0] if ks else None)
        return out

    def bins_from_record(
        self, record: Mapping[str, Any], binned: Sequence[int]
    ) -> list[int | None]:
        """Return the bin index a recorded class takes in each of the ``binned`` features."""
        out: list[int | None] = []
        for i in binned:
            ef = self.features[i]
            value = record.get(ef.feature.text)
            bounds = None if value is None else tuple(value)
            out.append(ef.bounds.index(bounds) if bounds in ef.bounds else None)
        return out

    def same_as(self, truth: Sequence[bool], only: Collection[int]) -> z3.BoolRef:
        """Return "the features ``only`` take the values they have in a model" (a conjunction)."""
        same: list[z3.BoolRef] = []
        for i, (_, per) in enumerate(self.values(truth)):
            if i not in only:
                continue
            for p, ks in zip(self.features[i].positions, per, strict=True):
                same += [lit if k in ks else z3.Not(lit) for k, lit in enumerate(p.literals)]
        return z3.And(same) if same else z3.BoolVal(True, self.ctx)

    def truth_from_record(self, record: Mapping[str, Any]) -> list[bool]:
        """Return the truth of the projection's literals for a recorded class (its ``features``).

        Raises:
            FormatError: The record does not hold this projection's features.
        """
        truth = [False] * len(self.literals)
        for i in range(len(self.features)):
            for start, ks in zip(self._starts[i], self._record_true(i, record), strict=True):
                for k in ks:
                    truth[start + k] = True
        return truth

    def bin_literal(self, feature: int, k: int) -> z3.BoolRef:
        """Return the literal of bin ``k`` of the binned feature ``feature``."""
        (position,) = self.features[feature].positions
        return position.literals[k]

    def blocking_from_record(
        self, record: Mapping[str, Any], *, only: Collection[int] | None = None
    ) -> z3.BoolRef:
        """Return the blocking clause of a recorded class (a scenario's ``features``).

        Args:
            record: The scenario's ``features``.
            only: The features to compare (indices); all if None.

        Raises:
            FormatError: The record does not hold this projection's features (another
                ``coverage:`` or N was used to make it).
        """
        differ: list[z3.BoolRef] = []
        for i in range(len(self.features)):
            if only is None or i in only:
                differ += self._differ(i, self._record_true(i, record))
        return _or(differ, self.ctx)

    def _record_true(self, i: int, record: Mapping[str, Any]) -> list[set[int]]:
        """Per position of feature ``i``, the indices of the literals a record makes true."""
        ef = self.features[i]
        f = ef.feature
        value = _recorded_value(f, record)
        try:
            if f.kind in ("scenes", "headings", "reverse", "lanes"):
                return _per_slice_true(ef, value)
            if f.kind == "lane":
                (p,) = ef.positions
                return [{p.labels.index(v) for v in value}]
        except (ValueError, TypeError):
            raise FormatError(
                f"feature {f.text!r} of a library scenario has a value this run does not know: "
                f"{value!r}"
            ) from None
        bounds = None if value is None else tuple(value)
        return [{ef.bounds.index(bounds)}] if bounds in ef.bounds else [set()]

    def _differ(self, i: int, true: Sequence[set[int]]) -> list[z3.BoolRef]:
        """Literals one of which must differ from a class whose true literals are ``true``.

        Feature ``i``'s positions: where exactly one literal of a position is true in every
        model (scenes, headings, directions, bins), negating the true one says it all; lane
        positions may have several true literals (a point on a lane boundary), so all of theirs
        are stated.
        """
        ef = self.features[i]
        out: list[z3.BoolRef] = []
        for p, start, ks in zip(ef.positions, self._starts[i], true, strict=True):
            if ef.feature.kind in ("lane", "lanes"):
                out += [
                    self._negation(start + k) if k in ks else lit
                    for k, lit in enumerate(p.literals)
                ]
            else:
                out += [self._negation(start + k) for k in sorted(ks)]
        return out

    def _negation(self, index: int) -> z3.BoolRef:
        """``Not(literals[index])``, made on first use and kept."""
        neg = self._negations[index]
        if neg is None:
            neg = self._negations[index] = z3.Not(self.literals[index])
        return neg


def _or(args: Sequence[z3.BoolRef], ctx: z3.Context) -> z3.BoolRef:
    """``z3.Or(args)``, the same term, in one C call (``z3.Or`` coerces every argument).

    No arguments give false (a projection without literals has one class).
    """
    if not args:
        return z3.BoolVal(False, ctx)
    array = (z3.Ast * len(args))(*[a.as_ast() for a in args])
    return z3.BoolRef(z3.Z3_mk_or(ctx.ref(), len(args), array), ctx)


def _position_starts(features: Sequence[EncodedFeature]) -> tuple[tuple[int, ...], ...]:
    """Per feature and position, the index of its first literal in the list of all literals."""
    starts: list[tuple[int, ...]] = []
    start = 0
    for ef in features:
        starts.append(
            tuple(
                start + sum(len(p.literals) for p in ef.positions[:i])
                for i in range(len(ef.positions))
            )
        )
        start += sum(len(p.literals) for p in ef.positions)
    return tuple(starts)


def _recorded_value(f: Feature, record: Mapping[str, Any]) -> Any:
    """The value a record holds for feature ``f``.

    Raises:
        FormatError: The record does not hold ``f`` (other coverage features made it).
    """
    if f.text not in record:
        raise FormatError(
            f"the library's scenarios have no feature {f.text!r}: they were made with "
            "other coverage features; resume with the same features"
        )
    return record[f.text]


def _per_slice_true(ef: EncodedFeature, value: object) -> list[set[int]]:
    """The true literals a record's list of labels, one per position, makes (lanes: several).

    Raises:
        FormatError: The record has another number of positions (another N).
        ValueError: A label this run does not know.
        TypeError: A value of the wrong type.
    """
    f = ef.feature
    if not isinstance(value, list) or len(value) != len(ef.positions):
        raise FormatError(
            f"feature {f.text!r} of a library scenario has {_count(value)} values, "
            f"this run has {len(ef.positions)}; resume with the same N"
        )
    if f.kind == "lanes":
        return [{p.labels.index(v) for v in vs} for p, vs in zip(ef.positions, value, strict=True)]
    return [{p.labels.index(str(v))} for p, v in zip(ef.positions, value, strict=True)]


def _count(value: object) -> int:
    return len(value) if isinstance(value, list) else 0


_RECORDED: dict[str, Callable[[list[list[str]]], object]] = {
    "scenes": lambda labels: [ls[0] if ls else "?" for ls in labels],
    "reverse": lambda labels: [ls[0] if ls else "?" for ls in labels],
    "headings": lambda labels: [int(ls[0]) if ls else -1 for ls in labels],
    "lane": lambda labels: labels[0],
    "lanes": lambda labels: labels,
}
""" Per kind of feature (bins aside), how a model's true labels at each position are recorded:
the one label (``?`` for none; a heading's interval index, -1 for none) or the list of them """


def _single(actor: str, attribute: str, time: float) -> Linear:
    return Linear((Term(1.0, actor, attribute, time),), 0.0, ">=", f"{actor}.{attribute}")


__all__ = ["EncodedFeature", "FeatureEncoding", "Position"]
