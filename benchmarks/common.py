"""Shared helpers of the benchmarks: machine description, medians, JSON output."""

from __future__ import annotations

import json
import os
import platform
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tscenv.scenario.io import atomic_write

RESULTS = Path(__file__).parent / "results"
""" Where every benchmark writes its JSON """


def machine() -> dict[str, Any]:
    """Describe the machine and the versions a figure was measured with."""
    import numpy
    import z3

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "z3": z3.get_version_string(),
        "numpy": numpy.__version__,
    }


def median(values: Sequence[float]) -> float:
    """Return the median of ``values``."""
    return float(statistics.median(values))


def replace_section(path: Path, start: str, end: str, section: str, *, append: bool) -> bool:
    """Put ``section`` (its markers included) in place of the text from ``start`` to ``end``.

    Without the markers in the file, the section is appended if ``append``, else nothing is
    written. The file is replaced atomically. Returns whether it changed.
    """
    text = path.read_text(encoding="utf-8")
    if start in text and end in text:
        head, rest = text.split(start, 1)
        _, tail = rest.split(end, 1)
        new = head + section + tail
    elif append:
        new = text.rstrip("\n") + "\n\n" + section + "\n"
    else:
        return False
    if new == text:
        return False
    atomic_write(path, new)
    return True


def training_summary(training: dict[str, Any], sep: str = ", ") -> str:
    """Return ``PPO 100352 steps in 413 s (243 env steps/s), ...`` of a benchmark's training."""
    return sep.join(
        f"{algo.upper()} {t['total_timesteps']} steps in {t['seconds']:.0f} s "
        f"({t['steps_per_second']:.0f} env steps/s)"
        for algo, t in training.items()
    )


def read_results(name: str) -> dict[str, Any] | None:
    """The last ``results/NAME.json`` a benchmark wrote, or None if there is none."""
    path = RESULTS / f"{name}.json"
    if not path.is_file():
        return None
    data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return data


def write_json(name: str, data: dict[str, Any], directory: Path | None = None) -> Path:
    """Write ``data`` (with the machine description) to ``results/NAME.json`` atomically."""
    directory = directory or RESULTS
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.json"
    payload = {"benchmark": name, "machine": machine(), **data}
    atomic_write(path, json.dumps(payload, indent=1) + "\n")
    return path
