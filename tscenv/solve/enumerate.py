"""All-SMT enumeration: many concrete scenarios of one abstract scenario, pairwise distinct.

Distinctness is by class key, the joint value of the coverage features
(``tscenv.spec.coverage``). One incremental z3 solver holds the scenario at a fixed N (the first
N of the slice range that is satisfiable); after each model the solver gets a blocking clause
over the projection, so the next model has another class key. An UNSAT answer proves that every
class has been found. A fresh z3 context per run and a fixed ``random_seed`` make a run
deterministic: the same spec, seed and features give the same sequence of scenarios.

Every scenario is checked by the independent verifier and the scene monitor before it is
emitted; one that fails (which would be a soundness bug) is blocked and counted, never emitted.
Writing the scenarios into a library file (``tscenv sample``) is ``tscenv.solve.library``'s.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any, Literal

import z3

from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.errors import SolverTimeout, SpecError, UnsatisfiableError, is_interrupt
from tscenv.parallel import process_pool
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.blend import Blends, PointValues, Unsupported
from tscenv.solve.cell import CELL_GROUPS, Siblings
from tscenv.solve.cube import Cube, cube_constraint, cube_split
from tscenv.solve.extract import ModelValues, TermIndex
from tscenv.solve.scenario import concrete_from_model, slice_range
from tscenv.solve.solver import (
    QuickChecker,
    give_up_reason,
    make_solver,
    ran_out,
    rlimit_count,
)
from tscenv.solve.steering import CHECK_BUDGET, Group, Steering
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import accepts

KEPT_CELLS = 64
""" Models an enumerator made with ``cells`` keeps for :meth:`Enumerator.siblings_of` """

StoppedBy = Literal["", "count", "complete", "timeout", "interrupted"]
""" Why an enumeration stopped (``""`` while it runs) """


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
    not_recentred: int = 0
    """ Models ``recenter`` could not move (emitted as found) """
    complete: bool = False
    """ The solver found no further class (the classes of ``rejected`` models are blocked too,
    so this proves completeness only when ``rejected`` is 0: see :attr:`proved_complete`) """
    over_budget: int = 0
    """ Checks that exceeded their work budget (``tscenv.solve.steering``) """
    siblings: int = 0
    """ Scenarios found in an earlier model's cell (``SolverConfig.siblings``) """
    blends: int = 0
    """ Scenarios blended from a cell's models (``SolverConfig.blends``) """
    held: int = 0
    """ Models held back because their behaviour repeated one found (emitted, if the run
    gets that far, once no new behaviour is left: ``Enumerator._next``) """
    stopped_by: StoppedBy = ""
    """ ``count``, ``complete``, ``timeout`` or ``interrupted`` (``""``: still running) """
    seconds: float = 0.0
    """ Wall time so far [s] """
    times: list[float] = field(default_factory=list)
    """ Time since the start at which each scenario was found [s] """
    cube_seconds: list[float] = field(default_factory=list)
    """ A parallel run's work on each cube [s] (``tscenv.solve.workers``; empty otherwise) """
    cube_first_seconds: list[float] = field(default_factory=list)
    """ A parallel run's time to each cube's first model, its first check included [s] """

    @property
    def proved_complete(self) -> bool:
        """Every class has been emitted: the solver proved none is left and none was dropped.

        A dropped model's class is blocked with it; another trajectory of that class may
        exist, so a run that dropped models has not established completeness.
        """
        return self.complete and self.rejected == 0


class Enumerator:
    """An all-SMT enumeration of ``spec`` (module doc).

    Args:
        spec: The abstract scenario.
        features: The class-key features; ``spec.features()`` if None.
        config: Seed and per-check timeout.
        slices: A fixed N instead of the first satisfiable N of the spec's range.
        samples_per_slice: Samples per slice of the verifier and the monitor.
        recenter: Move each model into the interior of its class before it is emitted
            (``tscenv.solve.recenter``; a few LPs per model, several times slower; not with
            siblings).
        cube: Enumerate only this cube of the class space (``tscenv.solve.cube``; None: all).
        cells: Keep the cells of the last :data:`KEPT_CELLS` scenarios, for :meth:`siblings_of`
            (without recentring). With ``config.siblings`` > 0 every model's cell also gives
            siblings right after it.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        *,
        features: tuple[Feature, ...] | None = None,
        config: SolverConfig | None = None,
        slices: int | None = None,
        samples_per_slice: int = 100,
        recenter: bool = False,
        cube: Cube | None = None,
        cells: bool = False,
    ) -> None:
        self.spec = spec
        self.cells = cells
        self.recenter = recenter
        if recenter and config is not None and config.siblings:
            raise SpecError(
                "siblings and blends come from each model's cell as the solver gives it, and "
                "--recenter moves every model into its class's interior: give one or the other"
            )
        self.cube = cube
        self.features = features if features is not None else spec.features()
        self.config = config or SolverConfig()
        self.slices = slices
        self.samples = samples_per_slice
        self.stats = EnumerationStats()
        self._enc: ScenarioEncoding | None = None
        self._proj: FeatureEncoding | None = None
        self._solver: z3.Solver | None = None
        self._checker: QuickChecker | None = None
        self._has_model = False
        """ The solver's last answer was SAT and nothing was added since """
        self._assertions: list[z3.BoolRef] | None = None
        self._directions: list[z3.ArithRef] = []
        """ Recentring: the binned features' expressions, made with ``_assertions`` """
        self._index = TermIndex()
        """ The constants of the projection and the trajectories, resolved once per run """
        self._steering: Steering | None = None
        """ Which class to look for next (made with the projection) """
        self._last: list[bool] | None = None
        """ The truth of the last model's projection literals """
        self._over_budget = False
        """ Whether the last check's unknown answer came from its work budget """
        self._check_seconds = 0.0
        """ How long the last check took [s] """
        self._ended = False
        """ The last check ended the search (UNSAT or a timeout): the held models come out """
        self._held: deque[ConcreteScenario] = deque()
        """ Models held back because their behaviour repeats one found (:meth:`_next`) """
        self._cube_clause: z3.BoolRef | None = None
        self._siblings: Siblings | None = None
        """ The cells of the models (``config.siblings`` > 0 or ``cells``, without recentring) """
        self._models: OrderedDict[str, z3.ModelRef] = OrderedDict()
        """ With ``cells``: the last models, by class key (:meth:`siblings_of`) """
        self._blends: Blends | None = None
        """ The blends of each cell (``config.blends`` > 0, with siblings) """
        self._classes: set[bytes] = set()
        """ With blends: digests of the classes blocked so far (a blend must be new) """

    def open(self) -> int:
        """Make the first check, if not made yet; return the run's N.

        Raises:
            UnsatisfiableError: No N of the range has a scenario (in the cube, if one is set).
            SolverTimeout: The first check timed out.
        """
        self._open()
        return self.stats.n_slices

    def _open(self) -> tuple[ScenarioEncoding, FeatureEncoding, z3.Solver]:
        if self._solver is not None:
            assert self._enc is not None and self._proj is not None
            return self._enc, self._proj, self._solver
        # The first check at each N runs with z3's defaults, in steps (``_first_check``); with
        # ``config.quick_checks`` the enumeration's checks after it are quick ones
        # (``QuickChecker``).
        last: UnsatisfiableError | None = None
        for n in slice_range(self.spec, self.slices):
            enc, proj, solver, answer, start = self._first_check(n)
            if answer == z3.sat:
                self._enc, self._proj, self._solver = enc, proj, solver
                self._steering = Steering(proj)
                if (self.config.siblings or self.cells) and not self.recenter:
                    self._siblings = Siblings(
                        enc.assertions(),
                        proj,
                        self._steering,
                        self._index,
                        seed=self.config.seed,
                        quota=self.config.siblings,
                        extra=() if self._cube_clause is None else (self._cube_clause,),
                    )
                blends = bool(self.config.siblings and self.config.blends) or self.cells
                if self._siblings is not None and blends:
                    self._blends = _blends(proj, self.config, self._cube_clause)
                if self.config.quick_checks:
                    self._checker = QuickChecker(solver)
                self._has_model = True
                self.stats.n_slices = n
                return enc, proj, solver
            if answer == z3.unknown:
                reason = give_up_reason(solver, time.perf_counter() - start, self.config)
                raise SolverTimeout(
                    f"z3 gave up on {self.spec.name} with N = {n} ({reason})",
                    n_slices=n,
                    reason=reason,
                )
            last = UnsatisfiableError(f"{self.spec.name} has no scenario with N = {n}", n_slices=n)
        assert last is not None
        raise UnsatisfiableError(
            f"{self.spec.name} has no scenario with N in {slice_range(self.spec, self.slices)}; "
            "run `tscenv solve` on it for an unsat core",
            n_slices=last.n_slices,
        )

    def _first_check(
        self, n: int
    ) -> tuple[ScenarioEncoding, FeatureEncoding, z3.Solver, z3.CheckSatResult, float]:
        """The first check at ``n`` slices: as ``solve`` makes it, then the labels, in steps.

        The scenario's constraints alone first (the canonical labels exclude no trajectory, so
        an UNSAT here is the scenario's), then the canonical labels and split, then the feature
        definitions (and then a cube's constraint), each check starting from the last one's
        state. In one check, the labels and definitions can make it far slower: the bundled
        left turn took 13.5 M resource units (25 s on the 2-core machine) against 3.3 M (5 s)
        in steps; the others take 1.5 to 3.9 s in steps, against 1.8 to 2.2 s in one check.
        Returns the encoding, its feature encoding, the solver, the last answer and when that
        check started.
        """
        self._cube_clause = None
        enc = ScenarioEncoding(self.spec, n, canonical=False)
        solver = make_solver(enc, self.config)
        solver.add(*enc.assertions())
        solver.push()
        start = time.perf_counter()
        answer = solver.check()
        if answer == z3.sat:
            solver.add(*enc.add_canonical())
            start = time.perf_counter()
            answer = solver.check()
        proj = FeatureEncoding(enc, self.features)
        if answer == z3.sat:
            solver.add(*proj.definitions)
            start = time.perf_counter()
            answer = solver.check()
        if answer == z3.sat and self.cube is not None:
            split = cube_split(self.features, self.cube.count)
            literals = [
                ef.positions[0].literals if ef.feature.kind == "bins" else ()
                for ef in proj.features
            ]
            self._cube_clause = cube_constraint(literals, split, self.cube)
            solver.add(self._cube_clause)
            start = time.perf_counter()
            answer = solver.check()
        return enc, proj, solver, answer, start

    def block(self, records: Iterable[Mapping[str, Any]]) -> int:
        """Block the classes of existing scenarios (their ``features`` records); return count."""
        _, proj, solver = self._open()
        assert self._steering is not None
        count = 0
        for features in records:
            truth = proj.truth_from_record(features)
            self._block_class(proj, solver, truth, steered=None)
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
        verify_workers: int = 1,
    ) -> Iterator[ConcreteScenario]:
        """Yield up to ``n`` distinct verified scenarios (fewer if the classes run out).

        Args:
            n: How many scenarios to find.
            first_index: Index (and id suffix) of the first scenario.
            on_check: Called after every solver check (for progress bars).
            verify_workers: Processes that run the verifier and the scene monitor while the
                solver looks for the next model (0: check in this process, in turn). Results
                are taken in model order, so the output does not depend on this number.

        Raises:
            UnsatisfiableError: The spec has no scenario at all.
            SolverTimeout: The first check timed out (later timeouts end the run instead, with
                ``stats.stopped_by == "timeout"``).
        """
        start = time.perf_counter()
        enc, proj, solver = self._open()
        pipeline = _Verification(self.spec, self.samples, verify_workers)
        finished = False
        try:
            while self.stats.found < n:
                pipeline.fill(lambda: self._next(enc, proj, solver, start), n - self.stats.found)
                taken = pipeline.take()
                if taken is None:
                    break
                sc, ok = taken
                if not ok:
                    self.stats.rejected += 1
                    if on_check:
                        on_check(self.stats)
                    continue
                yield self._emitted(sc, first_index, start, on_check)
            if self.stats.found >= n and not self.stats.stopped_by:
                self.stats.stopped_by = "count"
            finished = True
        finally:
            pipeline.close(finished)
        self.stats.seconds = time.perf_counter() - start

    def _emitted(
        self,
        sc: ConcreteScenario,
        first_index: int,
        start: float,
        on_check: Callable[[EnumerationStats], None] | None,
    ) -> ConcreteScenario:
        """Count an accepted scenario as found and give it its index and id."""
        index = first_index + self.stats.found
        self.stats.found += 1
        self.stats.seconds = time.perf_counter() - start
        self.stats.times.append(self.stats.seconds)
        if on_check:
            on_check(self.stats)
        return dataclasses.replace(sc, id=f"{self.spec.name}-{index:07d}", index=index)

    def near(
        self, record: Mapping[str, Any], width: int = 1, hold: Collection[str] = ()
    ) -> z3.BoolRef | None:
        """A literal that, assumed, holds every binned feature within ``width`` bins of a class.

        ``record`` is the class's ``features`` (a scenario's): the neighbourhood of that
        scenario, searched with :meth:`next_near` on this enumerator's own solver, with every
        class found so far blocked. The features named in ``hold`` (their texts) keep the
        record's values exactly. None if the key has no binned feature the record gives.
        """
        _, proj, solver = self._open()
        box = self.near_constraint(record, width, hold)
        if box is None:
            return None
        literal = z3.FreshBool("near", proj.ctx)
        solver.add(z3.Implies(literal, box))
        self._has_model = False
        return literal

    def near_constraint(
        self, record: Mapping[str, Any], width: int = 1, hold: Collection[str] = ()
    ) -> z3.BoolRef | None:
        """The constraint :meth:`near` holds under its literal (None: no binned feature)."""
        _, proj, _ = self._open()
        binned = [i for i, ef in enumerate(proj.features) if ef.feature.kind == "bins"]
        parts = []
        for i, k in zip(binned, proj.bins_from_record(record, binned), strict=True):
            if k is None:
                continue
            literals = proj.features[i].positions[0].literals
            lo, hi = max(0, k - width), min(len(literals) - 1, k + width)
            parts.append(z3.Or(list(literals[lo : hi + 1])))
        if not parts:
            return None
        held = [i for i, ef in enumerate(proj.features) if ef.feature.text in hold]
        if held:
            parts.append(proj.same_as(proj.truth_from_record(record), held))
        return z3.And(parts)

    def next_near(self, literal: z3.BoolRef) -> ConcreteScenario | None:
        """The next verified scenario of a new class under ``literal`` (:meth:`near`), or None.

        A new behaviour is asked for first, within the steered checks' work budget, then any new
        class. None means the solver proved that no class outside those found is left under
        ``literal`` (or gave up: ``stats.stopped_by`` then says ``timeout`` or ``interrupted``);
        the enumeration as a whole goes on (``stats.complete`` is not set).
        """
        enc, proj, solver = self._open()
        assert self._steering is not None
        while True:
            self._has_model = False
            answer = z3.unknown
            if self._steering.assumptions():
                answer = self._check(
                    solver, literal, *self._steering.assumptions(), budget=CHECK_BUDGET
                )
            if answer != z3.sat:
                answer = self._check(solver, literal)
            if answer == z3.unsat:
                return None
            if answer == z3.unknown:
                reason = give_up_reason(solver, self._check_seconds, self.config)
                self.stats.stopped_by = "interrupted" if is_interrupt(reason) else "timeout"
                return None
            accepted = self._accepted(self._model_scenario(enc, proj, solver, steered=None))
            if accepted is not None:
                return accepted

    def siblings_of(
        self, sc: ConcreteScenario, n: int, within: z3.BoolRef | None = None, blends: int = 0
    ) -> Iterator[ConcreteScenario]:
        """Up to ``n`` verified scenarios of new classes in ``sc``'s cell (``tscenv.solve.cell``).

        ``sc`` is one of the last :data:`KEPT_CELLS` scenarios of this enumerator (made with
        ``cells``); nothing comes for another. Its siblings keep its scenes, scene timing and
        heading labels and move otherwise (speeds, gaps, lanes over time); each is a new
        behaviour. Fewer than ``n`` come when the cell has no further new behaviour within
        the checks' work budget. ``within`` (from :meth:`near_constraint`) holds them inside
        a box as well. Then, without ``within``, up to ``blends`` blends of ``sc`` and its
        siblings (``tscenv.solve.blend``), verified as well.
        """
        model = self._models.get(sc.class_key)
        if model is None or self._siblings is None:
            return
        enc, proj, solver = self._open()
        # No try/finally: a generator left unfinished is closed by the garbage collector, maybe
        # after z3's context, and a z3 call then crashes. Its cell stays open, unused, until
        # the next one opens (the run draws from it only with ``config.siblings``).
        self._siblings.open(model, quota=n, within=within)
        if self._blends is not None:
            if blends and within is None:
                self._blends.open(ModelValues(model, self._index), quota=blends)
            else:
                self._blends.close()  # its models are another cell's
        while (found := self._siblings.next()) is not None:
            sibling = self._model_scenario(enc, proj, solver, steered=None, model=found)
            self.stats.siblings += 1
            if (accepted := self._accepted(sibling)) is not None:
                yield accepted
        while self._blends is not None and blends:
            blend = self._blends.next(self._new_class)
            if blend is None:
                break
            accepted = self._accepted(self._blend_scenario(enc, proj, solver, *blend))
            if accepted is not None:
                yield accepted

    def _accepted(self, sc: ConcreteScenario) -> ConcreteScenario | None:
        """``sc`` verified and monitored, with its index and id (None: rejected, counted)."""
        if not _accept(self.spec, sc, self.samples):
            self.stats.rejected += 1
            return None
        index = self.stats.found
        self.stats.found += 1
        return dataclasses.replace(sc, id=f"{self.spec.name}-{index:07d}", index=index)

    def _next(
        self,
        enc: ScenarioEncoding,
        proj: FeatureEncoding,
        solver: z3.Solver,
        start: float,
    ) -> ConcreteScenario | None:
        """Return the next model's scenario (its class blocked), or None when none is left.

        A model whose behaviour repeats one found, while the solver has not proved that no new
        behaviour is left (the fallbacks of :meth:`_steered_check` can give one), is held back
        in :attr:`_held`; the held models come out, in the order found, once every behaviour
        has been found or the run ends otherwise (not on an interrupt): a library shows every
        new motion before any repeat, and every class is still emitted.
        """
        steering = self._steering
        assert steering is not None
        while True:
            if self._held and (self._ended or not steering.new_behaviour_left):
                return self._held.popleft()
            if self._ended:
                self._ended = False  # a later call checks again (as it always did)
                return None
            sibling = None
            if self._siblings is not None and self.config.siblings:
                sibling = self._siblings.next()
            if sibling is not None:
                self.stats.siblings += 1
                sc = self._model_scenario(enc, proj, solver, steered=None, model=sibling)
                if not self._held_back(sc):
                    return sc
                continue
            blend = None
            if self._blends is not None and self.config.blends:
                blend = self._blends.next(self._new_class)
            if blend is not None:
                return self._blend_scenario(enc, proj, solver, *blend)
            answer, steered = self._answer(proj, solver)
            self.stats.seconds = time.perf_counter() - start
            if answer != z3.sat:
                if not self._search_ended(solver, answer):
                    return None
                continue
            sc = self._model_scenario(enc, proj, solver, steered=steered)
            if not self._held_back(sc):
                return sc

    def _answer(
        self, proj: FeatureEncoding, solver: z3.Solver
    ) -> tuple[z3.CheckSatResult, Group | None]:
        """The answer for the next model: the last check's SAT if nothing was added since."""
        if self._has_model:
            self._has_model = False
            return z3.sat, None
        return self._steered_check(proj, solver)

    def _held_back(self, sc: ConcreteScenario) -> bool:
        """Hold ``sc`` back if its behaviour repeats one found while new ones may be left."""
        steering = self._steering
        assert steering is not None
        if steering.new_behaviour_left and not steering.last_was_new:
            self._held.append(sc)
            self.stats.held += 1
            return True
        return False

    def _search_ended(self, solver: z3.Solver, answer: z3.CheckSatResult) -> bool:
        """Record why the search ended (UNSAT: complete; unknown: a timeout or an interrupt).

        Returns False on an interrupt: nothing more comes out, the held models neither. z3 also
        answers unknown to a Ctrl-C it swallowed (``give_up_reason``).
        """
        if answer == z3.unsat:
            self.stats.complete = True
            self.stats.stopped_by = "complete"
        else:
            reason = give_up_reason(solver, self._check_seconds, self.config)
            if is_interrupt(reason):
                self.stats.stopped_by = "interrupted"
                return False
            self.stats.stopped_by = "timeout"
        self._ended = True
        return True

    def _model_scenario(
        self,
        enc: ScenarioEncoding,
        proj: FeatureEncoding,
        solver: z3.Solver,
        *,
        steered: Group | None,
        model: z3.ModelRef | None = None,
    ) -> ConcreteScenario:
        """The scenario of the solver's model, its class blocked (and recentred if asked).

        ``model`` is a sibling's, from its cell's solver (None: the solver's model, whose
        cell then becomes the current one).
        """
        sibling = model is not None
        if model is None:
            model = solver.model()
        values = ModelValues(model, self._index)
        truth = values.bools_of(proj.literals)
        key, features = proj.key(truth)
        self._block_class(proj, solver, truth, steered=steered)
        self._last = truth
        if self._siblings is not None and not sibling and self.config.siblings:
            self._siblings.open(model)
        if self._blends is not None:
            if sibling:
                self._blends.add(values)
            elif self.config.blends:
                self._blends.open(values)
        if self.cells:
            self._keep(key, model)
        if self.recenter:
            model = self._recentred(enc, proj, model)
            values = ModelValues(model, self._index)
        return concrete_from_model(
            enc, model, seed=self.config.seed, class_key=key, features=features, values=values
        )

    def _blend_scenario(
        self,
        enc: ScenarioEncoding,
        proj: FeatureEncoding,
        solver: z3.Solver,
        truth: list[bool],
        values: PointValues,
    ) -> ConcreteScenario:
        """The scenario of a blend (``tscenv.solve.blend``), its class blocked (and counted).

        With ``cells``, its cell is that of the model it was blended from (its siblings are
        that cell's).
        """
        self.stats.blends += 1
        key, features = proj.key(truth)
        self._block_class(proj, solver, truth, steered=None)
        self._last = truth
        if self.cells:
            self._keep(key, values.model)
        return concrete_from_model(
            enc,
            values.model,
            seed=self.config.seed,
            class_key=key,
            features=features,
            values=values,
        )

    def _keep(self, key: str, model: z3.ModelRef) -> None:
        """Keep the model of a class's cell (``cells``: the last :data:`KEPT_CELLS`)."""
        self._models[key] = model
        while len(self._models) > KEPT_CELLS:
            self._models.popitem(last=False)

    def _new_class(self, truth: list[bool]) -> bool:
        """Whether a class and its behaviour are new to the run (a blend's test)."""
        assert self._steering is not None
        return _digest(truth) not in self._classes and self._steering.is_new(truth)

    def _block_class(
        self,
        proj: FeatureEncoding,
        solver: z3.Solver,
        truth: list[bool],
        *,
        steered: Group | None,
    ) -> None:
        """Block a class (its literals' ``truth``) in the solver, the steering and the cells."""
        assert self._steering is not None
        if self._blends is not None:
            self._classes.add(_digest(truth))
        blocking = proj.blocking(truth)
        solver.add(blocking, *self._steering.found(truth, steered=steered))
        if self._siblings is not None:
            self._siblings.found(truth, blocking)

    def _steered_check(
        self, proj: FeatureEncoding, solver: z3.Solver
    ) -> tuple[z3.CheckSatResult, Group | None]:
        """Look for the next class as ``tscenv.solve.steering`` says.

        Returns the answer and the group the model is new in (None: not steered). UNSAT is
        returned only for a check without assumptions: no class is left at all.
        """
        steering = self._steering
        assert steering is not None
        decided = self._novel_in_a_group(solver, steering)
        if decided is not None:
            return decided
        answer = self._novel_behaviour(solver, steering)
        if answer is not None:
            return answer, None
        answer = self._check(solver, budget=CHECK_BUDGET)
        if answer != z3.unknown or not self._over_budget:
            return answer, None
        answer = self._small_move(solver, steering)
        if answer is not None:
            return answer, None
        return self._check(solver), None

    def _novel_in_a_group(
        self, solver: z3.Solver, steering: Steering
    ) -> tuple[z3.CheckSatResult, Group | None] | None:
        """Ask the live groups in turn for novelty; None when the fallbacks are to go on.

        A group whose check is UNSAT is proved spent (no remaining class is new in it, and in
        the behaviour while that is asked for; clauses only accumulate, so it stays proved)
        and the next group is asked; a check past its budget ends the round.
        """
        groups = steering.next_groups()
        if self._siblings is not None and self.config.siblings:
            # Siblings move the bins and the lanes: the run's own models look first for what a
            # cell keeps (scene timings, directions), while such novelty is left. On the left
            # turn, 1.4-1.5 times the scenarios per second at K = 4 and 9 (tscenv.solve.cell).
            kept = [g for g in groups if g.name not in CELL_GROUPS]
            groups = kept or groups
        for group in groups:
            answer = self._check(solver, *steering.assumptions(group), budget=CHECK_BUDGET)
            if answer == z3.sat:
                return answer, group
            if answer == z3.unsat:
                group.alive = False
                continue
            if not self._over_budget:
                return answer, None  # the timeout, or an interrupt
            return None
        return None

    def _novel_behaviour(self, solver: z3.Solver, steering: Steering) -> z3.CheckSatResult | None:
        """Ask for a new behaviour alone; None when the fallbacks are to go on."""
        behaviour = steering.behaviour
        if behaviour is None or not behaviour.alive:
            return None
        answer = self._check(solver, behaviour.literal, budget=CHECK_BUDGET)
        if self._decisive(answer):
            return answer
        if answer == z3.unsat:
            behaviour.alive = False  # proved: every remaining class moves as one found
        return None

    def _small_move(self, solver: z3.Solver, steering: Steering) -> z3.CheckSatResult | None:
        """Ask for a class that keeps every group but one as the last model had it, in turn."""
        if self._last is None:
            return None
        for group in steering.groups:
            literal, clauses = steering.keep_all_but(self._last, group)
            solver.add(*clauses)
            answer = self._check(solver, literal, budget=CHECK_BUDGET)
            if self._decisive(answer):
                return answer
        return None

    def _decisive(self, answer: z3.CheckSatResult) -> bool:
        """A model, or an unknown answer that did not come from the work budget (timeout)."""
        return answer == z3.sat or (answer == z3.unknown and not self._over_budget)

    def _check(
        self, solver: z3.Solver, *assumptions: z3.BoolRef, budget: int = 0
    ) -> z3.CheckSatResult:
        """One check under ``assumptions`` with a work budget (0: none; unknown past it).

        Sets ``_over_budget`` to whether an unknown answer came from the budget (counted in
        ``stats.over_budget``) rather than from the timeout or an interrupt.
        """
        self._over_budget = False
        start = time.perf_counter()
        if self._checker is not None:  # it budgets its own checks
            try:
                return self._checker.check(*assumptions)
            finally:
                self._check_seconds = time.perf_counter() - start
        before = rlimit_count(solver)
        solver.set("rlimit", budget)
        try:
            answer = solver.check(*assumptions)
        finally:
            self._check_seconds = time.perf_counter() - start
            if budget:
                solver.set("rlimit", 0)
        if ran_out(solver, answer, before, budget):
            self._over_budget = True
            self.stats.over_budget += 1
        return answer

    def _recentred(
        self, enc: ScenarioEncoding, proj: FeatureEncoding, model: z3.ModelRef
    ) -> z3.ModelRef:
        """Return ``model`` moved into its class's interior, or ``model`` if that fails."""
        from tscenv.solve.recenter import recenter

        if self._assertions is None:
            self._assertions = [*enc.assertions(), *proj.definitions]
            self._directions = [
                enc.point_value(f.feature.expr)
                for f in proj.features
                if f.feature.kind == "bins" and f.feature.expr is not None
            ]
        booleans = [
            d() for d in model.decls() if d.arity() == 0 and d.range() == z3.BoolSort(enc.ctx)
        ]
        seed = self.config.seed * 1_000_003 + len(self.stats.times) + self.stats.rejected
        moved = recenter(self._assertions, booleans, model, seed=seed, directions=self._directions)
        if moved is None:
            self.stats.not_recentred += 1
            return model
        return moved


class _Verification:
    """The verifier and the scene monitor on the models of a run, in model order.

    With workers, the next models are looked for while the oldest is checked in another process
    (up to two models a worker in flight); without, each model is checked in turn, here.
    """

    def __init__(self, spec: ScenarioSpec, samples: int, workers: int) -> None:
        self.spec = spec
        self.samples = samples
        self.pool = process_pool(workers)
        self.depth = 2 * workers if self.pool is not None else 1
        self.pending: deque[tuple[ConcreteScenario, Future[bool] | None]] = deque()
        self.exhausted = False
        """ The model source has run out (``next_model`` gave None) """

    def fill(self, next_model: Callable[[], ConcreteScenario | None], room: int) -> None:
        """Take models from ``next_model`` while fewer than ``room`` and the depth are in flight.

        Stops early once the oldest model's check is done (or runs here): its result is due.
        """
        while not self.exhausted and len(self.pending) < min(room, self.depth):
            sc = next_model()
            if sc is None:
                self.exhausted = True
                return
            job = self.pool.submit(_accept, self.spec, sc, self.samples) if self.pool else None
            self.pending.append((sc, job))
            head = self.pending[0][1]
            if head is None or head.done():
                return

    def take(self) -> tuple[ConcreteScenario, bool] | None:
        """The oldest model in flight and whether it passed both checks (None: none left)."""
        if not self.pending:
            return None
        sc, job = self.pending.popleft()
        ok = job.result() if job is not None else _accept(self.spec, sc, self.samples)
        return sc, ok

    def close(self, finished: bool) -> None:
        """Cancel the checks in flight and end the pool (waiting for it after a normal end).

        A pool left running at interpreter exit may have its wake-up pipe closed under it
        ("Exception ignored ... Bad file descriptor"); an interrupt or an error does not wait.
        """
        for _, job in self.pending:
            if job is not None:
                job.cancel()
        if self.pool is not None:
            self.pool.shutdown(wait=finished, cancel_futures=True)


def _digest(truth: list[bool]) -> bytes:
    """16 bytes that tell a class (its literals' truth) from another."""
    return hashlib.blake2b(bytes(truth), digest_size=16).digest()


def _blends(
    proj: FeatureEncoding,
    config: SolverConfig,
    cube_clause: z3.BoolRef | None,
) -> Blends | None:
    """The run's blends, or None when a definition is not linear (none are made then)."""
    try:
        return Blends(
            proj.definitions,
            proj.literals,
            seed=config.seed,
            quota=config.blends,
            extra=() if cube_clause is None else (cube_clause,),
        )
    except Unsupported:
        return None


def _accept(spec: ScenarioSpec, sc: ConcreteScenario, samples: int) -> bool:
    """The verifier and the scene monitor both pass ``sc`` (runs in a worker process)."""
    return accepts(spec, sc, samples_per_slice=samples)
