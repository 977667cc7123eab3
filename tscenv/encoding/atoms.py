"""Linear atoms over one actor's slice, conservative over the whole slice (P1, Example 2)."""

from __future__ import annotations

import math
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
    ctx, sv = actor.ctx, actor.slices[i]
    out: list[z3.BoolRef] = []
    for px, py in zip(sv.x, sv.y, strict=True):
        if math.isfinite(x[0]):
            out.append(px + sv.box[0] >= const(x[0], ctx))
        if math.isfinite(x[1]):
            out.append(px + sv.box[1] <= const(x[1], ctx))
        if math.isfinite(y[0]):
            out.append(py + sv.box[2] >= const(y[0], ctx))
        if math.isfinite(y[1]):
            out.append(py + sv.box[3] <= const(y[1], ctx))
    return out


def reference_in_box(
    actor: ActorEncoding,
    i: int,
    *,
    x: tuple[float, float] = (-math.inf, math.inf),
    y: tuple[float, float] = (-math.inf, math.inf),
) -> list[z3.BoolRef]:
    """The reference point stays inside the box on all of slice ``i`` (all control points do)."""
    ctx, sv = actor.ctx, actor.slices[i]
    out: list[z3.BoolRef] = []
    for px, py in zip(sv.x, sv.y, strict=True):
        if math.isfinite(x[0]):
            out.append(px >= const(x[0], ctx))
        if math.isfinite(x[1]):
            out.append(px <= const(x[1], ctx))
        if math.isfinite(y[0]):
            out.append(py >= const(y[0], ctx))
        if math.isfinite(y[1]):
            out.append(py <= const(y[1], ctx))
    return out
