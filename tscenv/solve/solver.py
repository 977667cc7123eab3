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


QUICK_CHECK_RLIMIT = 100_000
""" Work budget of a quick check [z3 resource units, ``rlimit``]: about 5 times what a check of
an overtaking enumeration (N = 20) takes after its first few (median 21 000), a few tenths of
a second at most """

_PROPAGATION = "smt.arith.propagation_mode"
""" z3's bound propagation in the arithmetic theory: 0 none, 1 (z3's default) on every row """


class QuickChecker:
    """The checks of an all-SMT run: quick ones, falling back to full ones when they run long.

    After each small change (one blocking clause) the simplex finds a feasible point fast, and
    deriving implied bounds on every pivoted row costs several times what it saves (overtaking,
    N = 20: a check takes about a third of the time, building the model less). A hard check
    (the crossing scenarios have checks of seconds) needs bound propagation, though. So every
    check runs first without it and with the work budget :data:`QUICK_CHECK_RLIMIT`; one that
    exhausts the budget is run again with z3's default propagation and no budget. Both are
    complete, so the answers are those of plain checks. The budget counts z3's deterministic
    resource units, not time: the same seed gives the same sequence of models.

    Args:
        solver: The solver (its first check, before this, runs with z3's defaults).
        budget: Work budget of a quick check [z3 resource units]; :data:`QUICK_CHECK_RLIMIT`
            if None.
    """

    def __init__(self, solver: z3.Solver, budget: int | None = None) -> None:
        self.solver = solver
        self.budget = QUICK_CHECK_RLIMIT if budget is None else budget
        self.fallbacks = 0
        """ Checks that exhausted the budget and were run again in full """
        self._quick(True)

    def _quick(self, on: bool) -> None:
        self.solver.set(_PROPAGATION, 0 if on else 1)
        self.solver.set("rlimit", self.budget if on else 0)  # 0: no limit

    def check(self, *assumptions: z3.BoolRef) -> z3.CheckSatResult:
        """Check the assertions under ``assumptions`` (unknown: a timeout, or incompleteness)."""
        before = rlimit_count(self.solver)
        answer = self.solver.check(*assumptions)
        if answer != z3.unknown or rlimit_count(self.solver) - before < self.budget:
            return answer
        self.fallbacks += 1
        self._quick(False)
        try:
            return self.solver.check(*assumptions)
        finally:
            self._quick(True)


def rlimit_count(solver: z3.Solver) -> int:
    """z3's resource units spent so far in ``solver``'s context.

    A budget (``rlimit``) counts from a check's start: compare the counts before and after it.
    """
    try:
        return int(solver.statistics().get_key_value("rlimit count"))
    except z3.Z3Exception:  # no such statistic: every unknown is a timeout
        return 0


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
        if not constraints:  # an empty group cannot conflict (and z3.And([]) has no context)
            continue
        tracker = z3.Bool(f"group:{name}", encoding.ctx)
        trackers[str(tracker)] = name
        solver.add(z3.Implies(tracker, z3.And(constraints)))
    answer = solver.check(*[z3.Bool(t, encoding.ctx) for t in trackers])
    if answer != z3.unsat:
        return []
    return sorted(trackers[str(t)] for t in solver.unsat_core())
