"""Parse and check one scenario record, the JSON object of format ``tscenv.concrete/1``.

:func:`parse_scenario` turns the object that ``json.loads`` gives for one scenario (a ``.json``
file, or one line of a library) into a :class:`~tscenv.scenario.concrete.ConcreteScenario`,
checking every field's type and the limits of ``tscenv.spec.limits`` on the way: the id and the
actor names are safe names, the counts (actors, slices, degree), the duration and every number's
magnitude are bounded, a recorded road is a valid road, and :func:`check_depth` bounds the
nesting. A wrong field raises :class:`BadField` with its dotted path
(``actors.ego.slices[3].points``); :mod:`tscenv.scenario.io` adds the file and the line.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from tscenv.errors import FormatError, SpecError
from tscenv.scenario.concrete import (
    FORMAT,
    TOP_LEVEL_FIELDS,
    ActorTrajectory,
    ConcreteScenario,
    SliceCurve,
    actor_name_problem,
    scenario_id_problem,
)
from tscenv.spec.limits import (
    MAX_ACTORS,
    MAX_DEGREE,
    MAX_DURATION,
    MAX_JSON_DEPTH,
    MAX_MAGNITUDE,
    MAX_SLICES,
    over_limit,
)
from tscenv.spec.road import RoadSpec
from tscenv.spec.vehicle import VehicleParams


class BadField(Exception):
    """A field of a scenario record is missing or wrong.

    Attributes:
        field: The field's dotted path, ``actors.ego.slices[3].points`` (``<top level>`` for the
            record as a whole).
        message: What is wrong with it.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


_REQUIRED: Any = object()
_TYPES: dict[str, tuple[type, ...]] = {
    "an object": (Mapping,),
    "an array": (list,),
    "a string": (str,),
    "true or false": (bool,),
    "an integer": (int,),
    "a number": (int, float),
}
_ACTOR_FIELDS = ("params", "slices", "static", "heading_intervals_deg")
_SLICE_FIELDS = ("points", "reverse", "heading_interval_deg")


def _get(data: Mapping[str, Any], key: str, path: str, kind: str, default: Any = _REQUIRED) -> Any:
    """Return ``data[key]`` checked by ``_check``, or ``default`` if given and the key is absent."""
    if key in data:
        return _check(data[key], path, kind)
    if default is _REQUIRED:
        raise BadField(path, "is missing")
    return default


def _check(value: Any, path: str, kind: str) -> Any:
    """Check that ``value`` is of ``kind`` (a key of ``_TYPES``); numbers come back as floats."""
    ok = isinstance(value, _TYPES[kind])
    if not ok or (isinstance(value, bool) and kind != "true or false"):
        raise BadField(path, f"must be {kind}, got {_describe(value)}")
    if kind == "an object":
        return dict(value.items())
    if kind != "a number":
        return value
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise BadField(path, f"must be a finite number, got {_describe(value)}")
    if abs(number) > MAX_MAGNITUDE:
        raise BadField(path, over_limit(f"{number:g}", MAX_MAGNITUDE, "MAX_MAGNITUDE"))
    return number


def _describe(value: Any) -> str:
    if isinstance(value, (Mapping, list)):
        return "an object" if isinstance(value, Mapping) else "an array"
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:40] + f"... ({len(text)} characters)"


def _check_name(value: Any, path: str, problem: Any) -> str:
    """A string that ``problem`` (``scenario_id_problem``, ``actor_name_problem``) accepts."""
    if not isinstance(value, str):
        raise BadField(path, f"must be a string, got {_describe(value)}")
    reason = problem(value)
    if reason:
        raise BadField(path, reason)
    return value


def check_depth(data: Any) -> None:
    """The JSON value nests at most ``MAX_JSON_DEPTH`` levels (iteratively: no recursion)."""
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_JSON_DEPTH:
            raise BadField(
                "<top level>", over_limit("the nesting", MAX_JSON_DEPTH, "MAX_JSON_DEPTH")
            )
        if isinstance(value, list):
            children: Iterable[Any] = value
        elif isinstance(value, Mapping):
            children = value.values()
        else:
            continue
        # Numbers, text and null are most of a library: skip them by their exact type.
        stack += [(v, depth + 1) for v in children if type(v) not in _JSON_LEAVES]


_JSON_LEAVES = frozenset({float, int, str, bool, type(None)})
""" The types of JSON's scalar values, as ``json.loads`` gives them """


def parse_scenario(data: Any) -> ConcreteScenario:
    """Build the scenario of a record, checking its fields in order (its nesting apart).

    Args:
        data: The record as ``json.loads`` gives it; :func:`check_depth` has bounded its nesting.

    Raises:
        BadField: A field is missing or wrong, or the scenario it describes is inconsistent.
    """
    top = _check(data, "<top level>", "an object")
    fmt = _get(top, "format", "format", "a string")
    if fmt != FORMAT:
        raise BadField("format", f"is {fmt!r}; this reader understands {FORMAT!r}")
    degree = _get(top, "degree", "degree", "an integer")
    n_slices = _get(top, "n_slices", "n_slices", "an integer")
    duration = _get(top, "slice_duration", "slice_duration", "a number")
    _check_shape(degree, n_slices, duration)
    scenes = _parse_scenes(top, n_slices)
    actors, scenario_id, abstract = _parse_actors_and_names(top)
    road = _get(top, "road", "road", "an object", {})
    if road:
        _check_road(road)
    try:
        return ConcreteScenario(
            id=scenario_id,
            abstract=abstract,
            degree=degree,
            slice_duration=duration,
            n_slices=n_slices,
            actors={
                name: _parse_actor(value, f"actors.{name}", degree, n_slices)
                for name, value in actors.items()
            },
            seed=_get(top, "seed", "seed", "an integer", 0),
            index=_get(top, "index", "index", "an integer", 0),
            scene_of_slice=tuple(scenes),
            class_key=_get(top, "class_key", "class_key", "a string", ""),
            features=_get(top, "features", "features", "an object", {}),
            road=road,
            extra={k: v for k, v in top.items() if k not in TOP_LEVEL_FIELDS},
        )
    except FormatError as exc:
        raise BadField("<top level>", str(exc)) from None


def _parse_scenes(top: dict[str, Any], n_slices: int) -> list[str]:
    """The scene name of each slice (``scene_of_slice``), none or one per slice."""
    scenes = _get(top, "scene_of_slice", "scene_of_slice", "an array", [])
    scenes = [_check(name, f"scene_of_slice[{i}]", "a string") for i, name in enumerate(scenes)]
    if scenes and len(scenes) != n_slices:
        raise BadField("scene_of_slice", f"has {len(scenes)} entries, n_slices is {n_slices}")
    return scenes


def _parse_actors_and_names(top: dict[str, Any]) -> tuple[dict[str, Any], str, str]:
    """The actors (at least one, at most MAX_ACTORS, well named), the id and the abstract."""
    actors = _get(top, "actors", "actors", "an object")
    if not actors:
        raise BadField("actors", "must name at least one actor")
    scenario_id = _check_name(_get(top, "id", "id", "a string"), "id", scenario_id_problem)
    abstract = _get(top, "abstract", "abstract", "a string")
    _check_name(abstract, "abstract", scenario_id_problem)
    if len(actors) > MAX_ACTORS:
        raise BadField("actors", over_limit(f"{len(actors)} actors", MAX_ACTORS, "MAX_ACTORS"))
    for name in actors:
        _check_name(name, f"actors.{name}", actor_name_problem)
    return actors, scenario_id, abstract


def _check_shape(degree: int, n_slices: int, duration: float) -> None:
    """Degree, slice count and slice duration are in range, the whole duration too."""
    for key, value, ok, rule in (
        ("degree", degree, degree >= 2, "at least 2"),
        ("n_slices", n_slices, n_slices >= 1, "at least 1"),
        ("slice_duration", duration, duration > 0, "positive"),
    ):
        if not ok:
            raise BadField(key, f"must be {rule}, got {_describe(value)}")
    for key, value, most, name in (
        ("degree", degree, MAX_DEGREE, "MAX_DEGREE"),
        ("n_slices", n_slices, MAX_SLICES, "MAX_SLICES"),
    ):
        if value > most:
            raise BadField(key, over_limit(_describe(value), most, name))
    if n_slices * duration > MAX_DURATION:
        raise BadField(
            "slice_duration",
            over_limit(f"{n_slices} slices of {duration:g} s", MAX_DURATION, "MAX_DURATION", "s"),
        )


def _check_road(road: dict[str, Any]) -> None:
    """The road is a RoadSpec's JSON, its regions boxes of four numbers."""
    try:
        RoadSpec.from_json_dict(road)
    except FormatError as exc:
        message = str(exc).removeprefix("the scenario's road is malformed: ")
        raise BadField("road", message) from None
    regions = _get(road, "regions", "road.regions", "an object", {})
    for name, box in regions.items():
        where = f"road.regions.{name}"
        if len(_check(box, where, "an array")) != 4:
            raise BadField(where, "must be [xlo, xhi, ylo, yhi] in metres")
        for value in box:
            _check(value, where, "a number")


def _parse_actor(value: Any, path: str, degree: int, n_slices: int) -> ActorTrajectory:
    actor = _check(value, path, "an object")
    params = _parse_params(actor, path)
    slices = _get(actor, "slices", f"{path}.slices", "an array")
    if len(slices) != n_slices:
        raise BadField(f"{path}.slices", f"has {len(slices)} slices, n_slices is {n_slices}")
    where = f"{path}.heading_intervals_deg"
    intervals = [
        _parse_interval(item, f"{where}[{k}]")
        for k, item in enumerate(_get(actor, "heading_intervals_deg", where, "an array", []))
    ]
    return ActorTrajectory(
        params=params,
        slices=tuple(_parse_slice(s, f"{path}.slices[{i}]", degree) for i, s in enumerate(slices)),
        static=_get(actor, "static", f"{path}.static", "true or false", False),
        intervals_deg=tuple(intervals),
        extra={k: v for k, v in actor.items() if k not in _ACTOR_FIELDS},
    )


def _parse_params(actor: dict[str, Any], path: str) -> VehicleParams:
    """The actor's vehicle parameters; a bad one is reported at its key under ``path``."""
    try:
        return VehicleParams.from_json_dict(_get(actor, "params", f"{path}.params", "an object"))
    except SpecError as exc:
        raise BadField(f"{path}.params" + (f".{exc.key}" if exc.key else ""), exc.message) from None


def _parse_interval(value: Any, where: str) -> tuple[float, float]:
    """A heading interval ``[low, high]`` in degrees, low not above high."""
    if len(_check(value, where, "an array")) != 2:
        raise BadField(where, "must be [low, high] in degrees")
    lo, hi = (_check(v, where, "a number") for v in value)
    if hi < lo:
        raise BadField(where, f"has high {hi!r} below low {lo!r}")
    return lo, hi


def _parse_point(point: Any, where: str) -> list[float]:
    """A control point ``[x, y]``."""
    if len(_check(point, where, "an array")) != 2:
        raise BadField(where, f"must be [x, y], got {len(point)} numbers")
    return [_check(c, where, "a number") for c in point]


def _parse_slice(value: Any, path: str, degree: int) -> SliceCurve:
    item = _check(value, path, "an object")
    points = _get(item, "points", f"{path}.points", "an array")
    if len(points) != degree + 1:
        needs = f"has {len(points)} control points, degree {degree} needs {degree + 1}"
        raise BadField(f"{path}.points", needs)
    coords = [_parse_point(point, f"{path}.points[{k}]") for k, point in enumerate(points)]
    where = f"{path}.heading_interval_deg"
    lo, hi = _parse_interval(_get(item, "heading_interval_deg", where, "an array"), where)
    return SliceCurve(
        points=np.array(coords, dtype=np.float64),
        reverse=_get(item, "reverse", f"{path}.reverse", "true or false"),
        heading_interval_deg=(lo, hi),
        extra={k: v for k, v in item.items() if k not in _SLICE_FIELDS},
    )
