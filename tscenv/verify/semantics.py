"""Numeric semantics of the scene language on sampled states: atoms, formulas, scene tracking.

The scene monitor (``tscenv.verify.monitor``) judges solver output with this code, and the replay
stage judges simulated runs with it, so it works on plain arrays of states, not on splines. An
actor's states are a ``tscenv.verify.states.SampledActor`` (its body, attributes and road margin
are defined there).

Every atom yields, per sample, whether it holds and a margin (how far inside its bound the state
is; negative means violated by that much). A distance atom holds when its margin is >= -tol, a
speed atom (``speed``, ``stopped``, ``reversing``) when >= -speed_tol. ``All`` and ``Any`` are
evaluated per sample (``Any`` holds where some item holds at that sample; the encoding is
stronger: it picks one item for a whole slice). The samples given to :func:`evaluate_formula`
form one window (a slice, or one instant online): ``reversing`` holds where the signed speed is
<= speed_tol and only if the actor moves backwards (< -speed_tol) at some sample of the window.
"""

from __future__ import annotations

import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tscenv.spec.road import Box
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import (
    AheadOf,
    All,
    Any,
    Atom,
    Formula,
    Headway,
    InRegion,
    Linear,
    NoOverlap,
    Reversing,
    Speed,
    Stopped,
    TimeGap,
    actors_of,
    atoms_of,
)
from tscenv.verify.overlap import separation
from tscenv.verify.states import FloatArray, SampledActor, attribute, box_depth

BoolArray = NDArray[np.bool_]

DEFAULT_TOL = 1e-6
""" Default tolerance of distances [m] and speeds [m/s]: solver output is exact rationals rounded
to floats, so its errors are far smaller """


@dataclass(frozen=True, slots=True, kw_only=True)
class UnitResult:
    """One conjunct of a formula (an atom, or an ``Any`` taken whole) evaluated per sample."""

    text: str
    """ The atom as written (``any(a; b)`` for a disjunction) """
    actors: tuple[str, ...]
    """ Actors it mentions """
    holds: BoolArray
    """ Whether it holds, per sample """
    margin: FloatArray
    """ How far inside its bound each sample is (negative: violated) [m or m/s] """


def formula_text(formula: Formula) -> str:
    """Return a formula as text: atoms as written, ``all(...)`` and ``any(...)`` around items."""
    if isinstance(formula, (All, Any)):
        name = "all" if isinstance(formula, All) else "any"
        return f"{name}({'; '.join(formula_text(item) for item in formula.items)})"
    return formula.text


def evaluate_units(
    formula: Formula,
    actors: Mapping[str, SampledActor],
    regions: Mapping[str, Box],
    *,
    tol: float = DEFAULT_TOL,
    speed_tol: float = DEFAULT_TOL,
    instants: bool = False,
) -> list[UnitResult]:
    """Split ``formula`` into conjuncts (nested ``All`` flattened) and evaluate each per sample.

    The formula holds at a sample exactly where every returned unit holds. The samples form
    one window, or with ``instants`` each sample is a window of its own (``reversing``: moving
    backwards at that sample), as if each were evaluated alone.

    Raises:
        KeyError: An actor or region the formula names is missing.
    """
    if isinstance(formula, All):
        return [
            u
            for item in formula.items
            for u in evaluate_units(
                item, actors, regions, tol=tol, speed_tol=speed_tol, instants=instants
            )
        ]
    holds, margin = _Judge(actors, regions, tol, speed_tol, instants).node(formula)
    names = tuple(dict.fromkeys(a for atom in atoms_of(formula) for a in actors_of(atom)))
    return [UnitResult(text=formula_text(formula), actors=names, holds=holds, margin=margin)]


def evaluate_formula(
    formula: Formula,
    actors: Mapping[str, SampledActor],
    spec: ScenarioSpec,
    *,
    tol: float = DEFAULT_TOL,
    speed_tol: float = DEFAULT_TOL,
) -> BoolArray:
    """Return, per sample, whether ``formula`` holds; the samples form one window (module doc).

    Args:
        formula: A scene formula (atoms, ``All``, ``Any``) of ``spec``.
        actors: Every actor the formula names, all with the same samples.
        spec: The scenario, for its regions.
        tol: Distance tolerance [m].
        speed_tol: Speed tolerance [m/s].
    """
    return _holds(formula, actors, spec.all_regions(), tol=tol, speed_tol=speed_tol)


def _holds(
    formula: Formula,
    actors: Mapping[str, SampledActor],
    regions: Mapping[str, Box],
    *,
    tol: float,
    speed_tol: float,
    instants: bool = False,
) -> BoolArray:
    """Per sample, whether every unit of ``formula`` holds (:func:`evaluate_units`)."""
    m = len(next(iter(actors.values())))
    out = np.ones(m, dtype=np.bool_)
    units = evaluate_units(
        formula, actors, regions, tol=tol, speed_tol=speed_tol, instants=instants
    )
    for unit in units:
        out &= unit.holds
    return out


@dataclass(frozen=True, slots=True)
class _Judge:
    """Evaluates formulas on one window of samples of the actors, within the tolerances."""

    actors: Mapping[str, SampledActor]
    regions: Mapping[str, Box]
    tol: float
    """ Distance tolerance [m] """
    speed_tol: float
    """ Speed tolerance [m/s] """
    instants: bool = False
    """ Each sample is a window of its own (:func:`evaluate_units`) """

    def node(self, formula: Formula) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) per sample of a formula (``All``: least, ``Any``: most)."""
        if isinstance(formula, All):
            return self._all(formula.items)
        if isinstance(formula, Any):
            return self._any(formula.items)
        return self.atom(formula)

    def _n_samples(self) -> int:
        """The number of samples in the window."""
        return len(next(iter(self.actors.values())))

    def _all(self, items: Sequence[Formula]) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) of a conjunction: where every item holds, the least margin."""
        m = self._n_samples()
        parts = [self.node(item) for item in items]
        if not parts:
            return np.ones(m, np.bool_), np.full(m, np.inf)
        holds = np.all([h for h, _ in parts], axis=0)
        margin = np.min([g for _, g in parts], axis=0)
        return np.asarray(holds, np.bool_), np.asarray(margin, np.float64)

    def _any(self, items: Sequence[Formula]) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) of a disjunction: where some item holds, the most margin."""
        m = self._n_samples()
        parts = [self.node(item) for item in items]
        if not parts:
            return np.zeros(m, np.bool_), np.full(m, -np.inf)
        holds = np.any([h for h, _ in parts], axis=0)
        margin = np.max([g for _, g in parts], axis=0)
        return np.asarray(holds, np.bool_), np.asarray(margin, np.float64)

    def att(self, actor: str, name: str) -> FloatArray:
        """An attribute of an actor per sample."""
        return attribute(self.actors[actor], name)

    def atom(self, atom: Atom) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) per sample of one atom."""
        judge = _ATOM_JUDGES.get(type(atom))
        if judge is None:  # pragma: no cover - the Atom union is exhaustive
            raise TypeError(f"unknown atom {atom!r}")
        return judge(self, atom)

    def _distance(self, margin: ArrayLike) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) of a distance margin: it holds where it is >= -tol."""
        margin = np.asarray(margin, dtype=np.float64)
        return margin >= -self.tol, margin

    def _speed_margin(self, margin: ArrayLike) -> tuple[BoolArray, FloatArray]:
        """Return (holds, margin) of a speed margin: it holds where it is >= -speed_tol."""
        margin = np.asarray(margin, dtype=np.float64)
        return margin >= -self.speed_tol, margin

    def _linear(self, atom: Linear) -> tuple[BoolArray, FloatArray]:
        """Judge ``sum(c * attribute) + c0`` against 0 with the atom's relation."""
        values = (t.coefficient * self.att(t.actor, t.attribute) for t in atom.terms)
        value = np.asarray(sum(values, atom.constant), dtype=np.float64)
        return self._distance({">=": value, "<=": -value, "==": -np.abs(value)}[atom.op])

    def _in_region(self, atom: InRegion) -> tuple[BoolArray, FloatArray]:
        """Judge the actor's four corners inside the region's box."""
        corners = self.actors[atom.actor].corners()
        return self._distance(box_depth(corners, self.regions[atom.region]).min(axis=-1))

    def _ahead_of(self, atom: AheadOf) -> tuple[BoolArray, FloatArray]:
        """Judge ``a``'s trailing edge at least ``gap`` ahead of ``b``'s leading edge."""
        a, b, axis = atom.a, atom.b, atom.axis
        gap = {
            "x": lambda: self.att(a, "rear") - self.att(b, "front"),
            "-x": lambda: self.att(b, "rear") - self.att(a, "front"),
            "y": lambda: self.att(a, "right") - self.att(b, "left"),
            "-y": lambda: self.att(b, "right") - self.att(a, "left"),
        }[axis]()
        return self._distance(gap - atom.gap)

    def _time_gap(self, atom: TimeGap | Headway) -> tuple[BoolArray, FloatArray]:
        """Judge ``b`` ahead of ``a`` by the time gap (closing speed) or headway (a's speed)."""
        gap = self.att(atom.b, "rear") - self.att(atom.a, "front")
        lead = self.att(atom.b, "v") if isinstance(atom, TimeGap) else 0.0
        closing = self.att(atom.a, "v") - lead
        return self._distance(np.minimum(gap, gap - atom.seconds * closing))

    def _speed(self, atom: Speed) -> tuple[BoolArray, FloatArray]:
        """Judge the actor's speed within [lo, hi]."""
        v = self.att(atom.actor, "v")
        return self._speed_margin(np.minimum(v - atom.lo, atom.hi - v))

    def _stopped(self, atom: Stopped) -> tuple[BoolArray, FloatArray]:
        """Judge the actor standing still: its speed is 0."""
        return self._speed_margin(-self.att(atom.actor, "v"))

    def _reversing(self, atom: Reversing) -> tuple[BoolArray, FloatArray]:
        """Judge the actor driving backwards, and in a window only if it moves backwards."""
        backwards = -self.actors[atom.actor].signed_speed
        if self.instants:  # a window of one sample: backwards there, or not at all
            moving = backwards > self.speed_tol
            return moving, np.where(moving, backwards, backwards - self.speed_tol)
        margin = backwards.copy()
        if not np.any(backwards > self.speed_tol):
            margin = np.minimum(margin, backwards.max() - self.speed_tol)
            return np.zeros(len(margin), np.bool_), np.asarray(margin, np.float64)
        return self._speed_margin(margin)

    def _no_overlap(self, atom: NoOverlap) -> tuple[BoolArray, FloatArray]:
        """Judge the two bodies apart by their separating-axis gap."""
        return self._distance(
            separation(self.actors[atom.a].corners(), self.actors[atom.b].corners())
        )


_ATOM_JUDGES: dict[type[Atom], Callable[[_Judge, typing.Any], tuple[BoolArray, FloatArray]]] = {
    Linear: _Judge._linear,
    InRegion: _Judge._in_region,
    AheadOf: _Judge._ahead_of,
    TimeGap: _Judge._time_gap,
    Headway: _Judge._time_gap,
    Speed: _Judge._speed,
    Stopped: _Judge._stopped,
    Reversing: _Judge._reversing,
    NoOverlap: _Judge._no_overlap,
}
""" The judge of each kind of atom """


class SceneTracker:
    """Online judge of a run: which scenes of the abstract scenario it has realised, in order.

    Feed it the states of every actor at each step (:meth:`update`). A run realises the scenes
    so far when its samples can be split into consecutive runs, one per scene in order (none
    skipped, each at least one sample long), every sample satisfying its own scene and every
    ``always`` formula. The tracker keeps the set of scene indices that such a split can be in at
    the latest sample (a scene is kept while it holds, the next one joins as soon as it holds), so
    it never commits to a scene change too early or too late. Each sample is a window of its own:
    ``reversing`` there means moving backwards at that instant. When the set becomes empty the run
    is violated and later updates are ignored.

    Args:
        spec: The abstract scenario.
        tol: Distance tolerance [m]; use a larger one for simulated runs.
        speed_tol: Speed tolerance [m/s] (also what counts as standing still).
    """

    def __init__(
        self, spec: ScenarioSpec, *, tol: float = DEFAULT_TOL, speed_tol: float = DEFAULT_TOL
    ) -> None:
        self.spec = spec
        self.tol = tol
        self.speed_tol = speed_tol
        self._regions = spec.all_regions()
        self._reachable: frozenset[int] = frozenset()
        self._started = False
        self.reached = -1
        """ Highest scene index any consistent split has reached so far (-1: none) """
        self.violation: str | None = None
        """ Why the run stopped realising the scenario, if it did """
        self.violation_time: float | None = None
        """ Time of the sample where that happened [s] """

    @property
    def reachable(self) -> frozenset[int]:
        """Scene indices a consistent split can be in at the latest sample."""
        return self._reachable

    @property
    def current(self) -> int:
        """The most advanced scene index at the latest sample (-1: none, or violated)."""
        return max(self._reachable, default=-1)

    @property
    def completed(self) -> bool:
        """Whether the samples so far realise every scene, ending in the last one."""
        return self.violation is None and len(self.spec.scenes) - 1 in self._reachable

    def _truth(self, formula: Formula, actors: Mapping[str, SampledActor]) -> BoolArray:
        """Whether ``formula`` holds at each sample, each sample a window of its own."""
        return _holds(
            formula, actors, self._regions, tol=self.tol, speed_tol=self.speed_tol, instants=True
        )

    def update(self, actors: Mapping[str, SampledActor]) -> int:
        """Advance by the samples in ``actors`` (one or more, in time order); return ``current``.

        Every formula is evaluated over all the samples at once, a scene only once some sample
        may be in it; the split is then advanced sample by sample, as if each came alone.
        """
        if self.violation is not None:
            return self.current
        first = next(iter(actors.values()))
        always = [self._truth(f, actors) for f in self.spec.always]
        scenes: dict[int, BoolArray] = {}

        def holds(k: int, j: int) -> bool:
            if k not in scenes:
                scenes[k] = self._truth(self.spec.scenes[k].formula, actors)
            return bool(scenes[k][j])

        for j in range(len(first)):
            if self.violation is not None:
                break
            self._step(j, float(first.t[j]), [bool(a[j]) for a in always], holds)
        return self.current

    def _step(
        self, j: int, t: float, always: Sequence[bool], holds: Callable[[int, int], bool]
    ) -> None:
        """Advance by sample ``j`` (at ``t``), given its ``always`` truths and scenes' ``holds``."""
        broken = self._broken_always(always)
        if broken is not None:
            self._fail(t, f"always: {formula_text(broken)} fails")
            return
        scenes = self._candidates()
        self._reachable = frozenset(k for k in scenes if holds(k, j))
        self._started = True
        if not self._reachable:
            names = ", ".join(repr(self.spec.scenes[k].name) for k in scenes)
            self._fail(t, f"none of the scenes that may come next holds: {names}")
            return
        self.reached = max(self.reached, self.current)

    def _broken_always(self, always: Sequence[bool]) -> Formula | None:
        """Return the first ``always`` formula that fails at the sample (None: all hold)."""
        for formula, ok in zip(self.spec.always, always, strict=True):
            if not ok:
                return formula
        return None

    def _candidates(self) -> list[int]:
        """Return the scenes the next sample may be in: each reachable one and its successor."""
        previous = self._reachable if self._started else frozenset({-1})
        candidates = sorted({k for k in previous if k >= 0} | {k + 1 for k in previous})
        return [k for k in candidates if k < len(self.spec.scenes)]

    def _fail(self, t: float, message: str) -> None:
        self.violation, self.violation_time = message, t
        self._reachable = frozenset()
