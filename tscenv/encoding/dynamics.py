"""Construction 2 of the paper: the linear encoding of one actor's single-track dynamics.

One actor gets, per slice i, the control points of its rear-axle Bezier curve, one Boolean per
heading interval (exactly one holds), a reverse flag, Bernstein bounds on its speed (degree n - 1)
and longitudinal acceleration (degree n - 2), and an outer bounding box. Per interval I and
direction, ``Phi_H``, ``Phi_BB``, ``Phi_valid``, ``Phi_v`` and ``Phi_acc`` hold; ``Phi_cont`` joins
the slices. The corrections of DESIGN.md are applied: the standard Bernstein basis, exact
derivative control points of their natural degree (no elevation is needed inside Construction 2),
``X'' = 0`` on curved slices and the optional tight acceleration bound.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import z3

from tscenv.encoding.constants import IntervalConstants, interval_constants
from tscenv.encoding.expr import all_of, apply_matrix, const, linear
from tscenv.geometry.bezier import derivative_matrix
from tscenv.geometry.rational import round_down
from tscenv.spec.config import EncodingConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams

TOUCH_TOLERANCE = 1e-12
""" Intervals whose gap is at most this share a heading [rad] (float noise of their bounds) """


Box4 = tuple[z3.ArithRef, z3.ArithRef, z3.ArithRef, z3.ArithRef]
""" Four box bounds (xmin, xmax, ymin, ymax) """


@dataclass(frozen=True, slots=True)
class SliceVars:
    """The z3 terms of one actor on one slice; names read ``ego.s3.p1.x``."""

    x: tuple[z3.ArithRef, ...]
    """ x of the control points p_0 .. p_n [m] """
    y: tuple[z3.ArithRef, ...]
    """ y of the control points p_0 .. p_n [m] """
    heading: tuple[z3.BoolRef, ...]
    """ One Boolean per heading interval: the interval that holds on this slice """
    reverse: z3.BoolRef
    """ True when the actor drives backwards on this slice """
    v_lo: tuple[z3.ArithRef, ...]
    """ Bernstein coefficients (degree n - 1) of a lower bound on the speed [m/s] """
    v_hi: tuple[z3.ArithRef, ...]
    """ Bernstein coefficients (degree n - 1) of an upper bound on the speed [m/s] """
    v_cap: tuple[z3.ArithRef, ...]
    """ A looser upper bound fixed by the control points, X'(I) / (D cos eta) (X'(I) / D when
    straight): the scene atoms' and features' upper speed [m/s]. ``v_lo`` is fixed too, so the
    truth of a scene on a slice is a function of the trajectory (class keys) """
    a_lo: tuple[z3.ArithRef, ...]
    """ Bernstein coefficients (degree n - 2) of a lower bound on d(speed)/dt [m/s^2] """
    a_hi: tuple[z3.ArithRef, ...]
    """ Bernstein coefficients (degree n - 2) of an upper bound on d(speed)/dt [m/s^2] """
    box: Box4
    """ Outer bounding box (xmin, xmax, ymin, ymax) of the body, relative to p(t) [m] """
    inner: Box4
    """ Inner bounds: upper bound of xmin, lower bound of xmax, upper of ymin, lower of ymax [m] """


class ActorEncoding:
    """Variables and Construction 2 constraints of one actor.

    Args:
        name: The actor's name, the prefix of every z3 symbol.
        params: Dimensions and limits.
        intervals: The heading-interval set; every slice lies in one of them.
        n_slices: Number N of slices.
        slice_duration: Slice length Delta [s].
        config: Degree and acceleration bound.
        ctx: The z3 context that owns every term.
        reverse: Whether the actor may drive backwards; if not, every reverse flag is false and
            Phi_rws is left out.
    """

    def __init__(
        self,
        name: str,
        params: VehicleParams,
        intervals: Sequence[HeadingInterval],
        *,
        n_slices: int,
        slice_duration: float,
        config: EncodingConfig,
        ctx: z3.Context,
        reverse: bool = True,
    ) -> None:
        if not intervals:
            raise ValueError(f"actor {name!r} needs at least one heading interval")
        self.name = name
        self.params = params
        self.n_slices = n_slices
        self.degree = config.degree
        self.smoothness = config.continuity
        self.rate_max = config.steering_rate_max
        self.turn_speed_min = config.turn_speed_min
        self.delta = Fraction(slice_duration)
        self.ctx = ctx
        self.may_reverse = reverse
        self.constants: tuple[IntervalConstants, ...] = tuple(
            interval_constants(params, interval, config) for interval in intervals
        )
        self.slices: tuple[SliceVars, ...] = self._make_vars()

    def _real(self, label: str) -> z3.ArithRef:
        return z3.Real(f"{self.name}.{label}", self.ctx)

    def _make_vars(self) -> tuple[SliceVars, ...]:
        """Make every slice's variables: all control points first, then each slice's others."""
        points, end = self._make_points()
        slices = []
        for i in range(self.n_slices):
            # Phi_cont's first part, p_n = p'_0, by sharing the variable.
            last = points[i + 1][0] if i + 1 < self.n_slices else end
            slices.append(self._make_slice(i, [*points[i], last]))
        return tuple(slices)

    def _make_points(
        self,
    ) -> tuple[list[list[tuple[z3.ArithRef, z3.ArithRef]]], tuple[z3.ArithRef, z3.ArithRef]]:
        """Make p_0 .. p_(n-1) of every slice, then the end point p_n of the last slice."""
        n = self.degree
        points = [
            [(self._real(f"s{i}.p{k}.x"), self._real(f"s{i}.p{k}.y")) for k in range(n)]
            for i in range(self.n_slices)
        ]
        end = (
            self._real(f"s{self.n_slices - 1}.p{n}.x"),
            self._real(f"s{self.n_slices - 1}.p{n}.y"),
        )
        return points, end

    def _make_slice(self, i: int, pts: list[tuple[z3.ArithRef, z3.ArithRef]]) -> SliceVars:
        """Make slice ``i``'s labels, speed and acceleration bounds and box around ``pts``."""
        heading = tuple(
            z3.Bool(f"{self.name}.s{i}.h{j}", self.ctx) for j in range(len(self.constants))
        )
        reverse = z3.Bool(f"{self.name}.s{i}.rev", self.ctx)
        v_lo, v_hi, v_cap, a_lo, a_hi = self._make_bounds(i)
        box, inner = self._make_box(i)
        return SliceVars(
            x=tuple(p[0] for p in pts),
            y=tuple(p[1] for p in pts),
            heading=heading,
            reverse=reverse,
            v_lo=v_lo,
            v_hi=v_hi,
            v_cap=v_cap,
            a_lo=a_lo,
            a_hi=a_hi,
            box=box,
            inner=inner,
        )

    def _make_bounds(self, i: int) -> tuple[tuple[z3.ArithRef, ...], ...]:
        """Make slice ``i``'s Bernstein coefficients of Phi_v (v_lo, v_hi, v_cap), Phi_acc."""
        n = self.degree
        return (
            tuple(self._real(f"s{i}.vl{k}") for k in range(n)),
            tuple(self._real(f"s{i}.vu{k}") for k in range(n)),
            tuple(self._real(f"s{i}.vc{k}") for k in range(n)),
            tuple(self._real(f"s{i}.al{k}") for k in range(n - 1)),
            tuple(self._real(f"s{i}.au{k}") for k in range(n - 1)),
        )

    def _make_box(self, i: int) -> tuple[Box4, Box4]:
        """Make slice ``i``'s outer and inner bounding-box variables of Phi_BB."""
        return (
            (
                self._real(f"s{i}.bb.xmin"),
                self._real(f"s{i}.bb.xmax"),
                self._real(f"s{i}.bb.ymin"),
                self._real(f"s{i}.bb.ymax"),
            ),
            (
                self._real(f"s{i}.bb.xmin_hi"),
                self._real(f"s{i}.bb.xmax_lo"),
                self._real(f"s{i}.bb.ymin_hi"),
                self._real(f"s{i}.bb.ymax_lo"),
            ),
        )

    def constraints(self) -> list[z3.BoolRef]:
        """Return Phi of Construction 2 for every slice, and Phi_cont between slices."""
        out: list[z3.BoolRef] = []
        for i in range(self.n_slices):
            out.extend(self.slice_constraints(i))
        for i in range(self.n_slices - 1):
            out.extend(self.continuity(i))
        return out

    def slice_constraints(self, i: int) -> list[z3.BoolRef]:
        """Return the disjunction over I of Phi_fwd(I) / Phi_rws(I) on slice ``i``."""
        sv = self.slices[i]
        out: list[z3.BoolRef] = [z3.PbEq([(h, 1) for h in sv.heading], 1)]
        directions: list[tuple[int, z3.BoolRef]] = [(1, z3.Not(sv.reverse))]
        if self.may_reverse:
            directions.append((-1, sv.reverse))
        else:
            out.append(z3.Not(sv.reverse))
        for j, constants in enumerate(self.constants):
            shared = self._interval_shared(sv, constants)
            out.append(z3.Implies(sv.heading[j], z3.And(shared)))
            for sign, guard in directions:
                directed = self._interval_directed(sv, constants, sign)
                out.append(z3.Implies(z3.And(sv.heading[j], guard), z3.And(directed)))
        return out

    def _rotated(
        self, sv: SliceVars, c: IntervalConstants, order: int
    ) -> tuple[list[z3.ArithRef], list[z3.ArithRef]]:
        """Return X(I) and Y(I) control points of the ``order``-th derivative (Construction 1)."""
        matrix = derivative_matrix(self.degree, order)
        dx = apply_matrix(matrix, sv.x, self.ctx)
        dy = apply_matrix(matrix, sv.y, self.ctx)
        big_x = [linear(((c.cos, a), (c.sin, b)), self.ctx) for a, b in zip(dx, dy, strict=True)]
        big_y = [linear(((-c.sin, a), (c.cos, b)), self.ctx) for a, b in zip(dx, dy, strict=True)]
        return big_x, big_y

    def _interval_shared(self, sv: SliceVars, c: IntervalConstants) -> list[z3.BoolRef]:
        """Phi_BB(I) (outer and inner bounds) and the direction-free part of Phi_valid(I)."""
        # Phi_BB with the tightest bounds: the paper allows any looser box, but fixing each bound
        # to its (safely rounded) extreme leaves the solver nothing to choose and is still sound.
        out = [_eq(v, const(b, self.ctx)) for v, b in zip(sv.box, c.box, strict=True)]
        out += [_eq(v, const(b, self.ctx)) for v, b in zip(sv.inner, c.inner, strict=True)]
        if not c.straight:
            ddx, ddy = self._rotated(sv, c, 2)
            lat = const(Fraction(self.params.a_lat_max) * self.delta**2, self.ctx)
            out += [_eq(e, 0) for e in ddx]  # X''(I) = 0: constant speed on curved slices
            out += [z3.And(e <= lat, -e <= lat) for e in ddy]  # |Y''| / D^2 <= a_lat_max
            if self.rate_max is not None:
                out += self._steering_rate(sv, c)
        return out

    def _steering_rate(self, sv: SliceVars, c: IntervalConstants) -> list[z3.BoolRef]:
        """|d(steering)/dt| <= rate_max on a curved slice, as a linear bound on Y'''.

        With X'' = 0 the along-axis derivative X' = c is constant, and kappa =
        c Y'' / (c^2 + Y'^2)^(3/2). Differentiating, with |Y'| <= tan(eta) c (Phi_H, the rounded
        cone that is encoded), |Y''| <= A = a_lat D^2 and c >= c_min = turn_speed_min D:
        |d kappa / ds| <= |Y'''| / c_min^2 + 3 B^2 tan(eta) / c_min^3. As delta = atan(L kappa),
        |d delta / dt| <= (L / D) |d kappa / ds|, so |Y'''| <= c_min^2 rate D / L
        - 3 B^2 tan(eta) / c_min suffices for any B >= |Y''| (exact rationals; B is chosen so
        that this spends half the budget). c >= c_min is stated in the directed part.
        """
        assert self.rate_max is not None
        d = self.delta
        c_min = Fraction(self.turn_speed_min) * d
        a_lat = Fraction(self.params.a_lat_max) * d**2
        wheelbase = Fraction(self.params.wheelbase)
        tan_eta = Fraction(c.tan_eta)
        budget = c_min**2 * Fraction(self.rate_max) * d / wheelbase
        # Split the budget: a bound |Y''| <= B (B <= A; tighter is still sound) spends at most
        # half of it on the second term, the rest bounds the third derivative.
        b = a_lat
        if tan_eta > 0:
            b = min(a_lat, round_down(math.sqrt(float(budget * c_min / (6 * tan_eta)))))
            while 3 * b**2 * tan_eta / c_min > budget / 2:  # float rounding of the root
                b = b * Fraction(999, 1000)
        jerk = budget - 3 * b**2 * tan_eta / c_min
        _, ddy = self._rotated(sv, c, 2)
        _, dddy = self._rotated(sv, c, 3)
        lat, limit = const(b, self.ctx), const(jerk, self.ctx)
        out = [z3.And(e <= lat, -e <= lat) for e in ddy]
        return out + [z3.And(e <= limit, -e <= limit) for e in dddy]

    def _interval_directed(
        self, sv: SliceVars, c: IntervalConstants, sign: int
    ) -> list[z3.BoolRef]:
        """Phi_H, Phi_valid, Phi_v, Phi_acc for direction ``sign`` (+1 forward, -1 reverse)."""
        ctx, delta = self.ctx, self.delta
        dx, dy = self._rotated(sv, c, 1)
        ddx, ddy = self._rotated(sv, c, 2)
        fwd = [e if sign > 0 else -e for e in dx]  # X'(I), or -X'(I) in Phi_rws
        v_limit = const(self.params.v_max if sign > 0 else self.params.v_max_reverse, ctx)
        inv_d = const(1 / delta, ctx)
        inv_d2 = const(1 / delta**2, ctx)
        if c.straight:
            out = self._straight_directed(sv, fwd, dy, ddx, sign, inv_d, inv_d2)
        else:
            out = self._curved_directed(sv, c, fwd, dy, ddy, inv_d)
        return out + self._directed_limits(sv, v_limit)

    def _straight_directed(
        self,
        sv: SliceVars,
        fwd: Sequence[z3.ArithRef],
        dy: Sequence[z3.ArithRef],
        ddx: Sequence[z3.ArithRef],
        sign: int,
        inv_d: z3.ArithRef,
        inv_d2: z3.ArithRef,
    ) -> list[z3.BoolRef]:
        """Phi_H, Phi_valid, Phi_v, Phi_acc on a straight interval: exact speed and acceleration."""
        out: list[z3.BoolRef] = []
        for k, e in enumerate(fwd):
            out += [e >= 0, _eq(dy[k], 0)]
            out += [_eq(sv.v_lo[k], inv_d * e), _eq(sv.v_hi[k], inv_d * e)]
            out += [_eq(sv.v_cap[k], inv_d * e)]
        for k, e in enumerate(ddx):
            acc = inv_d2 * (e if sign > 0 else -e)
            out += [_eq(sv.a_lo[k], acc), _eq(sv.a_hi[k], acc)]
        return out

    def _curved_directed(
        self,
        sv: SliceVars,
        c: IntervalConstants,
        fwd: Sequence[z3.ArithRef],
        dy: Sequence[z3.ArithRef],
        ddy: Sequence[z3.ArithRef],
        inv_d: z3.ArithRef,
    ) -> list[z3.BoolRef]:
        """Phi_H, Phi_valid, Phi_v, Phi_acc on a curved interval: the cone and its bounds."""
        ctx, delta = self.ctx, self.delta
        tan_eta, tan_half = const(c.tan_eta, ctx), const(c.tan_half_eta, ctx)
        floor = Fraction(c.min_dx)
        if self.rate_max is not None:
            floor = max(floor, Fraction(self.turn_speed_min) * delta)
        out: list[z3.BoolRef] = []
        for k, e in enumerate(fwd):
            out += [e >= const(floor, ctx), dy[k] <= tan_eta * e, -dy[k] <= tan_eta * e]
            out += [_eq(sv.v_lo[k], inv_d * e)]
            out += [sv.v_hi[k] >= inv_d * (e + tan_half * dy[k])]
            out += [sv.v_hi[k] >= inv_d * (e - tan_half * dy[k])]
            out += [_eq(sv.v_cap[k], const(c.sec_eta / delta, ctx) * e)]
        factor = const(c.acc_factor / delta**2, ctx)
        for k, e in enumerate(ddy):
            out += [sv.a_lo[k] <= -factor * e, sv.a_lo[k] <= factor * e]
            out += [sv.a_hi[k] >= factor * e, sv.a_hi[k] >= -factor * e]
        return out

    def _directed_limits(self, sv: SliceVars, v_limit: z3.ArithRef) -> list[z3.BoolRef]:
        """The limits of Phi_v and Phi_acc: v_hi <= v_limit, a_min <= a_lo, a_hi <= a_max."""
        ctx = self.ctx
        out = [v <= v_limit for v in sv.v_hi]
        out += [a >= const(self.params.a_min, ctx) for a in sv.a_lo]
        out += [a <= const(self.params.a_max, ctx) for a in sv.a_hi]
        return out

    def label_order(self) -> list[int]:
        """The heading intervals by width, narrowest first (ties: as listed)."""
        return sorted(
            range(len(self.constants)),
            key=lambda j: (self.constants[j].hi - self.constants[j].lo, j),
        )

    def canonical(self, margin: Fraction) -> list[z3.BoolRef]:
        """Labels that are functions of the control points (``docs/encoding.md``, class keys).

        A slice carries the first of :meth:`label_order` whose cone holds all its derivative
        control points: a later label needs one of them at least ``margin`` [m] outside every
        earlier interval it overlaps (of two straight intervals of one rotation, the first is
        used). A slice that stands still drives forwards: a reverse flag needs some control point
        ``margin`` away from the first.
        """
        order = self.label_order()
        out: list[z3.BoolRef] = []
        for sv in self.slices:
            for pos, j in enumerate(order):
                for k in order[:pos]:
                    out += self._after_label(sv, j, k, margin)
            if self.may_reverse:
                out.append(self._reverse_moves(sv, margin))
        return out

    def _after_label(self, sv: SliceVars, j: int, k: int, margin: Fraction) -> list[z3.BoolRef]:
        """Label ``j`` needs the slice ``margin`` outside the earlier interval ``k`` it overlaps."""
        cj, ck = self.constants[j], self.constants[k]
        if not _overlap(ck, cj):
            return []
        if ck.straight and cj.straight:
            # Different rotations meet only where the actor stands; one rotation: the first.
            return [z3.Not(sv.heading[j])] if (ck.cos, ck.sin) == (cj.cos, cj.sin) else []
        return self._outside_per_direction(sv, j, ck, margin)

    def _outside_per_direction(
        self, sv: SliceVars, j: int, ck: IntervalConstants, margin: Fraction
    ) -> list[z3.BoolRef]:
        """Per direction: label ``j`` in it puts a derivative point ``margin`` outside ``ck``."""
        out: list[z3.BoolRef] = []
        for sign in (1, -1) if self.may_reverse else (1,):
            guard = sv.reverse if sign < 0 else z3.Not(sv.reverse)
            outside = self._outside(sv, ck, sign, margin)
            out.append(z3.Implies(z3.And(sv.heading[j], guard), outside))
        return out

    def _reverse_moves(self, sv: SliceVars, margin: Fraction) -> z3.BoolRef:
        """A reverse flag needs some control point ``margin`` away from the first one."""
        mu = const(margin, self.ctx)
        moved = [
            d >= mu
            for x, y in zip(sv.x[1:], sv.y[1:], strict=True)
            for e in (x - sv.x[0], y - sv.y[0])
            for d in (e, -e)
        ]
        return z3.Implies(sv.reverse, z3.Or(moved))

    def _outside(
        self, sv: SliceVars, c: IntervalConstants, sign: int, margin: Fraction
    ) -> z3.BoolRef:
        """Some derivative control point lies ``margin`` outside interval ``c``'s cone."""
        dx, dy = self._rotated(sv, c, 1)
        mu, tan_eta = const(margin, self.ctx), const(c.tan_eta, self.ctx)
        parts: list[z3.BoolRef] = []
        for ex, ey in zip(dx, dy, strict=True):
            along = ex if sign > 0 else -ex
            if c.straight:
                parts += [ey >= mu, -ey >= mu, -along >= mu]
            else:
                parts += [ey - tan_eta * along >= mu, -ey - tan_eta * along >= mu]
        return z3.Or(parts)

    def continuity(self, i: int) -> list[z3.BoolRef]:
        """Phi_cont between slices ``i`` and ``i + 1`` (C1; heading and direction kept at stops)."""
        a, b = self.slices[i], self.slices[i + 1]
        n = self.degree
        end_dx, end_dy = a.x[n] - a.x[n - 1], a.y[n] - a.y[n - 1]
        out = [end_dx == b.x[1] - b.x[0], end_dy == b.y[1] - b.y[0]]
        if self.smoothness == "C2":
            # Equal second derivatives (same slice duration on both sides): with C1 this makes
            # the curvature, and so the steering angle, continuous wherever the actor moves.
            out += [
                a.x[n] - 2 * a.x[n - 1] + a.x[n - 2] == b.x[2] - 2 * b.x[1] + b.x[0],
                a.y[n] - 2 * a.y[n - 1] + a.y[n - 2] == b.y[2] - 2 * b.y[1] + b.y[0],
            ]
        if self.may_reverse:
            stopped = z3.And(end_dx == 0, end_dy == 0)
            out.append(z3.Implies(z3.Not(stopped), a.reverse == b.reverse))
        return out + self._no_turn_on_the_spot(a, b)

    def _no_turn_on_the_spot(self, a: SliceVars, b: SliceVars) -> list[z3.BoolRef]:
        """Phi_cont's "stopped -> same heading": no straight intervals of two rotations meet.

        A curved interval's cone keeps the velocity away from zero (X' >= min_dx > 0), so only
        two straight intervals can meet at a standstill, and two of different rotations meet at
        no other boundary: moving, the velocity would lie on two rays at once. Their pair is
        therefore forbidden outright, which says the same as "stopped -> same heading" without
        deciding whether the actor stops (a disequality).
        """
        return [
            z3.Not(z3.And(a.heading[j], b.heading[k]))
            for j, cj in enumerate(self.constants)
            for k, ck in enumerate(self.constants)
            if cj.straight and ck.straight and (cj.cos, cj.sin) != (ck.cos, ck.sin)
        ]


def _overlap(a: IntervalConstants, b: IntervalConstants) -> bool:
    """Whether two encoded heading intervals share a heading (touching counts)."""
    centre_a, centre_b = (a.lo + a.hi) / 2, (b.lo + b.hi) / 2
    gap = abs(math.remainder(centre_a - centre_b, 2 * math.pi))
    return gap <= (a.hi - a.lo) / 2 + (b.hi - b.lo) / 2 + TOUCH_TOLERANCE


def _eq(a: z3.ArithRef, b: z3.ArithRef | int) -> z3.BoolRef:
    """``a == b`` as two inequalities.

    An equality that only holds under a label (``h -> x == c``) is an atom the solver may set
    false, a disequality, which the arithmetic solver can only handle by splitting it in two;
    the negation of an inequality is a strict inequality, which it handles directly.
    """
    return all_of((a <= b, a >= b))
