"""JSON and JSON Lines I/O of concrete scenarios in format ``tscenv.concrete/1`` (DESIGN.md).

A scenario is one JSON object; a library is a JSON Lines file with one scenario per line. Writing
is canonical: the same scenario always gives the same bytes (top-level fields in the documented
order, then unknown fields sorted; every nested object with sorted keys; floats at ``repr``
precision, so reading gives back the identical float). Errors name the file, the line of a library
and the dotted field (``actors.ego.slices[3].points``).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import tempfile
import warnings
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, TypeAlias

import numpy as np

from tscenv.errors import BusyError, FormatError, SpecError
from tscenv.scenario.concrete import (
    FORMAT,
    TOP_LEVEL_FIELDS,
    ActorTrajectory,
    ConcreteScenario,
    SliceCurve,
    actor_name_problem,
    exact_steering_degrees,
    scenario_id_problem,
    to_json_value,
)
from tscenv.spec.limits import (
    MAX_ACTORS,
    MAX_DEGREE,
    MAX_DURATION,
    MAX_JSON_DEPTH,
    MAX_MAGNITUDE,
    MAX_SCENARIO_BYTES,
    MAX_SLICES,
    over_limit,
)
from tscenv.spec.road import RoadSpec
from tscenv.spec.vehicle import VehicleParams

PathLike: TypeAlias = "str | os.PathLike[str]"


class TruncatedLibraryWarning(UserWarning):
    """A library's last line was cut off (an interrupted run) and has been skipped."""


def scenario_to_json_dict(sc: ConcreteScenario) -> dict[str, Any]:
    """Return the JSON object of ``sc`` (``ConcreteScenario.to_json_dict``).

    Raises:
        FormatError: A field of ``extra`` shadows a known field, or a value is not JSON.
    """
    return sc.to_json_dict()


def scenario_from_json_dict(
    data: Mapping[str, Any],
    *,
    source: str | None = None,
    line: int | None = None,
    require_actor: str | None = None,
) -> ConcreteScenario:
    """Build a scenario from its JSON object; unknown top-level fields go to ``extra``.

    Besides the format, the limits of ``tscenv.spec.limits`` are checked: the id and the
    actor names are safe names (``SCENARIO_ID``, ``ACTOR_NAME``: they become file and entity
    names on export), the counts (actors, slices, degree), the duration, every number's
    magnitude (``MAX_MAGNITUDE``) and the nesting (``MAX_JSON_DEPTH``) are bounded, and a
    recorded road is a valid road.

    Args:
        data: The parsed JSON object.
        source: The file it came from, for messages.
        line: Its 1-based line in a library, for messages.
        require_actor: A moving actor the reader needs (``ego`` for a replay); its absence is
            a FormatError that says so.

    Raises:
        FormatError: A field is missing or wrong; the message names source, line and field.
    """
    try:
        _check_depth(data)
        sc = _parse_scenario(data)
    except _BadField as exc:
        raise FormatError(_where(source, line, exc.field, exc.message)) from None
    if require_actor is not None:
        actor = sc.actors.get(require_actor)
        if actor is None or actor.static:
            what = "has no actor" if actor is None else "has a static (parked)"
            raise FormatError(
                _where(
                    source,
                    line,
                    "actors",
                    f"scenario {sc.id!r} {what} {require_actor!r}: this reader needs a moving "
                    f"actor named {require_actor!r} (its actors: {', '.join(sc.actors)})",
                )
            )
    return sc


def dumps_scenario(sc: ConcreteScenario) -> str:
    """Return ``sc`` as one line of canonical JSON (no trailing newline)."""
    data = scenario_to_json_dict(sc)
    parts = [f"{json.dumps(key)}: {_dumps(value)}" for key, value in data.items()]
    return "{" + ", ".join(parts) + "}"


def loads_scenario(
    text: str, *, source: str | None = None, require_actor: str | None = None
) -> ConcreteScenario:
    """Parse one scenario from JSON text (see :func:`scenario_from_json_dict`).

    Raises:
        FormatError: The text is not JSON or not a valid scenario.
    """
    if len(text) > MAX_SCENARIO_BYTES:
        raise FormatError(_where(source, None, None, _too_long(len(text))))
    try:
        data = _loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(_where(source, exc.lineno, None, f"invalid JSON: {exc.msg}")) from None
    except ValueError as exc:
        raise FormatError(_where(source, None, None, f"invalid JSON: {exc}")) from None
    return scenario_from_json_dict(data, source=source, require_actor=require_actor)


def write_scenario(path: PathLike, sc: ConcreteScenario) -> None:
    """Write one scenario as a ``.json`` file, atomically (temp file in its folder, then rename)."""
    atomic_write(Path(path), dumps_scenario(sc) + "\n")


def write_library(path: PathLike, scenarios: Iterable[ConcreteScenario]) -> int:
    """Write scenarios as a JSON Lines library, atomically; return how many were written."""
    lines = [dumps_scenario(sc) + "\n" for sc in scenarios]
    atomic_write(Path(path), "".join(lines))
    return len(lines)


def read_scenario(path: PathLike, *, require_actor: str | None = None) -> ConcreteScenario:
    """Read one scenario from a ``.json`` file (at most ``MAX_SCENARIO_BYTES``).

    Args:
        path: The file.
        require_actor: A moving actor the reader needs (:func:`scenario_from_json_dict`).

    Raises:
        FormatError: The file is not valid ``tscenv.concrete/1`` (message with file and line).
        OSError: The file cannot be read.
    """
    with open(path, "rb") as fh:
        raw = fh.read(MAX_SCENARIO_BYTES + 1)
    if len(raw) > MAX_SCENARIO_BYTES:
        raise FormatError(_where(str(path), None, None, _too_long(len(raw))))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise FormatError(
            _where(str(path), line, None, f"not UTF-8 text: byte {raw[exc.start]:#04x} is invalid")
        ) from None
    return loads_scenario(text, source=str(path), require_actor=require_actor)


def iter_library(
    path: PathLike, *, allow_truncated_tail: bool = False, require_actor: str | None = None
) -> Iterator[ConcreteScenario]:
    """Yield the scenarios of a JSON Lines library, one per non-blank line.

    See :func:`iter_numbered` for the arguments and errors.
    """
    for _, sc in iter_numbered(
        path, allow_truncated_tail=allow_truncated_tail, require_actor=require_actor
    ):
        yield sc


def iter_numbered(
    path: PathLike, *, allow_truncated_tail: bool = False, require_actor: str | None = None
) -> Iterator[tuple[int, ConcreteScenario]]:
    """Yield ``(line, scenario)`` of a JSON Lines library, or ``(1, scenario)`` of a ``.json``.

    The line lets a consumer name where a scenario it cannot use came from (``lib.jsonl:7``).

    Args:
        path: The ``.jsonl`` file.
        allow_truncated_tail: Skip a last line that was cut off (no final newline and not valid
            JSON, as an interrupted ``append_to_library`` leaves it), with a
            ``TruncatedLibraryWarning``, instead of raising.
        require_actor: A moving actor every scenario must have (:func:`scenario_from_json_dict`).

    Raises:
        FormatError: A line is not a valid scenario (message with file, line and field), is
            longer than ``MAX_SCENARIO_BYTES``, or the last line is truncated and
            ``allow_truncated_tail`` is false.
        OSError: The file cannot be read.
    """
    source = str(path)
    if Path(path).suffix.lower() == ".json":
        yield 1, read_scenario(path, require_actor=require_actor)
        return
    with open(path, "rb") as fh:
        number = 0
        while raw := fh.readline(MAX_SCENARIO_BYTES + 1):
            number += 1
            if len(raw) > MAX_SCENARIO_BYTES:
                raise FormatError(_where(source, number, None, _too_long(len(raw), "line")))
            if not raw.strip():
                continue
            try:
                data = _loads(raw.decode("utf-8"))
            except ValueError as exc:  # JSONDecodeError and UnicodeDecodeError included
                reason = _unreadable_line_reason(exc, raw)
                if raw.endswith(b"\n"):
                    raise FormatError(
                        _where(source, number, None, f"invalid JSON: {reason}")
                    ) from None
                message = (
                    f"the last line is truncated ({len(raw)} bytes, no final newline: "
                    f"an interrupted write?): {reason}"
                )
                if not allow_truncated_tail:
                    raise FormatError(
                        _where(source, number, None, message)
                        + "; pass allow_truncated_tail=True (CLI: --allow-truncated-tail) "
                        "to skip it"
                    ) from None
                warnings.warn(
                    _where(source, number, None, message + "; skipped"),
                    TruncatedLibraryWarning,
                    stacklevel=3,
                )
                return
            yield (
                number,
                scenario_from_json_dict(
                    data, source=source, line=number, require_actor=require_actor
                ),
            )


def _unreadable_line_reason(exc: ValueError, raw: bytes) -> str:
    """Why the library line ``raw`` is not JSON text, from the error decoding it."""
    if isinstance(exc, json.JSONDecodeError):
        return f"{exc.msg} (column {exc.colno})"
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8 text: byte {raw[exc.start]:#04x} at column {exc.start + 1}"
    return str(exc)


def iter_scenarios(
    path: PathLike, *, allow_truncated_tail: bool = False, require_actor: str | None = None
) -> Iterator[ConcreteScenario]:
    """Yield the scenarios of a ``.json`` file (one scenario) or of a JSON Lines library."""
    if Path(path).suffix.lower() == ".json":
        yield read_scenario(path, require_actor=require_actor)
    else:
        yield from iter_library(
            path, allow_truncated_tail=allow_truncated_tail, require_actor=require_actor
        )


def read_library(
    path: PathLike, *, allow_truncated_tail: bool = False, require_actor: str | None = None
) -> list[ConcreteScenario]:
    """Read every scenario of a JSON Lines library (see ``iter_library``)."""
    return list(
        iter_library(path, allow_truncated_tail=allow_truncated_tail, require_actor=require_actor)
    )


@contextlib.contextmanager
def library_lock(path: PathLike) -> Iterator[Path]:
    """Hold the exclusive write lock of library ``path`` (``lockf`` on ``<path>.lock``).

    One writer per library: a second ``tscenv sample`` on the same file fails at once instead of
    interleaving its lines with the first's. The lock is a POSIX record lock, held by this process
    alone: the verifier processes it forks do not inherit it (an ``flock`` they would share, and
    hold for the moments they outlive a killed parent), so it dies with its process and a killed
    run leaves no stale lock. The empty ``.lock`` file stays beside the library and may be deleted
    when no tscenv process writes it. Yields the lock file's path.

    Raises:
        BusyError: Another process holds the lock.
    """
    lock = Path(os.fspath(path) + ".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            import fcntl
        except ImportError:  # not POSIX: without fcntl no lock is taken
            yield lock
            return
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EACCES, errno.EAGAIN):  # not "another process holds it"
                raise
            raise BusyError(
                f"{path}: another tscenv process is writing this library (it holds {lock}); "
                "wait for it to end, or write to another file"
            ) from None
        yield lock
    finally:
        os.close(fd)


def append_to_library(fh: IO[str], sc: ConcreteScenario) -> None:
    """Append one scenario to an open library as a single ``write`` of one line, then flush."""
    fh.write(dumps_scenario(sc) + "\n")
    fh.flush()


class _BadField(Exception):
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
        raise _BadField(path, "is missing")
    return default


def _check(value: Any, path: str, kind: str) -> Any:
    """Check that ``value`` is of ``kind`` (a key of ``_TYPES``); numbers come back as floats."""
    ok = isinstance(value, _TYPES[kind])
    if not ok or (isinstance(value, bool) and kind != "true or false"):
        raise _BadField(path, f"must be {kind}, got {_describe(value)}")
    if kind == "an object":
        return dict(value.items())
    if kind != "a number":
        return value
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise _BadField(path, f"must be a finite number, got {_describe(value)}")
    if abs(number) > MAX_MAGNITUDE:
        raise _BadField(path, over_limit(f"{number:g}", MAX_MAGNITUDE, "MAX_MAGNITUDE"))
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
        raise _BadField(path, f"must be a string, got {_describe(value)}")
    reason = problem(value)
    if reason:
        raise _BadField(path, reason)
    return value


def _check_depth(data: Any) -> None:
    """The JSON value nests at most ``MAX_JSON_DEPTH`` levels (iteratively: no recursion)."""
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_JSON_DEPTH:
            raise _BadField(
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


def _too_long(size: int, what: str = "scenario") -> str:
    return over_limit(
        f"a {what} of {size:,} bytes or more", MAX_SCENARIO_BYTES, "MAX_SCENARIO_BYTES", "bytes"
    )


def _parse_scenario(data: Any) -> ConcreteScenario:
    top = _check(data, "<top level>", "an object")
    fmt = _get(top, "format", "format", "a string")
    if fmt != FORMAT:
        raise _BadField("format", f"is {fmt!r}; this reader understands {FORMAT!r}")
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
        raise _BadField("<top level>", str(exc)) from None


def _parse_scenes(top: dict[str, Any], n_slices: int) -> list[str]:
    """The scene name of each slice (``scene_of_slice``), none or one per slice."""
    scenes = _get(top, "scene_of_slice", "scene_of_slice", "an array", [])
    scenes = [_check(name, f"scene_of_slice[{i}]", "a string") for i, name in enumerate(scenes)]
    if scenes and len(scenes) != n_slices:
        raise _BadField("scene_of_slice", f"has {len(scenes)} entries, n_slices is {n_slices}")
    return scenes


def _parse_actors_and_names(top: dict[str, Any]) -> tuple[dict[str, Any], str, str]:
    """The actors (at least one, at most MAX_ACTORS, well named), the id and the abstract."""
    actors = _get(top, "actors", "actors", "an object")
    if not actors:
        raise _BadField("actors", "must name at least one actor")
    scenario_id = _check_name(_get(top, "id", "id", "a string"), "id", scenario_id_problem)
    abstract = _get(top, "abstract", "abstract", "a string")
    _check_name(abstract, "abstract", scenario_id_problem)
    if len(actors) > MAX_ACTORS:
        raise _BadField("actors", over_limit(f"{len(actors)} actors", MAX_ACTORS, "MAX_ACTORS"))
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
            raise _BadField(key, f"must be {rule}, got {_describe(value)}")
    for key, value, most, name in (
        ("degree", degree, MAX_DEGREE, "MAX_DEGREE"),
        ("n_slices", n_slices, MAX_SLICES, "MAX_SLICES"),
    ):
        if value > most:
            raise _BadField(key, over_limit(_describe(value), most, name))
    if n_slices * duration > MAX_DURATION:
        raise _BadField(
            "slice_duration",
            over_limit(f"{n_slices} slices of {duration:g} s", MAX_DURATION, "MAX_DURATION", "s"),
        )


def _check_road(road: dict[str, Any]) -> None:
    """The road is a RoadSpec's JSON, its regions boxes of four numbers."""
    try:
        RoadSpec.from_json_dict(road)
    except FormatError as exc:
        message = str(exc).removeprefix("the scenario's road is malformed: ")
        raise _BadField("road", message) from None
    regions = _get(road, "regions", "road.regions", "an object", {})
    for name, box in regions.items():
        where = f"road.regions.{name}"
        if len(_check(box, where, "an array")) != 4:
            raise _BadField(where, "must be [xlo, xhi, ylo, yhi] in metres")
        for value in box:
            _check(value, where, "a number")


def _parse_actor(value: Any, path: str, degree: int, n_slices: int) -> ActorTrajectory:
    actor = _check(value, path, "an object")
    params = _parse_params(actor, path)
    slices = _get(actor, "slices", f"{path}.slices", "an array")
    if len(slices) != n_slices:
        raise _BadField(f"{path}.slices", f"has {len(slices)} slices, n_slices is {n_slices}")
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
        raise _BadField(
            f"{path}.params" + (f".{exc.key}" if exc.key else ""), exc.message
        ) from None


def _parse_interval(value: Any, where: str) -> tuple[float, float]:
    """A heading interval ``[low, high]`` in degrees, low not above high."""
    if len(_check(value, where, "an array")) != 2:
        raise _BadField(where, "must be [low, high] in degrees")
    lo, hi = (_check(v, where, "a number") for v in value)
    if hi < lo:
        raise _BadField(where, f"has high {hi!r} below low {lo!r}")
    return lo, hi


def _parse_point(point: Any, where: str) -> list[float]:
    """A control point ``[x, y]``."""
    if len(_check(point, where, "an array")) != 2:
        raise _BadField(where, f"must be [x, y], got {len(point)} numbers")
    return [_check(c, where, "a number") for c in point]


def _parse_slice(value: Any, path: str, degree: int) -> SliceCurve:
    item = _check(value, path, "an object")
    points = _get(item, "points", f"{path}.points", "an array")
    if len(points) != degree + 1:
        needs = f"has {len(points)} control points, degree {degree} needs {degree + 1}"
        raise _BadField(f"{path}.points", needs)
    coords = [_parse_point(point, f"{path}.points[{k}]") for k, point in enumerate(points)]
    where = f"{path}.heading_interval_deg"
    lo, hi = _parse_interval(_get(item, "heading_interval_deg", where, "an array"), where)
    return SliceCurve(
        points=np.array(coords, dtype=np.float64),
        reverse=_get(item, "reverse", f"{path}.reverse", "true or false"),
        heading_interval_deg=(lo, hi),
        extra={k: v for k, v in item.items() if k not in _SLICE_FIELDS},
    )


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, allow_nan=False)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number in {FORMAT} (floats must be finite)")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    data: dict[str, Any] = {}
    for key, value in pairs:
        if key in data:
            raise ValueError(f"duplicate key {key!r}")
        data[key] = value
    return data


def _loads(text: str) -> Any:
    try:
        return json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_reject_constant)
    except RecursionError:
        raise ValueError(over_limit("the nesting", MAX_JSON_DEPTH, "MAX_JSON_DEPTH")) from None


def _where(source: str | None, line: int | None, field: str | None, message: str) -> str:
    place = source or "<scenario>"
    if line is not None:
        place = f"{place}:{line}"
    if field:
        place = f"{place}: field {field!r}"
    return f"{place}: {message}"


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a temporary file in its folder, synced, renamed.

    An interrupted write leaves the old file (or none), never a partial one.
    """
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary file beside ``path`` for a writer that takes a file name.

    When the block ends normally the temporary file is synced, given ``path``'s mode (or the
    default one) and renamed to ``path``; when it raises (or the process is killed), ``path``
    is untouched and no partial file carries its name. Writers of other libraries
    (scenariogeneration, commonroad-io) write to the yielded path::

        with atomic_path(out / "x.xosc") as tmp:
            scenario.write_xml(str(tmp))
    """
    directory = path.parent
    # The temporary name keeps the extension last, for writers that choose a format by it.
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=directory)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        mode = path.stat().st_mode & 0o777 if path.exists() else _default_mode()
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _default_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


__all__ = [
    "TOP_LEVEL_FIELDS",
    "PathLike",
    "TruncatedLibraryWarning",
    "append_to_library",
    "atomic_path",
    "atomic_write",
    "atomic_write_bytes",
    "dumps_scenario",
    "exact_steering_degrees",
    "iter_library",
    "iter_numbered",
    "loads_scenario",
    "read_library",
    "read_scenario",
    "scenario_from_json_dict",
    "scenario_to_json_dict",
    "to_json_value",
    "write_library",
    "write_scenario",
]
