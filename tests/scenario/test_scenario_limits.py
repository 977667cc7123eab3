"""Reading a library refuses hostile or absurd scenarios: a FormatError naming line and field."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tscenv.errors import FormatError
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.scenario.io import (
    atomic_path,
    dumps_scenario,
    iter_library,
    loads_scenario,
    read_library,
    read_scenario,
)
from tscenv.spec import limits
from tscenv.spec.vehicle import VehicleParams


def _scenario() -> dict[str, Any]:
    actors = {}
    for name, y in (("ego", -1.5), ("other", 1.5)):
        slices = tuple(
            SliceCurve(points=np.array([[40.0 * i + 20.0 * k, y] for k in range(3)]))
            for i in range(2)
        )
        actors[name] = ActorTrajectory(params=VehicleParams(), slices=slices)
    sc = ConcreteScenario(
        id="overtake-0000017",
        abstract="overtake",
        degree=2,
        slice_duration=2.0,
        n_slices=2,
        actors=actors,
        road={"type": "straight", "lanes": 2, "lane_width": 3.0, "length": 200.0},
    )
    data: dict[str, Any] = json.loads(dumps_scenario(sc))
    return data


def _set(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    data = copy.deepcopy(data)
    keys: list[Any] = [int(k) if k.isdigit() else k for k in path.split("/")]
    target: Any = data
    for key in keys[:-1]:
        target = target[key]
    target[keys[-1]] = value
    return data


def _library(tmp_path: Path, *lines: str) -> Path:
    path = tmp_path / "lib.jsonl"
    path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    return path


GOOD = json.dumps(_scenario())


@pytest.mark.parametrize(
    ("path", "value", "field", "message"),
    [
        ("id", "../../x", "id", "not a safe name"),
        ("id", "/tmp/abs", "id", "not a safe name"),
        ("id", "a\x00b", "id", "not a safe name"),
        ("id", "..", "id", "not a safe name"),
        ("id", "x" * 200, "id", "MAX_ID_LENGTH"),
        ("id", "", "id", "non-empty"),
        ("abstract", "../overtake", "abstract", "not a safe name"),
        (
            "actors/ego/slices/0/points/0/0",
            1e308,
            "actors.ego.slices[0].points[0]",
            "MAX_MAGNITUDE",
        ),
        ("actors/ego/slices/0/points/1/1", -2e9, "actors.ego.slices[0].points[1]", "MAX_MAGNITUDE"),
        ("actors/ego/slices/0/points/1/1", 10**400, "actors.ego.slices[0].points[1]", "finite"),
        ("actors/ego/params/width", 1e300, "actors.ego.params.width", "MAX_VEHICLE_DIMENSION"),
        ("actors/ego/params/width", "wide", "actors.ego.params.width", "must be a number"),
        ("road/lanes", 10**9, "road", "MAX_LANES"),
        ("road/lanes", 1e308, "road", "MAX_LANES"),
        ("road/length", 1e308, "road", "MAX_MAGNITUDE"),
        ("road/lane_width", "3", "road", "must be a number"),
        ("road/regions", {"0": 5}, "road.regions.0", "must be an array"),
        ("road/regions", {"0": [0, 1, "text", 2]}, "road.regions.0", "must be a number"),
        ("slice_duration", 1e9, "slice_duration", "MAX_DURATION"),
        ("degree", 10**6, "degree", "MAX_DEGREE"),
        ("n_slices", 10**6, "n_slices", "MAX_SLICES"),
    ],
)
def test_bad_values_name_the_line_and_field(
    tmp_path: Path, path: str, value: Any, field: str, message: str
) -> None:
    bad = json.dumps(_set(_scenario(), path, value))
    lib = _library(tmp_path, GOOD, bad)
    with pytest.raises(FormatError) as info:
        read_library(lib)
    text = str(info.value)
    assert f"lib.jsonl:2: field '{field}'" in text, text
    assert message in text, text


@pytest.mark.parametrize("name", ["../e", "a b", "", "1ego", "é", "x" * 100, "ego\x00"])
def test_actor_names_must_be_identifiers(tmp_path: Path, name: str) -> None:
    data = _scenario()
    data["actors"][name] = data["actors"].pop("other")
    with pytest.raises(FormatError, match=r"lib\.jsonl:1: field 'actors\."):
        read_library(_library(tmp_path, json.dumps(data)))


def test_too_many_actors(tmp_path: Path) -> None:
    data = _scenario()
    for k in range(limits.MAX_ACTORS):
        data["actors"][f"a{k}"] = data["actors"]["other"]
    with pytest.raises(FormatError, match="MAX_ACTORS"):
        read_library(_library(tmp_path, json.dumps(data)))


@pytest.mark.parametrize("depth", [100, 2000, 100_000])
def test_deep_nesting_is_a_format_error(tmp_path: Path, depth: int) -> None:
    deep = "[" * depth + "]" * depth
    line = GOOD[:-1] + f', "deep": {deep}}}'
    with pytest.raises(FormatError, match=r"lib\.jsonl:1: .*MAX_JSON_DEPTH"):
        read_library(_library(tmp_path, line))
    with pytest.raises(FormatError, match="MAX_JSON_DEPTH"):
        loads_scenario(line)


def test_a_line_over_the_size_limit_is_refused_without_reading_it_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("tscenv.scenario.io.MAX_SCENARIO_BYTES", 100_000)
    lib = tmp_path / "lib.jsonl"
    lib.write_bytes(GOOD.encode() + b"\n" + b"[" * 1_000_000)
    with pytest.raises(FormatError, match=r"lib\.jsonl:2: .*MAX_SCENARIO_BYTES"):
        read_library(lib)
    single = tmp_path / "one.json"
    single.write_bytes(b" " * 200_000 + GOOD.encode())
    with pytest.raises(FormatError, match="MAX_SCENARIO_BYTES"):
        read_scenario(single)


def test_non_utf8_bytes_name_the_line(tmp_path: Path) -> None:
    lib = tmp_path / "lib.jsonl"
    lib.write_bytes(
        GOOD.encode() + b"\n" + GOOD.encode().replace(b"overtake", b"over\xfftake") + b"\n"
    )
    with pytest.raises(FormatError, match=r"lib\.jsonl:2: .*0xff"):
        read_library(lib)


def test_a_reader_that_needs_an_ego_says_so(tmp_path: Path) -> None:
    data = _scenario()
    data["actors"]["car"] = data["actors"].pop("ego")
    lib = _library(tmp_path, GOOD, json.dumps(data))
    assert len(read_library(lib)) == 2  # fine for readers that need no ego
    with pytest.raises(FormatError, match=r"lib\.jsonl:2: .*has no actor 'ego'"):
        list(iter_library(lib, require_actor="ego"))


def test_atomic_path_renames_only_a_complete_file(tmp_path: Path) -> None:
    target = tmp_path / "x.xml"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("<half")
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []
    with atomic_path(target) as tmp:
        tmp.write_text("<whole/>")
    assert target.read_text() == "<whole/>"
    assert [p.name for p in tmp_path.iterdir()] == ["x.xml"]


def _numeric_leaves(value: Any, path: str = "") -> list[str]:
    """The slash paths of a JSON value's numbers (booleans aside), two items per list at most."""
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _numeric_leaves(v, f"{path}{k}/")]
    if isinstance(value, list):
        return [p for i, v in enumerate(value[:2]) for p in _numeric_leaves(v, f"{path}{i}/")]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [path.rstrip("/")]
    return []


@pytest.mark.parametrize("sign", [1, -1])
def test_a_number_of_hundreds_of_digits_anywhere_is_refused_not_a_traceback(
    tmp_path: Path, sign: int, capsys: pytest.CaptureFixture[str]
) -> None:
    """`tscenv verify` of a file with a 400-digit integer in any numeric field: exit 1 or 2.

    Such an integer is valid JSON but beyond a float; the road's fields and ``key_margin`` once
    raised OverflowError while their error message was being written.
    """
    from tscenv.cli import main

    base = _set(_scenario(), "key_margin", 0.05)
    leaves = _numeric_leaves(base)
    assert "road/lane_width" in leaves and "key_margin" in leaves
    for leaf in leaves:
        path = _library(tmp_path, json.dumps(_set(base, leaf, sign * 10**400)))
        assert main(["verify", str(path)]) in (1, 2), leaf
        assert "Traceback" not in capsys.readouterr().err
