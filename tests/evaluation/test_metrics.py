from __future__ import annotations

import math

import pytest

from tscenv.evaluation.metrics import BinRate, by_feature, coarsen, feature_bins, summarize, wilson


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (0, 10, 0.0, 0.27753),
        (5, 10, 0.23659, 0.76341),
        (10, 10, 0.72247, 1.0),
        (1, 20, 0.00888, 0.23613),
        (50, 200, 0.19508, 0.31434),
    ],
)
def test_wilson_matches_known_intervals(k: int, n: int, low: float, high: float) -> None:
    rate = wilson(k, n)
    assert rate.low == pytest.approx(low, abs=1e-5)
    assert rate.high == pytest.approx(high, abs=1e-5)
    assert rate.value == k / n


def test_wilson_edge_cases() -> None:
    empty = wilson(0, 0)
    assert (empty.low, empty.high) == (0.0, 1.0)
    assert math.isnan(empty.value)
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson(3, 2)


def _row(success: bool, crashed: bool, speed_bin: str, ttc: float = math.inf) -> dict[str, object]:
    return {
        "scenario_id": f"s{speed_bin}",
        "success": success,
        "crashed": crashed,
        "offroad": False,
        "min_ttc": ttc,
        "return": 1.0 if success else 0.0,
        "steps": 10,
        "scenes_reached": 5 if success else 2,
        "time_to_success": 4.0 if success else None,
        "bin:other.v@0 in 0:34:2": speed_bin,
        "slices:pass": 2,
    }


def test_summary_and_bins_count_by_hand() -> None:
    rows = [
        _row(True, False, "8:10", 3.0),
        _row(False, True, "8:10", 1.0),
        _row(True, False, "10:12"),
        _row(True, False, "10:12", 2.0),
    ]
    s = summarize(rows)
    assert (s.success.k, s.success.n) == (3, 4)
    assert (s.collision.k, s.offroad.k) == (1, 0)
    assert s.mean_return == 0.75
    assert s.mean_time_to_success == 4.0
    assert s.mean_scenes_reached == 4.25
    assert s.median_min_ttc == 2.0
    assert s.scenarios == 2
    bins = {"other.v@0 in 0:34:2": ("8:10", 8.0), "slices:pass": ("2", 2.0)}
    assert feature_bins(rows[0]) == bins
    speed = [b for b in by_feature(rows) if b.feature == "other.v@0 in 0:34:2"]
    assert [(b.bin, b.success.k, b.success.n) for b in speed] == [("8:10", 1, 2), ("10:12", 2, 2)]
    data = s.to_dict()
    assert data["success"]["ci95"] == [s.success.low, s.success.high]


def test_coarsen_merges_counts_into_few_ranges() -> None:
    fine = [
        BinRate(feature="x", bin=f"{2 * i}:{2 * i + 2}", order=2.0 * i, success=wilson(i % 2, 1))
        for i in range(30)
    ]
    merged = coarsen(fine, 6)
    assert len(merged) <= 6
    assert sum(b.success.n for b in merged) == 30
    assert sum(b.success.k for b in merged) == 15
    assert merged[0].bin.startswith("0..")
    assert coarsen(fine[:4], 6) == fine[:4]
