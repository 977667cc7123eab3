"""Concrete scenarios: the solver's output as numpy data, one Bezier curve per actor and slice."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tscenv.errors import FormatError
from tscenv.spec.limits import ACTOR_NAME, MAX_ID_LENGTH, MAX_NAME_LENGTH, SCENARIO_ID
from tscenv.spec.vehicle import VehicleParams

FORMAT = "tscenv.concrete/1"
""" Format tag of a concrete scenario file """

TOP_LEVEL_FIELDS = (
    "format",
    "id",
    "abstract",
    "seed",
    "index",
    "degree",
    "slice_duration",
    "n_slices",
    "scene_of_slice",
    "class_key",
    "features",
    "actors",
    "road",
)
""" The known top-level fields, in the order they are written """


@dataclass(frozen=True, slots=True, kw_only=True)
class SliceCurve:
    """The trajectory of one actor on one time slice: a Bezier curve of the rear-axle centre."""

    points: NDArray[np.float64]
    """ Control points, shape (degree + 1, 2), road frame [m] """
    reverse: bool = False
    """ Whether the actor drives backwards on this slice """
    heading_interval_deg: tuple[float, float] = (0.0, 0.0)
    """ The heading interval the solver used on this slice [deg] """
    extra: Mapping[str, Any] = field(default_factory=dict)
    """ Any further fields of the slice's JSON object, kept on a round trip """

    def __post_init__(self) -> None:
        points = np.asarray(self.points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 3:
            raise FormatError(
                f"slice control points must have shape (degree + 1, 2) with degree >= 2, "
                f"got {points.shape}"
            )
        if not np.all(np.isfinite(points)):
            raise FormatError("slice control points must be finite numbers")
        points.setflags(write=False)
        object.__setattr__(self, "points", points)
        lo, hi = (float(v) for v in self.heading_interval_deg)
        object.__setattr__(self, "heading_interval_deg", (lo, hi))
        object.__setattr__(self, "extra", dict(self.extra))

    def __eq__(self, other: object) -> bool:
        # The generated __eq__ would compare the arrays element-wise and fail on bool().
        if not isinstance(other, SliceCurve):
            return NotImplemented
        return (
            np.array_equal(self.points, other.points)
            and self.reverse == other.reverse
            and self.heading_interval_deg == other.heading_interval_deg
            and self.extra == other.extra
        )

    __hash__ = None  # type: ignore[assignment]

    @property
    def degree(self) -> int:
        """Degree n of the curve."""
        return int(self.points.shape[0] - 1)

    def to_json_dict(self) -> dict[str, Any]:
        """Return the JSON object of this slice."""
        return {
            **to_json_value(self.extra, "slice"),
            "points": [[float(x), float(y)] for x, y in self.points],
            "reverse": bool(self.reverse),
            "heading_interval_deg": [self.heading_interval_deg[0], self.heading_interval_deg[1]],
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class ActorTrajectory:
    """One actor's parameters and its spline trajectory over all slices."""

    params: VehicleParams
    """ The actor's dimensions and limits """
    slices: tuple[SliceCurve, ...]
    """ One curve per slice, in time order """
    static: bool = False
    """ A parked obstacle that never moves (its slices are constant curves) """
    intervals_deg: tuple[tuple[float, float], ...] = ()
    """ The heading intervals the encoding used for this actor, in the actor's order: the set
    each slice's ``heading_interval_deg`` is one of (empty where unknown) [deg] """
    extra: Mapping[str, Any] = field(default_factory=dict)
    """ Any further fields of the actor's JSON object, kept on a round trip """

    def __post_init__(self) -> None:
        if not self.slices:
            raise FormatError("an actor needs at least one slice")
        degrees = {c.degree for c in self.slices}
        if len(degrees) != 1:
            raise FormatError(f"all slices of an actor must have one degree, got {sorted(degrees)}")
        object.__setattr__(self, "slices", tuple(self.slices))
        object.__setattr__(
            self, "intervals_deg", tuple((float(lo), float(hi)) for lo, hi in self.intervals_deg)
        )
        object.__setattr__(self, "extra", dict(self.extra))

    @property
    def degree(self) -> int:
        """Degree n of every slice curve."""
        return self.slices[0].degree

    def control_points(self) -> NDArray[np.float64]:
        """Return all control points, shape (n_slices, degree + 1, 2)."""
        return np.stack([c.points for c in self.slices])

    def to_json_dict(self) -> dict[str, Any]:
        """Return the JSON object of this actor."""
        params = self.params.to_json_dict()
        # math.degrees alone can be one ulp off the value that reads back as max_steering.
        params["max_steering_deg"] = exact_steering_degrees(self.params.max_steering)
        data: dict[str, Any] = {
            **to_json_value(self.extra, "actor"),
            "params": params,
            "slices": [c.to_json_dict() for c in self.slices],
        }
        if self.static:
            data["static"] = True
        if self.intervals_deg:
            data["heading_intervals_deg"] = [[lo, hi] for lo, hi in self.intervals_deg]
        return data


@dataclass(frozen=True, slots=True, kw_only=True)
class ConcreteScenario:
    """A fully timed scenario: every actor's trajectory, plus where it came from."""

    id: str
    """ Unique identifier, ``<abstract>-<index:07d>`` by convention """
    abstract: str
    """ Name of the abstract scenario (the YAML file's stem) """
    degree: int
    """ Bezier degree n of every slice """
    slice_duration: float
    """ Length Delta of every slice [s] """
    n_slices: int
    """ Number N of slices """
    actors: Mapping[str, ActorTrajectory]
    """ Trajectories by actor name (``ego`` and ``other`` in the bundled scenarios) """
    seed: int = 0
    """ Solver seed that produced the scenario """
    index: int = 0
    """ Position in the enumeration """
    scene_of_slice: tuple[str, ...] = ()
    """ Name of the scene active on each slice """
    class_key: str = ""
    """ Joint value of the projection features: the scenario's class """
    features: Mapping[str, Any] = field(default_factory=dict)
    """ Feature values (e.g. a bin [lo, hi]) by feature name """
    road: Mapping[str, Any] = field(default_factory=dict)
    """ The RoadSpec as parsed, in JSON form """
    extra: Mapping[str, Any] = field(default_factory=dict)
    """ Any further top-level fields, kept on a round trip """

    def __post_init__(self) -> None:
        self._check_shape()
        self._check_actors()
        if self.scene_of_slice and len(self.scene_of_slice) != self.n_slices:
            raise FormatError(
                f"scene_of_slice has {len(self.scene_of_slice)} entries, expected {self.n_slices}"
            )
        object.__setattr__(self, "actors", dict(self.actors))
        object.__setattr__(self, "scene_of_slice", tuple(self.scene_of_slice))

    def _check_shape(self) -> None:
        """Check the degree, slice duration and slice count."""
        if self.degree < 2:
            raise FormatError(f"degree must be >= 2, got {self.degree}")
        if not (math.isfinite(self.slice_duration) and self.slice_duration > 0):
            raise FormatError(f"slice_duration must be positive, got {self.slice_duration!r}")
        if self.n_slices < 1:
            raise FormatError(f"n_slices must be >= 1, got {self.n_slices}")

    def _check_actors(self) -> None:
        """Check that there is an actor and each has the scenario's slice count and degree."""
        if not self.actors:
            raise FormatError("a scenario needs at least one actor")
        for name, actor in self.actors.items():
            if len(actor.slices) != self.n_slices:
                raise FormatError(
                    f"actor {name!r} has {len(actor.slices)} slices, the scenario {self.n_slices}"
                )
            if actor.degree != self.degree:
                raise FormatError(
                    f"actor {name!r} has degree {actor.degree}, the scenario {self.degree}"
                )

    @property
    def duration(self) -> float:
        """Total duration N * Delta [s]."""
        return self.n_slices * self.slice_duration

    def to_json_dict(self) -> dict[str, Any]:
        """Return the ``tscenv.concrete/1`` JSON object: known fields first, then ``extra``.

        Raises:
            FormatError: A field of ``extra`` shadows a known field, or a value is not JSON.
        """
        clash = sorted(set(self.extra) & set(TOP_LEVEL_FIELDS))
        if clash:
            raise FormatError(f"extra field(s) {clash} shadow fields of {FORMAT}")
        data: dict[str, Any] = {
            "format": FORMAT,
            "id": self.id,
            "abstract": self.abstract,
            "seed": int(self.seed),
            "index": int(self.index),
            "degree": int(self.degree),
            "slice_duration": float(self.slice_duration),
            "n_slices": int(self.n_slices),
            "scene_of_slice": list(self.scene_of_slice),
            "class_key": self.class_key,
            "features": to_json_value(self.features, "features"),
            "actors": {name: a.to_json_dict() for name, a in self.actors.items()},
            "road": to_json_value(self.road, "road"),
        }
        for key in sorted(self.extra):
            data[key] = to_json_value(self.extra[key], key)
        return data


def scenario_id_problem(text: str) -> str | None:
    """Return why ``text`` is not a safe scenario id (``tscenv.spec.limits.SCENARIO_ID``), or None.

    Ids become file names on export (``<id>.xosc``): letters, digits, ``_``, ``.`` and ``-``
    only, not first ``.`` or ``-``, at most ``MAX_ID_LENGTH`` characters. The abstract
    scenario's name obeys the same rule.
    """
    if not text:
        return "must be a non-empty name"
    if len(text) > MAX_ID_LENGTH:
        return f"has {len(text)} characters; at most {MAX_ID_LENGTH} (MAX_ID_LENGTH)"
    if not SCENARIO_ID.match(text):
        return (
            f"{_shown(text)} is not a safe name: letters, digits, '_', '.' and '-' only, not "
            "starting with '.' or '-' (it becomes a file name on export)"
        )
    return None


def actor_name_problem(text: str) -> str | None:
    """Return why ``text`` is not an actor name (``tscenv.spec.limits.ACTOR_NAME``), or None."""
    if len(text) > MAX_NAME_LENGTH:
        return f"an actor name of {len(text)} characters; at most {MAX_NAME_LENGTH}"
    if not ACTOR_NAME.match(text):
        return (
            f"actor name {_shown(text)} must be an identifier (letters, digits, '_', not first a "
            "digit), as in the scenario language"
        )
    return None


def _shown(text: str) -> str:
    """``text`` for a message: repr (control characters escaped), cut when long."""
    return repr(text) if len(text) <= 40 else repr(text[:40]) + "..."


def exact_steering_degrees(radians: float) -> float:
    """Return a degree value that ``math.radians`` maps back to exactly ``radians``.

    ``math.degrees`` alone can be one ulp off, which would change ``max_steering`` on a round trip.
    Not every float is ``math.radians`` of a float; for those (never the case for a value read from
    YAML or a file, which is converted from degrees) the nearest degree value is returned, one ulp
    off at most after reading back.
    """
    guess = math.degrees(radians)
    candidates = [guess]
    up = down = guess
    for _ in range(4):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    for candidate in candidates:
        if math.radians(candidate) == radians:
            return candidate
    return guess


def to_json_value(value: Any, path: str) -> Any:
    """Return ``value`` as plain JSON data (dict, list, str, int, finite float, bool, None).

    numpy scalars and arrays and tuples are converted.

    Raises:
        FormatError: The value (or a part of it, named by its dotted path) is not JSON.
    """
    for kinds, convert in _TO_JSON:
        if isinstance(value, kinds):
            return convert(value, path)
    raise FormatError(f"field {path!r}: a {type(value).__name__} cannot be written as JSON")


def _json_scalar(value: bool | str | int | None, path: str) -> Any:
    """A JSON scalar other than a float, as it is."""
    return value


def _json_float(value: float, path: str) -> float:
    """A float, which JSON can hold only if it is finite."""
    if not math.isfinite(value):
        raise FormatError(f"field {path!r}: {value!r} cannot be written (floats must be finite)")
    return value


def _json_from_array(value: NDArray[Any], path: str) -> Any:
    """A numpy array as nested JSON lists."""
    return to_json_value(value.tolist(), path)


def _json_from_numpy_scalar(value: np.generic, path: str) -> Any:
    """A numpy scalar as the JSON value of its Python equivalent."""
    return to_json_value(value.item(), path)


def _json_object(value: Mapping[Any, Any], path: str) -> dict[str, Any]:
    """A mapping with string keys as a JSON object, its values converted."""
    out: dict[str, Any] = {}
    for key, item in value.items():
        if not isinstance(key, str):
            raise FormatError(f"field {path!r}: object keys must be strings, got {key!r}")
        out[key] = to_json_value(item, f"{path}.{key}")
    return out


def _json_array(value: list[Any] | tuple[Any, ...], path: str) -> list[Any]:
    """A list or tuple as a JSON array, its items converted."""
    return [to_json_value(item, f"{path}[{i}]") for i, item in enumerate(value)]


_TO_JSON: tuple[tuple[type | tuple[type, ...], Callable[[Any, str], Any]], ...] = (
    ((type(None), bool, str, int), _json_scalar),
    (float, _json_float),  # numpy's float64 too, kept as it is
    (np.ndarray, _json_from_array),
    (np.generic, _json_from_numpy_scalar),
    (Mapping, _json_object),
    ((list, tuple), _json_array),
)
""" What :func:`to_json_value` does with a value of each kind, the first that matches """
