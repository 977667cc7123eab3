"""Read an abstract scenario from YAML with a safe loader, keeping the line of every value.

Only plain YAML is accepted (mappings, sequences, strings, numbers, booleans; anchors, aliases and
``<<`` merge keys): no tags, so a spec cannot construct Python objects, and nothing in it names
other files to read. Every error is a :class:`~tscenv.errors.SpecError` naming file, line and key.
The YAML is composed into a tree of line-keeping nodes by :mod:`tscenv.spec.yaml_tree`; this
module reads the scenario's sections from those nodes.
"""

from __future__ import annotations

import difflib
import functools
import math
import os
import re
from collections.abc import Callable, Collection, Iterable, Mapping
from pathlib import Path
from typing import Any as AnyValue
from typing import TypeVar, get_args

from tscenv.errors import SpecError
from tscenv.spec.config import AccBound, Continuity, EncodingConfig, choice_problem
from tscenv.spec.coverage import Feature, parse_feature
from tscenv.spec.limits import (
    MAX_ACTORS,
    MAX_BAYS,
    MAX_DEGREE,
    MAX_FEATURES,
    MAX_FORMULA_ATOMS,
    MAX_HEADING_INTERVALS,
    MAX_LANES,
    MAX_MAGNITUDE,
    MAX_NAME_LENGTH,
    MAX_QUANTITIES,
    MAX_REGIONS,
    MAX_SCENARIO_FILE_BYTES,
    MAX_SCENES,
    MAX_SLICES,
    SCENARIO_ID,
    over_limit,
)
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scenario import (
    ActorSpec,
    InitialState,
    ScenarioSpec,
    SceneSpec,
    StaticPose,
    TimeSpec,
)
from tscenv.spec.scene import (
    All,
    Any,
    Formula,
    InRegion,
    Linear,
    actors_of,
    atoms_of,
    parse_atom,
    parse_quantity,
    slice_boundary,
)
from tscenv.spec.vehicle import HeadingInterval, VehicleParams
from tscenv.spec.yaml_tree import Node, _child, _compose, _joined_key, _kind, _plain

T = TypeVar("T")

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_EXPONENT = re.compile(r"[-+]?\d+(\.\d*)?[eE][-+]?\d+\Z")

_ROAD_KEYS = {
    "straight": {"type", "lanes", "lane_width", "length", "x_start"},
    "crossing": {"type", "lanes", "lane_width", "corner_radius", "arm_length"},
    "parking": {
        "type", "lanes", "lane_width", "length", "x_start",
        "bay_length", "bay_width", "bays", "bays_start",
    },
}  # fmt: skip
""" The keys each road type takes """


class _Reader:
    """Turns YAML nodes into spec objects, raising SpecError with file, line and key."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.actor_names: tuple[str, ...] = ()
        self.regions: dict[str, Box] = {}
        self.road_kind = ""
        self.quantities: dict[str, Linear] = {}

    def error(self, node: Node, message: str) -> SpecError:
        return SpecError(message, file=self.source, line=node.line, key=node.key or None)

    # -- generic -------------------------------------------------------------------------

    def mapping(
        self, node: Node, allowed: Collection[str], required: Collection[str] = ()
    ) -> dict[str, Node]:
        if not isinstance(node.value, dict):
            raise self.error(
                node,
                f"must be a mapping with keys {', '.join(sorted(allowed))}, "
                f"got {_kind(node.value)}",
            )
        for name, value in node.value.items():
            if name not in allowed:
                raise self.error(
                    value,
                    f"unknown key {name!r}{_suggest(name, allowed)}; "
                    f"allowed: {', '.join(sorted(allowed))}",
                )
        for name in sorted(required):
            if name not in node.value:
                raise self.error(
                    node, f"missing key {name!r} (required here: {', '.join(sorted(required))})"
                )
        return dict(node.value)

    def named(self, node: Node, what: str) -> dict[str, Node]:
        """A mapping from user-chosen names to ``what``."""
        if not isinstance(node.value, dict):
            raise self.error(
                node, f"must be a mapping from a name to {what}, got {_kind(node.value)}"
            )
        return dict(node.value)

    def sequence(self, node: Node) -> list[Node]:
        if not isinstance(node.value, list):
            raise self.error(
                node, f"must be a list (one '- item' per line), got {_kind(node.value)}"
            )
        return list(node.value)

    def number(
        self,
        node: Node,
        *,
        positive: bool = False,
        minimum: float | None = None,
        maximum: float = MAX_MAGNITUDE,
    ) -> float:
        v = node.value
        problem = _numeric_text_problem(v)
        if problem:
            raise self.error(node, problem)
        value = self._finite(node)
        if abs(value) > maximum:
            name = "MAX_MAGNITUDE" if maximum == MAX_MAGNITUDE else "its range"
            raise self.error(node, over_limit(f"{value:g}", maximum, name))
        problem = _bound_problem(v, value, positive=positive, minimum=minimum)
        if problem:
            raise self.error(node, problem)
        return value

    def _finite(self, node: Node) -> float:
        """The node's value as a finite float; it must be a YAML number (not a boolean)."""
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(node, f"must be a number, got {_kind(v)}")
        try:
            value = float(v)
        except OverflowError:
            raise self.error(node, f"is too large for a number: {str(v)[:20]}...") from None
        if not math.isfinite(value):
            raise self.error(node, f"must be a finite number, got {v!r}")
        return value

    def integer(self, node: Node, *, minimum: int, maximum: tuple[int, str] | None = None) -> int:
        """A whole number >= minimum and, with ``maximum`` (limit, its name), <= the limit."""
        v = node.value
        if _is_whole_float(v):
            self._check_most(node, v, f"{v:g}", maximum)
            raise self.error(node, f"must be a whole number, got {v!r}; write {int(v)}")
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(node, f"must be a whole number >= {minimum}, got {_kind(v)}")
        if v < minimum:
            raise self.error(node, f"must be a whole number >= {minimum}, got {_short(v)}")
        self._check_most(node, v, _short(v), maximum)
        return int(v)

    def _check_most(
        self, node: Node, value: float, shown: str, maximum: tuple[int, str] | None
    ) -> None:
        """With ``maximum`` (limit, its name), ``value`` (written ``shown``) is <= the limit."""
        if maximum is not None and value > maximum[0]:
            raise self.error(node, over_limit(shown, *maximum))

    def string(self, node: Node) -> str:
        if not isinstance(node.value, str) or not node.value.strip():
            raise self.error(node, f"must be a non-empty string, got {_kind(node.value)}")
        return node.value.strip()

    def name(self, node: Node, what: str) -> str:
        """A user-chosen name (a scene's): a non-empty string of at most MAX_NAME_LENGTH."""
        text = self.string(node)
        if len(text) > MAX_NAME_LENGTH:
            raise self.error(
                node,
                over_limit(
                    f"a {what} of {len(text)} characters", MAX_NAME_LENGTH, "MAX_NAME_LENGTH"
                ),
            )
        return text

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

    def count(
        self, node: Node, items: Collection[AnyValue], most: int, what: str, name: str
    ) -> None:
        """At most ``most`` items (the limit ``name`` of ``tscenv.spec.limits``)."""
        if len(items) > most:
            raise self.error(node, over_limit(f"{len(items)} {what}", most, name))

    def choice(self, node: Node, choices: Collection[str]) -> str:
        """One of the strings ``choices``."""
        text = self.string(node)
        problem = choice_problem(text, choices)
        if problem:
            raise self.error(node, problem)
        return text

    def boolean(self, node: Node) -> bool:
        if not isinstance(node.value, bool):
            raise self.error(node, f"must be true or false, got {_kind(node.value)}")
        return node.value

    def wrap(self, node: Node, build: Callable[[], T]) -> T:
        """Call ``build()``; a SpecError without a location gets this node's (or its key's)."""
        try:
            return build()
        except SpecError as exc:
            if exc.file is not None:
                raise
            raise self.located(node, exc) from None

    def located(self, node: Node, exc: SpecError) -> SpecError:
        """``exc`` placed at the child its key names, or else at ``node`` with the keys joined."""
        child = _child(node, exc.key)
        if child is not None:
            return self.error(child, exc.message)
        key = _joined_key(node.key, exc.key)
        return SpecError(exc.message, file=self.source, line=node.line, key=key or None)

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

    def region_name(self, node: Node, what: str) -> str:
        name = node.value if isinstance(node.value, str) else str(_plain(node))
        if name not in self.regions:
            raise self.error(
                node,
                f"{what}: unknown lane or region {name!r}{_suggest(name, self.regions)}; "
                f"this {self.road_kind} road has: {', '.join(sorted(self.regions))} "
                "(define more under 'regions:' as [xlo, xhi, ylo, yhi])",
            )
        return name

    def check_atoms(self, node: Node, formula: Formula) -> None:
        """Every actor and region an atom names exists."""
        for atom in atoms_of(formula):
            for actor in actors_of(atom):
                if actor not in self.actor_names:
                    raise self.error(
                        node,
                        f"atom {atom.text!r} names unknown actor {actor!r}"
                        f"{_suggest(actor, self.actor_names)}; "
                        f"actors: {', '.join(self.actor_names)}",
                    )
            if isinstance(atom, InRegion):
                self.region_name(Node(atom.region, node.line, node.key), f"atom {atom.text!r}")

    def formula(self, node: Node) -> Formula:
        if isinstance(node.value, str):
            atom = self.wrap(node, lambda: parse_atom(node.value, quantities=self.quantities))
            self.check_atoms(node, atom)
            return atom
        if isinstance(node.value, dict):
            for key, value in node.value.items():
                if key not in ("all", "any"):
                    raise self.error(
                        value,
                        f"unknown key {key!r}: an item is an atom string like "
                        "'in_lane(ego, right)' or a combination {all: [...]} or {any: [...]}",
                    )
            m = dict(node.value)
            if len(m) != 1:
                raise self.error(node, "a combination has exactly one key, 'all' or 'any'")
            ((kind, items),) = m.items()
            return self.junction(kind, items, f"'{kind}' needs at least one item")
        raise self.error(
            node, f"an atom is a string like 'in_lane(ego, right)', got {_kind(node.value)}"
        )

    def scene(self, node: Node) -> SceneSpec:
        m = self.mapping(node, {"name", "all", "any", "description"}, {"name"})
        name = self.name(m["name"], "scene name")
        if "description" in m:
            self.string(m["description"])
        kinds = [k for k in ("all", "any") if k in m]
        if len(kinds) != 1:
            raise self.error(node, f"scene {name!r} needs exactly one of 'all' or 'any'")
        empty = f"scene {name!r} has no atoms; list at least one"
        formula = self.junction(kinds[0], m[kinds[0]], empty)
        return SceneSpec(name=name, formula=formula, line=node.line)

    def junction(self, kind: str, node: Node, empty: str) -> Formula:
        """``All`` or ``Any`` (``kind``) of the formulas listed in ``node`` (at least one)."""
        parts = tuple(self.formula(i) for i in self.sequence(node))
        if not parts:
            raise self.error(node, empty)
        return All(parts) if kind == "all" else Any(parts)

    def feature(self, node: Node, time: TimeSpec) -> Feature:
        text = self.string(node)
        return self.wrap(
            node,
            lambda: parse_feature(
                text,
                self.actor_names,
                end_time=time.max_slices * time.slice_duration,
                slice_duration=time.slice_duration,
                quantities=self.quantities,
            ),
        )

    def quantity_defs(self, node: Node) -> dict[str, Linear]:
        """The ``quantities:`` section: name -> linear expression over the actors' attributes."""
        out: dict[str, Linear] = {}
        items = self.named(node, "a linear expression, e.g. gap: other.rear - ego.front")
        self.count(node, items, MAX_QUANTITIES, "quantities", "MAX_QUANTITIES")
        for name, value in items.items():
            if name in self.actor_names:
                raise self.error(value, f"quantity name {name!r} is an actor's; choose another")
            text = self.string(value)
            q = self.wrap(value, functools.partial(parse_quantity, name, text, dict(out)))
            self.check_atoms(value, q)
            out[name] = q
        return out

    def constraint(self, node: Node, time: TimeSpec) -> Linear:
        text = self.string(node)
        atom = self.wrap(node, lambda: parse_atom(text, timed=True, quantities=self.quantities))
        if not isinstance(atom, Linear):  # parse_atom(timed=True) returns only linear relations
            raise self.error(node, f"{text!r} is not a linear relation")
        self.check_atoms(node, atom)
        delta = time.slice_duration
        for term in atom.terms:
            if term.time is None or math.isinf(term.time):
                continue
            k = slice_boundary(term.time, delta)
            if k is None:
                raise self.error(
                    node,
                    f"time {term.time:g} s in {text!r} is not a slice boundary: slices are "
                    f"{delta:g} s long, so use a multiple of {delta:g} s or 'end'",
                )
            if k > time.min_slices:
                raise self.error(
                    node,
                    f"time {term.time:g} s in {text!r} lies beyond the shortest horizon "
                    f"({time.min_slices} slices of {delta:g} s); use 'end' for the last instant",
                )
        return atom

    def user_regions(self, node: Node, road: dict[str, Box]) -> dict[str, Box]:
        out = {}
        items = self.named(node, "a box [xlo, xhi, ylo, yhi] in metres")
        self.count(node, items, MAX_REGIONS, "regions", "MAX_REGIONS")
        for name, value in items.items():
            if name in road:
                raise self.error(
                    value, f"region {name!r} is already a region of the road; choose another name"
                )
            out[name] = self.box(name, value)
        return out

    def box(self, name: str, node: Node) -> Box:
        """The user region ``name``: a non-empty box [xlo, xhi, ylo, yhi] in metres."""
        if not isinstance(node.value, list) or len(node.value) != 4:
            raise self.error(
                node, f"a region is [xlo, xhi, ylo, yhi] in metres, got {_kind(_plain(node))}"
            )
        xlo, xhi, ylo, yhi = (self.number(v) for v in node.value)
        if not (xlo < xhi and ylo < yhi):
            raise self.error(
                node,
                f"region {name!r} [{xlo:g}, {xhi:g}, {ylo:g}, {yhi:g}] is empty: "
                "need xlo < xhi and ylo < yhi",
            )
        return Box(xlo, xhi, ylo, yhi)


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


def _check_atom_count(
    r: _Reader,
    root: Node,
    scenes: tuple[SceneSpec, ...],
    always: tuple[Formula, ...],
    constraints: tuple[Linear, ...],
) -> None:
    """The scenes, ``always`` and constraints hold at most MAX_FORMULA_ATOMS atoms in all."""
    n_atoms = sum(len(atoms_of(f)) for f in (*(s.formula for s in scenes), *always))
    n_atoms += len(constraints)
    if n_atoms > MAX_FORMULA_ATOMS:
        raise r.error(root, over_limit(f"{n_atoms} atoms", MAX_FORMULA_ATOMS, "MAX_FORMULA_ATOMS"))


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


def _scenes(r: _Reader, node: Node) -> tuple[SceneSpec, ...]:
    """The ``scenes`` list: at least one, each name once."""
    scene_nodes = r.sequence(node)
    if not scene_nodes:
        raise r.error(node, "needs at least one scene, e.g. - {name: drive, all: [...]}")
    r.count(node, scene_nodes, MAX_SCENES, "scenes", "MAX_SCENES")
    scenes = tuple(r.scene(s) for s in scene_nodes)
    first: dict[str, int] = {}
    for scene_node, scene in zip(scene_nodes, scenes, strict=True):
        if scene.name in first:
            raise r.error(
                scene_node.value["name"],
                f"scene name {scene.name!r} is already used at line {first[scene.name]}; "
                "give every scene its own name",
            )
        first[scene.name] = scene_node.line
    return scenes


def _items(r: _Reader, m: dict[str, Node], key: str) -> list[Node]:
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


def _short(value: int) -> str:
    """An integer for a message, shortened when it has many digits."""
    text = str(value)
    return text if len(text) <= 30 else f"{text[:6]}... ({len(text)} digits)"


def _suggest(name: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_float(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _numeric_text_problem(value: AnyValue) -> str | None:
    """Why a text that reads as a number is refused where a number is due (None otherwise)."""
    if not isinstance(value, str):
        return None
    if _EXPONENT.match(value.strip()):
        return (
            f"must be a number, got the text {value!r}: YAML reads an exponent without a decimal "
            f"point and sign as text; write it with one, e.g. {_with_point(value.strip())}"
        )
    if _is_float(value):
        return f"must be a number, got the text {value!r}; write it without quotes"
    return None


def _bound_problem(
    written: AnyValue, value: float, *, positive: bool, minimum: float | None
) -> str | None:
    """Why ``value`` (as ``written``) breaks a lower bound: positive, or >= minimum (None: fine)."""
    if positive and value <= 0:
        return f"must be a positive number, got {written!r}"
    if minimum is not None and value < minimum:
        return f"must be >= {minimum:g}, got {written!r}"
    return None


def _is_whole_float(value: AnyValue) -> bool:
    """Whether ``value`` is a finite float with a whole value (``3.0``)."""
    return isinstance(value, float) and math.isfinite(value) and value.is_integer()


def _with_point(text: str) -> str:
    mantissa, _, exponent = text.lower().partition("e")
    mantissa = mantissa if "." in mantissa else mantissa + ".0"
    return f"{mantissa}e{exponent if exponent[0] in '+-' else '+' + exponent}"


def _heading_in(heading: float, interval: HeadingInterval) -> bool:
    for k in (-1, 0, 1):
        h = heading + 2 * math.pi * k
        if interval.lo - 1e-12 <= h <= interval.hi + 1e-12:
            return True
    return False
