"""Linear atoms over one actor's slice, conservative over the whole slice (P1, Example 2)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from fractions import Fraction

import z3

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.expr import const
from tscenv.geometry.rotation import rational_rotation


def initial_state(
    actor: ActorEncoding, *, x: float, y: float, heading: float, speed: float, reverse: bool = False
) -> list[z3.BoolRef]:
    """Fix the reference point, heading and speed at t = 0: p_0 = (x, y), p'(0) / D = speed * h.

    The heading enters as the nearest exact rational rotation (within 1e-7 rad; exact for
    multiples of 90 deg), so the constraint stays linear and exact.
    """
    ctx, sv = actor.ctx, actor.slices[0]
    rot = rational_rotation(heading)
    step = Fraction(speed) * actor.delta / actor.degree * (-1 if reverse else 1)
    out = [sv.x[0] == const(x, ctx), sv.y[0] == const(y, ctx)]
    out += [sv.x[1] - sv.x[0] == const(step * rot.cos, ctx)]
    out += [sv.y[1] - sv.y[0] == const(step * rot.sin, ctx)]
    out.append(sv.reverse if reverse else z3.Not(sv.reverse))
    return out


def final_speed(actor: ActorEncoding, speed: float) -> list[z3.BoolRef]:
    """Fix the speed at the end of the last slice (for 0: p_n = p_{n-1})."""
    sv, n = actor.slices[-1], actor.degree
    if speed == 0:
        return [sv.x[n] == sv.x[n - 1], sv.y[n] == sv.y[n - 1]]
    return [sv.v_hi[-1] <= const(speed, actor.ctx), sv.v_lo[-1] >= const(speed, actor.ctx)]


def body_in_box(
    actor: ActorEncoding,
    i: int,
    *,
    x: tuple[float, float] = (-math.inf, math.inf),
    y: tuple[float, float] = (-math.inf, math.inf),
) -> list[z3.BoolRef]:
    """The whole body stays inside the axis-aligned box on all of slice ``i``.

    Every control point plus the outer bounding box lies inside: by P1 the body does at every
    instant of the slice.
    """
    sv = actor.slices[i]
    return _points_in_box(actor.ctx, zip(sv.x, sv.y, strict=True), sv.box, x, y)


def reference_in_box(
    actor: ActorEncoding,
    i: int,
    *,
    x: tuple[float, float] = (-math.inf, math.inf),
    y: tuple[float, float] = (-math.inf, math.inf),
) -> list[z3.BoolRef]:
    """The reference point stays inside the box on all of slice ``i`` (all control points do)."""
    sv = actor.slices[i]
    return _points_in_box(actor.ctx, zip(sv.x, sv.y, strict=True), None, x, y)


def _points_in_box(
    ctx: z3.Context,
    points: Iterable[tuple[z3.ArithRef, z3.ArithRef]],
    box: Sequence[z3.ArithRef] | None,
    x: tuple[float, float],
    y: tuple[float, float],
) -> list[z3.BoolRef]:
    """Each point (moved by ``box``, the body's extremes xlo, xhi, ylo, yhi) is in ``x`` by ``y``.

    Only the finite sides are bounded: point by point, in the order x lo, x hi, y lo, y hi.
    """
    out: list[z3.BoolRef] = []
    for px, py in points:
        for k, (p, bound) in enumerate(((px, x[0]), (px, x[1]), (py, y[0]), (py, y[1]))):
            if not math.isfinite(bound):
                continue
            side = p + box[k] if box is not None else p
            out.append(side >= const(bound, ctx) if k % 2 == 0 else side <= const(bound, ctx))
    return out
