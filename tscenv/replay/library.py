"""The environments' default scenario libraries: solved from the bundled YAML, cached on disk.

Until the enumerator's libraries are bundled, a default library of ``n`` scenarios of a bundled
abstract scenario is made by solving it with seeds ``seed, seed + 1, ...`` (about a second
each) and cached as a JSON Lines file. The cache folder is ``$TSCENV_CACHE`` if set, else
``$XDG_CACHE_HOME/tscenv``, else ``~/.cache/tscenv``; the file name holds the arguments, the
tscenv version and a hash of the YAML, so an edited scenario is solved again. Files are written
atomically, so concurrent first uses at worst solve twice.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from pathlib import Path

from tscenv import __version__
from tscenv.data import bundled_scenario
from tscenv.errors import FormatError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library, write_library

CACHE_ENV = "TSCENV_CACHE"
""" Environment variable that overrides the cache folder """


def cache_dir() -> Path:
    """Return the folder of cached libraries (not created)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "tscenv"


def default_library(name: str, n: int = 8, seed: int = 0) -> list[ConcreteScenario]:
    """Return ``n`` concrete scenarios of bundled scenario ``name``, from the cache if there.

    Scenario k is solved with seed ``seed + k`` and gets id ``<name>-<k:07d>`` and index k.

    Args:
        name: A bundled scenario (``overtake``, ``left_turn``, ``right_turn``, ``parking``).
        n: Number of scenarios (>= 1).
        seed: Seed of the first scenario.

    Raises:
        ValueError: ``n`` is below 1.
        SpecError: No bundled scenario has that name.
        UnsatisfiableError: The scenario has no solution (never for the bundled ones).
    """
    if n < 1:
        raise ValueError(f"a library needs n >= 1 scenarios, got {n}")
    yaml_path = bundled_scenario(name)
    digest = hashlib.sha256(yaml_path.read_bytes()).hexdigest()[:12]
    path = cache_dir() / f"{name}-n{n}-s{seed}-v{__version__}-{digest}.jsonl"
    if path.is_file():
        try:
            scenarios = read_library(path)
        except FormatError:
            scenarios = []
        if len(scenarios) == n:
            return scenarios
    scenarios = _solve(yaml_path, name, n, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_library(path, scenarios)
    return scenarios


def _solve(yaml_path: Path, name: str, n: int, seed: int) -> list[ConcreteScenario]:
    # Imported here: the solver (and z3) is only needed when the cache misses.
    from tscenv.solve.scenario import solve_scenario
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(yaml_path)
    out = []
    for k in range(n):
        sc = solve_scenario(spec, SolverConfig(seed=seed + k)).scenario
        out.append(dataclasses.replace(sc, id=f"{name}-{k:07d}", index=k, seed=seed + k))
    return out


__all__ = ["CACHE_ENV", "cache_dir", "default_library"]
