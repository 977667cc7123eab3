from __future__ import annotations

import pytest

from tscenv.envs.library import default_library
from tscenv.scenario.concrete import ConcreteScenario

NAMES = ("overtake", "left_turn", "right_turn", "parking")
LIBRARY_SIZE = 3


@pytest.fixture(scope="session")
def libraries() -> dict[str, list[ConcreteScenario]]:
    """A few solved scenarios per bundled demo, from the on-disk cache after the first run."""
    return {name: default_library(name, LIBRARY_SIZE, 0) for name in NAMES}
