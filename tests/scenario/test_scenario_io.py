from __future__ import annotations

import json
import math
import os
import string
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tscenv.errors import FormatError
from tscenv.scenario import io as sio
from tscenv.scenario.concrete import FORMAT, ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.scenario.io import (
    TOP_LEVEL_FIELDS,
    TruncatedLibraryWarning,
    append_to_library,
    dumps_scenario,
    exact_steering_degrees,
    iter_library,
    loads_scenario,
    read_library,
    read_scenario,
    scenario_from_json_dict,
    scenario_to_json_dict,
    write_library,
    write_scenario,
)
from tscenv.spec.limits import (
    MAX_ACCELERATION,
    MAX_DURATION,
    MAX_MAGNITUDE,
    MAX_SPEED,
    MAX_VEHICLE_DIMENSION,
)
from tscenv.spec.road import RoadSpec
from tscenv.spec.vehicle import VehicleParams


def straight_actor(y: float = 0.0, n_slices: int = 2, **extra: Any) -> ActorTrajectory:
    slices = tuple(
        SliceCurve(
            points=np.array([[40.0 * i, y], [40.0 * i + 20.0, y], [40.0 * i + 40.0, y]]),
            heading_interval_deg=(0.0, 0.0),
        )
        for i in range(n_slices)
    )
    return ActorTrajectory(params=VehicleParams(), slices=slices, **extra)


def make_scenario(index: int = 0, **kw: Any) -> ConcreteScenario:
    base: dict[str, Any] = {
        "id": f"test-{index:07d}",
        "abstract": "test",
        "degree": 2,
        "slice_duration": 2.0,
        "n_slices": 2,
        "index": index,
        "actors": {"ego": straight_actor(0.0), "other": straight_actor(3.5)},
        "scene_of_slice": ("a", "b"),
        "class_key": "a|b",
        "features": {"other.v@0": [12.0, 14.0]},
        "road": {"type": "straight", "lanes": 2},
    }
    base.update(kw)
    return ConcreteScenario(**base)


def bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.int64)


# ---------------------------------------------------------------- hypothesis: exact round trip

# The domain the reader accepts (tscenv.spec.limits): coordinates within MAX_MAGNITUDE, vehicle
# dimensions, speeds and accelerations within their limits, safe ids and actor names.
finite = st.floats(min_value=-MAX_MAGNITUDE, max_value=MAX_MAGNITUDE)
dimension = st.floats(min_value=5e-324, max_value=MAX_VEHICLE_DIMENSION)
speed = st.floats(min_value=5e-324, max_value=MAX_SPEED)
acceleration = st.floats(min_value=5e-324, max_value=MAX_ACCELERATION)
duration = st.floats(min_value=5e-324, max_value=MAX_DURATION / 3)
safe_id = st.from_regex(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,9}", fullmatch=True)
identifier = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,5}", fullmatch=True)
roads = st.sampled_from(
    [{}, RoadSpec().to_json_dict(), RoadSpec(kind="crossing", lanes=3).to_json_dict()]
)
json_scalar = st.none() | st.booleans() | st.integers() | finite | st.text(max_size=8)
json_value = st.recursive(
    json_scalar,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)


@st.composite
def params_strategy(draw: st.DrawFn) -> VehicleParams:
    return VehicleParams(
        wheelbase=draw(dimension),
        front_overhang=draw(st.floats(min_value=0.0, max_value=MAX_VEHICLE_DIMENSION)),
        rear_overhang=draw(st.floats(min_value=0.0, max_value=MAX_VEHICLE_DIMENSION)),
        width=draw(dimension),
        # As from YAML or a file: degrees converted once (see test_max_steering_*).
        max_steering=math.radians(draw(st.floats(min_value=1e-300, max_value=89.99999999999999))),
        v_max=draw(speed),
        v_max_reverse=draw(speed),
        a_max=draw(acceleration),
        a_min=-draw(acceleration),
        a_lat_max=draw(acceleration),
    )


@st.composite
def scenario_strategy(draw: st.DrawFn) -> ConcreteScenario:
    degree = draw(st.integers(2, 4))
    n_slices = draw(st.integers(1, 3))
    names = draw(st.lists(identifier, min_size=1, max_size=3, unique=True))
    actors = {}
    for name in names:
        slices = []
        for _ in range(n_slices):
            points = draw(st.lists(finite, min_size=2 * (degree + 1), max_size=2 * (degree + 1)))
            lo, hi = sorted(draw(st.lists(finite, min_size=2, max_size=2)))
            slices.append(
                SliceCurve(
                    points=np.array(points).reshape(degree + 1, 2),
                    reverse=draw(st.booleans()),
                    heading_interval_deg=(lo, hi),
                    extra=draw(st.dictionaries(st.sampled_from(["scene", "note"]), json_value)),
                )
            )
        actors[name] = ActorTrajectory(
            params=draw(params_strategy()), slices=tuple(slices), static=draw(st.booleans())
        )
    extra_keys = st.text(alphabet=string.ascii_lowercase, min_size=1, max_size=6).filter(
        lambda k: k not in TOP_LEVEL_FIELDS
    )
    return ConcreteScenario(
        id=draw(safe_id),
        abstract=draw(safe_id),
        degree=degree,
        slice_duration=draw(duration),
        n_slices=n_slices,
        actors=actors,
        seed=draw(st.integers()),
        index=draw(st.integers(min_value=0)),
        scene_of_slice=tuple(
            draw(st.lists(st.text(max_size=4), min_size=n_slices, max_size=n_slices))
        ),
        class_key=draw(st.text(max_size=10)),
        features=draw(st.dictionaries(st.text(max_size=5), json_value, max_size=3)),
        road=draw(roads),
        extra=draw(st.dictionaries(extra_keys, json_value, max_size=3)),
    )


@settings(max_examples=200, deadline=None)
@given(scenario_strategy())
def test_round_trip_is_exact(sc: ConcreteScenario) -> None:
    text = dumps_scenario(sc)
    back = loads_scenario(text)
    assert back == sc
    assert dumps_scenario(back) == text
    for name, actor in sc.actors.items():
        assert back.actors[name].params == actor.params
        for a, b in zip(actor.slices, back.actors[name].slices, strict=True):
            assert np.array_equal(bits(a.points), bits(b.points))  # -0.0 and subnormals too
            assert (
                bits(np.array(a.heading_interval_deg)).tolist()
                == bits(np.array(b.heading_interval_deg)).tolist()
            )
    assert math.copysign(1.0, back.slice_duration) == 1.0
    assert back.slice_duration == sc.slice_duration


@given(st.floats(min_value=1e-300, max_value=89.99999999999999))
def test_max_steering_from_degrees_round_trips_exactly(degrees: float) -> None:
    radians = math.radians(degrees)
    assert math.radians(exact_steering_degrees(radians)) == radians
    params = VehicleParams(max_steering=radians)
    sc = make_scenario(
        actors={"ego": ActorTrajectory(params=params, slices=straight_actor().slices)}
    )
    text = dumps_scenario(sc)
    back = loads_scenario(text)
    assert back.actors["ego"].params.max_steering == radians
    assert dumps_scenario(back) == text


@given(st.floats(min_value=1e-300, max_value=1.5707963267948963))
def test_any_max_steering_is_within_one_ulp(radians: float) -> None:
    # Not every float is math.radians(some float), so exactness needs a degree origin.
    back = math.radians(exact_steering_degrees(radians))
    assert abs(back - radians) <= math.ulp(radians)


@pytest.mark.parametrize(
    "value", [5e-324, 2.2250738585072014e-308, MAX_MAGNITUDE, 0.1, 1 / 3, -0.0, 1e-17]
)
def test_extreme_floats_round_trip(value: float) -> None:
    actor = straight_actor()
    points = actor.slices[0].points.copy()
    points[1, 1] = value
    slices = (
        SliceCurve(
            points=points, heading_interval_deg=(value, value) if value >= 0 else (value, 0.0)
        ),
        actor.slices[1],
    )
    sc = make_scenario(actors={"ego": ActorTrajectory(params=actor.params, slices=slices)})
    back = loads_scenario(dumps_scenario(sc))
    assert bits(back.actors["ego"].slices[0].points).tolist() == bits(points).tolist()


# ---------------------------------------------------------------- canonical bytes


def test_dumps_is_one_line_and_canonical() -> None:
    a = make_scenario(features={"b": 1, "a": 2}, extra={"zeta": 1, "alpha": {"y": 1, "x": 2}})
    reordered = make_scenario(
        actors={"other": straight_actor(3.5), "ego": straight_actor(0.0)},
        features={"a": 2, "b": 1},
        extra={"alpha": {"x": 2, "y": 1}, "zeta": 1},
    )
    text = dumps_scenario(a)
    assert "\n" not in text
    assert text == dumps_scenario(a)
    assert text == dumps_scenario(reordered)
    assert text.startswith('{"format": "tscenv.concrete/1", "id": "test-0000000"')
    assert list(json.loads(text))[-2:] == ["alpha", "zeta"]  # unknown fields after the known ones
    assert text.isascii()


def test_json_dict_layout_matches_design() -> None:
    data = scenario_to_json_dict(make_scenario(actors={"ego": straight_actor(static=True)}))
    assert list(data)[: len(TOP_LEVEL_FIELDS)] == list(TOP_LEVEL_FIELDS)
    ego = data["actors"]["ego"]
    assert ego["static"] is True
    assert set(ego["params"]) == {
        "wheelbase",
        "front_overhang",
        "rear_overhang",
        "width",
        "max_steering_deg",
        "v_max",
        "v_max_reverse",
        "a_max",
        "a_min",
        "a_lat_max",
    }
    assert ego["params"]["max_steering_deg"] == 45.0
    assert ego["slices"][0] == {
        "points": [[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]],
        "reverse": False,
        "heading_interval_deg": [0.0, 0.0],
    }


def test_unknown_fields_are_kept_at_every_level() -> None:
    data = scenario_to_json_dict(make_scenario())
    data["provenance"] = {"solver": "z3", "seconds": 1.5}
    data["actors"]["ego"]["colour"] = "red"
    data["actors"]["ego"]["slices"][1]["scene"] = "b"
    sc = scenario_from_json_dict(data)
    assert sc.extra == {"provenance": {"solver": "z3", "seconds": 1.5}}
    assert sc.actors["ego"].extra == {"colour": "red"}
    assert sc.actors["ego"].slices[1].extra == {"scene": "b"}
    assert json.loads(dumps_scenario(sc)) == data


def test_static_defaults_to_false() -> None:
    data = scenario_to_json_dict(make_scenario())
    assert "static" not in data["actors"]["ego"]
    assert scenario_from_json_dict(data).actors["ego"].static is False


def test_extra_cannot_shadow_known_fields() -> None:
    with pytest.raises(FormatError, match="shadow"):
        dumps_scenario(make_scenario(extra={"id": "other"}))


def test_non_json_values_are_refused() -> None:
    with pytest.raises(FormatError, match=r"features\.x"):
        dumps_scenario(make_scenario(features={"x": math.nan}))
    with pytest.raises(FormatError, match="road"):
        dumps_scenario(make_scenario(road={"f": object()}))


def test_numpy_values_are_written_as_plain_json() -> None:
    sc = make_scenario(features={"bin": np.array([1.0, 2.0]), "n": np.int64(3)})
    assert loads_scenario(dumps_scenario(sc)).features == {"bin": [1.0, 2.0], "n": 3}


# ---------------------------------------------------------------- errors name the field


@pytest.mark.parametrize(
    ("mutate", "field", "message"),
    [
        (lambda d: d.pop("format"), "format", "missing"),
        (lambda d: d.update(format="tscenv.concrete/2"), "format", "understands"),
        (lambda d: d.pop("actors"), "actors", "missing"),
        (lambda d: d.update(degree=2.0), "degree", "integer"),
        (lambda d: d.update(degree=True), "degree", "integer"),
        (lambda d: d.update(slice_duration=-1.0), "slice_duration", "positive"),
        (lambda d: d.update(slice_duration="2"), "slice_duration", "number"),
        (lambda d: d.update(n_slices=3, scene_of_slice=[]), "actors.ego.slices", "n_slices is 3"),
        (lambda d: d.update(scene_of_slice=["a"]), "scene_of_slice", "1 entries"),
        (
            lambda d: d["actors"]["ego"]["slices"][1].pop("points"),
            "actors.ego.slices[1].points",
            "missing",
        ),
        (
            lambda d: d["actors"]["ego"]["slices"][0]["points"].pop(),
            "actors.ego.slices[0].points",
            "degree 2 needs 3",
        ),
        (
            lambda d: d["actors"]["ego"]["slices"][0]["points"][2].append(0.0),
            "actors.ego.slices[0].points[2]",
            "[x, y]",
        ),
        (
            lambda d: d["actors"]["ego"]["slices"][0]["points"][1].__setitem__(0, "x"),
            "actors.ego.slices[0].points[1]",
            "number",
        ),
        (
            lambda d: d["actors"]["ego"]["slices"][0].update(reverse=0),
            "actors.ego.slices[0].reverse",
            "true or false",
        ),
        (
            lambda d: d["actors"]["ego"]["slices"][0].update(heading_interval_deg=[5.0, 1.0]),
            "actors.ego.slices[0].heading_interval_deg",
            "below",
        ),
        (
            lambda d: d["actors"]["other"]["params"].update(wheelbase=-1.0),
            "actors.other.params.wheelbase",
            "positive",
        ),
        (
            lambda d: d["actors"]["other"]["params"].update(colour=1.0),
            "actors.other.params",
            "unknown",
        ),
        (
            lambda d: d["actors"]["other"].update(static="yes"),
            "actors.other.static",
            "true or false",
        ),
        (lambda d: d.update(actors={}), "actors", "at least one"),
        (lambda d: d.update(features=[1]), "features", "object"),
    ],
)
def test_bad_fields_give_format_error_with_field_and_line(
    mutate: Any, field: str, message: str
) -> None:
    data = scenario_to_json_dict(make_scenario())
    mutate(data)
    with pytest.raises(FormatError) as info:
        scenario_from_json_dict(data, source="lib.jsonl", line=7)
    text = str(info.value)
    assert text.startswith("lib.jsonl:7: ")
    assert f"field {field!r}" in text
    assert message in text


def test_non_finite_and_huge_numbers_are_refused() -> None:
    text = dumps_scenario(make_scenario())
    with pytest.raises(FormatError, match="invalid JSON"):
        loads_scenario(text.replace("[20.0, 0.0]", "[NaN, 0.0]", 1))
    with pytest.raises(FormatError, match="finite"):
        loads_scenario(text.replace("[20.0, 0.0]", "[1e400, 0.0]", 1))


def test_duplicate_keys_are_refused() -> None:
    text = dumps_scenario(make_scenario())
    with pytest.raises(FormatError, match="duplicate key 'id'"):
        loads_scenario(text.replace('"abstract"', '"id"', 1))


# ---------------------------------------------------------------- files


def test_write_and_read_scenario(tmp_path: Path) -> None:
    sc = make_scenario()
    path = tmp_path / "one.json"
    write_scenario(path, sc)
    assert path.read_text(encoding="utf-8") == dumps_scenario(sc) + "\n"
    assert read_scenario(path) == sc
    assert [p.name for p in tmp_path.iterdir()] == ["one.json"]


def test_read_scenario_reports_json_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{\n"format": "tscenv.concrete/1",\n"id": ,\n}\n', encoding="utf-8")
    with pytest.raises(FormatError, match=r"bad\.json:3: invalid JSON"):
        read_scenario(path)


@pytest.mark.parametrize("failing", ["fsync", "replace"])
def test_atomic_write_leaves_old_file_and_no_temp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, failing: str
) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make_scenario(0)])
    before = path.read_bytes()

    def boom(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(sio.os, failing, boom)
    with pytest.raises(OSError, match="disk full"):
        write_library(path, [make_scenario(i) for i in range(5)])
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib.jsonl"]


def test_atomic_write_of_unwritable_scenario_creates_nothing(tmp_path: Path) -> None:
    with pytest.raises(FormatError):
        write_scenario(tmp_path / "x.json", make_scenario(features={"x": math.inf}))
    assert list(tmp_path.iterdir()) == []


def test_written_file_is_readable_by_others(tmp_path: Path) -> None:
    path = tmp_path / "one.json"
    write_scenario(path, make_scenario())
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_library_append_and_read(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    scenarios = [make_scenario(i) for i in range(4)]
    with open(path, "w", encoding="utf-8") as fh:
        for sc in scenarios:
            append_to_library(fh, sc)
            # Flushed: another reader already sees the complete line.
            assert path.read_text(encoding="utf-8").endswith(dumps_scenario(sc) + "\n")
    assert read_library(path) == scenarios
    assert [sc.index for sc in iter_library(path)] == [0, 1, 2, 3]


def test_library_skips_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    path.write_text(
        f"{dumps_scenario(make_scenario(0))}\n\n  \n{dumps_scenario(make_scenario(1))}",
        encoding="utf-8",
    )
    assert [sc.index for sc in read_library(path)] == [0, 1]


def write_truncated(path: Path, n_complete: int = 2, cut: int = 57) -> None:
    text = "".join(dumps_scenario(make_scenario(i)) + "\n" for i in range(n_complete))
    text += dumps_scenario(make_scenario(n_complete))[:cut]
    path.write_text(text, encoding="utf-8")


def test_truncated_tail_is_reported_with_line(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_truncated(path)
    with pytest.raises(
        FormatError, match=r"lib\.jsonl:3: the last line is truncated.*allow_truncated_tail"
    ):
        read_library(path)


def test_truncated_tail_can_be_skipped(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_truncated(path)
    with pytest.warns(TruncatedLibraryWarning, match=r"lib\.jsonl:3"):
        scenarios = read_library(path, allow_truncated_tail=True)
    assert [sc.index for sc in scenarios] == [0, 1]


def test_truncated_inside_multibyte_character(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    line = dumps_scenario(make_scenario(0)).encode() + b"\n"
    path.write_bytes(line + b'{"format": "\xc3')
    with pytest.warns(TruncatedLibraryWarning):
        assert len(read_library(path, allow_truncated_tail=True)) == 1
    with pytest.raises(FormatError, match=":2: the last line is truncated"):
        read_library(path)


def test_complete_last_line_without_newline_is_fine(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    path.write_text(dumps_scenario(make_scenario(0)), encoding="utf-8")
    assert len(read_library(path)) == 1


def test_corrupt_middle_line_is_an_error_even_with_flag(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    good = dumps_scenario(make_scenario(0))
    path.write_text(f"{good}\n{good[:40]}\n{good}\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"lib\.jsonl:2: invalid JSON"):
        read_library(path, allow_truncated_tail=True)


def test_bad_field_in_library_names_line(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    data = scenario_to_json_dict(make_scenario(1))
    data["actors"]["ego"]["slices"][0]["reverse"] = "no"
    path.write_text(f"{dumps_scenario(make_scenario(0))}\n{json.dumps(data)}\n", encoding="utf-8")
    with pytest.raises(
        FormatError, match=r"lib\.jsonl:2: field 'actors\.ego\.slices\[0\]\.reverse'"
    ):
        read_library(path)
    # Scenarios before the bad line are still delivered by the iterator.
    it = iter_library(path)
    assert next(it).index == 0
    with pytest.raises(FormatError):
        next(it)


def test_format_constant() -> None:
    assert FORMAT == "tscenv.concrete/1"
