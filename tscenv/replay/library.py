"""The environments' default scenario libraries: enumerated from the bundled YAML, cached on disk.

A default library of ``n`` scenarios of a bundled abstract scenario is made by the all-SMT
enumerator (``tscenv.solve.enumerate.Enumerator``): ``n`` pairwise distinct classes (distinct
``class_key``), each checked by the independent verifier and the scene monitor, in a
deterministic order for a given seed (about 10 scenarios/s after a second or two). The classes
are those of :func:`library_features`: the scenario's own coverage features refined by every
moving actor's initial speed and position in 2 m/s and 2 m bins, because the bundled crossings
and parking have only 8 to 32 classes under their coarse default projection. It is cached
as a JSON Lines file. The cache folder is ``$TSCENV_CACHE`` if set, else
``$XDG_CACHE_HOME/tscenv``, else ``~/.cache/tscenv``; the file name holds the arguments, the
library format version, the tscenv version and a hash of the YAML, so an edited scenario is
enumerated again. Files are written atomically, so concurrent first uses at worst enumerate twice.
"""

from __future__ import annotations

import hashlib
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from tscenv import __version__
from tscenv.data import bundled_scenario
from tscenv.errors import FormatError, SolverTimeout, UnsatisfiableError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library, write_library
from tscenv.spec.coverage import Feature, parse_feature

if TYPE_CHECKING:
    from tscenv.spec.scenario import ScenarioSpec

CACHE_ENV = "TSCENV_CACHE"
""" Environment variable that overrides the cache folder """

LIBRARY_VERSION = 2
""" Version of how default libraries are made (1: solved per seed; 2: enumerated), in the file
name so that caches of another version are not reused """


SPEED_BIN = 2.0
""" Width of the initial-speed bins of the default libraries' class keys [m/s] """

POSITION_BIN = 2.0
""" Width of the initial-position bins of the default libraries' class keys [m] """


def library_features(spec: ScenarioSpec) -> tuple[Feature, ...]:
    """Return the class-key features of a default library (module doc).

    ``spec.features()`` and, for every moving actor, ``A.v@0 in 0:V:2`` (V: the largest v_max
    of the actors, rounded up to a bin) and ``A.x@0 in X0:X1:2`` (the road's x extent).
    """
    names = tuple(a.name for a in spec.actors)
    boxes = spec.road.regions().values()
    x_lo = math.floor(min(b.xlo for b in boxes))
    x_hi = math.ceil(max(b.xhi for b in boxes))
    v_hi = SPEED_BIN * math.ceil(max(a.params.v_max for a in spec.moving) / SPEED_BIN)
    extra = [f"{a.name}.v@0 in 0:{v_hi:g}:{SPEED_BIN:g}" for a in spec.moving]
    extra += [f"{a.name}.x@0 in {x_lo}:{x_hi}:{POSITION_BIN:g}" for a in spec.moving]
    return spec.features() + tuple(parse_feature(text, names) for text in extra)


def cache_dir() -> Path:
    """Return the folder of cached libraries (not created)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "tscenv"


def cache_path(name: str, n: int, seed: int) -> Path:
    """Return the cache file of ``default_library(name, n, seed)`` (it may not exist).

    Raises:
        SpecError: No bundled scenario has that name.
    """
    digest = hashlib.sha256(bundled_scenario(name).read_bytes()).hexdigest()[:12]
    return cache_dir() / f"{name}-n{n}-s{seed}-l{LIBRARY_VERSION}-v{__version__}-{digest}.jsonl"


def default_library(name: str, n: int = 8, seed: int = 0) -> list[ConcreteScenario]:
    """Return ``n`` distinct concrete scenarios of bundled scenario ``name``, cached on disk.

    The scenarios are the first ``n`` of an enumeration with z3 seed ``seed`` over
    :func:`library_features`: pairwise distinct class keys, each verified and monitored,
    indices 0 .. n - 1.

    Args:
        name: A bundled scenario (``overtake``, ``left_turn``, ``right_turn``, ``parking``).
        n: Number of scenarios (>= 1).
        seed: z3 random seed of the enumeration.

    Raises:
        ValueError: ``n`` is below 1.
        SpecError: No bundled scenario has that name.
        UnsatisfiableError: The scenario has fewer than ``n`` classes (or none at all).
        SolverTimeout: A solver check timed out before ``n`` scenarios were found.
    """
    if n < 1:
        raise ValueError(f"a library needs n >= 1 scenarios, got {n}")
    path = cache_path(name, n, seed)
    if path.is_file():
        try:
            scenarios = read_library(path)
        except FormatError:
            scenarios = []
        if len(scenarios) == n:
            return scenarios
    scenarios = _enumerate(bundled_scenario(name), n, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_library(path, scenarios)
    return scenarios


def _enumerate(yaml_path: Path, n: int, seed: int) -> list[ConcreteScenario]:
    # Imported here: the solver (and z3) is only needed when the cache misses.
    from tscenv.solve.enumerate import Enumerator
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(yaml_path)
    enumerator = Enumerator(spec, features=library_features(spec), config=SolverConfig(seed=seed))
    # Verified in this process: an env may be made in a daemonic process (a vector-env worker),
    # which may not start the enumerator's verifier processes.
    out = list(enumerator.run(n, verify_workers=0))
    if len(out) < n and enumerator.stats.stopped_by == "timeout":
        raise SolverTimeout(
            f"z3 gave up on {spec.name} after {len(out)} of {n} scenarios",
            n_slices=enumerator.stats.n_slices,
        )
    if len(out) < n:
        raise UnsatisfiableError(
            f"{spec.name} has only {len(out)} scenario classes; asked for {n}",
            n_slices=enumerator.stats.n_slices,
        )
    return out


__all__ = [
    "CACHE_ENV",
    "LIBRARY_VERSION",
    "POSITION_BIN",
    "SPEED_BIN",
    "cache_dir",
    "cache_path",
    "default_library",
    "library_features",
]
