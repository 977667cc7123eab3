"""Export of concrete scenarios to other simulators' formats: OpenSCENARIO/OpenDRIVE, CommonRoad.

The writers live in ``tscenv.export.openscenario`` (needs ``pip install 'tscenv[export]'``, i.e.
scenariogeneration) and ``tscenv.export.commonroad`` (needs ``pip install 'tscenv[commonroad]'``,
i.e. commonroad-io); ``tscenv.export.nurbs`` (numpy only) writes a Bezier spline as an exact NURBS
curve and evaluates NURBS curves. Importing this package, ``nurbs`` or ``command`` needs none of
the optional packages: they are imported by the functions that use them.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from types import ModuleType
from typing import Any

from tscenv.errors import FormatError, TscenvError
from tscenv.spec.road import RoadSpec

_ROAD_FIELDS = (
    "lanes",
    "lane_width",
    "length",
    "x_start",
    "corner_radius",
    "arm_length",
    "bay_length",
    "bay_width",
    "bays",
    "bays_start",
)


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
    if not data:
        raise FormatError("the scenario records no road; export needs one")
    try:
        kwargs: dict[str, Any] = {"kind": data["type"]}
        for name in _ROAD_FIELDS:
            if name in data:
                kwargs[name] = int(data[name]) if name in ("lanes", "bays") else float(data[name])
        return RoadSpec(**kwargs)
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(f"the scenario's road is malformed: {exc}") from None


__all__ = ["ExportError", "MissingDependencyError", "require", "road_spec"]
