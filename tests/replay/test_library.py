"""Default libraries: enumerated, distinct, cached under a versioned name, usable anywhere."""

from __future__ import annotations

import multiprocessing
from pathlib import Path
from typing import Any

import pytest

from tscenv.replay.library import LIBRARY_VERSION, cache_path, default_library
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library


def test_default_library_is_distinct_and_cached(
    libraries: dict[str, list[ConcreteScenario]],
) -> None:
    for name, lib in libraries.items():
        assert [sc.index for sc in lib] == list(range(len(lib)))
        keys = [sc.class_key for sc in lib]
        assert all(keys) and len(set(keys)) == len(keys), name
        path = cache_path(name, len(lib), 0)
        assert f"-l{LIBRARY_VERSION}-" in path.name
        assert read_library(path) == lib


def _enumerate_in_child(queue: Any) -> None:
    try:
        queue.put(len(default_library("parking", 2, 0)))
    except BaseException as exc:  # reported to the parent
        queue.put(repr(exc))


def test_cold_cache_in_a_daemonic_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Vector-env workers are daemonic processes, which may not start processes of their own.
    monkeypatch.setenv("TSCENV_CACHE", str(tmp_path))
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
    queue = ctx.Queue()
    child = ctx.Process(target=_enumerate_in_child, args=(queue,), daemon=True)
    child.start()
    try:
        assert queue.get(timeout=120) == 2
    finally:
        child.join(timeout=10)
    assert len(list(tmp_path.glob("parking-n2-*.jsonl"))) == 1
