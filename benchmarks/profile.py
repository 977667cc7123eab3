"""Where the time goes: cProfile of a solve, of enumeration, and of environment steps.

Run: ``python -m benchmarks.profile [--quick]``. Prints the top functions by cumulative and by
own time for (1) encoding and solving the bundled overtaking once, (2) enumerating models, each
verified and monitored, and (3) stepping ``TSCOvertake-v0``; writes
``benchmarks/results/profile.json`` with the top entries of each.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
from collections.abc import Callable
from typing import Any

from benchmarks.common import write_json

TOP = 12
""" Functions listed per profile """


def _profile(fn: Callable[[], object]) -> pstats.Stats:
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    return pstats.Stats(prof, stream=io.StringIO())


def _top(stats: pstats.Stats, key: str) -> list[dict[str, Any]]:
    entries = []
    raw: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    index = 3 if key == "cumulative" else 2
    for (path, line, name), (_, calls, tottime, cumtime, _) in sorted(
        raw.items(), key=lambda kv: -kv[1][index]
    )[:TOP]:
        short = path.split("site-packages/")[-1].split("/work/main/")[-1]
        entries.append(
            {
                "function": f"{short}:{line}({name})",
                "calls": calls,
                "own_s": tottime,
                "cum_s": cumtime,
            }
        )
    return entries


def solve_once() -> None:
    """Encode and solve the bundled overtaking once."""
    from tscenv.data import bundled_scenario
    from tscenv.solve.scenario import solve_scenario
    from tscenv.spec.loader import load_scenario

    solve_scenario(load_scenario(bundled_scenario("overtake")))


def enumerate_models(n: int) -> Callable[[], None]:
    """Enumerate ``n`` overtakings in this process (verification inline, so it is profiled)."""

    def run() -> None:
        from tscenv.data import bundled_scenario
        from tscenv.solve.enumerate import Enumerator
        from tscenv.spec.loader import load_scenario

        spec = load_scenario(bundled_scenario("overtake"))
        for _ in Enumerator(spec).run(n, verify_workers=0):
            pass

    return run


def env_steps(n: int) -> Callable[[], None]:
    """Step ``TSCOvertake-v0`` ``n`` times with random actions."""

    def run() -> None:
        import gymnasium as gym

        import tscenv.envs  # noqa: F401  (registers the ids)

        env = gym.make("TSCOvertake-v0")
        env.reset(seed=0)
        env.action_space.seed(0)
        for _ in range(n):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()

    return run


def main(argv: list[str] | None = None) -> int:
    """Profile the three workloads; print and write the top entries."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="50 models, 200 env steps")
    args = parser.parse_args(argv)
    env_steps(5)()  # warm-up: the default library is loaded (or enumerated) outside the profile
    work = {
        "solve": solve_once,
        "enumerate": enumerate_models(50 if args.quick else 200),
        "env_step": env_steps(200 if args.quick else 1000),
    }
    out: dict[str, Any] = {}
    for name, fn in work.items():
        stats = _profile(fn)
        out[name] = {"cumulative": _top(stats, "cumulative"), "own": _top(stats, "own")}
        print(f"== {name}: top {TOP} by own time")
        for e in out[name]["own"]:
            own, cum = e["own_s"], e["cum_s"]
            print(f"  {own:8.3f} s own {cum:8.3f} s cum {e['calls']:>8}  {e['function']}")
    print(f"wrote {write_json('profile', out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
