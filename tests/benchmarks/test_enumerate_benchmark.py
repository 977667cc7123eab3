"""benchmarks.enumerate: the rate and the memory readings of an enumeration."""

from __future__ import annotations

import pytest

from benchmarks import enumerate as bench


def test_memory_is_read_every_few_models(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "RSS_EVERY", 2)
    r = bench.run(4, seed=0)
    assert r["n"] == 4 and r["distinct_classes"] == 4
    readings = r["peak_rss_mb_at"]
    assert list(readings) == ["2", "4"]
    # A peak only grows, and the last reading is at most the process's peak at the end.
    assert 0 < readings["2"] <= readings["4"] <= r["peak_rss_mb"]
