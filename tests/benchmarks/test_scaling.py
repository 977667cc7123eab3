"""The scaling benchmark's scenario variants are valid scenarios of the intended size."""

from __future__ import annotations

import pytest

from benchmarks.scaling import variant
from tscenv.spec.loader import parse_scenario


@pytest.mark.parametrize(("slices", "vehicles", "intervals"), [(40, 2, 2), (20, 4, 2), (20, 2, 4)])
def test_variants_parse_with_their_size(slices: int, vehicles: int, intervals: int) -> None:
    spec = parse_scenario(variant(slices=slices, vehicles=vehicles, intervals=intervals))
    assert spec.time.max_slices == slices
    assert len(spec.moving) == vehicles
    assert all(len(a.intervals) == intervals for a in spec.moving)
    assert "gap" in spec.quantities  # the bundled overtaking's own quantity is kept
