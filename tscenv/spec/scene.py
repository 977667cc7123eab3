"""The scene language: atoms over actor attributes, monotone combinations, and their text syntax.

An atom is written as a call, ``in_lane(ego, right)``, or as a linear relation over actor
attributes, ``ego.front - other.rear >= 2``. Attributes: ``x``, ``y`` (the rear-axle reference
point), ``front``, ``rear``, ``left``, ``right`` (the body's bounding-box extremes in the road
frame: max x, min x, max y, min y) and ``v`` (speed). In time constraints every attribute carries a
time, ``other.v@0`` or ``ego.x@end``. A named quantity (the scenario's ``quantities:``, e.g.
``gap: other.rear - ego.front``) stands for its linear expression wherever an attribute may,
with a time where attributes take one: ``gap >= 5`` in a scene, ``gap@0 >= 10`` in a constraint.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_MAGNITUDE, MAX_TERMS, over_limit

ATTRIBUTES = ("x", "y", "front", "rear", "left", "right", "v")
""" Attributes a linear atom may use """

Axis = Literal["x", "y", "-x", "-y"]
AXES: tuple[Axis, ...] = ("x", "y", "-x", "-y")


@dataclass(frozen=True, slots=True)
class Term:
    """``coefficient * actor.attribute`` (at ``time`` seconds, or the end for ``math.inf``)."""

    coefficient: float
    actor: str
    attribute: str
    time: float | None = None


BOUNDARY_TOL = 1e-9
""" How far from a whole number of slices a time may be and still name that boundary [slices] """


def slice_boundary(t: float, slice_duration: float) -> int | None:
    """The index of the slice boundary at ``t`` seconds, or None if ``t`` is not one.

    The one conversion of a timed attribute's time (``ego.x@4``) to a boundary, used by the spec's
    checks and the encoding alike; ``t`` must be finite (``@end`` is ``math.inf``, the caller's).
    """
    k = t / slice_duration
    return round(k) if t >= 0 and abs(k - round(k)) <= BOUNDARY_TOL else None


@dataclass(frozen=True, slots=True)
class Linear:
    """``sum(terms) + constant  op  0`` with op one of ``>=``, ``<=``, ``==``."""

    terms: tuple[Term, ...]
    constant: float
    op: Literal[">=", "<=", "=="]
    text: str


@dataclass(frozen=True, slots=True)
class InRegion:
    """The actor's whole body lies in the named region (a lane is a region)."""

    actor: str
    region: str
    text: str


@dataclass(frozen=True, slots=True)
class AheadOf:
    """``a``'s trailing edge is at least ``gap`` ahead of ``b``'s leading edge along ``axis``."""

    a: str
    b: str
    gap: float
    axis: Axis
    text: str


@dataclass(frozen=True, slots=True)
class TimeGap:
    """``b`` is ahead of ``a`` along x and gap >= seconds * (a.v - b.v) (Example 2 of the paper)."""

    a: str
    b: str
    seconds: float
    text: str


@dataclass(frozen=True, slots=True)
class Headway:
    """``b`` is ahead of ``a`` along x and gap >= seconds * a.v (Example 1's time headway)."""

    a: str
    b: str
    seconds: float
    text: str


@dataclass(frozen=True, slots=True)
class Speed:
    """The actor's speed stays within [lo, hi] m/s."""

    actor: str
    lo: float
    hi: float
    text: str


@dataclass(frozen=True, slots=True)
class Stopped:
    """The actor stands still during the whole slice."""

    actor: str
    text: str


@dataclass(frozen=True, slots=True)
class Reversing:
    """The actor drives backwards (it moves, and only backwards) during the slice."""

    actor: str
    text: str


@dataclass(frozen=True, slots=True)
class NoOverlap:
    """The two actors' bodies do not overlap."""

    a: str
    b: str
    text: str


Atom = Linear | InRegion | AheadOf | TimeGap | Headway | Speed | Stopped | Reversing | NoOverlap


@dataclass(frozen=True, slots=True)
class All:
    """Every item holds."""

    items: tuple[Formula, ...]


@dataclass(frozen=True, slots=True)
class Any:
    """At least one item holds."""

    items: tuple[Formula, ...]


Formula = Atom | All | Any


def atoms_of(formula: Formula) -> list[Atom]:
    """Return the atoms of ``formula`` in order."""
    if isinstance(formula, (All, Any)):
        return [a for item in formula.items for a in atoms_of(item)]
    return [formula]


def actors_of(atom: Atom) -> tuple[str, ...]:
    """Return the actors an atom mentions."""
    if isinstance(atom, Linear):
        return tuple(dict.fromkeys(t.actor for t in atom.terms))
    if isinstance(atom, (AheadOf, TimeGap, Headway, NoOverlap)):
        return (atom.a, atom.b)
    return (atom.actor,)


# --------------------------------------------------------------------------- text syntax

_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>>=|<=|==|[-+*(),.@=<>]))"
)

_CALLS: dict[str, tuple[str, ...]] = {
    "in_lane": ("actor", "lane"),
    "in_region": ("actor", "region"),
    "ahead_of": ("a", "b", "gap?", "axis?"),
    "time_gap": ("a", "b", "seconds"),
    "headway": ("a", "b", "seconds"),
    "speed": ("actor", "min", "max"),
    "stopped": ("actor",),
    "reversing": ("actor",),
    "no_overlap": ("a", "b"),
}
""" Call atoms and their parameters (``?`` marks optional ones) """

_UNICODE = {"≥": ">=", "≤": "<=", "≠": "two atoms (there is no !=)", "−": "-", "×": "*"}
""" Characters people type for an ASCII operator """

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _tokens(text: str) -> list[str]:
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            rest = text[pos:].lstrip()
            how = "atoms use names, numbers, + - * . @ ( ) , and >= <= (== in time constraints)"
            if rest[0] in _UNICODE:
                how = f"write {_UNICODE[rest[0]]} for {rest[0]}"
            raise SpecError(f"cannot read {rest!r} in atom {text!r}; {how}")
        out.append(m.group().strip())
        pos = m.end()
    return out


def parse_atom(
    text: str, *, timed: bool = False, quantities: Mapping[str, Linear] | None = None
) -> Atom:
    """Parse one atom from its text.

    Args:
        text: ``in_lane(ego, right)``, ``ego.front - other.rear >= 2``, ...
        timed: Whether attributes carry times (``ego.x@0``); required in time constraints and
            forbidden in scenes, which hold over whole slices.
        quantities: Named quantities (:func:`parse_quantity`) the text may use like attributes.

    Raises:
        SpecError: The text is not an atom; the message says what is allowed.
    """
    if not isinstance(text, str) or not text.strip():
        raise SpecError(f"an atom must be a non-empty string, got {text!r}")
    tokens = _tokens(text)
    text = text.strip()
    if len(tokens) >= 2 and tokens[1] == "(":
        _check_call_allowed(tokens, text, timed)
        return _parse_call(tokens, text)
    _refuse_bare_call(tokens, text)
    return _parse_linear(tokens, text, timed, quantities or {})


def _check_call_allowed(tokens: list[str], text: str, timed: bool) -> None:
    """A call atom names a known call and stands outside time constraints."""
    if timed:
        raise SpecError(
            f"{text!r} is a call atom, but time constraints take only linear relations over "
            "timed attributes, e.g. 'other.v@0 >= 10'; put call atoms in a scene or 'always'"
        )
    if tokens[0] not in _CALLS:
        raise SpecError(
            f"unknown atom {tokens[0]!r} in {text!r}{_suggest(tokens[0])}; "
            f"known: {', '.join(sorted(_CALLS))}"
        )


def _refuse_bare_call(tokens: list[str], text: str) -> None:
    """A call's name is not written without its arguments (``in_lane`` alone)."""
    if tokens[0] in _CALLS and (len(tokens) == 1 or tokens[1] != "."):
        raise SpecError(f"{tokens[0]!r} in {text!r} is a call atom: write {_signature(tokens[0])}")


def parse_quantity(name: str, text: str, quantities: Mapping[str, Linear] | None = None) -> Linear:
    """Parse a named quantity's definition, a linear expression without times.

    Args:
        name: The quantity's name, ``gap``.
        text: Its expression, ``other.rear - ego.front``; it may use earlier ``quantities``.
        quantities: The quantities defined before it.

    Returns:
        The expression as ``Linear(terms, constant, ">=", text)`` (the relation is unused).

    Raises:
        SpecError: A bad name or expression.
    """
    _check_quantity_name(name)
    _check_quantity_text(name, text)
    tokens = _tokens(f"{text} >= 0")
    atom = _parse_linear(tokens, text.strip(), False, quantities or {})
    return Linear(atom.terms, atom.constant, ">=", text.strip())


def _check_quantity_name(name: str) -> None:
    """A quantity's name is a name, and not one the language reserves."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise SpecError(f"quantity name {name!r} must be a name such as gap (letters, digits, _)")
    if name in _CALLS or name == "end":
        raise SpecError(f"quantity name {name!r} is reserved; choose another name")


def _check_quantity_text(name: str, text: str) -> None:
    """A quantity's definition is a non-empty expression, with no relation and no times."""
    if not isinstance(text, str) or not text.strip():
        raise SpecError(f"quantity {name!r} must be a linear expression such as other.rear - ego.x")
    if any(op in text for op in (">", "<", "=")):
        raise SpecError(
            f"quantity {name!r} must be an expression, not a relation (no >=, <=, ==): {text!r}"
        )
    if "@" in text:
        raise SpecError(
            f"quantity {name!r} takes no times ({text!r}): write the expression without @ "
            f"and the time where it is used, {name}@0"
        )


def _signature(name: str) -> str:
    return f"{name}({', '.join(p.rstrip('?') for p in _CALLS[name])})"


def _suggest(name: str) -> str:
    close = difflib.get_close_matches(name, list(_CALLS), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _call_args(tokens: list[str], text: str) -> list[str]:
    """The arguments of ``name ( arg , arg ... )``: names, numbers, or either with a sign."""
    close = _closing_paren(tokens, text)
    groups = _argument_groups(tokens[2:close])
    if groups == [[]]:
        return []
    for group in groups:
        if not _is_argument(group):
            raise SpecError(_argument_problem(" ".join(group), text))
    return ["".join(group) for group in groups]


def _closing_paren(tokens: list[str], text: str) -> int:
    """The index of the call's ')', which must end the atom."""
    if ")" not in tokens:
        raise SpecError(
            f"missing ')' in {text!r} (inside [a, b] YAML splits at commas: quote the atom "
            "or write one atom per '- ' line)"
        )
    close = tokens.index(")")
    if close != len(tokens) - 1:
        raise SpecError(
            f"unexpected {' '.join(tokens[close + 1 :])!r} after the call in {text!r}; "
            "a call atom stands alone (combine atoms with all/any)"
        )
    return close


def _argument_groups(tokens: list[str]) -> list[list[str]]:
    """The tokens between a call's parentheses, split at commas (``[[]]`` for none)."""
    groups: list[list[str]] = [[]]
    for tok in tokens:
        if tok == ",":
            groups.append([])
        else:
            groups[-1].append(tok)
    return groups


def _is_argument(group: list[str]) -> bool:
    """Whether the tokens of one argument are a name or a number, either with a sign."""
    body = group[1:] if len(group) == 2 and group[0] in ("+", "-") else group
    return len(body) == 1 and (_is_number(body[0]) or _NAME.match(body[0]) is not None)


def _argument_problem(got: str, text: str) -> str:
    """Why the argument written ``got`` (empty for a missing one) cannot be read."""
    if not got:
        return f"empty argument in {text!r}; arguments are separated by single commas"
    return (
        f"cannot read argument {got!r} in {text!r}; arguments are names or numbers "
        "separated by commas"
    )


def _parse_call(tokens: list[str], text: str) -> Atom:
    name = tokens[0]
    args = _call_args(tokens, text)
    params = _CALLS[name]
    _check_arity(name, args, text)
    if len(params) > 1 and params[1] == "b" and args[0] == args[1]:
        raise SpecError(f"{name} relates two different actors, got {args[0]!r} twice in {text!r}")

    return _call_atom(name, args, text)


def _check_arity(name: str, args: list[str], text: str) -> None:
    """Call ``name`` has all its required arguments and no more than all its parameters."""
    params = _CALLS[name]
    required = [p for p in params if not p.endswith("?")]
    if not len(required) <= len(args) <= len(params):
        raise SpecError(
            f"{name} takes {'' if len(required) == len(params) else 'at least '}"
            f"{len(required)} argument(s), {_signature(name)}, got {len(args)} in {text!r}"
        )


def _call_number(name: str, args: list[str], i: int, text: str) -> float:
    """Argument ``i`` of call ``name``: a finite number within MAX_MAGNITUDE."""
    param = _CALLS[name][i].rstrip("?")
    try:
        value = float(args[i])
    except ValueError:
        raise SpecError(f"{name}: {param} must be a number, got {args[i]!r} in {text!r}") from None
    if not math.isfinite(value):
        raise SpecError(f"{name}: {param} must be finite in {text!r}")
    if abs(value) > MAX_MAGNITUDE:
        raise SpecError(
            f"{name}: {param} "
            + over_limit(f"{value:g}", MAX_MAGNITUDE, "MAX_MAGNITUDE")
            + f" in {text!r}"
        )
    return value


def _call_atom(name: str, args: list[str], text: str) -> Atom:
    """The atom of call ``name`` with arguments of a count already checked."""
    return _CALL_ATOMS[name](_Call(name, args, text))


@dataclass(frozen=True, slots=True)
class _Call:
    """A call atom as written: its name, its arguments (their count checked) and its text."""

    name: str
    args: list[str]
    text: str

    def number(self, i: int) -> float:
        """Argument ``i``, a finite number within MAX_MAGNITUDE."""
        return _call_number(self.name, self.args, i, self.text)


def _ahead_of(c: _Call) -> AheadOf:
    gap = c.number(2) if len(c.args) > 2 else 0.0
    axis = c.args[3] if len(c.args) > 3 else "x"
    if axis not in AXES:
        raise SpecError(
            f"ahead_of: axis must be one of {', '.join(AXES)}, got {axis!r} in {c.text!r}"
        )
    return AheadOf(c.args[0], c.args[1], gap, axis, c.text)


def _gap_seconds(c: _Call) -> float:
    """The seconds of ``time_gap`` or ``headway``, at least 0."""
    seconds = c.number(2)
    if seconds < 0:
        raise SpecError(f"{c.name}: seconds must be >= 0, got {seconds:g} in {c.text!r}")
    return seconds


def _speed(c: _Call) -> Speed:
    lo, hi = c.number(1), c.number(2)
    if not 0 <= lo <= hi:
        raise SpecError(f"speed: need 0 <= min <= max, got [{lo:g}, {hi:g}] in {c.text!r}")
    return Speed(c.args[0], lo, hi, c.text)


_CALL_ATOMS: dict[str, Callable[[_Call], Atom]] = {
    "in_lane": lambda c: InRegion(c.args[0], c.args[1], c.text),
    "in_region": lambda c: InRegion(c.args[0], c.args[1], c.text),
    "ahead_of": _ahead_of,
    "time_gap": lambda c: TimeGap(c.args[0], c.args[1], _gap_seconds(c), c.text),
    "headway": lambda c: Headway(c.args[0], c.args[1], _gap_seconds(c), c.text),
    "speed": _speed,
    "stopped": lambda c: Stopped(c.args[0], c.text),
    "reversing": lambda c: Reversing(c.args[0], c.text),
    "no_overlap": lambda c: NoOverlap(c.args[0], c.args[1], c.text),
}
""" The atom each call of :data:`_CALLS` makes from its arguments """


def _parse_linear(
    tokens: list[str], text: str, timed: bool, quantities: Mapping[str, Linear]
) -> Linear:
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
    if _is_number(tokens[i - 1]):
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
        hint = f" (did you mean {close[0]!r}?)" if close and _NAME.match(name) else ""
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
    if i + 2 >= len(tokens) or tokens[i + 1] != "." or not _NAME.match(tokens[i]):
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
    return _is_number(tokens[i]) and (i + 1 >= len(tokens) or tokens[i + 1] != "*")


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
    if _is_number(tokens[i]):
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
    if _is_number(stamp):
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


def _is_number(tok: str) -> bool:
    return bool(tok) and (tok[0].isdigit() or (tok[0] == "." and len(tok) > 1))
