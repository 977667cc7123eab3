"""Scenarios of a library that repeat one motion, found without the spec.

Two scenarios have the same motion when they have the same actors, slices and degree, every
control point agrees within :data:`MOTION_TOLERANCE`, every reverse flag agrees, and so does the
heading label wherever an actor stands still on a slice (there the label, not the motion, gives
the body's heading; where it moves, the motion fixes the label, ``tscenv.verify.labels``).
Such scenarios are one class under any projection, whatever keys they record.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario
from tscenv.verify.bounds import FloatArray

MOTION_TOLERANCE = 1e-9
""" Control points closer than this are the same [m] """


def _flat(sc: ConcreteScenario) -> FloatArray:
    """Every actor's control points, actors by name, as one vector."""
    return np.concatenate(
        [sc.actors[name].control_points().reshape(-1) for name in sorted(sc.actors)]
    )


def _shape(sc: ConcreteScenario) -> tuple[object, ...]:
    """What two scenarios must share to be compared at all."""
    return (sc.n_slices, sc.degree, tuple(sorted(sc.actors)))


def same_motion(a: ConcreteScenario, b: ConcreteScenario) -> bool:
    """Whether ``a`` and ``b`` have the same motion (module doc)."""
    if _shape(a) != _shape(b):
        return False
    return all(_same_actor_motion(ta, b.actors[name]) for name, ta in a.actors.items())


def _same_actor_motion(ta: ActorTrajectory, tb: ActorTrajectory) -> bool:
    """Whether one actor moves alike in both: control points, reverse flags, standing headings."""
    pa, pb = ta.control_points(), tb.control_points()
    if not np.allclose(pa, pb, rtol=0.0, atol=MOTION_TOLERANCE):
        return False
    for i, (ca, cb) in enumerate(zip(ta.slices, tb.slices, strict=True)):
        if ca.reverse != cb.reverse:
            return False
        standing = ta.static or bool(np.all(np.abs(pa[i] - pa[i, 0]) <= MOTION_TOLERANCE))
        if standing and ca.heading_interval_deg != cb.heading_interval_deg:
            return False
    return True


def duplicate_motions(scenarios: Sequence[ConcreteScenario]) -> list[tuple[int, int]]:
    """Return the pairs (i, j), i < j, of scenarios with the same motion, j's first repeat.

    Each repeating scenario j is paired with the first scenario i it repeats. Candidates are
    found by sorting on the sum of all coordinates, which two equal motions share within the
    tolerance times the number of coordinates, so a library is checked in about M log M.
    """
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, sc in enumerate(scenarios):
        groups.setdefault(_shape(sc), []).append(i)
    found: dict[int, int] = {}
    for members in groups.values():
        _find_repeats(scenarios, members, found)
    return sorted(((i, j) for j, i in found.items()), key=lambda p: p[1])


def _find_repeats(
    scenarios: Sequence[ConcreteScenario], members: Sequence[int], found: dict[int, int]
) -> None:
    """Record in ``found`` (j: i) each scenario j of ``members`` (one shape) that repeats i < j."""
    flats = [_flat(scenarios[i]) for i in members]
    sums = np.array([f.sum() for f in flats])
    for a, b in _close_pairs(sums, _sum_window(flats)):
        i, j = sorted((members[a], members[b]))
        if (j not in found or found[j] > i) and same_motion(scenarios[i], scenarios[j]):
            found[j] = i


def _sum_window(flats: Sequence[FloatArray]) -> float:
    """How far apart the coordinate sums of two equal motions can lie (with rounding)."""
    return MOTION_TOLERANCE * flats[0].size + 1e-12 * max(
        (float(np.abs(f).sum()) for f in flats), default=0.0
    )


def _close_pairs(sums: FloatArray, window: float) -> Iterator[tuple[int, int]]:
    """Yield the index pairs (a, b), in the order of ``sums``, whose sums lie within ``window``."""
    order = np.argsort(sums, kind="stable")
    for pos, a in enumerate(order):
        for b in order[pos + 1 :]:
            if sums[b] - sums[a] > window:
                break
            yield a, b


__all__ = ["MOTION_TOLERANCE", "duplicate_motions", "same_motion"]
