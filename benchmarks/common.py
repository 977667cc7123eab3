"""Shared helpers of the benchmarks: machine description, medians, JSON output."""

from __future__ import annotations

import json
import os
import platform
import statistics
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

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


def write_json(name: str, data: dict[str, Any], directory: Path | None = None) -> Path:
    """Write ``data`` (with the machine description) to ``results/NAME.json`` atomically."""
    directory = directory or RESULTS
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.json"
    payload = {"benchmark": name, "machine": machine(), **data}
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{name}.", suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(payload, fh, indent=1)
        fh.write("\n")
    os.replace(tmp, path)
    return path
