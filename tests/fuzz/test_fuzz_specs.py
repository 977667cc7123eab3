"""Mutated scenario YAML: ``tscenv check`` (and ``solve``) end in success or a clean error.

Each example mutates a bundled scenario's text (numbers made huge, negative, NaN or 1e308, keys
deleted, duplicated or misspelt, types swapped, deep nesting, alias bombs, control characters,
non-UTF-8 bytes, large files, atoms with huge coefficients; ``fuzz_mutations``) and runs the CLI
in process: the run must exit 0 or 2, with 2 naming the file and the line, print no traceback
and stay within a time bound. Hypothesis draws the mutations (``st.randoms``), derandomised, so
every run tries the same inputs.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest
from fuzz_mutations import (
    SPEC_NAMES,
    _numbers,
    fuzz_specs,
    mutate_spec,
    problem_of,
    run_cli,
    spec_bases,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

BASES = spec_bases()
CHECK_SECONDS = 5.0
""" Time bound of one check [s] (a valid one takes about 10 ms) """

FUZZ: dict[str, Any] = dict(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("specs")


@settings(max_examples=200, **FUZZ)
@given(
    name=st.sampled_from(SPEC_NAMES),
    rng=st.randoms(use_true_random=False),
    count=st.integers(1, 3),
)
def test_spec_mutants_check_cleanly(
    folder: Path, name: str, rng: random.Random, count: int
) -> None:
    path = folder / "mutant.yaml"
    path.write_bytes(mutate_spec(BASES[name], rng, count))
    run = run_cli(["check", str(path)], limit=30)
    assert problem_of(run, (0, 2), str(path), line=True) is None, (run.err, run.error)
    assert run.seconds < CHECK_SECONDS, run.argv


@settings(max_examples=8, **FUZZ)
@given(name=st.sampled_from(SPEC_NAMES), rng=st.randoms(use_true_random=False))
def test_spec_mutants_that_check_also_solve_cleanly(
    folder: Path, name: str, rng: random.Random
) -> None:
    # Numbers alone are mutated, so that most mutants are valid and reach the solver.
    path = folder / "valid.yaml"
    path.write_text(_numbers(BASES[name], rng), encoding="utf-8")
    run = run_cli(["check", str(path)], limit=30)
    assert problem_of(run, (0, 2), str(path), line=True) is None, (run.err, run.error)
    if run.code != 0:
        return
    argv = ["solve", str(path), "-o", str(folder / "solved.json"), "--timeout", "1"]
    run = run_cli(argv, limit=120)
    assert problem_of(run, (0, 1, 2, 3), str(path), line=False) is None, (run.err, run.error)


@pytest.mark.slow
def test_many_spec_mutants(tmp_path: Path) -> None:
    tally = fuzz_specs(500, tmp_path, seed=1, solve_every=10)  # the issue-13 target: 500
    assert tally.failures == []
    assert tally.runs["check"] == 500
