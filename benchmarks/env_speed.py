"""Environment steps per second of ``TSCOvertake-v0`` against highway-env's ``highway-fast-v0``.

Run: ``python -m benchmarks.env_speed [--steps 1000] [--runs 5] [--quick]``. Both envs are
stepped in the same process, alternately, with the default configuration, no rendering and
actions drawn from their (seeded) action spaces; an episode that ends is reset inside the timed
loop, as in training. Prints the median steps per second of each env over the runs and their
ratio (target >= 3), and writes ``benchmarks/results/env_speed.json``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import highway_env  # registers highway-fast-v0

import tscenv.envs
from benchmarks.common import median, write_json

ENVS = ("TSCOvertake-v0", "highway-fast-v0")
TARGET_RATIO = 3.0
""" The issue's target: TSCOvertake-v0 at least 3 times as many steps per second """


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
    parser.add_argument("--quick", action="store_true", help="200 steps, 3 runs")
    args = parser.parse_args(argv)
    steps, runs = (200, 3) if args.quick else (args.steps, args.runs)
    r = run(steps, runs)
    for name, value in r["median_steps_per_second"].items():
        print(f"{name:>16}: {value:7.1f} env steps/s (median of {runs} runs of {steps} steps)")
    print(f"ratio: {r['ratio']:.2f} (target >= {TARGET_RATIO:g})")
    print(f"wrote {write_json('env_speed', r)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
