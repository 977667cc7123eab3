"""Small helpers to build exact linear z3 expressions from rational coefficients."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction

import z3

Coefficient = Fraction | int


def const(value: Coefficient | float, ctx: z3.Context) -> z3.ArithRef:
    """Return ``value`` as an exact z3 rational (a float is taken at its exact binary value).

    Numerals are cached per context: an encoding uses a few hundred distinct constants many
    thousand times, and building a z3 numeral is the slowest step of building a constraint.
    """
    frac = Fraction(value)
    cache: dict[Fraction, z3.ArithRef] = ctx.__dict__.setdefault("_tscenv_numerals", {})
    numeral = cache.get(frac)
    if numeral is None:
        numeral = cache[frac] = z3.Q(frac.numerator, frac.denominator, ctx)
    return numeral


def linear(
    terms: Iterable[tuple[Coefficient, z3.ArithRef]], ctx: z3.Context, offset: Coefficient = 0
) -> z3.ArithRef:
    """Return sum(c * e) + offset, dropping zero coefficients and keeping unit ones bare."""
    parts: list[z3.ArithRef] = []
    for coefficient, expr in terms:
        c = Fraction(coefficient)
        if c == 0:
            continue
        parts.append(expr if c == 1 else const(c, ctx) * expr)
    if offset:
        parts.append(const(offset, ctx))
    if not parts:
        return const(0, ctx)
    return parts[0] if len(parts) == 1 else z3.Sum(parts)


def apply_matrix(
    matrix: Sequence[Sequence[Coefficient]], exprs: Sequence[z3.ArithRef], ctx: z3.Context
) -> list[z3.ArithRef]:
    """Return the expressions ``matrix @ exprs`` (exact rational rows, e.g. a derivative matrix)."""
    return [linear(zip(row, exprs, strict=True), ctx) for row in matrix]
