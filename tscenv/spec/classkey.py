"""A scenario's class key as text, from its feature values: one format for solver and verifier.

A concrete scenario records the value of every class-key feature (``tscenv.spec.coverage``)
under ``features``: the scene of every slice, a bin's ``[lo, hi]``, ... :func:`class_key` turns
such a record into the ``class_key`` string. The enumerator writes it; the independent verifier,
having recomputed the values from the trajectory alone, builds the string it expects with the
same function.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any


def class_key(features: Sequence[tuple[str, str]], record: Mapping[str, Any]) -> str:
    """Return the class key of feature values ``record``.

    Args:
        features: ``(kind, text)`` of every feature, in the projection's order.
        record: The values, by feature text, as a concrete scenario's ``features`` holds them.

    Raises:
        KeyError: ``record`` lacks a feature.
    """
    return ";".join(_part(kind, text, record[text]) for kind, text in features)


def _part(kind: str, text: str, value: Any) -> str:
    """The class-key part of one feature: ``text=value``, or the scene runs for ``scenes``."""
    if kind == "scenes":
        return f"scenes={_runs([str(v) for v in value])}"
    return f"{text}={_VALUE_TEXTS.get(kind, bin_label)(value)}"


def _headings_text(value: Sequence[Any]) -> str:
    """The heading interval of every slice, by comma."""
    return ",".join(str(v) for v in value)


def _reverse_text(value: Sequence[Any]) -> str:
    """The reverse flag of every slice, run together."""
    return "".join(str(v) for v in value)


def _lanes_text(value: Sequence[Sequence[str]]) -> str:
    """The lanes of every slice, by comma."""
    return ",".join(_labels(v) for v in value)


def bin_label(bounds: Sequence[float | None] | None) -> str:
    """The label of a bin ``[lo, hi]`` (None for an open end): ``[lo,hi)``, ``<hi``, ``>=lo``."""
    if bounds is None:
        return "?"
    lo, hi = bounds
    if lo is None:
        return "?" if hi is None else f"<{number(hi)}"
    if hi is None:
        return f">={number(lo)}"
    return f"[{number(lo)},{number(hi)})"


def number(v: float) -> str:
    """A bin edge as written in keys: an integer without its point, else its repr."""
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(f)


def _labels(regions: Sequence[str]) -> str:
    return "+".join(regions) or "?"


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


_VALUE_TEXTS: dict[str, Callable[[Any], str]] = {
    "headings": _headings_text,
    "reverse": _reverse_text,
    "lane": _labels,
    "lanes": _lanes_text,
}
""" How the value of each kind of feature is written in the key (a bin's, by default) """


__all__ = ["bin_label", "class_key", "number"]
