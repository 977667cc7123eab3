"""Stage 5: concrete scenarios as numpy data, their JSON / JSON Lines files, dense evaluation.

Dense state evaluation lives in ``tscenv.scenario.state``; it is not imported here, so that the
independent verifier can read files without loading ``tscenv.geometry``.
"""

from tscenv.scenario.concrete import FORMAT, ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.scenario.io import (
    TruncatedLibraryWarning,
    append_to_library,
    dumps_scenario,
    iter_library,
    loads_scenario,
    read_library,
    read_scenario,
    scenario_from_json_dict,
    scenario_to_json_dict,
    write_library,
    write_scenario,
)

__all__ = [
    "FORMAT",
    "ActorTrajectory",
    "ConcreteScenario",
    "SliceCurve",
    "TruncatedLibraryWarning",
    "append_to_library",
    "dumps_scenario",
    "iter_library",
    "loads_scenario",
    "read_library",
    "read_scenario",
    "scenario_from_json_dict",
    "scenario_to_json_dict",
    "write_library",
    "write_scenario",
]
