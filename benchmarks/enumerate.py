"""All-SMT enumeration rate on the bundled overtaking, with the default class-key features.

Run: ``python -m benchmarks.enumerate [-n 1000] [--seed 0] [--default-only]``. Prints the time to
the 10th, 50th, 200th and n-th verified distinct scenario, the rate per block of 100, the time per
model at the end against that at 50 (target <= 1.5), the peak resident memory (also after every
1000 models, to show whether it grows with the library) and the CPU time per model of
the enumerating process (less sensitive than wall time to other load on the machine); writes
``benchmarks/results/enumerate.json``. Every scenario is verified and monitored, as in
``tscenv sample``. It runs the default search and then ``--quick-checks`` (``SolverConfig``'s
``quick_checks``: another search, so another library) in the same run, and reports their ratio
(``--default-only`` skips it); peak memory is the process's, so it covers both.
"""

from __future__ import annotations

import argparse
import resource
import time
from typing import Any

from benchmarks.common import write_json
from tscenv.data import bundled_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario


def run(n: int, seed: int, name: str = "overtake", quick: bool = False) -> dict[str, Any]:
    """Enumerate ``n`` scenarios of bundled ``name``; return the figures."""
    spec = load_scenario(bundled_scenario(name))
    e = Enumerator(spec, config=SolverConfig(seed=seed, quick_checks=quick))
    cpu = time.process_time()
    keys: set[str | None] = set()
    rss: dict[str, float] = {}
    for count, sc in enumerate(e.run(n), start=1):
        keys.add(sc.class_key)
        if count % RSS_EVERY == 0:
            rss[str(count)] = _peak_rss_mb()
    cpu = time.process_time() - cpu
    times = e.stats.times
    found = len(times)
    marks = {str(k): times[k - 1] for k in (10, 50, 200, 1000, n) if k <= found}
    blocks = []
    for start in range(0, found - 99, 100):
        t0 = times[start - 1] if start else 0.0
        blocks.append(100 / (times[start + 99] - t0))
    per_model_50 = (times[49] - times[9]) / 40 if found >= 50 else None
    tail = min(found, 1000)
    per_model_end = (times[tail - 1] - times[tail - 41]) / 40 if found >= 50 else None
    ratio = per_model_end / per_model_50 if per_model_50 and per_model_end else None
    sustained = (found - 1) / (times[-1] - times[0]) if found > 1 else 0.0
    return {
        "scenario": name,
        "n": found,
        "distinct_classes": len(keys),
        "rejected": e.stats.rejected,
        "n_slices": e.stats.n_slices,
        "time_to": marks,
        "rate_per_block_of_100": blocks,
        "sustained_rate": sustained,
        "time_per_model_end_over_50": ratio,
        "peak_rss_mb": _peak_rss_mb(),
        "peak_rss_mb_at": rss,
        "enumerator_cpu_ms_per_model": 1000 * cpu / found if found else None,
        "quick_check_fallbacks": getattr(getattr(e, "_checker", None), "fallbacks", None),
    }


RSS_EVERY = 1000
""" Models between two readings of the peak memory """


def _peak_rss_mb() -> float:
    """This process's peak resident memory so far [MB]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the figures, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=1000, help="scenarios (default 1000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--default-only", action="store_true", help="skip the --quick-checks comparison run"
    )
    args = parser.parse_args(argv)
    r = run(args.n, args.seed)
    _print("default search", r)
    if args.default_only:
        print(f"wrote {write_json('enumerate', r)}")
        return 0
    q = run(args.n, args.seed, quick=True)
    _print("--quick-checks", q)
    r["quick_checks"] = q
    r["quick_over_default"] = (
        q["sustained_rate"] / r["sustained_rate"] if r["sustained_rate"] else None
    )
    print(f"quick checks / default, sustained rate, same run: {r['quick_over_default']:.2f}")
    print(f"wrote {write_json('enumerate', r)}")
    return 0


def _print(label: str, r: dict[str, Any]) -> None:
    print(
        f"{label}: {r['n']} verified scenarios, {r['distinct_classes']} distinct classes "
        f"(N = {r['n_slices']})"
    )
    for k, t in r["time_to"].items():
        print(f"  time to model {k:>5}: {t:7.2f} s")
    blocks = ", ".join(f"{b:.1f}" for b in r["rate_per_block_of_100"])
    print(f"  models/s per block of 100: {blocks}")
    print(f"  sustained rate: {r['sustained_rate']:.1f} scenarios/s (target >= 25)")
    ratio = r["time_per_model_end_over_50"]
    if ratio is not None:
        print(f"  time per model at the end / at 50: {ratio:.2f} (target <= 1.5)")
    print(f"  peak RSS so far: {r['peak_rss_mb']:.0f} MB")
    if r.get("peak_rss_mb_at"):
        marks = ", ".join(f"{k}: {v:.0f}" for k, v in r["peak_rss_mb_at"].items())
        print(f"  peak RSS [MB] after models {marks}")
    cpu = r["enumerator_cpu_ms_per_model"]
    if cpu is not None:
        fallbacks = r["quick_check_fallbacks"]
        more = f"; quick checks run again in full: {fallbacks}" if fallbacks is not None else ""
        print(f"  CPU of the enumerating process: {cpu:.1f} ms per model (verifier apart{more})")


if __name__ == "__main__":
    raise SystemExit(main())
