"""Shared specs of the solve tests."""

from __future__ import annotations

import pytest

from tscenv.spec.loader import parse_scenario

# One vehicle on a straight road, heading fixed. Its 3 scenes say the same, so the canonical
# split (every slice in the earliest scene it can be in) is a a a b c whatever the motion: one
# scene timing. The initial speed (5..25 m/s) falls in one of 11 bins of 2 m/s: 11 classes.
SMALL = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 1000.0}
time: {slice_duration: 2.0, slices: 5}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    initial: {x: 10, y: -1.5, heading_deg: 0}
always:
  - speed(ego, 5, 25)
coverage:
  - scenes
  - ego.v@0 in 0:30:2
scenes:
  - {name: a, all: ["in_lane(ego, right)"]}
  - {name: b, all: ["in_lane(ego, right)"]}
  - {name: c, all: ["in_lane(ego, right)"]}
"""


@pytest.fixture(scope="module")
def small_yaml() -> str:
    """The text of the ``small`` spec."""
    return SMALL


@pytest.fixture(scope="module")
def small() -> object:
    """One vehicle, one scene timing, 11 classes (the initial speed's bins)."""
    return parse_scenario(SMALL, name="small")
