"""Blends: classes from convex combinations of a cell's models (``tscenv.solve.blend``)."""

from __future__ import annotations

from typing import Any

import pytest
import z3

from tscenv.cli import main
from tscenv.data import bundled_scenario
from tscenv.errors import SpecError
from tscenv.scenario.behaviour import behaviour_digests
from tscenv.scenario.io import dumps_scenario, read_library
from tscenv.solve.blend import DENOMINATOR, Blends, PointValues, Unsupported
from tscenv.solve.cell import CompiledFormula
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.verify import accepts

SMALL_CLASSES = 11
""" The classes of the ``small`` spec (tests/solve/conftest.py) """

CONFIG = SolverConfig(seed=0, siblings=4, blends=12)


def _recording(e: Enumerator) -> list[tuple[list[bool], PointValues]]:
    """Record every blend ``e`` emits (its truth and values)."""
    seen: list[tuple[list[bool], PointValues]] = []
    original = e._blend_scenario

    def record(enc: Any, proj: Any, solver: Any, truth: list[bool], values: PointValues) -> Any:
        seen.append((truth, values))
        return original(enc, proj, solver, truth, values)

    e._blend_scenario = record  # type: ignore[method-assign]
    return seen


@pytest.fixture(scope="module")
def overtake_blends() -> tuple[Any, Enumerator, list[Any], list[tuple[list[bool], PointValues]]]:
    spec = load_scenario(bundled_scenario("overtake"))
    e = Enumerator(spec, config=CONFIG)
    seen = _recording(e)
    return spec, e, list(e.run(40)), seen


def test_blends_are_verified_new_motions_with_their_cells_scenes(overtake_blends: tuple) -> None:
    spec, e, scenarios, seen = overtake_blends
    assert len(scenarios) == 40
    assert e.stats.blends == len(seen) >= 10 and e.stats.rejected == 0
    assert len({sc.class_key for sc in scenarios}) == 40
    assert len(set(behaviour_digests(scenarios))) == 40  # the judge's behaviour, not the key
    for sc in scenarios:
        assert accepts(spec, sc)
    # A blend keeps its cell's scene timing: no more timings than the run's own models.
    timings = {sc.scene_of_slice for sc in scenarios}
    assert len(timings) <= 40 - e.stats.siblings - e.stats.blends


def test_every_blend_is_exactly_a_point_of_the_scenario_and_of_its_class(
    overtake_blends: tuple,
) -> None:
    _, e, _, seen = overtake_blends
    enc, proj = e._enc, e._proj
    assert enc is not None and proj is not None
    variables = CompiledFormula(enc.assertions()).variables
    for truth, values in seen[:4]:
        assert sum(w for _, w in values.parts) == DENOMINATOR and len(values.parts) >= 2
        check = z3.Solver(ctx=enc.ctx)
        check.add(*enc.assertions(), *proj.definitions)
        # Every real constant of the blended models at its exact blended value...
        reals = {
            d.name(): d()
            for part, _ in values.parts
            for d in part.model.decls()
            if d.arity() == 0 and d.range() == z3.RealSort(enc.ctx)
        }
        for x in reals.values():
            num, den = values.rational(x)
            check.add(x == z3.Q(num, den, enc.ctx))
        # ... the cell's Booleans, and the class literals the blend was given.
        check.add(*[v if values.bool_of(v) else z3.Not(v) for v in variables])
        check.add(*[lit if t else z3.Not(lit) for lit, t in zip(proj.literals, truth, strict=True)])
        assert check.check() == z3.sat


def test_blends_are_deterministic(overtake_blends: tuple) -> None:
    spec, _, scenarios, _ = overtake_blends
    again = list(Enumerator(spec, config=CONFIG).run(20))
    assert [dumps_scenario(sc) for sc in again] == [dumps_scenario(sc) for sc in scenarios[:20]]


def test_blends_keep_the_enumeration_complete(small: object) -> None:
    e = Enumerator(small, config=SolverConfig(seed=3, siblings=2, blends=5))  # type: ignore[arg-type]
    seen = _recording(e)
    scenarios = list(e.run(1000))
    assert e.stats.complete and e.stats.rejected == 0
    assert seen and e.stats.blends == len(seen)
    assert len({sc.class_key for sc in scenarios}) == len(scenarios) == SMALL_CLASSES


def test_a_definition_that_is_not_linear_turns_blends_off() -> None:
    ctx = z3.Context()
    x, y, b = z3.Real("x", ctx), z3.Real("y", ctx), z3.Bool("b", ctx)
    with pytest.raises(Unsupported, match="not linear"):
        Blends([b == (x * y >= 1)], [b], seed=0, quota=3)
    with pytest.raises(Unsupported, match="pseudo-Boolean"):
        Blends([z3.PbEq([(b, 1)], 1)], [b], seed=0, quota=3)


@pytest.mark.parametrize(
    ("siblings", "blends", "message"),
    [(0, 3, "need siblings"), (2, -1, "blends"), (2, 10_001, "blends"), (2, True, "blends")],
)
def test_bad_blend_counts_are_refused(siblings: int, blends: object, message: str) -> None:
    with pytest.raises(SpecError, match=message):
        SolverConfig(siblings=siblings, blends=blends)  # type: ignore[arg-type]


def test_sample_takes_blends(
    small_yaml: str, tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "small.yaml"  # type: ignore[operator]
    spec.write_text(small_yaml)
    out = tmp_path / "lib.jsonl"  # type: ignore[operator]
    args = ["sample", str(spec), "-n", "20", "--siblings", "2", "--blends", "5", "-o", str(out)]
    assert main([*args, "-q"]) == 0
    library = read_library(out)
    assert len({sc.class_key for sc in library}) == len(library) == SMALL_CLASSES
    assert "blends" in capsys.readouterr().out
    code = main(["sample", str(spec), "-n", "2", "--blends", "5", "-o", str(out), "-q"])
    assert code == 2
    assert "--siblings" in capsys.readouterr().err
    code = main([*args, "--recenter", "-q"])
    assert code == 2
    assert "--recenter" in capsys.readouterr().err


def test_siblings_are_refused_with_recentring(small: object) -> None:
    with pytest.raises(SpecError, match="recenter"):
        Enumerator(small, config=SolverConfig(siblings=2), recenter=True)  # type: ignore[arg-type]


def test_an_atoms_sign_at_a_blend_is_that_of_its_exact_slack() -> None:
    # Near 0, an atom's truth at a blend is decided by its slacks at the blended models: their
    # common sign where they agree, else the exact weighted sum. Every combination of negative,
    # zero and positive slacks, with tiny magnitudes, against the sum computed in full.
    from fractions import Fraction
    from itertools import product

    values = [Fraction(-3, 10**9), Fraction(-1, 7 * 10**12), Fraction(0), Fraction(1, 10**12)]
    values += [Fraction(2, 3 * 10**9)]
    import numpy as np

    from tscenv.solve.blend import _Vertex

    blends = object.__new__(Blends)
    checked = 0
    for slacks in product(values, repeat=3):
        # Each model's exact slack of atom 0 as if computed before (no model needed).
        blends._vertices = [_Vertex(None, [], np.zeros(0), {0: v}) for v in slacks]  # type: ignore[arg-type]
        for weights in ([1, 1, DENOMINATOR - 2], [500, 24, 500], [341, 341, 342]):
            exact = sum((s * w for s, w in zip(slacks, weights, strict=True)), Fraction(0))
            assert blends._blend_sign(0, [0, 1, 2], weights) == (exact > 0) - (exact < 0)
            checked += 1
    assert checked == 3 * len(values) ** 3
