"""The judge of ``benchmarks.peers``: is a sampled run a valid instance of a spec; what it does.

The same judge decides for every generator (``benchmarks.peers`` describes its checks), on the
actors' states every ``DT`` seconds; :func:`sample_concrete` samples a solver scenario so. Its
verdict on a valid run carries the run's behaviour (``tscenv.scenario.behaviour``, from the
states at whole seconds) and its scene-timing pattern (the canonical split's scene at every
slice's midpoint); a second class key is a run's cell of a coverage grid (:meth:`Grid.cell`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from benchmarks.peer_generators import DT, Actors
from tscenv.scenario.behaviour import LANE_STEP, Behaviour, Track, behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.sweep import Axis
from tscenv.spec.coverage import Feature, parse_feature
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Linear
from tscenv.verify.monitor import sample_slice
from tscenv.verify.overlap import separation
from tscenv.verify.semantics import evaluate_formula, formula_text
from tscenv.verify.states import SampledActor, attribute, road_margin


@dataclass(frozen=True, slots=True)
class Verdict:
    """The judge's decision on one run: why it failed, or what a valid run does."""

    reason: str = ""
    """ The first failing check, in the judge's order; empty for a valid run """
    behaviour: Behaviour | None = None
    """ What the vehicles do, for a valid run """
    scenes: str | None = None
    """ The scene-timing pattern of a valid run: the scene of every slice, at its midpoint """

    @property
    def valid(self) -> bool:
        """Whether the run passed every check."""
        return self.behaviour is not None

    @property
    def key(self) -> str | None:
        """The behaviour key of a valid run, None for a rejected one."""
        return None if self.behaviour is None else self.behaviour.key


@dataclass
class Judge:
    """Accepts a run when it is a valid instance of ``spec``; tells what it does."""

    spec: ScenarioSpec
    tol: float = 0.05

    def __post_init__(self) -> None:
        self.delta = self.spec.time.slice_duration
        self.moving = [a.name for a in self.spec.moving]

    def limit_failures(self, a: SampledActor) -> Iterator[str]:
        """Yield the limits the actor breaks (speed, curvature, lateral acceleration, ...)."""
        p = a.params
        if np.any(a.speed > p.v_max + 1e-9) or np.any(a.speed < -1e-9):
            yield "speed"
        dh = np.diff(np.unwrap(a.heading))
        ds = np.hypot(np.diff(a.x), np.diff(a.y))
        moving = ds > 1e-6
        kappa = np.zeros_like(ds)
        kappa[moving] = dh[moving] / ds[moving]
        if np.any(np.abs(kappa) > math.tan(p.max_steering) / p.wheelbase + 1e-6):
            yield "curvature"
        v_mid = (a.speed[1:] + a.speed[:-1]) / 2
        if np.any(np.abs(kappa) * v_mid**2 > p.a_lat_max + 1e-6):
            yield "lateral acceleration"
        acc = np.diff(a.speed) / np.diff(a.t)
        if np.any(acc > p.a_max + 1e-6):
            yield "acceleration"
        if np.any(acc < p.a_min - 1e-6):
            yield "braking"

    def _failures(self, actors: Actors) -> Iterator[str]:
        """Yield the failing checks before the scenes, in the judge's order (lazily)."""
        for name in self.moving:
            yield from (f"{limit}({name})" for limit in self.limit_failures(actors[name]))
        if self.spec.on_road:
            for name in self.moving:
                if np.any(road_margin(actors[name], self.spec.road) < -self.tol):
                    yield f"road({name})"
        if not self.spec.collisions:
            names = list(actors)
            for i, a in enumerate(names):
                for b in names[i + 1 :]:
                    if np.any(separation(actors[a].corners(), actors[b].corners()) < -self.tol):
                        yield "overlap" if len(names) == 2 else f"overlap({a}, {b})"
        for f in self.spec.always:
            if not np.all(evaluate_formula(f, actors, self.spec, tol=self.tol, speed_tol=self.tol)):
                yield f"always({formula_text(f)})"
        for c in self.spec.constraints:
            if not self._constraint_holds(c, actors):
                yield f"constraint({c.text})"

    def _constraint_holds(self, c: Linear, actors: Actors) -> bool:
        """Whether a linear relation at given times (``ego.x@0 == 20``) holds, up to ``tol``."""
        value = c.constant
        for term in c.terms:
            a = actors[term.actor]
            j = len(a) - 1 if term.time is None or math.isinf(term.time) else round(term.time / DT)
            value += term.coefficient * float(attribute(a, term.attribute)[j])
        margin = {">=": value, "<=": -value, "==": -abs(value)}[c.op]
        return margin >= -self.tol

    def _scenes(self, actors: Actors) -> tuple[list[int] | None, str]:
        """Return the canonical split into scenes, or None and how far the scenes got."""
        holds = np.array(
            [
                evaluate_formula(s.formula, actors, self.spec, tol=self.tol, speed_tol=self.tol)
                for s in self.spec.scenes
            ]
        )
        split = _canonical_split(holds)
        if split is not None:
            return split, ""
        reached = _furthest_scene(holds)
        names = [s.name for s in self.spec.scenes]
        if reached < 0:
            return None, f"scenes(never {names[0]})"
        if reached == len(names) - 1:
            return None, f"scenes({names[-1]} not kept)"
        return None, f"scenes(no {names[reached + 1]} after {names[reached]})"

    def check(self, actors: Actors) -> Verdict:
        """Return the verdict on a run: its behaviour and scene pattern, or why it failed."""
        reason = next(self._failures(actors), None)
        if reason is not None:
            return Verdict(reason)
        split, reason = self._scenes(actors)
        if split is None:
            return Verdict(reason)
        return Verdict(behaviour=self.behaviour(actors), scenes=self.scene_pattern(actors, split))

    def failures(self, actors: Actors) -> list[str]:
        """Return every failing check of a run (empty for a valid one)."""
        out = list(self._failures(actors))
        split, reason = self._scenes(actors)
        return out if split is not None else [*out, reason]

    def key(self, actors: Actors) -> str | None:
        """Return the behaviour key of a valid run, or None if the judge rejects it."""
        return self.check(actors).key

    def behaviour(self, actors: Actors) -> Behaviour:
        """Return what a run's moving actors do, from their states at whole seconds."""
        per = round(LANE_STEP / DT)
        tracks = {}
        for name in self.moving:
            a = actors[name]
            tracks[name] = Track(
                params=a.params,
                t=a.t[::per],
                x=a.x[::per],
                y=a.y[::per],
                heading=a.heading[::per],
                speed=a.speed[::per],
                signed_speed=a.signed_speed[::per],
            )
        return behaviour(tracks, self.spec.road, self.spec.quantities)

    def scene_pattern(self, actors: Actors, split: Sequence[int]) -> str:
        """Return the scene of every slice of the run (the split's, at the slice's midpoint)."""
        m = len(split)
        per_slice = max(1, round(self.delta / DT))
        slices = max(1, round((m - 1) / per_slice))
        names = [
            self.spec.scenes[split[min(m - 1, i * per_slice + per_slice // 2)]].name
            for i in range(slices)
        ]
        return ",".join(names)


def _canonical_split(holds: np.ndarray) -> list[int] | None:
    """Scene index per sample: in order, none skipped, advancing as early as the rest allows."""
    k, m = holds.shape
    # done[s, j]: samples j.. can be split into scenes s..k-1 (sample j in scene s).
    done = np.zeros((k, m + 1), dtype=bool)
    for j in range(m - 1, -1, -1):
        for s in range(k):
            if not holds[s, j]:
                continue
            if j == m - 1:
                done[s, j] = s == k - 1
            else:
                done[s, j] = done[s, j + 1] or (s + 1 < k and done[s + 1, j + 1])
    if not done[0, 0]:
        return None
    out, s = [], 0
    for j in range(m):
        if j > 0 and s + 1 < k and done[s + 1, j]:
            s += 1
        out.append(s)
    return out


def _furthest_scene(holds: np.ndarray) -> int:
    """Return the last scene some in-order split of a prefix of the samples reaches (-1: none)."""
    k, m = holds.shape
    reach = np.zeros(k, dtype=bool)
    reach[0] = holds[0, 0]
    furthest = 0 if reach[0] else -1
    for j in range(1, m):
        reach = holds[:, j] & (reach | np.concatenate([[False], reach[:-1]]))
        if reach.any():
            furthest = max(furthest, int(np.flatnonzero(reach).max()))
    return furthest


GRID = ("other.v@0=8:32:4", "other.rear@0 - ego.front@0=0:75:15")
""" The coverage grid: the other car's initial speed [m/s] by the initial gap [m] """

EDGE_TOL = 1e-9
""" Rounding error of a sampled value [m, m/s]: a value this close below a bin's edge counts as
on it (solver models lie on edges: a gap of exactly 15 samples as 14.999999999999993) """

CELL_TOL = 1e-6
""" Slack at a bin's edges when a sweep's witness is checked to lie in its cell [m, m/s] """


@dataclass
class Grid:
    """The coverage grid and its feasible cells, as the sweep decided them.

    A run's cell, from its sampled states, is its grid key: the class key under which every
    generator is counted alike.
    """

    axes: Sequence[Axis]
    feasible: set[tuple[int, ...]] = field(default_factory=set)
    witnesses: dict[tuple[int, ...], ConcreteScenario] = field(default_factory=dict)
    """ The sweep's verified witness of every feasible cell """
    infeasible: int = 0
    undecided: int = 0
    """ Cells the sweep could not decide within its timeout (UNKNOWN) """

    def values(self, actors: Actors) -> list[float]:
        """Return the value of every axis's expression on a run."""
        out = []
        for axis in self.axes:
            value = axis.expr.constant
            for term in axis.expr.terms:
                j = round((term.time or 0.0) / DT)
                value += term.coefficient * float(attribute(actors[term.actor], term.attribute)[j])
            out.append(value)
        return out

    def cell(self, actors: Actors) -> tuple[int, ...] | None:
        """Return the grid cell of a run's initial state (its grid key), or None outside the grid.

        Bins are closed below, open above, as the sweep's and the binned features' are.
        """
        index = []
        for axis, value in zip(self.axes, self.values(actors), strict=True):
            k = math.floor((value + EDGE_TOL - axis.lo) / axis.step)
            if not 0 <= k < len(axis.bins()):
                return None
            index.append(k)
        return tuple(index)

    def features(self, spec: ScenarioSpec) -> tuple[Feature, ...]:
        """Return the grid's axes as binned class-key features, ``EXPR in LO:HI:STEP`` each.

        Enumerated on these alone, every model is a new cell or one of the open bins (below the
        first edge or from the last on, ``tscenv.spec.coverage``), and UNSAT proves that no
        other cell is feasible.
        """
        t = spec.time
        return tuple(
            parse_feature(
                f"{axis.text} in {axis.lo:g}:{axis.hi:g}:{axis.step:g}",
                tuple(a.name for a in spec.actors),
                end_time=t.max_slices * t.slice_duration,
                slice_duration=t.slice_duration,
                quantities=spec.quantities,
            )
            for axis in self.axes
        )

    def encoded_cell(
        self, features: tuple[Feature, ...], record: Mapping[str, Any]
    ) -> tuple[int, ...] | None:
        """Return the cell a model's binned ``features`` chose (its ``features`` record).

        None when some feature chose an open bin. Speeds there are the midpoints of the
        encoding's bounds, so near an edge this may differ from :meth:`cell` of the samples.
        """
        index = []
        for axis, f in zip(self.axes, features, strict=True):
            lo, hi = record[f.text]
            if lo is None or hi is None:
                return None
            index.append(round((lo - axis.lo) / axis.step))
        return tuple(index)

    def in_cell(self, actors: Actors, index: tuple[int, ...]) -> bool:
        """Whether a run lies in cell ``index``, up to ``CELL_TOL`` (witnesses lie on edges)."""
        return all(
            axis.bins()[k][0] - CELL_TOL <= value <= axis.bins()[k][1] + CELL_TOL
            for axis, k, value in zip(self.axes, index, self.values(actors), strict=True)
        )


def sample_concrete(sc: ConcreteScenario) -> Actors:
    """Sample a solver scenario every DT seconds, as the peers' runs are."""
    d = sc.slice_duration
    per = round(d / DT)
    s = np.arange(per) / per
    out = {}
    for name, traj in sc.actors.items():
        last = len(traj.slices) - 1
        parts = [
            sample_slice(
                c,
                traj.params,
                start=i * d,
                duration=d,
                s=np.append(s, 1.0) if i == last else s,
                static=traj.static,
            )
            for i, c in enumerate(traj.slices)
        ]
        fields = ("t", "x", "y", "heading", "speed", "signed_speed")
        arrays = {f: np.concatenate([getattr(p, f) for p in parts]) for f in fields}
        out[name] = SampledActor(params=traj.params, **arrays)
    return out
