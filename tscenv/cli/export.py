"""``tscenv export``: concrete scenarios as OpenSCENARIO/OpenDRIVE or CommonRoad files.

The arguments and the run live with the writers, :mod:`tscenv.export.command`.
"""

from __future__ import annotations

from tscenv.export.command import add_arguments, run

HELP = "write concrete scenarios as OpenSCENARIO/OpenDRIVE or CommonRoad files"

__all__ = ["HELP", "add_arguments", "run"]
