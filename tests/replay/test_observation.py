"""The pandas-free Kinematics observation gives highway-env's arrays exactly."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from highway_env.envs.common.observation import KinematicObservation

import tscenv.envs
from tscenv.replay.observation import FastKinematicObservation
from tscenv.scenario.concrete import ConcreteScenario

IDS = [i for i in tscenv.envs.ENV_IDS if i != "TSC-v0"]

CONFIGS: list[dict[str, Any]] = [
    {"type": "Kinematics"},
    {
        "type": "Kinematics",
        "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h", "heading"],
        "absolute": True,
        "vehicles_count": 3,
    },
    {
        "type": "Kinematics",
        "features": ["presence", "x", "y", "cos_d", "sin_d", "long_off", "lat_off", "ang_off"],
        "observe_intentions": True,
        "clip": False,
        "see_behind": True,
    },
    {"type": "Kinematics", "normalize": False, "features_range": {"x": [-50, 50]}},
]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("config", CONFIGS, ids=range(len(CONFIGS)))
def test_same_arrays_as_highway_env(
    env_id: str, config: dict[str, Any], libraries: dict[str, list[ConcreteScenario]]
) -> None:
    env = gym.make(env_id, config={"library_size": 3, "observation": config})
    env.reset(seed=2)
    base = env.unwrapped
    assert isinstance(base.observation_type, FastKinematicObservation)
    reference = KinematicObservation(base, **config)
    for _ in range(15):
        obs, *_ = env.step(env.action_space.sample())
        expected = reference.observe()
        assert obs.dtype == expected.dtype and obs.shape == expected.shape
        np.testing.assert_array_equal(obs, expected)
