"""Single-track dynamics checks on the samples of one actor, and continuity at slice boundaries.

Checked at every sample (paper Definition 2, with the limits of the actor's ``VehicleParams``):
speed against ``v_max`` (``v_max_reverse`` on reverse slices); the heading, the direction of the
velocity (+ pi on reverse slices), inside the slice's heading interval, reported as ``direction``
when the motion would fit the opposite reverse flag (and, with a spec, inside the spec's interval
plus the encoding's slack: :func:`check_spec_headings`); |curvature| <= tan(max_steering) / L;
lateral acceleration |k| v^2 <= a_lat_max; d(speed)/dt in [a_min, a_max]. At every boundary: C0
and C1 continuity, no change of the reverse flag while moving, and no change of heading while
standing still (the model cannot turn on the spot). A static actor must not move at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tscenv.verify.config import VerifyConfig
from tscenv.verify.report import Violation
from tscenv.verify.sampling import (
    ActorSamples,
    FloatArray,
    derivative_points,
    evaluate_curves,
    wrap_angle,
)

RATIO_QUANTITIES = ("speed", "heading", "curvature", "lateral_acceleration", "acceleration")
""" Quantities whose largest value / limit ratio a report shows """


@dataclass(slots=True, kw_only=True)
class ActorCheck:
    """What the checks found on one actor."""

    violations: list[Violation] = field(default_factory=list)
    """ One record per actor, slice and quantity (the worst sample) """
    max_ratio: dict[str, float] = field(default_factory=dict)
    """ Largest value / limit per quantity, after subtracting the numeric tolerance """


def check_actor(samples: ActorSamples, config: VerifyConfig) -> ActorCheck:
    """Run every per-sample and per-boundary check on one actor."""
    result = ActorCheck()
    _check_samples(samples, config, result)
    _check_boundaries(samples, config, result)
    if samples.static:
        _check_static(samples, config, result)
    return result


def _check_samples(samples: ActorSamples, config: VerifyConfig, out: ActorCheck) -> None:
    p, rtol = samples.params, config.rel_tol
    _, dv, da = config.noise(samples.points, samples.duration)
    vtol, atol = dv[:, None], da[:, None]  # per slice, broadcast over its samples
    vel, acc = samples.velocity, samples.acceleration
    speed = samples.speed
    moving = speed > config.min_speed
    v = np.where(moving, speed, 1.0)  # a safe divisor; results at stopped samples are masked
    acc_norm = np.hypot(acc[..., 0], acc[..., 1])
    shape = speed.shape
    rev = np.broadcast_to(samples.reverse[:, None], shape)

    v_limit = np.where(rev, p.v_max_reverse, p.v_max)
    _record(out, samples, "speed", speed, v_limit, vtol, np.ones(shape, dtype=bool), rtol)

    dev, flipped, eta, heading_tol = _heading_deviation(samples, samples.interval, config)
    fits_flipped = flipped - heading_tol <= eta * (1 + rtol)
    _record(out, samples, "heading", dev, eta, heading_tol, moving & ~fits_flipped, rtol)
    _record(out, samples, "direction", dev, eta, heading_tol, moving & fits_flipped, rtol)
    wide = moving & (eta > 0)  # the heading margin |theta - centre| / eta needs eta > 0
    if wide.any():
        certain = np.maximum(dev - heading_tol, 0.0)[wide] / eta[wide]
        out.max_ratio["heading"] = max(out.max_ratio.get("heading", 0.0), float(certain.max()))

    cross = np.abs(vel[..., 0] * acc[..., 1] - vel[..., 1] * acc[..., 0])
    k = cross / v**3
    k_tol = _curvature_tol(v, acc_norm, k, vtol, atol, config)
    _record(out, samples, "curvature", k, p.max_curvature, k_tol, moving, rtol)

    lat = cross / v
    lat_tol = atol + (acc_norm + lat) * vtol / v
    _record(out, samples, "lateral_acceleration", lat, p.a_lat_max, lat_tol, moving, rtol)

    tangential = np.sum(vel * acc, axis=-1) / v
    tan_tol = atol + (acc_norm + np.abs(tangential)) * vtol / v
    speeding_up = moving & (tangential > 0)
    _record(out, samples, "acceleration", tangential, p.a_max, tan_tol, speeding_up, rtol)
    # Braking is compared as negated values: -a <= -a_min.
    braking = moving & (tangential <= 0)
    _record(out, samples, "braking", -tangential, -p.a_min, tan_tol, braking, rtol, sign=-1.0)
    # At a standstill the direction of travel is unknown; the magnitude must fit either limit.
    stop_limit = max(p.a_max, -p.a_min)
    _record(out, samples, "acceleration", acc_norm, stop_limit, atol, ~moving, rtol)
    out.max_ratio["acceleration"] = max(
        out.max_ratio.pop("acceleration", 0.0), out.max_ratio.pop("braking", 0.0)
    )


def check_spec_headings(
    samples: ActorSamples, interval: FloatArray, config: VerifyConfig
) -> list[Violation]:
    """The heading of motion inside the given interval of its slice, wherever the actor moves.

    For the spec's heading intervals, widened by the encoding's slack
    (``tscenv.verify.conformance``); reported as ``heading_spec``, with the same tolerance as the
    check against the recorded intervals.

    Args:
        samples: The actor's samples.
        interval: Per slice, the interval [lo, hi] the heading must lie in, (N, 2) [rad].
        config: Tolerances.
    """
    dev, _, eta, tol = _heading_deviation(samples, interval, config)
    out = ActorCheck()
    moving = samples.speed > config.min_speed
    _record(out, samples, "heading_spec", dev, eta, tol, moving, config.rel_tol)
    return out.violations


def _heading_deviation(
    samples: ActorSamples, interval: FloatArray, config: VerifyConfig
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per sample: |heading - centre|, |heading + pi - centre|, eta, and the heading's tolerance.

    ``interval`` holds one [lo, hi] per slice, (N, 2) [rad]; the tolerance is ``heading_tol +
    dv / |v|`` (``VerifyConfig``), meaningful where the actor moves.
    """
    _, dv, _ = config.noise(samples.points, samples.duration)
    speed = samples.speed
    v = np.where(speed > config.min_speed, speed, 1.0)  # a safe divisor, as in _check_samples
    lo, hi = interval[:, :1], interval[:, 1:]
    centre = np.broadcast_to((lo + hi) / 2, speed.shape)
    eta = np.broadcast_to((hi - lo) / 2, speed.shape)
    heading = samples.motion_heading()
    dev = np.abs(wrap_angle(heading - centre))
    flipped = np.abs(wrap_angle(heading + math.pi - centre))
    return dev, flipped, eta, config.heading_tol + dv[:, None] / v


def _record(
    out: ActorCheck,
    samples: ActorSamples,
    quantity: str,
    value: FloatArray,
    limit: FloatArray | float,
    tol: FloatArray | float,
    mask: NDArray[np.bool_],
    rtol: float,
    *,
    sign: float = 1.0,
) -> None:
    """Flag ``value > limit (1 + rtol) + tol`` where ``mask``; keep the max ratio per quantity."""
    shape = value.shape
    limit_arr = np.broadcast_to(np.asarray(limit, dtype=np.float64), shape)
    tol_arr = np.broadcast_to(np.asarray(tol, dtype=np.float64), shape)
    certain = np.maximum(value - tol_arr, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(limit_arr > 0, certain / limit_arr, np.where(certain > 0, np.inf, 0.0))
    if (quantity in RATIO_QUANTITIES and quantity != "heading") or quantity == "braking":
        best = float(np.max(ratio[mask])) if mask.any() else 0.0
        out.max_ratio[quantity] = max(out.max_ratio.get(quantity, 0.0), best)
    excess = np.where(mask, value - tol_arr - limit_arr * (1.0 + rtol), -np.inf)
    name = "acceleration" if quantity == "braking" else quantity
    for i in np.flatnonzero(np.any(excess > 0, axis=1)):
        j = int(np.argmax(excess[i]))
        first = int(np.argmax(excess[i] > 0))
        out.violations.append(
            Violation(
                actor=samples.name,
                slice=int(i),
                time=float(samples.t[i, first]),
                quantity=name,
                value=sign * float(value[i, j]),
                limit=sign * float(limit_arr[i, j]),
                count=int(np.sum(excess[i] > 0)),
            )
        )


def _check_boundaries(samples: ActorSamples, config: VerifyConfig, out: ActorCheck) -> None:
    """C0 and C1 at every slice boundary, and the direction and heading where the actor stands."""
    speed = samples.speed
    dp, dv, _ = config.noise(samples.points, samples.duration)
    for i in range(samples.points.shape[0] - 1):
        time = float(samples.t[i + 1, 0])
        out.violations += _continuity(samples, i, time, dp, dv, config.rel_tol)
        out.violations += _direction(samples, speed, i, time, config)


def _continuity(
    samples: ActorSamples, i: int, time: float, dp: FloatArray, dv: FloatArray, rtol: float
) -> list[Violation]:
    """Positions (C0) and velocities (C1) at the boundary after slice i agree within the noise."""
    out: list[Violation] = []
    end, start = samples.points[i, -1], samples.points[i + 1, 0]
    gap = float(np.hypot(*(end - start)))
    if gap > 2.0 * max(dp[i], dp[i + 1]):
        out.append(_boundary(samples, i, time, "continuity_c0", gap, 0.0))
    v_end, v_start = samples.velocity[i, -1], samples.velocity[i + 1, 0]
    jump = float(np.hypot(*(v_end - v_start)))
    if jump > 2.0 * max(dv[i], dv[i + 1]) + rtol * float(np.hypot(*v_end)):
        out.append(_boundary(samples, i, time, "continuity_c1", jump, 0.0))
    return out


def _direction(
    samples: ActorSamples, speed: FloatArray, i: int, time: float, config: VerifyConfig
) -> list[Violation]:
    """At the boundary after slice i: no reverse flip while moving, no turn while standing."""
    boundary_speed = max(float(speed[i, -1]), float(speed[i + 1, 0]))
    if boundary_speed > config.min_speed:
        if samples.reverse[i] != samples.reverse[i + 1]:
            return [_boundary(samples, i, time, "direction_flip", boundary_speed, config.min_speed)]
        return []
    left = _standstill_heading(samples, i, at_end=True, config=config)
    right = _standstill_heading(samples, i + 1, at_end=False, config=config)
    if left is not None and right is not None:
        turn = abs(float(wrap_angle(np.asarray(left[0] - right[0]))))
        if turn > config.heading_tol + left[1] + right[1]:
            return [_boundary(samples, i, time, "standstill_turn", turn, 0.0)]
    return []


def check_c2(samples: ActorSamples, config: VerifyConfig) -> list[Violation]:
    """C2 at every slice boundary: equal accelerations, hence equal curvature and steering.

    For scenarios that claim ``continuity: C2``; the steering angle atan(L kappa) is compared
    on both sides wherever the actor moves, so a kink in steering is reported by name.
    """
    out: list[Violation] = []
    rtol = config.rel_tol
    acc, vel = samples.acceleration, samples.velocity
    wheelbase = samples.params.wheelbase
    _, dv, da = config.noise(samples.points, samples.duration)
    for i in range(samples.points.shape[0] - 1):
        time = float(samples.t[i + 1, 0])
        a_end, a_start = acc[i, -1], acc[i + 1, 0]
        jump = float(np.hypot(*(a_end - a_start)))
        scale = max(1.0, float(np.hypot(*a_end)))
        if jump > 2.0 * max(da[i], da[i + 1]) + rtol * scale:
            out.append(_boundary(samples, i, time, "continuity_c2", jump, 0.0))
        speed = float(np.hypot(*vel[i, -1]))
        if speed > config.min_speed:
            left = _steering(vel[i, -1], a_end, wheelbase)
            right = _steering(vel[i + 1, 0], a_start, wheelbase)
            # Each side's steering atan(L k) is trusted to L times its curvature's tolerance.
            tol = wheelbase * (
                _side_curvature_tol(vel[i, -1], a_end, dv[i], da[i], config)
                + _side_curvature_tol(vel[i + 1, 0], a_start, dv[i + 1], da[i + 1], config)
            )
            if abs(left - right) > config.heading_tol + rtol + tol:
                out.append(_boundary(samples, i, time, "steering_jump", abs(left - right), 0.0))
    return out


def check_steering_rate(
    samples: ActorSamples, limit: float, slice_duration: float, config: VerifyConfig
) -> tuple[list[Violation], float]:
    """|d(steering)/dt| <= ``limit`` [rad/s] at every sample where the actor moves.

    The rate is computed exactly from the spline, not by differences: with v, a, j the first
    three time derivatives of the rear-axle path, kappa = (v x a) / |v|^3,
    d kappa / dt = (v x j) / |v|^3 - 3 (v x a)(v . a) / |v|^5, and
    d delta / dt = L (d kappa / dt) / (1 + L^2 kappa^2). Returns the violations and the largest
    rate / limit.
    """
    n = samples.points.shape[-2] - 1
    if n < 3:
        jerk = np.zeros_like(samples.acceleration)
    else:
        third = derivative_points(derivative_points(derivative_points(samples.points)))
        s = np.linspace(0.0, 1.0, samples.t.shape[1])
        jerk = evaluate_curves(third, s) / slice_duration**3
    v, a = samples.velocity, samples.acceleration
    speed = np.hypot(v[..., 0], v[..., 1])
    moving = speed > config.min_speed
    safe = np.where(moving, speed, 1.0)
    cross_va = v[..., 0] * a[..., 1] - v[..., 1] * a[..., 0]
    cross_vj = v[..., 0] * jerk[..., 1] - v[..., 1] * jerk[..., 0]
    dot_va = v[..., 0] * a[..., 0] + v[..., 1] * a[..., 1]
    kappa = cross_va / safe**3
    dkappa = cross_vj / safe**3 - 3 * cross_va * dot_va / safe**5
    wheelbase = samples.params.wheelbase
    rate = np.where(moving, np.abs(wheelbase * dkappa / (1 + (wheelbase * kappa) ** 2)), 0.0)
    out: list[Violation] = []
    bad = rate > limit * (1 + config.rel_tol) + config.heading_tol
    for i in np.unique(np.nonzero(bad)[0]):
        j = int(np.argmax(np.where(bad[i], rate[i], -1.0)))
        out.append(
            Violation(
                actor=samples.name,
                slice=int(i),
                time=float(samples.t[i, j]),
                quantity="steering_rate",
                value=float(rate[i, j]),
                limit=limit,
                count=int(np.count_nonzero(bad[i])),
            )
        )
    return out, float(rate.max() / limit) if rate.size else 0.0


def _curvature_tol(
    speed: FloatArray | float,
    acc: FloatArray | float,
    k: FloatArray | float,
    vtol: FloatArray | float,
    atol: FloatArray | float,
    config: VerifyConfig,
) -> Any:
    """The tolerance of a curvature k = cross(v, a) / |v|^3, as ``VerifyConfig`` propagates it.

    ``speed`` is |v|, ``acc`` |a|, ``vtol`` and ``atol`` the tolerances of v and a (arrays
    broadcast, or floats).
    """
    return config.curvature_tol + (acc * vtol + speed * atol) / speed**3 + 3 * k * vtol / speed


def _side_curvature_tol(
    v: FloatArray, a: FloatArray, vtol: float, atol: float, config: VerifyConfig
) -> float:
    """:func:`_curvature_tol` at one sample's velocity ``v`` and acceleration ``a``."""
    speed = float(np.hypot(*v))
    k = abs(float(v[0] * a[1] - v[1] * a[0])) / speed**3
    return float(_curvature_tol(speed, float(np.hypot(*a)), k, vtol, atol, config))


def _steering(v: FloatArray, a: FloatArray, wheelbase: float) -> float:
    """Steering angle atan(L kappa) of the rear-axle path at velocity ``v``, acceleration ``a``."""
    speed = float(np.hypot(*v))
    kappa = float(v[0] * a[1] - v[1] * a[0]) / speed**3
    return math.atan(wheelbase * kappa)


def _boundary(
    samples: ActorSamples, i: int, time: float, quantity: str, value: float, limit: float
) -> Violation:
    """A boundary violation, recorded on the slice that starts there."""
    return Violation(
        actor=samples.name, slice=i + 1, time=time, quantity=quantity, value=value, limit=limit
    )


def _standstill_heading(
    samples: ActorSamples, i: int, *, at_end: bool, config: VerifyConfig
) -> tuple[float, float] | None:
    """Heading of a stopped vehicle at the start or end of slice i, with its tolerance [rad].

    A single-angle heading interval gives it directly. Otherwise it is the limit of the heading
    of motion: near a zero of p' at s0, p'(s) ~ p^(m)(s0) (s - s0)^(m - 1) / (m - 1)! for the
    first derivative order m >= 2 that does not vanish, so the direction of travel after s0 is
    that of p^(m)(s0) and before s0 that times (-1)^(m - 1). None if the slice never moves.
    """
    lo, hi = samples.interval[i]
    if lo == hi:
        return float(lo), 0.0
    d = derivative_points(samples.points[i])
    for m in range(2, samples.points.shape[1]):
        d = derivative_points(d)
        value = d[-1] if at_end else d[0]
        size = float(np.hypot(*value))
        noise = float(config.noise(samples.points[i : i + 1], samples.duration)[0][0]) * 2**m
        if size > noise:
            direction = value * ((-1.0) ** (m - 1) if at_end else 1.0)
            flip = math.pi if samples.reverse[i] else 0.0
            return math.atan2(direction[1], direction[0]) + flip, noise / size
    return None


def _check_static(samples: ActorSamples, config: VerifyConfig, out: ActorCheck) -> None:
    anchor = samples.points[0, 0]
    moved = np.hypot(*(samples.points - anchor).transpose(2, 0, 1)).max(axis=1)
    dp, _, _ = config.noise(samples.points, samples.duration)
    for i in np.flatnonzero(moved > 2.0 * dp):
        out.violations.append(
            Violation(
                actor=samples.name,
                slice=int(i),
                time=float(samples.t[i, 0]),
                quantity="static_motion",
                value=float(moved[i]),
                limit=0.0,
            )
        )
