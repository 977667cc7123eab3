"""Quick checks of an all-SMT run answer as plain checks, falling back when over budget."""

from __future__ import annotations

import itertools
import time

import z3

from tscenv.errors import is_interrupt
from tscenv.solve.solver import QuickChecker, give_up_reason
from tscenv.spec.config import SolverConfig


def test_quick_checks_over_budget_fall_back_to_full_ones() -> None:
    ctx = z3.Context()
    xs = z3.Reals(" ".join(f"x{i}" for i in range(8)), ctx)
    s = z3.Solver(ctx=ctx)
    s.set("timeout", 10_000)
    s.add(*(a + 2 * b >= i for i, (a, b) in enumerate(itertools.pairwise(xs))))
    s.add(z3.Sum(xs) <= 100)
    checker = QuickChecker(s, budget=1)
    assert checker.check() == z3.sat and checker.fallbacks == 1
    s.add(z3.Sum(xs) >= 101)
    assert checker.check() == z3.unsat and checker.fallbacks == 2
    roomy = QuickChecker(z3.Solver(ctx=ctx), budget=10**9)
    roomy.solver.add(xs[0] > 0)
    assert roomy.check() == z3.sat and roomy.fallbacks == 0


def _pigeons(timeout: float) -> tuple[z3.Solver, SolverConfig]:
    """An incremental solver on a pigeonhole problem far too hard for ``timeout`` seconds."""
    ctx = z3.Context()
    xs = [z3.Int(f"x{i}", ctx) for i in range(40)]
    solver = z3.Solver(ctx=ctx)
    solver.add(*(z3.And(x >= 0, x < 39) for x in xs), z3.Distinct(*xs))
    config = SolverConfig(timeout=timeout)
    solver.set("timeout", config.timeout_ms)
    solver.push()  # incremental: z3 then says "canceled" for a timeout as for Ctrl-C
    return solver, config


def test_a_check_that_ran_out_of_time_reads_timeout_not_interrupted() -> None:
    solver, config = _pigeons(0.2)
    start = time.perf_counter()
    assert solver.check() == z3.unknown
    assert solver.reason_unknown() == "canceled"  # what z3 says, ambiguous
    reason = give_up_reason(solver, time.perf_counter() - start, config)
    assert reason == "timeout" and not is_interrupt(reason)
    # The same answer long before the timeout can only have been a Ctrl-C.
    assert is_interrupt(give_up_reason(solver, 0.05, config))
