"""Solve an abstract scenario: iterative deepening, extraction, unsat cores that name scenes."""

from __future__ import annotations

import math
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import SolverTimeout, SpecError, UnsatisfiableError
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.solve.extract import ModelValues, actor_trajectory, smoothness_record
from tscenv.solve.solver import OverBudget, check, unsat_core
from tscenv.spec.config import SolverConfig
from tscenv.spec.scenario import ScenarioSpec

if TYPE_CHECKING:
    import z3


@dataclass(frozen=True, slots=True)
class SolveResult:
    """A concrete scenario and what it took to find it."""

    scenario: ConcreteScenario
    seconds: float
    """ Total wall-clock time over every N tried [s] """
    tried: tuple[int, ...]
    """ Every N tried, in order (the last one is SAT) """
    variables: int
    """ Variables of the SAT encoding """
    assertions: int
    """ Top-level assertions of the SAT encoding """
    canonical: bool = True
    """ The heading labels and the scene split are the canonical ones (a function of the
    motion, as ``tscenv verify`` recomputes them); false only when every scenario at this N
    lies within ``key_margin`` of a label boundary, or the labelled check ran past its budget
    and the refining one timed out """


LABELLED_BUDGET = 5_000_000
""" Work budget of the first check at each N, the one with the canonical labels in [z3 resource
units]: 1.4 to 3.7 M for the bundled turns over 12 seeds; past it the N is decided without them """


def _decide(
    spec: ScenarioSpec, n: int, config: SolverConfig
) -> tuple[ScenarioEncoding, z3.ModelRef, bool] | None:
    """A model at ``n`` slices and whether its labels are canonical; None: proved UNSAT.

    One check with the labels in is the quickest way to a labelled model. Checking without
    them first and adding them to that solver took twice the work (median z3 resource units
    over seeds 0-7: left turn 2.98 M against 1.47 M, right turn 2.04 M against 1.37 M,
    overtaking 2.23 M against 1.84 M, parking 0.82 M against 0.76 M). That check has a work
    budget (:data:`LABELLED_BUDGET`; none with bystanders, whose first check always had the
    labels in); past it, or on UNSAT, the encoding without the labels decides, and its model
    is labelled afterwards if it can be (``check``'s ``refine``).
    """
    enc = ScenarioEncoding(spec, n)
    budget = 0 if enc.bystanders else LABELLED_BUDGET
    refine = False
    try:
        return enc, check(enc, config, core=False, budget=budget).model, True
    except OverBudget:
        refine = True
    except UnsatisfiableError:
        pass  # no proof: the labels exclude the trajectories within key_margin of a boundary
    plain = ScenarioEncoding(spec, n, canonical=False)
    try:
        result = check(plain, config, core=False, refine=plain.add_canonical if refine else None)
    except UnsatisfiableError:
        return None
    return plain, result.model, refine and result.refined


def slice_range(spec: ScenarioSpec, slices: int | None = None) -> range:
    """Return the N to try: ``slices`` alone, or from max(min, #scenes) to max."""
    n_scenes = len(spec.scenes)
    if slices is not None:
        if slices < n_scenes:
            raise SpecError(
                f"--slices {slices} is fewer than the {n_scenes} scenes; every scene needs a slice"
            )
        return range(slices, slices + 1)
    lo = max(spec.time.min_slices, n_scenes)
    if lo > spec.time.max_slices:
        raise SpecError(
            f"allows at most {spec.time.max_slices} slices, fewer than the {n_scenes} scenes",
            file=spec.source,
            key="time.slices",
        )
    return range(lo, spec.time.max_slices + 1)


def solve_scenario(
    spec: ScenarioSpec, config: SolverConfig | None = None, *, slices: int | None = None
) -> SolveResult:
    """Find one concrete scenario of ``spec``, adding slices until SAT.

    Each N is checked first with the canonical labels and scene split in, so that the
    scenario's labels are those ``tscenv verify`` recomputes (:func:`_decide`). The labels
    exclude the trajectories within ``key_margin`` of a label boundary, so their UNSAT answer
    proves nothing: N is then decided on the encoding without them (``canonical=False``), which
    excludes no trajectory; its UNSAT answers are proofs, and its unsat cores hold only the
    scenario's own constraints.

    Raises:
        UnsatisfiableError: No N in the range admits a scenario; ``core`` names the scene atoms
            and constraints of a minimised unsat core at the largest N.
        SolverTimeout: z3 gave up at some N (never reported as unsatisfiable), or was
            interrupted (``reason``), also while minimising the core.
    """
    config = config or SolverConfig()
    tried: list[int] = []
    start = time.perf_counter()
    for n in slice_range(spec, slices):
        tried.append(n)
        decided = _decide(spec, n, config)
        if decided is None:
            continue
        enc, model, canonical = decided
        sc = concrete_from_model(enc, model, seed=config.seed)
        n_vars, n_asserts = enc.size()
        return SolveResult(
            sc, time.perf_counter() - start, tuple(tried), n_vars, n_asserts, canonical=canonical
        )
    # At the largest N, on an encoding without the canonical labels.
    core = unsat_core(ScenarioEncoding(spec, tried[-1], canonical=False), config)
    if core.interrupted:
        raise SolverTimeout(
            f"{spec.name} is unsatisfiable with up to {tried[-1]} slices (proved); the core "
            "minimisation was interrupted",
            n_slices=tried[-1],
            reason=core.reason,
        )
    raise UnsatisfiableError(
        f"{spec.name} is unsatisfiable with up to {tried[-1]} slices "
        f"(tried N = {tried[0]}..{tried[-1]}); a minimal conflicting set: {core.describe()}"
        + _turn_speed_hint(spec, core.names),
        core=core.names,
        n_slices=tried[-1],
    )


def turn_speed_floor(spec: ScenarioSpec, actor: str, lo: float, hi: float) -> float:
    """The least speed [m/s] of ``actor`` on a slice in the curved interval [lo, hi] [rad].

    Phi_valid keeps the curvature within tan(delta_max) / L by a least along-axis velocity
    control point ``2 (n - 1) L tan(eta) / tan(delta_max)`` per slice (eta = (hi - lo) / 2,
    DESIGN.md): divided by the slice duration, a speed that grows with the degree n.
    """
    p = spec.actor(actor).params
    eta = (hi - lo) / 2
    n = spec.encoding.degree
    return (
        2 * (n - 1) * p.wheelbase * math.tan(eta) / math.tan(p.max_steering)
    ) / spec.time.slice_duration


_SPEED_ATOM = re.compile(r"speed\(\s*(\w+)\s*,\s*([^,()]+),\s*([^,()]+)\)")


def _speed_caps(core: Sequence[str], actor: str) -> list[float]:
    """The upper bounds of the ``speed(actor, lo, hi)`` atoms named in ``core``."""
    caps = []
    for name in core:
        for found in _SPEED_ATOM.finditer(name):
            if found.group(1) == actor:
                try:
                    caps.append(float(found.group(3)))
                except ValueError:
                    continue  # a bound given as a quantity: not a number to compare
    return caps


def _turn_speed_hint(spec: ScenarioSpec, core: Sequence[str]) -> str:
    """Name the speed floor of curved slices when it may be what conflicts.

    That is: the core holds an actor's dynamics and no speed bound of that actor in the core
    lies above every floor of its curved intervals.
    """
    actors = [name.split(":", 1)[1] for name in core if name.startswith("dynamics:")]
    parts = [part for actor in actors if (part := _floors_in_conflict(spec, core, actor))]
    if not parts:
        return ""
    return (
        f". Note: a curved slice has a speed floor that grows with the degree "
        f"(degree {spec.encoding.degree}, slices of {spec.time.slice_duration:g} s): "
        + "; ".join(parts)
        + "; a lower degree, longer slices or narrower intervals lower it"
    )


def _floors_in_conflict(spec: ScenarioSpec, core: Sequence[str], actor: str) -> str:
    """``actor``'s curved-slice speed floors, listed, if no speed bound of the core clears them."""
    try:
        curved = [iv for iv in spec.actor(actor).intervals if iv.hi > iv.lo]
    except KeyError:
        return ""
    floors = [turn_speed_floor(spec, actor, iv.lo, iv.hi) for iv in curved]
    caps = _speed_caps(core, actor)
    if not floors or (caps and min(caps) >= max(floors)):
        return ""  # the core's speed bounds all leave room above every floor
    listed = ", ".join(
        f"{floor:.3g} m/s in [{math.degrees(iv.lo):g}, {math.degrees(iv.hi):g}] deg"
        for floor, iv in zip(floors, curved, strict=True)
    )
    return f"{actor}: {listed}"


def concrete_from_model(
    enc: ScenarioEncoding,
    model: z3.ModelRef,
    *,
    seed: int = 0,
    index: int = 0,
    class_key: str = "",
    features: Mapping[str, Any] | None = None,
    values: ModelValues | None = None,
) -> ConcreteScenario:
    """Read the concrete scenario of ``model`` (moving actors, parked obstacles, scenes).

    ``values`` (of ``model``) reuses resolved terms and values read already.
    """
    spec = enc.spec
    read = values if values is not None else ModelValues(model)
    actors: dict[str, ActorTrajectory] = {}
    for a in spec.actors:
        if a.static is None:
            actors[a.name] = actor_trajectory(enc.actors[a.name], read.model, read)
            continue
        pose = a.static
        points = np.tile([pose.x, pose.y], (spec.encoding.degree + 1, 1))
        heading = math.degrees(pose.heading)
        curve = SliceCurve(points=points, reverse=False, heading_interval_deg=(heading, heading))
        actors[a.name] = ActorTrajectory(
            params=a.params, slices=(curve,) * enc.n_slices, static=True
        )
    return ConcreteScenario(
        id=f"{spec.name}-{index:07d}",
        abstract=spec.name,
        seed=seed,
        index=index,
        degree=spec.encoding.degree,
        slice_duration=spec.time.slice_duration,
        n_slices=enc.n_slices,
        scene_of_slice=tuple(
            spec.scenes[row.index(True)].name for row in map(read.bools_of, enc.active)
        ),
        class_key=class_key,
        features=dict(features or {}),
        actors=actors,
        road=spec.road.to_json_dict(),
        extra=smoothness_record(spec.encoding),
    )
