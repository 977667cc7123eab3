"""Quick checks of an all-SMT run answer as plain checks, falling back when over budget."""

from __future__ import annotations

import itertools

import z3

from tscenv.solve.solver import QuickChecker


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
