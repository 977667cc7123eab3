"""A NumPy implementation of highway-env's ``Kinematics`` observation, with the same output.

highway-env's :class:`KinematicObservation` builds a pandas DataFrame from every observed
vehicle's ``to_dict()`` (which also computes lane offsets and destinations) at every step; in a
TSC env that is about three quarters of the step time. :class:`FastKinematicObservation`
computes only the configured features, in float64 with the same formulas (relative to the
observer, ``lmap`` to [-1, 1], clipping, zero rows for missing vehicles, shuffling with the env's
generator), so its observations are bit-identical (``tests/replay/test_observation.py``).
Features it does not know fall back to highway-env's implementation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from highway_env.envs.common.observation import KinematicObservation
from highway_env.road.lane import AbstractLane
from highway_env.vehicle.kinematics import Vehicle
from numpy.typing import NDArray

_Getter = Callable[[Any, bool], float]

_GETTERS: dict[str, _Getter] = {
    "presence": lambda v, _: 1.0,
    "x": lambda v, _: float(v.position[0]),
    "y": lambda v, _: float(v.position[1]),
    "vx": lambda v, _: float(v.velocity[0]),
    "vy": lambda v, _: float(v.velocity[1]),
    "heading": lambda v, _: float(v.heading),
    "cos_h": lambda v, _: float(v.direction[0]),
    "sin_h": lambda v, _: float(v.direction[1]),
    "cos_d": lambda v, intent: float(v.destination_direction[0]) if intent else 0.0,
    "sin_d": lambda v, intent: float(v.destination_direction[1]) if intent else 0.0,
    "long_off": lambda v, _: float(v.lane_offset[0]),
    "lat_off": lambda v, _: float(v.lane_offset[1]),
    "ang_off": lambda v, _: float(v.lane_offset[2]),
}
""" Feature values as ``Vehicle.to_dict`` computes them (vehicle, observe intentions) """

_RELATIVE = ("x", "y", "vx", "vy")
""" Features ``to_dict(origin)`` takes relative to the observer """


class FastKinematicObservation(KinematicObservation):  # type: ignore[misc]
    """highway-env's ``Kinematics`` observation without pandas (module doc); same arguments."""

    features_range: dict[str, list[float]] | None
    """ Feature ranges mapped to [-1, 1]; highway-env's defaults are set on first use """

    def observe(self) -> NDArray[Any]:
        """Return the (vehicles_count, features) observation, as highway-env's would be."""
        if not self.env.road:
            return np.zeros((self.vehicles_count, len(self.features)))
        if any(f not in _GETTERS for f in self.features):
            return super().observe()  # type: ignore[no-any-return]
        obs = np.array(self._rows(), dtype=np.float64)
        if self.normalize:
            self._normalize(obs)
        obs = self._padded(obs)
        if self.order == "shuffled":
            self.env.np_random.shuffle(obs[1:])
        return obs.astype(np.float32)  # the dtype of ``space()``, without making a Box per step

    def _rows(self) -> list[list[float]]:
        """The observer's row, then one per observed vehicle close to it, not yet normalised."""
        observer = self.observer_vehicle
        close = self.env.road.close_objects_to(
            observer,
            self.env.PERCEPTION_DISTANCE,
            count=self.vehicles_count - 1,
            see_behind=self.see_behind,
            sort=self.order == "sorted",
            vehicles_only=not self.include_obstacles,
        )
        rows = [[_GETTERS[f](observer, True) for f in self.features]]
        if not close:
            return rows
        origin = None if self.absolute else rows[0]
        for v in close[-self.vehicles_count + 1 :]:
            rows.append(self._row(v, origin))
        return rows

    def _row(self, v: Any, origin: list[float] | None) -> list[float]:
        """The features of vehicle ``v``, relative to the observer's row ``origin`` if given."""
        row = [_GETTERS[f](v, self.observe_intentions) for f in self.features]
        if origin is None:
            return row
        return [
            value - origin[k] if f in _RELATIVE else value
            for k, (f, value) in enumerate(zip(self.features, row, strict=True))
        ]

    def _padded(self, obs: NDArray[np.float64]) -> NDArray[np.float64]:
        """``obs`` with zero rows appended up to ``vehicles_count`` rows."""
        if obs.shape[0] >= self.vehicles_count:
            return obs
        pad = np.zeros((self.vehicles_count - obs.shape[0], len(self.features)))
        return np.concatenate([obs, pad])

    def _normalize(self, obs: NDArray[np.float64]) -> None:
        """Map each ranged feature from its range to [-1, 1] (and clip) in place."""
        if not self.features_range:
            side_lanes = self.env.road.network.all_side_lanes(self.observer_vehicle.lane_index)
            self.features_range = {
                "x": [-5.0 * Vehicle.MAX_SPEED, 5.0 * Vehicle.MAX_SPEED],
                "y": [
                    -AbstractLane.DEFAULT_WIDTH * len(side_lanes),
                    AbstractLane.DEFAULT_WIDTH * len(side_lanes),
                ],
                "vx": [-2 * Vehicle.MAX_SPEED, 2 * Vehicle.MAX_SPEED],
                "vy": [-2 * Vehicle.MAX_SPEED, 2 * Vehicle.MAX_SPEED],
            }
        for feature, (lo, hi) in self.features_range.items():
            if feature in self.features:
                k = self.features.index(feature)
                obs[:, k] = -1 + (obs[:, k] - lo) * (1 - -1) / (hi - lo)
                if self.clip:
                    obs[:, k] = np.clip(obs[:, k], -1, 1)


__all__ = ["FastKinematicObservation"]
