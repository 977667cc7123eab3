"""Export of concrete scenarios to other simulators' formats: OpenSCENARIO/OpenDRIVE, CommonRoad.

The writers live in ``tscenv.export.openscenario`` (needs ``pip install 'tscenv[export]'``, i.e.
scenariogeneration) and ``tscenv.export.commonroad`` (needs ``pip install 'tscenv[commonroad]'``,
i.e. commonroad-io); ``tscenv.export.nurbs`` (numpy only) writes a Bezier spline as an exact NURBS
curve and evaluates NURBS curves. Importing this package, ``nurbs`` or ``command`` needs none of
the optional packages: they are imported by the functions that use them.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

from tscenv.errors import TscenvError
from tscenv.scenario.concrete import scenario_id_problem
from tscenv.spec.limits import MAX_EXPORT_SAMPLES, over_limit
from tscenv.spec.road import RoadSpec


class ExportError(TscenvError):
    """A scenario cannot be written in the requested format."""


class MissingDependencyError(ExportError, ImportError):
    """An optional package that an export format needs is not installed.

    Args:
        module: The module that failed to import.
        extra: The ``tscenv`` extra that installs it (``export``, ``commonroad``).
    """

    def __init__(self, module: str, extra: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(
            f"this export needs the Python package {module!r}: pip install 'tscenv[{extra}]'"
        )


def require(module: str, extra: str) -> ModuleType:
    """Import and return ``module``.

    Raises:
        MissingDependencyError: It is not installed; the message names the extra to install.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(module, extra) from exc


def road_spec(data: Mapping[str, Any]) -> RoadSpec:
    """Return the RoadSpec recorded in a concrete scenario's ``road`` field (``regions`` ignored).

    Raises:
        FormatError: The field is empty, a value is missing or has the wrong type.
    """
    return RoadSpec.from_json_dict(data)


def output_path(out_dir: str | Path, scenario_id: str, suffix: str) -> Path:
    """Return ``out_dir / (scenario_id + suffix)``, a file that cannot lie outside ``out_dir``.

    The id must be a safe name (``tscenv.spec.limits.SCENARIO_ID``: no path separator, no
    control character, not ``..``), as the library reader already demands; a scenario made in
    code is checked here again.

    Raises:
        ExportError: The id is not a safe file name.
    """
    problem = scenario_id_problem(scenario_id)
    if problem is not None:
        raise ExportError(f"scenario id {problem}; refusing to use it as a file name")
    out = Path(out_dir)
    path = out / f"{scenario_id}{suffix}"
    if path.parent != out or path.name != f"{scenario_id}{suffix}":  # defence in depth
        raise ExportError(f"scenario id {scenario_id!r} would leave the output folder {out}")
    return path


def sample_count(duration: float, dt: float) -> int:
    """Return how many states an actor of a ``duration`` scenario gets every ``dt`` (with t = 0).

    Raises:
        ExportError: ``dt`` is not a positive finite number, or the count is over
            ``MAX_EXPORT_SAMPLES``.
    """
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ExportError(f"dt must be a positive number of seconds, got {dt!r}")
    steps = duration / dt
    if not steps < MAX_EXPORT_SAMPLES:
        raise ExportError(
            over_limit(
                f"sampling {duration:g} s every {dt:g} s ({steps:.3g} states per actor)",
                MAX_EXPORT_SAMPLES,
                "MAX_EXPORT_SAMPLES",
            )
            + "; use a larger --dt"
        )
    return math.floor(steps * (1.0 + 1e-12)) + 1


__all__ = [
    "ExportError",
    "MissingDependencyError",
    "output_path",
    "require",
    "road_spec",
    "sample_count",
]
