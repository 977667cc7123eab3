"""The limits every input is checked against before any work starts (docs/scenario-language.md).

A small file must not make tscenv loop, allocate gigabytes or hand z3 a problem it cannot hold:
every count a file states (lanes, bays, slices, actors, scenes, heading intervals, features,
bins, grid cells, export samples ...), every magnitude (coordinates, coefficients, constants) and
the size of every file read is bounded here, in one place. A value over a limit is a
:class:`~tscenv.errors.SpecError` (abstract scenarios, command-line arguments) or a
:class:`~tscenv.errors.FormatError` (concrete scenarios) naming the file, line or key and the
limit, so the command line exits with status 2. The limits are far above what any scenario of
the paper or of ``tscenv/data/scenarios`` uses; raise one here if a real scenario needs more.
"""

from __future__ import annotations

import math
import re
from typing import Final

# --------------------------------------------------------------------------- files

MAX_SCENARIO_FILE_BYTES: Final = 1_048_576
""" Largest abstract scenario YAML file [bytes] (1 MiB; the bundled ones are 2-4 KiB) """

MAX_SCENARIO_BYTES: Final = 16_777_216
""" Largest concrete scenario: a ``.json`` file, or one line of a JSON Lines library [bytes]
(16 MiB; one of 200 slices is about 100 KiB) """

MAX_CONFIG_FILE_BYTES: Final = 1_048_576
""" Largest environment or training config file (``--env-config``) [bytes] """

MAX_YAML_VALUES: Final = 100_000
""" Most values a scenario may expand to through aliases (refuses "billion laughs" files) """

MAX_YAML_DEPTH: Final = 40
""" Deepest nesting of mappings and lists in a scenario YAML """

MAX_JSON_DEPTH: Final = 64
""" Deepest nesting of objects and arrays in a concrete scenario (tscenv writes 8 levels) """

# --------------------------------------------------------------------------- names

MAX_NAME_LENGTH: Final = 64
""" Longest name of an actor, scene, region, quantity or abstract scenario [characters] """

MAX_ID_LENGTH: Final = 128
""" Longest scenario id [characters]; tscenv writes ``overtake-0000017``, ``overtake-solved`` """

SCENARIO_ID: Final = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")
""" A scenario id (and an abstract scenario's name): letters, digits, ``_``, ``.`` and ``-``,
not starting with ``.`` or ``-``. Ids become file names on export, so none may hold a path
separator, a control character or name a parent folder """

ACTOR_NAME: Final = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
""" An actor name: an identifier (it is used in atoms, ``ego.x``, and in exported entity names) """

# --------------------------------------------------------------------------- counts

MAX_LANES: Final = 16
""" Most lanes of a road (per direction on a crossing) """

MAX_BAYS: Final = 200
""" Most parking bays of a parking road """

MAX_ACTORS: Final = 16
""" Most actors (moving and static) of a scenario """

MAX_SCENES: Final = 64
""" Most scenes of a scenario """

MAX_SLICES: Final = 200
""" Most slices N of a scenario (``time.slices``, ``--slices``, a concrete scenario's n_slices) """

MAX_DEGREE: Final = 10
""" Highest Bezier degree of a slice (``encoding.degree``, a concrete scenario's ``degree``) """

MAX_HEADING_INTERVALS: Final = 16
""" Most heading intervals of one actor """

MAX_REGIONS: Final = 256
""" Most user-defined regions """

MAX_QUANTITIES: Final = 64
""" Most named quantities """

MAX_FORMULA_ATOMS: Final = 2_000
""" Most atoms over all scenes, ``always`` formulas and ``constraints`` of a scenario """

MAX_TERMS: Final = 64
""" Most terms of one linear relation or expression (after quantities are substituted) """

MAX_FEATURES: Final = 64
""" Most class-key features (``coverage:`` or ``--feature``) """

MAX_BINS: Final = 1_000
""" Most bins of one binned feature or grid axis (``LO:HI:WIDTH``) """

MAX_GRID_CELLS: Final = 10_000
""" Most cells of a sweep grid (the product of its axes' bins) """

MAX_EXPORT_SAMPLES: Final = 100_000
""" Most sampled states per actor of an export (duration / ``--dt`` + 1) """

MAX_WORKERS: Final = 256
""" Most parallel workers a command starts (``--workers``) """

MAX_SIBLINGS: Final = 10_000
""" Siblings per model at most (``SolverConfig.siblings``, ``tscenv sample --siblings``) """

MAX_CUBES: Final = 64
""" Most cubes of a parallel enumeration (``--cubes``): each holds a solver (tens of MB) in its
worker while the run lasts, all of them in one process with one worker """

MAX_EPISODES: Final = 1_000_000
""" Most episodes one command plays (``--episodes``, ``--episodes-per-cell``) """

MAX_NEIGHBOURHOOD: Final = 10_000
""" Most scenarios a falsification searches near one failure (``--neighbourhood-size``) """

MAX_EXPLORE_EVERY: Final = 10_000
""" Longest falsification turn: one explore step in this many (``--explore-every``) """

# --------------------------------------------------------------------------- magnitudes

MAX_MAGNITUDE: Final = 1e9
""" Largest magnitude of any number in an abstract scenario (coordinates, coefficients and
constants of atoms, times, speeds ...) and of a concrete scenario's coordinates: beyond it
products of coefficients and coordinates lose every digit, and infinities or NaN follow """

MAX_ROAD_LENGTH: Final = 100_000.0
""" Longest road dimension: a road's or an arm's length, a lane's or a bay's width ... [m] """

MIN_ROAD_DIMENSION: Final = 0.01
""" Shortest road dimension (lane width, bay depth ...) [m]: smaller ones make empty regions """

MAX_VEHICLE_DIMENSION: Final = 100.0
""" Longest vehicle dimension: wheelbase, overhangs, width [m] """

MAX_SPEED: Final = 1_000.0
""" Largest speed limit of a vehicle (``v_max``, ``v_max_reverse``) [m/s] """

MAX_ACCELERATION: Final = 1_000.0
""" Largest acceleration limit of a vehicle (``a_max``, ``-a_min``, ``a_lat_max``) [m/s^2] """

MAX_DURATION: Final = 3_600.0
""" Longest scenario, N times the slice duration [s] (replay simulates every step of it) """


def number_text(value: float) -> str:
    """``value`` as ``{value:g}`` shows it, or its order of magnitude beyond a float's range.

    A JSON file may hold an integer of hundreds of digits, which ``:g`` cannot format (it
    converts to a float and overflows).
    """
    try:
        return f"{float(value):g}"
    except OverflowError:
        exponent = int((abs(int(value)).bit_length() - 1) * math.log10(2))
        return f"about {'-' if value < 0 else ''}1e+{exponent}"


def over_limit(what: str, limit: float, name: str, unit: str = "") -> str:
    """Return the message for ``what`` beyond ``limit``, the constant ``name`` of this module.

    ``over_limit("3000000 lanes", MAX_LANES, "MAX_LANES")`` says what was asked, the limit (in
    ``unit``) and where it is documented.
    """
    shown = f"{limit:,}" if isinstance(limit, int) else f"{limit:g}"
    shown += f" {unit}" if unit else ""
    return (
        f"{what} is too large: over the limit of {shown} "
        f"({name}, see Limits in docs/scenario-language.md)"
    )


__all__ = [
    "ACTOR_NAME",
    "MAX_ACCELERATION",
    "MAX_ACTORS",
    "MAX_BAYS",
    "MAX_BINS",
    "MAX_CONFIG_FILE_BYTES",
    "MAX_CUBES",
    "MAX_DEGREE",
    "MAX_DURATION",
    "MAX_EPISODES",
    "MAX_EXPLORE_EVERY",
    "MAX_EXPORT_SAMPLES",
    "MAX_FEATURES",
    "MAX_FORMULA_ATOMS",
    "MAX_GRID_CELLS",
    "MAX_HEADING_INTERVALS",
    "MAX_ID_LENGTH",
    "MAX_JSON_DEPTH",
    "MAX_LANES",
    "MAX_MAGNITUDE",
    "MAX_NAME_LENGTH",
    "MAX_NEIGHBOURHOOD",
    "MAX_QUANTITIES",
    "MAX_REGIONS",
    "MAX_ROAD_LENGTH",
    "MAX_SCENARIO_BYTES",
    "MAX_SCENARIO_FILE_BYTES",
    "MAX_SCENES",
    "MAX_SLICES",
    "MAX_SPEED",
    "MAX_TERMS",
    "MAX_VEHICLE_DIMENSION",
    "MAX_WORKERS",
    "MAX_YAML_DEPTH",
    "MAX_YAML_VALUES",
    "MIN_ROAD_DIMENSION",
    "SCENARIO_ID",
    "number_text",
    "over_limit",
]
