"""Single-vehicle manoeuvres: reach a target box from a fixed initial state (no scenes needed)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from tscenv.encoding.atoms import body_in_box, final_speed, initial_state, reference_in_box
from tscenv.encoding.problem import Encoding
from tscenv.errors import SpecError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.extract import to_concrete
from tscenv.solve.solver import check
from tscenv.spec.config import EncodingConfig, SolverConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams

Box = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True, slots=True, kw_only=True)
class Manoeuvre:
    """One vehicle, a fixed start, and where it must be at the end (or throughout)."""

    name: str = "manoeuvre"
    """ Name written into the concrete scenario's ``abstract`` field """
    params: VehicleParams = field(default_factory=VehicleParams)
    """ The vehicle """
    intervals: tuple[HeadingInterval, ...]
    """ Heading-interval set """
    n_slices: int
    """ Number N of slices """
    slice_duration: float
    """ Slice length Delta [s] """
    start: tuple[float, float, float, float]
    """ Initial (x [m], y [m], heading [rad], speed [m/s]) """
    reverse_start: bool = False
    """ Whether the vehicle starts driving backwards """
    final_reference: Box | None = None
    """ Box ((xlo, xhi), (ylo, yhi)) the reference point lies in on the last slice """
    final_body: Box | None = None
    """ Box the whole body lies in on the last slice """
    corridor: Box | None = None
    """ Box the reference point never leaves """
    final_interval: int | None = None
    """ Index into ``intervals`` that must hold on the last slice """
    final_speed: float | None = None
    """ Speed at the end [m/s] """
    road: Mapping[str, Any] = field(default_factory=dict)
    """ Road object written into the concrete scenario (for plots and replay) """

    def __post_init__(self) -> None:
        if not self.intervals:
            raise SpecError("a manoeuvre needs at least one heading interval")
        if self.n_slices < 1:
            raise SpecError(f"n_slices must be >= 1, got {self.n_slices}")
        if not self.slice_duration > 0:
            raise SpecError(f"slice_duration must be positive, got {self.slice_duration}")
        if self.final_interval is not None and not 0 <= self.final_interval < len(self.intervals):
            raise SpecError(f"final_interval {self.final_interval} is not an interval index")
        if not all(math.isfinite(v) for v in self.start):
            raise SpecError(f"start must be finite, got {self.start}")


def encode_manoeuvre(m: Manoeuvre, config: EncodingConfig) -> Encoding:
    """Return the encoding of ``m``: Construction 2 plus the start, target and corridor atoms."""
    enc = Encoding(n_slices=m.n_slices, slice_duration=m.slice_duration, config=config)
    actor = enc.add_actor("ego", m.params, m.intervals)
    x, y, heading, speed = m.start
    enc.add(
        "initial",
        initial_state(actor, x=x, y=y, heading=heading, speed=speed, reverse=m.reverse_start),
    )
    last = m.n_slices - 1
    if m.final_reference is not None:
        enc.add(
            "target", reference_in_box(actor, last, x=m.final_reference[0], y=m.final_reference[1])
        )
    if m.final_body is not None:
        enc.add("target", body_in_box(actor, last, x=m.final_body[0], y=m.final_body[1]))
    if m.corridor is not None:
        for i in range(m.n_slices):
            enc.add("corridor", reference_in_box(actor, i, x=m.corridor[0], y=m.corridor[1]))
    if m.final_interval is not None:
        enc.add("final heading", [actor.slices[last].heading[m.final_interval]])
    if m.final_speed is not None:
        enc.add("final speed", final_speed(actor, m.final_speed))
    return enc


def solve_manoeuvre(
    m: Manoeuvre,
    *,
    encoding: EncodingConfig | None = None,
    solver: SolverConfig | None = None,
    core: bool = True,
) -> ConcreteScenario:
    """Solve ``m`` and return its concrete scenario.

    Args:
        m: The manoeuvre.
        encoding: Encoding options (degree, acceleration bound).
        solver: Solver options (seed, timeout).
        core: On UNSAT, compute a minimised unsat core (costly; off when only SAT matters).

    Raises:
        UnsatisfiableError: No trajectory exists; the core names the groups in conflict.
        SolverTimeout: z3 gave up.
    """
    solver = solver or SolverConfig()
    enc = encode_manoeuvre(m, encoding or EncodingConfig())
    result = check(enc, solver, core=core)
    return to_concrete(enc, result.model, abstract=m.name, seed=solver.seed, road=m.road)


def intervals_from_degrees(pairs: Sequence[tuple[float, float]]) -> tuple[HeadingInterval, ...]:
    """Return heading intervals from (lo, hi) pairs in degrees."""
    return tuple(HeadingInterval.from_degrees(lo, hi) for lo, hi in pairs)
