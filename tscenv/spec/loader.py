"""Read an abstract scenario from YAML with a safe loader, keeping the line of every value.

Only plain YAML is accepted (mappings, sequences, strings, numbers, booleans): no tags, so a spec
cannot construct Python objects, and nothing in it names other files to read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any as AnyValue

import yaml

from tscenv.errors import SpecError
from tscenv.spec.config import EncodingConfig
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scenario import (
    ActorSpec,
    InitialState,
    ScenarioSpec,
    SceneSpec,
    StaticPose,
    TimeSpec,
)
from tscenv.spec.scene import All, Any, Formula, Linear, parse_atom
from tscenv.spec.vehicle import HeadingInterval, VehicleParams

_PLAIN_TAGS = {
    "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq",
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}


@dataclass(frozen=True, slots=True)
class Node:
    """A YAML value with where it came from."""

    value: AnyValue
    """ dict[str, Node], list[Node] or a scalar """
    line: int
    """ 1-based line """
    key: str
    """ Dotted key path, e.g. ``actors.ego.params.wheelbase`` """


class _Reader:
    """Turns YAML nodes into spec objects, raising SpecError with file, line and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, node: Node, message: str) -> SpecError:
        return SpecError(message, file=self.source, line=node.line, key=node.key or None)

    # -- generic -------------------------------------------------------------------------

    def mapping(self, node: Node, allowed: set[str], required: set[str] = frozenset()) -> dict[str, Node]:  # type: ignore[assignment]
        if not isinstance(node.value, dict):
            raise self.error(node, f"must be a mapping with keys {sorted(allowed)}, got {_kind(node.value)}")
        unknown = sorted(set(node.value) - allowed)
        if unknown:
            raise self.error(
                node.value[unknown[0]], f"unknown key {unknown[0]!r}; allowed: {', '.join(sorted(allowed))}"
            )
        missing = sorted(required - set(node.value))
        if missing:
            raise self.error(node, f"missing key {missing[0]!r}")
        return dict(node.value)

    def sequence(self, node: Node) -> list[Node]:
        if not isinstance(node.value, list):
            raise self.error(node, f"must be a list, got {_kind(node.value)}")
        return list(node.value)

    def number(self, node: Node, *, positive: bool = False, minimum: float | None = None) -> float:
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.error(node, f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.error(node, f"must be positive, got {v!r}")
        if minimum is not None and v < minimum:
            raise self.error(node, f"must be >= {minimum:g}, got {v!r}")
        return float(v)

    def integer(self, node: Node, *, minimum: int) -> int:
        v = node.value
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(node, f"must be an integer, got {v!r}")
        if v < minimum:
            raise self.error(node, f"must be >= {minimum}, got {v}")
        return int(v)

    def string(self, node: Node) -> str:
        if not isinstance(node.value, str) or not node.value.strip():
            raise self.error(node, f"must be a non-empty string, got {node.value!r}")
        return node.value.strip()

    def boolean(self, node: Node) -> bool:
        if not isinstance(node.value, bool):
            raise self.error(node, f"must be true or false, got {node.value!r}")
        return node.value

    def wrap(self, node: Node, build: AnyValue) -> AnyValue:
        """Call ``build()``; a SpecError without a location gets this node's."""
        try:
            return build()
        except SpecError as exc:
            if exc.file is not None:
                raise
            key = f"{node.key}.{exc.key}" if exc.key and node.key else (exc.key or node.key)
            raise SpecError(exc.message, file=self.source, line=node.line, key=key or None) from None

    # -- sections ------------------------------------------------------------------------

    def road(self, node: Node) -> RoadSpec:
        fields = {
            "type", "lanes", "lane_width", "length", "x_start", "corner_radius",
            "arm_length", "bay_length", "bay_width", "bays", "bays_start",
        }  # fmt: skip
        m = self.mapping(node, fields, {"type"})
        kind = self.string(m.pop("type"))
        if kind not in ("straight", "crossing", "parking"):
            raise self.error(node.value["type"], f"unknown road type {kind!r}; allowed: straight, crossing, parking")
        kwargs: dict[str, AnyValue] = {"kind": kind}
        for key, value in m.items():
            if key in ("lanes", "bays"):
                kwargs[key] = self.integer(value, minimum=1)
            elif key == "x_start" or key == "bays_start":
                kwargs[key] = self.number(value)
            else:
                kwargs[key] = self.number(value, positive=True)
        return self.wrap(node, lambda: RoadSpec(**kwargs))  # type: ignore[no-any-return]

    def time(self, node: Node) -> TimeSpec:
        m = self.mapping(node, {"slice_duration", "slices"}, {"slice_duration", "slices"})
        delta = self.number(m["slice_duration"], positive=True)
        slices = m["slices"]
        if isinstance(slices.value, dict):
            r = self.mapping(slices, {"min", "max"}, {"max"})
            hi = self.integer(r["max"], minimum=1)
            lo = self.integer(r["min"], minimum=1) if "min" in r else 1
            if lo > hi:
                raise self.error(slices, f"min ({lo}) must not exceed max ({hi})")
        else:
            lo = hi = self.integer(slices, minimum=1)
        return self.wrap(node, lambda: TimeSpec(slice_duration=delta, min_slices=lo, max_slices=hi))  # type: ignore[no-any-return]

    def params(self, node: Node) -> VehicleParams:
        allowed = {
            "wheelbase", "front_overhang", "rear_overhang", "width", "max_steering_deg",
            "v_max", "v_max_reverse", "a_max", "a_min", "a_lat_max",
        }  # fmt: skip
        m = self.mapping(node, allowed)
        values = {k: self.number(v) for k, v in m.items()}
        return self.wrap(node, lambda: VehicleParams.from_json_dict(values))  # type: ignore[no-any-return]

    def intervals(self, node: Node) -> tuple[HeadingInterval, ...]:
        items = self.sequence(node)
        if not items:
            raise self.error(node, "needs at least one interval [low, high] in degrees")
        out = []
        for item in items:
            pair = self.sequence(item)
            if len(pair) != 2:
                raise self.error(item, f"a heading interval is [low, high] in degrees, got {item.value!r}")
            lo, hi = self.number(pair[0]), self.number(pair[1])
            if abs(lo) > 360 or abs(hi) > 360:
                raise self.error(item, f"headings are degrees in [-360, 360], got [{lo:g}, {hi:g}]")
            out.append(self.wrap(item, lambda lo=lo, hi=hi: HeadingInterval.from_degrees(lo, hi)))
        return tuple(out)

    def actor(self, name: str, node: Node, regions: dict[str, Box]) -> ActorSpec:
        m = self.mapping(node, {"params", "heading_intervals_deg", "static", "initial", "reverse"})
        params = self.params(m["params"]) if "params" in m else VehicleParams()
        if "static" in m:
            if "heading_intervals_deg" in m or "initial" in m or "reverse" in m:
                raise self.error(
                    m["static"], "a static obstacle takes no heading_intervals_deg, initial or reverse"
                )
            return ActorSpec(name=name, params=params, static=self.static(m["static"], params, regions))
        if "heading_intervals_deg" not in m:
            raise self.error(node, f"actor {name!r} needs heading_intervals_deg, e.g. [[0, 0], [-10, 10]]")
        intervals = self.intervals(m["heading_intervals_deg"])
        initial = self.initial(m["initial"], intervals) if "initial" in m else InitialState()
        reverse = self.boolean(m["reverse"]) if "reverse" in m else False
        return ActorSpec(
            name=name, params=params, intervals=intervals, initial=initial, reverse=reverse
        )

    def static(self, node: Node, params: VehicleParams, regions: dict[str, Box]) -> StaticPose:
        m = self.mapping(node, {"x", "y", "heading_deg", "region"})
        heading = math.radians(self.number(m["heading_deg"])) if "heading_deg" in m else 0.0
        if "region" in m:
            if "x" in m or "y" in m:
                raise self.error(m["region"], "give either region or x and y, not both")
            name = self.string(m["region"])
            if name not in regions:
                raise self.error(m["region"], f"unknown region {name!r}; known: {', '.join(sorted(regions))}")
            box = regions[name]
            # Centre the body in the region: the reference point sits centre_offset behind the centre.
            cx, cy = (box.xlo + box.xhi) / 2, (box.ylo + box.yhi) / 2
            off = params.center_offset
            return StaticPose(x=cx - off * math.cos(heading), y=cy - off * math.sin(heading), heading=heading)
        if "x" not in m or "y" not in m:
            raise self.error(node, "a static obstacle needs x and y (or a region to stand in)")
        return StaticPose(x=self.number(m["x"]), y=self.number(m["y"]), heading=heading)

    def initial(self, node: Node, intervals: tuple[HeadingInterval, ...]) -> InitialState:
        m = self.mapping(node, {"x", "y", "heading_deg", "speed"})
        heading = None
        if "heading_deg" in m:
            deg = self.number(m["heading_deg"])
            heading = math.radians(deg)
            if not any(_heading_in(heading, i) for i in intervals):
                raise self.error(
                    m["heading_deg"],
                    f"initial heading {deg:g} deg lies outside every heading interval "
                    f"({', '.join(i.describe() for i in intervals)})",
                )
        speed = None
        if "speed" in m:
            s = m["speed"]
            if isinstance(s.value, list):
                pair = self.sequence(s)
                if len(pair) != 2:
                    raise self.error(s, "speed is a number or a range [min, max] in m/s")
                speed = (self.number(pair[0], minimum=0), self.number(pair[1], minimum=0))
                if speed[0] > speed[1]:
                    raise self.error(s, f"speed range [{speed[0]:g}, {speed[1]:g}] is empty")
            else:
                v = self.number(s, minimum=0)
                speed = (v, v)
        return InitialState(
            x=self.number(m["x"]) if "x" in m else None,
            y=self.number(m["y"]) if "y" in m else None,
            heading=heading,
            speed=speed,
        )

    def formula(self, node: Node) -> Formula:
        if isinstance(node.value, str):
            return self.wrap(node, lambda: parse_atom(node.value))  # type: ignore[no-any-return]
        if isinstance(node.value, dict):
            m = self.mapping(node, {"all", "any"})
            if len(m) != 1:
                raise self.error(node, "a combination has exactly one key, 'all' or 'any'")
            ((kind, items),) = m.items()
            parts = tuple(self.formula(i) for i in self.sequence(items))
            if not parts:
                raise self.error(items, f"'{kind}' needs at least one item")
            return All(parts) if kind == "all" else Any(parts)
        raise self.error(node, f"an atom is a string like 'in_lane(ego, right)', got {_kind(node.value)}")

    def scene(self, node: Node, index: int) -> SceneSpec:
        m = self.mapping(node, {"name", "all", "any", "description"}, {"name"})
        name = self.string(m["name"])
        kinds = [k for k in ("all", "any") if k in m]
        if len(kinds) != 1:
            raise self.error(node, f"scene {name!r} needs exactly one of 'all' or 'any'")
        parts = tuple(self.formula(i) for i in self.sequence(m[kinds[0]]))
        if not parts:
            raise self.error(m[kinds[0]], f"scene {name!r} has no atoms")
        formula: Formula = All(parts) if kinds[0] == "all" else Any(parts)
        return SceneSpec(name=name, formula=formula, line=node.line)

    def constraint(self, node: Node) -> Linear:
        text = self.string(node)
        atom = self.wrap(node, lambda: parse_atom(text, timed=True))
        assert isinstance(atom, Linear)  # parse_atom(timed=True) returns only linear relations
        return atom

    def regions(self, node: Node) -> dict[str, Box]:
        m = self.mapping(node, set(node.value) if isinstance(node.value, dict) else set())
        out = {}
        for name, value in m.items():
            box = self.sequence(value)
            if len(box) != 4:
                raise self.error(value, "a region is [xlo, xhi, ylo, yhi] in metres")
            xlo, xhi, ylo, yhi = (self.number(v) for v in box)
            out[name] = self.wrap(value, lambda a=(xlo, xhi, ylo, yhi): Box(*a))
        return out


def load_scenario(path: str | Path) -> ScenarioSpec:
    """Read and validate the abstract scenario in ``path``.

    Raises:
        SpecError: The file is unreadable, not YAML, or not a valid scenario; the message names the
            file, line and key and says what is allowed.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"cannot read the scenario: {exc.strerror}", file=str(p)) from None
    except UnicodeDecodeError:
        raise SpecError("the scenario is not UTF-8 text", file=str(p)) from None
    return parse_scenario(text, source=str(p), name=p.stem)


def parse_scenario(text: str, *, source: str = "<string>", name: str = "scenario") -> ScenarioSpec:
    """Parse an abstract scenario from YAML text (see :func:`load_scenario`)."""
    root = _compose(text, source)
    r = _Reader(source)
    allowed = {
        "name", "description", "road", "time", "encoding", "actors", "vehicles",
        "regions", "options", "always", "constraints", "scenes",
    }  # fmt: skip
    m = r.mapping(root, allowed, {"road", "time", "scenes"})
    if ("actors" in m) == ("vehicles" in m):
        raise r.error(root, "needs exactly one of 'actors' or 'vehicles' (they are synonyms)")
    road = r.road(m["road"])
    user_regions = r.regions(m["regions"]) if "regions" in m else {}
    regions = {**road.regions(), **user_regions}
    actors_node = m.get("actors") or m["vehicles"]
    actors_map = r.mapping(actors_node, set(actors_node.value) if isinstance(actors_node.value, dict) else set())
    if not actors_map:
        raise r.error(actors_node, "needs at least one actor")
    actors = tuple(r.actor(n, v, regions) for n, v in actors_map.items())
    encoding = EncodingConfig()
    if "encoding" in m:
        e = r.mapping(m["encoding"], {"degree", "acc_bound"})
        degree = r.integer(e["degree"], minimum=2) if "degree" in e else 2
        acc = r.string(e["acc_bound"]) if "acc_bound" in e else "tight"
        if acc not in ("paper", "tight"):
            raise r.error(e["acc_bound"], f"must be 'paper' or 'tight', got {acc!r}")
        encoding = EncodingConfig(degree=degree, acc_bound=acc)  # type: ignore[arg-type]
    on_road, collisions = True, False
    if "options" in m:
        o = r.mapping(m["options"], {"on_road", "collisions"})
        on_road = r.boolean(o["on_road"]) if "on_road" in o else True
        collisions = r.boolean(o["collisions"]) if "collisions" in o else False
    scenes = tuple(r.scene(s, i) for i, s in enumerate(r.sequence(m["scenes"])))
    always = tuple(r.formula(f) for f in r.sequence(m["always"])) if "always" in m else ()
    constraints = tuple(r.constraint(c) for c in r.sequence(m["constraints"])) if "constraints" in m else ()
    spec_name = r.string(m["name"]) if "name" in m else name
    return r.wrap(  # type: ignore[no-any-return]
        root,
        lambda: ScenarioSpec(
            name=spec_name,
            road=road,
            actors=actors,
            time=r.time(m["time"]),
            scenes=scenes,
            always=always,
            constraints=constraints,
            regions=user_regions,
            encoding=encoding,
            on_road=on_road,
            collisions=collisions,
            source=source,
        ),
    )


def _compose(text: str, source: str) -> Node:
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise SpecError(f"not valid YAML: {problem}", file=source, line=line) from None
    if root is None:
        raise SpecError("the scenario file is empty", file=source)
    constructor = yaml.SafeLoader("")
    return _convert(root, "", source, constructor)


def _convert(node: yaml.Node, key: str, source: str, constructor: yaml.SafeLoader) -> Node:
    line = node.start_mark.line + 1
    if node.tag not in _PLAIN_TAGS:
        raise SpecError(
            f"YAML tag {node.tag!r} is not allowed: a scenario holds only plain values",
            file=source,
            line=line,
            key=key or None,
        )
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Node] = {}
        for k, v in node.value:
            name = constructor.construct_object(k) if isinstance(k, yaml.ScalarNode) else None
            if not isinstance(name, (str, int, float)) or isinstance(name, bool):
                raise SpecError("mapping keys must be names", file=source, line=k.start_mark.line + 1)
            name = str(name)
            if name in out:
                raise SpecError(f"duplicate key {name!r}", file=source, line=k.start_mark.line + 1, key=key or None)
            out[name] = _convert(v, f"{key}.{name}" if key else name, source, constructor)
        return Node(out, line, key)
    if isinstance(node, yaml.SequenceNode):
        return Node([_convert(v, f"{key}[{i}]", source, constructor) for i, v in enumerate(node.value)], line, key)
    try:
        value = constructor.construct_object(node)
    except yaml.YAMLError as exc:
        raise SpecError(f"cannot read value: {exc}", file=source, line=line, key=key or None) from None
    return Node(value, line, key)


def _kind(value: AnyValue) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing"
    return f"{type(value).__name__} {value!r}"


def _heading_in(heading: float, interval: HeadingInterval) -> bool:
    for k in (-1, 0, 1):
        h = heading + 2 * math.pi * k
        if interval.lo - 1e-12 <= h <= interval.hi + 1e-12:
            return True
    return False
