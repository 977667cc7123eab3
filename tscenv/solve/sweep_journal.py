"""A sweep's journal: every decided cell on disk as it arrives, so a killed sweep can resume.

``tscenv sweep -o DIR`` appends each cell's result to ``DIR/cells.journal.jsonl`` (one JSON line,
flushed) while it runs, and removes the file once ``cells.csv`` and the witnesses are written.
``--resume`` reads it back: the cells of every chunk it holds whole are kept, the rest decided
(:func:`tscenv.solve.sweep.run_sweep`'s ``decided``). The first line says which sweep the journal
belongs to (the scenario file's SHA-256, the axes, the seed and the timeout); a journal of another
sweep is refused rather than mixed in. A cut-off last line (a kill mid-write) is dropped. Every
SAT witness read back is checked again by the independent verifier; the
UNSAT and UNKNOWN verdicts are taken as written (delete the journal to decide them again).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from tscenv.errors import FormatError
from tscenv.spec.limits import MAX_SCENARIO_BYTES, over_limit

if TYPE_CHECKING:
    from tscenv.solve.sweep import CellResult

JOURNAL = "cells.journal.jsonl"
""" File name of the journal in the sweep's output folder """

FORMAT = "tscenv.sweep-journal/1"
""" The journal's format tag (its first line) """


def journal_header(
    scenario_sha256: str, axes: Sequence[str], seed: int, timeout: float
) -> dict[str, Any]:
    """The first line of a journal: what makes two sweeps the same sweep."""
    return {
        "format": FORMAT,
        "scenario_sha256": scenario_sha256,
        "axes": list(axes),
        "seed": seed,
        "timeout": timeout,
    }


class SweepJournal:
    """The journal of one sweep into ``out`` (module doc).

    Args:
        out: The sweep's output folder (created if missing).
        header: :func:`journal_header` of this sweep.
        resume: Read the cells of an existing journal of the same sweep and append to it;
            otherwise start a new journal.

    Raises:
        FormatError: ``resume`` and the journal belongs to another sweep, or a line is broken.
    """

    def __init__(self, out: Path, header: Mapping[str, Any], *, resume: bool) -> None:
        out.mkdir(parents=True, exist_ok=True)
        self.path = out / JOURNAL
        self.decided: dict[tuple[int, ...], CellResult] = {}
        if resume and self.path.is_file():
            self.decided = _read(self.path, header)
            self._fh: IO[str] = open(self.path, "a", encoding="utf-8")  # noqa: SIM115
        else:
            self._fh = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
            self._write(dict(header))

    def record(self, result: Any) -> None:
        """Append one decided cell (a :class:`~tscenv.solve.sweep.CellResult`) and flush it."""
        self._write(result.to_json())

    def _write(self, obj: Mapping[str, Any]) -> None:
        self._fh.write(json.dumps(obj, sort_keys=True, allow_nan=False) + "\n")
        self._fh.flush()

    def close(self, *, remove: bool) -> None:
        """Close the file; ``remove`` it too (the sweep's outputs are written)."""
        self._fh.close()
        if remove:
            self.path.unlink(missing_ok=True)


def _read(path: Path, header: Mapping[str, Any]) -> dict[tuple[int, ...], CellResult]:
    """The cells of the journal at ``path`` (module doc for what is checked)."""
    size = path.stat().st_size
    if size > MAX_SCENARIO_BYTES * 64:
        raise FormatError(
            f"{path}: " + over_limit("a journal", MAX_SCENARIO_BYTES * 64, "64 MAX_SCENARIO_BYTES")
        )
    lines = path.read_text(encoding="utf-8", errors="replace").split("\n")
    _check_header(path, lines[0], header)
    out: dict[tuple[int, ...], CellResult] = {}
    body = lines[1:]
    for k, line in enumerate(body, start=2):
        if not line.strip():
            continue
        result = _cell_result(path, k, line, last=k >= len(body))
        if result is None:
            continue  # the last line, cut off by a kill: decided again
        _check_witness(path, k, result)
        out[result.index] = result
    return out


def _check_header(path: Path, line: str, header: Mapping[str, Any]) -> None:
    """Raise a FormatError unless the journal's first line is this sweep's ``header``."""
    try:
        first = json.loads(line)
    except (ValueError, RecursionError):
        first = None
    if first != dict(header):
        raise FormatError(
            f"{path}: this journal belongs to another sweep (another scenario file, grid, seed "
            "or timeout); delete it, or sweep into another folder"
        )


def _cell_result(path: Path, k: int, line: str, *, last: bool) -> CellResult | None:
    """The cell result on line ``k``; None for a cut-off ``last`` line (raises for another)."""
    from tscenv.solve.sweep import CellResult

    try:
        return CellResult.from_json(json.loads(line))
    except (ValueError, KeyError, TypeError, RecursionError) as exc:
        if last:
            return None
        message = f"{path}:{k}: not a cell result ({exc}); delete the journal"
        raise FormatError(message) from None


def _check_witness(path: Path, k: int, result: CellResult) -> None:
    """Raise a FormatError if the witness of the result on line ``k`` fails the verifier."""
    from tscenv.scenario.io import loads_scenario
    from tscenv.verify import verify_scenario

    if result.witness is None:
        return
    try:
        ok = verify_scenario(loads_scenario(result.witness)).ok
    except (FormatError, ValueError) as exc:
        raise FormatError(f"{path}:{k}: bad witness ({exc}); delete the journal") from None
    if not ok:
        raise FormatError(
            f"{path}:{k}: the witness of cell {list(result.index)} fails the verifier; "
            "delete the journal"
        )


__all__ = ["FORMAT", "JOURNAL", "SweepJournal", "journal_header"]
