"""Conditions that can be stated both ways: "holds" and "is violated by at least a margin".

A scene atom on a slice is a conjunction of linear rows ``e >= 0`` (one per control point of
the combined curve, property P1), and a formula combines atoms with all / any. The encoding
needs a formula's truth as a *function of the trajectory* (the canonical split, the canonical
heading labels, the class key): a Boolean ``T`` with ``T -> holds`` and ``not T -> violated``.
``violated`` is the strong negation: some row is below ``-margin``. Between the two lies a band
of width ``margin`` that no model may enter, so that a checker reading the trajectory from
floats decides every such truth the same way the solver did (``docs/encoding.md``, class keys).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

import z3

from tscenv.encoding.expr import all_of, any_of, const

Expr: TypeAlias = z3.ArithRef | Fraction


@dataclass(frozen=True, slots=True)
class Rows:
    """Linear rows that hold when every one is >= 0 (a constant row is a known Fraction)."""

    exprs: tuple[Expr, ...]

    def holds(self, ctx: z3.Context) -> z3.BoolRef:
        """Every row is >= 0."""
        return _and([_ge(e, Fraction(0), ctx) for e in self.exprs], ctx)

    def violated(self, ctx: z3.Context, margin: Fraction) -> z3.BoolRef:
        """Some row is <= -margin."""
        return _or([_le(e, -margin, ctx) for e in self.exprs], ctx)


@dataclass(frozen=True, slots=True)
class Lit:
    """A Boolean of the encoding (a reverse flag); its negation is exact."""

    value: z3.BoolRef

    def holds(self, ctx: z3.Context) -> z3.BoolRef:
        """The literal is true."""
        return self.value

    def violated(self, ctx: z3.Context, margin: Fraction) -> z3.BoolRef:
        """The literal is false."""
        return z3.Not(self.value)


@dataclass(frozen=True, slots=True)
class AllOf:
    """Every item holds."""

    items: tuple[Cond, ...]

    def holds(self, ctx: z3.Context) -> z3.BoolRef:
        """Every item holds."""
        return _and([c.holds(ctx) for c in self.items], ctx)

    def violated(self, ctx: z3.Context, margin: Fraction) -> z3.BoolRef:
        """Some item is violated."""
        return _or([c.violated(ctx, margin) for c in self.items], ctx)


@dataclass(frozen=True, slots=True)
class AnyOf:
    """Some item holds."""

    items: tuple[Cond, ...]

    def holds(self, ctx: z3.Context) -> z3.BoolRef:
        """Some item holds."""
        return _or([c.holds(ctx) for c in self.items], ctx)

    def violated(self, ctx: z3.Context, margin: Fraction) -> z3.BoolRef:
        """Every item is violated."""
        return _and([c.violated(ctx, margin) for c in self.items], ctx)


Cond: TypeAlias = Rows | Lit | AllOf | AnyOf


def rows(exprs: Sequence[Expr]) -> Rows:
    """The conjunction of ``e >= 0`` over ``exprs``."""
    return Rows(tuple(exprs))


def _ge(e: Expr, bound: Fraction, ctx: z3.Context) -> z3.BoolRef:
    if isinstance(e, Fraction):
        return z3.BoolVal(e >= bound, ctx)
    return e >= const(bound, ctx)


def _le(e: Expr, bound: Fraction, ctx: z3.Context) -> z3.BoolRef:
    if isinstance(e, Fraction):
        return z3.BoolVal(e <= bound, ctx)
    return e <= const(bound, ctx)


def _and(parts: list[z3.BoolRef], ctx: z3.Context) -> z3.BoolRef:
    kept = [p for p in parts if not z3.is_true(p)]
    if any(z3.is_false(p) for p in kept):
        return z3.BoolVal(False, ctx)
    if not kept:
        return z3.BoolVal(True, ctx)
    return kept[0] if len(kept) == 1 else all_of(kept)


def _or(parts: list[z3.BoolRef], ctx: z3.Context) -> z3.BoolRef:
    kept = [p for p in parts if not z3.is_false(p)]
    if any(z3.is_true(p) for p in kept):
        return z3.BoolVal(True, ctx)
    if not kept:
        return z3.BoolVal(False, ctx)
    return kept[0] if len(kept) == 1 else any_of(kept)


__all__ = ["AllOf", "AnyOf", "Cond", "Lit", "Rows", "rows"]
