"""What the vehicles do, as a person comparing plots would tell two scenarios apart.

A scenario's *behaviour* is computed from sampled states alone, never from the solver's labels:

- every moving actor's lane at every whole second (the lanes or regions holding its reference
  point, as the ``lanes`` feature names them; ``none`` off them), marked ``<`` where it moves
  backwards;
- every moving actor's initial speed, in :data:`SPEED_BIN` bins;
- the initial gap of every pair of moving actors, in :data:`GAP_BIN` bins: the named quantity
  that measures it, if the scenario has one (``gap: other.rear - ego.front``, evaluated on the
  real rotated bodies), else the longitudinal offset of their reference points ``B.x - A.x``.

Two scenarios with the same behaviour look alike in their plots; the benchmarks count distinct
behaviours (``benchmarks.peers``) and the environments split libraries so that no test scenario
shares its behaviour with a training one (:func:`split_of`). The bins are closed below
and open above, aligned at multiples of their width, as the default class-key features' bins
are (``tscenv.spec.coverage``).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.state import actor_state
from tscenv.spec.coverage import gap_pair
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scene import Linear
from tscenv.spec.vehicle import VehicleParams

FloatArray = NDArray[np.float64]

LANE_STEP = 1.0
""" Time between two lane samples [s] """

SPEED_BIN = 2.0
""" Width of the initial-speed bins [m/s] """

GAP_BIN = 10.0
""" Width of the initial-gap bins [m] """

TRAIN_FRACTION = 0.8
""" Share of the behaviours in a library's ``train`` split """

Split = Literal["train", "test"]

EDGE_TOL = 1e-9
""" A sampled value this close below a bin edge, or a point this close outside a region, counts
as on it (float noise of states computed from exact rationals) [m, m/s] """


@dataclass(frozen=True, slots=True, kw_only=True)
class Track:
    """One moving actor's states at the lane sample times (t = 0, 1, 2, ... s)."""

    params: VehicleParams
    t: FloatArray
    """ Sample times [s], the first one 0 """
    x: FloatArray
    """ Rear-axle x [m] """
    y: FloatArray
    """ Rear-axle y [m] """
    heading: FloatArray
    """ Body heading [rad] """
    speed: FloatArray
    """ Speed [m/s] """
    signed_speed: FloatArray | None = None
    """ Speed along the heading, negative when reversing [m/s]; ``speed`` if None """

    def attribute(self, name: str, k: int = 0) -> float:
        """The scene attribute ``name`` (x, y, v, front, rear, left, right) at sample ``k``."""
        if name in ("x", "y", "v"):
            return float({"x": self.x, "y": self.y, "v": self.speed}[name][k])
        corners = self.params.corners(self.x[k], self.y[k], self.heading[k])
        xs, ys = [q[0] for q in corners], [q[1] for q in corners]
        return float({"front": max(xs), "rear": min(xs), "left": max(ys), "right": min(ys)}[name])


@dataclass(frozen=True, slots=True)
class Behaviour:
    """The behaviour of one scenario (module doc)."""

    lanes: tuple[tuple[str, tuple[str, ...]], ...]
    """ Per moving actor, its lane at every sample time """
    speeds: tuple[tuple[str, int], ...]
    """ Per moving actor, its initial-speed bin (bin k holds [k w, (k + 1) w)) """
    gaps: tuple[tuple[str, int], ...]
    """ Per pair of moving actors (or the quantity measuring it), its initial-gap bin """

    @property
    def key(self) -> str:
        """The behaviour as one string: equal strings, equal behaviour."""
        parts = [f"{a}:{','.join(lanes)}" for a, lanes in self.lanes]
        parts += [f"{a}.v={k}" for a, k in self.speeds]
        parts += [f"{name}={k}" for name, k in self.gaps]
        return ";".join(parts)

    @property
    def lane_pattern(self) -> str:
        """The lanes over time alone (when each actor changes lanes)."""
        return ";".join(f"{a}:{','.join(lanes)}" for a, lanes in self.lanes)


def behaviour(
    tracks: Mapping[str, Track], road: RoadSpec, quantities: Mapping[str, Linear] | None = None
) -> Behaviour:
    """Return the behaviour of sampled runs (module doc).

    Args:
        tracks: Every moving actor's states at t = 0, 1, 2, ... s, in the scenario's order.
        road: The road.
        quantities: The scenario's named quantities (a gap it measures replaces ``B.x - A.x``).
    """
    regions = road.regions()
    names = road.lane_regions()
    lanes = [(actor, _lanes(track, regions, names)) for actor, track in tracks.items()]
    speeds = [(a, _bin(float(t.speed[0]), SPEED_BIN)) for a, t in tracks.items()]
    return Behaviour(tuple(lanes), tuple(speeds), _gaps(tracks, quantities))


def _lanes(track: Track, regions: Mapping[str, Box], names: Sequence[str]) -> tuple[str, ...]:
    """Per sample, the lanes holding the rear axle (``+``-joined, or ``none``), ``<`` reversing."""
    samples = []
    signed = track.speed if track.signed_speed is None else track.signed_speed
    for x, y, v in zip(track.x, track.y, signed, strict=True):
        inside = [
            n
            for n in names
            if regions[n].xlo - EDGE_TOL <= x <= regions[n].xhi + EDGE_TOL
            and regions[n].ylo - EDGE_TOL <= y <= regions[n].yhi + EDGE_TOL
        ]
        samples.append(("+".join(inside) or "none") + ("<" if v < -EDGE_TOL else ""))
    return tuple(samples)


def _gaps(
    tracks: Mapping[str, Track], quantities: Mapping[str, Linear] | None
) -> tuple[tuple[str, int], ...]:
    """The initial gaps in bins: each named gap, then ``B.x - A.x`` of every pair it leaves."""
    gaps, measured = _named_gaps(tracks, quantities)
    return tuple(gaps + _pair_gaps(tracks, measured))


def _named_gaps(
    tracks: Mapping[str, Track], quantities: Mapping[str, Linear] | None
) -> tuple[list[tuple[str, int]], set[frozenset[str]]]:
    """Each named gap of two actors in ``tracks`` in bins, and the pairs of actors they measure."""
    gaps: list[tuple[str, int]] = []
    measured: set[frozenset[str]] = set()
    for name, expr in (quantities or {}).items():
        pair = gap_pair(expr)
        if pair is None or not pair <= tracks.keys():
            continue
        value = expr.constant + sum(
            t.coefficient * tracks[t.actor].attribute(t.attribute) for t in expr.terms
        )
        gaps.append((name, _bin(value, GAP_BIN)))
        measured.add(pair)
    return gaps, measured


def _pair_gaps(tracks: Mapping[str, Track], measured: set[frozenset[str]]) -> list[tuple[str, int]]:
    """``B.x - A.x`` in bins of every pair of actors (in track order) not ``measured``."""
    gaps: list[tuple[str, int]] = []
    order = list(tracks)
    for ia, a in enumerate(order):
        for b in order[ia + 1 :]:
            if frozenset((a, b)) not in measured:
                dx = float(tracks[b].x[0] - tracks[a].x[0])
                gaps.append((f"{b}.x-{a}.x", _bin(dx, GAP_BIN)))
    return gaps


def scenario_behaviour(
    sc: ConcreteScenario, quantities: Mapping[str, Linear] | None = None
) -> Behaviour:
    """Return the behaviour of a concrete scenario, from its splines sampled every second."""
    end = sc.n_slices * sc.slice_duration
    times = np.arange(0.0, math.floor(end / LANE_STEP + EDGE_TOL) + 1.0) * LANE_STEP
    tracks = {}
    for name, traj in sc.actors.items():
        if traj.static:
            continue
        state = actor_state(traj, sc.slice_duration, times)
        tracks[name] = Track(
            params=traj.params,
            t=times,
            x=state.x,
            y=state.y,
            heading=state.heading,
            speed=state.speed,
            signed_speed=state.signed_speed,
        )
    return behaviour(tracks, RoadSpec.from_json_dict(sc.road), quantities)


def behaviour_digest(b: Behaviour) -> str:
    """A short stable digest of a behaviour's key (16 hex digits of its SHA-256).

    Two scenarios move alike exactly when their digests are equal (up to a collision of 64-bit
    hashes); the split depends on the digest alone, so a library can carry its scenarios'
    digests (the shipped ones do) and be split without computing a trajectory.
    """
    return hashlib.sha256(b.key.encode()).hexdigest()[:16]


def behaviour_digests(
    scenarios: Iterable[ConcreteScenario], quantities: Mapping[str, Linear] | None = None
) -> list[str]:
    """Each scenario's behaviour digest, from its trajectories (what a library records)."""
    return [behaviour_digest(scenario_behaviour(sc, quantities)) for sc in scenarios]


def _bucket(digest: str) -> int:
    return int(digest, 16) % 1000


def split_of(b: Behaviour) -> Split:
    """Return ``train`` or ``test`` for a behaviour: a stable hash of its key.

    Scenarios with the same behaviour always land in the same split, so that no test scenario
    moves as a training one does (about :data:`TRAIN_FRACTION` of the behaviours train).
    """
    return _side(behaviour_digest(b))


def _side(digest: str) -> Split:
    return "train" if _bucket(digest) < TRAIN_FRACTION * 1000 else "test"


def split_library(behaviours: Sequence[Behaviour]) -> list[Split]:
    """Return the split of each behaviour of a library, both splits non-empty where possible.

    Each behaviour takes :func:`split_of`; a library of at least two behaviours whose hashes all
    fall on one side moves the behaviour with the highest (for ``test``) or lowest (for ``train``)
    hash to the other side, so a small library still has a held-out split. Scenarios of one
    behaviour always share a split.
    """
    return split_digests([behaviour_digest(b) for b in behaviours])


def split_digests(digests: Sequence[str]) -> list[Split]:
    """:func:`split_library` from the behaviours' digests (:func:`behaviour_digest`)."""
    splits = [_side(d) for d in digests]
    if len(set(digests)) >= 2 and len(set(splits)) == 1:
        lone: Split = "test" if splits[0] == "train" else "train"
        pick = (max if lone == "test" else min)(set(digests), key=lambda d: (_bucket(d), d))
        splits = [lone if d == pick else s for d, s in zip(digests, splits, strict=True)]
    return splits


def distinct(behaviours: Sequence[Behaviour]) -> int:
    """How many different behaviours ``behaviours`` holds."""
    return len({b.key for b in behaviours})


def _bin(value: float, width: float) -> int:
    return math.floor((value + EDGE_TOL) / width)


__all__ = [
    "GAP_BIN",
    "LANE_STEP",
    "SPEED_BIN",
    "TRAIN_FRACTION",
    "Behaviour",
    "Split",
    "Track",
    "behaviour",
    "behaviour_digest",
    "behaviour_digests",
    "distinct",
    "scenario_behaviour",
    "split_digests",
    "split_library",
    "split_of",
]
