from __future__ import annotations

from collections import Counter

import pytest

from tscenv.evaluation.episodes import chunk, plan_episodes


def test_plans_are_fixed_by_the_seed() -> None:
    assert plan_episodes(13, 40, 0) == plan_episodes(13, 40, 0)
    assert plan_episodes(13, 40, 0) != plan_episodes(13, 40, 1)


def test_a_short_run_is_a_prefix_of_a_long_one() -> None:
    assert plan_episodes(13, 200, 4)[:5] == plan_episodes(13, 5, 4)


def test_plans_cover_every_scenario_before_repeating() -> None:
    plans = plan_episodes(7, 20, 3)
    first = [p.scenario_index for p in plans[:7]]
    assert sorted(first) == list(range(7))
    counts = Counter(p.scenario_index for p in plans)
    assert max(counts.values()) - min(counts.values()) <= 1
    assert [p.episode for p in plans] == list(range(20))


def test_chunks_keep_order_and_cover() -> None:
    plans = plan_episodes(5, 11, 0)
    parts = chunk(plans, 4)
    assert len(parts) <= 4
    assert [p for part in parts for p in part] == list(plans)


def test_plan_needs_scenarios() -> None:
    with pytest.raises(ValueError, match="need scenarios"):
        plan_episodes(0, 3, 0)
