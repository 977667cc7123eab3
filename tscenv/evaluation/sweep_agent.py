"""An agent's success rate in every feasible cell of a coverage sweep.

``tscenv sweep ... --agent idm --episodes-per-cell K`` plays K episodes of the agent on each SAT
cell's verified witness (the reset seed varies, so a stochastic agent gets K different runs; a
deterministic agent on one witness gives K equal runs). Proved-infeasible and unknown cells get
no rate: the heatmap shows them apart from cells where the agent fails.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from tscenv.scenario.io import loads_scenario
from tscenv.solve.sweep import CellResult


def cell_success_rates(
    results: Sequence[CellResult],
    scenario: str | Path,
    agent: str,
    episodes: int,
    *,
    seed: int = 0,
) -> dict[tuple[int, ...], float]:
    """Return the agent's success rate on each SAT cell's witness, by cell index.

    Args:
        results: The sweep's cells.
        scenario: The abstract scenario (bundled name or YAML path) the witnesses belong to.
        agent: A baseline name or a model path (:func:`tscenv.evaluation.policy.agent_registry`).
        episodes: Episodes per cell.
        seed: Seed of the first episode's reset (episode k uses ``seed + k``).
    """
    from tscenv.evaluation.episodes import EpisodePlan, run_episodes
    from tscenv.evaluation.policy import agent_registry
    from tscenv.replay.scenarios import resolve_spec

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    spec = resolve_spec(scenario)
    overrides = agent_registry().env_overrides(agent, spec)
    rates: dict[tuple[int, ...], float] = {}
    for r in results:
        if r.verdict != "SAT" or r.witness is None:
            continue
        witness = loads_scenario(r.witness)
        kwargs = {"scenario": str(scenario), "library": [witness], **overrides}
        plans = [EpisodePlan(episode=k, scenario_index=0, seed=seed + k) for k in range(episodes)]
        played = run_episodes("TSC-v0", kwargs, agent, plans)
        rates[r.index] = sum(p.success for p in played) / len(played)
    return rates
