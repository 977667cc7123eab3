"""JSON and JSON Lines I/O of concrete scenarios in format ``tscenv.concrete/1`` (DESIGN.md).

A scenario is one JSON object; a library is a JSON Lines file with one scenario per line. Writing
is canonical: the same scenario always gives the same bytes (top-level fields in the documented
order, then unknown fields sorted; every nested object with sorted keys; floats at ``repr``
precision, so reading gives back the identical float). Errors name the file, the line of a library
and the dotted field (``actors.ego.slices[3].points``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
import warnings
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, TypeAlias

import numpy as np

from tscenv.errors import FormatError, SpecError
from tscenv.scenario.concrete import (
    FORMAT,
    TOP_LEVEL_FIELDS,
    ActorTrajectory,
    ConcreteScenario,
    SliceCurve,
    exact_steering_degrees,
    to_json_value,
)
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
    data: Mapping[str, Any], *, source: str | None = None, line: int | None = None
) -> ConcreteScenario:
    """Build a scenario from its JSON object; unknown top-level fields go to ``extra``.

    Args:
        data: The parsed JSON object.
        source: The file it came from, for messages.
        line: Its 1-based line in a library, for messages.

    Raises:
        FormatError: A field is missing or wrong; the message names source, line and field.
    """
    try:
        return _parse_scenario(data)
    except _BadField as exc:
        raise FormatError(_where(source, line, exc.field, exc.message)) from None


def dumps_scenario(sc: ConcreteScenario) -> str:
    """Return ``sc`` as one line of canonical JSON (no trailing newline)."""
    data = scenario_to_json_dict(sc)
    parts = [f"{json.dumps(key)}: {_dumps(value)}" for key, value in data.items()]
    return "{" + ", ".join(parts) + "}"


def loads_scenario(text: str, *, source: str | None = None) -> ConcreteScenario:
    """Parse one scenario from JSON text.

    Raises:
        FormatError: The text is not JSON or not a valid scenario.
    """
    try:
        data = _loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(_where(source, exc.lineno, None, f"invalid JSON: {exc.msg}")) from None
    except ValueError as exc:
        raise FormatError(_where(source, None, None, f"invalid JSON: {exc}")) from None
    return scenario_from_json_dict(data, source=source)


def write_scenario(path: PathLike, sc: ConcreteScenario) -> None:
    """Write one scenario as a ``.json`` file, atomically (temp file in its folder, then rename)."""
    atomic_write(Path(path), dumps_scenario(sc) + "\n")


def write_library(path: PathLike, scenarios: Iterable[ConcreteScenario]) -> int:
    """Write scenarios as a JSON Lines library, atomically; return how many were written."""
    lines = [dumps_scenario(sc) + "\n" for sc in scenarios]
    atomic_write(Path(path), "".join(lines))
    return len(lines)


def read_scenario(path: PathLike) -> ConcreteScenario:
    """Read one scenario from a ``.json`` file.

    Raises:
        FormatError: The file is not valid ``tscenv.concrete/1`` (message with file and line).
        OSError: The file cannot be read.
    """
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(_where(str(path), None, None, f"not UTF-8 text: {exc}")) from None
    return loads_scenario(text, source=str(path))


def iter_library(
    path: PathLike, *, allow_truncated_tail: bool = False
) -> Iterator[ConcreteScenario]:
    """Yield the scenarios of a JSON Lines library, one per non-blank line.

    Args:
        path: The ``.jsonl`` file.
        allow_truncated_tail: Skip a last line that was cut off (no final newline and not valid
            JSON, as an interrupted ``append_to_library`` leaves it), with a
            ``TruncatedLibraryWarning``, instead of raising.

    Raises:
        FormatError: A line is not a valid scenario (message with file, line and field), or the
            last line is truncated and ``allow_truncated_tail`` is false.
        OSError: The file cannot be read.
    """
    source = str(path)
    with open(path, "rb") as fh:
        for number, raw in enumerate(fh, start=1):
            if not raw.strip():
                continue
            try:
                data = _loads(raw.decode("utf-8"))
            except ValueError as exc:  # JSONDecodeError and UnicodeDecodeError included
                if isinstance(exc, json.JSONDecodeError):
                    reason = f"{exc.msg} (column {exc.colno})"
                else:
                    reason = str(exc)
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
                    stacklevel=2,
                )
                return
            yield scenario_from_json_dict(data, source=source, line=number)


def iter_scenarios(
    path: PathLike, *, allow_truncated_tail: bool = False
) -> Iterator[ConcreteScenario]:
    """Yield the scenarios of a ``.json`` file (one scenario) or of a JSON Lines library."""
    if Path(path).suffix.lower() == ".json":
        yield read_scenario(path)
    else:
        yield from iter_library(path, allow_truncated_tail=allow_truncated_tail)


def read_library(path: PathLike, *, allow_truncated_tail: bool = False) -> list[ConcreteScenario]:
    """Read every scenario of a JSON Lines library (see ``iter_library``)."""
    return list(iter_library(path, allow_truncated_tail=allow_truncated_tail))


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
        raise _BadField(path, f"must be a finite number, got {value!r}")
    return number


def _describe(value: Any) -> str:
    if isinstance(value, (Mapping, list)):
        return "an object" if isinstance(value, Mapping) else "an array"
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return repr(value)


def _parse_scenario(data: Any) -> ConcreteScenario:
    top = _check(data, "<top level>", "an object")
    fmt = _get(top, "format", "format", "a string")
    if fmt != FORMAT:
        raise _BadField("format", f"is {fmt!r}; this reader understands {FORMAT!r}")
    degree = _get(top, "degree", "degree", "an integer")
    n_slices = _get(top, "n_slices", "n_slices", "an integer")
    duration = _get(top, "slice_duration", "slice_duration", "a number")
    for key, value, ok, rule in (
        ("degree", degree, degree >= 2, "at least 2"),
        ("n_slices", n_slices, n_slices >= 1, "at least 1"),
        ("slice_duration", duration, duration > 0, "positive"),
    ):
        if not ok:
            raise _BadField(key, f"must be {rule}, got {value!r}")
    scenes = _get(top, "scene_of_slice", "scene_of_slice", "an array", [])
    scenes = [_check(name, f"scene_of_slice[{i}]", "a string") for i, name in enumerate(scenes)]
    if scenes and len(scenes) != n_slices:
        raise _BadField("scene_of_slice", f"has {len(scenes)} entries, n_slices is {n_slices}")
    actors = _get(top, "actors", "actors", "an object")
    if not actors:
        raise _BadField("actors", "must name at least one actor")
    try:
        return ConcreteScenario(
            id=_get(top, "id", "id", "a string"),
            abstract=_get(top, "abstract", "abstract", "a string"),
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
            road=_get(top, "road", "road", "an object", {}),
            extra={k: v for k, v in top.items() if k not in TOP_LEVEL_FIELDS},
        )
    except FormatError as exc:
        raise _BadField("<top level>", str(exc)) from None


def _parse_actor(value: Any, path: str, degree: int, n_slices: int) -> ActorTrajectory:
    actor = _check(value, path, "an object")
    try:
        params = VehicleParams.from_json_dict(_get(actor, "params", f"{path}.params", "an object"))
    except SpecError as exc:
        raise _BadField(
            f"{path}.params" + (f".{exc.key}" if exc.key else ""), exc.message
        ) from None
    slices = _get(actor, "slices", f"{path}.slices", "an array")
    if len(slices) != n_slices:
        raise _BadField(f"{path}.slices", f"has {len(slices)} slices, n_slices is {n_slices}")
    intervals = []
    where = f"{path}.heading_intervals_deg"
    for k, item in enumerate(_get(actor, "heading_intervals_deg", where, "an array", [])):
        if len(_check(item, f"{where}[{k}]", "an array")) != 2:
            raise _BadField(f"{where}[{k}]", "must be [low, high] in degrees")
        lo, hi = (_check(v, f"{where}[{k}]", "a number") for v in item)
        if hi < lo:
            raise _BadField(f"{where}[{k}]", f"has high {hi!r} below low {lo!r}")
        intervals.append((lo, hi))
    return ActorTrajectory(
        params=params,
        slices=tuple(_parse_slice(s, f"{path}.slices[{i}]", degree) for i, s in enumerate(slices)),
        static=_get(actor, "static", f"{path}.static", "true or false", False),
        intervals_deg=tuple(intervals),
        extra={k: v for k, v in actor.items() if k not in _ACTOR_FIELDS},
    )


def _parse_slice(value: Any, path: str, degree: int) -> SliceCurve:
    item = _check(value, path, "an object")
    points = _get(item, "points", f"{path}.points", "an array")
    if len(points) != degree + 1:
        needs = f"has {len(points)} control points, degree {degree} needs {degree + 1}"
        raise _BadField(f"{path}.points", needs)
    coords = []
    for k, point in enumerate(points):
        where = f"{path}.points[{k}]"
        if len(_check(point, where, "an array")) != 2:
            raise _BadField(where, f"must be [x, y], got {len(point)} numbers")
        coords.append([_check(c, where, "a number") for c in point])
    where = f"{path}.heading_interval_deg"
    heading = _get(item, "heading_interval_deg", where, "an array")
    if len(heading) != 2:
        raise _BadField(where, "must be [low, high] in degrees")
    lo, hi = (_check(v, where, "a number") for v in heading)
    if hi < lo:
        raise _BadField(where, f"has high {hi!r} below low {lo!r}")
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
    return json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_reject_constant)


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
    directory = path.parent
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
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
    "atomic_write",
    "atomic_write_bytes",
    "dumps_scenario",
    "exact_steering_degrees",
    "iter_library",
    "loads_scenario",
    "read_library",
    "read_scenario",
    "scenario_from_json_dict",
    "scenario_to_json_dict",
    "to_json_value",
    "write_library",
    "write_scenario",
]
