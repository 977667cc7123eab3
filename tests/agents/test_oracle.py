"""The oracle realises held-out scenarios of every bundled environment."""

from __future__ import annotations

import gymnasium as gym
import pytest

import tscenv.envs  # noqa: F401
from agents import env_overrides, make_agent
from tscenv.envs import ENV_IDS
from tscenv.evaluation.episodes import EpisodePlan, run_episode
from tscenv.replay.scenarios import resolve_spec

BUNDLED = [(env_id, name) for env_id, name in ENV_IDS.items() if name is not None]
QUICK_LIBRARY = 50
""" Library of the quick test: every one of its 7 to 13 held-out scenarios per env is played """
FULL = 100
""" Held-out scenarios per env in the slow test (all of them when the split has fewer) """


def _oracle_failures(
    env_id: str, name: str, library_size: int | None, count: int | None
) -> list[str]:
    env = gym.make(
        env_id,
        split="test",
        config={"library_size": library_size},
        **env_overrides("oracle", resolve_spec(name)),
    )
    agent = make_agent("oracle", env)
    n = len(env.unwrapped.scenarios)
    failures = []
    for k in range(n if count is None else min(count, n)):
        r = run_episode(env, agent, EpisodePlan(episode=k, scenario_index=k, seed=k))
        if not r.success:
            failures.append(f"{r.scenario_id}: scenes {r.scenes_reached}, crashed {r.crashed}")
    env.close()
    return failures


@pytest.mark.parametrize(("env_id", "name"), BUNDLED)
def test_oracle_realises_held_out_scenarios(env_id: str, name: str) -> None:
    assert _oracle_failures(env_id, name, QUICK_LIBRARY, None) == []


@pytest.mark.slow
@pytest.mark.expensive
@pytest.mark.parametrize(("env_id", "name"), BUNDLED)
def test_oracle_realises_100_held_out_scenarios(env_id: str, name: str) -> None:
    assert _oracle_failures(env_id, name, None, FULL) == []  # on the shipped library
