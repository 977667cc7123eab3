"""First-solution time of the paper's four demonstrations (Table 2), median over seeds.

Run: ``python -m benchmarks.solve_paper [--seeds 5]``. For each bundled scenario it builds the
encoding and solves it once per seed (z3 ``random_seed``), and prints the median of the encoding
time, the time of the rest (checks and extraction) and their sum (the first-solution time, that
of ``tscenv solve`` without the start-up), the encoding size and N. The
paper reports < 10 s per demonstration on a laptop with Z3 4.8. Writes
``benchmarks/results/solve_paper.json``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from benchmarks.common import median, write_json
from tscenv.data import bundled_scenario
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.solve.scenario import concrete_from_model, solve_scenario
from tscenv.solve.solver import check
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import verify_scenario

DEMOS = ("overtake", "left_turn", "right_turn", "parking")
""" The four demonstrations of section 6 """
PAPER_SECONDS = 10.0
""" The paper's bound on each demonstration's solve time """


def bench_one(name: str, seeds: int) -> dict[str, Any]:
    """Solve demonstration ``name`` once per seed, as ``tscenv solve`` does; return medians.

    The first-solution time is ``solve_scenario``'s (encoding, checks, extraction); the
    encoding time is that of building the encoding alone, once more, and the check time the
    difference.
    """
    spec = load_scenario(bundled_scenario(name))
    n = spec.time.max_slices
    encode, solve, total, previous = [], [], [], []
    size = (0, 0)
    verified = True
    for seed in range(seeds):
        t0 = time.perf_counter()
        ScenarioEncoding(spec, n)
        encode.append(time.perf_counter() - t0)
        config = SolverConfig(seed=seed, timeout=120.0)
        result = solve_scenario(spec, config, slices=n)
        total.append(result.seconds)
        solve.append(max(0.0, result.seconds - encode[-1]))
        size = (result.variables, result.assertions)
        verified &= verify_scenario(result.scenario).ok and result.canonical
        previous.append(_labels_after(spec, n, config))
    return {
        "scenario": name,
        "n_slices": n,
        "variables": size[0],
        "assertions": size[1],
        "seeds": seeds,
        "encode_s": median(encode),
        "check_s": median(solve),
        "first_solution_s": median(total),
        "first_solution_all_s": total,
        "labels_after_s": median(previous),
        "labels_after_over_first": median(previous) / median(total),
        "all_verified": verified,
    }


def _labels_after(spec: ScenarioSpec, n: int, config: SolverConfig) -> float:
    """The baseline, in the same run: a check without the labels, then one with them added.

    That was ``tscenv solve``'s way before it checked with the labels first; the time of the
    same steps (encoding, checks, extraction, size) [s].
    """
    start = time.perf_counter()
    enc = ScenarioEncoding(spec, n, canonical=False)
    result = check(enc, config, core=False, refine=enc.add_canonical)
    concrete_from_model(enc, result.model, seed=config.seed)
    enc.size()
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print a table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds per scenario (default 5)")
    args = parser.parse_args(argv)
    rows = [bench_one(name, args.seeds) for name in DEMOS]
    print(f"median over {args.seeds} seeds (paper: < {PAPER_SECONDS:g} s each)")
    header = f"{'scenario':<11} {'N':>3} {'vars':>5} {'asserts':>7} "
    header += f"{'encode s':>9} {'check s':>8} {'first s':>8} {'after s':>8} {'ratio':>6}"
    print(header + f" {'verified':>8}")
    for r in rows:
        print(
            f"{r['scenario']:<11} {r['n_slices']:>3} {r['variables']:>5} {r['assertions']:>7} "
            f"{r['encode_s']:>9.2f} {r['check_s']:>8.2f} {r['first_solution_s']:>8.2f} "
            f"{r['labels_after_s']:>8.2f} {r['labels_after_over_first']:>6.2f} "
            f"{'yes' if r['all_verified'] else 'NO':>8}"
        )
    print("after s: labels added after a check without them (the previous way), same run")
    path = write_json("solve_paper", {"paper_seconds": PAPER_SECONDS, "rows": rows})
    print(f"wrote {path}")
    return 0 if all(r["all_verified"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
