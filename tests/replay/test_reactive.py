"""Reactive traffic: the plan exactly while the ego keeps out of the way, IDM behind it."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

import tscenv.envs  # noqa: F401  (registers the ids)
from agents.oracle import OracleAgent

SCENARIOS = 12


def run(traffic: str, k: int, *, brake: bool) -> tuple[dict[str, Any], list[np.ndarray], bool]:
    """The ego drives its plan; with ``brake`` it brakes hard once it is back in the right lane
    ahead of the other car (from the cut-in on). Returns the last info, the other car's track
    and whether it ever yielded to the ego (reactive traffic only)."""
    env = gym.make(
        "TSCOvertake-v0",
        library_size=SCENARIOS,
        traffic=traffic,
        action={"type": "ContinuousAction"},
    )
    agent = OracleAgent(env)
    obs, info = env.reset(options={"scenario_index": k})
    other = env.unwrapped.road.vehicles[1]
    track, braking, done = [], False, False
    while not done:
        ego = env.unwrapped.vehicle.body
        braking |= brake and info["scene"] in ("cut_in", "lead") and ego.y < 0
        action = np.array([-1.0, 0.0], np.float32) if braking else agent.predict(obs)[0]
        obs, _, terminated, truncated, info = env.step(action)
        track.append(np.array([other.body.x, other.body.y, other.body.speed]))
        done = terminated or truncated
    env.close()
    return info, track, bool(getattr(other, "reacting", False))


def test_reactive_traffic_drives_its_plan_while_the_ego_keeps_out_of_the_way() -> None:
    # The ego drives its plan. Where the plan keeps it out of IDM's way (never ahead on the other
    # car's path closer than IDM wants), the reactive car drives its plan exactly; where the
    # planned ego cuts in closer than IDM's gap, the reactive car yields, and both still succeed.
    untouched = 0
    for k in range(SCENARIOS):
        info, replay, _ = run("replay", k, brake=False)
        reactive_info, reactive, reacted = run("reactive", k, brake=False)
        assert info["success"] and reactive_info["success"] and not reactive_info["crashed"]
        if not reacted:
            np.testing.assert_array_equal(np.array(replay), np.array(reactive))
            untouched += 1
        else:
            assert not np.array_equal(np.array(replay), np.array(reactive))
    assert untouched >= 3


def test_reactive_traffic_does_not_run_into_an_ego_that_brakes() -> None:
    crashes = {"replay": 0, "reactive": 0}
    for k in range(SCENARIOS):
        for traffic in crashes:
            info, _, _ = run(traffic, k, brake=True)
            crashes[traffic] += bool(info["crashed"])
    assert crashes["reactive"] == 0
    assert crashes["replay"] > 0  # the case reactive traffic exists for
