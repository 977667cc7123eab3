"""Run z3 on an encoding: one check, a fixed seed and timeout, unsat cores by constraint group."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import z3

from tscenv.encoding.problem import Encoding
from tscenv.errors import SolverTimeout, UnsatisfiableError, is_interrupt
from tscenv.spec.config import SolverConfig


@dataclass(frozen=True, slots=True)
class CheckResult:
    """A satisfying model and how long the check took."""

    model: z3.ModelRef
    """ The model (valid only while its encoding's context lives) """
    seconds: float
    """ Wall-clock time of the check (and of the refining one) [s] """
    refined: bool = True
    """ The model satisfies the ``refine`` constraints of :func:`check` too (True without) """


@dataclass(frozen=True, slots=True)
class Core:
    """A minimised unsat core, or why there is none."""

    names: tuple[str, ...]
    """ The constraint groups of the core, sorted (empty when ``reason`` is set) """
    reason: str = ""
    """ Why no core was found: z3's ``reason_unknown()`` of the minimisation ("" if found) """

    @property
    def interrupted(self) -> bool:
        """The minimisation was stopped by Ctrl-C (not out of time)."""
        return is_interrupt(self.reason)

    def describe(self) -> str:
        """The core as a message reads it, or what became of its minimisation."""
        if self.names:
            return ", ".join(self.names)
        if self.interrupted:
            return "not known (the core minimisation was interrupted)"
        if self.reason:
            return f"not known (the core minimisation gave up: {self.reason})"
        return "not computed"


def give_up_reason(solver: z3.Solver, seconds: float, config: SolverConfig) -> str:
    """Why ``solver`` answered unknown after a check of ``seconds``: z3's reason, disambiguated.

    An incremental z3 solver says ``canceled`` both when its timeout fires and when Ctrl-C
    stops it, and z3 swallows the SIGINT. A check that ran for (nearly) its whole timeout timed
    out, so it reads ``timeout``; a shorter canceled check was interrupted.
    """
    reason = solver.reason_unknown() or "unknown"
    if reason.strip().lower() == "canceled" and seconds >= 0.95 * config.timeout:
        return "timeout"
    return reason


def z3_version() -> str:
    """The version of the z3 library in use (e.g. for a library's manifest)."""
    return str(z3.get_version_string())


def make_solver(encoding: Encoding, config: SolverConfig) -> z3.Solver:
    """Return a solver over ``encoding.ctx`` with the seed and timeout of ``config``."""
    solver = z3.Solver(ctx=encoding.ctx)
    solver.set("random_seed", config.seed)
    solver.set("timeout", config.timeout_ms)
    return solver


QUICK_CHECK_RLIMIT = 100_000
""" Work budget of a quick check [z3 resource units, ``rlimit``]: about 5 times what a check of
an overtaking enumeration (N = 20) takes after its first few (median 21 000), a few tenths of
a second at most """

_PROPAGATION = "smt.arith.propagation_mode"
""" z3's bound propagation in the arithmetic theory: 0 none, 1 (z3's default) on every row """


class QuickChecker:
    """The checks of an all-SMT run: quick ones, falling back to full ones when they run long.

    After each small change (one blocking clause) the simplex finds a feasible point fast, and
    deriving implied bounds on every pivoted row costs several times what it saves (overtaking,
    N = 20: a check takes about a third of the time, building the model less). A hard check
    (the crossing scenarios have checks of seconds) needs bound propagation, though. So every
    check runs first without it and with the work budget :data:`QUICK_CHECK_RLIMIT`; one that
    exhausts the budget is run again with z3's default propagation and no budget. Both are
    complete, so the answers are those of plain checks. The budget counts z3's deterministic
    resource units, not time: the same seed gives the same sequence of models.

    Args:
        solver: The solver (its first check, before this, runs with z3's defaults).
        budget: Work budget of a quick check [z3 resource units]; :data:`QUICK_CHECK_RLIMIT`
            if None.
    """

    def __init__(self, solver: z3.Solver, budget: int | None = None) -> None:
        self.solver = solver
        self.budget = QUICK_CHECK_RLIMIT if budget is None else budget
        self.fallbacks = 0
        """ Checks that exhausted the budget and were run again in full """
        self._quick(True)

    def _quick(self, on: bool) -> None:
        self.solver.set(_PROPAGATION, 0 if on else 1)
        self.solver.set("rlimit", self.budget if on else 0)  # 0: no limit

    def check(self, *assumptions: z3.BoolRef) -> z3.CheckSatResult:
        """Check the assertions under ``assumptions`` (unknown: a timeout, or incompleteness)."""
        before = rlimit_count(self.solver)
        answer = self.solver.check(*assumptions)
        if answer != z3.unknown or rlimit_count(self.solver) - before < self.budget:
            return answer
        self.fallbacks += 1
        self._quick(False)
        try:
            return self.solver.check(*assumptions)
        finally:
            self._quick(True)


def rlimit_count(solver: z3.Solver) -> int:
    """z3's resource units spent so far in ``solver``'s context.

    A budget (``rlimit``) counts from a check's start: compare the counts before and after it.
    """
    try:
        return int(solver.statistics().get_key_value("rlimit count"))
    except z3.Z3Exception:  # no such statistic: every unknown is a timeout
        return 0


def ran_out(solver: z3.Solver, answer: z3.CheckSatResult, before: int, budget: int) -> bool:
    """Whether ``answer`` is an unknown that came from a work budget (``rlimit``) of ``budget``.

    ``before`` is :func:`rlimit_count` before the check; 0 is no budget, so never ran out.
    """
    return answer == z3.unknown and budget > 0 and rlimit_count(solver) - before >= budget


class OverBudget(SolverTimeout):
    """A check of :func:`check` spent its work budget (``rlimit``) without an answer."""


def check(
    encoding: Encoding,
    config: SolverConfig,
    *,
    core: bool = True,
    refine: Callable[[], Sequence[z3.BoolRef]] | None = None,
    budget: int = 0,
) -> CheckResult:
    """Check ``encoding`` and return a model.

    With ``refine``, a SAT answer is followed by a second check, on the same solver, with the
    constraints ``refine()`` returns added (labels that only name the model, such as the
    canonical ones of ``ScenarioEncoding.add_canonical``): its model if that is SAT, else the
    first model with ``refined`` false. An UNSAT answer and its core are the encoding's own,
    with nothing of ``refine`` in them (an encoding with bystanders is checked with
    :func:`placed_first`). ``budget`` is the work budget of each check before the refining
    one [z3 resource units] (0: none).

    Raises:
        UnsatisfiableError: The constraints are contradictory; the message names the groups of a
            minimised unsat core when ``core`` is true (or says why none is known).
        OverBudget: A check spent ``budget`` without an answer.
        SolverTimeout: z3 answered unknown (timeout, incompleteness or Ctrl-C: ``reason``);
            never read as unsat. Also when the core minimisation was interrupted.
    """
    solver = make_solver(encoding, config)
    if budget:
        solver.set("rlimit", budget)
    before = rlimit_count(solver)
    start = time.perf_counter()
    answer = _first_answer(solver, encoding, incremental=refine is not None)
    seconds = time.perf_counter() - start
    if ran_out(solver, answer, before, budget):
        raise OverBudget(
            f"z3 spent its work budget of {budget} units without an answer",
            n_slices=encoding.n_slices,
            reason="budget",
        )
    if budget:
        solver.set("rlimit", 0)  # the refining check runs without one
    if answer == z3.sat:
        return _model_result(solver, refine, seconds, start)
    if answer == z3.unknown:
        reason = give_up_reason(solver, seconds, config)
        raise SolverTimeout(
            f"z3 gave up after {seconds:.1f} s ({reason}); this is not a proof "
            "of infeasibility: raise --timeout or simplify the scenario",
            n_slices=encoding.n_slices,
            reason=reason,
        )
    raise _infeasible(encoding, config, core)


def _first_answer(solver: z3.Solver, encoding: Encoding, *, incremental: bool) -> z3.CheckSatResult:
    """The first check of :func:`check`: bystanders placed last, or everything at once."""
    if encoding.bystanders:
        return placed_first(solver, encoding)
    solver.add(*encoding.assertions())
    if incremental:
        solver.push()  # incremental from the first check on: the refining check reuses it
    return solver.check()


def _model_result(
    solver: z3.Solver,
    refine: Callable[[], Sequence[z3.BoolRef]] | None,
    seconds: float,
    start: float,
) -> CheckResult:
    """The SAT answer's model, refined by a second check with ``refine()`` where it can be."""
    model = solver.model()
    if refine is None:
        return CheckResult(model=model, seconds=seconds)
    solver.add(*refine())
    refined = solver.check() == z3.sat
    return CheckResult(
        model=solver.model() if refined else model,
        seconds=time.perf_counter() - start,
        refined=refined,
    )


def _infeasible(
    encoding: Encoding, config: SolverConfig, core: bool
) -> SolverTimeout | UnsatisfiableError:
    """The error of an UNSAT answer, naming a minimised core (a timeout if that was interrupted)."""
    found = unsat_core(encoding, config) if core else Core(())
    if found.interrupted:
        return SolverTimeout(
            f"no concrete scenario exists with {encoding.n_slices} slices (proved); the core "
            "minimisation was interrupted",
            n_slices=encoding.n_slices,
            reason=found.reason,
        )
    return UnsatisfiableError(
        f"no concrete scenario exists with {encoding.n_slices} slices; conflicting: "
        f"{found.describe()}",
        core=found.names,
        n_slices=encoding.n_slices,
    )


def placed_first(solver: z3.Solver, encoding: Encoding) -> z3.CheckSatResult:
    """Check all of ``encoding`` on ``solver``, its bystanders placed last.

    Actors that nothing but the no-collision constraints ties to the others
    (``Encoding.bystanders``) make a first check slow: an overtaking with two such cars takes
    about a minute at N = 20 and does not finish in minutes at N = 40. So the others'
    constraints are checked first; if SAT, the rest is added and checked with every real of
    that model held (one assumption literal): 1-8 s for that overtaking at N = 20 and N = 40.
    Its SAT answer is the whole encoding's; otherwise the whole is checked as usual. An UNSAT
    first part is a proof for the whole (it is a subset).
    """
    first, rest = encoding.without(encoding.bystanders)
    solver.add(*first)
    answer = solver.check()
    if answer != z3.sat:  # UNSAT: a proof; unknown: the whole would not do better
        return answer
    model = solver.model()
    real = z3.RealSort(encoding.ctx)
    held = [d() == model[d] for d in model.decls() if d.arity() == 0 and d.range() == real]
    placed = z3.Bool("placed.first", encoding.ctx)
    solver.add(*rest, z3.Implies(placed, z3.And(held)))
    if solver.check(placed) == z3.sat:
        return z3.sat
    return solver.check()


def unsat_core(encoding: Encoding, config: SolverConfig) -> Core:
    """Return a minimised set of constraint groups that is unsatisfiable.

    The minimisation has the timeout of ``config``; when it times out or is interrupted the
    core is empty and ``reason`` says why.
    """
    solver = make_solver(encoding, config)
    solver.set("core.minimize", True)
    trackers = {}
    for name, constraints in encoding.groups.items():
        if not constraints:  # an empty group cannot conflict (and z3.And([]) has no context)
            continue
        tracker = z3.Bool(f"group:{name}", encoding.ctx)
        trackers[str(tracker)] = name
        solver.add(z3.Implies(tracker, z3.And(constraints)))
    start = time.perf_counter()
    answer = solver.check(*[z3.Bool(t, encoding.ctx) for t in trackers])
    if answer == z3.unknown:
        return Core((), reason=give_up_reason(solver, time.perf_counter() - start, config))
    if answer == z3.sat:  # not unsatisfiable after all: a bug of the caller
        return Core((), reason="the groups are satisfiable together")
    return Core(tuple(sorted(trackers[str(t)] for t in solver.unsat_core())))
