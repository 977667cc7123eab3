"""A camera for replays: every actor in view, zoomed as far in as that allows.

highway-env's viewer follows the ego at a fixed scale, so in an overtaking the car ahead is out
of the frame most of the time. With ``camera="all"`` the view is centred on the box around every
vehicle and zoomed to fit it, between :data:`MIN_SCALING` (cars stay visible) and the env's
``scaling``. The view zooms out at once when a vehicle would leave it (the first frame too) and
in by at most :data:`ZOOM_STEP` per frame, so the picture does not jump as vehicles close up.
``camera="ego"`` keeps highway-env's behaviour.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from highway_env.envs.common.graphics import EnvViewer

MIN_SCALING = 1.5
""" Least zoom [px/m]: a 4.3 m car stays about 6 px long """

MARGIN = 12.0
""" Free road shown around the vehicles [m] """

ZOOM_STEP = 0.08
""" Largest relative zoom-in from one frame to the next """


class FramingViewer(EnvViewer):  # type: ignore[misc]
    """highway-env's viewer with the framing of ``camera="all"`` (module doc)."""

    def window_position(self) -> np.ndarray:
        """Centre the view on every vehicle and set the zoom that fits them."""
        vehicles = [v for v in self.env.road.vehicles if v is not None]
        if not vehicles:
            return np.asarray(super().window_position(), dtype=float)
        points = np.array([v.position for v in vehicles], dtype=float)
        lo, hi = points.min(axis=0) - MARGIN, points.max(axis=0) + MARGIN
        width, height = self.config["screen_width"], self.config["screen_height"]
        fit = min(width / max(hi[0] - lo[0], 1.0), height / max(hi[1] - lo[1], 1.0))
        target = float(np.clip(fit, MIN_SCALING, self.config["scaling"]))
        current = float(self.sim_surface.scaling)
        # Out at once (no vehicle may leave the frame, the first frame's included), in smoothly.
        self.sim_surface.scaling = min(target, current * (1.0 + ZOOM_STEP))
        self.sim_surface.centering_position = [0.5, 0.5]
        return np.asarray((lo + hi) / 2.0)


def viewer(env: Any) -> EnvViewer:
    """Return the viewer of ``env``'s ``camera`` setting (``ego``: highway-env's own)."""
    camera = env.config["camera"]
    if camera == "all":
        return FramingViewer(env)
    if camera == "ego":
        return EnvViewer(env)
    raise ValueError(f"camera must be 'ego' or 'all', got {camera!r}")


__all__ = ["MARGIN", "MIN_SCALING", "ZOOM_STEP", "FramingViewer", "viewer"]
