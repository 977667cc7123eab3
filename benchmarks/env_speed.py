"""Environment steps per second of ``TSCOvertake-v0`` against highway-env's ``highway-fast-v0``.

Run: ``python -m benchmarks.env_speed [--steps 1000] [--runs 5] [--quick]``. Both envs are
stepped in the same process, alternately, with the default configuration, no rendering and
actions drawn from their (seeded) action spaces; an episode that ends is reset inside the timed
loop, as in training. Prints the median steps per second of each env over the runs and their
ratio (target >= 3), and writes ``benchmarks/results/env_speed.json``.

Beside it, the first use: ``import``, ``gym.make(ID)`` and ``reset`` in a fresh Python process
(median of ``--runs`` processes, alternating), for every registered ``TSC*-v0`` id with its
shipped library and for ``highway-fast-v0``, whose package import (which ours includes, as
tscenv subclasses its environment) is most of it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from typing import Any

import gymnasium as gym
import highway_env  # registers highway-fast-v0

import tscenv.envs
from benchmarks.common import median, write_json

ENVS = ("TSCOvertake-v0", "highway-fast-v0")
TARGET_RATIO = 3.0
""" The target: TSCOvertake-v0 at least 3 times as many steps per second """


def steps_per_second(env: Any, steps: int, seed: int) -> float:
    """Return env steps per second over ``steps`` steps (resets included) from a seeded reset."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


FIRST_USE = (
    "TSCOvertake-v0",
    "TSCLeftTurn-v0",
    "TSCRightTurn-v0",
    "TSCParking-v0",
    "highway-fast-v0",
)
""" The ids whose first use is timed """

_FIRST_USE_CHILD = """
import json, sys, time
start = time.perf_counter()
import gymnasium as gym
import tscenv.envs, highway_env
imported = time.perf_counter()
env = gym.make(sys.argv[1])
env.reset(seed=0)
done = time.perf_counter()
print(json.dumps({"import": imported - start, "make_reset": done - imported}))
"""


def first_use(runs: int) -> dict[str, Any]:
    """Time import, ``gym.make`` and ``reset`` in fresh processes; the medians per id."""
    times: dict[str, list[dict[str, float]]] = {name: [] for name in FIRST_USE}
    for _ in range(runs):
        for name in FIRST_USE:
            out = subprocess.run(
                [sys.executable, "-c", _FIRST_USE_CHILD, name],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            times[name].append(json.loads(out.splitlines()[-1]))
    return {
        name: {
            "import_s": median([t["import"] for t in ts]),
            "make_reset_s": median([t["make_reset"] for t in ts]),
            "total_s": median([t["import"] + t["make_reset"] for t in ts]),
        }
        for name, ts in times.items()
    }


def run(steps: int, runs: int) -> dict[str, Any]:
    """Time every env ``runs`` times, alternating; return the rates, medians and ratio."""
    envs = {name: gym.make(name) for name in ENVS}
    for env in envs.values():  # warm-up: the TSC default library is loaded or enumerated here
        steps_per_second(env, 5, 0)
    rates: dict[str, list[float]] = {name: [] for name in ENVS}
    for k in range(runs):
        for name, env in envs.items():
            rates[name].append(steps_per_second(env, steps, k))
    medians = {name: median(r) for name, r in rates.items()}
    return {
        "steps_per_run": steps,
        "runs": runs,
        "tscenv": tscenv.__version__,
        "highway_env": highway_env.__version__,
        "rates": rates,
        "median_steps_per_second": medians,
        "ratio": medians[ENVS[0]] / medians[ENVS[1]],
        "target_ratio": TARGET_RATIO,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the figures, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="env steps per run")
    parser.add_argument("--runs", type=int, default=5, help="runs per env (median)")
    parser.add_argument("--quick", action="store_true", help="100 steps, 3 runs")
    args = parser.parse_args(argv)
    steps, runs = (100, 3) if args.quick else (args.steps, args.runs)
    r = run(steps, runs)
    for name, value in r["median_steps_per_second"].items():
        print(f"{name:>16}: {value:7.1f} env steps/s (median of {runs} runs of {steps} steps)")
    print(f"ratio: {r['ratio']:.2f} (target >= {TARGET_RATIO:g})")
    r["first_use"] = first_use(runs)
    for name, t in r["first_use"].items():
        print(
            f"{name:>16}: first use {t['total_s']:.2f} s (imports {t['import_s']:.2f} s, "
            f"gym.make + reset {t['make_reset_s']:.2f} s; median of {runs} fresh processes)"
        )
    print(f"wrote {write_json('env_speed', r)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
