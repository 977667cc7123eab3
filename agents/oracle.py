"""An oracle agent: continuous actions that make the ego track its own planned trajectory.

It applies the follower's control law (``tscenv.replay.vehicle``) to the ego of a
:class:`~tscenv.replay.env.ReplayEnv` with ``ContinuousAction``; it shows that the ego's vehicle
model and limits can realise the scenario, and is a scripted baseline with a ``predict`` method
like a stable-baselines3 model's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tscenv.geometry.rotation import wrap_angle
from tscenv.replay.vehicle import TrackingGains
from tscenv.scenario.state import actor_state


class OracleAgent:
    """Tracks the ego's planned trajectory with continuous actions (acceleration, steering).

    Args:
        env: The TSC environment (wrappers are looked through with ``unwrapped``).
        gains: Feedback gains.
    """

    def __init__(self, env: Any, gains: TrackingGains | None = None) -> None:
        self.env = env.unwrapped
        self.gains = gains or TrackingGains()

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Return the action for the env's current state (the observation is not used)."""
        return self.action(), state

    def action(self) -> NDArray[np.float32]:
        """Return the normalised [acceleration, steering] action that tracks the plan."""
        env, g = self.env, self.gains
        sc = env.scenario
        traj = sc.actors["ego"]
        p, body = traj.params, env.vehicle.body
        dt = 1.0 / float(env.config["policy_frequency"])
        t = min(env.scenario_time, sc.duration)
        ref = actor_state(traj, sc.slice_duration, t)
        ahead = actor_state(traj, sc.slice_duration, min(t + dt, sc.duration))
        hr = float(ref.heading)
        c, s = math.cos(hr), math.sin(hr)
        ex, ey = body.x - float(ref.x), body.y - float(ref.y)
        e_lon, e_lat = ex * c + ey * s, -ex * s + ey * c
        e_head = wrap_angle(body.heading - hr)
        # Feed-forward: the mean acceleration and yaw rate over the coming policy step.
        a_ff = (float(ahead.signed_speed) - float(ref.signed_speed)) / dt
        w_ff = wrap_angle(float(ahead.heading) - hr) / dt
        accel = a_ff - g.k_speed * (body.speed - float(ref.signed_speed)) - g.k_position * e_lon
        v = body.speed + 0.5 * accel * dt
        if abs(v) > 1e-3:
            v_eff = math.copysign(max(abs(v), g.v_floor), v)
            omega = w_ff - g.k_heading * e_head - g.omega_lateral**2 * e_lat / v_eff
            steering = math.atan(p.wheelbase * omega / v)
        else:
            steering = float(ref.steering)
        a_range = env.action_type.acceleration_range[1]
        s_range = env.action_type.steering_range[1]
        # highway-env steers clockwise-positive: the mirror of the scenario frame.
        out = np.array([accel / a_range, -steering / s_range], dtype=np.float32)
        return np.clip(out, -1.0, 1.0)


__all__ = ["OracleAgent"]
