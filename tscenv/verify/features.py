"""The feature values of a concrete scenario, recomputed from its trajectory alone (class keys).

Every value has the JSON shape a scenario's ``features`` records (the one ``class_key`` turns
into text): ``scenes`` the scene of every slice (the canonical split), ``headings(A)`` the index
of A's heading interval on every slice, ``reverse(A)`` ``"F"`` or ``"R"`` per slice,
``lane(A)@T`` the lane regions holding A's reference point at T (``lane_regions`` of the road,
in that order, or ``["none"]``), ``lanes(A)`` the same at every slice boundary, and a binned
expression its bin ``[lo, hi]`` (None for an open end).

A point in time is a slice boundary: at boundary k < N the start of slice k, at the end the end
of the last slice. A lane holds a point when each side of its box is >= -mu / 2 (sides that the
road's hull implies for a moving actor are left out). A binned expression is read at its *point
value*: every term the midpoint of its lower and upper bound at its instant
(``tscenv.verify.bounds``; the speed's are those of the first or last coefficient).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.coverage import (
    BinsFeature,
    Feature,
    HeadingsFeature,
    LaneFeature,
    LanesFeature,
    ReverseFeature,
    ScenesFeature,
)
from tscenv.spec.road import Box
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Linear
from tscenv.verify.bounds import ActorBounds, BoolArray, FloatArray
from tscenv.verify.labels import label_indices
from tscenv.verify.report import KeyFailure
from tscenv.verify.split import implied_sides


class FeatureReader:
    """Feature values of one scenario, from its actors' bounds (module doc).

    Args:
        spec: The abstract scenario.
        sc: The concrete scenario.
        bounds: Every actor's bounds, by name.
        scenes: The canonical split (None when there is none).
        margin: The key margin mu [m, m/s].
        hull: A box the road keeps every moving body in, or None.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        sc: ConcreteScenario,
        bounds: Mapping[str, ActorBounds],
        *,
        scenes: tuple[str, ...] | None,
        margin: float,
        hull: Box | None,
    ) -> None:
        self.spec, self.sc, self.bounds = spec, sc, bounds
        self.scenes, self.margin, self.hull = scenes, margin, hull
        self.regions = spec.road.regions()
        self.lane_names = spec.road.lane_regions()

    def value(self, f: Feature) -> tuple[Any, list[KeyFailure]]:
        """Return the value of ``f`` (None if it cannot be computed) and its failures."""
        return _FEATURE_VALUES.get(f.kind, FeatureReader._bin)(self, f)

    def _scenes_value(self, f: ScenesFeature) -> tuple[list[str] | None, list[KeyFailure]]:
        """The scene of every slice (None: no valid split)."""
        return (None if self.scenes is None else list(self.scenes)), []

    def _slice_labels(
        self, f: HeadingsFeature | ReverseFeature
    ) -> tuple[list[str] | list[int | None] | None, list[KeyFailure]]:
        """Per slice: the heading interval's index, or ``F`` / ``R`` (a static actor has none)."""
        if self.bounds[f.actor].static:
            return None, [KeyFailure(check="key_input", message=f"{f.text}: static actor")]
        if f.kind == "reverse":
            return ["R" if r else "F" for r in self.bounds[f.actor].reverse], []
        labels = label_indices(self.sc.actors[f.actor])
        if any(j is None for j in labels):
            return None, []  # a heading_label failure names the slice
        return labels, []

    def _lane_value(self, f: LaneFeature) -> tuple[list[str], list[KeyFailure]]:
        """The lane regions holding the actor's reference point at the feature's time."""
        i, k = self._place(f.time)
        return self._lanes(f.actor, self.bounds[f.actor].points[i, k][None, :])[0], []

    def _lanes_value(self, f: LanesFeature) -> tuple[list[list[str]], list[KeyFailure]]:
        """The lane regions holding the actor's reference point at every slice boundary."""
        points = self.bounds[f.actor].points
        return self._lanes(f.actor, np.concatenate([points[:, 0, :], points[-1:, -1, :]])), []

    def _place(self, t: float) -> tuple[int, int]:
        """(slice, control point) of the slice boundary at ``t`` seconds (inf: the end)."""
        n_slices = self.sc.n_slices
        k = n_slices if math.isinf(t) else round(t / self.sc.slice_duration)
        return (k, 0) if k < n_slices else (n_slices - 1, self.sc.degree)

    def _lanes(self, actor: str, points: FloatArray) -> list[list[str]]:
        """Per point (m, 2): the lane regions holding it, each side >= -mu / 2 (else ``none``)."""
        hull = None if self.bounds[actor].static else self.hull
        x, y = points[:, 0], points[:, 1]
        inside = [self._in_lane(self.regions[name], x, y, hull) for name in self.lane_names]
        return [
            [name for name, holds in zip(self.lane_names, inside, strict=True) if holds[m]]
            or ["none"]
            for m in range(len(points))
        ]

    def _in_lane(self, box: Box, x: FloatArray, y: FloatArray, hull: Box | None) -> BoolArray:
        """Per point: each side of ``box`` the hull does not imply is >= -mu / 2."""
        holds = np.ones(len(x), dtype=bool)
        for e, implied in zip(
            (x - box.xlo, box.xhi - x, y - box.ylo, box.yhi - y),
            implied_sides(box, hull),
            strict=True,
        ):
            if not implied:  # a side the road's hull implies cannot fail
                holds &= e >= -self.margin / 2
        return holds

    def point_value(self, expr: Linear) -> float:
        """``sum(terms) + constant``, each term the midpoint of its bounds at its instant."""
        total = expr.constant
        for term in expr.terms:
            assert term.time is not None
            i, k = self._place(term.time)
            b = self.bounds[term.actor]
            if term.attribute == "v":
                m = 0 if k == 0 else -1  # the speed bounds' first or last coefficient
                lo, hi = b.speed_lo[i, m], b.speed_hi[i, m]
            else:
                lo, hi = b.lower[term.attribute][i, k], b.upper[term.attribute][i, k]
            total += term.coefficient * (float(lo) + float(hi)) / 2
        return total

    def _bin(self, f: BinsFeature) -> tuple[list[float | None], list[KeyFailure]]:
        """The bin of the point value (:func:`bin_of`), and a failure if it lies in a band."""
        e = self.point_value(f.expr)
        cell, edge = bin_of(e, f.edges(), self.margin)
        if edge is None:
            return cell, []
        failure = KeyFailure(
            check="feature",
            message=f"{f.text}: value {e!r} lies in the band of width mu = {self.margin:g} below "
            f"the bin edge {edge:g}, where the encoding puts no value",
        )
        return cell, [failure]


_FEATURE_VALUES: dict[str, Callable[[FeatureReader, Any], tuple[Any, list[KeyFailure]]]] = {
    "scenes": FeatureReader._scenes_value,
    "headings": FeatureReader._slice_labels,
    "reverse": FeatureReader._slice_labels,
    "lane": FeatureReader._lane_value,
    "lanes": FeatureReader._lanes_value,
}
""" The reader of each kind of feature but binned expressions (``FeatureReader._bin``) """


def bin_of(
    e: float, edges: Sequence[float], margin: float
) -> tuple[list[float | None], float | None]:
    """Return the bin ``[lo, hi]`` of value ``e`` (None for an open end), and an edge it blurs.

    The encoding puts a binned value in ``[lo, hi - mu]`` (the open bins: ``<= edges[0] - mu``
    and ``>= edges[-1]``): a value on an edge belongs to the bin above it, and none lies in the
    band ``(edge - mu, edge)`` below an edge. Each edge is therefore read at ``edge - mu / 2``,
    and a value within ``mu / 4`` of that is reported (the second value: the edge).
    """
    half = margin / 2
    if e < edges[0] - half:
        cell: list[float | None] = [None, edges[0]]
    elif e >= edges[-1] - half:
        cell = [edges[-1], None]
    else:
        k = max(j for j, edge in enumerate(edges) if edge - half <= e)
        cell = [edges[k], edges[k + 1]]
    nearest = min(edges, key=lambda edge: abs(e - (edge - half)))
    return cell, (nearest if abs(e - (nearest - half)) < margin / 4 else None)


__all__ = ["FeatureReader", "bin_of"]
