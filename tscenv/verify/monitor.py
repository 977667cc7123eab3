"""The scene monitor: judges a concrete scenario against its abstract spec on the real geometry.

Every actor's spline is sampled densely (``samples_per_slice`` per slice, both ends included; on
slice i, t = i D + s D and p(t) is the slice's Bezier curve at s, evaluated here with the
Bernstein basis, velocity p'(s) / D). At each sample the actor's state is its rear-axle point,
its heading (direction of the velocity, + pi on a reverse slice), its speed and its signed speed
(negative on a reverse slice). Where the speed is <= speed_tol the velocity has no direction: the
heading is then the slice's heading interval if that is one angle (the encoding demands a single
angle wherever a vehicle can stop), else that of the nearest moving sample of the slice, else the
interval's centre. A static actor keeps its pose, heading the centre of its interval, speed 0.

The monitor then checks, with the semantics of ``tscenv.verify.semantics``: the scene order
(``scene_of_slice`` starts with the first scene, ends with the last, and each slice's scene is
the previous one or the next), every slice's scene at every sample of the slice (the slice is the
window of ``reversing``), every ``always`` formula, the time constraints, the drivable area (if
``on_road``) and pairwise body overlap (unless ``collisions``). Tolerances default to 1e-6 m and
1e-6 m/s: solver output is exact rationals rounded to floats.

Every check but ``reversing`` is judged sample by sample, so the monitor judges them on long
windows first (the whole run, or a run of slices in one scene) and slice by slice only when one
fails, to report where: the verdicts and margins are the same, in fewer numpy calls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np

from tscenv.errors import FormatError
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.scenario import ScenarioSpec, SceneSpec
from tscenv.spec.scene import Formula, Linear, Reversing, atoms_of
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.overlap import separation
from tscenv.verify.sampling import wrap_angle
from tscenv.verify.semantics import DEFAULT_TOL, BoolArray, evaluate_units
from tscenv.verify.states import FloatArray, SampledActor, attribute, road_margin

FailureKind = Literal["scene", "always", "constraint", "road", "collision", "order"]


@dataclass(frozen=True, slots=True, kw_only=True)
class MonitorFailure:
    """One failed check, summarised over the samples of one slice."""

    kind: FailureKind
    """ ``scene``, ``always``, ``constraint``, ``road``, ``collision`` or ``order`` """
    message: str
    """ What failed, for a person """
    scene: str = ""
    """ The scene the slice is in (``scene_of_slice``), if known """
    slice: int | None = None
    """ 0-based slice, None for a constraint or a whole-scenario order failure """
    time: float | None = None
    """ First sample time where the check failed [s] """
    atom: str = ""
    """ The atom (or ``any(...)``) that failed, as written """
    actors: tuple[str, ...] = ()
    """ Actors involved """
    margin: float | None = None
    """ Worst margin on the slice (negative: violated by that much) [m or m/s] """

    def describe(self) -> str:
        """Return one line: kind, where, what and by how much."""
        where = [f"slice {self.slice}" if self.slice is not None else ""]
        where += [f"t={self.time:g}s" if self.time is not None else ""]
        where += [f"scene {self.scene!r}" if self.scene else ""]
        text = f"[{self.kind}] {' '.join(w for w in where if w)}: {self.message}"
        return text + (f" (margin {self.margin:.6g})" if self.margin is not None else "")


@dataclass(frozen=True, slots=True, kw_only=True)
class MonitorReport:
    """What the monitor found about one concrete scenario."""

    scenario_id: str
    """ The scenario's ``id`` """
    failures: tuple[MonitorFailure, ...] = ()
    """ Every failed check: order and constraints first, then slice by slice """
    scenes_realised: tuple[str, ...] = ()
    """ The scenes of ``scene_of_slice`` in order, repeats merged """
    min_margin: Mapping[str, float] = field(default_factory=dict)
    """ Smallest margin per kind of check over all samples (``scene``, ``always``, ``road``,
    ``collision``, ``constraint``) [m or m/s] """
    samples_per_slice: int = 0
    """ Samples per actor and slice """

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return not self.failures

    def kinds(self) -> set[str]:
        """Return the kinds of the failures."""
        return {f.kind for f in self.failures}

    def summary(self, limit: int = 10) -> str:
        """Return a readable summary: verdict, scenes, margins and the first ``limit`` failures."""
        verdict = "OK" if self.ok else f"FAILED ({len(self.failures)} failures)"
        lines = [f"monitor {self.scenario_id}: {verdict}"]
        lines.append(f"  scenes: {' -> '.join(self.scenes_realised) or '(none)'}")
        if self.min_margin:
            margins = ", ".join(f"{k} {v:.4g}" for k, v in sorted(self.min_margin.items()))
            lines.append(f"  smallest margins: {margins}")
        lines += [f"  {f.describe()}" for f in self.failures[:limit]]
        if len(self.failures) > limit:
            lines.append(f"  ... and {len(self.failures) - limit} more")
        return "\n".join(lines)


def _bernstein(n: int, s: FloatArray) -> FloatArray:
    if s is _uniform(len(s)):
        return _uniform_bernstein(n, len(s))
    return _bernstein_at(n, s)


def _bernstein_at(n: int, s: FloatArray) -> FloatArray:
    k = np.arange(n + 1)
    binomial = np.array([math.comb(n, int(i)) for i in k], dtype=np.float64)
    return np.asarray(binomial * (1.0 - s[:, None]) ** (n - k) * s[:, None] ** k, np.float64)


@lru_cache(maxsize=256)
def _uniform(m: int) -> FloatArray:
    """``linspace(0, 1, m)``, the same read-only array every time (its bases are cached)."""
    s = np.linspace(0.0, 1.0, m)
    s.setflags(write=False)
    return s


@lru_cache(maxsize=256)
def _uniform_bernstein(n: int, m: int) -> FloatArray:
    """The degree-``n`` Bernstein basis at ``_uniform(m)``, computed once, read-only."""
    basis = _bernstein_at(n, _uniform(m))
    basis.setflags(write=False)
    return basis


def sample_slice(
    curve: SliceCurve,
    params: VehicleParams,
    *,
    start: float,
    duration: float,
    s: FloatArray,
    static: bool = False,
    speed_tol: float = DEFAULT_TOL,
) -> SampledActor:
    """Sample one slice curve at parameters ``s`` (in [0, 1]); headings as the module doc says.

    Args:
        curve: The slice's control points, reverse flag and heading interval.
        params: The actor's dimensions.
        start: Time the slice starts [s].
        duration: Slice length D [s].
        s: Curve parameters to sample.
        static: A parked obstacle: speed 0, heading the interval's centre.
        speed_tol: Speeds at or below this count as standing still [m/s].
    """
    pts, n = curve.points, curve.degree
    pos = _bernstein(n, s) @ pts
    vel = _bernstein(n - 1, s) @ (n * np.diff(pts, axis=0)) / duration
    speed = np.zeros(len(s)) if static else np.hypot(vel[:, 0], vel[:, 1])
    lo, hi = (math.radians(v) for v in curve.heading_interval_deg)
    centre = (lo + hi) / 2.0
    heading = np.arctan2(vel[:, 1], vel[:, 0]) + (math.pi if curve.reverse else 0.0)
    stopped = speed <= speed_tol
    moving = np.flatnonzero(~stopped)
    if lo == hi or len(moving) == 0:
        heading[stopped] = centre
    elif np.any(stopped):
        nearest = np.abs(s[stopped][:, None] - s[moving][None, :]).argmin(axis=1)
        heading[stopped] = heading[moving[nearest]]
    heading = centre + wrap_angle(heading - centre)
    return SampledActor(
        params=params,
        t=start + s * duration,
        x=pos[:, 0],
        y=pos[:, 1],
        heading=heading,
        speed=speed,
        signed_speed=-speed if curve.reverse else speed,
    )


def sample_actor(
    traj: ActorTrajectory,
    slice_duration: float,
    samples_per_slice: int = 100,
    *,
    speed_tol: float = DEFAULT_TOL,
) -> SampledActor:
    """Sample every slice of a trajectory; slice i owns samples [i m, (i + 1) m)."""
    s = _uniform(samples_per_slice)
    parts = [
        sample_slice(
            curve,
            traj.params,
            start=i * slice_duration,
            duration=slice_duration,
            s=s,
            static=traj.static,
            speed_tol=speed_tol,
        )
        for i, curve in enumerate(traj.slices)
    ]
    fields = ("t", "x", "y", "heading", "speed", "signed_speed")
    arrays = {f: np.concatenate([getattr(p, f) for p in parts]) for f in fields}
    return SampledActor(params=traj.params, **arrays)


def sample_scenario(
    sc: ConcreteScenario, samples_per_slice: int = 100, *, speed_tol: float = DEFAULT_TOL
) -> dict[str, SampledActor]:
    """Sample every actor of ``sc`` (see :func:`sample_actor`)."""
    return {
        name: sample_actor(traj, sc.slice_duration, samples_per_slice, speed_tol=speed_tol)
        for name, traj in sc.actors.items()
    }


def monitor_scenario(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    *,
    samples_per_slice: int = 100,
    tol: float = DEFAULT_TOL,
    speed_tol: float | None = None,
) -> MonitorReport:
    """Check a concrete scenario against its abstract scenario, sample by sample (module doc).

    Args:
        spec: The abstract scenario ``sc`` claims to realise.
        sc: The concrete scenario.
        samples_per_slice: Samples per slice and actor, both ends included (>= 2).
        tol: Distance tolerance [m].
        speed_tol: Speed tolerance [m/s]; ``tol`` if None.

    Raises:
        ValueError: ``samples_per_slice`` is below 2.
        FormatError: ``sc`` lacks an actor of ``spec``.
    """
    if samples_per_slice < 2:
        raise ValueError(f"samples_per_slice must be >= 2, got {samples_per_slice}")
    missing = [a.name for a in spec.actors if a.name not in sc.actors]
    if missing:
        raise FormatError(f"scenario {sc.id!r} has no actor {missing} of spec {spec.name!r}")
    vtol = tol if speed_tol is None else speed_tol
    m = samples_per_slice
    actors = sample_scenario(sc, m, speed_tol=vtol)
    failures = _order_failures(spec, sc)
    margins: dict[str, float] = {}
    failures += _constraint_failures(spec, sc, tol, vtol, margins)
    failures += _slice_failures(spec, sc, actors, m, tol, vtol, margins)
    return MonitorReport(
        scenario_id=sc.id,
        failures=tuple(failures),
        scenes_realised=_scenes_realised(sc.scene_of_slice),
        min_margin=margins,
        samples_per_slice=m,
    )


def _scenes_realised(order: Sequence[str]) -> tuple[str, ...]:
    """The scenes in the order ``scene_of_slice`` runs through them (repeats collapsed)."""
    return tuple(name for k, name in enumerate(order) if k == 0 or order[k - 1] != name)


def _note(margins: dict[str, float], kind: str, margin: FloatArray) -> None:
    """Keep the least margin seen of each kind of check."""
    margins[kind] = min(margins.get(kind, math.inf), float(np.min(margin)))


def _constraint_failures(
    spec: ScenarioSpec, sc: ConcreteScenario, tol: float, vtol: float, margins: dict[str, float]
) -> list[MonitorFailure]:
    """The spec's constraints that fail on ``sc``'s recorded values (margins noted)."""
    failures = []
    for c in spec.constraints:
        value = _constraint_margin(c, sc, vtol)
        _note(margins, "constraint", np.array([value]))
        if value < -tol:
            involved = tuple(dict.fromkeys(t.actor for t in c.terms))
            failures.append(
                MonitorFailure(
                    kind="constraint",
                    atom=c.text,
                    actors=involved,
                    margin=value,
                    message=f"constraint {c.text!r} fails",
                )
            )
    return failures


def _slice_failures(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    actors: Mapping[str, SampledActor],
    m: int,
    tol: float,
    vtol: float,
    margins: dict[str, float],
) -> list[MonitorFailure]:
    """Every slice's checks on its ``m`` samples that fail somewhere (margins noted).

    The checks are first made on longer windows (:func:`_run_checks`); only if one of them
    fails somewhere are they made again slice by slice, to tell where.
    """
    whole = _run_checks(spec, sc, actors, m, tol, vtol)
    if all(check.holds.all() for check in whole):
        for check in whole:
            _note(margins, check.kind, check.margin)
        return []
    scenes = {s.name: s for s in spec.scenes}
    failures = []
    for i in range(sc.n_slices):
        window = {name: a.window(i * m, (i + 1) * m) for name, a in actors.items()}
        scene = sc.scene_of_slice[i] if i < len(sc.scene_of_slice) else ""
        for check in _slice_checks(spec, window, scenes.get(scene), tol, vtol):
            kind, holds, margin = check.kind, check.holds, check.margin
            _note(margins, kind, margin)
            if holds.all():
                continue
            first = int(np.argmax(~holds))
            failures.append(
                MonitorFailure(
                    kind=kind,
                    scene=scene,
                    slice=i,
                    time=float(window[check.actors[0]].t[first]),
                    atom=check.atom,
                    actors=check.actors,
                    margin=float(np.min(margin)),
                    message=f"{check.message} at {int((~holds).sum())} of {m} samples",
                )
            )
    return failures


def _run_checks(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    actors: Mapping[str, SampledActor],
    m: int,
    tol: float,
    vtol: float,
) -> list[_Check]:
    """The checks of :func:`_slice_checks` on fewer, longer windows: the same verdicts.

    Every check but ``reversing`` is judged sample by sample, so a window of several slices
    gives each sample the verdict and margin it has on its own slice. The road and overlap
    checks take the whole run at once, a formula every run of slices in the same scene, one
    slice at a time only when it has a ``reversing`` atom (its window is the slice). Each call
    to numpy then covers many samples; a scenario of 14 slices and 4 actors is checked several
    times faster.
    """
    n = sc.n_slices
    scenes = {s.name: s for s in spec.scenes}
    labels = [sc.scene_of_slice[i] if i < len(sc.scene_of_slice) else "" for i in range(n)]
    windows: list[tuple[int, int, SceneSpec | None]] = []
    start = 0
    for stop in range(1, n + 1):
        if stop == n or labels[stop] != labels[start]:
            scene = scenes.get(labels[start])
            windows += [(lo, hi, scene) for lo, hi in _windows(spec, scene, start, stop)]
            start = stop
    formulas = [
        _formula_checks(
            spec, {name: a.window(lo * m, hi * m) for name, a in actors.items()}, scene, tol, vtol
        )
        for lo, hi, scene in windows
    ]
    # In the order the slice-by-slice checks note their margins' kinds first.
    out = formulas[0] if formulas else []
    if spec.on_road:
        out += _road_checks(spec, actors, tol)
    if not spec.collisions:
        out += _overlap_checks(actors, tol)
    return out + [check for checks in formulas[1:] for check in checks]


def _windows(
    spec: ScenarioSpec, scene: SceneSpec | None, start: int, stop: int
) -> list[tuple[int, int]]:
    """The windows (first slice, slice past the last) that judge slices ``start`` to ``stop``.

    One window of them all, or one per slice if the scene or an ``always`` formula has a
    ``reversing`` atom (true on a window only if the actor moves backwards somewhere in it).
    """
    formulas = [*spec.always, *([scene.formula] if scene is not None else [])]
    if any(isinstance(atom, Reversing) for f in formulas for atom in atoms_of(f)):
        return [(i, i + 1) for i in range(start, stop)]
    return [(start, stop)]


@dataclass(frozen=True, slots=True)
class _Check:
    """One check of one slice, per sample."""

    kind: FailureKind
    atom: str
    actors: tuple[str, ...]
    holds: BoolArray
    margin: FloatArray
    message: str


def _slice_checks(
    spec: ScenarioSpec,
    window: Mapping[str, SampledActor],
    scene: SceneSpec | None,
    tol: float,
    speed_tol: float,
) -> list[_Check]:
    """Evaluate the scene, ``always``, road and overlap checks on one slice's samples."""
    out = _formula_checks(spec, window, scene, tol, speed_tol)
    if spec.on_road:
        out += _road_checks(spec, window, tol)
    if not spec.collisions:
        out += _overlap_checks(window, tol)
    return out


def _formula_checks(
    spec: ScenarioSpec,
    window: Mapping[str, SampledActor],
    scene: SceneSpec | None,
    tol: float,
    speed_tol: float,
) -> list[_Check]:
    """The units of the scene's formula (if any), then of every ``always`` formula."""
    formulas: list[tuple[FailureKind, Formula]] = [("always", f) for f in spec.always]
    if scene is not None:
        formulas.insert(0, ("scene", scene.formula))
    regions = spec.all_regions()
    return [
        _Check(kind, u.text, u.actors, u.holds, u.margin, f"{u.text} fails")
        for kind, formula in formulas
        for u in evaluate_units(formula, window, regions, tol=tol, speed_tol=speed_tol)
    ]


def _road_checks(
    spec: ScenarioSpec, window: Mapping[str, SampledActor], tol: float
) -> list[_Check]:
    """Each moving actor's body stays on the drivable area."""
    out: list[_Check] = []
    for actor in spec.moving:
        margin = road_margin(window[actor.name], spec.road)
        message = f"{actor.name}'s body leaves the drivable area"
        out.append(_Check("road", "on_road", (actor.name,), margin >= -tol, margin, message))
    return out


def _overlap_checks(window: Mapping[str, SampledActor], tol: float) -> list[_Check]:
    """Every pair of actors' bodies stays apart."""
    out: list[_Check] = []
    names = list(window)
    for ia, a in enumerate(names):
        for b in names[ia + 1 :]:
            gap = separation(window[a].corners(), window[b].corners())
            atom, message = f"no_overlap({a}, {b})", f"{a} and {b} overlap"
            out.append(_Check("collision", atom, (a, b), gap >= -tol, gap, message))
    return out


def _order_failures(spec: ScenarioSpec, sc: ConcreteScenario) -> list[MonitorFailure]:
    """Check that ``scene_of_slice`` runs through the scenes in order, none skipped."""
    order = sc.scene_of_slice
    if not order:
        return [MonitorFailure(kind="order", message="the scenario records no scene_of_slice")]
    index = {s.name: k for k, s in enumerate(spec.scenes)}
    unknown = [
        (i, f"unknown scene {name!r}; the spec has {', '.join(index)}")
        for i, name in enumerate(order)
        if name not in index
    ]
    problems = unknown or _sequence_problems(spec, order, index)
    return [
        MonitorFailure(
            kind="order", scene=order[i], slice=i, time=i * sc.slice_duration, message=message
        )
        for i, message in problems
    ]


def _sequence_problems(
    spec: ScenarioSpec, order: Sequence[str], index: Mapping[str, int]
) -> list[tuple[int, str]]:
    """(slice, message) where known scenes do not start first, end last, or keep their order."""
    last = len(spec.scenes) - 1
    out: list[tuple[int, str]] = []
    if index[order[0]] != 0:
        out.append((0, f"starts with {order[0]!r}, not the first scene {spec.scenes[0].name!r}"))
    if index[order[-1]] != last:
        out.append(
            (
                len(order) - 1,
                f"ends with {order[-1]!r}, not the last scene {spec.scenes[last].name!r}",
            )
        )
    for i in range(1, len(order)):
        step = index[order[i]] - index[order[i - 1]]
        if step not in (0, 1):
            out.append(
                (i, f"{order[i - 1]!r} is followed by {order[i]!r}: scenes must keep their order")
            )
    return out


def _constraint_margin(c: Linear, sc: ConcreteScenario, speed_tol: float) -> float:
    """Return the margin of a time constraint (``==``: minus the absolute error)."""
    value = c.constant
    for term in c.terms:
        time = sc.duration if term.time is None or math.isinf(term.time) else term.time
        if not 0.0 <= time <= sc.duration * (1 + 1e-12):
            return -math.inf
        k = min(math.floor(time / sc.slice_duration + 1e-9), sc.n_slices - 1)
        s = min(max((time - k * sc.slice_duration) / sc.slice_duration, 0.0), 1.0)
        traj = sc.actors[term.actor]
        state = sample_slice(
            traj.slices[k],
            traj.params,
            start=k * sc.slice_duration,
            duration=sc.slice_duration,
            s=np.concatenate([[s], np.linspace(0.0, 1.0, 101)]),
            static=traj.static,
            speed_tol=speed_tol,
        ).window(0, 1)
        value += term.coefficient * float(attribute(state, term.attribute)[0])
    return {">=": value, "<=": -value, "==": -abs(value)}[c.op]
