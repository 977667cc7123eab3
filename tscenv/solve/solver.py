"""Run z3 on an encoding: one check, a fixed seed and timeout, unsat cores by constraint group."""

from __future__ import annotations

import time
from dataclasses import dataclass

import z3

from tscenv.encoding.problem import Encoding
from tscenv.errors import SolverTimeout, UnsatisfiableError
from tscenv.spec.config import SolverConfig


@dataclass(frozen=True, slots=True)
class CheckResult:
    """A satisfying model and how long the check took."""

    model: z3.ModelRef
    """ The model (valid only while its encoding's context lives) """
    seconds: float
    """ Wall-clock time of the check [s] """


def make_solver(encoding: Encoding, config: SolverConfig) -> z3.Solver:
    """Return a solver over ``encoding.ctx`` with the seed and timeout of ``config``."""
    solver = z3.Solver(ctx=encoding.ctx)
    solver.set("random_seed", config.seed)
    solver.set("timeout", config.timeout_ms)
    return solver


def check(encoding: Encoding, config: SolverConfig, *, core: bool = True) -> CheckResult:
    """Check ``encoding`` and return a model.

    Raises:
        UnsatisfiableError: The constraints are contradictory; ``core`` names the groups of a
            minimised unsat core when ``core`` is true.
        SolverTimeout: z3 answered unknown (timeout or incompleteness); never read as unsat.
    """
    solver = make_solver(encoding, config)
    for constraint in encoding.assertions():
        solver.add(constraint)
    start = time.perf_counter()
    answer = solver.check()
    seconds = time.perf_counter() - start
    if answer == z3.sat:
        return CheckResult(model=solver.model(), seconds=seconds)
    if answer == z3.unknown:
        raise SolverTimeout(
            f"z3 gave up after {seconds:.1f} s ({solver.reason_unknown()}); this is not a proof "
            "of infeasibility: raise --timeout or simplify the scenario",
            n_slices=encoding.n_slices,
            reason=solver.reason_unknown(),
        )
    names = unsat_core(encoding, config) if core else []
    listed = ", ".join(names) if names else "(core not computed)"
    raise UnsatisfiableError(
        f"no concrete scenario exists with {encoding.n_slices} slices; conflicting: {listed}",
        core=names,
        n_slices=encoding.n_slices,
    )


def unsat_core(encoding: Encoding, config: SolverConfig) -> list[str]:
    """Return the names of a minimised set of constraint groups that is unsatisfiable."""
    solver = make_solver(encoding, config)
    solver.set("core.minimize", True)
    trackers = {}
    for name, constraints in encoding.groups.items():
        tracker = z3.Bool(f"group:{name}", encoding.ctx)
        trackers[str(tracker)] = name
        solver.add(z3.Implies(tracker, z3.And(constraints)))
    answer = solver.check(*[z3.Bool(t, encoding.ctx) for t in trackers])
    if answer != z3.unsat:
        return []
    return sorted(trackers[str(t)] for t in solver.unsat_core())
