"""Enumerate into a library file: JSON Lines written as found, locked, resumable.

``tscenv sample`` runs :func:`sample_library`: one :class:`~tscenv.solve.enumerate.Enumerator`
(or the cubes of ``tscenv.solve.workers`` on several workers) whose scenarios are appended and
flushed one line at a time, so an interrupted run leaves a valid library. A resumed run keeps the
library's scenarios (dropping a cut-off last line), blocks their classes and adds to them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from tscenv.errors import FormatError
from tscenv.parallel import Backend, verifier_processes
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import atomic_write_bytes
from tscenv.solve.cube import DEFAULT_CUBES
from tscenv.solve.enumerate import EnumerationStats, Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.scenario import ScenarioSpec


@dataclass(frozen=True, slots=True)
class Parallel:
    """How a parallel enumeration runs (``tscenv.solve.workers``)."""

    cubes: int = DEFAULT_CUBES
    """ Cubes of the class space: the library depends on this number """
    workers: int = 1
    """ Processes that share the cubes out (1: all in this process) """
    backend: Backend = "process"
    address: str | None = None
    """ Ray's cluster address (``auto``, ``ray://host:port``); None: a local instance """


def sample_library(
    spec: ScenarioSpec,
    path: Path,
    n: int,
    *,
    features: tuple[Feature, ...] | None = None,
    config: SolverConfig | None = None,
    slices: int | None = None,
    resume: bool = False,
    progress: bool = False,
    recenter: bool = False,
    parallel: Parallel | None = None,
) -> EnumerationStats:
    """Enumerate up to ``n`` scenarios of ``spec`` into the JSON Lines library ``path``.

    Each scenario is written as one line and flushed as soon as it is found, so an interrupted
    run leaves a valid library (at worst with a cut-off last line, which ``resume`` drops).

    Args:
        spec: The abstract scenario.
        path: The library; overwritten unless ``resume``.
        n: How many scenarios the library should hold in the end.
        features: Class-key features (``spec.features()`` if None).
        config: Seed and per-check timeout.
        slices: A fixed N.
        resume: Keep the scenarios already in ``path`` (dropping a cut-off last line), block
            their classes and add scenarios until the library holds ``n``.
        progress: Show a progress bar on stderr.
        recenter: Move each model into the interior of its class (see :class:`Enumerator`).
        parallel: Enumerate the class space's cubes on workers (``tscenv.solve.workers``: the
            library depends on the cube count, not on the workers); None: one solver.

    Raises:
        FormatError: ``resume`` and the existing library is not valid or was made with other
            features or another N.
        BusyError: Another process is writing ``path`` (:func:`tscenv.scenario.io.library_lock`).
    """
    from tscenv.scenario.io import library_lock

    with library_lock(path):
        return _sample_locked(
            spec, path, n, features, config, slices, resume, progress, recenter, parallel
        )


def _sample_locked(
    spec: ScenarioSpec,
    path: Path,
    n: int,
    features: tuple[Feature, ...] | None,
    config: SolverConfig | None,
    slices: int | None,
    resume: bool,
    progress: bool,
    recenter: bool,
    parallel: Parallel | None,
) -> EnumerationStats:
    """:func:`sample_library` while holding the library's lock."""
    from tscenv.scenario.io import append_to_library

    existing = _resumed(spec, path) if resume and path.exists() else []
    wanted = max(0, n - len(existing))
    bar = _Progress(spec.name, n, len(existing)) if progress else None
    tick = bar.tick if bar is not None else _no_tick
    mode = "a" if resume else "w"
    path.parent.mkdir(parents=True, exist_ok=True)
    first_index = 1 + max((sc.index for sc in existing), default=-1)
    models, stats = _models(
        spec, wanted, existing, first_index, tick, features, config, slices, recenter, parallel
    )
    try:
        with open(path, mode, encoding="utf-8") as fh:
            for sc in models:
                append_to_library(fh, sc)
    except KeyboardInterrupt:
        stats.stopped_by = "interrupted"
        raise
    finally:
        if bar is not None:
            bar.close()
    return stats


def _models(
    spec: ScenarioSpec,
    wanted: int,
    existing: list[ConcreteScenario],
    first_index: int,
    tick: Callable[[EnumerationStats], None],
    features: tuple[Feature, ...] | None,
    config: SolverConfig | None,
    slices: int | None,
    recenter: bool,
    parallel: Parallel | None,
) -> tuple[Iterator[ConcreteScenario], EnumerationStats]:
    """The scenarios a run adds to a library (the ``existing`` ones blocked), and its stats."""
    if parallel is None:
        enumerator = Enumerator(
            spec, features=features, config=config, slices=slices, recenter=recenter
        )
        enumerator.block(sc.features for sc in existing)
        models = enumerator.run(
            wanted, first_index=first_index, on_check=tick, verify_workers=verifier_processes()
        )
        return models, enumerator.stats
    from tscenv.solve.workers import run_cubes

    stats = EnumerationStats(resumed=len(existing))
    models = run_cubes(
        spec,
        wanted,
        cubes=parallel.cubes,
        workers=parallel.workers,
        backend=parallel.backend,
        address=parallel.address,
        features=features,
        config=config,
        slices=slices,
        recenter=recenter,
        blocked=[sc.features for sc in existing],
        first_index=first_index,
        stats=stats,
        on_found=tick,
    )
    return models, stats


def _resumed(spec: ScenarioSpec, path: Path) -> list[ConcreteScenario]:
    """The scenarios of the library ``path`` that a resumed run keeps (a cut-off tail dropped).

    Raises:
        FormatError: The library holds scenarios of another abstract scenario.
    """
    import warnings

    from tscenv.scenario.io import TruncatedLibraryWarning, iter_library

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLibraryWarning)
        existing = list(iter_library(path, allow_truncated_tail=True))
    _rewrite_prefix(path, len(existing))
    for sc in existing:
        if sc.abstract != spec.name:
            raise FormatError(
                f"{path}: holds scenarios of {sc.abstract!r}, not {spec.name!r}; "
                "resume with the scenario it was made from"
            )
    return existing


class _Progress:
    """A progress bar on stderr over the library's scenarios, the resumed ones included."""

    def __init__(self, name: str, n: int, resumed: int) -> None:
        from tqdm import tqdm

        self.resumed = resumed
        self.bar = tqdm(total=n, initial=resumed, unit="scenario", desc=name)

    def tick(self, stats: EnumerationStats) -> None:
        """Show the run's progress so far."""
        self.bar.n = self.resumed + stats.found
        self.bar.set_postfix(rejected=stats.rejected, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        """End the bar."""
        self.bar.close()


def _no_tick(stats: EnumerationStats) -> None:
    """No progress to show."""


def _rewrite_prefix(path: Path, keep: int) -> None:
    """Cut ``path`` after its first ``keep`` non-blank lines (drops a cut-off tail)."""
    data = path.read_bytes()
    lines = data.splitlines(keepends=True)
    out, count = [], 0
    for line in lines:
        if count == keep:
            break
        out.append(line)
        if line.strip():
            count += 1
    text = b"".join(out)
    if text != data:
        atomic_write_bytes(path, text)
