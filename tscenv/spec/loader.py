"""Read an abstract scenario from YAML with a safe loader, keeping the line of every value.

Only plain YAML is accepted (mappings, sequences, strings, numbers, booleans; anchors, aliases and
``<<`` merge keys): no tags, so a spec cannot construct Python objects, and nothing in it names
other files to read. Every error is a :class:`~tscenv.errors.SpecError` naming file, line and key.
The YAML is composed into a tree of line-keeping nodes by :mod:`tscenv.spec.yaml_tree`; this
module reads the scenario's sections from those nodes, on the typed reads of
:mod:`tscenv.spec.node_reader` and the formula readers of :mod:`tscenv.spec.formula_reader`.
"""

from __future__ import annotations

import functools
import math
import os
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any as AnyValue
from typing import TypeVar, get_args

from tscenv.errors import SpecError
from tscenv.spec.config import AccBound, Continuity, EncodingConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.formula_reader import _check_atom_count, _FormulaReader, _scenes
from tscenv.spec.limits import (
    MAX_ACTORS,
    MAX_BAYS,
    MAX_DEGREE,
    MAX_FEATURES,
    MAX_HEADING_INTERVALS,
    MAX_LANES,
    MAX_NAME_LENGTH,
    MAX_SCENARIO_FILE_BYTES,
    MAX_SLICES,
    SCENARIO_ID,
    over_limit,
)
from tscenv.spec.node_reader import _NodeReader, _suggest
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scenario import (
    ActorSpec,
    InitialState,
    ScenarioSpec,
    SceneSpec,
    StaticPose,
    TimeSpec,
)
from tscenv.spec.vehicle import HeadingInterval, VehicleParams
from tscenv.spec.yaml_tree import Node, _compose, _kind, _plain

T = TypeVar("T")

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

_ROAD_KEYS = {
    "straight": {"type", "lanes", "lane_width", "length", "x_start"},
    "crossing": {"type", "lanes", "lane_width", "corner_radius", "arm_length"},
    "parking": {
        "type", "lanes", "lane_width", "length", "x_start",
        "bay_length", "bay_width", "bays", "bays_start",
    },
}  # fmt: skip
""" The keys each road type takes """


class _Reader(_FormulaReader):
    """Turns YAML nodes into spec objects, raising SpecError with file, line and key."""

    def scenario_name(self, node: Node) -> str:
        """The ``name:`` of a scenario: it starts every scenario id, so it must be a safe id."""
        text = self.name(node, "scenario name")
        if not SCENARIO_ID.match(text):
            raise self.error(
                node,
                f"scenario name {text!r} may hold only letters, digits, '_', '.' and '-' (not "
                "first): it starts every scenario id, which becomes a file name on export",
            )
        return text

    # -- sections ------------------------------------------------------------------------

    def road(self, node: Node) -> RoadSpec:
        every = set().union(*_ROAD_KEYS.values())
        m = self.mapping(node, every, {"type"})
        kind = self.road_type(m)
        kwargs: dict[str, AnyValue] = {"kind": kind}
        kwargs.update((k, self.road_value(k, v)) for k, v in m.items() if k != "type")
        road = self.wrap(node, lambda: RoadSpec(**kwargs))
        self.wrap(node, road.regions)  # a region made empty by rounding names the road
        return road

    def road_type(self, m: dict[str, Node]) -> str:
        """The road's ``type``, known and with only keys that apply to it."""
        kind = self.string(m["type"])
        if kind not in _ROAD_KEYS:
            raise self.error(
                m["type"],
                f"unknown road type {kind!r}{_suggest(kind, _ROAD_KEYS)}; "
                f"allowed: {', '.join(_ROAD_KEYS)}",
            )
        for key, value in m.items():
            if key not in _ROAD_KEYS[kind]:
                raise self.error(
                    value,
                    f"key {key!r} does not apply to a {kind} road; "
                    f"its keys: {', '.join(sorted(_ROAD_KEYS[kind]))}",
                )
        return kind

    def road_value(self, key: str, value: Node) -> float:
        """A road dimension: a count (lanes, bays), a coordinate, or a positive length."""
        if key in ("lanes", "bays"):
            most = (MAX_LANES, "MAX_LANES") if key == "lanes" else (MAX_BAYS, "MAX_BAYS")
            return self.integer(value, minimum=1, maximum=most)
        if key in ("x_start", "bays_start"):
            return self.number(value)
        return self.number(value, positive=True)

    def time(self, node: Node) -> TimeSpec:
        m = self.mapping(node, {"slice_duration", "slices"}, {"slice_duration", "slices"})
        delta = self.number(m["slice_duration"], positive=True)
        slices = m["slices"]
        if isinstance(slices.value, dict):
            r = self.mapping(slices, {"min", "max"}, {"max"})
            hi = self.slice_count(r["max"])
            lo = _optional(r, "min", self.slice_count, 1)
            if lo > hi:
                raise self.error(slices, f"min ({lo}) must not exceed max ({hi}); swap them")
        else:
            lo = hi = self.slice_count(slices)
        try:
            return TimeSpec(slice_duration=delta, min_slices=lo, max_slices=hi)
        except SpecError as exc:
            where = m["slice_duration"] if exc.key == "time.slice_duration" else slices
            raise self.error(where, exc.message) from None

    def slice_count(self, node: Node) -> int:
        """A number of slices: a whole number from 1 to MAX_SLICES."""
        return self.integer(node, minimum=1, maximum=(MAX_SLICES, "MAX_SLICES"))

    def params(self, node: Node) -> VehicleParams:
        allowed = {
            "wheelbase", "front_overhang", "rear_overhang", "width", "max_steering_deg",
            "v_max", "v_max_reverse", "a_max", "a_min", "a_lat_max",
        }  # fmt: skip
        m = self.mapping(node, allowed)
        values = {k: self.number(v) for k, v in m.items()}
        return self.wrap(node, lambda: VehicleParams.from_json_dict(values))

    def intervals(self, node: Node) -> tuple[HeadingInterval, ...]:
        items = self.sequence(node)
        if not items:
            raise self.error(node, "needs at least one interval [low, high] in degrees")
        self.count(node, items, MAX_HEADING_INTERVALS, "heading intervals", "MAX_HEADING_INTERVALS")
        out = []
        for item in items:
            if not isinstance(item.value, list) or len(item.value) != 2:
                raise self.error(
                    item,
                    f"a heading interval is [low, high] in degrees, got {_kind(_plain(item))}; "
                    "write a list of intervals, e.g. [[0, 0], [-10, 10]]",
                )
            lo, hi = self.number(item.value[0]), self.number(item.value[1])
            if abs(lo) > 360 or abs(hi) > 360:
                raise self.error(item, f"headings are degrees in [-360, 360], got [{lo:g}, {hi:g}]")
            out.append(self.wrap(item, functools.partial(HeadingInterval.from_degrees, lo, hi)))
        return tuple(out)

    def actor(self, name: str, node: Node) -> ActorSpec:
        self.actor_name(name, node)
        m = self.mapping(node, {"params", "heading_intervals_deg", "static", "initial", "reverse"})
        params = _optional(m, "params", self.params, VehicleParams())
        if "static" in m:
            return self.static_actor(name, m, params)
        if "heading_intervals_deg" not in m:
            raise self.error(
                node,
                f"actor {name!r} needs heading_intervals_deg, e.g. [[0, 0], [-10, 10]] "
                "(or static: {region: ...} for a parked obstacle)",
            )
        intervals = self.intervals(m["heading_intervals_deg"])
        initial = _optional(m, "initial", lambda n: self.initial(n, intervals), InitialState())
        reverse = _optional(m, "reverse", self.boolean, False)
        return ActorSpec(
            name=name, params=params, intervals=intervals, initial=initial, reverse=reverse
        )

    def actor_name(self, name: str, node: Node) -> None:
        """An actor's name is an identifier of at most MAX_NAME_LENGTH characters."""
        if not _NAME.match(name):
            raise self.error(
                node,
                f"actor name {name!r} must be an identifier (letters, digits, '_'), e.g. car_1",
            )
        if len(name) > MAX_NAME_LENGTH:
            raise self.error(
                node,
                over_limit(
                    f"an actor name of {len(name)} characters", MAX_NAME_LENGTH, "MAX_NAME_LENGTH"
                ),
            )

    def static_actor(self, name: str, m: dict[str, Node], params: VehicleParams) -> ActorSpec:
        """A static obstacle: its pose, and none of a moving actor's keys."""
        for key in ("heading_intervals_deg", "initial", "reverse"):
            if key in m:
                raise self.error(
                    m[key], f"a static obstacle takes no {key}; remove it or remove 'static'"
                )
        static = self.static(m["static"], params)
        return ActorSpec(name=name, params=params, static=static)

    def static(self, node: Node, params: VehicleParams) -> StaticPose:
        m = self.mapping(node, {"x", "y", "heading_deg", "region"})
        heading = _optional(m, "heading_deg", lambda n: math.radians(self.number(n)), 0.0)
        if "region" in m:
            if "x" in m or "y" in m:
                raise self.error(
                    m["region"], "give either region or x and y, not both; remove one of them"
                )
            name = self.region_name(m["region"], "static obstacle")
            box = self.regions[name]
            # Centre the body in the region: the reference point sits center_offset behind it.
            cx, cy = (box.xlo + box.xhi) / 2, (box.ylo + box.yhi) / 2
            off = params.center_offset
            x, y = cx - off * math.cos(heading), cy - off * math.sin(heading)
            return StaticPose(x=x, y=y, heading=heading)
        if "x" not in m or "y" not in m:
            raise self.error(node, "a static obstacle needs x and y (or a region to stand in)")
        return StaticPose(x=self.number(m["x"]), y=self.number(m["y"]), heading=heading)

    def initial(self, node: Node, intervals: tuple[HeadingInterval, ...]) -> InitialState:
        m = self.mapping(node, {"x", "y", "heading_deg", "speed"})
        heading = _optional(m, "heading_deg", lambda n: self.initial_heading(n, intervals), None)
        speed = _optional(m, "speed", self.initial_speed, None)
        return InitialState(
            x=_optional(m, "x", self.number, None),
            y=_optional(m, "y", self.number, None),
            heading=heading,
            speed=speed,
        )

    def initial_heading(self, node: Node, intervals: tuple[HeadingInterval, ...]) -> float:
        """An initial ``heading_deg``, in radians; it must lie in one of the heading intervals."""
        deg = self.number(node)
        heading = math.radians(deg)
        if not any(_heading_in(heading, i) for i in intervals):
            raise self.error(
                node,
                f"initial heading {deg:g} deg lies outside every heading interval "
                f"({', '.join(i.describe() for i in intervals)}); change heading_deg or add "
                "an interval that contains it",
            )
        return heading

    def initial_speed(self, node: Node) -> tuple[float, float]:
        """An initial ``speed``: a number, or a non-empty range [min, max], in m/s (>= 0)."""
        if not isinstance(node.value, list):
            v = self.number(node, minimum=0)
            return (v, v)
        pair = self.sequence(node)
        if len(pair) != 2:
            raise self.error(node, "speed is a number or a range [min, max] in m/s")
        speed = (self.number(pair[0], minimum=0), self.number(pair[1], minimum=0))
        if speed[0] > speed[1]:
            raise self.error(
                node, f"speed range [{speed[0]:g}, {speed[1]:g}] is empty; write [min, max]"
            )
        return speed


def load_scenario(path: str | Path) -> ScenarioSpec:
    """Read and validate the abstract scenario in ``path``.

    Raises:
        SpecError: The file is unreadable, not YAML, or not a valid scenario; the message names the
            file, line and key and says what is allowed.
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_SCENARIO_FILE_BYTES:
                raise SpecError(
                    over_limit(
                        f"a scenario file of {size:,} bytes",
                        MAX_SCENARIO_FILE_BYTES,
                        "MAX_SCENARIO_FILE_BYTES",
                        "bytes",
                    ),
                    file=str(p),
                )
            raw = fh.read(MAX_SCENARIO_FILE_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"cannot read the scenario: {exc.strerror or exc}", file=str(p)) from None
    if len(raw) > MAX_SCENARIO_FILE_BYTES:  # a pipe or a file that grew while it was read
        raise SpecError(
            over_limit(
                "the scenario file", MAX_SCENARIO_FILE_BYTES, "MAX_SCENARIO_FILE_BYTES", "bytes"
            ),
            file=str(p),
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise SpecError(
            f"the scenario is not UTF-8 text (byte {raw[exc.start]:#04x} at column {column} "
            "cannot be decoded); save it as UTF-8",
            file=str(p),
            line=line,
        ) from None
    return parse_scenario(text, source=str(p), name=_stem_name(p.stem))


def parse_scenario(text: str, *, source: str = "<string>", name: str = "scenario") -> ScenarioSpec:
    """Parse an abstract scenario from YAML text (see :func:`load_scenario`)."""
    root = _compose(text, source)
    r = _Reader(source)
    m = _top_level(r, root)
    spec_name = _optional(m, "name", r.scenario_name, name)
    if "description" in m:
        r.string(m["description"])
    road = r.road(m["road"])
    time = r.time(m["time"])
    user_regions: dict[str, Box] = _optional(
        m, "regions", lambda n: r.user_regions(n, road.regions()), {}
    )
    r.regions, r.road_kind = {**road.regions(), **user_regions}, road.kind
    actors = _actors(r, m["actors"] if "actors" in m else m["vehicles"])
    r.actor_names = tuple(a.name for a in actors)
    if "quantities" in m:
        r.quantities = r.quantity_defs(m["quantities"])
    encoding = _optional(m, "encoding", lambda n: _encoding(r, n), EncodingConfig())
    on_road, collisions = _optional(m, "options", lambda n: _options(r, n), (True, False))
    scenes = _scenes(r, m["scenes"])
    _check_slices_fit(r, m["time"], time, scenes)
    always = tuple(r.formula(f) for f in _items(r, m, "always"))
    constraints = tuple(r.constraint(c, time) for c in _items(r, m, "constraints"))
    _check_atom_count(r, root, scenes, always, constraints)
    coverage = _coverage(r, m, time)
    return r.wrap(
        root,
        lambda: ScenarioSpec(
            name=spec_name,
            road=road,
            actors=actors,
            time=time,
            scenes=scenes,
            always=always,
            constraints=constraints,
            regions=user_regions,
            encoding=encoding,
            on_road=on_road,
            collisions=collisions,
            coverage=coverage,
            quantities=r.quantities,
            source=source,
        ),
    )


def _check_slices_fit(
    r: _Reader, node: Node, time: TimeSpec, scenes: tuple[SceneSpec, ...]
) -> None:
    """The longest horizon has a slice for every scene (``node`` is the ``time`` section)."""
    if time.max_slices < len(scenes):
        raise r.error(
            _slices_node(node),
            f"allows at most {time.max_slices} slices, fewer than the {len(scenes)} scenes: "
            "every scene needs at least one slice",
        )


def _top_level(r: _Reader, root: Node) -> dict[str, Node]:
    """The scenario's top-level mapping: known keys, the required ones, actors or vehicles."""
    allowed = {
        "name", "description", "road", "time", "encoding", "actors", "vehicles",
        "regions", "options", "quantities", "always", "constraints", "scenes", "coverage",
    }  # fmt: skip
    if not isinstance(root.value, dict):
        raise r.error(
            root,
            "a scenario must be a mapping with keys road, time, actors, scenes, ... "
            f"(see tscenv/data/scenarios/), got {_kind(root.value)}",
        )
    m = r.mapping(root, allowed, {"road", "time", "scenes"})
    if "actors" in m and "vehicles" in m:
        raise r.error(
            m["vehicles"], "give either 'actors' or 'vehicles' (they are synonyms), not both"
        )
    if "actors" not in m and "vehicles" not in m:
        raise r.error(root, "missing key 'actors' (the vehicles and obstacles, by name)")
    return m


def _coverage(r: _Reader, m: dict[str, Node], time: TimeSpec) -> tuple[Feature, ...]:
    """The ``coverage`` list of features (at most MAX_FEATURES)."""
    coverage_nodes = _items(r, m, "coverage")
    if coverage_nodes:
        r.count(m["coverage"], coverage_nodes, MAX_FEATURES, "features", "MAX_FEATURES")
    return tuple(r.feature(c, time) for c in coverage_nodes)


def _options(r: _Reader, node: Node) -> tuple[bool, bool]:
    """The ``options`` section: (on_road, collisions), by default (True, False)."""
    o = r.mapping(node, {"on_road", "collisions"})
    on_road = _optional(o, "on_road", r.boolean, True)
    collisions = _optional(o, "collisions", r.boolean, False)
    return on_road, collisions


def _slices_node(time: Node) -> Node:
    """The node of ``time.slices`` (the whole ``time`` section when it has none)."""
    return time.value.get("slices", time) if isinstance(time.value, dict) else time


def _actors(r: _Reader, node: Node) -> tuple[ActorSpec, ...]:
    """The ``actors`` (or ``vehicles``) mapping: at least one actor, one of them moving."""
    actors_map = r.named(node, "an actor (heading_intervals_deg, params, ...)")
    if not actors_map:
        raise r.error(node, "needs at least one actor, e.g. ego: {heading_intervals_deg: ...}")
    r.count(node, actors_map, MAX_ACTORS, "actors", "MAX_ACTORS")
    actors = tuple(r.actor(n, v) for n, v in actors_map.items())
    if all(a.static is not None for a in actors):
        raise r.error(node, "needs at least one moving actor (one with heading_intervals_deg)")
    return actors


def _encoding(r: _Reader, node: Node) -> EncodingConfig:
    """The ``encoding`` section; a key it leaves out keeps :class:`EncodingConfig`'s default."""
    e = r.mapping(node, _ENCODING_KEYS.keys())
    kwargs = {field: read(r, e[key]) for key, (field, read) in _ENCODING_KEYS.items() if key in e}
    return r.wrap(node, lambda: EncodingConfig(**kwargs))


_ENCODING_KEYS: dict[str, tuple[str, Callable[[_Reader, Node], AnyValue]]] = {
    "degree": ("degree", lambda r, n: r.integer(n, minimum=2, maximum=(MAX_DEGREE, "MAX_DEGREE"))),
    "acc_bound": ("acc_bound", lambda r, n: r.choice(n, get_args(AccBound))),
    "continuity": ("continuity", lambda r, n: r.choice(n, get_args(Continuity))),
    "steering_rate_max_deg": (
        "steering_rate_max",
        lambda r, n: math.radians(r.number(n, positive=True)),
    ),
    "turn_speed_min": ("turn_speed_min", lambda r, n: r.number(n, positive=True)),
}
""" The YAML keys of the ``encoding`` section: the field each sets, and how it is read (in this
order, which is the order their errors are found in) """


def _items(r: _NodeReader, m: dict[str, Node], key: str) -> list[Node]:
    return _optional(m, key, r.sequence, [])


def _optional(m: Mapping[str, Node], key: str, read: Callable[[Node], T], default: T) -> T:
    """``read(m[key])``, or ``default`` where the mapping has no ``key``."""
    return read(m[key]) if key in m else default


def _stem_name(stem: str) -> str:
    """The scenario name a file name gives: its stem, with characters an id may not hold as _.

    Scenario ids are ``<name>-<index>`` and become file names on export (``SCENARIO_ID``).
    """
    name = re.sub(r"[^A-Za-z0-9_.\-]", "_", stem).lstrip(".-")[:MAX_NAME_LENGTH]
    return name or "scenario"


def _heading_in(heading: float, interval: HeadingInterval) -> bool:
    for k in (-1, 0, 1):
        h = heading + 2 * math.pi * k
        if interval.lo - 1e-12 <= h <= interval.hi + 1e-12:
            return True
    return False
