"""The environments' default libraries: shipped verified with the package, enumerated on demand.

The default library of a bundled scenario (``overtake``, ``left_turn``, ``right_turn``,
``parking``) is the start of its all-SMT enumeration with seed 0 over its default class-key
features (``tscenv.spec.coverage.default_features``): distinct motions, each checked by the
independent verifier and the scene monitor when it was made. The libraries are shipped as
package data (``tscenv/data/libraries/NAME.jsonl.gz``, JSON Lines compressed with gzip), made
by ``python -m tscenv.envs.build`` from the bundled YAML; ``manifest.json`` beside them holds
each library's size, seed, the SHA-256 of its JSON Lines text and that of the YAML it was made
from. Reading one checks its digest, so a damaged or edited file
is refused rather than replayed, and the first ``gym.make`` costs a file read, no solver.

Another size than the shipped one's, or another seed, is enumerated on first use (with a
progress bar) and cached: ``$TSCENV_CACHE`` if set, else ``$XDG_CACHE_HOME/tscenv``, else
``~/.cache/tscenv``, the file name holding the arguments and the YAML's digest, with a digest
file beside it that is checked on every read. Files are written atomically.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
import sys
import zlib
from importlib import resources
from pathlib import Path
from typing import Any

from tscenv import __version__
from tscenv.data import bundled_scenario
from tscenv.errors import FormatError, SolverTimeout, SpecError, UnsatisfiableError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import atomic_write, loads_scenario, write_library
from tscenv.scenario.library import Library

CACHE_ENV = "TSCENV_CACHE"
""" Environment variable that overrides the cache folder """

SEED = 0
""" Seed of the shipped libraries' enumeration """


def manifest() -> dict[str, dict[str, Any]]:
    """Return the shipped libraries' manifest: per name, ``size``, ``seed``, ``sha256``, ...

    Empty when no library is shipped (a checkout before ``python -m tscenv.envs.build``).
    """
    path = resources.files("tscenv.data") / "libraries" / "manifest.json"
    if not path.is_file():
        return {}
    data: dict[str, dict[str, Any]] = json.loads(path.read_text(encoding="utf-8"))
    return data


def shipped_size(name: str) -> int:
    """Return how many scenarios the shipped library of ``name`` holds (0 if none is shipped)."""
    return int(manifest().get(name, {}).get("size", 0))


def shipped_path(name: str) -> Path:
    """Return the path of the shipped library of ``name`` (it may not exist)."""
    return Path(str(resources.files("tscenv.data") / "libraries" / f"{name}.jsonl.gz"))


def shipped_text(name: str) -> str:
    """Return the JSON Lines text of the shipped library of ``name``, its digest checked.

    Raises:
        FormatError: The file is not the one the manifest describes.
    """
    path = shipped_path(name)
    try:
        data = gzip.decompress(path.read_bytes())
    except (OSError, EOFError, zlib.error) as exc:
        raise FormatError(f"{path}: not a gzip file ({exc}): reinstall tscenv") from None
    _check_digest(path, data, str(manifest()[name]["sha256"]))
    return data.decode("utf-8")


def behaviours_path(name: str) -> Path:
    """Return the path of the behaviour digests of the shipped library of ``name``."""
    return shipped_path(name).with_name(f"{name}.behaviours.txt")


def shipped_library(name: str) -> Library:
    """Return the shipped library of ``name``, read (digest checked), parsed on demand.

    It carries its scenarios' behaviour digests when the build recorded them (checked against
    the manifest too), so that splitting it needs no trajectory.

    Raises:
        FormatError: A file is not the one the manifest describes.
    """
    path = shipped_path(name)
    lines = shipped_text(name).splitlines()
    entry = manifest()[name]
    digests = None
    where = behaviours_path(name)
    if "behaviours_sha256" in entry and where.is_file():
        data = where.read_bytes()
        _check_digest(where, data, str(entry["behaviours_sha256"]))
        digests = data.decode("ascii").split()
        if len(digests) != len(lines):
            raise FormatError(
                f"{where}: {len(digests)} behaviour digests for {len(lines)} scenarios; "
                "reinstall tscenv"
            )
    return Library(lines, str(path), digests=digests)


def default_library(
    name: str, n: int | None = None, seed: int = SEED, *, progress: bool = True
) -> Library:
    """Return the first ``n`` scenarios of the default library of bundled scenario ``name``.

    Args:
        name: A bundled scenario (``overtake``, ``left_turn``, ``right_turn``, ``parking``).
        n: Number of scenarios (>= 1); None: the whole shipped library.
        seed: Seed of the enumeration; the shipped libraries are seed :data:`SEED`.
        progress: Show a progress bar on stderr when the library must be enumerated.

    Raises:
        ValueError: ``n`` is below 1.
        SpecError: No bundled scenario has that name.
        FormatError: A shipped or cached library fails its digest check.
        UnsatisfiableError: The scenario has fewer than ``n`` classes (or none at all).
        SolverTimeout: A solver check timed out before ``n`` scenarios were found.
    """
    yaml_path = bundled_scenario(name)
    shipped = shipped_size(name)
    if n is None:
        if not shipped:
            raise SpecError(
                f"no default library of {name!r} is shipped with this install: pass "
                "library_size=N to enumerate one, or run `python -m tscenv.envs.build`",
                key="library_size",
            )
        n = shipped
    if n < 1:
        raise ValueError(f"a library needs n >= 1 scenarios, got {n}")
    current = manifest().get(name, {}).get("yaml_sha256") == _sha256(yaml_path.read_bytes())
    if seed == SEED and n <= shipped and current:
        return shipped_library(name)[:n]
    path = cache_path(name, n, seed)
    digest = path.with_name(path.name + ".sha256")
    if path.is_file() and digest.is_file():
        return Library.of(_read_checked(path, digest.read_text(encoding="utf-8").strip()))
    scenarios = enumerate_library(yaml_path, n, seed, progress=progress)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_library(path, scenarios)
    atomic_write(digest, _sha256(path.read_bytes()) + "\n")
    return Library.of(scenarios)


def enumerate_library(
    yaml_path: Path, n: int, seed: int, *, progress: bool = False, fewer: bool = False
) -> list[ConcreteScenario]:
    """Enumerate ``n`` scenarios of the abstract scenario at ``yaml_path`` (no cache).

    Args:
        yaml_path: The abstract scenario.
        n: How many scenarios.
        seed: The enumeration's seed.
        progress: Say what is being done and show a progress bar on stderr.
        fewer: Return every class when the solver proves there are fewer than ``n``.

    Raises:
        UnsatisfiableError: Fewer than ``n`` classes exist (and not ``fewer``).
        SolverTimeout: A solver check timed out first.
    """
    from tscenv.solve.enumerate import Enumerator
    from tscenv.spec.config import SolverConfig
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(yaml_path)
    enumerator = Enumerator(spec, config=SolverConfig(seed=seed))
    bar = None
    if progress:
        from tqdm import tqdm

        print(
            f"tscenv: enumerating a default library of {n} {spec.name} scenarios "
            "(once; cached for later uses)",
            file=sys.stderr,
        )
        bar = tqdm(total=n, unit="scenario", desc=spec.name, file=sys.stderr)
    out: list[ConcreteScenario] = []
    try:
        # Verified in this process: an env may be made in a daemonic process (a vector-env
        # worker), which may not start the enumerator's verifier processes.
        for sc in enumerator.run(n, verify_workers=0):
            out.append(sc)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if len(out) < n and enumerator.stats.stopped_by == "timeout":
        raise SolverTimeout(
            f"z3 gave up on {spec.name} after {len(out)} of {n} scenarios",
            n_slices=enumerator.stats.n_slices,
        )
    if len(out) < n and not (fewer and enumerator.stats.complete):
        raise UnsatisfiableError(
            f"{spec.name} has only {len(out)} scenario classes; asked for {n}",
            n_slices=enumerator.stats.n_slices,
        )
    return out


def cache_dir() -> Path:
    """Return the folder of cached libraries (not created)."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "tscenv"


def cache_path(name: str, n: int, seed: int) -> Path:
    """Return the cache file of an enumerated default library (it may not exist).

    Raises:
        SpecError: No bundled scenario has that name.
    """
    digest = _sha256(bundled_scenario(name).read_bytes())[:12]
    return cache_dir() / f"{name}-n{n}-s{seed}-v{__version__}-{digest}.jsonl"


def _read_checked(path: Path, sha256: str) -> list[ConcreteScenario]:
    """Read a JSON Lines library whose bytes must have the SHA-256 ``sha256``."""
    data = path.read_bytes()
    _check_digest(path, data, sha256)
    return _parse(data.decode("utf-8"), path)


def _check_digest(path: Path, data: bytes, sha256: str) -> None:
    if _sha256(data) != sha256:
        raise FormatError(
            f"{path}: the library's SHA-256 does not match its record; the file was changed or "
            "damaged: reinstall tscenv (shipped) or delete it (cached) to enumerate it again"
        )


def _parse(text: str, path: Path) -> list[ConcreteScenario]:
    return [
        loads_scenario(line, source=f"{path}:{k}")
        for k, line in enumerate(text.splitlines(), start=1)
        if line.strip()
    ]


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


__all__ = [
    "CACHE_ENV",
    "SEED",
    "behaviours_path",
    "cache_dir",
    "cache_path",
    "default_library",
    "enumerate_library",
    "manifest",
    "shipped_library",
    "shipped_path",
    "shipped_size",
    "shipped_text",
]
