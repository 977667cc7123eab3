"""A whole abstract scenario at N slices: actors, road, collisions, time constraints and BMC scenes.

The scene sequence follows section 3 of the paper: Booleans ``scene.NAME.sI`` with parts (a)
(a scene is active only if it or its predecessor was active on the previous slice), (b) (the
first scene starts) and (c) (the last scene ends), plus exactly one active scene per slice, and
``s_j^i -> phi_j^i``. Constraint groups are named so that an unsat core reads as a diagnosis.
"""

from __future__ import annotations

import math
from fractions import Fraction

import z3

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.expr import const, linear
from tscenv.encoding.problem import Encoding
from tscenv.encoding.scenes import AnyActor, SceneEncoder, StaticActor
from tscenv.geometry.road import drivable_polygons
from tscenv.geometry.rotation import rational_rotation
from tscenv.spec.road import Box, RoadSpec
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import All, Formula, Linear, Term, actors_of, atoms_of, slice_boundary
from tscenv.spec.scene import Any as AnyOf


def formula_label(f: Formula) -> str:
    """The text of a formula in unsat cores: an atom's text, ``all of (...)``, ``any of (...)``."""
    if isinstance(f, All):
        return f"all of ({', '.join(formula_label(g) for g in f.items)})"
    if isinstance(f, AnyOf):
        return f"any of ({', '.join(formula_label(g) for g in f.items)})"
    return f.text


class ScenarioEncoding(Encoding):
    """The encoding of ``spec`` with ``n_slices`` slices.

    With ``canonical`` (the default), every label a model carries is a function of its
    trajectory: the heading interval and driving direction of each slice
    (:meth:`ActorEncoding.canonical`) and the scene of each slice (:meth:`_canonical_split`),
    each decided with the margin ``spec.encoding.key_margin``. Without it the solver may choose
    among labels that fit, which is what an unsat core or a proof of infeasibility should be
    computed on (it excludes no trajectory).

    Args:
        spec: The abstract scenario.
        n_slices: Number N of slices (at least the number of scenes).
        canonical: Make the labels functions of the trajectory.
    """

    def __init__(self, spec: ScenarioSpec, n_slices: int, *, canonical: bool = True) -> None:
        super().__init__(
            n_slices=n_slices, slice_duration=spec.time.slice_duration, config=spec.encoding
        )
        self.spec = spec
        self.canonical = False
        """ Whether the canonical labels and split are in (:meth:`add_canonical`) """
        self.margin = Fraction(repr(spec.encoding.key_margin))
        self.static: dict[str, StaticActor] = {}
        everyone: dict[str, AnyActor] = {}
        for a in spec.actors:
            if a.static is None:
                everyone[a.name] = self.add_actor(a.name, a.params, a.intervals, reverse=a.reverse)
            else:
                pose = a.static
                self.static[a.name] = everyone[a.name] = StaticActor(
                    a.name, a.params, pose.x, pose.y, pose.heading
                )
        self.scenes = SceneEncoder(
            everyone,
            spec.all_regions(),
            degree=spec.encoding.degree,
            ctx=self.ctx,
            margin=self.margin,
            hull=_road_hull(spec.road) if spec.on_road else None,
        )
        self.active: list[list[z3.BoolRef]] = [
            [z3.Bool(f"scene.{s.name}.s{i}", self.ctx) for s in spec.scenes]
            for i in range(n_slices)
        ]
        self.bystanders = _bystanders(spec)
        self._initial_states()
        self._road()
        self._collisions()
        self._time_constraints()
        self._always()
        self._sequence()
        if canonical:
            self.add_canonical()

    CANONICAL_GROUPS = ("labels:", "scene split")
    """ Prefixes of the groups :meth:`add_canonical` adds (they fix the class key only) """

    def add_canonical(self) -> list[z3.BoolRef]:
        """Add the canonical labels and scene split (if not there yet); return what was added.

        An encoding made with ``canonical=False`` (for an unsat core or a proof) becomes the
        canonical one, so that a solver can prove on the first and extend it incrementally.
        """
        if self.canonical:
            return []
        before = {name: len(group) for name, group in self.groups.items()}
        for name, actor in self.actors.items():
            self.add(f"labels:{name}", actor.canonical(self.margin), actors=(name,))
        self._canonical_split()
        self.canonical = True
        return [c for name, group in self.groups.items() for c in group[before.get(name, 0) :]]

    # ------------------------------------------------------------------------------------

    def _initial_states(self) -> None:
        for a in self.spec.moving:
            actor = self.actors[a.name]
            sv, init, ctx = actor.slices[0], a.initial, self.ctx
            out: list[z3.BoolRef] = []
            if init.x is not None:
                out.append(sv.x[0] == const(init.x, ctx))
            if init.y is not None:
                out.append(sv.y[0] == const(init.y, ctx))
            if init.heading is not None:
                out.append(self._heading_at_start(actor, init.heading))
            if init.speed is not None:
                lo, hi = init.speed
                out += [sv.v_lo[0] >= const(lo, ctx)]
                out += [sv.v_hi[0] <= const(hi, ctx)]
            if out:
                self.add(f"initial:{a.name}", out, actors=(a.name,))

    def _heading_at_start(self, actor: ActorEncoding, heading: float) -> z3.BoolRef:
        """The direction of p'(0) is ``heading`` (a straight interval at it, or a moving start)."""
        sv = actor.slices[0]
        rot = rational_rotation(heading)
        dx, dy = sv.x[1] - sv.x[0], sv.y[1] - sv.y[0]
        c, s = const(rot.cos, self.ctx), const(rot.sin, self.ctx)
        # Velocity parallel to (c, s) and pointing along it (or against it when reversing).
        along = c * dx + s * dy
        parallel = -s * dx + c * dy == 0
        straight_here = [
            sv.heading[j]
            for j, k in enumerate(actor.constants)
            if k.straight and (k.cos, k.sin) == (rot.cos, rot.sin)
        ]
        moving = z3.If(sv.reverse, along < 0, along > 0)
        standing = z3.Or(straight_here) if straight_here else z3.BoolVal(False, self.ctx)
        return z3.And(parallel, z3.Or(moving, standing))

    def _road(self) -> None:
        if not self.spec.on_road:
            return
        polygons = drivable_polygons(self.spec.road)
        for a in self.spec.moving:
            self.add(
                f"road:{a.name}",
                [
                    z3.Or([self.scenes.in_polygon(a.name, p, i) for p in polygons])
                    for i in range(self.n_slices)
                ],
                actors=(a.name,),
            )

    def _collisions(self) -> None:
        if self.spec.collisions:
            return
        names = [a.name for a in self.spec.actors]
        for x, a in enumerate(names):
            for b in names[x + 1 :]:
                if a in self.static and b in self.static:
                    continue
                self.add(
                    f"no collision:{a}/{b}",
                    [self.scenes.no_overlap(a, b, i) for i in range(self.n_slices)],
                    actors=(a, b),
                )

    def _time_constraints(self) -> None:
        for c in self.spec.constraints:
            self.add(f"constraint: {c.text}", [self.timed(c)])

    def place(self, t: float | None) -> tuple[int, int]:
        """Return (slice, control point) of the slice boundary at ``t`` seconds (inf: the end)."""
        assert t is not None
        n, delta = self.config.degree, self.spec.time.slice_duration
        k = self.n_slices if math.isinf(t) else slice_boundary(t, delta)
        assert k is not None  # the spec admits only slice boundaries
        return (k, 0) if k < self.n_slices else (self.n_slices - 1, n)

    def term_bounds(
        self, term: Term, *, fixed: bool = False
    ) -> tuple[z3.ArithRef | Fraction, z3.ArithRef | Fraction]:
        """Return (lower, upper) bounds of a timed attribute ``actor.attribute@t``.

        Positions are exact (``x``, ``y``); the body's edges and the speed are bounded by the
        conservative box and speed bounds of the encoding. With ``fixed`` the speed's upper
        bound is the one fixed by the control points (``SliceVars.v_cap``).
        """
        i, k = self.place(term.time)
        if term.attribute == "v":
            lower, upper = self._speed_at(term.actor, i, k, fixed=fixed)
        else:
            lower, upper = self.scenes.bounds(term.actor, term.attribute, i)
        return lower[k], upper[k]

    def timed(self, c: Linear) -> z3.BoolRef:
        """A linear relation between attributes at slice boundaries (``other.v@0 >= 10``)."""

        def side(sign: int) -> z3.BoolRef:
            # sign * (sum + constant) >= 0 with every term at its own instant.
            symbolic: list[tuple[Fraction, z3.ArithRef]] = []
            offset = Fraction(sign) * Fraction(c.constant)
            for term in c.terms:
                coefficient = Fraction(sign) * Fraction(term.coefficient)
                lower, upper = self.term_bounds(term)
                chosen = lower if coefficient > 0 else upper
                if isinstance(chosen, Fraction):
                    offset += coefficient * chosen
                else:
                    symbolic.append((coefficient, chosen))
            return (
                linear(symbolic, self.ctx, offset=offset) >= 0
                if symbolic
                else z3.BoolVal(offset >= 0, self.ctx)
            )

        if c.op == ">=":
            return side(1)
        if c.op == "<=":
            return side(-1)
        return z3.And(side(1), side(-1))

    def point_value(self, c: Linear) -> z3.ArithRef:
        """Return one value of ``sum(terms) + constant`` at its times.

        Each term is the midpoint of its bounds: exact for positions, and for speeds and body
        edges on straight slices; a function of the trajectory everywhere (the speed's bounds
        are the fixed ones), as a class key needs.
        """
        half = Fraction(1, 2)
        parts: list[tuple[Fraction, z3.ArithRef]] = []
        offset = Fraction(c.constant)
        for term in c.terms:
            coefficient = Fraction(term.coefficient)
            for bound in self.term_bounds(term, fixed=True):
                if isinstance(bound, Fraction):
                    offset += coefficient * half * bound
                else:
                    parts.append((coefficient * half, bound))
        return linear(parts, self.ctx, offset=offset)

    def _speed_at(
        self, name: str, i: int, k: int, *, fixed: bool = False
    ) -> tuple[list[z3.ArithRef | Fraction], list[z3.ArithRef | Fraction]]:
        """Speed bounds at the start (k = 0) or end (k = n) of slice ``i``, indexed as positions."""
        actor = self.actors.get(name)
        n = self.config.degree
        if actor is None:
            zero = [Fraction(0)] * (n + 1)
            return list(zero), list(zero)
        sv = actor.slices[i]
        lo = sv.v_lo[0] if k == 0 else sv.v_lo[-1]
        upper = sv.v_cap if fixed else sv.v_hi
        hi = upper[0] if k == 0 else upper[-1]
        return [lo] * (n + 1), [hi] * (n + 1)

    def _always(self) -> None:
        for f in self.spec.always:
            name = self._unique(f"always: {formula_label(f)}")
            self.add(name, [self.scenes.formula(f, i) for i in range(self.n_slices)])

    def _unique(self, name: str) -> str:
        """``name``, or ``name #k`` if a group of that name exists (groups never merge)."""
        if name not in self.groups:
            return name
        k = 2
        while f"{name} #{k}" in self.groups:
            k += 1
        return f"{name} #{k}"

    def _sequence(self) -> None:
        """Parts (a), (b), (c) of section 3, exactly one scene per slice, and s_j^i -> phi_j^i."""
        self.add("scene order", self._scene_order())
        for j, scene in enumerate(self.spec.scenes):
            items = scene.formula.items if isinstance(scene.formula, All) else (scene.formula,)
            for item in items:
                self.add(
                    self._unique(f"scene {scene.name}: {formula_label(item)}"),
                    [
                        z3.Implies(self.active[i][j], self.scenes.formula(item, i))
                        for i in range(self.n_slices)
                    ],
                )

    def _scene_order(self) -> list[z3.BoolRef]:
        """Parts (a), (b), (c) of section 3, exactly one scene per slice, and the implied order."""
        s, n_scenes = self.active, len(self.spec.scenes)
        seq = self._scene_successions()
        seq += [s[0][0]] + [z3.Not(s[0][j]) for j in range(1, n_scenes)]
        seq.append(s[-1][-1])
        seq += [z3.PbEq([(b, 1) for b in row], 1) for row in s]
        return seq + self._unreachable_scenes()

    def _unreachable_scenes(self) -> list[z3.BoolRef]:
        """Scene j is off on slices too early for the j scenes before it or too late for the rest.

        Implied: scene j needs the j scenes before it and the ones after it one slice each.
        Stated outright, they spare the solver from learning them (no model is excluded).
        """
        s, n_scenes = self.active, len(self.spec.scenes)
        last = self.n_slices - 1
        return [
            z3.Not(s[i][j])
            for i in range(self.n_slices)
            for j in range(n_scenes)
            if j > i or (n_scenes - 1 - j) > last - i
        ]

    def _scene_successions(self) -> list[z3.BoolRef]:
        """Part (a): a scene is active only if it or its predecessor was on the previous slice."""
        s, n_scenes = self.active, len(self.spec.scenes)
        seq: list[z3.BoolRef] = []
        for i in range(self.n_slices - 1):
            seq.append(z3.Implies(s[i + 1][0], s[i][0]))
            for j in range(1, n_scenes):
                seq.append(z3.Implies(s[i + 1][j], z3.Or(s[i][j], s[i][j - 1])))
        return seq

    def _canonical_split(self) -> None:
        """Each slice in the earliest scene the run allows: one split per trajectory.

        The split must be the lexicographically least valid one, the one ``tscenv verify``
        recomputes: wherever the run advances from scene S to the next at slice I, no valid
        split of slices I.. starts in S. ``none.S.sI`` states that: scene S is violated on
        slice I by the margin, or no split starts in S or in the next scene at slice I + 1.
        Only the violated side of a scene is stated, where such a Boolean is set, so the solver
        meets the strong negations only at the split's advances. The scenes hold where they
        are active with the speed bounds fixed by the control points.
        """
        out, none = self._no_split_flags()
        out += self._advances_need_no_split(none)
        out += self._split_scenes_hold()
        self.add("scene split", out)

    def _no_split_flags(self) -> tuple[list[z3.BoolRef], dict[tuple[int, int], z3.BoolRef]]:
        """Define ``none.S.sI`` from the last slice back: S violated, or no split from I + 1."""
        n, scenes, ctx = self.n_slices, self.spec.scenes, self.ctx
        last = len(scenes) - 1
        true = z3.BoolVal(True, ctx)
        out: list[z3.BoolRef] = []
        none: dict[tuple[int, int], z3.BoolRef] = {}

        def no_split(i: int, j: int) -> z3.BoolRef:
            """``none.S.sI``, or true where no split can start in scene j at slice i."""
            if j > last or last - j > n - 1 - i:
                return true
            return none[(i, j)]

        for i in range(n - 1, 0, -1):
            for j, scene in enumerate(scenes):
                if last - j > n - 1 - i:
                    continue
                b = none[(i, j)] = z3.Bool(f"none.{scene.name}.s{i}", ctx)
                violated = self.scenes.cond(scene.formula, i, fixed=True).violated(ctx, self.margin)
                if i == n - 1:
                    out.append(z3.Implies(b, violated) if j == last else true)
                    continue
                rest = z3.And(no_split(i + 1, j), no_split(i + 1, j + 1))
                out.append(z3.Implies(b, z3.Or(violated, rest)))
        return out, none

    def _advances_need_no_split(self, none: dict[tuple[int, int], z3.BoolRef]) -> list[z3.BoolRef]:
        """Where the run advances from scene S at slice I, no split of slices I.. starts in S."""
        s = self.active
        out: list[z3.BoolRef] = []
        for i in range(1, self.n_slices):
            for j in range(1, len(self.spec.scenes)):
                if (i, j - 1) in none:
                    out.append(z3.Implies(z3.And(s[i - 1][j - 1], s[i][j]), none[(i, j - 1)]))
        return out

    def _split_scenes_hold(self) -> list[z3.BoolRef]:
        """Every active scene holds with the speed bounds fixed by the control points."""
        out: list[z3.BoolRef] = []
        for i in range(self.n_slices):
            for j, scene in enumerate(self.spec.scenes):
                holds = self.scenes.cond(scene.formula, i, fixed=True).holds(self.ctx)
                out.append(z3.Implies(self.active[i][j], holds))
        return out

    def scene_of_slice(self, model: z3.ModelRef) -> list[str]:
        """Return the active scene's name on every slice of ``model``."""
        out = []
        for row in self.active:
            names = [
                self.spec.scenes[j].name
                for j, b in enumerate(row)
                if z3.is_true(model.eval(b, model_completion=True))
            ]
            out.append(names[0])
        return out


def _road_hull(road: RoadSpec) -> Box:
    """The smallest box around the drivable area (its boxes and the crossing's fillets)."""
    boxes = road.drivable_boxes() + [f.box for f in road.fillets()]
    return Box(
        min(b.xlo for b in boxes),
        max(b.xhi for b in boxes),
        min(b.ylo for b in boxes),
        max(b.yhi for b in boxes),
    )


def _bystanders(spec: ScenarioSpec) -> tuple[str, ...]:
    """The moving actors no scene, ``always`` formula or constraint names (kept clear of only).

    Empty when every moving actor is one (then nothing is placed first).
    """
    named: set[str] = set()
    formulas = [*(s.formula for s in spec.scenes), *spec.always, *spec.constraints]
    for f in formulas:
        for atom in atoms_of(f):
            named.update(actors_of(atom))
    moving = [a.name for a in spec.moving]
    out = tuple(a for a in moving if a not in named)
    return out if len(out) < len(moving) else ()
