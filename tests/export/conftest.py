from __future__ import annotations

import numpy as np
import pytest

from tscenv.envs.library import default_library
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams

NAMES = ("overtake", "left_turn", "right_turn", "parking")
LIBRARY_SIZE = 3


@pytest.fixture(scope="session")
def libraries() -> dict[str, list[ConcreteScenario]]:
    """A few solved scenarios per bundled demo (cached on disk after the first run)."""
    return {name: default_library(name, LIBRARY_SIZE, 0) for name in NAMES}


@pytest.fixture(scope="session")
def scenarios(libraries: dict[str, list[ConcreteScenario]]) -> list[ConcreteScenario]:
    return [sc for name in NAMES for sc in libraries[name]]


@pytest.fixture
def cubic() -> ConcreteScenario:
    """A hand-made degree-3 scenario with a reversing slice and a standstill (no solver)."""
    params = VehicleParams()
    ego = (
        SliceCurve(points=np.array([[0.0, -1.5], [10.0, -1.5], [20.0, -1.0], [30.0, 0.0]])),
        SliceCurve(points=np.array([[30.0, 0.0], [40.0, 1.0], [48.0, 1.5], [50.0, 1.5]])),
        SliceCurve(
            points=np.array([[50.0, 1.5], [50.0, 1.5], [48.0, 1.5], [45.0, 1.5]]),
            reverse=True,
            heading_interval_deg=(0.0, 0.0),
        ),
    )
    other = tuple(
        SliceCurve(points=np.array([[60.0 + 20.0 * i + 20.0 * k / 3, 1.5] for k in range(4)]))
        for i in range(3)
    )
    return ConcreteScenario(
        id="cubic-0000000",
        abstract="cubic",
        degree=3,
        slice_duration=2.0,
        n_slices=3,
        actors={
            "ego": ActorTrajectory(params=params, slices=ego),
            "other": ActorTrajectory(params=params, slices=other),
        },
        road={"type": "straight", "lanes": 2, "lane_width": 3.0, "length": 200.0, "x_start": 0.0},
    )
