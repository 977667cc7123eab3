"""Conformance of the registered envs: checkers, determinism, pickling, vector envs."""

from __future__ import annotations

import pickle
import re
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tscenv.envs
from tscenv.scenario.concrete import ConcreteScenario

LIBRARY_SIZE = 3  # as in conftest.py
SMALL = {"library_size": LIBRARY_SIZE}
IDS = [i for i in tscenv.envs.ENV_IDS if i != "TSC-v0"]

# The tolerated checker warnings, each with its reason in docs/replay.md ("check_env").
WHITELIST = (
    # gymnasium: highway-env's Kinematics observation is a Box of -inf .. inf.
    r"A Box observation space minimum value is -infinity",
    r"A Box observation space maximum value is infinity",
    # stable-baselines3: the Kinematics observation is a (vehicles, features) matrix.
    r"Your observation +has an unconventional shape",
)


def unexpected(caught: list[warnings.WarningMessage]) -> list[str]:
    messages = [str(w.message) for w in caught]
    return [m for m in messages if not any(re.search(p, m) for p in WHITELIST)]


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id: str, libraries: dict[str, list[ConcreteScenario]]) -> None:
    env = gym.make(env_id, config=SMALL)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert unexpected(caught) == []


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id: str, libraries: dict[str, list[ConcreteScenario]]) -> None:
    env = gym.make(env_id, config=SMALL)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    assert unexpected(caught) == []


def rollout(env: Any, seed: int, steps: int) -> list[Any]:
    """Reset with ``seed``, then ``steps`` steps of the env's own (reset-seeded) action samples."""
    obs, info = env.reset(seed=seed)
    out: list[Any] = [(obs, info)]
    for _ in range(steps):
        step = env.step(env.action_space.sample())
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def assert_same(a: list[Any], b: list[Any]) -> None:
    assert len(a) == len(b)
    np.testing.assert_array_equal(a[0][0], b[0][0])
    assert repr(a[0][1]) == repr(b[0][1])  # reset info
    for sa, sb in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(sa[0], sb[0])  # observation
        assert sa[1:4] == sb[1:4]  # reward, terminated, truncated
        assert repr(sa[4]) == repr(sb[4])  # info, nested dicts included


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_rollout_every_id(
    env_id: str, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    a = rollout(gym.make(env_id, config=SMALL), seed=3, steps=6)
    b = rollout(gym.make(env_id, config=SMALL), seed=3, steps=6)
    assert_same(a, b)


def test_different_seeds_pick_different_scenarios(
    libraries: dict[str, list[ConcreteScenario]],
) -> None:
    env = gym.make("TSCOvertake-v0", config=SMALL)
    ids = {env.reset(seed=seed)[1]["scenario_id"] for seed in range(10)}
    assert len(ids) > 1
    assert ids <= {sc.id for sc in libraries["overtake"]}


@pytest.mark.parametrize("env_id", ["TSCOvertake-v0", "TSCParking-v0"])
def test_pickle_round_trip_continues_identically(
    env_id: str, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    env = gym.make(env_id, config=SMALL)
    rollout(env, seed=1, steps=3)
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(4):
        action = env.action_space.sample()
        clone.action_space.sample()  # keep the clone's action generator in step
        ours, theirs = env.step(action), clone.step(action)
        np.testing.assert_array_equal(ours[0], theirs[0])
        assert ours[1:4] == theirs[1:4]
        assert repr(ours[4]) == repr(theirs[4])
    assert_same(rollout(env, seed=5, steps=4), rollout(clone, seed=5, steps=4))


def make_small() -> gym.Env[Any, Any]:
    return gym.make("TSCOvertake-v0", config=SMALL)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_vector_envs_step(vector: Any, libraries: dict[str, list[ConcreteScenario]]) -> None:
    envs = vector([make_small, make_small])
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert obs.shape == (2, *envs.single_observation_space.shape)
        assert list(info["scenario_id"]) == [
            make_small().reset(seed=s)[1]["scenario_id"] for s in (0, 1)
        ]
        for _ in range(5):
            obs, reward, terminated, truncated, info = envs.step(np.array([1, 3]))
            assert obs.shape[0] == reward.shape[0] == terminated.shape[0] == truncated.shape[0] == 2
            assert envs.single_observation_space.contains(obs[0])
        assert "success" in info
    finally:
        envs.close()
