"""Parse the scene language's linear relations over actor attributes and named quantities.

A linear atom is two sums of terms around one operator, ``ego.front - other.rear >= 2``: a term
is a number, an attribute (``ego.x``), a named quantity (``gap``) or a product with a number
(``2 * ego.v``), and in time constraints every attribute and quantity carries a time (``@0``,
``@end``). :func:`parse_linear` turns the tokens of :mod:`tscenv.spec.scene_parser` into a
:class:`~tscenv.spec.scene.Linear` with quantities expanded, refusing with a ``SpecError`` that
quotes the text a relation it cannot read, a time where none belongs, and a term count or a
number beyond ``tscenv.spec.limits``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_MAGNITUDE, MAX_TERMS, over_limit
from tscenv.spec.scene import ATTRIBUTES, Linear, Term

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
""" A name: an actor, attribute, quantity, call, region or lane """


def parse_linear(
    tokens: list[str], text: str, timed: bool, quantities: Mapping[str, Linear]
) -> Linear:
    """Parse the tokens of a linear atom into ``sum(terms) + constant  op  0``.

    Args:
        tokens: The atom's tokens (``_tokens`` of :mod:`tscenv.spec.scene_parser`).
        text: The atom's stripped text, quoted by the messages.
        timed: Whether attributes carry times (time constraints) or not (scenes).
        quantities: Named quantities the text may use like attributes.

    Raises:
        SpecError: The tokens are not a linear relation; the message says what is allowed.
    """
    at = _operator_index(tokens, text, timed)
    op = tokens[at]
    _check_operator(op, text, timed)
    left, c_left = _parse_sum(tokens[:at], text, timed, quantities)
    right, c_right = _parse_sum(tokens[at + 1 :], text, timed, quantities)
    terms = left + tuple(Term(-t.coefficient, t.actor, t.attribute, t.time) for t in right)
    if not terms:
        raise SpecError(f"{text!r} mentions no actor attribute such as ego.x")
    _check_size(list(terms), c_left - c_right, text)
    return Linear(terms, c_left - c_right, op, text)  # type: ignore[arg-type]


def _operator_index(tokens: list[str], text: str, timed: bool) -> int:
    """The index of the relation's one comparison operator."""
    ops = [i for i, t in enumerate(tokens) if t in (">=", "<=", "==", ">", "<", "=")]
    if len(ops) != 1:
        raise SpecError(
            f"{text!r} is neither a call atom nor one linear relation 'lhs >= rhs' "
            f"(operators >=, <={', ==' if timed else ''})"
        )
    return ops[0]


def _check_operator(op: str, text: str, timed: bool) -> None:
    """The operator is non-strict, and ``==`` appears only in time constraints."""
    if op in (">", "<", "="):
        raise SpecError(
            f"operator {op!r} in {text!r} is not allowed; use >= or <= (scenes that follow each "
            "other share an instant, so relations must be non-strict)"
        )
    if op == "==" and not timed:
        raise SpecError(
            f"'==' in {text!r} is allowed only in time constraints; scenes use >= or <= "
            "(for equality write both)"
        )


def _no_operator(tokens: list[str], i: int, text: str) -> SpecError:
    """The error for a term that follows another without + or - (a hint for ``2 ego.x``)."""
    hint = ""
    if is_number(tokens[i - 1]):
        hint = f"; write {tokens[i - 1]} * {''.join(tokens[i : i + 3])} for a coefficient"
    return SpecError(f"expected + or - before {tokens[i]!r} in {text!r}{hint}")


def _no_attribute(
    tokens: list[str], i: int, name: str, text: str, quantities: Mapping[str, Linear]
) -> SpecError:
    """The error for what is no ``actor.attribute`` (the closest quantity suggested)."""
    at = " ".join(tokens[i:]) or "end"
    known = ""
    if quantities:
        close = difflib.get_close_matches(name, list(quantities), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close and NAME.match(name) else ""
        known = f"{hint}; quantities: {', '.join(quantities)}"
    return SpecError(f"expected actor.attribute (like ego.x) at {at!r} in {text!r}{known}")


def _parse_sum(
    tokens: list[str], text: str, timed: bool, quantities: Mapping[str, Linear]
) -> tuple[tuple[Term, ...], float]:
    terms: list[Term] = []
    constant = 0.0
    i, sign = 0, 1.0
    if not tokens:
        raise SpecError(f"empty side of the relation in {text!r}")
    expect_term = True
    while i < len(tokens):
        tok = tokens[i]
        if tok in ("+", "-"):
            sign = sign * (-1.0 if tok == "-" else 1.0)
            i += 1
            expect_term = True
            continue
        if not expect_term:
            raise _no_operator(tokens, i, text)
        expect_term = False
        if _is_constant(tokens, i):
            constant += sign * _finite(tok, text)
            i += 1
        else:
            new, offset, i = _product(tokens, i, sign, text, timed, quantities)
            terms += new
            if offset is not None:
                constant += offset
            _check_size(terms, constant, text)
        sign = 1.0
    if expect_term:
        raise SpecError(f"{text!r} ends with an operator")
    _check_size(terms, constant, text)
    return tuple(terms), constant


def _term(
    tokens: list[str],
    i: int,
    factor: float,
    text: str,
    timed: bool,
    quantities: Mapping[str, Linear],
) -> tuple[list[Term], float | None, int]:
    """Read the quantity or ``actor.attribute`` (with its time) at token i, times ``factor``.

    Returns:
        Its terms, the constant it adds (a quantity's; None for an attribute) and the next index.
    """
    name = tokens[i] if i < len(tokens) else ""
    if name in quantities and (i + 1 >= len(tokens) or tokens[i + 1] != "."):
        return _quantity_term(tokens, i, factor, text, timed, quantities[name])
    return _attribute_term(tokens, i, factor, text, timed, quantities)


def _quantity_term(
    tokens: list[str], i: int, factor: float, text: str, timed: bool, q: Linear
) -> tuple[list[Term], float | None, int]:
    """Read the quantity ``q`` named at token i (with its time), times ``factor``."""
    time, i = _time(tokens, i + 1, tokens[i], text, timed)
    terms = [Term(factor * t.coefficient, t.actor, t.attribute, time) for t in q.terms]
    return terms, factor * q.constant, i


def _attribute_term(
    tokens: list[str],
    i: int,
    factor: float,
    text: str,
    timed: bool,
    quantities: Mapping[str, Linear],
) -> tuple[list[Term], float | None, int]:
    """Read the ``actor.attribute`` at token i (with its time), times ``factor``."""
    name = tokens[i] if i < len(tokens) else ""
    if i + 2 >= len(tokens) or tokens[i + 1] != "." or not NAME.match(tokens[i]):
        raise _no_attribute(tokens, i, name, text, quantities)
    actor, attribute = tokens[i], tokens[i + 2]
    if attribute not in ATTRIBUTES:
        raise SpecError(
            f"unknown attribute {attribute!r} in {text!r}; allowed: {', '.join(ATTRIBUTES)} "
            "(v is the speed)"
        )
    time, i = _time(tokens, i + 3, f"{actor}.{attribute}", text, timed)
    return [Term(factor, actor, attribute, time)], None, i


def _is_constant(tokens: list[str], i: int) -> bool:
    """Whether token i is a number that stands alone (not a coefficient before ``*``)."""
    return is_number(tokens[i]) and (i + 1 >= len(tokens) or tokens[i + 1] != "*")


def _product(
    tokens: list[str],
    i: int,
    sign: float,
    text: str,
    timed: bool,
    quantities: Mapping[str, Linear],
) -> tuple[list[Term], float | None, int]:
    """Read the term at token i, with its optional coefficient ``NUMBER *``, times ``sign``."""
    coefficient = 1.0
    if is_number(tokens[i]):
        coefficient = _finite(tokens[i], text)
        i += 2
    return _term(tokens, i, sign * coefficient, text, timed, quantities)


def _check_size(terms: list[Term], constant: float, text: str) -> None:
    """At most MAX_TERMS terms, every coefficient and the constant at most MAX_MAGNITUDE."""
    if len(terms) > MAX_TERMS:
        raise SpecError(over_limit(f"{text!r} with {len(terms)} terms", MAX_TERMS, "MAX_TERMS"))
    for value in (constant, *(t.coefficient for t in terms)):
        if not abs(value) <= MAX_MAGNITUDE:
            raise SpecError(
                f"number {value:g} in {text!r} "
                + over_limit("", MAX_MAGNITUDE, "MAX_MAGNITUDE").lstrip()
            )


def _time(tokens: list[str], i: int, what: str, text: str, timed: bool) -> tuple[float | None, int]:
    """Read the optional ``@TIME`` of ``what`` at token i; return the time and the next index."""
    if i < len(tokens) and tokens[i] == "@":
        return _stamp(tokens, i, what, text, timed), i + 2
    if timed:
        raise SpecError(f"{what} in {text!r} needs a time: {what}@0")
    return None, i


def _stamp(tokens: list[str], i: int, what: str, text: str, timed: bool) -> float:
    """Read the time after the ``@`` at token i: seconds, or ``end`` (inf)."""
    if not timed:
        raise SpecError(
            f"{what}@... in {text!r}: scenes hold over whole slices and take "
            "no times; put timed relations under 'constraints'"
        )
    if i + 1 >= len(tokens):
        raise SpecError(f"missing time after '@' in {text!r}")
    stamp = tokens[i + 1]
    if stamp == "end":
        return math.inf
    if is_number(stamp):
        return _finite(stamp, text)
    if stamp in ("+", "-"):
        raise SpecError(
            f"time {''.join(tokens[i + 1 : i + 3])} in {text!r} has a sign; times are "
            "seconds from the start, >= 0, or 'end'"
        )
    raise SpecError(f"time {stamp!r} in {text!r} must be a number of seconds (>= 0) or 'end'")


def _finite(tok: str, text: str) -> float:
    value = float(tok)
    if not math.isfinite(value):
        raise SpecError(f"number {tok!r} in {text!r} is too large")
    if abs(value) > MAX_MAGNITUDE:
        raise SpecError(
            f"number {tok!r} in {text!r} " + over_limit("", MAX_MAGNITUDE, "MAX_MAGNITUDE").lstrip()
        )
    return value


def is_number(tok: str) -> bool:
    """Whether the token ``tok`` is a number (it starts with a digit, or is ``.`` and digits)."""
    return bool(tok) and (tok[0].isdigit() or (tok[0] == "." and len(tok) > 1))
