"""Read the scenario's formulas, and the names they may use, checking every name they use exists.

:class:`_FormulaReader` keeps what a formula may name (the actors, the road's and the user's
regions, the ``quantities:``), reads the user regions and quantities, and reads the scenes, the
``always`` formulas, the timed ``constraints`` and the ``coverage`` features, refusing an atom that
names an unknown actor or region; :mod:`tscenv.spec.loader` reads the rest of the scenario.
"""

from __future__ import annotations

import functools
import math

from tscenv.spec.coverage import Feature, parse_feature
from tscenv.spec.limits import (
    MAX_FORMULA_ATOMS,
    MAX_QUANTITIES,
    MAX_REGIONS,
    MAX_SCENES,
    over_limit,
)
from tscenv.spec.node_reader import _NodeReader, _suggest
from tscenv.spec.road import Box
from tscenv.spec.scenario import SceneSpec, TimeSpec
from tscenv.spec.scene import (
    All,
    Any,
    Formula,
    InRegion,
    Linear,
    actors_of,
    atoms_of,
    slice_boundary,
)
from tscenv.spec.scene_parser import parse_atom, parse_quantity
from tscenv.spec.yaml_tree import Node, _kind, _plain


class _FormulaReader(_NodeReader):
    """Reads formulas and the regions and quantities they name, raising SpecError on a bad one."""

    def __init__(self, source: str) -> None:
        super().__init__(source)
        self.actor_names: tuple[str, ...] = ()
        self.regions: dict[str, Box] = {}
        self.road_kind = ""
        self.quantities: dict[str, Linear] = {}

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


def _scenes(r: _FormulaReader, node: Node) -> tuple[SceneSpec, ...]:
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


def _check_atom_count(
    r: _FormulaReader,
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
