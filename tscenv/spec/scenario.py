"""The abstract scenario: road, actors, time, scenes and time constraints, validated as a whole."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from tscenv.errors import SpecError
from tscenv.spec.config import EncodingConfig
from tscenv.spec.coverage import DefaultInputs, Feature, default_features, parse_feature
from tscenv.spec.limits import MAX_DURATION, MAX_SLICES, over_limit
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scene import (
    All,
    Atom,
    Formula,
    InRegion,
    Linear,
    Speed,
    actors_of,
    atoms_of,
    slice_boundary,
)
from tscenv.spec.vehicle import HeadingInterval, VehicleParams


@dataclass(frozen=True, slots=True, kw_only=True)
class StaticPose:
    """Where a static obstacle stands: its rear-axle reference point and heading."""

    x: float
    """ Reference point x [m] """
    y: float
    """ Reference point y [m] """
    heading: float = 0.0
    """ Heading [rad] """


@dataclass(frozen=True, slots=True, kw_only=True)
class InitialState:
    """Optional fixed parts of a moving actor's state at t = 0."""

    x: float | None = None
    """ Reference point x [m] """
    y: float | None = None
    """ Reference point y [m] """
    heading: float | None = None
    """ Heading [rad]; must lie in one of the actor's straight intervals or inside a curved one """
    speed: tuple[float, float] | None = None
    """ Speed range [m/s] """


@dataclass(frozen=True, slots=True, kw_only=True)
class ActorSpec:
    """One named actor: a vehicle with its limits and heading intervals, or a static obstacle."""

    name: str
    params: VehicleParams = field(default_factory=VehicleParams)
    intervals: tuple[HeadingInterval, ...] = ()
    """ Heading-interval set (moving actors) """
    static: StaticPose | None = None
    """ Pose of a parked obstacle; None for a moving actor """
    initial: InitialState = field(default_factory=InitialState)
    """ Fixed parts of the state at t = 0 """
    reverse: bool = False
    """ Whether the actor may drive backwards (the parking manoeuvre needs it) """

    def __post_init__(self) -> None:
        if self.static is None and not self.intervals:
            raise SpecError(
                f"actor {self.name!r} needs heading_intervals_deg (or a static pose)",
                key=f"actors.{self.name}",
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class TimeSpec:
    """Slice length and the number of slices (fixed, or a range for iterative deepening)."""

    slice_duration: float
    """ Slice length Delta [s] """
    min_slices: int
    """ Fewest slices tried """
    max_slices: int
    """ Most slices tried """

    def __post_init__(self) -> None:
        if not (math.isfinite(self.slice_duration) and self.slice_duration > 0):
            raise SpecError(
                f"must be a positive number of seconds, got {self.slice_duration!r}",
                key="time.slice_duration",
            )
        if not 1 <= self.min_slices <= self.max_slices:
            raise SpecError(
                f"need 1 <= min <= max, got min {self.min_slices}, max {self.max_slices}",
                key="time.slices",
            )
        if self.max_slices > MAX_SLICES:
            raise SpecError(
                over_limit(f"{self.max_slices} slices", MAX_SLICES, "MAX_SLICES"),
                key="time.slices",
            )
        if self.max_slices * self.slice_duration > MAX_DURATION:
            raise SpecError(
                over_limit(
                    f"a scenario of {self.max_slices} slices of {self.slice_duration:g} s",
                    MAX_DURATION,
                    "MAX_DURATION",
                    "s",
                ),
                key="time.slice_duration",
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class SceneSpec:
    """One scene: a name and a monotone formula that holds on every slice the scene is active."""

    name: str
    formula: Formula
    line: int | None = None
    """ Line of the scene in its YAML file """


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioSpec:
    """An abstract scenario: what every concrete instance must satisfy."""

    name: str
    """ Scenario name (the YAML file's stem) """
    road: RoadSpec
    actors: tuple[ActorSpec, ...]
    time: TimeSpec
    scenes: tuple[SceneSpec, ...]
    always: tuple[Formula, ...] = ()
    """ Formulas that hold on every slice """
    constraints: tuple[Linear, ...] = ()
    """ Linear relations at given times (``other.v@0 >= 10``) """
    regions: dict[str, Box] = field(default_factory=dict)
    """ User-defined regions, by name, beside the road's own """
    encoding: EncodingConfig = field(default_factory=EncodingConfig)
    on_road: bool = True
    """ Every moving actor's body stays on the drivable area """
    collisions: bool = False
    """ Whether actors may overlap (False: no overlap of any pair, on every slice) """
    coverage: tuple[Feature, ...] = ()
    """ The class-key features (``coverage:``); empty: :meth:`features` gives the defaults """
    quantities: dict[str, Linear] = field(default_factory=dict)
    """ Named linear expressions (``quantities:``), usable as ``gap`` or ``gap@0`` """
    source: str | None = None
    """ File the spec was read from """

    def parse_feature(self, text: str) -> Feature:
        """Parse one class-key feature of this scenario (its actors, times and quantities).

        Raises:
            SpecError: ``text`` is no feature of this scenario.
        """
        t = self.time
        return parse_feature(
            text,
            tuple(a.name for a in self.actors),
            end_time=t.max_slices * t.slice_duration,
            slice_duration=t.slice_duration,
            quantities=self.quantities,
        )

    def features(self) -> tuple[Feature, ...]:
        """Return the coverage features: ``coverage`` if given, else the default projection."""
        if self.coverage:
            return self.coverage
        x_range, y_range = _extent(list(self.road.regions().values()))
        return default_features(
            DefaultInputs(
                moving=tuple(a.name for a in self.moving),
                reversing=tuple(a.name for a in self.moving if a.reverse),
                speed_ranges={a.name: self.initial_speed_range(a) for a in self.moving},
                x_range=x_range,
                y_range=y_range,
                quantities=self.quantities,
            )
        )

    def initial_speed_range(self, actor: ActorSpec) -> tuple[float, float]:
        """The range of ``actor``'s speed at t = 0 the spec states [m/s].

        Its ``initial.speed``, else the tightest ``speed(actor, lo, hi)`` among the ``always``
        formulas (as a whole formula or a conjunct of one), else [0, v_max].
        """
        if actor.initial.speed is not None:
            return actor.initial.speed
        lo, hi = 0.0, actor.params.v_max
        for f in self.always:
            for item in f.items if isinstance(f, All) else (f,):
                if isinstance(item, Speed) and item.actor == actor.name:
                    lo, hi = max(lo, item.lo), min(hi, item.hi)
        return lo, max(lo, hi)

    def __post_init__(self) -> None:
        names = [a.name for a in self.actors]
        self._check_names(names)
        if not any(a.static is None for a in self.actors):
            raise SpecError("a scenario needs at least one moving actor", file=self.source)
        self._check_atoms(names)
        self._check_constraint_times()

        if not self.collisions:
            self._check_static_bodies()

    def _check_names(self, names: list[str]) -> None:
        """Refuse repeated actor ``names``, no scene at all, or repeated scene names."""
        if len(set(names)) != len(names):
            raise SpecError(f"actor names must be unique, got {names}", file=self.source)
        if not self.scenes:
            raise SpecError("a scenario needs at least one scene", file=self.source, key="scenes")
        scene_names = [s.name for s in self.scenes]
        if len(set(scene_names)) != len(scene_names):
            raise SpecError(f"scene names must be unique, got {scene_names}", file=self.source)

    def _check_atoms(self, names: list[str]) -> None:
        """Refuse an atom that names an unknown actor, lane or region."""
        regions = self.all_regions()
        formulas: list[tuple[str, int | None, Formula]] = [
            (f"scene {s.name!r}", s.line, s.formula) for s in self.scenes
        ]
        formulas += [("always", None, f) for f in self.always]
        formulas += [("constraints", None, c) for c in self.constraints]
        for where, line, formula in formulas:
            for atom in atoms_of(formula):
                self._check_atom(atom, names, regions, where, line)

    def _check_atom(
        self,
        atom: Atom,
        names: list[str],
        regions: dict[str, Box],
        where: str,
        line: int | None,
    ) -> None:
        """Refuse ``atom`` (found at ``where``, ``line``) if it names an unknown actor or region."""
        for actor in actors_of(atom):
            if actor not in names:
                raise SpecError(
                    f"{where}: atom {atom.text!r} names unknown actor {actor!r}; "
                    f"actors: {', '.join(names)}",
                    file=self.source,
                    line=line,
                )
        if isinstance(atom, InRegion) and atom.region not in regions:
            raise SpecError(
                f"{where}: atom {atom.text!r} names unknown lane or region "
                f"{atom.region!r}; this {self.road.kind} road has: "
                f"{', '.join(sorted(regions))}",
                file=self.source,
                line=line,
            )

    def _check_constraint_times(self) -> None:
        """Refuse a constraint's time that is no slice boundary of the shortest horizon."""
        for c in self.constraints:
            for term in c.terms:
                if term.time is None or math.isinf(term.time):
                    continue
                k = slice_boundary(term.time, self.time.slice_duration)
                if k is None:
                    raise SpecError(
                        f"constraint {c.text!r}: time {term.time:g} s must be a slice boundary "
                        f"(a multiple of {self.time.slice_duration:g} s) or 'end'",
                        file=self.source,
                    )
                if k > self.time.min_slices:
                    raise SpecError(
                        f"constraint {c.text!r}: time {term.time:g} s lies beyond the shortest "
                        f"horizon ({self.time.min_slices} slices); use 'end' for the last instant",
                        file=self.source,
                    )

    def _check_static_bodies(self) -> None:
        """Refuse two static obstacles whose bodies overlap (the encoding never relates them)."""
        static = [a for a in self.actors if a.static is not None]
        for i, a in enumerate(static):
            for b in static[i + 1 :]:
                depth = _penetration(_corners(a), _corners(b))
                if depth > 1e-9 * (1.0 + _reach(a) + _reach(b)):
                    raise SpecError(
                        f"static obstacles {a.name!r} and {b.name!r} overlap by {depth:.3g} m; "
                        "move one of them apart (or set collisions: true)",
                        file=self.source,
                        key=f"actors.{b.name}.static",
                    )

    def all_regions(self) -> dict[str, Box]:
        """Return the road's regions and the user-defined ones."""
        return {**self.road.regions(), **self.regions}

    def actor(self, name: str) -> ActorSpec:
        """Return the actor called ``name``."""
        for a in self.actors:
            if a.name == name:
                return a
        raise KeyError(name)

    @property
    def moving(self) -> tuple[ActorSpec, ...]:
        """The actors that move (not static obstacles)."""
        return tuple(a for a in self.actors if a.static is None)


def _extent(boxes: list[Box]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x range and the y range that ``boxes`` span together."""
    x_range = (min(b.xlo for b in boxes), max(b.xhi for b in boxes))
    y_range = (min(b.ylo for b in boxes), max(b.yhi for b in boxes))
    return x_range, y_range


def _corners(actor: ActorSpec) -> list[tuple[float, float]]:
    """The corners of a static actor's body in the road frame (``tscenv.geometry.body``)."""
    assert actor.static is not None
    pose = actor.static
    return actor.params.corners(pose.x, pose.y, pose.heading)


def _reach(actor: ActorSpec) -> float:
    """The largest coordinate magnitude of a static actor's corners (scales the tolerance)."""
    return max(max(abs(x), abs(y)) for x, y in _corners(actor))


def _penetration(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> float:
    """How deep two convex polygons overlap (<= 0 when they are apart or touch).

    The smallest overlap of their projections on the edge normals of either (separating axes).
    """
    depth = math.inf
    for poly in (a, b):
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True):
            nx, ny = y0 - y1, x1 - x0
            norm = math.hypot(nx, ny)
            if norm == 0.0:
                continue
            pa = [(x * nx + y * ny) / norm for x, y in a]
            pb = [(x * nx + y * ny) / norm for x, y in b]
            depth = min(depth, min(max(pa), max(pb)) - max(min(pa), min(pb)))
    return depth
