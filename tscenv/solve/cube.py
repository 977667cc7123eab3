"""Cubes: a split of the class space, fixed by the spec and the cube count, for parallel search.

A cube is a set of classes that one solver enumerates on its own, so that several solvers (on
several cores or machines) search at once without ever finding the same class. Cube ``c`` of
``C`` is chosen by the bins of the class key's binned features (``EXPR in LO:HI:WIDTH``): with
one feature, the classes whose bin index ``k`` (counted from the open bin below ``LO``) has
``k % C == c``; when ``C`` exceeds that feature's bins, ``C = C1 * C2`` over the two features
with the most bins, ``c`` in mixed radix. Interleaved bins keep every cube a spread sample of
the range (cube 0 of 4 holds every fourth gap bin, not the smallest gaps).

The cubes depend on the features and ``C`` alone, never on how many workers share them out:
``tscenv.solve.workers`` merges the cubes' models in a fixed order, so a library is the same
for every number of workers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import z3

from tscenv.errors import SpecError
from tscenv.spec.coverage import Feature
from tscenv.spec.limits import MAX_CUBES

DEFAULT_CUBES = 4
""" Cubes of a parallel run when not given: enough for 2-4 workers, and the 4 cubes of an
overtaking enumerate 160 models in about the time of one solver (the first checks included) """


@dataclass(frozen=True, slots=True)
class Cube:
    """Cube ``index`` of ``count`` (module doc)."""

    index: int
    count: int


def labels(feature: Feature) -> int:
    """The bins of a binned feature, the two open ones included (0 for another kind)."""
    return len(feature.edges()) + 1 if feature.kind == "bins" else 0


def cube_split(features: Sequence[Feature], count: int) -> list[tuple[int, int]]:
    """The (feature index, radix) pairs that split the class space into ``count`` cubes.

    Raises:
        SpecError: ``count`` is below 1, the class key has no binned feature, or its bins cannot
            make ``count`` cubes.
    """
    _check_count(count)
    sizes = sorted(
        ((labels(f), i) for i, f in enumerate(features) if labels(f)), key=lambda s: (-s[0], s[1])
    )
    if not sizes:
        raise SpecError(
            "cubes split the class key's binned features, and it has none; add one to the "
            "scenario's coverage: (or --feature), e.g. 'other.v@0 in 0:40:2'"
        )
    split = _factored(sizes, count)
    if split is not None:
        return split
    most = sizes[0][0] * sizes[1][0] if len(sizes) > 1 else sizes[0][0]
    raise SpecError(
        f"--cubes {count}: the class key's binned features make at most {most} cubes, and only "
        "counts that factor over their bins; give fewer cubes or finer bins"
    )


def _check_count(count: int) -> None:
    """Raise a SpecError unless ``count`` is between 1 and :data:`MAX_CUBES`."""
    if count < 1:
        raise SpecError(f"--cubes {count}: give at least 1 cube")
    if count > MAX_CUBES:
        raise SpecError(
            f"--cubes {count}: at most {MAX_CUBES} (MAX_CUBES: each cube keeps a solver in "
            "memory while the run lasts)"
        )


def _factored(sizes: Sequence[tuple[int, int]], count: int) -> list[tuple[int, int]] | None:
    """``count`` as the radix of the largest feature, or as a product over the two largest.

    ``sizes`` are (bins, feature index) pairs, largest first; None if no such split exists.
    """
    (l1, f1), *rest = sizes
    if count <= l1:
        return [(f1, count)]
    if rest:
        l2, f2 = rest[0]
        for r1 in range(l1, 0, -1):
            if count % r1 == 0 and count // r1 <= l2:
                return [(f1, r1), (f2, count // r1)]
    return None


def cube_constraint(
    literals: Sequence[Sequence[z3.BoolRef]], split: Sequence[tuple[int, int]], cube: Cube
) -> z3.BoolRef:
    """The constraint of ``cube``: in each split feature, a bin of the cube's digit.

    ``literals[i]`` are the bin literals of feature ``i`` (empty for another kind).
    """
    digits, rest = [], cube.index
    for _, radix in reversed(split):
        digits.append(rest % radix)
        rest //= radix
    parts = []
    for (feature, radix), digit in zip(split, reversed(digits), strict=True):
        lits = [lit for k, lit in enumerate(literals[feature]) if k % radix == digit]
        parts.append(z3.Or(lits) if len(lits) > 1 else lits[0])
    return z3.And(parts) if len(parts) > 1 else parts[0]


__all__ = ["DEFAULT_CUBES", "Cube", "cube_constraint", "cube_split", "labels"]
