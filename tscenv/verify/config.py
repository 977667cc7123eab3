"""Tunables of the independent verifier: sampling density and numeric tolerances."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from tscenv.errors import SpecError


@dataclass(frozen=True, slots=True, kw_only=True)
class VerifyConfig:
    """How densely to sample and how much numeric noise to forgive.

    The control points come from exact rationals rounded to floats, so the sampled positions are
    off by ~1e-13 m and the sampled velocities and accelerations by ~1e-13 m/s and m/s^2. The
    absolute tolerances below sit four orders of magnitude above that noise and far below anything
    physical. Each one bounds the error of a *raw* sampled quantity; a derived quantity gets the
    first-order tolerance its formula propagates from them. For instance the heading
    atan2(v) is trusted to ``heading_tol + velocity_tol / |v|`` and the curvature
    cross(v, a) / |v|^3 to ``curvature_tol + (|a| velocity_tol + |v| acceleration_tol) / |v|^3 +
    3 |k| velocity_tol / |v|``. These propagated tolerances grow without bound as the speed goes to
    zero, exactly where direction and curvature stop meaning anything. A check fails when its value
    exceeds ``limit * (1 + rel_tol)`` by more than its tolerance.
    """

    samples_per_slice: int = 100
    """ Samples per slice at s = linspace(0, 1, samples_per_slice), endpoints included """
    rel_tol: float = 1e-9
    """ Relative tolerance on every limit (speed, curvature, accelerations, heading) """
    position_tol: float = 1e-9
    """ Absolute error allowed in positions: C0 continuity, body overlap depth [m] """
    velocity_tol: float = 1e-9
    """ Absolute error allowed in sampled velocities: speed limits, C1 continuity [m/s] """
    acceleration_tol: float = 1e-9
    """ Absolute error allowed in sampled accelerations [m/s^2] """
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
        if isinstance(self.samples_per_slice, bool) or not isinstance(self.samples_per_slice, int):
            raise SpecError("must be an integer", key="samples_per_slice")
        if self.samples_per_slice < 2:
            raise SpecError(
                f"must be >= 2 (both slice ends are sampled), got {self.samples_per_slice}",
                key="samples_per_slice",
            )
        for f in fields(self):
            if f.name in ("samples_per_slice", "check_overlap"):
                continue
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise SpecError(f"must be a finite number >= 0, got {value!r}", key=f.name)
