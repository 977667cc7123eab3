"""Siblings: more classes from each model's convex cell (``tscenv.solve.cell``)."""

from __future__ import annotations

import pytest
import z3

from tscenv.cli import main
from tscenv.data import bundled_scenario
from tscenv.errors import SpecError
from tscenv.scenario.behaviour import behaviour_digests
from tscenv.scenario.io import read_library
from tscenv.solve.cell import CompiledFormula
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.extract import ModelValues
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.verify import accepts

SMALL_CLASSES = 11
""" The classes of the ``small`` spec (tests/solve/conftest.py) """


def _formula(ctx: z3.Context) -> list[z3.BoolRef]:
    x, y = z3.Real("x", ctx), z3.Real("y", ctx)
    b, c = z3.Bool("b", ctx), z3.Bool("c", ctx)
    return [
        z3.Or(x > 1, y < 0),
        z3.Implies(b, x + y <= 5),
        z3.If(c, x >= 0, y >= 0),
        b == (x >= 2),
        z3.PbEq([(b, 1), (c, 1)], 1),
        z3.Not(z3.And(x > 10, y > 10)),
        z3.Or(z3.And(y >= -3, z3.Not(c)), z3.Not(b)),
    ]


EXTRA = {
    "none": lambda x, y: [],
    "x low": lambda x, y: [x <= 1.5],
    "y high": lambda x, y: [y >= 4],
    "both": lambda x, y: [x >= 1.2, y <= -1],
    "b": lambda x, y: [x >= 2.5, x + y <= 3],
}
""" Constraints that steer the model into each branch of the formula """


@pytest.mark.parametrize("extra", EXTRA)
def test_the_cell_of_every_model_holds_there_and_implies_the_formula(extra: str) -> None:
    ctx = z3.Context()
    assertions = _formula(ctx)
    solver = z3.Solver(ctx=ctx)
    solver.add(*assertions)
    x, y = z3.Real("x", ctx), z3.Real("y", ctx)
    solver.add(*EXTRA[extra](x, y))
    assert solver.check() == z3.sat
    model = solver.model()
    compiled = CompiledFormula(assertions)
    cell = compiled.cell(model, ModelValues(model).bool_of)
    assert cell and all(z3.is_true(model.eval(a, model_completion=True)) for a in cell)
    assert {str(v) for v in compiled.variables} == {"b", "c"}
    # The cell, with the Booleans fixed, implies every assertion.
    fixed = [
        v if z3.is_true(model.eval(v, model_completion=True)) else z3.Not(v)
        for v in (
            z3.Bool("b", ctx),
            z3.Bool("c", ctx),
        )
    ]
    check = z3.Solver(ctx=ctx)
    check.add(*cell, *fixed, z3.Not(z3.And(assertions)))
    assert check.check() == z3.unsat


def test_siblings_keep_the_enumeration_complete(small: object) -> None:
    e = Enumerator(small, config=SolverConfig(seed=3, siblings=4))  # type: ignore[arg-type]
    scenarios = list(e.run(1000))
    assert e.stats.complete and e.stats.stopped_by == "complete"
    assert e.stats.siblings > 0
    assert len({sc.class_key for sc in scenarios}) == len(scenarios) == SMALL_CLASSES


@pytest.fixture(scope="module")
def overtake_siblings() -> tuple[object, list[object], Enumerator]:
    spec = load_scenario(bundled_scenario("overtake"))
    e = Enumerator(spec, config=SolverConfig(seed=0, siblings=3))
    return spec, list(e.run(16)), e


def test_siblings_are_verified_distinct_motions_of_their_models_scenes(
    overtake_siblings: tuple,
) -> None:
    spec, scenarios, e = overtake_siblings
    assert len(scenarios) == 16
    assert e.stats.siblings >= 8 and e.stats.rejected == 0
    assert len({sc.class_key for sc in scenarios}) == 16
    assert len(set(behaviour_digests(scenarios))) == 16  # the judge's behaviour, not the key
    for sc in scenarios:
        assert accepts(spec, sc)
    # A sibling has its model's scene timing (fixed in the cell): no more timings than models.
    timings = {sc.scene_of_slice for sc in scenarios}
    assert len(timings) <= len(scenarios) - e.stats.siblings


def test_siblings_are_deterministic(overtake_siblings: tuple) -> None:
    spec, scenarios, _ = overtake_siblings
    again = list(Enumerator(spec, config=SolverConfig(seed=0, siblings=3)).run(8))  # type: ignore[arg-type]
    assert [sc.class_key for sc in again] == [sc.class_key for sc in scenarios[:8]]
    assert [sc.actors["ego"].slices[3].points.tolist() for sc in again] == [
        sc.actors["ego"].slices[3].points.tolist() for sc in scenarios[:8]
    ]


@pytest.mark.parametrize("bad", [-1, True, 10_001, 2.0])
def test_a_bad_sibling_count_is_refused(bad: object) -> None:
    with pytest.raises(SpecError, match="siblings"):
        SolverConfig(siblings=bad)  # type: ignore[arg-type]


def test_sample_takes_siblings(
    small_yaml: str, tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "small.yaml"  # type: ignore[operator]
    spec.write_text(small_yaml)
    out = tmp_path / "lib.jsonl"  # type: ignore[operator]
    code = main(["sample", str(spec), "-n", "20", "--siblings", "5", "-o", str(out), "-q"])
    assert code == 0
    library = read_library(out)
    assert len({sc.class_key for sc in library}) == len(library) == SMALL_CLASSES
    assert "of them siblings" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_info:
        main(["sample", str(spec), "-n", "2", "--siblings", "-1", "-o", str(out)])
    assert exit_info.value.code == 2
    assert "--siblings: must be a non-negative integer" in capsys.readouterr().err
