"""Tunables of the independent verifier: sampling density and numeric tolerances."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from tscenv.errors import SpecError

FloatArray = NDArray[np.float64]

EPSILON = 2.0**-52
""" The float spacing at 1 """


@dataclass(frozen=True, slots=True, kw_only=True)
class VerifyConfig:
    """How densely to sample and how much numeric noise to forgive.

    The control points come from exact rationals rounded to floats, so every coordinate is off
    by up to half the float spacing at its magnitude, and the verifier's own arithmetic adds a
    few spacings more. The tolerances therefore scale with the magnitudes involved: on a slice
    whose largest coordinate is X, positions are trusted to ``dp = position_tol + float_ulps *
    eps * max(X, 1)`` (eps = 2^-52), velocities p'/Delta to ``velocity_tol + 2 n dp / Delta``
    and accelerations p''/Delta^2 to ``acceleration_tol + 4 n (n - 1) dp / Delta^2`` (n the
    degree): the error of the difference quotients of the control points. So a scenario 5000 km
    from the origin with 0.02 s slices is judged by its floats' real precision, and one at the
    origin by a far tighter one. A derived quantity gets the first-order tolerance its formula
    propagates from them: the heading atan2(v) is trusted to ``heading_tol + dv / |v|`` and the
    curvature cross(v, a) / |v|^3 to ``curvature_tol + (|a| dv + |v| da) / |v|^3 + 3 |k| dv /
    |v|``. Because dv is the real precision of the velocity (not a fixed absolute slack), the
    curvature of a vehicle crawling at 1e-5 m/s is still judged: it would take a velocity error
    of 1e-9 m/s, far more than the floats' 1e-14, to hide a turn three times too tight there.
    A check fails when its value exceeds ``limit * (1 + rel_tol)`` by more than its tolerance.
    """

    samples_per_slice: int = 100
    """ Samples per slice at s = linspace(0, 1, samples_per_slice), endpoints included """
    rel_tol: float = 1e-9
    """ Relative tolerance on every limit (speed, curvature, accelerations, heading) """
    position_tol: float = 1e-12
    """ Absolute error allowed in positions beyond the floats' own [m] """
    velocity_tol: float = 1e-12
    """ Absolute error allowed in velocities beyond the floats' own [m/s] """
    acceleration_tol: float = 1e-12
    """ Absolute error allowed in accelerations beyond the floats' own [m/s^2] """
    float_ulps: float = 16.0
    """ Float spacings (at a slice's largest coordinate) a computed position may be off """
    heading_tol: float = 1e-9
    """ Absolute error allowed in headings, before propagation [rad] """
    curvature_tol: float = 1e-9
    """ Absolute error allowed in curvatures, before propagation [1/m] """
    min_speed: float = 1e-6
    """ Speed below which heading, curvature and lateral acceleration are not checked [m/s].

    A stopped vehicle's heading is not the direction of its (zero) velocity: it is given by its
    heading interval or by continuity, and a reverse flag may change at a boundary only where the
    speed there is at most this. """
    check_overlap: bool = True
    """ Whether to check that no two actors' bodies overlap """

    def __post_init__(self) -> None:
        self._check_samples()
        self._check_tolerances()

    def _check_samples(self) -> None:
        """Raise SpecError unless ``samples_per_slice`` is an integer >= 2."""
        if isinstance(self.samples_per_slice, bool) or not isinstance(self.samples_per_slice, int):
            raise SpecError("must be an integer", key="samples_per_slice")
        if self.samples_per_slice < 2:
            raise SpecError(
                f"must be >= 2 (both slice ends are sampled), got {self.samples_per_slice}",
                key="samples_per_slice",
            )

    def _check_tolerances(self) -> None:
        """Raise SpecError unless every tolerance and limit is a finite number >= 0."""
        for f in fields(self):
            if f.name in ("samples_per_slice", "check_overlap"):
                continue
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise SpecError(f"must be a finite number >= 0, got {value!r}", key=f.name)

    def noise(self, points: FloatArray, slice_duration: float) -> tuple[FloatArray, ...]:
        """Per slice, the tolerances of positions, velocities and accelerations (class doc).

        Args:
            points: Control points, (N, n + 1, 2) [m].
            slice_duration: Delta [s].

        Returns:
            Three arrays of shape (N,): [m], [m/s], [m/s^2].
        """
        n = points.shape[-2] - 1
        scale = np.maximum(np.abs(points).max(axis=(-2, -1)), 1.0)
        dp = self.position_tol + self.float_ulps * EPSILON * scale
        dv = self.velocity_tol + 2.0 * n * dp / slice_duration
        da = self.acceleration_tol + 4.0 * n * max(n - 1, 1) * dp / slice_duration**2
        return dp, dv, da
