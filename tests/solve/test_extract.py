"""Bulk model reading (ModelValues) gives exactly what model.eval with model completion gives."""

from __future__ import annotations

from fractions import Fraction

import z3

from tscenv.data import bundled_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.extract import ModelValues, TermIndex
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario


def _eval_fraction(model: z3.ModelRef, term: z3.ExprRef) -> Fraction:
    value = model.eval(term, model_completion=True)
    return Fraction(value.numerator_as_long(), value.denominator_as_long())


def test_values_match_model_eval_on_enumerated_models() -> None:
    spec = load_scenario(bundled_scenario("overtake"))
    e = Enumerator(spec, config=SolverConfig(seed=0, timeout=60.0, quick_checks=True))
    enc, proj, solver = e._open()
    checker = e._checker
    assert checker is not None
    index = TermIndex()
    reals = [t for a in enc.actors.values() for sv in a.slices for t in (*sv.x, *sv.y, *sv.box)]
    bools = [
        *proj.literals,
        *(b for row in enc.active for b in row),
        *(t for a in enc.actors.values() for sv in a.slices for t in (*sv.heading, sv.reverse)),
    ]
    for i in range(3):
        if i:
            assert checker.check() == z3.sat
        model = solver.model()
        values = ModelValues(model, index)
        for t in reals:
            exact = _eval_fraction(model, t)
            assert values.fraction(t) == exact
            assert values.float_of(t) == float(exact.numerator / exact.denominator)
        truth = values.bools_of(bools)
        assert truth == [z3.is_true(model.eval(b, model_completion=True)) for b in bools]
        assert values.bools_of(proj.literals) == proj.truth(model)
        solver.add(proj.blocking(values.bools_of(proj.literals)))


def test_uninterpreted_and_compound_terms_follow_model_completion() -> None:
    ctx = z3.Context()
    x, y, z = z3.Reals("x y z", ctx)
    b, c = z3.Bools("b c", ctx)
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", 10_000)
    solver.add(x == z3.Q(-7, 3, ctx), b, z3.Or(c, z3.Not(c)))
    assert solver.check() == z3.sat
    values = ModelValues(solver.model())
    assert values.rational(x) == (-7, 3)
    assert values.fraction(y) == 0  # not in the model: completion gives 0
    assert values.fraction(x + 1) == Fraction(-4, 3)  # not a constant: evaluated
    assert values.fraction(z3.RealVal(5, ctx)) == 5
    assert values.bool_of(b) and not values.bool_of(z3.Not(b))
    assert values.bool_of(z3.Not(z3.Bool("d", ctx)))  # d unconstrained: false
    assert values.bool_of(z3.And(b, z3.BoolVal(True, ctx)))
    assert values.float_of(z) == 0.0
