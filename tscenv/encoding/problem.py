"""An encoding under construction: one z3 context, its actors and named groups of constraints."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import z3
from z3 import z3core

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.spec.config import EncodingConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams


class Encoding:
    """The constraint system of one scenario at a fixed number of slices.

    Constraints are kept in named groups (``dynamics:ego``, ``scene:follow``, ...) so that an unsat
    core can name them. Every encoding owns a fresh z3 context, so runs never share state.

    Args:
        n_slices: Number N of slices.
        slice_duration: Slice length Delta [s].
        config: Degree and acceleration bound.
    """

    def __init__(self, *, n_slices: int, slice_duration: float, config: EncodingConfig) -> None:
        if n_slices < 1:
            raise ValueError(f"n_slices must be >= 1, got {n_slices}")
        if not slice_duration > 0:
            raise ValueError(f"slice_duration must be positive, got {slice_duration}")
        self.ctx = z3.Context()
        self.n_slices = n_slices
        self.slice_duration = slice_duration
        self.config = config
        self.actors: dict[str, ActorEncoding] = {}
        self.groups: dict[str, list[z3.BoolRef]] = {}
        self.group_actors: dict[str, frozenset[str]] = {}
        """ The actors a group constrains by name, where it is about some (``dynamics:ego``) """
        self.bystanders: tuple[str, ...] = ()
        """ Actors only kept clear of (no scene, formula or constraint names them): a solver may
        place the others first (``tscenv.solve.solver.check``) """

    def add_actor(
        self,
        name: str,
        params: VehicleParams,
        intervals: Sequence[HeadingInterval],
        *,
        reverse: bool = True,
    ) -> ActorEncoding:
        """Create an actor's variables and add its Construction 2 constraints as ``dynamics:NAME``.

        With ``reverse`` false the actor only drives forwards (Phi_rws is left out).
        """
        if name in self.actors:
            raise ValueError(f"actor {name!r} already exists")
        actor = ActorEncoding(
            name,
            params,
            intervals,
            n_slices=self.n_slices,
            slice_duration=self.slice_duration,
            config=self.config,
            ctx=self.ctx,
            reverse=reverse,
        )
        self.actors[name] = actor
        self.add(f"dynamics:{name}", actor.constraints(), actors=(name,))
        return actor

    def add(
        self, group: str, constraints: Iterable[z3.BoolRef], *, actors: Iterable[str] = ()
    ) -> None:
        """Append constraints to the named group (about ``actors``, if it is about some)."""
        self.groups.setdefault(group, []).extend(constraints)
        if actors:
            self.group_actors[group] = self.group_actors.get(group, frozenset()) | set(actors)

    def without(self, actors: Iterable[str]) -> tuple[list[z3.BoolRef], list[z3.BoolRef]]:
        """The constraints that are about none of ``actors``, and the others."""
        names = set(actors)
        first: list[z3.BoolRef] = []
        rest: list[z3.BoolRef] = []
        for group, constraints in self.groups.items():
            about = self.group_actors.get(group, frozenset())
            (rest if about & names else first).extend(constraints)
        return first, rest

    def assertions(self) -> list[z3.BoolRef]:
        """Return every constraint, in group order."""
        return [c for group in self.groups.values() for c in group]

    def size(self) -> tuple[int, int]:
        """Return (number of variables, number of top-level assertions).

        The walk over the assertions' DAG uses z3's C API directly: the Python wrappers made an
        object per visited node and took as long as a first check (0.67 s for the overtaking
        at N = 20, against 0.12 s).
        """
        ctx = self.ctx.ref()
        stack = [a.as_ast() for a in self.assertions()]
        seen: set[int] = set()
        symbols: set[int] = set()
        while stack:
            ast = stack.pop()
            key = z3core.Z3_get_ast_id(ctx, ast)
            if key in seen or z3core.Z3_get_ast_kind(ctx, ast) != z3.Z3_APP_AST:
                continue
            seen.add(key)
            n = z3core.Z3_get_app_num_args(ctx, ast)
            if n:
                stack.extend(z3core.Z3_get_app_arg(ctx, ast, k) for k in range(n))
                continue
            decl = z3core.Z3_get_app_decl(ctx, ast)
            if z3core.Z3_get_decl_kind(ctx, decl) == z3.Z3_OP_UNINTERPRETED:
                symbols.add(z3core.Z3_get_ast_id(ctx, decl))
        return len(symbols), sum(len(g) for g in self.groups.values())
