"""All-SMT enumeration: many concrete scenarios of one abstract scenario, pairwise distinct.

Distinctness is by class key, the joint value of the coverage features
(``tscenv.spec.coverage``). One incremental z3 solver holds the scenario at a fixed N (the first
N of the slice range that is satisfiable); after each model the solver gets a blocking clause
over the projection, so the next model has another class key. An UNSAT answer proves that every
class has been found. A fresh z3 context per run and a fixed ``random_seed`` make a run
deterministic: the same spec, seed and features give the same sequence of scenarios.

Every scenario is checked by the independent verifier and the scene monitor before it is
emitted; one that fails (which would be a soundness bug) is blocked and counted, never emitted.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import z3

from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import FormatError, SolverTimeout, UnsatisfiableError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.scenario import concrete_from_model, slice_range
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import verify_scenario
from tscenv.verify.monitor import monitor_scenario


@dataclass
class EnumerationStats:
    """What an enumeration run did, updated as it goes."""

    n_slices: int = 0
    """ N of every scenario of the run """
    found: int = 0
    """ Scenarios emitted (verified, distinct) """
    resumed: int = 0
    """ Classes blocked up front from an existing library """
    rejected: int = 0
    """ Models the verifier or the monitor rejected (blocked, not emitted); should be 0 """
    complete: bool = False
    """ The solver proved that no further class exists """
    stopped_by: str = ""
    """ ``count``, ``complete``, ``timeout`` or ``interrupted`` """
    seconds: float = 0.0
    """ Wall time so far [s] """
    times: list[float] = field(default_factory=list)
    """ Time since the start at which each scenario was found [s] """


class Enumerator:
    """An all-SMT enumeration of ``spec`` (module doc).

    Args:
        spec: The abstract scenario.
        features: The class-key features; ``spec.features()`` if None.
        config: Seed and per-check timeout.
        slices: A fixed N instead of the first satisfiable N of the spec's range.
        samples_per_slice: Samples per slice of the verifier and the monitor.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        *,
        features: tuple[Feature, ...] | None = None,
        config: SolverConfig | None = None,
        slices: int | None = None,
        samples_per_slice: int = 100,
    ) -> None:
        self.spec = spec
        self.features = features if features is not None else spec.features()
        self.config = config or SolverConfig()
        self.slices = slices
        self.samples = samples_per_slice
        self.stats = EnumerationStats()
        self._enc: ScenarioEncoding | None = None
        self._proj: FeatureEncoding | None = None
        self._solver: z3.Solver | None = None
        self._has_model = False
        """ The solver's last answer was SAT and nothing was added since """

    def _open(self) -> tuple[ScenarioEncoding, FeatureEncoding, z3.Solver]:
        if self._solver is not None:
            assert self._enc is not None and self._proj is not None
            return self._enc, self._proj, self._solver
        last: UnsatisfiableError | None = None
        for n in slice_range(self.spec, self.slices):
            enc = ScenarioEncoding(self.spec, n)
            proj = FeatureEncoding(enc, self.features)
            solver = z3.Solver(ctx=enc.ctx)
            solver.set("random_seed", self.config.seed)
            solver.set("timeout", self.config.timeout_ms)
            solver.add(*enc.assertions())
            solver.add(*proj.definitions)
            # Incremental from the first check on: without a push, z3 may pick its
            # non-incremental solver for the first check and re-solve from scratch later.
            solver.push()
            answer = solver.check()
            if answer == z3.sat:
                self._enc, self._proj, self._solver = enc, proj, solver
                self._has_model = True
                self.stats.n_slices = n
                return enc, proj, solver
            if answer == z3.unknown:
                raise SolverTimeout(
                    f"z3 gave up on {self.spec.name} with N = {n} ({solver.reason_unknown()})",
                    n_slices=n,
                )
            last = UnsatisfiableError(f"{self.spec.name} has no scenario with N = {n}", n_slices=n)
        assert last is not None
        raise UnsatisfiableError(
            f"{self.spec.name} has no scenario with N in {slice_range(self.spec, self.slices)}; "
            "run `tscenv solve` on it for an unsat core",
            n_slices=last.n_slices,
        )

    def block(self, records: Iterable[Mapping[str, Any]]) -> int:
        """Block the classes of existing scenarios (their ``features`` records); return count."""
        _, proj, solver = self._open()
        count = 0
        for features in records:
            solver.add(proj.blocking_from_record(features))
            self._has_model = False
            count += 1
        self.stats.resumed += count
        return count

    def run(
        self,
        n: int,
        *,
        first_index: int = 0,
        on_check: Callable[[EnumerationStats], None] | None = None,
    ) -> Iterator[ConcreteScenario]:
        """Yield up to ``n`` distinct verified scenarios (fewer if the classes run out).

        Args:
            n: How many scenarios to find.
            first_index: Index (and id suffix) of the first scenario.
            on_check: Called after every solver check (for progress bars).

        Raises:
            UnsatisfiableError: The spec has no scenario at all.
            SolverTimeout: The first check timed out (later timeouts end the run instead, with
                ``stats.stopped_by == "timeout"``).
        """
        start = time.perf_counter()
        enc, proj, solver = self._open()
        index = first_index
        emitted = 0
        while emitted < n:
            answer = z3.sat if self._has_model else solver.check()
            self._has_model = False
            self.stats.seconds = time.perf_counter() - start
            if answer == z3.unsat:
                self.stats.complete = True
                self.stats.stopped_by = "complete"
                break
            if answer == z3.unknown:
                self.stats.stopped_by = "timeout"
                break
            model = solver.model()
            key, features = proj.key(model)
            solver.add(proj.blocking(model))
            sc = concrete_from_model(
                enc, model, seed=self.config.seed, index=index, class_key=key, features=features
            )
            if not self._accept(sc):
                self.stats.rejected += 1
                if on_check:
                    on_check(self.stats)
                continue
            index += 1
            emitted += 1
            self.stats.found += 1
            self.stats.seconds = time.perf_counter() - start
            self.stats.times.append(self.stats.seconds)
            if on_check:
                on_check(self.stats)
            yield sc
        else:
            self.stats.stopped_by = "count"
        self.stats.seconds = time.perf_counter() - start

    def _accept(self, sc: ConcreteScenario) -> bool:
        from tscenv.verify.config import VerifyConfig

        config = VerifyConfig(samples_per_slice=self.samples)
        if not verify_scenario(sc, config).ok:
            return False
        return monitor_scenario(self.spec, sc, samples_per_slice=self.samples).ok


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

    Raises:
        FormatError: ``resume`` and the existing library is not valid or was made with other
            features or another N.
    """
    import warnings

    from tscenv.scenario.io import TruncatedLibraryWarning, append_to_library, iter_library

    enumerator = Enumerator(spec, features=features, config=config, slices=slices)
    existing: list[ConcreteScenario] = []
    if resume and path.exists():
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
        enumerator.block(sc.features for sc in existing)
    wanted = max(0, n - len(existing))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, initial=len(existing), unit="scenario", desc=spec.name)

    def tick(stats: EnumerationStats) -> None:
        if bar is not None:
            bar.n = len(existing) + stats.found
            bar.set_postfix(rejected=stats.rejected, refresh=False)
            bar.refresh()

    mode = "a" if resume else "w"
    path.parent.mkdir(parents=True, exist_ok=True)
    first_index = 1 + max((sc.index for sc in existing), default=-1)
    try:
        with open(path, mode, encoding="utf-8") as fh:
            for sc in enumerator.run(wanted, first_index=first_index, on_check=tick):
                append_to_library(fh, sc)
    except KeyboardInterrupt:
        enumerator.stats.stopped_by = "interrupted"
        raise
    finally:
        if bar is not None:
            bar.close()
    return enumerator.stats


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
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(text)
        os.replace(tmp, path)
