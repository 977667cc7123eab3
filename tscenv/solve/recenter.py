"""Re-centring: move a model from the boundary into the interior of its class.

Models of an SMT solver are vertices of the feasible region, so raw samples are all boundary
cases (bodies touching, accelerations at their limits). Given a model, :func:`convex_cell`
fixes every Boolean to its value and, in every disjunction, the disjunct the model satisfies:
the result is a conjunction of linear atoms, a convex polytope that contains the model and lies
inside both the feasible region and the model's class. :func:`recenter` averages the model with
a few vertices of that polytope's closure (maximising linear objectives: random ones, and each
binned feature's expression up and down), which is a point of the polytope by convexity (the
model's own weight keeps strict inequalities strict), and returns the model at that point.
Exact rational arithmetic keeps it exactly inside; the caller re-verifies the result anyway.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from fractions import Fraction

import z3

from tscenv.solve.cell import CompiledFormula
from tscenv.solve.extract import ModelValues


def _true(model: z3.ModelRef, e: z3.ExprRef) -> bool:
    return bool(z3.is_true(model.eval(e, model_completion=True)))


def convex_cell(assertions: Iterable[z3.BoolRef], model: z3.ModelRef) -> list[z3.BoolRef]:
    """Return linear atoms that hold at ``model`` and imply ``assertions`` (Booleans fixed).

    The conjunction of the atoms is a convex polytope (module doc): in every true ``Or`` the
    first child the model satisfies, in a true ``Implies`` its premise's value, in an ``If`` its
    condition's (``tscenv.solve.cell.CompiledFormula``, which siblings compile once per run).
    """
    return CompiledFormula(list(assertions)).cell(model, ModelValues(model).bool_of)


def closure(atom: z3.BoolRef) -> z3.BoolRef:
    """Return ``atom`` with a strict inequality made non-strict (any other atom unchanged).

    A strict bound (a bin's ``e < hi``, or ``Not(e >= hi)``) has no optimum, only a supremum,
    so the LPs run on the cell's closure. A convex combination that gives the model itself a
    positive weight still satisfies every strict inequality the model satisfies.
    """
    negated = z3.is_not(atom)
    inner = atom.arg(0) if negated else atom
    if inner.num_args() != 2 or not z3.is_arith(inner.arg(0)):
        return atom
    a, b = inner.arg(0), inner.arg(1)
    if negated:
        if z3.is_ge(inner):
            return a <= b
        if z3.is_le(inner):
            return a >= b
        return atom
    if z3.is_lt(inner):
        return a <= b
    if z3.is_gt(inner):
        return a >= b
    return atom


def _variables(atoms: Sequence[z3.BoolRef]) -> list[z3.ArithRef]:
    seen: dict[int, z3.ArithRef] = {}
    stack: list[z3.ExprRef] = list(atoms)
    visited: set[int] = set()
    while stack:
        e = stack.pop()
        h = e.get_id()
        if h in visited:
            continue
        visited.add(h)
        if z3.is_const(e) and z3.is_arith(e) and not z3.is_rational_value(e):
            seen[h] = e
        else:
            stack += [e.arg(k) for k in range(e.num_args())]
    return sorted(seen.values(), key=str)


def recenter(
    assertions: Sequence[z3.BoolRef],
    booleans: Sequence[z3.BoolRef],
    model: z3.ModelRef,
    *,
    vertices: int = 4,
    seed: int = 0,
    timeout_ms: int = 10_000,
    directions: Sequence[z3.ArithRef] = (),
) -> z3.ModelRef | None:
    """Return a model of ``assertions`` in the interior of ``model``'s cell, or None.

    Args:
        assertions: The constraints the model satisfies.
        booleans: Every Boolean variable to keep at its value (the class literals among them).
        model: The model to move.
        vertices: Vertices to average with the model, of random objectives.
        seed: Seed of the random objectives.
        timeout_ms: Budget per LP.
        directions: Expressions to centre along: the vertices that maximise and minimise each
            are averaged too. A binned coverage feature's expression belongs here: random
            objectives alone often leave a model on its bin's edge (a gap of exactly 15 in the
            bin [15, 30)), since they rarely weigh that one direction.
    """
    cell = convex_cell(assertions, model)
    fixed = [b if _true(model, b) else z3.Not(b) for b in booleans]
    xs = _variables(cell)
    if not xs:
        return None
    closed = [closure(a) for a in cell]
    points = [[_value(model, x) for x in xs]]
    for objective in _objectives(xs, directions, vertices, seed):
        vertex = _vertex([*closed, *fixed], objective, xs, timeout_ms)
        if vertex is not None:
            points.append(vertex)
    if len(points) == 1:
        return None
    return _at_centre([*assertions, *fixed], xs, points, timeout_ms)


def _at_centre(
    constraints: Sequence[z3.BoolRef],
    xs: Sequence[z3.ArithRef],
    points: Sequence[Sequence[Fraction]],
    timeout_ms: int,
) -> z3.ModelRef | None:
    """A model of ``constraints`` with ``xs`` at the average of ``points``, or None."""
    ctx = xs[0].ctx
    k = len(points)
    centre = [sum((p[i] for p in points), Fraction(0)) / k for i in range(len(xs))]
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", timeout_ms)
    solver.add(*constraints)
    solver.add(
        *[x == z3.Q(c.numerator, c.denominator, ctx) for x, c in zip(xs, centre, strict=True)]
    )
    if solver.check() != z3.sat:
        return None
    return solver.model()


def _objectives(
    xs: Sequence[z3.ArithRef], directions: Sequence[z3.ArithRef], vertices: int, seed: int
) -> list[z3.ArithRef]:
    """Each direction maximised and minimised, then ``vertices`` random integer objectives."""
    rng = random.Random(seed)
    objectives: list[z3.ArithRef] = []
    for d in directions:
        objectives += [d, -d]
    for _ in range(vertices):
        objectives.append(z3.Sum([rng.choice((-1, 1)) * rng.randint(1, 9) * x for x in xs]))
    return objectives


def _vertex(
    constraints: Sequence[z3.BoolRef],
    objective: z3.ArithRef,
    xs: Sequence[z3.ArithRef],
    timeout_ms: int,
) -> list[Fraction] | None:
    """The values of ``xs`` at a vertex that maximises ``objective``, or None if none is usable."""
    opt = z3.Optimize(ctx=objective.ctx)
    opt.set("timeout", timeout_ms)
    opt.add(*constraints)
    handle = opt.maximize(objective)
    if opt.check() != z3.sat:
        return None
    # A whole optimum comes back as an integer numeral (of sort Int), a negative one as
    # the term -(c): simplified, either is a value; an epsilon or oo term is not.
    upper = z3.simplify(opt.upper(handle))
    if not (z3.is_rational_value(upper) or z3.is_int_value(upper)):
        return None  # unbounded or strict optimum (epsilon): not a vertex we can use
    m = opt.model()
    return [_value(m, x) for x in xs]


def _value(model: z3.ModelRef, x: z3.ArithRef) -> Fraction:
    v = model.eval(x, model_completion=True)
    return Fraction(v.numerator_as_long(), v.denominator_as_long())
