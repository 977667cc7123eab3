"""How long the independent checks take per scenario: the verifier, the scene monitor, both.

Run: ``python -m benchmarks.verify_speed [-n 100] [--repeats 3] [--quick]``.

Every scenario an enumeration emits passes ``tscenv.verify.accepts`` first (the verifier, then
the scene monitor, 100 samples per slice) on a verifier process; a solver that draws siblings and
blends needs less than that per scenario, so these checks bound a run's rate (the README's
siblings tables). For the first ``n`` scenarios of each bundled scenario's shipped library it
times, in turn within each repeat, ``verify_scenario`` alone, ``monitor_scenario`` alone and
``accepts``, and reports the median over the repeats of the milliseconds per scenario, and the
scenarios per second one process checks. Every scenario must pass (a failure is an error: the
libraries are shipped verified). Beside them, the benchmark's hard case with four vehicles
(``benchmarks/scenarios/overtake_oncoming.yaml``, six pairs of bodies to keep apart): ``n`` of
its scenarios are enumerated first (``--siblings 29 --blends 300``, seed 0; not timed). Writes
``benchmarks/results/verify_speed.json``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.common import median, write_json
from tscenv.data import bundled_names, bundled_scenario
from tscenv.envs.library import default_library, shipped_size
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import accepts, verify_scenario
from tscenv.verify.monitor import monitor_scenario

QUICK_N = 20
""" Scenarios per bundled scenario of a ``--quick`` run """


def _checks(spec: ScenarioSpec) -> dict[str, Callable[[ConcreteScenario], bool]]:
    return {
        "verifier": lambda sc: verify_scenario(sc).ok,
        "monitor": lambda sc: monitor_scenario(spec, sc).ok,
        "both": lambda sc: accepts(spec, sc),
    }


ONCOMING = Path(__file__).parent / "scenarios" / "overtake_oncoming.yaml"
""" The four-vehicle case, enumerated here (it ships no library) """


def shipped(name: str, n: int) -> tuple[ScenarioSpec, list[ConcreteScenario]]:
    """Bundled ``name`` and its shipped library's first ``n`` scenarios (parking ships 50)."""
    spec = load_scenario(bundled_scenario(name))
    return spec, list(default_library(name, min(n, shipped_size(name))))


def enumerated(path: Path, n: int) -> tuple[ScenarioSpec, list[ConcreteScenario]]:
    """The scenario at ``path`` and ``n`` of its scenarios, enumerated with siblings and blends."""
    spec = load_scenario(path)
    config = SolverConfig(seed=0, siblings=29, blends=300)
    return spec, list(Enumerator(spec, config=config).run(n, verify_workers=0))


def measure(
    name: str, spec: ScenarioSpec, library: list[ConcreteScenario], repeats: int
) -> dict[str, Any]:
    """Milliseconds per scenario of each check on ``library``, scenarios of ``spec``."""
    times: dict[str, list[float]] = {check: [] for check in _checks(spec)}
    for _ in range(repeats):
        for check, fn in _checks(spec).items():
            start = time.perf_counter()
            passed = sum(fn(sc) for sc in library)
            seconds = time.perf_counter() - start
            if passed != len(library):
                failed = len(library) - passed
                raise RuntimeError(f"{name}: {failed} shipped scenarios fail the {check}")
            times[check].append(1000.0 * seconds / len(library))
    ms = {check: median(values) for check, values in times.items()}
    return {
        "scenario": name,
        "n": len(library),
        "n_slices": library[0].n_slices,
        "actors": len(library[0].actors),
        "ms_per_scenario": ms,
        "per_second": {check: 1000.0 / v for check, v in ms.items()},
    }


def table_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The README's table of the rows."""
    out = [
        "| scenario | N | actors | scenarios | verifier ms | monitor ms | both ms | both / s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ms = r["ms_per_scenario"]
        out.append(
            f"| {r['scenario']} | {r['n_slices']} | {r['actors']} | {r['n']} | "
            f"{ms['verifier']:.1f} | {ms['monitor']:.1f} | {ms['both']:.1f} | "
            f"{r['per_second']['both']:.0f} |"
        )
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=100, help="scenarios per bundled scenario")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_N} scenarios, 1 repeat")
    args = parser.parse_args(argv)
    if args.quick:
        args.n, args.repeats = QUICK_N, 1
    if args.n < 1 or args.repeats < 1:
        parser.error("-n and --repeats must be at least 1")
    cases = {name: shipped(name, args.n) for name in bundled_names()}
    cases[ONCOMING.stem] = enumerated(ONCOMING, args.n)
    rows = [measure(name, *case, args.repeats) for name, case in cases.items()]
    print("\n".join(table_lines(rows)))
    data = {"n": args.n, "repeats": args.repeats, "rows": rows}
    print(f"wrote {write_json('verify_speed', data)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
