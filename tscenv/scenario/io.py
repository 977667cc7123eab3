"""JSON and JSON Lines I/O of concrete scenarios in format ``tscenv.concrete/1`` (DESIGN.md).

A scenario is one JSON object; a library is a JSON Lines file with one scenario per line. Writing
is canonical: the same scenario always gives the same bytes (top-level fields in the documented
order, then unknown fields sorted; every nested object with sorted keys; floats at ``repr``
precision, so reading gives back the identical float). Errors name the file, the line of a library
and the dotted field (``actors.ego.slices[3].points``); the parsing and checking of one
scenario record, which names the field, is :mod:`tscenv.scenario.record`.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
import warnings
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, TypeAlias

from tscenv.errors import BusyError, FormatError
from tscenv.scenario.concrete import (
    FORMAT,
    TOP_LEVEL_FIELDS,
    ConcreteScenario,
    exact_steering_degrees,
    to_json_value,
)
from tscenv.scenario.record import BadField, check_depth, parse_scenario
from tscenv.spec.limits import (
    MAX_JSON_DEPTH,
    MAX_SCENARIO_BYTES,
    over_limit,
)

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
        check_depth(data)
        sc = parse_scenario(data)
    except BadField as exc:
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


def _too_long(size: int, what: str = "scenario") -> str:
    return over_limit(
        f"a {what} of {size:,} bytes or more", MAX_SCENARIO_BYTES, "MAX_SCENARIO_BYTES", "bytes"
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
