"""Falsification: search an abstract scenario's space for concrete scenarios an agent fails.

``tscenv falsify`` plays the agent under test on concrete scenarios the solver makes, and spends
its budget where the agent fails:

- **explore**: the next scenario of an all-SMT enumeration of the whole scenario (steered, so
  consecutive scenarios differ in what they do: ``tscenv.solve.steering``);
- **exploit**: around a failure, a *neighbourhood* of one of two kinds
  (``FalsifyConfig.kinds``):

  - ``box`` (the default): the same scenario with every binned feature of the class key
    (initial speeds, gaps, named quantities) held within one bin of the failure's and the
    traffic's lanes kept, enumerated on the explore enumeration's own solver under an
    assumption that holds the box (``Enumerator.near``). A box that runs out of classes is
    exhausted, and the solver proved it: no other scenario of that box exists (``cells proved
    empty``);
  - ``cell``: the failure's *siblings*, new behaviours in its convex cell (its scenes, scene
    timing and heading labels fixed; speeds, gaps and lanes over time free), enumerated on a
    small solver of their own at a fraction of a full check's cost (``tscenv.solve.cell``),
    then the box for the rest;
  - ``adaptive``: either, by the failure rates of each so far (``Falsifier._next_kind``).

  Every class played so far is blocked in both, and nothing is encoded afresh. An agent that
  fails by its timing fails again on siblings across the cell, one that fails at a speed fails
  again inside the box. A failure's neighbourhood is searched once.

Turns alternate: ``explore_every`` - 1 exploit steps (while failures wait) for every explore
step. Every scenario is verified and monitored by the enumerator before it is played, so a
failure is a real scenario the agent fails, never a solver artefact. An episode fails when the
ego crashes, leaves the road, breaks an ``always`` formula, or does not realise the scenes in
order (``EpisodeOutcome.mode``). Every choice depends only on the seed and on what happened
before, so a run is deterministic up to where its time budget (or ``max_evaluations``) stops it;
both are checked before every episode, a neighbourhood's included. Ctrl-C ends a run early with
what it found (``stopped_by`` is ``interrupted``), also when z3 swallowed the signal and
answered a check with "unknown".
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from tscenv.errors import SolverTimeout, is_interrupt
from tscenv.evaluation.falsify_play import AgentFactory, ScenarioPlayer, players
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.coverage import BinsFeature, Feature, LanesFeature
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Linear

if TYPE_CHECKING:
    from tscenv.solve.enumerate import Enumerator

FailureMode = Literal["collision", "offroad", "always", "scene"]
Neighbourhood = Literal["cell", "box"]
""" How an exploit step looks around a failure (module doc) """
Phase = Literal["explore", "exploit"]
""" How a scenario was chosen: the next of the enumeration, or near a failure (module doc) """
FalsifyStop = Literal["", "budget", "max_evaluations", "complete", "timeout", "interrupted"]
""" Why a falsification run stopped (``""`` while it runs) """


@dataclass(frozen=True, slots=True, kw_only=True)
class FalsifyConfig:
    """The knobs of one falsification run."""

    budget: float = 120.0
    """ Wall time of the search [s] """
    seed: int = 0
    """ Seed of the enumerations and of the episodes """
    max_evaluations: int | None = None
    """ Stop after this many episodes (None: the budget alone) """
    explore_every: int = 3
    """ One explore step in this many, while failures wait for their neighbourhood """
    neighbourhood: int = 4
    """ Scenarios enumerated per neighbourhood """
    kinds: Literal["box", "cell", "adaptive"] = "box"
    """ The neighbourhoods searched (module doc): ``box``, ``cell``, or ``adaptive`` (either,
    by the failure rates so far: ``Falsifier._next_kind``) """
    blends: int = 0
    """ A ``cell`` neighbourhood's blends of the failure and its siblings, after them
    (``tscenv.solve.blend``: convex combinations of the cell's models, with no solver check) """
    traffic: str = "replay"
    """ The environment's traffic: ``replay`` or ``reactive`` """
    workers: int = 1
    """ Processes that play episodes side by side while the solver chooses the next scenarios
    (1: in this process, in turn; the search depends on this number) """

    def __post_init__(self) -> None:
        if not self.budget > 0:
            raise ValueError(f"budget must be positive, got {self.budget!r}")
        if self.explore_every < 1 or self.neighbourhood < 1 or self.workers < 1:
            raise ValueError("explore_every, neighbourhood and workers must be >= 1")
        if self.blends < 0:
            raise ValueError(f"blends must be >= 0, got {self.blends!r}")
        if self.kinds not in KINDS:
            raise ValueError(f"kinds must be one of {', '.join(KINDS)}, got {self.kinds!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class EpisodeOutcome:
    """What happened when the agent played one scenario."""

    scenario: ConcreteScenario
    success: bool
    mode: FailureMode | None
    """ How it failed (None: it did not) """
    detail: str = ""
    """ The violation's message, where the scene tracker gave one """
    time: float = 0.0
    """ Scenario time at the end of the episode [s] """
    phase: Phase = "explore"


@dataclass
class FalsifyReport:
    """What a falsification run found."""

    outcomes: list[EpisodeOutcome] = field(default_factory=list)
    exhausted: list[dict[str, tuple[float, float]]] = field(default_factory=list)
    """ Neighbourhoods the solver proved to hold no further scenario: feature text -> range """
    seconds: float = 0.0
    tries: dict[Neighbourhood, list[int]] = field(
        default_factory=lambda: {"cell": [0, 0], "box": [0, 0]}
    )
    """ Per kind of neighbourhood, [failures, scenarios played] (``Falsifier._next_kind``) """
    stopped_by: FalsifyStop = ""
    """ ``budget``, ``max_evaluations``, ``complete`` (no scenario left to explore),
    ``timeout`` (the explore enumeration's solver gave up) or ``interrupted`` (Ctrl-C) """

    @property
    def failures(self) -> list[EpisodeOutcome]:
        """The failed episodes, in the order they were found."""
        return [o for o in self.outcomes if o.mode is not None]

    def distinct_failures(self, quantities: Mapping[str, Linear] | None = None) -> int:
        """How many different behaviours (``tscenv.scenario.behaviour``) the failures hold."""
        return len({scenario_behaviour(o.scenario, quantities).key for o in self.failures})


def failure_mode(info: Mapping[str, Any]) -> FailureMode | None:
    """The failure mode of an episode's last ``info`` (None: the ego realised the scenario)."""
    if info.get("crashed"):
        return "collision"
    if info.get("offroad"):
        return "offroad"
    if info.get("success"):
        return None
    if str(info.get("violation") or "").startswith("always"):
        return "always"
    return "scene"


def binned(spec: ScenarioSpec, features: Sequence[Feature]) -> list[BinsFeature]:
    """The binned features of a projection (those a neighbourhood constrains)."""
    return [f for f in features if isinstance(f, BinsFeature)]


def neighbourhood(
    spec: ScenarioSpec, sc: ConcreteScenario, features: Sequence[Feature], width: int = 1
) -> tuple[ScenarioSpec, dict[str, tuple[float, float]]]:
    """Return ``spec`` with every binned feature held within ``width`` bins of ``sc``'s.

    Returns:
        The constrained spec, and the box it spans (feature text -> (lo, hi)).
    """
    extra: list[Linear] = []
    box: dict[str, tuple[float, float]] = {}
    for f in binned(spec, features):
        value = sc.features.get(f.text)
        if not isinstance(value, list) or len(value) != 2:
            continue
        lo = f.lo - f.width if value[0] is None else float(value[0]) - width * f.width
        hi = f.hi + f.width if value[1] is None else float(value[1]) + width * f.width
        expr = f.expr
        extra.append(Linear(expr.terms, expr.constant - lo, ">=", f"{f.text} >= {lo:g}"))
        extra.append(Linear(expr.terms, expr.constant - hi, "<=", f"{f.text} <= {hi:g}"))
        box[f.text] = (lo, hi)
    return dataclasses.replace(spec, constraints=spec.constraints + tuple(extra)), box


def _next_explored(
    explore: Enumerator, explored: Iterator[ConcreteScenario]
) -> tuple[ConcreteScenario, Phase] | FalsifyStop:
    """The next explored scenario, or why the explore enumeration has none left.

    Raises:
        KeyboardInterrupt: z3 swallowed a Ctrl-C.
    """
    sc = next(explored, None)
    if sc is not None:
        return sc, "explore"
    if explore.stats.stopped_by == "interrupted":  # z3 swallowed a Ctrl-C
        raise KeyboardInterrupt
    return "complete" if explore.stats.complete else "timeout"


class Falsifier:
    """One falsification run (module doc).

    Args:
        spec: The abstract scenario.
        make_agent: Makes the agent under test for an env (and a seed).
        config: Budget, seed, turns.
        play: Plays one scenario and returns the episode's last ``info``; the default plays
            every scenario in one ``TSC-v0`` environment on the scenario
            (:class:`ScenarioPlayer`).
        env_overrides: ``gym.make`` keywords the agent needs (e.g. the oracle's
            ``ContinuousAction``: the agent registry's ``env_overrides``), for the default
            ``play``.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        make_agent: AgentFactory,
        config: FalsifyConfig | None = None,
        play: Callable[[ConcreteScenario], Mapping[str, Any]] | None = None,
        *,
        env_overrides: Mapping[str, Any] | None = None,
    ) -> None:
        self.spec = spec
        self.config = config or FalsifyConfig()
        self.features = spec.features()
        self.make_agent = make_agent
        self.env_overrides = dict(env_overrides or {})
        self._player: ScenarioPlayer | None = None
        if play is None:
            play = self._player = ScenarioPlayer(
                spec,
                make_agent,
                seed=self.config.seed,
                traffic=self.config.traffic,
                env_overrides=self.env_overrides,
            )
        self.play: Callable[[ConcreteScenario], Mapping[str, Any]] = play
        self.report = FalsifyReport()
        self._traffic_lanes = tuple(
            f.text for f in self.features if isinstance(f, LanesFeature) and f.actor != "ego"
        )
        """ The traffic's lanes-over-time features: a neighbourhood keeps the failure's """
        self._waiting: list[ConcreteScenario] = []
        """ Failures whose neighbourhood is still to search """
        self._step = 0
        """ Steps taken (explore steps and neighbourhoods): whose turn it is """
        self._neighbours: Iterator[ConcreteScenario] | None = None
        """ The neighbourhood being searched (``_search``), if any """
        self._should_stop: Callable[[], bool] | None = None
        """ The ``should_stop`` of the current :meth:`run` """
        self._kind: Neighbourhood = "cell"
        """ The kind of the neighbourhood being searched """
        self._kinds: dict[int, Neighbourhood] = {}
        """ The kind of neighbourhood of each exploit scenario in flight, by index """
        self._searched = 0
        """ Neighbourhoods begun """

    def run(
        self,
        on_outcome: Callable[[EpisodeOutcome], None] | None = None,
        *,
        should_stop: Callable[[], bool] | None = None,
    ) -> FalsifyReport:
        """Search until the budget (or ``max_evaluations``) is spent; return the report.

        Ctrl-C ends the search: the report holds the episodes played so far and ``stopped_by``
        is ``interrupted``.

        Args:
            on_outcome: Called after every episode (for progress output).
            should_stop: Asked before every episode; True ends the search as Ctrl-C does (a
                command's SIGINT handler sets it: a KeyboardInterrupt raised where Python
                ignores it, in a ``__del__``, would be lost).

        Raises:
            UnsatisfiableError: The scenario has no concrete scenario at all.
            SolverTimeout: The explore enumeration's first check timed out.
        """
        start = time.perf_counter()
        self._should_stop = should_stop
        try:
            self.report.stopped_by = self._loop(start, on_outcome)
        except KeyboardInterrupt:
            self.report.stopped_by = "interrupted"
        except SolverTimeout as exc:
            if not is_interrupt(exc.reason):
                raise
            self.report.stopped_by = "interrupted"
        finally:
            self.report.seconds = time.perf_counter() - start
            if self._player is not None:
                self._player.close()
        return self.report

    def _loop(
        self, start: float, on_outcome: Callable[[EpisodeOutcome], None] | None
    ) -> FalsifyStop:
        """Alternate explore and exploit steps (module doc); return why the search stopped.

        With one worker a scenario is chosen, played and recorded before the next is chosen.
        With K > 1 the episodes are played in K forked processes while the solver chooses the
        next scenarios here: up to K + 1 are in flight, and they are recorded in the order
        chosen, so a choice knows the outcomes of every scenario chosen K + 1 or more before it.
        The search depends on the seed and on K; a stopped run records the episodes in flight.
        """
        from tscenv.solve.enumerate import Enumerator
        from tscenv.spec.config import SolverConfig

        cfg = self.config
        explore = Enumerator(
            self.spec,
            features=self.features,
            config=SolverConfig(seed=cfg.seed),
            cells=cfg.kinds != "box",
        )
        explored = explore.run(10**9, verify_workers=0)
        with players(self.play, cfg.workers) as (submit, depth):
            pending: deque[tuple[ConcreteScenario, Phase, Callable[[], Mapping[str, Any]]]]
            pending = deque()
            stop: FalsifyStop = ""
            while True:
                while not stop and len(pending) < depth:
                    stop = self._stop(start, pending=len(pending))
                    if stop:
                        break
                    choice = self._choose(explore, explored)
                    if isinstance(choice, str):
                        stop = choice
                        break
                    sc, phase = choice
                    index = len(self.report.outcomes) + len(pending)
                    if phase == "exploit":
                        self._kinds[index] = self._kind
                    sc = dataclasses.replace(sc, id=f"{self.spec.name}-f{index:07d}", index=index)
                    pending.append((sc, phase, submit(sc)))
                if not pending:
                    return stop
                sc, phase, result = pending.popleft()
                self._record(sc, phase, result(), on_outcome)

    def _choose(
        self, explore: Enumerator, explored: Iterator[ConcreteScenario]
    ) -> tuple[ConcreteScenario, Phase] | FalsifyStop:
        """The next scenario to play and how it was chosen, or why there is none left."""
        while True:
            near = self._next_neighbour()
            if near is not None:
                return near, "exploit"
            exploit = bool(self._waiting) and self._step % self.config.explore_every != 0
            self._step += 1
            if exploit:
                self._kind = self._next_kind()
                self._neighbours = self._search(explore, self._waiting.pop(0), self._kind)
                continue
            return _next_explored(explore, explored)

    def _next_neighbour(self) -> ConcreteScenario | None:
        """The next scenario of the neighbourhood being searched; None once it has run out."""
        if self._neighbours is None:
            return None
        near = next(self._neighbours, None)
        if near is None:
            self._neighbours = None
        return near

    def _stop(self, start: float, pending: int = 0) -> FalsifyStop:
        """Why the search must stop now (``interrupted``, ``budget``, ...), or ``""``.

        ``pending``: scenarios chosen but not played yet (they count towards
        ``max_evaluations``).
        """
        cfg = self.config
        if self._should_stop is not None and self._should_stop():
            return "interrupted"
        if time.perf_counter() - start >= cfg.budget:
            return "budget"
        played = len(self.report.outcomes) + pending
        if cfg.max_evaluations is not None and played >= cfg.max_evaluations:
            return "max_evaluations"
        return ""

    def _next_kind(self) -> Neighbourhood:
        """The kind of the next neighbourhood: the one whose scenarios failed more often.

        Each kind is tried :data:`FIRST_TRIES` times first, in turn, and every
        :data:`OTHER_EVERY`-th neighbourhood is of the other kind, so that both keep being
        measured (failures + 1 over played + 2: a kind never tried counts one half).
        """
        if self.config.kinds != "adaptive":
            return self.config.kinds
        self._searched += 1
        done = self._searched
        cell, box = self.report.tries["cell"], self.report.tries["box"]
        if done <= 2 * FIRST_TRIES:
            return "cell" if done % 2 else "box"
        better: Neighbourhood = (
            "cell" if (cell[0] + 1) * (box[1] + 2) >= (box[0] + 1) * (cell[1] + 2) else "box"
        )
        if done % OTHER_EVERY == 0:
            return "box" if better == "cell" else "cell"
        return better

    def _search(
        self, explore: Enumerator, failure: ConcreteScenario, kind: Neighbourhood
    ) -> Iterator[ConcreteScenario]:
        """The scenarios of a failure's neighbourhood not seen yet (module doc).

        A ``cell`` neighbourhood is the failure's siblings (``Enumerator.siblings_of``: new
        behaviours in its convex cell, with its scene timing and heading labels, on a small
        solver of their own) and, with ``blends``, their blends, then the box for the rest; a
        ``box`` one, the box, searched on the explore enumeration's own solver under a literal
        that holds it (``Enumerator.near``). Every class played so far is blocked on both
        already, and no encoding is made afresh. A box on which z3 gives up is left (neither
        searched nor proved empty).
        """
        wanted = self.config.neighbourhood
        if kind == "cell":
            blends = self.config.blends
            for near in explore.siblings_of(failure, wanted, blends=blends):
                if wanted:
                    wanted -= 1
                yield near
            if not wanted:
                return
        literal = explore.near(failure.features, hold=self._traffic_lanes)
        if literal is None:
            return
        _, box = neighbourhood(self.spec, failure, self.features)
        for _ in range(wanted):
            sc = explore.next_near(literal)
            if sc is None:
                if explore.stats.stopped_by == "interrupted":  # z3 swallowed a Ctrl-C
                    raise KeyboardInterrupt
                if explore.stats.stopped_by != "timeout":
                    self.report.exhausted.append(box)
                explore.stats.stopped_by = ""
                return
            yield sc

    def _record(
        self,
        sc: ConcreteScenario,
        phase: Phase,
        info: Mapping[str, Any],
        on_outcome: Callable[[EpisodeOutcome], None] | None,
    ) -> None:
        """Record the episode of ``sc`` (its last ``info``); queue its neighbourhood if failed."""
        mode = failure_mode(info)
        outcome = EpisodeOutcome(
            scenario=sc,
            success=bool(info.get("success")),
            mode=mode,
            detail=str(info.get("violation") or ""),
            time=float(info.get("time", 0.0)),
            phase=phase,
        )
        self.report.outcomes.append(outcome)
        kind = self._kinds.pop(sc.index, None)
        if kind is not None:
            self.report.tries[kind][0] += mode is not None
            self.report.tries[kind][1] += 1
        if mode is not None:
            self._waiting.append(sc)
        if on_outcome is not None:
            on_outcome(outcome)


KINDS = ("box", "cell", "adaptive")
""" The values of ``FalsifyConfig.kinds`` (``tscenv falsify --neighbourhoods``) """

FIRST_TRIES = 2
""" Neighbourhoods of each kind tried, in turn, before their failure rates choose """
OTHER_EVERY = 4
""" Every this many neighbourhoods, one of the kind that fails less (still measured) """


def feature_of(spec: ScenarioSpec, text: str) -> Feature:
    """Parse one class-key feature of ``spec`` (for reports)."""
    return spec.parse_feature(text)


__all__ = [
    "EpisodeOutcome",
    "FailureMode",
    "Falsifier",
    "FalsifyConfig",
    "FalsifyReport",
    "failure_mode",
    "neighbourhood",
]
