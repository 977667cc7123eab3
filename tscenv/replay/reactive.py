"""Reactive traffic: the planned path kept, the speed along it yielding to the ego (IDM).

With ``traffic="reactive"`` every moving traffic actor is a :class:`ReactiveVehicle`. It drives
its plan exactly (as :class:`~tscenv.replay.vehicle.TrajectoryVehicle` does) until the ego is
ahead of it on its path and the Intelligent Driver Model would have it slower than the plan.
From then on it follows the same *path* but at its own pace, as nuPlan's reactive agents do: a
path clock tau (the planned time whose position it tracks) advances at ``u / v_plan(tau)``, and
the speed ``u`` along the path follows IDM, with the planned speed at tau as the desired speed
and the ego as the leader while it is ahead on the path:

    a = a_max (1 - (u / v0)^4 - (s* / s)^2),  s* = s0 + u T + u (u - v_ego) / (2 sqrt(a_max b))

clipped to the actor's ``[a_min, a_max]``; ``s`` is the free path between its front and the
ego's body. The ego is ahead on the path when a corner of its body lies within half the
actor's width (plus :data:`CORRIDOR_MARGIN`) of the path, between the actor's front and
:data:`LOOKAHEAD` metres ahead of its rear axle (a corner level with the actor or behind it is not
a leader: braking cannot help there); past the end of its plan the path goes on straight along its
last heading, since a car that yielded is behind its plan when the plan ends. An ego that brakes
is then not run into by a car that ignores it; an ego that is never in the way leaves the traffic
exactly on its plan. Reversing slices are driven as planned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from highway_env.road.road import Road
from highway_env.vehicle.kinematics import Vehicle
from numpy.typing import NDArray

from tscenv.replay.vehicle import TrackingGains, TrajectoryVehicle
from tscenv.scenario.concrete import ActorTrajectory

LOOKAHEAD = 120.0
""" How far ahead along its path an actor looks for the ego [m] """

CORRIDOR_MARGIN = 0.0
""" Lateral slack of the path corridor beyond half the actor's width [m]: an ego beside the
actor, in the next lane, is no leader even when their bodies almost touch """


@dataclass(frozen=True, slots=True, kw_only=True)
class IDMParams:
    """Intelligent Driver Model constants of reactive traffic (module doc)."""

    time_gap: float = 1.5
    """ Desired time gap T [s] """
    min_gap: float = 2.0
    """ Jam distance s0 [m] """
    comfort_braking: float = 3.0
    """ Comfortable deceleration b [m/s^2] (the actor's a_min bounds the braking itself) """
    exponent: float = 4.0
    """ Acceleration exponent delta """


class ReactiveVehicle(TrajectoryVehicle):
    """A follower of its planned path whose pace yields to the ego (module doc).

    Args:
        road: The highway-env road.
        traj: The actor's trajectory.
        slice_duration: Slice length of the scenario [s].
        ego: The ego's highway-env vehicle (set before the first step with :attr:`ego`).
        dt: Simulation step [s].
        name: Actor name.
        gains: Follower gains.
        idm: IDM constants.
    """

    def __init__(
        self,
        road: Road,
        traj: ActorTrajectory,
        slice_duration: float,
        *,
        dt: float,
        name: str = "",
        gains: TrackingGains | None = None,
        idm: IDMParams | None = None,
    ) -> None:
        super().__init__(road, traj, slice_duration, dt=dt, name=name, gains=gains)
        self.ego: Vehicle | None = None
        """ The vehicle to yield to (an ego vehicle of ``tscenv.replay.ego``, with a ``body``) """
        self.idm = idm or IDMParams()
        self.reacting = False
        """ Whether the actor has left its planned timing to yield to the ego """
        self.tau = 0.0
        """ The path clock: the planned time whose pose the actor tracks [s] """
        self.pace = float(self.body.speed)
        """ Speed along the path u [m/s] """
        ref = self._ref
        seg = np.hypot(np.diff(ref.x), np.diff(ref.y))
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        """ Arc length of the planned path at each reference sample [m] """

    def _substep(self, h: float) -> None:
        if self.crashed or self.static:
            super()._substep(h)
            return
        if not self.reacting:
            accel = self._idm_acceleration(self.body.speed, self.time)
            plan = self._reference_at(min(self.time + h, self.duration))[3]
            if accel is None or plan <= 0 or self.body.speed + accel * h >= plan:
                super()._substep(h)
                self.tau, self.pace = self.time, self.body.speed
                return
            self.reacting = True
        self._react(h)

    def _react(self, h: float) -> None:
        """One sub-step on the path clock, the pace from IDM."""
        p = self.traj.params
        accel = self._idm_acceleration(self.pace, self.tau)
        if accel is None:  # no leader: free road towards the planned speed
            accel = self._free_acceleration(self.pace, self.tau)
        accel = min(max(accel, p.a_min), p.a_max)
        pace = max(0.0, self.pace + accel * h)
        plan = self._reference_at(self.tau)[3]
        if plan > 1e-3:
            # Yielding makes a vehicle slower than its plan, never faster: IDM's free term is
            # weak near the desired speed, so where the plan brakes hard the IDM pace would stay
            # above it, the path clock (at most real time) would fall behind the body, and the
            # position feedback would then brake the body below the plan's speed (an overtaken
            # car at 8 m/s dipped to 6.6 m/s, breaking its scenario's speed bound).
            pace = min(pace, plan)
        rate = pace / plan if plan > 1e-3 else 1.0
        tau = min(self.tau + min(rate, 1.0) * h, self.duration)
        xr, yr, hr, _, _, _, dr = self._reference_at(tau)
        body, g = self.body, self.gains
        c, s = math.cos(hr), math.sin(hr)
        ex, ey = body.x - xr, body.y - yr
        e_lon, e_lat = ex * c + ey * s, -ex * s + ey * c
        e_head = math.remainder(body.heading - hr, 2.0 * math.pi)
        a_cmd = (pace - self.pace) / h - g.k_speed * (body.speed - pace) - g.k_position * e_lon
        v = body.speed
        if abs(v) > 1e-3:
            v_eff = math.copysign(max(abs(v), g.v_floor), v)
            omega = v * math.tan(dr) / p.wheelbase - g.k_heading * e_head
            omega -= g.omega_lateral**2 * e_lat / v_eff
            steering = math.atan(p.wheelbase * omega / v)
        else:
            steering = dr
        body.advance(p.clip_steering(steering), min(max(a_cmd, p.a_min), p.a_max), h)
        self.tau, self.pace = tau, pace
        self.time += h

    def _free_acceleration(self, u: float, tau: float) -> float:
        v0 = max(self._reference_at(tau)[3], 0.1)
        return float(self.traj.params.a_max * (1.0 - (u / v0) ** self.idm.exponent))

    def _idm_acceleration(self, u: float, tau: float) -> float | None:
        """IDM's acceleration with the ego as leader, or None when the ego is not in the way."""
        leader = self._leader(tau)
        if leader is None:
            return None
        gap, v_lead = leader
        p, m = self.traj.params, self.idm
        b = min(m.comfort_braking, abs(p.a_min))
        s_star = m.min_gap + u * m.time_gap + u * (u - v_lead) / (2.0 * math.sqrt(p.a_max * b))
        v0 = max(self._reference_at(tau)[3], 0.1)
        free = 1.0 - (u / v0) ** m.exponent
        return float(p.a_max * (free - (max(s_star, 0.0) / max(gap, 1e-3)) ** 2))

    def _leader(self, tau: float) -> tuple[float, float] | None:
        """(free path to the ego's body [m], the ego's speed along the path [m/s]), or None."""
        if self.ego is None:
            return None
        ref, p = self._ref, self.traj.params
        k = min(round(tau / ref.step), len(ref.x) - 1)
        if ref.speed[k] < 0:
            return None  # reversing: as planned
        here = self._s[k]
        front = here + p.wheelbase + p.front_overhang  # where the actor's body ends (straight)
        ego = self.ego.body  # the rear-axle state every tscenv vehicle keeps
        best = self._nearest_on_path(ego.corners(), here, front)
        if best is None:
            return None
        gap = best - front
        tangent = (math.cos(ref.heading[k]), math.sin(ref.heading[k]))
        v_lead = ego.speed * (
            math.cos(ego.heading) * tangent[0] + math.sin(ego.heading) * tangent[1]
        )
        return gap, v_lead

    def _nearest_on_path(
        self, corners: NDArray[np.float64], here: float, front: float
    ) -> float | None:
        """Path position [m] of the nearest ego body corner in the corridor ahead, or None."""
        ahead = np.flatnonzero((self._s >= front) & (self._s <= here + LOOKAHEAD))
        half = self.traj.params.width / 2.0 + CORRIDOR_MARGIN
        best: float | None = None
        for cx, cy in corners:
            s = self._on_planned_path(cx, cy, ahead, half)
            if s is None:
                s = self._past_plan_end(cx, cy, half, front, here)
            if s is not None:
                best = s if best is None else min(best, s)
        return best

    def _on_planned_path(
        self, cx: float, cy: float, ahead: NDArray[np.intp], half: float
    ) -> float | None:
        """Path position [m] of point (cx, cy) within ``half`` of the samples ``ahead``, or None."""
        if not len(ahead):
            return None
        ref = self._ref
        d = np.hypot(ref.x[ahead] - cx, ref.y[ahead] - cy)
        j = int(np.argmin(d))
        if d[j] <= half and 0 < j < len(ahead) - 1:
            return float(self._s[ahead[j]])
        return None

    def _past_plan_end(
        self, cx: float, cy: float, half: float, front: float, here: float
    ) -> float | None:
        """Path position [m] of point (cx, cy) on the path's straight run past its end, or None.

        Past the plan's end the path goes on straight along its last heading: a car slowed
        behind its plan must still see an ego that stands beyond where its plan ends.
        """
        ref = self._ref
        end_s, end_c, end_sin = self._s[-1], math.cos(ref.heading[-1]), math.sin(ref.heading[-1])
        dx, dy = cx - ref.x[-1], cy - ref.y[-1]
        lon, lat = dx * end_c + dy * end_sin, -dx * end_sin + dy * end_c
        if lon > 0 and abs(lat) <= half and front < end_s + lon <= here + LOOKAHEAD:
            return float(end_s + lon)
        return None


__all__ = ["CORRIDOR_MARGIN", "LOOKAHEAD", "IDMParams", "ReactiveVehicle"]
