"""Turn a z3 model into a ConcreteScenario of floats: the point where z3 stops."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

import numpy as np
import z3
from z3 import z3core

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.problem import Encoding
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.config import EncodingConfig

Leaf = tuple[Any, bool]
""" A constant's declaration (a C pointer) and whether the term is its negation """


class TermIndex:
    """The constant behind each term, resolved once, for :class:`ModelValues`.

    With the constants resolved, many models are read through z3's C API without building a
    Python z3 object per value. A term is a *leaf* when it is an uninterpreted constant or the
    negation of one; any other term is evaluated with ``model.eval``. The index holds every term
    it has seen, so that ``id(term)`` stays unique while the index lives.
    """

    def __init__(self) -> None:
        self._leaves: dict[int, tuple[z3.ExprRef, Leaf | None, z3.FuncDeclRef | None]] = {}

    def leaf(self, term: z3.ExprRef) -> Leaf | None:
        """Return the leaf of ``term``, or None when it is not one."""
        hit = self._leaves.get(id(term))
        if hit is not None and hit[0] is term:
            return hit[1]
        negated = z3.is_not(term)
        inner = term.arg(0) if negated else term
        decl = inner.decl() if z3.is_const(inner) else None
        if decl is not None and decl.kind() != z3.Z3_OP_UNINTERPRETED:
            decl = None  # a numeral, true or false
        leaf = None if decl is None else (decl.ast, negated)
        self._leaves[id(term)] = (term, leaf, decl)  # decl kept: its pointer stays valid
        return leaf


class ModelValues:
    """Exact values of terms in one model, read from its constant interpretations.

    The values are those ``model.eval(term, model_completion=True)`` gives. A constant the
    model does not interpret, or whose interpretation is not a value, is evaluated with
    ``model.eval`` (model completion, exactly as before); numbers are exact (numerator,
    denominator) pairs of Python ints, parsed from z3's own rational text.

    Args:
        model: The model.
        index: Resolved terms shared over many models of one context (a fresh one if None).
    """

    def __init__(self, model: z3.ModelRef, index: TermIndex | None = None) -> None:
        self.model = model
        self.index = index if index is not None else TermIndex()
        self._ctx = model.ctx.ref()
        self._bools: dict[int, bool] = {}
        self._rationals: dict[int, tuple[int, int]] = {}
        """ Values read so far, by the term's id (the index holds the term: the id stays its) """

    def rational(self, term: z3.ExprRef) -> tuple[int, int]:
        """Return the value of an arithmetic term as (numerator, denominator), in lowest terms."""
        leaf = self.index.leaf(term)  # holds ``term``: its id stays unique for the cache
        hit = self._rationals.get(id(term))
        if hit is None:
            hit = self._rationals[id(term)] = self._read_rational(term, leaf)
        return hit

    def _read_rational(self, term: z3.ExprRef, leaf: Leaf | None) -> tuple[int, int]:
        if leaf is not None:
            interp = z3core.Z3_model_get_const_interp(self._ctx, self.model.model, leaf[0])
            if interp:  # a NULL pointer when the model does not interpret the constant
                try:
                    text = z3core.Z3_get_numeral_string(self._ctx, interp)
                except z3.Z3Exception:
                    text = ""  # not a numeral: evaluate below
                if text:
                    num, _, den = text.partition("/")
                    return int(num), int(den) if den else 1
        value = self.model.eval(term, model_completion=True)
        if not z3.is_rational_value(value):
            raise TypeError(f"{term} has no rational value in the model: {value}")
        return value.numerator_as_long(), value.denominator_as_long()

    def fraction(self, term: z3.ExprRef) -> Fraction:
        """Return the exact value of an arithmetic term."""
        num, den = self.rational(term)
        return Fraction(num, den)

    def float_of(self, term: z3.ExprRef) -> float:
        """Return the value of an arithmetic term as the nearest float.

        Python's int / int division rounds correctly, subnormals and huge numerators included;
        z3's own ``Z3_get_numeral_double`` does not (it overflows to inf for large numerators
        and denominators, which hypothesis found).
        """
        num, den = self.rational(term)
        return float(num / den)

    def bool_of(self, term: z3.ExprRef) -> bool:
        """Return the truth value of a Boolean term (unconstrained terms give False)."""
        leaf = self.index.leaf(term)  # holds ``term``: its id stays unique for the cache
        hit = self._bools.get(id(term))
        if hit is not None:
            return hit
        value: bool | None = None
        if leaf is not None:
            interp = z3core.Z3_model_get_const_interp(self._ctx, self.model.model, leaf[0])
            if interp:  # a NULL pointer when the model does not interpret the constant
                lbool = z3core.Z3_get_bool_value(self._ctx, interp)
                if lbool == z3.Z3_L_TRUE:
                    value = not leaf[1]
                elif lbool == z3.Z3_L_FALSE:
                    value = leaf[1]
        if value is None:
            value = bool(z3.is_true(self.model.eval(term, model_completion=True)))
        self._bools[id(term)] = value
        return value

    def bools_of(self, terms: Sequence[z3.ExprRef]) -> list[bool]:
        """Return the truth values of ``terms``."""
        return [self.bool_of(t) for t in terms]


def actor_trajectory(
    actor: ActorEncoding, model: z3.ModelRef, values: ModelValues | None = None
) -> ActorTrajectory:
    """Read one actor's control points, reverse flags and heading intervals from ``model``.

    ``values`` (of ``model``) reuses resolved terms and values read already.
    """
    read = values if values is not None else ModelValues(model)
    slices = []
    for sv in actor.slices:
        points = np.array(
            [[read.float_of(x), read.float_of(y)] for x, y in zip(sv.x, sv.y, strict=True)]
        )
        chosen = [j for j, h in enumerate(sv.heading) if read.bool_of(h)]
        slices.append(
            SliceCurve(
                points=points,
                reverse=read.bool_of(sv.reverse),
                heading_interval_deg=actor.constants[chosen[0]].degrees,
            )
        )
    return ActorTrajectory(
        params=actor.params,
        slices=tuple(slices),
        intervals_deg=tuple(c.degrees for c in actor.constants),
    )


def to_concrete(
    encoding: Encoding,
    model: z3.ModelRef,
    *,
    abstract: str,
    seed: int = 0,
    index: int = 0,
    scene_of_slice: Sequence[str] = (),
    class_key: str = "",
    features: Mapping[str, Any] | None = None,
    road: Mapping[str, Any] | None = None,
) -> ConcreteScenario:
    """Build the ConcreteScenario of ``model``; floats are the nearest doubles to z3's rationals."""
    values = ModelValues(model)
    return ConcreteScenario(
        id=f"{abstract}-{index:07d}",
        abstract=abstract,
        seed=seed,
        index=index,
        degree=encoding.config.degree,
        slice_duration=float(encoding.slice_duration),
        n_slices=encoding.n_slices,
        scene_of_slice=tuple(scene_of_slice),
        class_key=class_key,
        features=dict(features or {}),
        actors={
            name: actor_trajectory(actor, model, values) for name, actor in encoding.actors.items()
        },
        road=dict(road or {}),
        extra=smoothness_record(encoding.config),
    )


def smoothness_record(config: EncodingConfig) -> dict[str, Any]:
    """The encoding fields a concrete scenario records (``key_margin``, ``continuity``, ...).

    ``continuity`` and ``steering_rate_max_deg`` are written where set. The verifier checks C2
    and the steering rate of scenarios that claim them, and decides the
    labels and feature values of the class key with half the key margin.
    """
    out: dict[str, Any] = {"key_margin": config.key_margin}
    if config.continuity == "C2":
        out["continuity"] = "C2"
    if config.steering_rate_max is not None:
        out["steering_rate_max_deg"] = math.degrees(config.steering_rate_max)
    return out
