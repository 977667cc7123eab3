"""The rejection-sampling peers of ``benchmarks.peers``: random overtakings and left turns.

Each peer maps a seeded random generator and the scenario to one run, the actors' states every
``DT`` seconds in the judge's reference (rear axle, scenario frame); ``benchmarks.peers``
describes them and judges their runs. :func:`generators` returns a scenario's peers by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle
from numpy.typing import NDArray

from tscenv.replay.frame import pose_from_hw, pose_to_hw
from tscenv.replay.road import build_road
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import Speed
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.states import SampledActor

DT = 0.1
""" Sample and integration step of the peers, and highway-env's simulation step [s] """

FloatArray = NDArray[np.float64]
Actors = dict[str, SampledActor]
Make = Callable[[np.random.Generator, ScenarioSpec], Actors]


def simulate(
    params: VehicleParams,
    x: float,
    y: float,
    v: float,
    steering: np.ndarray,
    acceleration: np.ndarray,
    duration: float,
    heading: float = 0.0,
) -> SampledActor:
    """Integrate the rear-axle single-track model with inputs held for 1 s each (Euler, DT)."""
    n = round(duration / DT) + 1
    xs, ys, hs, vs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    h = heading
    for j in range(n):
        xs[j], ys[j], hs[j], vs[j] = x, y, h, v
        k = min(int(j * DT), len(steering) - 1)
        x += v * math.cos(h) * DT
        y += v * math.sin(h) * DT
        h += v * math.tan(steering[k]) / params.wheelbase * DT
        v = min(max(v + acceleration[k] * DT, 0.0), params.v_max)
    return SampledActor.of(params, t=np.arange(n) * DT, x=xs, y=ys, heading=hs, speed=vs)


def naive(rng: np.random.Generator, spec: ScenarioSpec) -> dict[str, SampledActor]:
    """Peer (a): random initial states and random piecewise-constant inputs within the limits."""
    duration = spec.time.max_slices * spec.time.slice_duration
    seconds = int(duration) + 1
    out = {}
    for name, x0 in (("ego", 20.0), ("other", 20.0 + rng.uniform(5.0, 60.0))):
        p = next(a.params for a in spec.actors if a.name == name)
        steering = rng.uniform(-p.max_steering, p.max_steering, seconds)
        acceleration = rng.uniform(p.a_min, p.a_max, seconds)
        y0 = -1.5 + rng.uniform(-0.5, 0.5)
        out[name] = simulate(p, x0, y0, rng.uniform(5.0, 25.0), steering, acceleration, duration)
    return out


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return np.asarray(u * u * u * (10 - 15 * u + 6 * u * u), dtype=np.float64)


def strong(rng: np.random.Generator, spec: ScenarioSpec) -> dict[str, SampledActor]:
    """Peer (b): a parameterised overtaking with random speeds, gap, times and durations."""
    duration = spec.time.max_slices * spec.time.slice_duration
    t = np.arange(round(duration / DT) + 1) * DT
    ego_p = next(a.params for a in spec.actors if a.name == "ego")
    other_p = next(a.params for a in spec.actors if a.name == "other")
    v_other = rng.uniform(8.0, 20.0)
    gap = rng.uniform(8.0, 40.0)
    v_ego = rng.uniform(max(5.0, v_other - 3.0), v_other + 1.0)
    t_acc, acc = rng.uniform(0.0, 10.0), rng.uniform(0.3, ego_p.a_max)
    v_target = min(ego_p.v_max, v_other + rng.uniform(3.0, 12.0))
    speed = np.minimum(v_ego + acc * np.clip(t - t_acc, 0.0, None), max(v_ego, v_target))
    x_ego = 20.0 + np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * DT)])
    t1, d1 = rng.uniform(2.0, 20.0), rng.uniform(2.0, 7.0)
    t2, d2 = t1 + d1 + rng.uniform(1.0, 15.0), rng.uniform(2.0, 7.0)
    y_ego = -1.5 + 3.0 * (_smoothstep((t - t1) / d1) - _smoothstep((t - t2) / d2))
    dx, dy = np.gradient(x_ego, DT), np.gradient(y_ego, DT)
    ego = SampledActor.of(
        ego_p, t=t, x=x_ego, y=y_ego, heading=np.arctan2(dy, dx), speed=np.hypot(dx, dy)
    )
    x_other = 20.0 + ego_p.wheelbase + ego_p.front_overhang + other_p.rear_overhang + gap
    other = SampledActor.of(
        other_p, t=t, x=x_other + v_other * t, y=np.full_like(t, -1.5), heading=0.0, speed=v_other
    )
    return {"ego": ego, "other": other}


def _params(spec: ScenarioSpec, name: str) -> VehicleParams:
    return next(a.params for a in spec.actors if a.name == name)


def speed_range(spec: ScenarioSpec, actor: str) -> tuple[float, float]:
    """Return the ``speed(ACTOR, lo, hi)`` bounds of the spec's ``always`` list [m/s]."""
    lo, hi = 0.0, _params(spec, actor).v_max
    for f in spec.always:
        if isinstance(f, Speed) and f.actor == actor:
            lo, hi = max(lo, f.lo), min(hi, f.hi)
    return lo, hi


SHIPPED: dict[str, float] = {}
""" The shipped IDM/MOBIL variant overrides none of highway-env's constants """


def tuned_constants(p: VehicleParams, lane_width: float) -> dict[str, float]:
    """Return the IDM/MOBIL and controller constants of the ``tuned`` variant for limits ``p``.

    IDM speeds up at most at ``COMFORT_ACC_MAX``, so that is 0.9 ``a_max``; its command is
    clipped to +-``ACC_MAX``, so that is ``-a_min``; MOBIL's gain threshold shrinks with the
    acceleration scale. The lateral loop y'' = -KP_HEADING y' - KP_HEADING KP_LATERAL y is
    critically damped (KP_HEADING = 4 KP_LATERAL) with natural frequency w, so a lane change
    of one lane width starts with the largest lateral acceleration, w^2 lane_width, set to half
    the limit.
    """
    w = math.sqrt(0.5 * p.a_lat_max / lane_width)
    comfort = 0.9 * p.a_max
    return {
        "COMFORT_ACC_MAX": comfort,
        "COMFORT_ACC_MIN": p.a_min,
        "ACC_MAX": -p.a_min,
        "LANE_CHANGE_MIN_ACC_GAIN": IDMVehicle.LANE_CHANGE_MIN_ACC_GAIN
        * comfort
        / IDMVehicle.COMFORT_ACC_MAX,
        "KP_HEADING": 2.0 * w,
        "KP_LATERAL": w / 2.0,
        "MAX_STEERING_ANGLE": p.max_steering,
    }


class ConstantSpeedVehicle(Vehicle):  # type: ignore[misc]
    """A highway-env vehicle that never acts, so it keeps its lane and speed.

    Its ``target_speed`` is that speed, so that MOBIL predicts its IDM reaction right.
    """

    def __init__(self, road: Any, position: Any, heading: float, speed: float) -> None:
        super().__init__(road, position, heading, speed)
        self.target_speed = speed


def _dimensions(p: VehicleParams) -> dict[str, float]:
    return {"LENGTH": p.length, "WIDTH": p.width}


def idm(rng: np.random.Generator, spec: ScenarioSpec, constants: dict[str, float]) -> Actors:
    """Peer (b), IDM/MOBIL: highway-env's IDM ego with ``constants``, overtaking at random.

    The ego's class is ``IDMVehicle`` with ``constants``, the spec's body dimensions and a random
    politeness; it starts at ego.x@0 = 20 in the right lane at a random gap behind the other car
    (a ``ConstantSpeedVehicle``). The road is stepped every DT seconds and sampled at every step:
    rear-axle poses from the body centres (``pose_from_hw``), speeds as highway-env's.
    """
    duration = spec.time.max_slices * spec.time.slice_duration
    ego_p, other_p = _params(spec, "ego"), _params(spec, "other")
    w = spec.road.lane_width
    v_lo, v_hi = speed_range(spec, "other")
    v_other = rng.uniform(v_lo, v_hi)
    gap = rng.uniform(8.0, 40.0)
    v_ego = rng.uniform(max(speed_range(spec, "ego")[0], v_other - 3.0), v_other + 1.0)
    target = rng.uniform(v_other, speed_range(spec, "ego")[1])
    ego_class = type(
        "IDMEgo",
        (IDMVehicle,),
        {**constants, **_dimensions(ego_p), "POLITENESS": rng.uniform(0.0, 1.0)},
    )
    other_class = type("Other", (ConstantSpeedVehicle,), _dimensions(other_p))
    t_back = rng.uniform(0.0, duration)
    road = build_road(spec.road, rng)
    x0, y0 = 20.0, -w / 2.0
    pos, h = pose_to_hw(x0, y0, 0.0, ego_p)
    ego = ego_class(road, pos, heading=h, speed=v_ego, target_speed=target)
    x_other = x0 + ego_p.wheelbase + ego_p.front_overhang + other_p.rear_overhang + gap
    pos, h = pose_to_hw(x_other, y0, 0.0, other_p)
    other = other_class(road, pos, h, v_other)
    road.vehicles = [ego, other]
    right = ego.lane_index
    n = round(duration / DT) + 1
    states = {"ego": np.empty((n, 4)), "other": np.empty((n, 4))}
    for j in range(n):
        for name, v, p in (("ego", ego, ego_p), ("other", other, other_p)):
            states[name][j] = (*pose_from_hw(v.position, v.heading, p), v.speed)
        if j == n - 1:
            break
        passed = states["ego"][j, 0] - ego_p.rear_overhang > states["other"][j, 0] + (
            other_p.wheelbase + other_p.front_overhang
        )
        if ego.enable_lane_change and j * DT >= t_back and passed and ego.lane_index != right:
            ego.target_lane_index = right
            ego.enable_lane_change = False
        road.act()
        road.step(DT)
    t = np.arange(n) * DT
    return {
        name: SampledActor.of(p, t=t, x=s[:, 0], y=s[:, 1], heading=s[:, 2], speed=s[:, 3])
        for (name, s), p in zip(states.items(), (ego_p, other_p), strict=True)
    }


def horizon(spec: ScenarioSpec) -> FloatArray:
    """The sample times of a run over the spec's longest horizon [s]."""
    n = round(spec.time.max_slices * spec.time.slice_duration / DT) + 1
    return np.arange(n, dtype=np.float64) * DT


def naive_left_turn(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (a) of the left turn: random states in the start lanes, random inputs in the limits."""
    w, far = spec.road.lane_width, spec.road.half_width + spec.road.arm_length
    starts = (
        ("ego", rng.uniform(-0.8 * far, -10.0), -w / 2, 0.0),
        ("other", rng.uniform(10.0, 0.8 * far), w / 2, math.pi),
    )
    return _random_inputs(rng, spec, starts)


def _random_inputs(
    rng: np.random.Generator,
    spec: ScenarioSpec,
    starts: tuple[tuple[str, float, float, float], ...],
) -> Actors:
    """Runs of random inputs within the limits, held for 1 s each, from the start poses.

    ``starts`` holds ``(name, x, y, heading)``; each y is moved by up to 0.5 m and each run
    starts at a random speed in the spec's range.
    """
    duration = spec.time.max_slices * spec.time.slice_duration
    seconds = int(duration) + 1
    out = {}
    for name, x0, y0, h0 in starts:
        p = _params(spec, name)
        lo, hi = speed_range(spec, name)
        steering = rng.uniform(-p.max_steering, p.max_steering, seconds)
        acceleration = rng.uniform(p.a_min, p.a_max, seconds)
        y0 += rng.uniform(-0.5, 0.5)
        out[name] = simulate(
            p, x0, y0, rng.uniform(lo, hi), steering, acceleration, duration, heading=h0
        )
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class LeftTurn:
    """The ego's path and speed profile of a parameterised left turn (peers (b) of the left turn).

    The path runs east along the ego's lane centre (``y_lane``), turns left on a quarter circle of
    ``radius`` and runs north along the exit lane's centre (``x_exit``). The speed: ``v0`` until
    ``t_brake``, braking at ``brake`` to a stop, standing until ``t_go``, then speeding up at
    ``acc`` to ``v_turn``, held to the end.
    """

    x0: float
    """ Start, rear-axle x [m] """
    y_lane: float
    """ The approach lane's centre [m] """
    x_exit: float
    """ The exit lane's centre [m] """
    radius: float
    """ Radius of the turn, rear axle [m] """
    v0: float
    """ Approach speed [m/s] """
    t_brake: float
    """ When braking starts [s] """
    brake: float
    """ Braking rate, > 0 [m/s^2] """
    t_go: float
    """ When the ego moves off again, no earlier than it stops [s] """
    acc: float
    """ Rate of speeding up after the stop [m/s^2] """
    v_turn: float
    """ Speed through the turn and beyond [m/s] """

    def speed(self, t: FloatArray) -> FloatArray:
        """The speed at times ``t`` [m/s]."""
        braking = np.maximum(self.v0 - self.brake * np.maximum(t - self.t_brake, 0.0), 0.0)
        return braking + np.minimum(self.acc * np.maximum(t - self.t_go, 0.0), self.v_turn)

    def distance(self, t: FloatArray) -> FloatArray:
        """The distance along the path at times ``t`` (the exact integral of :meth:`speed`) [m]."""
        u = np.clip(t - self.t_brake, 0.0, self.v0 / self.brake)
        approach = self.v0 * np.minimum(t, self.t_brake) + self.v0 * u - self.brake * u * u / 2
        ramp = self.v_turn / self.acc
        g = np.maximum(t - self.t_go, 0.0)
        go = np.where(
            g <= ramp, self.acc * g * g / 2, self.v_turn * ramp / 2 + self.v_turn * (g - ramp)
        )
        return np.asarray(approach + go, dtype=np.float64)

    def pose(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The rear-axle x, y and heading at distance ``s`` along the path [m, m, rad]."""
        r = self.radius
        x_turn = self.x_exit - r
        straight = x_turn - self.x0
        arc = math.pi * r / 2
        phi = np.clip(s - straight, 0.0, arc) / r
        north = np.maximum(s - straight - arc, 0.0)
        x = np.minimum(self.x0 + s, x_turn) + r * np.sin(phi)
        y = self.y_lane + r * (1.0 - np.cos(phi)) + north
        return x, y, phi

    def actor(self, params: VehicleParams, t: FloatArray) -> SampledActor:
        """The ego's samples at times ``t``."""
        x, y, heading = self.pose(self.distance(t))
        return SampledActor.of(params, t=t, x=x, y=y, heading=heading, speed=self.speed(t))


def _left_turn(rng: np.random.Generator, spec: ScenarioSpec, *, reactive: bool) -> Actors:
    """Draw a parameterised left turn (:class:`LeftTurn`) and the oncoming car's run."""
    t = horizon(spec)
    ego_p, other_p = _params(spec, "ego"), _params(spec, "other")
    road = spec.road
    w, h, far = road.lane_width, road.half_width, road.half_width + road.arm_length
    # The oncoming car: a random constant speed from a random start in its lane, both drawn
    # from what keeps it on the road to the end (the west arm ends at -far).
    nose = other_p.wheelbase + other_p.front_overhang
    x_lo, x_hi = h + nose, far - other_p.rear_overhang
    lo, hi = speed_range(spec, "other")
    v_other = rng.uniform(lo, max(lo, min(hi, (x_hi + far - nose) / float(t[-1]))))
    x_other = rng.uniform(max(x_lo, nose - far + v_other * float(t[-1])), x_hi)
    other = SampledActor.of(
        other_p, t=t, x=x_other - v_other * t, y=w / 2, heading=math.pi, speed=v_other
    )
    # The ego: approach at a random speed, stop with its front 0-5 m before the crossing.
    lo, hi = speed_range(spec, "ego")
    v0 = rng.uniform(max(lo, 1.0), hi)
    x_stop = -h - ego_p.wheelbase - ego_p.front_overhang - rng.uniform(0.0, 5.0)
    x0 = rng.uniform(-far + ego_p.rear_overhang, x_stop - 1.0)
    brake = rng.uniform(1.0, -ego_p.a_min)
    # Brake so as to stop at the line (harder if the line is too close for the drawn rate).
    brake = max(brake, v0 * v0 / (2.0 * (x_stop - x0)))
    t_brake = (x_stop - x0 - v0 * v0 / (2.0 * brake)) / v0
    t_stop = t_brake + v0 / brake
    if reactive:
        # Gap acceptance: go once the oncoming car is a random gap past the stop line.
        gap = rng.uniform(10.0, 20.0)
        t_clear = (x_other - (x_stop - gap)) / v_other
        t_go = max(t_stop, t_clear) + rng.uniform(0.0, 2.0)
    else:
        t_go = t_stop + rng.uniform(0.0, 10.0)
    radius = rng.uniform(1.0 / ego_p.max_curvature, 8.0)
    v_turn = rng.uniform(1.0, min(hi, math.sqrt(ego_p.a_lat_max * radius)))
    turn = LeftTurn(
        x0=x0,
        y_lane=-w / 2,
        x_exit=w / 2,
        radius=radius,
        v0=v0,
        t_brake=t_brake,
        brake=brake,
        t_go=t_go,
        acc=rng.uniform(0.3, ego_p.a_max),
        v_turn=v_turn,
    )
    return {"ego": turn.actor(ego_p, t), "other": other}


def strong_left_turn(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (b) of the left turn: approach, stop, wait a random time, turn at random speed."""
    return _left_turn(rng, spec, reactive=False)


def gap_acceptance(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (b) of the left turn, reactive: as strong, but go once the oncoming car has passed."""
    return _left_turn(rng, spec, reactive=True)


def naive_oncoming(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (a) of the oncoming overtaking: random states in the lanes, random inputs in the limits.

    The ego and the slow car start in the right lane heading east, the oncoming car in the left
    lane heading west, up to ``ONCOMING_FAR`` m down the road; speeds in the spec's ranges.
    """
    w = spec.road.lane_width
    other_x = 20.0 + rng.uniform(5.0, 60.0)
    starts = (
        ("ego", 20.0, -w / 2, 0.0),
        ("other", other_x, -w / 2, 0.0),
        ("front", other_x + rng.uniform(10.0, 60.0), -w / 2, 0.0),
        ("oncoming", other_x + rng.uniform(0.0, ONCOMING_FAR), w / 2, math.pi),
    )
    return _random_inputs(rng, spec, starts)


ONCOMING_FAR = 1000.0
""" How far beyond the slow car the naive peer may start the oncoming car [m] """


def _oncoming_car(
    rng: np.random.Generator, spec: ScenarioSpec, t: FloatArray, x_meet: FloatArray
) -> SampledActor:
    """The oncoming car: a random constant speed from a random start in the left lane.

    The start is drawn from what makes it meet the slow car (at ``x_meet(t)``) within the run,
    60 m beyond it at the start (the follow scene's distance) at the nearest, and keeps it on the
    road (whose west end is x = 0) to the end.
    """
    p = _params(spec, "oncoming")
    lo, hi = speed_range(spec, "oncoming")
    v = rng.uniform(lo, hi)
    nose = p.wheelbase + p.front_overhang
    near = max(float(x_meet[0]) + 60.0, v * float(t[-1]) + nose)
    far = max(near, float(x_meet[-1]) + v * float(t[-1]) - 10.0)
    x0 = rng.uniform(near, far)
    w = spec.road.lane_width
    return SampledActor.of(p, t=t, x=x0 - v * t, y=w / 2, heading=math.pi, speed=v)


def strong_oncoming(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (b) of the oncoming overtaking: peer (b)'s overtaking, and an oncoming car.

    The overtaking as :func:`strong` draws it, with the pull-out within the run; the oncoming car
    as :func:`_oncoming_car` draws it, independently.
    """
    run = strong(rng, spec)
    run["front"] = _front_car(rng, spec, run["other"])
    run["oncoming"] = _oncoming_car(rng, spec, run["other"].t, run["other"].x)
    return run


def _front_car(rng: np.random.Generator, spec: ScenarioSpec, other: SampledActor) -> SampledActor:
    """The car ahead of the slow one: a random gap (10-60 m), as fast or up to 2 m/s faster."""
    p = _params(spec, "front")
    lo, hi = speed_range(spec, "front")
    v0 = float(other.speed[0])
    v = rng.uniform(max(lo, v0), max(lo, min(hi, v0 + 2.0)))
    rear = float(_front_of(spec, "other", other.x)[0]) + rng.uniform(10.0, 60.0)
    x = rear + p.rear_overhang + v * other.t
    y = -spec.road.lane_width / 2
    return SampledActor.of(p, t=other.t, x=x, y=y, heading=0.0, speed=v)


def timed_oncoming(rng: np.random.Generator, spec: ScenarioSpec) -> Actors:
    """Peer (b) of the oncoming overtaking, reactive: the ego picks its gaps in the traffic.

    As :func:`strong_oncoming`, but the lane changes are placed from the other cars' runs, as a
    Scenic user's ``require`` would: the ego pulls out at a random time while it is behind the
    slow car and the oncoming car is more than a random distance (40-200 m) ahead, and cuts back
    in at a random time at which its body, over the whole lane change, is clear of the slow car
    behind and of the car ahead (a random margin of 1-10 m each), finishing before the oncoming
    car comes within 20 m. Up to 20 draws of the cars; else the last one's overtaking.
    """
    w = spec.road.lane_width
    ego_p = _params(spec, "ego")
    run = strong(rng, spec)
    for _ in range(20):
        run = strong(rng, spec)
        ego, other = run["ego"], run["other"]
        run["front"] = front = _front_car(rng, spec, other)
        run["oncoming"] = oncoming = _oncoming_car(rng, spec, other.t, other.x)
        t = ego.t
        d1, d2 = rng.uniform(2.0, 7.0), rng.uniform(2.0, 7.0)
        k1, k2 = round(d1 / DT), round(d2 / DT)
        ahead = oncoming.x - ego.x
        margin = rng.uniform(1.0, 10.0)
        rear, front_end = _rear_of(spec, "ego", ego.x), _front_of(spec, "ego", ego.x)
        clear = (rear - _front_of(spec, "other", other.x) > margin) & (
            _rear_of(spec, "front", front.x) - front_end > margin
        )
        starts = np.flatnonzero((ahead > rng.uniform(40.0, 200.0)) & (rear < other.x))
        ends = [
            k for k in range(len(t) - k2) if clear[k : k + k2 + 1].all() and ahead[k + k2] > 20.0
        ]
        starts = starts[starts + k1 < (ends[-1] if ends else 0)]
        if len(starts) and ends:
            s1 = int(rng.choice(starts))
            later = [k for k in ends if k > s1 + k1]
            if later:
                t1, t2 = float(t[s1]), float(t[int(rng.choice(later))])
                y = w * (_smoothstep((t - t1) / d1) - _smoothstep((t - t2) / d2))
                x = _slow_to(ego, t2, float(front.speed[0]), rng.uniform(0.5, -ego_p.a_min))
                dx, dy = np.gradient(x, DT), np.gradient(y - w / 2, DT)
                run["ego"] = SampledActor.of(
                    ego_p, t=t, x=x, y=y - w / 2, heading=np.arctan2(dy, dx), speed=np.hypot(dx, dy)
                )
                return run
    return run


def _slow_to(ego: SampledActor, t0: float, v: float, brake: float) -> FloatArray:
    """The ego's x when from ``t0`` on it brakes at ``brake`` down to ``v`` (if faster) [m]."""
    braking = np.maximum(np.minimum(ego.speed, v), ego.speed - brake * (ego.t - t0))
    speed = np.where(ego.t < t0, ego.speed, braking)
    steps = (speed[1:] + speed[:-1]) / 2 * DT
    return np.asarray(ego.x[0] + np.concatenate([[0.0], np.cumsum(steps)]), dtype=np.float64)


def _front_of(spec: ScenarioSpec, name: str, x: FloatArray) -> FloatArray:
    p = _params(spec, name)
    return np.asarray(x + p.wheelbase + p.front_overhang, dtype=np.float64)


def _rear_of(spec: ScenarioSpec, name: str, x: FloatArray) -> FloatArray:
    return np.asarray(x - _params(spec, name).rear_overhang, dtype=np.float64)


def generators(spec: ScenarioSpec) -> dict[str, Make]:
    """Return the peers of ``spec`` (the bundled overtaking or left turn) by name.

    Overtaking: (a) naive, (b) strong, (b) IDM/MOBIL shipped and tuned. Left turn: (a) naive,
    (b) strong and gap acceptance.

    Raises:
        KeyError: No peers are written for this scenario.
    """
    if spec.name == "left_turn":
        return {
            "naive": naive_left_turn,
            "strong": strong_left_turn,
            "gap-acceptance": gap_acceptance,
        }
    if spec.name == "overtake_oncoming":
        return {"naive": naive_oncoming, "strong": strong_oncoming, "timed": timed_oncoming}
    if spec.name != "overtake":
        raise KeyError(
            f"no peers for scenario {spec.name!r}; they exist for: overtake, left_turn, "
            "overtake_oncoming"
        )
    tuned = tuned_constants(_params(spec, "ego"), spec.road.lane_width)
    return {
        "naive": naive,
        "strong": strong,
        "idm-shipped": lambda rng, s: idm(rng, s, SHIPPED),
        "idm-tuned": lambda rng, s: idm(rng, s, tuned),
    }
