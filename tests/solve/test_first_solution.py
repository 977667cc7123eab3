"""A first solution: the check with the canonical labels first, proofs only without them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import z3

import tscenv.solve.scenario as solving
from tscenv.cli import main
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import UnsatisfiableError
from tscenv.solve.solver import CheckResult, OverBudget, check
from tscenv.spec.config import SolverConfig
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import accepts, verify_scenario


def test_a_check_past_its_budget_says_so(small: ScenarioSpec) -> None:
    enc = ScenarioEncoding(small, 5)
    with pytest.raises(OverBudget) as info:
        check(enc, SolverConfig(seed=0), core=False, budget=1)
    assert info.value.reason == "budget" and info.value.n_slices == 5
    assert check(enc, SolverConfig(seed=0), core=False).model is not None


def test_the_labelled_check_gives_a_canonical_scenario(small: ScenarioSpec) -> None:
    result = solving.solve_scenario(small, SolverConfig(seed=0))
    assert result.canonical and result.tried == (5,)
    assert accepts(small, result.scenario)


def test_a_labelled_check_past_its_budget_is_decided_and_labelled_without(
    small: ScenarioSpec, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(solving, "LABELLED_BUDGET", 1)
    result = solving.solve_scenario(small, SolverConfig(seed=0))
    assert result.canonical  # the model of the encoding without labels, refined
    assert accepts(small, result.scenario)


def test_unsat_with_the_labels_is_no_proof(
    small: ScenarioSpec, monkeypatch: pytest.MonkeyPatch
) -> None:
    # As if every trajectory lay within key_margin of a label boundary: the labelled encoding
    # is UNSAT, the scenario is not, and the encoding without the labels must say so.
    calls: list[bool] = []

    def labelled_unsat(enc: Any, config: SolverConfig, **kwargs: Any) -> CheckResult:
        calls.append(enc.canonical)
        if enc.canonical:
            raise UnsatisfiableError("labelled: no scenario", n_slices=enc.n_slices)
        return check(enc, config, **kwargs)

    monkeypatch.setattr(solving, "check", labelled_unsat)
    result = solving.solve_scenario(small, SolverConfig(seed=0))
    assert calls == [True, False]
    assert not result.canonical  # its labels are the solver's, not the canonical ones
    assert verify_scenario(result.scenario).ok  # drivable, whatever its labels


def test_the_size_counts_every_variable_once(small: ScenarioSpec) -> None:
    enc = ScenarioEncoding(small, 5)
    names: set[str] = set()
    stack: list[z3.ExprRef] = list(enc.assertions())
    while stack:
        e = stack.pop()
        if z3.is_const(e) and e.decl().kind() == z3.Z3_OP_UNINTERPRETED:
            names.add(e.decl().name())
        stack.extend(e.children())
    assert enc.size() == (len(names), len(enc.assertions()))
    assert len(names) > 50


def test_solve_says_when_its_labels_are_not_the_canonical_ones(
    small_yaml: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def labelled_unsat(enc: Any, config: SolverConfig, **kwargs: Any) -> CheckResult:
        if enc.canonical:
            raise UnsatisfiableError("labelled: no scenario", n_slices=enc.n_slices)
        return check(enc, config, **kwargs)

    spec = tmp_path / "small.yaml"
    spec.write_text(small_yaml, encoding="utf-8")
    out = tmp_path / "small.json"
    assert main(["solve", str(spec), "-o", str(out)]) == 0
    assert "labels:" not in capsys.readouterr().out
    monkeypatch.setattr(solving, "check", labelled_unsat)
    assert main(["solve", str(spec), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "labels: the solver's, not the canonical ones" in printed and "verifier: PASS" in printed
