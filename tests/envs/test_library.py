"""Default libraries: shipped with their digests, reproducible, verified, enumerated on demand."""

from __future__ import annotations

import gzip
import json
import multiprocessing
import shutil
from pathlib import Path
from typing import Any

import pytest

from tscenv.data import bundled_names
from tscenv.envs import build as build_module
from tscenv.envs import library
from tscenv.envs.library import default_library, manifest, shipped_size
from tscenv.errors import FormatError
from tscenv.scenario.io import read_library


def test_every_bundled_scenario_ships_a_library_with_its_digest() -> None:
    entries = manifest()
    assert set(entries) == set(bundled_names())
    for name in bundled_names():
        lib = default_library(name)
        assert len(lib) == shipped_size(name) >= 20
        assert [sc.index for sc in lib] == list(range(len(lib)))
        keys = [sc.class_key for sc in lib]
        assert all(keys) and len(set(keys)) == len(keys), name
        assert entries[name]["seed"] == 0
        assert default_library(name, 5) == lib[:5]  # a prefix, from the same file


def test_a_tampered_shipped_library_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "libraries"
    shutil.copytree(library.shipped_path("parking").parent, folder)
    path = folder / "parking.jsonl.gz"
    text = gzip.decompress(path.read_bytes()).decode()
    first = json.loads(text.splitlines()[0])
    first["actors"]["ego"]["params"]["width"] = 0.01  # a body that fits anywhere
    lines = [json.dumps(first), *text.splitlines()[1:]]
    path.write_bytes(gzip.compress(("\n".join(lines) + "\n").encode(), mtime=0))
    monkeypatch.setattr(library, "shipped_path", lambda name: folder / f"{name}.jsonl.gz")
    with pytest.raises(FormatError, match="SHA-256 does not match"):
        default_library("parking", 3)


def test_a_tampered_cached_library_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("TSCENV_CACHE", str(tmp_path))
    lib = default_library("parking", 2, seed=7)  # not shipped: enumerated, cached
    assert len(lib) == 2 and lib[0].seed == 7
    (path,) = tmp_path.glob("parking-n2-s7-*.jsonl")
    assert read_library(path) == lib
    assert default_library("parking", 2, seed=7) == lib  # from the cache
    path.write_text(path.read_text().replace('"width": 1.8', '"width": 0.01', 1))
    with pytest.raises(FormatError, match="SHA-256"):
        default_library("parking", 2, seed=7)


def test_shipped_libraries_are_reproducible_and_verified() -> None:
    # A new enumeration gives the shipped files' first scenarios byte for byte, and every
    # shipped scenario passes the independent verifier and the scene monitor.
    assert build_module.check(["parking", "overtake"], 3) == []


@pytest.mark.slow
def test_every_shipped_library_is_reproducible_and_verified() -> None:
    assert build_module.check(list(bundled_names()), 10) == []


def _enumerate_in_child(queue: Any) -> None:
    try:
        queue.put(len(default_library("parking", 2, 3)))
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
    assert len(list(tmp_path.glob("parking-n2-s3-*.jsonl"))) == 1


def test_shipped_libraries_carry_their_behaviour_digests_and_a_tampered_file_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lib = library.shipped_library("parking")
    assert lib.behaviour_digests == tuple(build_module.behaviour_digests("parking", list(lib)))
    folder = tmp_path / "libraries"
    shutil.copytree(library.shipped_path("parking").parent, folder)
    path = folder / "parking.behaviours.txt"
    digests = path.read_text().split()
    path.write_text("\n".join([digests[1], digests[0], *digests[2:]]) + "\n")  # a swap
    monkeypatch.setattr(library, "shipped_path", lambda name: folder / f"{name}.jsonl.gz")
    with pytest.raises(FormatError, match="SHA-256 does not match"):
        library.shipped_library("parking")


def test_the_shipped_library_is_parsed_on_demand(monkeypatch: pytest.MonkeyPatch) -> None:
    from tscenv.scenario import library as lazy

    parsed: list[str] = []
    real = lazy.loads_scenario

    def counting(line: str, *, source: str) -> Any:
        parsed.append(source)
        return real(line, source=source)

    monkeypatch.setattr(lazy, "loads_scenario", counting)
    lib = default_library("overtake")
    assert len(lib) == shipped_size("overtake") and parsed == []
    assert lib[7].index == 7 and lib[7] is lib[7]
    assert lib[5:9][2] is lib[7]  # a slice shares what was parsed
    assert len(parsed) == 1 and parsed[0].endswith("overtake.jsonl.gz:8")
