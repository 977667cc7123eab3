"""Siblings: more classes from one model's convex cell, at a fraction of a full check's cost.

A model of the enumeration fixes every Boolean of the scenario's encoding (scene of each slice,
heading labels, reverse flags, the auxiliary Booleans) and, in every disjunction, a disjunct it
satisfies. What remains is a conjunction of linear atoms: the model's *cell*, a convex polytope
inside the feasible region (:meth:`CompiledFormula.cell`, which ``recenter.convex_cell`` uses
too). Every point of the cell satisfies the scenario and its canonical labels, so the scenes,
their timing and the heading labels stay the model's; the coverage features that are
functions of the trajectory alone (binned speeds and gaps, lanes over time) may take other
values there.

:class:`Siblings` enumerates those other classes on a solver of its own, beside the run's: the
feature definitions and the blocking clauses of every class found, and per cell a scope with the
cell's atoms and fixed Booleans. A cell is a conjunction, with almost no Boolean search, and each
check starts from the last one's basis, so a sibling costs a small fraction of a steered check
of the whole encoding (``docs/encoding.md``, siblings). Each check asks for a behaviour no model
of the run has had (``tscenv.solve.steering``), under a work budget; the first check that finds
none, or runs past its budget, closes the cell. Everything depends only on the models and the
seed.

:class:`CompiledFormula` walks the scenario's assertions once per run, so that the cell of each
model is read without re-inspecting z3 terms (walking them for each model took about 0.4 s a
model on the overtaking, nearly all in z3's Python predicates).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import z3

from tscenv.encoding.expr import all_of
from tscenv.encoding.features import FeatureEncoding
from tscenv.errors import is_interrupt
from tscenv.solve.extract import ModelValues, TermIndex
from tscenv.solve.solver import ran_out, rlimit_count
from tscenv.solve.steering import Steering

_CONST, _NOT, _AND, _OR, _IMPLIES, _ITE, _IFF, _PB, _ATOM = range(9)
""" Node kinds of a compiled formula: a Boolean constant or variable, the connectives, a
pseudo-Boolean constraint, a linear atom """

FIRST_BUDGET = 10_000_000
""" Work budget of a cell's first check [z3 resource units]: it moves from the last cell's basis
to this one (about 0.1 s on the overtaking), as far as a steered check of the run """
CELL_GROUPS = ("bins", "lanes")
""" The steering groups (``tscenv.solve.steering``) whose features a cell leaves free: its
siblings ask in turn for a new value of each, as the run's models ask of every group """

SIBLING_BUDGET = 300_000
""" Work budget of a cell's later checks: about ten times a median one """


class CompiledFormula:
    """The Boolean structure of a list of assertions, walked once (module doc).

    Args:
        assertions: The formulas (the scenario with its canonical labels).
    """

    def __init__(self, assertions: Sequence[z3.BoolRef]) -> None:
        self.exprs: list[z3.BoolRef] = []
        self.kinds: list[int] = []
        self.children: list[tuple[int, ...]] = []
        self._negated: dict[int, z3.BoolRef] = {}
        index: dict[int, int] = {}
        self.roots = [self._compile(a, index) for a in assertions]
        self.variables: list[z3.BoolRef] = [
            e
            for e, k in zip(self.exprs, self.kinds, strict=True)
            if k == _CONST and e.decl().kind() == z3.Z3_OP_UNINTERPRETED
        ]
        """ The Boolean variables the assertions mention: what a cell fixes """

    def _compile(self, root: z3.BoolRef, index: dict[int, int]) -> int:
        """Add ``root`` and its sub-formulas (iteratively, children first); return its node."""
        stack: list[tuple[z3.BoolRef, bool]] = [(root, False)]
        while stack:
            e, expanded = stack.pop()
            h = e.get_id()
            if h in index:
                continue
            kind = _kind(e)
            args = [e.arg(k) for k in range(e.num_args())] if kind in _COMPOUND else []
            if not expanded and any(a.get_id() not in index for a in args):
                stack.append((e, True))
                stack += [(a, False) for a in reversed(args)]
                continue
            index[h] = len(self.exprs)
            self.exprs.append(e)
            self.kinds.append(kind)
            self.children.append(tuple(index[a.get_id()] for a in args))
        return index[root.get_id()]

    def cell(self, model: z3.ModelRef, boolean: Callable[[z3.BoolRef], bool]) -> list[z3.BoolRef]:
        """The linear atoms of ``model``'s cell (module doc), the assertions' order kept.

        In a true ``Or`` the first child the model satisfies, in a true ``Implies`` its
        premise's value, in an ``If`` its condition's. They hold at ``model`` and, with the
        Booleans fixed, imply the assertions. ``boolean``
        gives a Boolean variable's value in the model (``ModelValues.bool_of``).
        """
        truth = _Truth(self, model, boolean)
        out: list[z3.BoolRef] = []
        stack = [(r, True) for r in self.roots]
        while stack:
            node, positive = stack.pop()
            kind = self.kinds[node]
            if kind == _ATOM:
                out.append(self.exprs[node] if positive else self._negation(node))
            elif kind not in (_CONST, _PB):
                stack += self._reasons(node, kind, positive, truth)
        return out

    def _reasons(
        self, node: int, kind: int, positive: bool, truth: _Truth
    ) -> list[tuple[int, bool]]:
        """What makes ``node`` take the value ``positive`` (``recenter._reasons``)."""
        kids = self.children[node]
        if kind == _NOT:
            return [(kids[0], not positive)]
        if kind in (_AND, _OR):
            if (kind == _AND) == positive:
                return [(c, positive) for c in kids]
            return [(next(c for c in kids if truth(c) == positive), positive)]
        if kind == _IMPLIES:
            a, b = kids
            if not positive:
                return [(a, True), (b, False)]
            return [(a, True), (b, True)] if truth(a) else [(a, False)]
        if kind == _ITE:
            c, then, other = kids
            value = truth(c)
            return [(c, value), (then if value else other, positive)]
        a, b = kids  # _IFF
        va = truth(a)
        return [(a, va), (b, va if positive else not va)]

    def _negation(self, node: int) -> z3.BoolRef:
        hit = self._negated.get(node)
        if hit is None:
            hit = self._negated[node] = z3.Not(self.exprs[node])
        return hit


_COMPOUND = (_NOT, _AND, _OR, _IMPLIES, _ITE, _IFF, _PB)
""" Kinds whose arguments are compiled: a pseudo-Boolean's too, so that its Booleans are fixed """


def _kind(e: z3.BoolRef) -> int:
    """The node kind of a Boolean term."""
    if z3.is_const(e):
        return _CONST
    k = e.decl().kind()
    simple = {
        z3.Z3_OP_NOT: _NOT,
        z3.Z3_OP_AND: _AND,
        z3.Z3_OP_OR: _OR,
        z3.Z3_OP_IMPLIES: _IMPLIES,
        z3.Z3_OP_PB_EQ: _PB,
        z3.Z3_OP_PB_LE: _PB,
        z3.Z3_OP_PB_GE: _PB,
    }
    if k in simple:
        return simple[k]
    bool_args = e.num_args() > 0 and e.arg(0).sort() == z3.BoolSort(e.ctx)
    if k == z3.Z3_OP_ITE and e.sort() == z3.BoolSort(e.ctx):
        return _ITE
    if k == z3.Z3_OP_EQ and bool_args:
        return _IFF
    return _ATOM


class _Truth:
    """The value of compiled nodes in one model, each computed once, when first asked for."""

    def __init__(
        self, formula: CompiledFormula, model: z3.ModelRef, boolean: Callable[[z3.BoolRef], bool]
    ) -> None:
        self.f = formula
        self.model = model
        self.boolean = boolean
        self.memo: dict[int, bool] = {}

    def __call__(self, node: int) -> bool:
        hit = self.memo.get(node)
        if hit is None:
            hit = self.memo[node] = self._value(node)
        return hit

    def _value(self, node: int) -> bool:
        f = self.f
        kind, kids, e = f.kinds[node], f.children[node], f.exprs[node]
        if kind == _CONST:
            return self.boolean(e)
        if kind == _NOT:
            return not self(kids[0])
        if kind == _AND:
            return all(self(c) for c in kids)
        if kind == _OR:
            return any(self(c) for c in kids)
        if kind == _IMPLIES:
            return not self(kids[0]) or self(kids[1])
        if kind == _ITE:
            return self(kids[1]) if self(kids[0]) else self(kids[2])
        if kind == _IFF:
            return self(kids[0]) == self(kids[1])
        return bool(z3.is_true(self.model.eval(e, model_completion=True)))


class Siblings:
    """An enumeration's cells, enumerated on one solver of their own (module doc).

    The solver holds what every cell shares: the feature definitions, the constraint every
    class of the run meets beyond the scenario (a cube's), the blocking clause of every class
    found and, under the activation literal :attr:`novel`, "the behaviour differs" from every
    behaviour found. A cell is a scope on it (push, the cell's atoms and fixed Booleans, pop),
    so each cell's first check starts from the last one's basis.

    Args:
        assertions: The scenario with its canonical labels (not the feature definitions).
        proj: The run's projection.
        steering: The run's steering (its behaviour group says what a new behaviour is).
        index: The run's resolved terms.
        seed: The run's z3 seed.
        quota: Siblings per model at most.
        extra: Constraints every class of the run meets beyond the scenario (a cube's).
    """

    def __init__(
        self,
        assertions: Sequence[z3.BoolRef],
        proj: FeatureEncoding,
        steering: Steering,
        index: TermIndex,
        *,
        seed: int,
        quota: int,
        extra: Sequence[z3.BoolRef] = (),
    ) -> None:
        self.assertions = assertions
        self.proj = proj
        self.steering = steering
        self.index = index
        self.quota = quota
        self.solver = z3.Solver(ctx=proj.ctx)
        self.solver.set("random_seed", seed)
        self.solver.add(*proj.definitions, *extra)
        self.novel = z3.Bool("cell.novel", proj.ctx)
        """ Assumed by every check: the behaviour is new """
        self._groups = [
            (z3.Bool(f"cell.novel.{g.name}", proj.ctx), g.features)
            for g in steering.groups
            if g.name in CELL_GROUPS
        ]
        """ Per group a cell can move in, its activation literal and its features """
        self._alive: list[bool] = []
        """ Per group, whether the open cell may still have a new value of it """
        self._formula: CompiledFormula | None = None
        self._open = False
        """ Whether a cell is open (a scope pushed) """
        self._left = self._quota = 0
        """ Siblings the open cell may still give, and could at its opening """
        self._scoped: list[z3.BoolRef] = []
        """ Clauses added while a cell is open: added again once it is closed """
        self.over_budget = 0
        """ Checks that ran past :data:`SIBLING_BUDGET` (each closes its cell) """

    def _check(self, budget: int, *assumptions: z3.BoolRef) -> z3.CheckSatResult:
        """One check under ``assumptions`` within ``budget`` (counted when it runs past it).

        Raises:
            KeyboardInterrupt: z3 answered "canceled" short of the budget: a Ctrl-C it
                swallowed (this solver has no timeout), which the run must still see.
        """
        s = self.solver
        before = rlimit_count(s)
        s.set("rlimit", budget)
        try:
            answer = s.check(*assumptions)
        finally:
            s.set("rlimit", 0)
        if ran_out(s, answer, before, budget):
            self.over_budget += 1
        elif answer == z3.unknown and is_interrupt(s.reason_unknown()):
            raise KeyboardInterrupt
        return answer

    def found(self, truth: Sequence[bool], blocking: z3.BoolRef) -> None:
        """Record a class of the run (its literals' ``truth`` and blocking clause)."""
        clauses = [blocking]
        behaviour = self.steering.behaviour
        if behaviour is not None:
            differs = self.proj.blocking(truth, only=behaviour.features)
            clauses.append(z3.Implies(self.novel, differs))
        for literal, features in self._groups:
            clauses.append(z3.Implies(literal, self.proj.blocking(truth, only=features)))
        self.solver.add(*clauses)
        if self._open:
            self._scoped += clauses

    def open(
        self, model: z3.ModelRef, quota: int | None = None, within: z3.BoolRef | None = None
    ) -> None:
        """Make ``model``'s cell the current one (closing the last one).

        ``quota``: siblings it may give (None: the run's); ``within``: a constraint its
        siblings meet as well.
        """
        self.close()
        if self._formula is None:
            self._formula = CompiledFormula(self.assertions)
        values = ModelValues(model, self.index)
        atoms = self._formula.cell(model, values.bool_of)
        fixed = [v if values.bool_of(v) else z3.Not(v) for v in self._formula.variables]
        self.solver.push()
        self.solver.add(all_of([*atoms, *fixed]))  # one term: z3's Python add casts each
        if within is not None:
            self.solver.add(within)
        self._open = True
        self._quota = self._left = self.quota if quota is None else quota
        self._alive = [True] * len(self._groups)

    def close(self) -> None:
        """Close the current cell, if one is open."""
        if not self._open:
            return
        self.solver.pop()
        self.solver.add(*self._scoped)
        self._scoped = []
        self._open = False

    def next(self) -> z3.ModelRef | None:
        """A model of a new class and behaviour in the current cell, or None (it is closed).

        The cell stays open until the call after its last sibling, so that the classes found
        meanwhile are recorded in its scope as well.
        """
        if not self._open:
            return None
        if not self._left:
            self.close()
            return None
        budget = FIRST_BUDGET if self._left == self._quota else SIBLING_BUDGET
        answer = self._search(budget)
        if answer != z3.sat:
            self.close()
            return None
        self._left -= 1
        return self.solver.model()

    def _search(self, budget: int) -> z3.CheckSatResult:
        """A new behaviour: new in the group whose turn it is, if it can be."""
        answer = z3.unknown
        if self._groups:
            turn = (self._quota - self._left) % len(self._groups)
            if self._alive[turn]:
                answer = self._check(budget, self.novel, self._groups[turn][0])
                self._alive[turn] = answer == z3.sat
        if answer != z3.sat:
            answer = self._check(budget, self.novel)
        return answer


__all__ = ["FIRST_BUDGET", "SIBLING_BUDGET", "CompiledFormula", "Siblings"]
