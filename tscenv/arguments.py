"""Argument types shared by the ``tscenv`` sub-commands (argparse ``type=`` callables).

Each type refuses what would make a command loop or allocate without bound (``--slices`` is at
most ``MAX_SLICES``, worker and episode counts have ceilings), so such arguments fail at once
with exit status 2 and argparse's usage message.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from tscenv.spec.limits import (
    MAX_EPISODES,
    MAX_EXPLORE_EVERY,
    MAX_NEIGHBOURHOOD,
    MAX_SIBLINGS,
    MAX_SLICES,
    MAX_WORKERS,
)


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text}")
    return value


def sibling_count(text: str) -> int:
    """``--siblings``: 0 .. MAX_SIBLINGS."""
    value = non_negative_int(text)
    if value > MAX_SIBLINGS:
        raise argparse.ArgumentTypeError(
            f"must be at most {MAX_SIBLINGS:,} (MAX_SIBLINGS), got {text}"
        )
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return value


def bounded_int(most: int, name: str) -> Callable[[str], int]:
    """Return the type of an integer in 1..``most`` (the limit called ``name``)."""

    def parse(text: str) -> int:
        value = positive_int(text)
        if value > most:
            raise argparse.ArgumentTypeError(f"must be at most {most:,} ({name}), got {text}")
        return value

    parse.__name__ = f"integer in 1..{most}"
    return parse


slice_count = bounded_int(MAX_SLICES, "MAX_SLICES")
""" ``--slices``: 1 .. MAX_SLICES """


def slice_span(text: str) -> tuple[int, int]:
    """``--slices N`` or ``--slices LO..HI``: the fewest and most slices, each 1 .. MAX_SLICES."""
    lo_text, dots, hi_text = text.partition("..")
    lo = slice_count(lo_text.strip())
    hi = slice_count(hi_text.strip()) if dots else lo
    if hi < lo:
        raise argparse.ArgumentTypeError(f"need LO <= HI in LO..HI, got {text}")
    return lo, hi


slice_span.__name__ = "N or LO..HI"

worker_count = bounded_int(MAX_WORKERS, "MAX_WORKERS")
""" ``--workers``: 1 .. MAX_WORKERS """

episode_count = bounded_int(MAX_EPISODES, "MAX_EPISODES")
""" ``--episodes``: 1 .. MAX_EPISODES """

neighbourhood_size = bounded_int(MAX_NEIGHBOURHOOD, "MAX_NEIGHBOURHOOD")
""" ``tscenv falsify --neighbourhood-size``: 1 .. MAX_NEIGHBOURHOOD """

explore_turn = bounded_int(MAX_EXPLORE_EVERY, "MAX_EXPLORE_EVERY")
""" ``tscenv falsify --explore-every``: 1 .. MAX_EXPLORE_EVERY """
