from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import tscenv.envs
from agents.oracle import OracleAgent
from tscenv.data import bundled_scenario
from tscenv.envs.env import TSCEnv
from tscenv.envs.library import default_library
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.loader import load_scenario

LIBRARY_SIZE = 3  # as in conftest.py

SMALL = {"library_size": LIBRARY_SIZE}
IDS = [i for i in tscenv.envs.ENV_IDS if i != "TSC-v0"]


def rollout(env: Any, seed: int, steps: int = 10) -> list[Any]:
    obs, info = env.reset(seed=seed)
    out: list[Any] = [obs, info]
    for _ in range(steps):
        step = env.step(env.action_space.sample())  # seeded by the env's reset
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def test_make_overtake_defaults() -> None:
    env = gym.make("TSCOvertake-v0")
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, _, truncated, info = env.step(1)
    assert isinstance(reward, float) and not truncated
    for key in (
        "scenario_id",
        "class_key",
        "scene",
        "success",
        "crashed",
        "offroad",
        "min_ttc",
        "min_gap",
        "tracking",
    ):
        assert key in info


@pytest.mark.parametrize("env_id", IDS)
def test_every_id_resets_and_steps(
    env_id: str, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    env = gym.make(env_id, config=SMALL)
    result = rollout(env, seed=0, steps=3)
    assert len(result) == 5
    if env_id == "TSCParking-v0":
        assert isinstance(env.action_space, gym.spaces.Box)
    else:
        assert isinstance(env.action_space, gym.spaces.Discrete)


def test_scenario_index_selects(libraries: dict[str, list[ConcreteScenario]]) -> None:
    env = gym.make("TSCLeftTurn-v0", config=SMALL)
    for k in range(LIBRARY_SIZE):
        _, info = env.reset(options={"scenario_index": k})
        assert info["scenario_id"] == libraries["left_turn"][k].id
    with pytest.raises(IndexError):
        env.reset(options={"scenario_index": LIBRARY_SIZE})


def test_same_seed_same_rollout(libraries: dict[str, list[ConcreteScenario]]) -> None:
    runs = []
    for _ in range(2):
        env = gym.make("TSCOvertake-v0", config=SMALL)
        runs.append(rollout(env, seed=7, steps=8))
    a, b = runs
    np.testing.assert_array_equal(a[0], b[0])
    assert repr(a[1]) == repr(b[1])
    for sa, sb in zip(a[2:], b[2:], strict=True):
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        assert repr(sa[4]) == repr(sb[4])


@pytest.mark.parametrize("name", ["overtake", "left_turn", "right_turn", "parking"])
def test_splits_hold_disjoint_behaviours(name: str) -> None:
    # Held-out means unseen motion: no test scenario of a whole shipped library moves as some
    # training scenario does, and about a fifth of it is held out.
    spec = load_scenario(bundled_scenario(name))
    lib = default_library(name)
    train = TSCEnv(config={"scenario": name, "split": "train"}).scenarios
    test = TSCEnv(config={"scenario": name, "split": "test"}).scenarios
    assert 0.1 * len(lib) <= len(test) <= 0.3 * len(lib)
    assert {sc.id for sc in train} | {sc.id for sc in test} == {sc.id for sc in lib}
    seen = {scenario_behaviour(sc, spec.quantities).key for sc in train}
    assert not any(scenario_behaviour(sc, spec.quantities).key in seen for sc in test)


def test_misspelt_key_is_refused_with_a_suggestion() -> None:
    with pytest.raises(tscenv.SpecError, match=r"libary_size.*did you mean 'library_size'"):
        gym.make("TSCOvertake-v0", libary_size=3)
    env = TSCEnv(config=SMALL)
    with pytest.raises(tscenv.SpecError, match="normalize_reward"):
        env.configure({"normalise_reward": False})


def test_an_unknown_scenario_name_lists_the_bundled_ones() -> None:
    with pytest.raises(tscenv.SpecError) as info:
        gym.make("TSC-v0", scenario="overtak")
    message = str(info.value)
    assert "neither a bundled scenario (left_turn, overtake, parking, right_turn)" in message
    assert "did you mean 'overtake'?" in message


def test_every_key_is_a_keyword_and_takes_effect_at_the_next_reset() -> None:
    env = gym.make("TSCOvertake-v0", library_size=2, normalize_reward=False)
    assert len(env.unwrapped.scenarios) == 2
    _, info = env.reset(seed=0)
    assert info["scenario_id"].startswith("overtake-") and "action" in info
    env.unwrapped.configure({"scenario": "left_turn", "library_size": 3})
    _, info = env.reset(seed=0)
    assert info["scenario_id"].startswith("left_turn-")
    assert len(env.unwrapped.scenarios) == 3
    assert env.unwrapped.config["screen_height"] == 600  # a crossing's default
    _, info = env.reset(options={"config": {"scenario": "overtake"}, "scenario_index": 1})
    assert info["scenario_id"] == default_library("overtake", 3)[1].id


def realise_all(env: Any, agent: Any = None) -> None:
    """Run every scenario of the env's library to its end; assert that each one succeeds."""
    for k in range(len(env.unwrapped.scenarios)):
        obs, info = env.reset(options={"scenario_index": k})
        done = False
        while not done:
            action = agent.predict(obs)[0] if agent is not None else env.action_space.sample()
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        assert truncated and info["success"], (info["scenario_id"], info["violation"])
        assert not info["crashed"] and not info["offroad"], info["scenario_id"]


@pytest.mark.parametrize("env_id", IDS)
def test_oracle_realises_the_demos(
    env_id: str, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    env = gym.make(env_id, config=SMALL, action={"type": "ContinuousAction"})
    realise_all(env, OracleAgent(env))


@pytest.mark.parametrize("env_id", IDS)
def test_replay_realises_10_per_demo(env_id: str) -> None:
    realise_all(gym.make(env_id, config={"library_size": 10}, ego="replay"))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
def test_replay_realises_50_per_demo(env_id: str) -> None:
    realise_all(gym.make(env_id, config={"library_size": 50}, ego="replay"))


def test_render_rgb_array_headless(libraries: dict[str, list[ConcreteScenario]]) -> None:
    env = gym.make("TSCRightTurn-v0", config=SMALL, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0


def replay_episode(config: dict[str, Any]) -> tuple[list[float], list[dict[str, float]], Any]:
    env = gym.make("TSCOvertake-v0", config={**SMALL, **config}, ego="replay")
    env.reset(seed=0, options={"scenario_index": 0})
    rewards, terms = [], []
    done = False
    info: Any = None
    while not done:
        _, reward, terminated, truncated, info = env.step(1)
        rewards.append(float(reward))
        terms.append(info["rewards"])
        done = terminated or truncated
    return rewards, terms, info


def test_reward_terms_of_a_realised_episode() -> None:
    rewards, terms, info = replay_episode({"normalize_reward": False})
    assert info["success"]
    total = {k: sum(t[k] for t in terms) for k in terms[0]}
    # Every scene after the first is realised once; success is paid once, at the last step.
    assert 0.0 < total["progress"] <= 1.0
    assert total["success"] == 1.0 and terms[-1]["success"] == 1.0
    assert total["collision"] == total["offroad"] == total["violation"] == 0.0
    # The replayed ego drives its plan: most of its top planned speed, never above it.
    assert 0.3 < total["high_speed"] <= 1.0
    weighted = total["progress"] + 0.5 * total["high_speed"] + total["success"]
    assert sum(rewards) == pytest.approx(weighted)


def test_normalised_reward_maps_each_step_onto_unit_interval() -> None:
    raw, _, _ = replay_episode({"normalize_reward": False})
    normalised, _, _ = replay_episode({})
    assert all(0.0 <= r <= 1.0 for r in normalised)
    # lmap from [-2.5, 2.5] (default weights) onto [0, 1]
    expected = [(r + 2.5) / 5.0 for r in raw]
    assert normalised == pytest.approx(expected)


def test_collision_ends_the_episode_with_the_lowest_reward() -> None:
    env = TSCEnv(config={**SMALL, "normalize_reward": False})
    env.reset(seed=0, options={"scenario_index": 0})
    other = env.road.vehicles[1]
    # Put the ego's rear axle where the other car's is: the bodies overlap at the next step.
    env.vehicle.body.x, env.vehicle.body.y = other.body.x, other.body.y
    _, reward, terminated, _, info = env.step(1)
    assert info["crashed"] and terminated
    assert info["rewards"]["collision"] == 1.0
    assert reward < -0.9
