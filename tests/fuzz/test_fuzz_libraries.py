"""Mutated libraries: every consumer ends in success or a clean error, and writes only in ``-o``.

Each example mutates one JSON line of a shipped library (values made huge, NaN, infinite,
negative, of another type or 2000 levels deep; keys deleted or added; ids, abstract names and
actor names such as ``../../x``, absolute paths, NUL, 500 characters; roads with 10^9 lanes;
truncated lines, garbage bytes; ``fuzz_mutations``) and runs ``verify``, ``stats``, ``plot``
and ``export`` (both formats) in process: each must exit with one of its codes (2 naming the
file and line), print no traceback, stay within a time bound and write no file outside its
output folder.
"""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
from fuzz_mutations import (
    LIBRARY_CONSUMERS,
    fuzz_libraries,
    library_bases,
    mutate_scenario,
    outside,
    problem_of,
    run_cli,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

BASES = library_bases()
RUN_SECONDS = 20.0
""" Time bound of one consumer on a one- or two-line library [s] """


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("libraries")


@settings(
    max_examples=60,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    base=st.sampled_from(range(len(BASES))),
    rng=st.randoms(use_true_random=False),
    count=st.integers(1, 3),
    prefix=st.booleans(),
    plot=st.integers(0, 3),
)
def test_library_mutants_are_read_cleanly(
    folder: Path, base: int, rng: random.Random, count: int, prefix: bool, plot: int
) -> None:
    root = folder / f"case{len(list(folder.iterdir()))}"
    work = root / "work"
    work.mkdir(parents=True)
    line = mutate_scenario(BASES[base], rng, count, root)
    lib = work / "lib.jsonl"
    lib.write_bytes((json.dumps(BASES[0]).encode() + b"\n" if prefix else b"") + line)
    out, png = work / "out", work / "plot.png"
    for consumer in LIBRARY_CONSUMERS:
        if consumer == "plot" and plot:  # a plot costs half a second: one example in four
            continue
        argv = {
            "verify": ["verify", str(lib)],
            "stats": ["stats", str(lib)],
            "plot": ["plot", str(lib), "-o", str(png), "--index", str(int(prefix))],
            "export-openscenario": ["export", str(lib), "--to", "openscenario", "-o", str(out)],
            "export-commonroad": ["export", str(lib), "--to", "commonroad", "-o", str(out)],
        }[consumer]
        run = run_cli(argv, limit=60)
        allowed = (0, 1, 2) if consumer == "verify" else (0, 2)
        assert problem_of(run, allowed, str(lib), line=True) is None, (consumer, run.err, run.error)
        assert run.seconds < RUN_SECONDS, argv
        assert outside(root, {lib, out, png}) == [], argv


@pytest.mark.slow
def test_many_library_mutants(tmp_path: Path) -> None:
    tally = fuzz_libraries(400, tmp_path, seed=1)
    assert tally.failures == []
    assert tally.runs["verify"] == 400
