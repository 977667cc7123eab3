"""Solve an abstract scenario: iterative deepening, extraction, unsat cores that name scenes."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import SolverTimeout, SpecError, UnsatisfiableError
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.solve.extract import ModelValues, actor_trajectory, smoothness_record
from tscenv.solve.solver import check, unsat_core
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
    lies within ``key_margin`` of a label boundary, or the canonical check timed out """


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

    Every N is decided on the encoding without the canonical labels (``canonical=False``),
    which excludes no trajectory: its UNSAT answers are proofs, and its unsat cores hold only
    the scenario's own constraints. At the first SAT N the canonical labels and scene split
    are added on the same solver, so the scenario's labels are those ``tscenv verify``
    recomputes.

    Raises:
        UnsatisfiableError: No N in the range admits a scenario; ``core`` names the scene atoms
            and constraints of a minimised unsat core at the largest N.
        SolverTimeout: z3 gave up at some N (never reported as unsatisfiable), or was
            interrupted (``reason``), also while minimising the core.
    """
    config = config or SolverConfig()
    tried: list[int] = []
    start = time.perf_counter()
    enc: ScenarioEncoding | None = None
    for n in slice_range(spec, slices):
        tried.append(n)
        enc = ScenarioEncoding(spec, n, canonical=False)
        try:
            result = check(enc, config, core=False, refine=enc.add_canonical)
        except UnsatisfiableError:
            continue
        sc = concrete_from_model(enc, result.model, seed=config.seed)
        n_vars, n_asserts = enc.size()
        return SolveResult(
            sc,
            time.perf_counter() - start,
            tuple(tried),
            n_vars,
            n_asserts,
            canonical=result.refined,
        )
    assert enc is not None
    core = unsat_core(enc, config)  # at the largest N, still without the canonical labels
    if core.interrupted:
        raise SolverTimeout(
            f"{spec.name} is unsatisfiable with up to {tried[-1]} slices (proved); the core "
            "minimisation was interrupted",
            n_slices=tried[-1],
            reason=core.reason,
        )
    raise UnsatisfiableError(
        f"{spec.name} is unsatisfiable with up to {tried[-1]} slices "
        f"(tried N = {tried[0]}..{tried[-1]}); a minimal conflicting set: {core.describe()}",
        core=core.names,
        n_slices=tried[-1],
    )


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
