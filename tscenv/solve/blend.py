"""Blends: more classes from a cell's models, as convex combinations of them, without a check.

A cell (``tscenv.solve.cell``) is a conjunction of linear atoms with every Boolean of the
encoding fixed: a convex polytope. The run's model and its siblings are points of it, so every
convex combination of them is one too, and there the scenario holds with the cell's Booleans
(its scenes, scene timing, heading labels and driving directions). Only the feature definitions
are not part of a cell: a blend's class literals are read from them at the blended point (a
literal that a definition implies a condition of is true where its conditions hold) and then
every definition, and the cube's constraint, is checked there. A blend that falls into a
margin band, or whose class or behaviour the run has had, is dropped. Nothing is asked of z3:
a blend costs a few matrix products, where a sibling costs a check and a model.

Exactness: every atom of the definitions is a linear form over the constants it mentions, kept
with exact rational coefficients. Its value at a blend is the blend of its values at the
cell's models (the weights are rationals that sum to 1); floats decide an atom whose value is
further than :data:`TOLERANCE` from 0, exact arithmetic decides the others. The class blocked
is that of the exact blended point; the scenario written holds the nearest floats, as for every
model (the verifier decides the key with half the key margin). Everything depends only on the
models and the seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import z3

from tscenv.solve.cell import (
    _AND,
    _ATOM,
    _CONST,
    _IFF,
    _IMPLIES,
    _ITE,
    _NOT,
    _OR,
    _PB,
    CompiledFormula,
)
from tscenv.solve.extract import ModelValues

DENOMINATOR = 1024
""" The weights of a blend are multiples of 1 / DENOMINATOR that sum to 1 """

TOLERANCE = 1e-6
""" An atom whose float value lies within this of 0 is decided in exact arithmetic [m, m/s] """

TRIES_PER_BLEND = 8
""" Candidates drawn per blend a cell may give (most repeat a class or fall in a band) """

MIN_DRAWS = 256
""" Candidates drawn per cell at least (all are evaluated at once, in a few matrix products) """


class Unsupported(Exception):
    """A term that is not linear over constants (blends are then off for the run)."""


class _Forms:
    """Arithmetic terms as linear forms: {constant's position: coefficient}, constant term."""

    def __init__(self) -> None:
        self.leaves: list[z3.ExprRef] = []
        self.position: dict[int, int] = {}
        self._memo: dict[int, tuple[dict[int, Fraction], Fraction]] = {}

    def leaf(self, term: z3.ExprRef) -> int:
        """The position of a constant (added when first seen)."""
        h = term.get_id()
        at = self.position.get(h)
        if at is None:
            at = self.position[h] = len(self.leaves)
            self.leaves.append(term)
        return at

    def form(self, term: z3.ExprRef) -> tuple[dict[int, Fraction], Fraction]:
        """The linear form of ``term``.

        Raises:
            Unsupported: A product of two non-constant terms, or another operator.
        """
        h = term.get_id()
        hit = self._memo.get(h)
        if hit is None:
            hit = self._memo[h] = self._parse(term)
        return hit

    def _parse(self, term: z3.ExprRef) -> tuple[dict[int, Fraction], Fraction]:
        if z3.is_rational_value(term):
            return {}, Fraction(term.numerator_as_long(), term.denominator_as_long())
        if z3.is_int_value(term):
            return {}, Fraction(term.as_long())
        kind = term.decl().kind()
        if kind == z3.Z3_OP_UNINTERPRETED and term.num_args() == 0:
            return {self.leaf(term): Fraction(1)}, Fraction(0)
        args = [self.form(term.arg(k)) for k in range(term.num_args())]
        if kind == z3.Z3_OP_ADD:
            return _combine(args, [Fraction(1)] * len(args))
        if kind == z3.Z3_OP_SUB:
            return _combine(args, [Fraction(1)] + [Fraction(-1)] * (len(args) - 1))
        if kind == z3.Z3_OP_UMINUS:
            return _combine(args, [Fraction(-1)])
        if kind == z3.Z3_OP_TO_REAL:
            return args[0]
        if kind == z3.Z3_OP_MUL:
            factor, rest = Fraction(1), []
            for coefficients, constant in args:
                if coefficients:
                    rest.append((coefficients, constant))
                else:
                    factor *= constant
            if len(rest) > 1:
                raise Unsupported(f"not linear: {term}")
            return _combine(rest or [({}, Fraction(1))], [factor])
        raise Unsupported(f"operator {term.decl().name()!r} in {term}")


def _combine(
    forms: Sequence[tuple[dict[int, Fraction], Fraction]], scales: Sequence[Fraction]
) -> tuple[dict[int, Fraction], Fraction]:
    out: dict[int, Fraction] = {}
    constant = Fraction(0)
    for (coefficients, c), s in zip(forms, scales, strict=True):
        constant += s * c
        for k, v in coefficients.items():
            out[k] = out.get(k, Fraction(0)) + s * v
    return {k: v for k, v in out.items() if v}, constant


_SIGN = {
    z3.Z3_OP_LE: (-1, False),
    z3.Z3_OP_LT: (-1, True),
    z3.Z3_OP_GE: (1, False),
    z3.Z3_OP_GT: (1, True),
}
""" Per comparison: the sign that makes ``a - b`` the atom's slack, and whether it is strict """


@dataclass
class _Vertex:
    """One model of the open cell: its constants' values and its atoms' slacks."""

    model: ModelValues
    exact: list[Fraction]
    slack: np.ndarray
    exact_slack: dict[int, Fraction]
    """ Atoms' exact slacks, computed when a blend needs one """
    exact_sign: dict[int, int] = field(default_factory=dict)
    """ Their signs (-1, 0, 1), kept as computed """


class PointValues(ModelValues):
    """A blend's values: the blend of its models' values, every Boolean from the cell's model.

    Args:
        cell: The values of the cell's model (its Booleans are every blend's).
        parts: The blended models' values and their integer weights (sum: DENOMINATOR).
    """

    def __init__(self, cell: ModelValues, parts: Sequence[tuple[ModelValues, int]]) -> None:
        super().__init__(cell.model, cell.index)
        self.cell = cell
        self.parts = tuple(parts)

    def rational(self, term: z3.ExprRef) -> tuple[int, int]:
        """The exact value of an arithmetic term at the blend: the blend of its values."""
        # In integers (a Fraction per part normalises at every step: 5 times slower).
        num, den = 0, 1
        for values, w in self.parts:
            n, d = values.rational(term)
            num, den = num * d + w * n * den, den * d
        den *= DENOMINATOR
        common = math.gcd(num, den)
        return num // common, den // common

    def bool_of(self, term: z3.ExprRef) -> bool:
        """The Boolean's value in the cell's model (the cell fixes it)."""
        return self.cell.bool_of(term)


@dataclass(frozen=True)
class _Step:
    """Nodes of one kind whose children are all evaluated before them, evaluated at once."""

    kind: int
    nodes: np.ndarray
    children: np.ndarray
    """ AND, OR: the children concatenated (``starts`` splits them); others: one row per arity """
    starts: np.ndarray


class Blends:
    """The blends of the open cell (module doc).

    Args:
        definitions: The feature definitions.
        literals: The projection's literals, in the order of a truth.
        seed: The run's seed.
        quota: Blends per cell at most.
        extra: Constraints every class of the run meets (a cube's).

    Raises:
        Unsupported: A definition that is not linear, or a formula blends cannot evaluate.
    """

    def __init__(
        self,
        definitions: Sequence[z3.BoolRef],
        literals: Sequence[z3.BoolRef],
        *,
        seed: int,
        quota: int,
        extra: Sequence[z3.BoolRef] = (),
    ) -> None:
        f = self.formula = CompiledFormula([*definitions, *extra])
        if _PB in f.kinds:
            raise Unsupported("a pseudo-Boolean constraint among the definitions")
        self.quota = quota
        self.seed = seed
        forms = _Forms()
        self._rows: list[tuple[dict[int, Fraction], Fraction]] = []
        self._atom_nodes: list[int] = []
        strict: list[bool] = []
        for node, (e, kind) in enumerate(zip(f.exprs, f.kinds, strict=True)):
            if kind != _ATOM:
                continue
            sign_strict = _SIGN.get(e.decl().kind())
            if sign_strict is None or e.num_args() != 2:
                raise Unsupported(f"atom {e}")
            sign, is_strict = sign_strict
            a, b = forms.form(e.arg(0)), forms.form(e.arg(1))
            self._atom_nodes.append(node)
            self._rows.append(_combine([a, b], [Fraction(sign), Fraction(-sign)]))
            strict.append(is_strict)
        self.forms = forms
        self._strict = np.array(strict, dtype=bool)
        self._matrix = np.zeros((len(self._rows), len(forms.leaves)))
        for r, (coefficients, _) in enumerate(self._rows):
            for k, v in coefficients.items():
                self._matrix[r, k] = float(v)
        self._constants = np.array([float(c) for _, c in self._rows])
        defined = _definers(f)
        self._fixed = [n for n, k in enumerate(f.kinds) if k == _CONST and n not in defined]
        """ Boolean nodes the definitions do not fix: the cell's values """
        self._steps = _plan(f, defined)
        self._roots = np.array(f.roots, dtype=np.intp)
        ids = {e.get_id(): n for n, e in enumerate(f.exprs)}
        self._literals = [_literal_node(ids, lit) for lit in literals]
        self._literal_terms = tuple(literals)
        self._vertices: list[_Vertex] = []
        self._cell: ModelValues | None = None
        self._cells = 0
        self._cell_quota = quota
        self._left = 0
        self._queue: list[tuple[list[int], list[int], list[bool]]] | None = None

    # -- cells ---------------------------------------------------------------------------

    def open(self, cell: ModelValues, quota: int | None = None) -> None:
        """Start a cell at a model (its values): blends come after its siblings.

        ``quota``: blends it may give (None: the run's).
        """
        self._cell = cell
        self._vertices = [self._vertex(cell)]
        self._queue = None
        self._cells += 1
        self._cell_quota = self.quota if quota is None else quota

    def close(self) -> None:
        """Forget the open cell (its models give no more blends)."""
        self._cell = None
        self._vertices = []
        self._queue = None

    def add(self, sibling: ModelValues) -> None:
        """Add a sibling of the open cell (its values)."""
        if self._cell is not None and self._queue is None:
            self._vertices.append(self._vertex(sibling))

    def _vertex(self, values: ModelValues) -> _Vertex:
        exact = [values.fraction(leaf) for leaf in self.forms.leaves]
        floats = np.array([float(v) for v in exact])
        return _Vertex(values, exact, self._matrix @ floats + self._constants, {})

    def next(self, is_new: Callable[[list[bool]], bool]) -> tuple[list[bool], PointValues] | None:
        """A blend of the open cell whose class ``is_new`` accepts, or None (the cell is spent).

        Returns the truth of the projection's literals there, and its values. The first call
        after a cell's siblings draws and evaluates all its candidate blends at once.
        """
        cell = self._cell
        if cell is None or len(self._vertices) < 2:
            return None
        if self._queue is None:
            self._queue = self._candidates(cell)
            self._left = self._cell_quota
        while self._left and self._queue:
            chosen, weights, truth = self._queue.pop()
            if not is_new(truth):
                continue
            self._left -= 1
            parts = [(self._vertices[v].model, w) for v, w in zip(chosen, weights, strict=True)]
            return truth, PointValues(cell, parts)
        self.close()
        return None

    # -- candidates ----------------------------------------------------------------------

    def _candidates(self, cell: ModelValues) -> list[tuple[list[int], list[int], list[bool]]]:
        """The cell's valid candidate blends, last to be taken first (the draw's order kept)."""
        rng = np.random.default_rng([self.seed, self._cells])
        m = len(self._vertices)
        count = max(MIN_DRAWS, TRIES_PER_BLEND * self._cell_quota)
        draws = [_draw(rng, m) for _ in range(count)]
        weights = np.zeros((m, len(draws)))
        for c, (chosen, w) in enumerate(draws):
            weights[chosen, c] = np.array(w) / DENOMINATOR
        slack = np.stack([v.slack for v in self._vertices], axis=1) @ weights
        atoms = self._atom_truth(slack, draws)
        values = np.zeros((len(self.formula.exprs), len(draws)), dtype=bool)
        fixed = np.array([cell.bool_of(self.formula.exprs[n]) for n in self._fixed], dtype=bool)
        values[self._fixed] = fixed[:, None]
        values[self._atom_nodes] = atoms
        for step in self._steps:
            values[step.nodes] = _evaluate(step, values)
        valid = np.flatnonzero(values[self._roots].all(axis=0))
        truth = np.empty((len(self._literals), len(valid)), dtype=bool)
        for row, ((node, negated), term) in enumerate(
            zip(self._literals, self._literal_terms, strict=True)
        ):
            truth[row] = values[node, valid] != negated if node >= 0 else cell.bool_of(term)
        # One candidate per class, the first drawn (most draws repeat a class).
        _, first = np.unique(np.packbits(truth, axis=0), axis=1, return_index=True)
        out = [
            (draws[valid[c]][0], draws[valid[c]][1], truth[:, c].tolist())
            for c in sorted(first.tolist(), reverse=True)
        ]
        return out

    def _atom_truth(
        self, slack: np.ndarray, draws: Sequence[tuple[list[int], list[int]]]
    ) -> np.ndarray:
        """Each atom's truth at each candidate: floats where clear, exact arithmetic near 0."""
        truth = np.where(self._strict[:, None], slack > 0, slack >= 0)
        for r, c in zip(*np.nonzero(np.abs(slack) <= TOLERANCE), strict=True):
            chosen, weights = draws[c]
            sign = self._blend_sign(r, chosen, weights)
            truth[r, c] = sign > 0 if self._strict[r] else sign >= 0
        return truth

    def _blend_sign(self, row: int, chosen: Sequence[int], weights: Sequence[int]) -> int:
        """The sign of an atom's exact slack at a blend (weights positive): -1, 0 or 1.

        Where the blended models' slacks agree in sign (the common case near 0: an atom tight
        at every model of the cell) it is theirs; else the weighted sum's, in exact arithmetic.
        """
        signs = [self._exact_sign(row, v) for v in chosen]
        low, high = min(signs), max(signs)
        if low >= 0 or high <= 0:
            return high if low >= 0 else low
        exact = sum(
            (self._exact_slack(row, v) * w for v, w in zip(chosen, weights, strict=True)),
            Fraction(0),
        )
        return (exact > 0) - (exact < 0)

    def _exact_sign(self, row: int, vertex: int) -> int:
        """The sign of an atom's exact slack at one of the cell's models (kept once computed)."""
        signs = self._vertices[vertex].exact_sign
        sign = signs.get(row)
        if sign is None:
            slack = self._exact_slack(row, vertex)
            sign = signs[row] = (slack > 0) - (slack < 0)
        return sign

    def _exact_slack(self, row: int, vertex: int) -> Fraction:
        """An atom's exact slack at one of the cell's models (kept once computed)."""
        x = self._vertices[vertex]
        hit = x.exact_slack.get(row)
        if hit is None:
            coefficients, constant = self._rows[row]
            hit = constant + sum((c * x.exact[k] for k, c in coefficients.items()), Fraction(0))
            x.exact_slack[row] = hit
        return hit


def _draw(rng: np.random.Generator, m: int) -> tuple[list[int], list[int]]:
    """Two or three of a cell's ``m`` models and positive integer weights summing to DENOMINATOR."""
    k = min(m, int(rng.integers(2, 4)))
    chosen = sorted(int(v) for v in rng.choice(m, size=k, replace=False))
    raw = rng.dirichlet(np.ones(k)) * (DENOMINATOR - k)
    weights = [1 + int(w) for w in raw[:-1]]
    weights.append(DENOMINATOR - sum(weights))
    return chosen, weights


def _definers(f: CompiledFormula) -> dict[int, list[int]]:
    """Per Boolean a definition fixes (node): the nodes whose conjunction it is proposed to be.

    ``b == F`` proposes F; ``Implies(b, F)`` proposes the conjunction of every such F. The
    proposal is then checked against every definition, so a wrong one drops a blend, never
    admits one.
    """
    iff: dict[int, list[int]] = {}
    implies: dict[int, list[int]] = {}
    for root in f.roots:
        kind, kids = f.kinds[root], f.children[root]
        if kind not in (_IFF, _IMPLIES) or f.kinds[kids[0]] != _CONST:
            continue
        if f.exprs[kids[0]].decl().kind() != z3.Z3_OP_UNINTERPRETED:
            continue
        (iff if kind == _IFF else implies).setdefault(kids[0], []).append(kids[1])
    return {**implies, **{n: kids[:1] for n, kids in iff.items()}}


def _plan(f: CompiledFormula, defined: dict[int, list[int]]) -> list[_Step]:
    """The evaluation order: steps of nodes of one kind whose children are done before.

    Raises:
        Unsupported: A connective without arguments, or definitions that refer to themselves.
    """
    children = {
        n: (tuple(defined[n]) if n in defined else f.children[n])
        for n, k in enumerate(f.kinds)
        if k not in (_ATOM,) and (k != _CONST or n in defined)
    }
    level: dict[int, int] = {n: 0 for n, k in enumerate(f.kinds) if n not in children}
    pending = dict(children)
    while pending:
        ready = {n: kids for n, kids in pending.items() if all(k in level for k in kids)}
        if not ready:
            raise Unsupported("definitions that refer to themselves")
        for n, kids in ready.items():
            if not kids:
                raise Unsupported(f"a connective without arguments: {f.exprs[n]}")
            level[n] = 1 + max(level[k] for k in kids)
            del pending[n]
    steps: list[_Step] = []
    for lv in sorted({level[n] for n in children}):
        groups: dict[int, list[int]] = {}
        for n in children:
            if level[n] == lv:
                kind = _AND if n in defined else f.kinds[n]
                groups.setdefault(kind, []).append(n)
        for kind, nodes in sorted(groups.items()):
            members = [children[n] for n in nodes]
            if kind in (_AND, _OR):
                flat = np.array([k for ks in members for k in ks], dtype=np.intp)
                sizes = np.array([len(ks) for ks in members[:-1]], dtype=np.intp)
                starts = np.concatenate([np.zeros(1, dtype=np.intp), np.cumsum(sizes)])
            else:
                flat, starts = np.array(members, dtype=np.intp).T, np.zeros(0, dtype=np.intp)
            steps.append(_Step(kind, np.array(nodes, dtype=np.intp), flat, starts))
    return steps


def _evaluate(step: _Step, values: np.ndarray) -> np.ndarray:
    """The values of a step's nodes at every candidate."""
    kind, kids = step.kind, step.children
    out: np.ndarray
    if kind in (_AND, _OR):
        reduce = np.logical_and if kind == _AND else np.logical_or
        out = reduce.reduceat(values[kids], step.starts, axis=0)
    elif kind == _NOT:
        out = ~values[kids[0]]
    elif kind == _IMPLIES:
        out = ~values[kids[0]] | values[kids[1]]
    elif kind == _ITE:
        out = np.where(values[kids[0]], values[kids[1]], values[kids[2]])
    else:
        assert kind == _IFF, kind
        out = np.equal(values[kids[0]], values[kids[1]])
    return out


def _literal_node(ids: dict[int, int], lit: z3.BoolRef) -> tuple[int, bool]:
    """A literal's node in the formula and whether it is negated ((-1, False): not there)."""
    n = ids.get(lit.get_id())
    if n is not None:
        return n, False
    if z3.is_not(lit):
        n = ids.get(lit.arg(0).get_id())
        if n is not None:
            return n, True
    return -1, False


__all__ = ["Blends", "PointValues", "Unsupported"]
