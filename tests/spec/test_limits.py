"""Every limit of ``tscenv.spec.limits`` is checked before any work, naming file, line and limit."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.errors import SpecError
from tscenv.spec import limits
from tscenv.spec.coverage import parse_range
from tscenv.spec.loader import load_scenario, parse_scenario
from tscenv.spec.road import RoadSpec
from tscenv.spec.scene_parser import parse_atom
from tscenv.spec.vehicle import VehicleParams

BASE = """\
road: {type: straight, lanes: 2, length: 500.0}
time: {slice_duration: 2.0, slices: 4}
actors:
  ego: {heading_intervals_deg: [[0, 0], [-10, 10]]}
  other: {heading_intervals_deg: [[0, 0]]}
scenes:
  - {name: drive, all: ['in_lane(ego, right)']}
"""
""" A valid scenario; line 1 is the road, 2 the time, 4 the ego, 7 the scene """


def _replace(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new)


def _scenes(n: int) -> str:
    return "".join(f"  - {{name: s{k}, all: ['in_lane(ego, right)']}}\n" for k in range(n))


CASES = {
    "lanes": (_replace("lanes: 2", "lanes: 3000000"), "MAX_LANES", 1),
    "lanes_float": (_replace("lanes: 2", "lanes: 1.0e+40"), "MAX_LANES", 1),
    "lanes_huge_int": (_replace("lanes: 2", "lanes: " + "9" * 400), "MAX_LANES", 1),
    "bays": (
        _replace(
            "{type: straight, lanes: 2, length: 500.0}",
            "{type: parking, lanes: 2, length: 500.0, bays: 100000}",
        ),
        "MAX_BAYS",
        1,
    ),
    "road_length": (_replace("length: 500.0", "length: 1.0e+7"), "MAX_ROAD_LENGTH", 1),
    "bay_width_tiny": (
        _replace(
            "{type: straight, lanes: 2, length: 500.0}", "{type: parking, bay_width: 1.0e-300}"
        ),
        "MIN_ROAD_DIMENSION",
        1,
    ),
    "slices": (_replace("slices: 4", "slices: 1000000"), "MAX_SLICES", 2),
    "slices_max": (_replace("slices: 4", "slices: {min: 1, max: 201}"), "MAX_SLICES", 2),
    "duration": (_replace("slice_duration: 2.0", "slice_duration: 1000.0"), "MAX_DURATION", 2),
    "actors": (
        _replace(
            "  other: {heading_intervals_deg: [[0, 0]]}\n",
            "".join(f"  a{k}: {{heading_intervals_deg: [[0, 0]]}}\n" for k in range(20)),
        ),
        "MAX_ACTORS",
        3,
    ),
    "heading_intervals": (
        _replace("[[0, 0], [-10, 10]]", "[" + ", ".join(["[0, 0]"] * 17) + "]"),
        "MAX_HEADING_INTERVALS",
        4,
    ),
    "scenes": (BASE + _scenes(70), "MAX_SCENES", 6),
    "degree": (BASE + "encoding: {degree: 11}\n", "MAX_DEGREE", 8),
    "coefficient": (
        BASE + "constraints:\n  - 1e308 * ego.x@0 >= 1e308 * other.x@0\n",
        "MAX_MAGNITUDE",
        9,
    ),
    "constant": (BASE + "always:\n  - ego.x >= 2e9\n", "MAX_MAGNITUDE", 9),
    "call_number": (BASE + "always:\n  - speed(ego, 0, 1.0e+300)\n", "MAX_MAGNITUDE", 9),
    "number": (_replace("length: 500.0", "x_start: 1.0e+300, length: 500.0"), "MAX_MAGNITUDE", 1),
    "terms": (
        BASE
        + "quantities:\n  q0: ego.x - other.x\n"
        + "".join(f"  q{k}: q{k - 1} + q{k - 1}\n" for k in range(1, 64)),
        "MAX_TERMS",
        None,
    ),
    "vehicle": (
        _replace("ego: {heading", "ego: {params: {width: 150.0}, heading"),
        "MAX_VEHICLE_DIMENSION",
        4,
    ),
    "bins": (BASE + "coverage:\n  - other.v@0 in 0:5000:1\n", "MAX_BINS", 9),
    "features": (
        BASE + "coverage:\n" + "".join(f"  - lane(ego)@{2 * (k % 3)}\n" for k in range(70)),
        "MAX_FEATURES",
        8,
    ),
    "scene_name": (_replace("{name: drive,", "{name: " + "x" * 100 + ","), "MAX_NAME_LENGTH", 7),
    "scenario_name": (BASE + "name: ../../x\n", "may hold only letters", 8),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_spec_over_a_limit_is_refused_with_file_line_and_limit(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, expect, line = CASES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text, encoding="utf-8")
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_scenario(path)
    assert time.perf_counter() - start < 2.0
    err = info.value
    assert expect in str(err), str(err)
    assert err.file == str(path)
    if line is not None:
        assert err.line == line, str(err)
    assert main(["check", str(path)]) == 2
    captured = capsys.readouterr().err
    assert expect in captured and "Traceback" not in captured


def test_the_base_spec_is_valid() -> None:
    parse_scenario(BASE)


def test_a_large_file_is_refused_before_it_is_read(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_bytes(BASE.encode() + b"# " + b"x" * (limits.MAX_SCENARIO_FILE_BYTES + 1) + b"\n")
    start = time.perf_counter()
    with pytest.raises(SpecError, match="MAX_SCENARIO_FILE_BYTES"):
        load_scenario(path)
    assert time.perf_counter() - start < 0.5


@pytest.mark.parametrize(
    ("raw", "line"),
    [
        (BASE.encode().replace(b"length: 500.0", b"length: 500.0\x00"), 1),
        (BASE.encode().replace(b"drive", b"dr\xffive"), 7),
        (BASE.encode().replace(b"drive", b"dr\xed\xa0\x80ive"), 7),
        (BASE.encode() + b"\x07\n", 8),
    ],
)
def test_nul_control_and_non_utf8_bytes_name_their_line(
    raw: bytes, line: int, tmp_path: Path
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_bytes(raw)
    with pytest.raises(SpecError) as info:
        load_scenario(path)
    assert info.value.line == line, str(info.value)


def test_deep_nesting_names_its_line(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(BASE + "regions:\n  r: " + "[" * 3000 + "]" * 3000 + "\n")
    with pytest.raises(SpecError, match="nests too deeply") as info:
        load_scenario(path)
    assert info.value.line == 9


def test_a_file_stem_becomes_a_safe_scenario_name(tmp_path: Path) -> None:
    path = tmp_path / "my run (2).yaml"
    path.write_text(BASE)
    assert load_scenario(path).name == "my_run__2_"


def test_the_dataclasses_enforce_the_limits_too() -> None:
    with pytest.raises(SpecError, match="MAX_LANES"):
        RoadSpec(lanes=10**9)
    with pytest.raises(SpecError, match="MAX_SPEED"):
        VehicleParams(v_max=1e6)
    with pytest.raises(SpecError, match="MAX_BINS"):
        parse_range("0:1e6:1")
    with pytest.raises(SpecError, match="MAX_MAGNITUDE"):
        parse_atom("1e308 * ego.x >= 0")


def test_the_limits_are_documented() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "scenario-language.md").read_text()
    section = doc[doc.index("## Limits") : doc.index("## Common mistakes")]
    for name in limits.__all__:
        if name.isupper() and name not in ("ACTOR_NAME", "SCENARIO_ID"):
            assert f"`{name}`" in section or name in section, name
