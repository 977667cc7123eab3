"""A scripted overtaking driver: MOBIL-style pull-out, pass, cut back in with a keep-right rule.

The baseline a test engineer writes before reaching for RL, on the env's
``DiscreteMetaAction`` (``LANE_LEFT`` 0, ``IDLE`` 1, ``LANE_RIGHT`` 2, ``FASTER`` 3, ``SLOWER``
4; the ego's speed and lane controllers keep it within its limits). Each step it looks at the
vehicles on the road, as a driver would, and acts by phase:

- **follow** (right lane, a slower car ahead): keep at least ``headway`` seconds behind it
  (``SLOWER`` when closer than that, but never below the least speed the scenario allows the
  ego, ``FASTER`` when well beyond it);
- **pull out** when the gap allows, MOBIL-style: the left lane is free from ``safe_rear``
  seconds behind the ego to ``safe_front`` seconds ahead of it, and the car ahead drives
  slower than the ego could: ``LANE_LEFT``;
- **pass**: ``FASTER`` in the left lane, never faster than its top target speed;
- **cut back in** (keep right) once the ego's rear is ``cut_in_gap`` seconds (at least
  ``cut_in_min`` metres) ahead of the overtaken car's front: ``LANE_RIGHT``, then ``IDLE``.

It realises an overtaking when the car ahead is slow enough to pass within the scenario's time
and the gap at the start is not too small for the follow scene's headway; it does not plan
against the scenario's clock, so a late pass or a start too close fails, as a driver's would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER = 0, 1, 2, 3, 4


_Other = tuple[int, float, float, float]
""" Another vehicle as the ego sees it: (lane, distance ahead [m], speed [m/s], length [m]) """


def _others_by_lane(ego: Any, road: Any, lanes: list[Any]) -> list[_Other]:
    """Every other vehicle on the road with its nearest lane, relative to the ego."""
    ego_s = ego.lane.local_coordinates(ego.position)[0]
    others = []
    for other in road.vehicles:
        if other is ego:
            continue
        s = ego.lane.local_coordinates(other.position)[0]
        index = min(
            range(len(lanes)), key=lambda k: abs(lanes[k].local_coordinates(other.position)[1])
        )
        others.append((index, float(s - ego_s), float(other.speed), float(other.LENGTH)))
    return others


@dataclass(frozen=True, slots=True)
class _Traffic:
    """The other vehicles around the ego, and the ego's half length [m]."""

    others: list[_Other]
    half: float

    def ahead(self, k: int) -> tuple[float, float]:
        """Free distance to the nearest car ahead in lane k, and its speed."""
        ahead = [
            (ds - self.half - length / 2.0, speed)
            for i, ds, speed, length in self.others
            if i == k and ds > 0
        ]
        return min(ahead, default=(math.inf, math.inf))

    def behind(self, k: int) -> tuple[float, float]:
        """Free distance to the nearest car behind in lane k, and its speed."""
        behind = [
            (-ds - self.half - length / 2.0, speed)
            for i, ds, speed, length in self.others
            if i == k and ds <= 0
        ]
        return min(behind, default=(math.inf, 0.0))


@dataclass(frozen=True, slots=True, kw_only=True)
class OvertakerParams:
    """The overtaker's thresholds (module doc)."""

    headway: float = 1.5
    """ Least time gap kept behind the car ahead [s] """
    safe_front: float = 2.0
    """ Free time gap ahead in the target lane to pull out [s] """
    safe_rear: float = 1.0
    """ Free time gap behind in the target lane to change into it [s] """
    cut_in_gap: float = 1.0
    """ Time gap ahead of the overtaken car to cut back in [s] """
    cut_in_min: float = 8.0
    """ Least distance ahead of the overtaken car to cut back in [m] """


class OvertakerAgent:
    """The scripted overtaking driver (module doc), with SB3's ``predict``.

    Args:
        env: A TSC environment on a straight road with ``DiscreteMetaAction``.
        params: Its thresholds.
    """

    def __init__(self, env: Any, params: OvertakerParams | None = None) -> None:
        self.env = env
        self.params = params or OvertakerParams()
        spec = env.unwrapped.spec_
        self.min_speed = spec.initial_speed_range(spec.actor("ego"))[0]
        """ The least speed the scenario allows the ego [m/s]: it never slows below it """

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[int, Any]:
        """Return the next meta-action (module doc) and ``state`` unchanged."""
        return self.act(), state

    def act(self) -> int:
        """The meta-action for the env's current state."""
        env = self.env.unwrapped
        ego = env.vehicle
        road = env.road
        lanes = [road.network.get_lane(i) for i in road.network.all_side_lanes(ego.lane_index)]
        right = len(lanes) - 1  # highway-env numbers lanes from the left
        traffic = _Traffic(others=_others_by_lane(ego, road, lanes), half=float(ego.LENGTH) / 2.0)
        v = max(float(ego.speed), 0.1)
        if ego.lane_index[2] == right:
            return self._in_right_lane(ego, traffic, right, v)
        return self._in_left_lane(traffic, right, v)

    def _in_right_lane(self, ego: Any, traffic: _Traffic, right: int, v: float) -> int:
        """Follow the car ahead, or pull out to pass it when the left lane is free (module doc)."""
        front, v_front = traffic.ahead(right)
        if front == math.inf:
            return FASTER  # nobody ahead: lead
        slower = v_front < ego.target_speeds[-1] - 0.5
        if slower and self._may_pull_out(traffic, right - 1, v):
            return LANE_LEFT
        return self._follow(ego, front, v_front, v)

    def _follow(self, ego: Any, front: float, v_front: float, v: float) -> int:
        """Keep the headway behind the car ahead, ``front`` metres away (module doc)."""
        p = self.params
        if front < p.headway * v:
            return SLOWER if self._may_slow(ego) else IDLE
        if front > 2.0 * p.headway * v and v < v_front + 2.0:
            return FASTER
        return IDLE

    def _may_pull_out(self, traffic: _Traffic, left: int, v: float) -> bool:
        """Whether lane ``left`` exists and is free ahead of and behind the ego (module doc)."""
        if left < 0:
            return False
        p = self.params
        free_ahead, _ = traffic.ahead(left)
        free_behind, v_behind = traffic.behind(left)
        return free_ahead > p.safe_front * v and free_behind > p.safe_rear * max(v_behind, v)

    def _in_left_lane(self, traffic: _Traffic, right: int, v: float) -> int:
        """Pass, then keep right once clear of the overtaken car (module doc)."""
        p = self.params
        behind_right, _ = traffic.behind(right)
        ahead_right, _ = traffic.ahead(right)
        clear = behind_right > max(p.cut_in_gap * v, p.cut_in_min)
        if clear and ahead_right > p.headway * v:
            return LANE_RIGHT
        return FASTER

    def _may_slow(self, ego: Any) -> bool:
        """Whether the next lower target speed stays at or above the scenario's least speed."""
        index = int(ego.speed_index)
        return index > 0 and float(ego.target_speeds[index - 1]) >= self.min_speed


__all__ = [
    "FASTER",
    "IDLE",
    "LANE_LEFT",
    "LANE_RIGHT",
    "SLOWER",
    "OvertakerAgent",
    "OvertakerParams",
]
