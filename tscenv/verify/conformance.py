"""With a spec: the library's actors, limits, heading intervals, road and encoding are the spec's.

``tscenv verify --spec`` checks every trajectory against the spec's vehicle parameters and heading
intervals (``tscenv.verify.checker``), not against the ones the file records, so raising a limit
or widening an interval in the file hides nothing. This module says which limits those are, and
fails a scenario whose record differs from the spec, naming each difference: the actors (names,
static or moving, a static one's pose), their parameters and heading intervals, the road, the
degree, the slice duration and the encoding fields (``continuity``, ``steering_rate_max_deg``,
``key_margin``).

The encoding does not use a spec's heading interval exactly (``docs/encoding.md``, heading
intervals): it turns a slice's frame about an exact rational rotation up to ``ROTATION_SHIFT``
away from the interval's centre; a straight interval's heading becomes that rotation's angle,
and a curved interval's deviation eta grows by the shift (so that it still covers the interval)
and by ``CURVED_WIDENING``. One end of a curved interval therefore moves out by up to twice the
shift plus the widening. These bounds are restated here, apart from the encoding; a recorded
interval may exceed the spec's by at most them, and so may the headings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario
from tscenv.spec.scenario import ActorSpec, ScenarioSpec
from tscenv.spec.vehicle import HeadingInterval, VehicleParams
from tscenv.verify.report import RecordFailure
from tscenv.verify.sampling import FloatArray

ROTATION_SHIFT = 1e-7
""" Largest angle between a spec interval's centre and the rotation the encoding turns it about
[rad] (5.7e-6 deg) """
CURVED_WIDENING = 1e-7 + 1e-12
""" Widening of a curved interval's eta beyond covering the spec's [rad]: the slack that keeps the
interval inside its cone after tan(eta) is rounded down, plus a float margin """
CURVED_HEADING_SLACK = 2 * ROTATION_SHIFT + CURVED_WIDENING
""" How far a curved slice's headings may lie outside the spec's interval [rad] (1.72e-5 deg) """
STRAIGHT_HEADING_SLACK = ROTATION_SHIFT
""" How far a straight slice's heading may lie from the spec's [rad] (5.7e-6 deg) """
MATCH_TOLERANCE = 1e-12
""" Float noise of a recorded interval's ends, beyond the slack [rad] (degrees and back) """
PARAM_TOLERANCE = 1e-12
""" Relative difference up to which a recorded number is the spec's (unit conversions) """
POSE_TOLERANCE = 1e-9
""" Distance up to which a static actor stands where the spec puts it, relative to max(1, |x|) """


def heading_slack(interval: HeadingInterval) -> float:
    """How far the encoding lets headings exceed ``interval`` at either end [rad] (module doc)."""
    return STRAIGHT_HEADING_SLACK if interval.is_straight else CURVED_HEADING_SLACK


def spec_params(spec: ScenarioSpec, name: str, traj: ActorTrajectory) -> VehicleParams:
    """The limits to check actor ``name`` with: the spec's, or the file's if the spec lacks it."""
    actor = _actor(spec, name)
    return traj.params if actor is None else actor.params


def spec_intervals(actor: ActorSpec, traj: ActorTrajectory) -> FloatArray:
    """Per slice, the spec interval its recorded one stands for, widened by the slack, (N, 2) [rad].

    That is the spec's interval nearest to the recorded one (the largest distance of their ends
    the least): the one it is when the record is right, within the slack; a wrong record is a
    ``spec_headings`` failure of :func:`conformance_failures`.
    """
    out = np.empty((len(traj.slices), 2))
    for i, curve in enumerate(traj.slices):
        chosen = _nearest(actor.intervals, curve.heading_interval_deg)
        slack = heading_slack(chosen)
        out[i] = (chosen.lo - slack, chosen.hi + slack)
    return out


def conformance_failures(spec: ScenarioSpec, sc: ConcreteScenario) -> list[RecordFailure]:
    """Every difference between what ``sc`` records and what ``spec`` states (module doc)."""
    where = _spec_name(spec)
    out = _actor_set_failures(spec, sc, where)
    for actor in spec.actors:
        if actor.name in sc.actors:
            out += _actor_failures(actor, sc.actors[actor.name], where)
    out += _road_failures(spec, sc.road, where)
    out += _encoding_failures(spec, sc, where)
    return out


def _actor_set_failures(
    spec: ScenarioSpec, sc: ConcreteScenario, where: str
) -> list[RecordFailure]:
    """The failure of a scenario that lacks an actor of the spec or has one it has not."""
    names = [a.name for a in spec.actors]
    missing = [n for n in names if n not in sc.actors]
    unknown = [n for n in sc.actors if n not in names]
    if not (missing or unknown):
        return []
    return [
        RecordFailure(
            check="spec_actors",
            message=f"the scenario {' and '.join(_mismatch_parts(missing, unknown))} "
            f"(actors of {where}: "
            f"{', '.join(names)}); verify the library against the spec it was sampled from",
        )
    ]


def _mismatch_parts(missing: Sequence[str], unknown: Sequence[str]) -> list[str]:
    """The clauses of the message: the actors the scenario lacks, and those it has in excess."""
    parts = [f"lacks {', '.join(missing)}"] if missing else []
    parts += [f"has {', '.join(unknown)}, which the spec has not"] if unknown else []
    return parts


def _actor_failures(actor: ActorSpec, traj: ActorTrajectory, where: str) -> list[RecordFailure]:
    static = actor.static is not None
    if traj.static != static:
        moving, parked = ("moves", "static") if static else ("is static", "moving")
        return [
            RecordFailure(
                check="spec_actors",
                message=f"the actor {moving} in the scenario but is {parked} in {where}",
                actor=actor.name,
            )
        ]
    out = [
        RecordFailure(
            check="spec_params",
            message=f"{key} is {ours!r} in the scenario, {theirs!r} in {where}; its trajectory "
            "is checked against the spec's value",
            actor=actor.name,
        )
        for key, ours, theirs in _differences(
            traj.params.to_json_dict(), actor.params.to_json_dict()
        )
    ]
    if actor.static is not None:
        pose = actor.static
        scale = POSE_TOLERANCE * max(1.0, abs(pose.x), abs(pose.y))
        points = traj.control_points()
        off = float(np.max(np.hypot(points[..., 0] - pose.x, points[..., 1] - pose.y)))
        if off > scale:
            out.append(
                RecordFailure(
                    check="spec_actors",
                    message=f"stands up to {off:.6g} m from ({pose.x:g}, {pose.y:g}), where "
                    f"{where} puts it",
                    actor=actor.name,
                )
            )
        return out
    return out + _interval_failures(actor, traj, where)


def _interval_failures(actor: ActorSpec, traj: ActorTrajectory, where: str) -> list[RecordFailure]:
    """The recorded heading intervals (the actor's set, each slice's) are the spec's, widened."""
    return _set_failures(actor, traj, where) + _slice_interval_failures(actor, traj)


def _set_failures(actor: ActorSpec, traj: ActorTrajectory, where: str) -> list[RecordFailure]:
    """The recorded interval set has the spec's number of intervals, each the spec's, widened."""
    if traj.intervals_deg and len(traj.intervals_deg) != len(actor.intervals):
        spec_set = [f"[{lo:g}, {hi:g}]" for lo, hi in (iv.degrees() for iv in actor.intervals)]
        return [
            RecordFailure(
                check="spec_headings",
                message=f"{len(traj.intervals_deg)} heading intervals recorded, "
                f"{len(actor.intervals)} in {where} ({', '.join(spec_set)} deg)",
                actor=actor.name,
            )
        ]
    out = []
    for k, (recorded, interval) in enumerate(
        zip(traj.intervals_deg, actor.intervals, strict=False)
    ):
        excess = _excess(interval, recorded)
        if excess is not None:
            out.append(_wide(actor.name, f"heading interval {k}", recorded, interval, excess))
    return out


def _slice_interval_failures(actor: ActorSpec, traj: ActorTrajectory) -> list[RecordFailure]:
    """The first slice whose recorded interval is not the spec's nearest, widened (and how many)."""
    bad = []
    for i, curve in enumerate(traj.slices):
        chosen = _nearest(actor.intervals, curve.heading_interval_deg)
        excess = _excess(chosen, curve.heading_interval_deg)
        if excess is not None:
            bad.append((i, curve.heading_interval_deg, chosen, excess))
    if not bad:
        return []
    i, recorded, chosen, excess = bad[0]
    more = f" (and {len(bad) - 1} more slices)" if len(bad) > 1 else ""
    failure = _wide(actor.name, f"slice {i}'s heading interval", recorded, chosen, excess)
    return [RecordFailure(check=failure.check, message=failure.message + more, actor=actor.name)]


def _excess(interval: HeadingInterval, recorded: tuple[float, float]) -> float | None:
    """How far the recorded interval's ends lie beyond ``interval``'s slack [rad], or None."""
    lo, hi = math.radians(recorded[0]), math.radians(recorded[1])
    distance = max(abs(lo - interval.lo), abs(hi - interval.hi))
    limit = heading_slack(interval) + MATCH_TOLERANCE
    return distance if distance > limit else None


def _wide(
    name: str, what: str, recorded: tuple[float, float], interval: HeadingInterval, excess: float
) -> RecordFailure:
    lo, hi = interval.degrees()
    slack = math.degrees(heading_slack(interval))
    return RecordFailure(
        check="spec_headings",
        message=f"{what} [{recorded[0]!r}, {recorded[1]!r}] deg is not the spec's nearest "
        f"[{lo:g}, {hi:g}] deg: an end lies {math.degrees(excess):.6g} deg from it, the "
        f"encoding moves an end by at most {slack:.3g} deg; the headings are checked against the "
        "spec's interval",
        actor=name,
    )


def _road_failures(spec: ScenarioSpec, road: Mapping[str, Any], where: str) -> list[RecordFailure]:
    if not road:
        return []  # no road at all is a ``road`` failure of tscenv.verify.records
    return [
        RecordFailure(
            check="spec_road",
            message=f"road.{key} is {_shown(ours)} in the scenario, {_shown(theirs)} in {where}",
        )
        for key, ours, theirs in _differences(road, spec.road.to_json_dict())
    ]


def _encoding_failures(spec: ScenarioSpec, sc: ConcreteScenario, where: str) -> list[RecordFailure]:
    enc = spec.encoding
    rate = None if enc.steering_rate_max is None else math.degrees(enc.steering_rate_max)
    stated: dict[str, Any] = {
        "degree": (sc.degree, enc.degree),
        "slice_duration": (sc.slice_duration, spec.time.slice_duration),
        "continuity": (sc.extra.get("continuity", "C1"), enc.continuity),
        "steering_rate_max_deg": (sc.extra.get("steering_rate_max_deg"), rate),
    }
    if "key_margin" in sc.extra:
        stated["key_margin"] = (sc.extra["key_margin"], enc.key_margin)
    return [
        RecordFailure(
            check="spec_encoding",
            message=f"{key} is {_shown(ours)} in the scenario, {_shown(theirs)} in {where}",
        )
        for key, (ours, theirs) in stated.items()
        if not _same(ours, theirs)
    ]


def _differences(ours: Mapping[str, Any], theirs: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """(key, ours, theirs) for every key whose values differ (a missing one is None), sorted."""
    keys = sorted(set(ours) | set(theirs))
    return [(k, ours.get(k), theirs.get(k)) for k in keys if not _same(ours.get(k), theirs.get(k))]


def _same(a: Any, b: Any) -> bool:
    """Equal JSON values; numbers up to ``PARAM_TOLERANCE`` relative."""
    numbers = (int, float)
    if isinstance(a, numbers) and isinstance(b, numbers):
        return _same_number(a, b)
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return not _differences(a, b)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _same_number(a: float, b: float) -> bool:
    """Equal JSON numbers: booleans only the same one, others up to ``PARAM_TOLERANCE``."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    return math.isclose(a, b, rel_tol=PARAM_TOLERANCE, abs_tol=0.0)


def _nearest(
    intervals: Sequence[HeadingInterval], recorded: tuple[float, float]
) -> HeadingInterval:
    lo, hi = math.radians(recorded[0]), math.radians(recorded[1])
    return min(intervals, key=lambda iv: max(abs(lo - iv.lo), abs(hi - iv.hi)))


def _actor(spec: ScenarioSpec, name: str) -> ActorSpec | None:
    return next((a for a in spec.actors if a.name == name), None)


def _spec_name(spec: ScenarioSpec) -> str:
    return f"the spec {spec.name!r}" + (f" ({spec.source})" if spec.source else "")


def _shown(value: Any) -> str:
    """A recorded value for a message: missing, or JSON-like and short."""
    if value is None:
        return "missing"
    text = repr(value)
    return text if len(text) <= 60 else text[:50] + "..."


__all__ = [
    "CURVED_HEADING_SLACK",
    "STRAIGHT_HEADING_SLACK",
    "conformance_failures",
    "heading_slack",
    "spec_intervals",
    "spec_params",
]
