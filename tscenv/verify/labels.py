"""Canonical heading labels and driving directions, checked from a concrete scenario alone.

The class key holds each slice's heading interval and reverse flag, so both must be functions of
the control points (``docs/encoding.md``, class keys). The rule the encoding states: the actor's
intervals are ordered by width, narrowest first (ties: as listed), and a slice labelled j lies,
for every interval k before j in that order that overlaps j, at least the key margin mu outside
k's cone; of two straight intervals of one heading only the first is used, and two straight ones
of different headings meet only where the actor stands, which needs no rule. A reverse slice
moves: some coordinate of some control point lies mu from the first one. The encoding keeps a
band of width mu between "inside" and "outside", so this module decides each with mu / 2.

With ``X'_m``, ``Y'_m`` the derivative control points ``n (p_{m+1} - p_m)`` in the frame of k's
centre and ``fwd_m = X'_m`` (``-X'_m`` on a reverse slice), a slice lies outside a straight k
when some m has ``|Y'_m| >= mu / 2`` or ``fwd_m <= -mu / 2``, and outside a curved k (deviation
eta) when some m has ``|Y'_m| - tan(eta) fwd_m >= mu / 2``.
"""

from __future__ import annotations

import math

import numpy as np

from tscenv.scenario.concrete import ActorTrajectory
from tscenv.verify.bounds import FloatArray, HeadingRange
from tscenv.verify.report import KeyFailure

MATCH_DEG = 1e-9
""" A slice's recorded interval is one of the actor's set if both ends agree this closely [deg] """


def label_indices(traj: ActorTrajectory) -> list[int | None]:
    """Return, per slice, the index of its interval in ``traj.intervals_deg`` (None: not there)."""
    out: list[int | None] = []
    for curve in traj.slices:
        lo, hi = curve.heading_interval_deg
        found = [
            j
            for j, (a, b) in enumerate(traj.intervals_deg)
            if abs(a - lo) <= MATCH_DEG and abs(b - hi) <= MATCH_DEG
        ]
        out.append(found[0] if found else None)
    return out


def label_order(intervals: list[HeadingRange]) -> list[int]:
    """The intervals by width, narrowest first (ties: as listed)."""
    return sorted(range(len(intervals)), key=lambda j: (intervals[j].hi - intervals[j].lo, j))


def _outside(k: HeadingRange, d: FloatArray, sign: float, half: float) -> bool:
    """Some derivative control point (rows of ``d``) lies at least ``half`` outside k's cone."""
    big_x, big_y = k.rotated(d)
    fwd = sign * big_x
    if k.straight:
        return bool(np.any(np.abs(big_y) >= half) or np.any(fwd <= -half))
    return bool(np.any(np.abs(big_y) - math.tan(k.eta) * fwd >= half))


def check_labels(name: str, traj: ActorTrajectory, margin: float) -> list[KeyFailure]:
    """Return the slices of one actor whose heading label or direction is not canonical.

    An actor that records no interval set (``intervals_deg``), or a static one, is skipped.

    Args:
        name: The actor's name, for the failures.
        traj: Its trajectory.
        margin: The key margin mu [m]; decisions are taken at mu / 2.
    """
    if traj.static or not traj.intervals_deg:
        return []
    half = margin / 2
    intervals = [HeadingRange.from_degrees(b) for b in traj.intervals_deg]
    order = label_order(intervals)
    points = traj.control_points()
    n = points.shape[1] - 1
    derivative = n * (points[:, 1:, :] - points[:, :-1, :])
    out: list[KeyFailure] = []
    for i, j in enumerate(label_indices(traj)):
        out += _slice_failures(name, i, traj, j, intervals, order, derivative[i], half)
    return out


def _slice_failures(
    name: str,
    i: int,
    traj: ActorTrajectory,
    j: int | None,
    intervals: list[HeadingRange],
    order: list[int],
    derivative: FloatArray,
    half: float,
) -> list[KeyFailure]:
    """The failures of slice i, labelled j (None: unlisted), whose derivative points are given."""
    if j is None:
        return [_unlisted(name, i, traj)]
    curve = traj.slices[i]
    sign = -1.0 if curve.reverse else 1.0
    earlier = order[: order.index(j)]
    out = _earlier_holders(name, i, traj, intervals, earlier, j, derivative, sign, half)
    if curve.reverse:
        out += _standing_reverse(name, i, curve.points, half)
    return out


def _unlisted(name: str, i: int, traj: ActorTrajectory) -> KeyFailure:
    """The failure of slice i, whose recorded interval is not one of the actor's set."""
    lo, hi = traj.slices[i].heading_interval_deg
    return KeyFailure(
        check="heading_label",
        message=f"interval [{lo!r}, {hi!r}] deg is not one of the actor's "
        f"heading_intervals_deg {[list(b) for b in traj.intervals_deg]}",
        actor=name,
        slice=i,
    )


def _earlier_holders(
    name: str,
    i: int,
    traj: ActorTrajectory,
    intervals: list[HeadingRange],
    earlier: list[int],
    j: int,
    derivative: FloatArray,
    sign: float,
    half: float,
) -> list[KeyFailure]:
    """The failures of slice i, labelled j, for each ``earlier`` interval that holds it."""
    out: list[KeyFailure] = []
    b = intervals[j]
    for k in earlier:
        a = intervals[k]
        if not a.overlaps(b):
            continue
        if a.straight and b.straight:
            # Overlapping straight intervals have one heading (to 1e-12 rad): the first is
            # used. Straight ones of different headings do not overlap, and meet only where
            # the actor stands, which continuity settles.
            out.append(_relabelled(name, i, traj, j, k, "it repeats"))
        elif not _outside(a, derivative, sign, half):
            out.append(_relabelled(name, i, traj, j, k, "the slice lies in"))
    return out


def _standing_reverse(name: str, i: int, points: FloatArray, half: float) -> list[KeyFailure]:
    """The failure of a reverse slice whose control points move less than mu / 2, if it is one."""
    moved = np.abs(points[1:, :] - points[:1, :])
    if bool(np.any(moved >= half)):
        return []
    return [
        KeyFailure(
            check="direction",
            message=f"reverse flag on a slice that moves at most {moved.max():.3g} m "
            f"(a reverse slice moves at least mu / 2 = {half:g} m; one that stands "
            "still drives forwards)",
            actor=name,
            slice=i,
        )
    ]


def _relabelled(
    name: str, i: int, traj: ActorTrajectory, j: int, k: int, reason: str
) -> KeyFailure:
    """The failure "slice i is labelled j, but interval k, before it in the order, holds it"."""
    return KeyFailure(
        check="heading_label",
        message=f"labelled {j} {list(traj.intervals_deg[j])} deg, but {reason} interval {k} "
        f"{list(traj.intervals_deg[k])} deg, which comes first (canonical: the narrowest "
        "interval that holds the slice)",
        actor=name,
        slice=i,
    )


__all__ = ["MATCH_DEG", "check_labels", "label_indices", "label_order"]
