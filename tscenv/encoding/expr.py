"""Small helpers to build exact linear z3 expressions from rational coefficients."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import Any

import z3

Coefficient = Fraction | int


def const(value: Coefficient | float, ctx: z3.Context) -> z3.ArithRef:
    """Return ``value`` as an exact z3 rational (a float is taken at its exact binary value).

    Numerals are cached per context: an encoding uses a few hundred distinct constants many
    thousand times, and building a z3 numeral is the slowest step of building a constraint. The
    cache is keyed by the exact value (an int, a float and a Fraction that are equal are one key).
    """
    cache: dict[Fraction | float, z3.ArithRef] = ctx.__dict__.setdefault("_tscenv_numerals", {})
    numeral = cache.get(value)
    if numeral is None:
        frac = Fraction(value)
        numeral = cache[frac] = z3.Q(frac.numerator, frac.denominator, ctx)
    return numeral


def linear(
    terms: Iterable[tuple[Coefficient, z3.ArithRef]], ctx: z3.Context, offset: Coefficient = 0
) -> z3.ArithRef:
    """Return sum(c * e) + offset, dropping zero coefficients and keeping unit ones bare.

    The terms are z3's own ``c * e`` and ``Sum``, made through its C API: every term of an
    encoding is real, so the Python API's sort coercion, a third of an encoding's time, has
    nothing to do (z3 raises on a term of another sort).
    """
    parts: list[z3.ArithRef] = []
    for c, expr in terms:
        if c == 0:
            continue
        parts.append(expr if c == 1 else _product(const(c, ctx), expr))
    if offset:
        parts.append(const(offset, ctx))
    if not parts:
        return const(0, ctx)
    if len(parts) == 1:
        return parts[0]
    return z3.ArithRef(z3.Z3_mk_add(ctx.ref(), len(parts), _array(parts)), ctx)


def _product(numeral: z3.ArithRef, expr: z3.ArithRef) -> z3.ArithRef:
    """``numeral * expr`` as z3's ``*`` makes it for two reals (z3 refuses other sorts)."""
    return z3.ArithRef(z3.Z3_mk_mul(numeral.ctx.ref(), 2, _array((numeral, expr))), numeral.ctx)


def all_of(parts: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """``z3.And(parts)`` for one or more Boolean terms, through z3's C API (no coercion)."""
    ctx = parts[0].ctx
    return z3.BoolRef(z3.Z3_mk_and(ctx.ref(), len(parts), _array(parts)), ctx)


def any_of(parts: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """``z3.Or(parts)`` for one or more Boolean terms, through z3's C API (no coercion)."""
    ctx = parts[0].ctx
    return z3.BoolRef(z3.Z3_mk_or(ctx.ref(), len(parts), _array(parts)), ctx)


def _array(exprs: Sequence[z3.ExprRef]) -> Any:
    """The ASTs of ``exprs`` as a C array for z3's API."""
    return (z3.Ast * len(exprs))(*(e.as_ast() for e in exprs))


def apply_matrix(
    matrix: Sequence[Sequence[Coefficient]], exprs: Sequence[z3.ArithRef], ctx: z3.Context
) -> list[z3.ArithRef]:
    """Return the expressions ``matrix @ exprs`` (exact rational rows, e.g. a derivative matrix)."""
    return [linear(zip(row, exprs, strict=True), ctx) for row in matrix]
