"""Re-centring moves a model off its bin edges along the binned features' expressions."""

from __future__ import annotations

from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import parse_scenario
from tscenv.verify.checker import verify_scenario
from tscenv.verify.monitor import monitor_scenario

SPEC = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 400.0}
time: {slice_duration: 2.0, slices: 2}
actors:
  ego: {heading_intervals_deg: [[0, 0]], initial: {heading_deg: 0}}
constraints:
  - ego.x@0 >= 10
  - ego.x@0 <= 50
always:
  - "in_lane(ego, right)"
  - "speed(ego, 5, 25)"
scenes:
  - {name: drive, all: ["speed(ego, 5, 25)"]}
coverage:
  - ego.x@0 in 10:50:10
"""


def _x0(sc: object) -> float:
    return float(sc.actors["ego"].slices[0].points[0][0])  # type: ignore[attr-defined]


def test_recentred_models_lie_inside_their_bins() -> None:
    spec = parse_scenario(SPEC)
    raw = list(Enumerator(spec, config=SolverConfig(seed=0)).run(10))
    moved = list(Enumerator(spec, config=SolverConfig(seed=0), recenter=True).run(10))
    # The 4 bins of [10, 50) and the open bin >= 50, which holds x = 50 alone: complete.
    assert len(raw) == len(moved) == 5
    assert [sc.class_key for sc in moved] == [sc.class_key for sc in raw]
    edges = [10.0, 20.0, 30.0, 40.0, 50.0]
    # Solver models are vertices: they sit on bin edges (within the key margin, 1e-5).
    margin = raw[0].extra["key_margin"]
    assert sum(min(abs(_x0(sc) - e) for e in edges) <= 2 * margin for sc in raw) >= 3
    for sc in moved:
        assert verify_scenario(sc).ok and monitor_scenario(spec, sc).ok
        if "=>=50" not in sc.class_key:
            assert min(abs(_x0(sc) - e) for e in edges) > 0.5, (sc.class_key, _x0(sc))
