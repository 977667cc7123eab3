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

from tscenv.errors import TscenvError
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


__all__ = ["ExportError", "MissingDependencyError", "require", "road_spec"]
