"""The verifier's tolerances follow the floats' real precision: far from the origin, at a crawl."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify import verify_scenario
from tscenv.verify.config import VerifyConfig

ROAD = {"type": "straight", "lanes": 2, "lane_width": 4.0, "length": 500.0, "x_start": 5.0e6}


def scenario(slices: list[np.ndarray], duration: float, interval: tuple[float, float] = (0, 0)):
    curves = tuple(SliceCurve(points=p, heading_interval_deg=interval) for p in slices)
    return ConcreteScenario(
        id="t",
        abstract="t",
        degree=slices[0].shape[0] - 1,
        slice_duration=duration,
        n_slices=len(slices),
        actors={"ego": ActorTrajectory(params=VehicleParams(), slices=curves)},
        road=ROAD,
    )


def straight_far_away(speed: float = 10.0, slices: int = 10, duration: float = 0.02) -> list:
    """A straight drive at constant speed 5000 km down the road, control points as floats."""
    x0, step = 5_000_010.123, speed * duration / 2
    return [
        np.array([[x0 + (2 * i + k) * step, -2.1] for k in range(3)], dtype=np.float64)
        for i in range(slices)
    ]


def test_a_valid_drive_far_from_the_origin_on_short_slices_passes() -> None:
    # Float noise at 5e6 m is ~1e-9 m; differenced over 0.02 s slices it reaches ~1e-7 m/s,
    # far above a fixed 1e-9 tolerance (the false "complete" of issue 18).
    report = verify_scenario(scenario(straight_far_away(), 0.02), VerifyConfig())
    assert report.ok, report.violations


def test_a_real_kink_far_from_the_origin_is_still_caught() -> None:
    slices = straight_far_away()
    slices[5] = slices[5].copy()
    slices[5][1, 0] += 1e-4  # a velocity jump of 2 * 1e-4 / 0.02 = 0.01 m/s at the boundary
    report = verify_scenario(scenario(slices, 0.02), VerifyConfig())
    assert {v.quantity for v in report.violations} >= {"continuity_c1"}


def test_a_crawl_that_turns_too_tightly_is_caught() -> None:
    # Issue 18: at 1e-5 m/s with curvature 1/m (2.8 times the steering's limit), a tolerance
    # derived from a fixed 1e-9 m/s velocity error grows like 1/v^3 and hides the turn.
    e = 1e-5
    points = np.array(
        [[10, -2], [10 + e, -2], [10 + e + e * math.cos(2e-5), -2 + e * math.sin(2e-5)]]
    )
    report = verify_scenario(
        scenario([points], 2.0, (-1.0, 1.0)), VerifyConfig(samples_per_slice=2000)
    )
    curvature = [v for v in report.violations if v.quantity == "curvature"]
    assert curvature and curvature[0].value == pytest.approx(1.0, rel=1e-3)
    assert curvature[0].value > 2.7 * curvature[0].limit


def test_noise_scales_with_the_coordinates_and_the_slice_length() -> None:
    config = VerifyConfig()
    near = np.zeros((1, 3, 2))
    far = np.full((1, 3, 2), 5e6)
    dp_near = config.noise(near, 2.0)[0]
    dp_far, dv_far, da_far = config.noise(far, 0.02)
    tol = config.position_tol
    assert dp_far[0] - tol == pytest.approx(5e6 * (dp_near[0] - tol))
    assert dv_far[0] == pytest.approx(2 * 2 * dp_far[0] / 0.02 + config.velocity_tol)
    assert da_far[0] > dv_far[0]
