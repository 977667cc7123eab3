"""Typed reads of YAML nodes, each refusing a wrong value with a SpecError at the node's line.

:class:`_NodeReader` reads the nodes that :mod:`tscenv.spec.yaml_tree` composes as mappings (with
their allowed and required keys), sequences, numbers, whole numbers, strings, names, choices and
booleans, and places a location-less SpecError raised while building a spec object at the node it
came from; the scenario reader of :mod:`tscenv.spec.loader` builds its sections on these reads.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Collection, Iterable
from typing import Any as AnyValue
from typing import TypeVar

from tscenv.errors import SpecError
from tscenv.spec.config import choice_problem
from tscenv.spec.limits import MAX_MAGNITUDE, MAX_NAME_LENGTH, over_limit
from tscenv.spec.yaml_tree import Node, _child, _joined_key, _kind

T = TypeVar("T")

_EXPONENT = re.compile(r"[-+]?\d+(\.\d*)?[eE][-+]?\d+\Z")


class _NodeReader:
    """Reads typed values from YAML nodes, raising SpecError with file, line and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, node: Node, message: str) -> SpecError:
        return SpecError(message, file=self.source, line=node.line, key=node.key or None)

    def mapping(
        self, node: Node, allowed: Collection[str], required: Collection[str] = ()
    ) -> dict[str, Node]:
        if not isinstance(node.value, dict):
            raise self.error(
                node,
                f"must be a mapping with keys {', '.join(sorted(allowed))}, "
                f"got {_kind(node.value)}",
            )
        for name, value in node.value.items():
            if name not in allowed:
                raise self.error(
                    value,
                    f"unknown key {name!r}{_suggest(name, allowed)}; "
                    f"allowed: {', '.join(sorted(allowed))}",
                )
        for name in sorted(required):
            if name not in node.value:
                raise self.error(
                    node, f"missing key {name!r} (required here: {', '.join(sorted(required))})"
                )
        return dict(node.value)

    def named(self, node: Node, what: str) -> dict[str, Node]:
        """A mapping from user-chosen names to ``what``."""
        if not isinstance(node.value, dict):
            raise self.error(
                node, f"must be a mapping from a name to {what}, got {_kind(node.value)}"
            )
        return dict(node.value)

    def sequence(self, node: Node) -> list[Node]:
        if not isinstance(node.value, list):
            raise self.error(
                node, f"must be a list (one '- item' per line), got {_kind(node.value)}"
            )
        return list(node.value)

    def number(
        self,
        node: Node,
        *,
        positive: bool = False,
        minimum: float | None = None,
        maximum: float = MAX_MAGNITUDE,
    ) -> float:
        v = node.value
        problem = _numeric_text_problem(v)
        if problem:
            raise self.error(node, problem)
        value = self._finite(node)
        if abs(value) > maximum:
            name = "MAX_MAGNITUDE" if maximum == MAX_MAGNITUDE else "its range"
            raise self.error(node, over_limit(f"{value:g}", maximum, name))
        problem = _bound_problem(v, value, positive=positive, minimum=minimum)
        if problem:
            raise self.error(node, problem)
        return value

    def _finite(self, node: Node) -> float:
        """The node's value as a finite float; it must be a YAML number (not a boolean)."""
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(node, f"must be a number, got {_kind(v)}")
        try:
            value = float(v)
        except OverflowError:
            raise self.error(node, f"is too large for a number: {str(v)[:20]}...") from None
        if not math.isfinite(value):
            raise self.error(node, f"must be a finite number, got {v!r}")
        return value

    def integer(self, node: Node, *, minimum: int, maximum: tuple[int, str] | None = None) -> int:
        """A whole number >= minimum and, with ``maximum`` (limit, its name), <= the limit."""
        v = node.value
        if _is_whole_float(v):
            self._check_most(node, v, f"{v:g}", maximum)
            raise self.error(node, f"must be a whole number, got {v!r}; write {int(v)}")
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(node, f"must be a whole number >= {minimum}, got {_kind(v)}")
        if v < minimum:
            raise self.error(node, f"must be a whole number >= {minimum}, got {_short(v)}")
        self._check_most(node, v, _short(v), maximum)
        return int(v)

    def _check_most(
        self, node: Node, value: float, shown: str, maximum: tuple[int, str] | None
    ) -> None:
        """With ``maximum`` (limit, its name), ``value`` (written ``shown``) is <= the limit."""
        if maximum is not None and value > maximum[0]:
            raise self.error(node, over_limit(shown, *maximum))

    def string(self, node: Node) -> str:
        if not isinstance(node.value, str) or not node.value.strip():
            raise self.error(node, f"must be a non-empty string, got {_kind(node.value)}")
        return node.value.strip()

    def name(self, node: Node, what: str) -> str:
        """A user-chosen name (a scene's): a non-empty string of at most MAX_NAME_LENGTH."""
        text = self.string(node)
        if len(text) > MAX_NAME_LENGTH:
            raise self.error(
                node,
                over_limit(
                    f"a {what} of {len(text)} characters", MAX_NAME_LENGTH, "MAX_NAME_LENGTH"
                ),
            )
        return text

    def count(
        self, node: Node, items: Collection[AnyValue], most: int, what: str, name: str
    ) -> None:
        """At most ``most`` items (the limit ``name`` of ``tscenv.spec.limits``)."""
        if len(items) > most:
            raise self.error(node, over_limit(f"{len(items)} {what}", most, name))

    def choice(self, node: Node, choices: Collection[str]) -> str:
        """One of the strings ``choices``."""
        text = self.string(node)
        problem = choice_problem(text, choices)
        if problem:
            raise self.error(node, problem)
        return text

    def boolean(self, node: Node) -> bool:
        if not isinstance(node.value, bool):
            raise self.error(node, f"must be true or false, got {_kind(node.value)}")
        return node.value

    def wrap(self, node: Node, build: Callable[[], T]) -> T:
        """Call ``build()``; a SpecError without a location gets this node's (or its key's)."""
        try:
            return build()
        except SpecError as exc:
            if exc.file is not None:
                raise
            raise self.located(node, exc) from None

    def located(self, node: Node, exc: SpecError) -> SpecError:
        """``exc`` placed at the child its key names, or else at ``node`` with the keys joined."""
        child = _child(node, exc.key)
        if child is not None:
            return self.error(child, exc.message)
        key = _joined_key(node.key, exc.key)
        return SpecError(exc.message, file=self.source, line=node.line, key=key or None)


def _short(value: int) -> str:
    """An integer for a message, shortened when it has many digits."""
    text = str(value)
    return text if len(text) <= 30 else f"{text[:6]}... ({len(text)} digits)"


def _suggest(name: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_float(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _numeric_text_problem(value: AnyValue) -> str | None:
    """Why a text that reads as a number is refused where a number is due (None otherwise)."""
    if not isinstance(value, str):
        return None
    if _EXPONENT.match(value.strip()):
        return (
            f"must be a number, got the text {value!r}: YAML reads an exponent without a decimal "
            f"point and sign as text; write it with one, e.g. {_with_point(value.strip())}"
        )
    if _is_float(value):
        return f"must be a number, got the text {value!r}; write it without quotes"
    return None


def _bound_problem(
    written: AnyValue, value: float, *, positive: bool, minimum: float | None
) -> str | None:
    """Why ``value`` (as ``written``) breaks a lower bound: positive, or >= minimum (None: fine)."""
    if positive and value <= 0:
        return f"must be a positive number, got {written!r}"
    if minimum is not None and value < minimum:
        return f"must be >= {minimum:g}, got {written!r}"
    return None


def _is_whole_float(value: AnyValue) -> bool:
    """Whether ``value`` is a finite float with a whole value (``3.0``)."""
    return isinstance(value, float) and math.isfinite(value) and value.is_integer()


def _with_point(text: str) -> str:
    mantissa, _, exponent = text.lower().partition("e")
    mantissa = mantissa if "." in mantissa else mantissa + ".0"
    return f"{mantissa}e{exponent if exponent[0] in '+-' else '+' + exponent}"
