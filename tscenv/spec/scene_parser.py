"""Parse the scene language's atoms and quantities from text, with errors that quote the text.

:func:`parse_atom` reads one atom, a call (``in_lane(ego, right)``) or a linear relation over
actor attributes and named quantities (``ego.front - other.rear >= 2``, timed in time constraints:
``other.v@0 >= 10``), and :func:`parse_quantity` one named quantity's definition; both return the
frozen data types of :mod:`tscenv.spec.scene`. Every refusal is a ``SpecError`` that quotes the
text and says what the language allows; numbers and term counts are bounded by
``tscenv.spec.limits``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from tscenv.errors import SpecError
from tscenv.spec.limits import MAX_MAGNITUDE, over_limit
from tscenv.spec.scene import (
    AXES,
    AheadOf,
    Atom,
    Headway,
    InRegion,
    Linear,
    NoOverlap,
    Reversing,
    Speed,
    Stopped,
    TimeGap,
)
from tscenv.spec.scene_linear import NAME, is_number, parse_linear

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
    return parse_linear(tokens, text, timed, quantities or {})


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
    atom = parse_linear(tokens, text.strip(), False, quantities or {})
    return Linear(atom.terms, atom.constant, ">=", text.strip())


def _check_quantity_name(name: str) -> None:
    """A quantity's name is a name, and not one the language reserves."""
    if not isinstance(name, str) or not NAME.match(name):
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
    return len(body) == 1 and (is_number(body[0]) or NAME.match(body[0]) is not None)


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
