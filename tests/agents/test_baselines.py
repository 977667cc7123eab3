from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tscenv.envs  # noqa: F401
from agents import BASELINES, AgentError, env_overrides, make_agent
from agents.policy import Policy
from tscenv.replay.scenarios import resolve_spec


def _env(**kwargs: object) -> gym.Env:  # type: ignore[type-arg]
    return gym.make("TSCOvertake-v0", config={"library_size": 50}, **kwargs)


def test_every_baseline_follows_the_predict_protocol() -> None:
    spec = resolve_spec("overtake")
    for name in BASELINES:
        env = _env(**env_overrides(name, spec))
        obs, _ = env.reset(seed=0, options={"scenario_index": 0})
        agent = make_agent(name, env, seed=3)
        assert isinstance(agent, Policy)
        action, state = agent.predict(obs, state=None, episode_start=None, deterministic=True)
        assert state is None
        assert env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype))
        env.close()


def test_random_agent_is_seeded() -> None:
    env = _env()
    env.reset(seed=0)
    a = [make_agent("random", env, seed=5).predict(None)[0] for _ in range(2)]
    b = make_agent("random", env, seed=5)
    c = make_agent("random", env, seed=6)
    seq_b = [int(b.predict(None)[0]) for _ in range(20)]
    seq_c = [int(c.predict(None)[0]) for _ in range(20)]
    assert a[0] == a[1]
    assert seq_b != seq_c


def test_idle_is_the_idle_meta_action() -> None:
    env = _env()
    env.reset(seed=0)
    action, _ = make_agent("idle", env).predict(None)
    assert env.unwrapped.action_type.actions[int(action)] == "IDLE"


def test_idm_pulls_out_and_passes() -> None:
    """MOBIL sees the free left lane: runs get past 'pull_out', which idle's never do.

    Whether MOBIL pulls out depends on the scenario (a close, slow car ahead makes the lane
    change worth it), so the first 4 held-out scenarios are played: most must get past it.
    """
    env = _env(split="test")
    reached = {}
    for name in ("idm", "idle"):
        reached[name] = []
        for k in range(4):
            obs, info = env.reset(seed=0, options={"scenario_index": k})
            agent = make_agent(name, env)
            done = False
            while not done:
                action, _ = agent.predict(obs)
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            # IDM keeps its distance; idle holds its speed and may run into the slower car
            # it should overtake (replayed traffic does not yield), which ends its episode.
            assert name == "idle" or not info["crashed"]
            reached[name].append(info["scenes_reached"])
    assert sum(r >= 3 for r in reached["idm"]) >= 2, reached
    assert max(reached["idle"]) <= 2, reached


def test_oracle_needs_continuous_actions() -> None:
    env = _env()
    env.reset(seed=0)
    with pytest.raises(AgentError, match="ContinuousAction"):
        make_agent("oracle", env)


def test_unknown_agent_and_missing_model() -> None:
    spec = resolve_spec("overtake")
    with pytest.raises(AgentError, match="unknown agent 'nobody'"):
        env_overrides("nobody", spec)
    with pytest.raises(AgentError, match="no such model file"):
        env_overrides("missing/model.zip", spec)
