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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import z3

from tscenv.encoding.expr import const
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import FormatError
from tscenv.spec.coverage import Feature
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
        starts: list[tuple[int, ...]] = []
        start = 0
        for ef in self.features:
            starts.append(
                tuple(
                    start + sum(len(p.literals) for p in ef.positions[:i])
                    for i in range(len(ef.positions))
                )
            )
            start += sum(len(p.literals) for p in ef.positions)
        self._starts = tuple(starts)
        """ Per feature and position, the index in ``literals`` of its first literal """
        self._negations: list[z3.BoolRef | None] = [None] * len(self.literals)
        """ ``Not(literal)``, made once, when a blocking clause first needs it """

    # -- construction -------------------------------------------------------------------

    def _encode(self, f: Feature) -> EncodedFeature:
        enc = self.enc
        n = enc.n_slices
        if f.kind == "scenes":
            names = tuple(s.name for s in enc.spec.scenes)
            return EncodedFeature(f, tuple(Position(names, tuple(enc.active[i])) for i in range(n)))
        if f.kind in ("headings", "reverse"):
            assert f.actor is not None
            actor = enc.actors[f.actor]
            if f.kind == "headings":
                labels = tuple(str(j) for j in range(len(actor.constants)))
                return EncodedFeature(
                    f, tuple(Position(labels, tuple(sv.heading)) for sv in actor.slices)
                )
            return EncodedFeature(
                f,
                tuple(
                    Position(("F", "R"), (z3.Not(sv.reverse), sv.reverse)) for sv in actor.slices
                ),
            )
        if f.kind == "lane":
            return self._lane(f)
        return self._bins(f)

    def _fresh(self, name: str, definition: z3.BoolRef) -> z3.BoolRef:
        b = z3.Bool(name, self.ctx)
        self.definitions.append(b == definition)
        return b

    def _lane(self, f: Feature) -> EncodedFeature:
        assert f.actor is not None and f.time is not None
        regions = self.enc.spec.road.regions()
        if self.enc.spec.road.kind == "crossing":
            names = [k for k in regions if k.endswith(("_in", "_out"))] + ["crossing"]
        else:
            names = [str(k) for k in range(self.enc.spec.road.lanes)]
            if self.enc.spec.road.kind == "parking":
                names += [k for k in regions if k.startswith("bay")]
        x = self.enc.point_value(_single(f.actor, "x", f.time))
        y = self.enc.point_value(_single(f.actor, "y", f.time))
        literals = []
        for name in names:
            box = regions[name]
            inside = z3.And(
                x >= const(box.xlo, self.ctx),
                x <= const(box.xhi, self.ctx),
                y >= const(box.ylo, self.ctx),
                y <= const(box.yhi, self.ctx),
            )
            literals.append(self._fresh(f"feature.{f.text}.{name}", inside))
        outside = self._fresh(f"feature.{f.text}.none", z3.Not(z3.Or(literals)))
        return EncodedFeature(f, (Position((*names, "none"), (*literals, outside)),))

    def _bins(self, f: Feature) -> EncodedFeature:
        assert f.expr is not None
        e = self.enc.point_value(f.expr)
        edges = [Fraction(v) for v in f.edges()]
        labels: list[str] = []
        literals: list[z3.BoolRef] = []
        bounds: list[tuple[float | None, float | None]] = []
        below = self._fresh(f"feature.{f.text}.below", e < const(edges[0], self.ctx))
        labels.append(f"<{_num(edges[0])}")
        literals.append(below)
        bounds.append((None, float(edges[0])))
        for lo, hi in itertools.pairwise(edges):
            label = f"[{_num(lo)},{_num(hi)})"
            inside = z3.And(e >= const(lo, self.ctx), e < const(hi, self.ctx))
            labels.append(label)
            literals.append(self._fresh(f"feature.{f.text}.{label}", inside))
            bounds.append((float(lo), float(hi)))
        above = self._fresh(f"feature.{f.text}.above", e >= const(edges[-1], self.ctx))
        labels.append(f">={_num(edges[-1])}")
        literals.append(above)
        bounds.append((float(edges[-1]), None))
        return EncodedFeature(f, (Position(tuple(labels), tuple(literals)),), tuple(bounds))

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
        parts: list[str] = []
        record: dict[str, object] = {}
        for ef, per in self.values(truth):
            f = ef.feature
            labels = [
                "+".join(p.labels[k] for k in ks) or "?"
                for p, ks in zip(ef.positions, per, strict=True)
            ]
            if f.kind == "scenes":
                parts.append(f"scenes={_runs(labels)}")
                record[f.text] = labels
            elif f.kind in ("headings", "reverse"):
                parts.append(
                    f"{f.text}={''.join(labels) if f.kind == 'reverse' else ','.join(labels)}"
                )
                record[f.text] = (
                    labels if f.kind == "reverse" else [int(v.split("+")[0]) for v in labels]
                )
            elif f.kind == "lane":
                parts.append(f"{f.text}={labels[0]}")
                record[f.text] = labels[0].split("+")
            else:
                (ks,) = per
                parts.append(f"{f.text}={labels[0]}")
                record[f.text] = list(ef.bounds[ks[0]]) if ks else None
        return ";".join(parts), record

    def blocking(self, truth: Sequence[bool]) -> z3.BoolRef:
        """Return the clause "some literal of the projection differs from a model".

        Args:
            truth: The model's :meth:`truth`.
        """
        differ: list[z3.BoolRef] = []
        for i, (_, per) in enumerate(self.values(truth)):
            differ += self._differ(i, [set(ks) for ks in per])
        return _or(differ, self.ctx)

    def blocking_from_record(self, record: Mapping[str, Any]) -> z3.BoolRef:
        """Return the blocking clause of a recorded class (a scenario's ``features``).

        Raises:
            FormatError: The record does not hold this projection's features (another
                ``coverage:`` or N was used to make it).
        """
        differ: list[z3.BoolRef] = []
        for i, ef in enumerate(self.features):
            f = ef.feature
            if f.text not in record:
                raise FormatError(
                    f"the library's scenarios have no feature {f.text!r}: they were made with "
                    "other coverage features; resume with the same features"
                )
            value = record[f.text]
            if f.kind in ("scenes", "headings", "reverse"):
                if not isinstance(value, list) or len(value) != len(ef.positions):
                    raise FormatError(
                        f"feature {f.text!r} of a library scenario has {_count(value)} slices, "
                        f"this run has {len(ef.positions)}; resume with the same N"
                    )
                true = [{p.labels.index(str(v))} for p, v in zip(ef.positions, value, strict=True)]
            elif f.kind == "lane":
                (p,) = ef.positions
                true = [{p.labels.index(v) for v in value}]
            else:
                bounds = None if value is None else tuple(value)
                true = [{ef.bounds.index(bounds)}] if bounds in ef.bounds else [set()]
            differ += self._differ(i, true)
        return _or(differ, self.ctx)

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
            if ef.feature.kind == "lane":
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


def _count(value: object) -> int:
    return len(value) if isinstance(value, list) else 0


def _single(actor: str, attribute: str, time: float) -> Linear:
    return Linear((Term(1.0, actor, attribute, time),), 0.0, ">=", f"{actor}.{attribute}")


def _num(v: Fraction) -> str:
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(f)


def _runs(labels: list[str]) -> str:
    """``a a b b b`` -> ``a*2,b*3``."""
    out: list[str] = []
    count = 0
    for i, label in enumerate(labels):
        count += 1
        if i + 1 == len(labels) or labels[i + 1] != label:
            out.append(f"{label}*{count}")
            count = 0
    return ",".join(out)


__all__ = ["EncodedFeature", "FeatureEncoding", "Position"]
