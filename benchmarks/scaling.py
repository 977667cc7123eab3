"""How solving scales with the scenario: slices, vehicles, heading intervals (the overtaking).

Run: ``python -m benchmarks.scaling [--quick] [--models 50] [--variant NAME ...]``. For each
variant of the bundled overtaking it measures the first-solution time (encoding plus first check)
and the enumeration rate of the next models (each verified and monitored), as medians over seeds,
and draws ``benchmarks/results/scaling.png``. Variants: N = 10 to 60 slices; 2 to 6 vehicles
(extra traffic: cars in the left lane far ahead, which the ego must not hit); 2 and 4 heading
intervals per vehicle. ``--variant`` runs only the variants named (``N=60``, ``6 vehicles``) and
keeps the other rows of the last run. Writes ``benchmarks/results/scaling.json``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from benchmarks.common import RESULTS, median, read_results, write_json
from tscenv.data import bundled_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import parse_scenario

EXTRA = """  car{k}:
    heading_intervals_deg: [[0, 0], [-10, 10]]
"""
EXTRA_ALWAYS = """  - speed(car{k}, 20, 30)
  - in_lane(car{k}, left)
  - ahead_of(car{k}, ego, {gap})
"""


def variant(slices: int = 20, vehicles: int = 2, intervals: int = 2) -> str:
    """Return the YAML of an overtaking variant."""
    text = bundled_scenario("overtake").read_text(encoding="utf-8")
    text = text.replace("  slices: 20\n", f"  slices: {slices}\n")
    if intervals == 4:
        text = text.replace(
            "heading_intervals_deg: [[0, 0], [-10, 10]]",
            # Nested intervals: the tighter ones give smaller boxes. Adjacent ones that only share
            # a boundary heading ([0, 10] beside [-10, 0]) are far slower to solve (see notes).
            "heading_intervals_deg: [[0, 0], [-5, 5], [-10, 10], [-20, 20]]",
        )
    extra = "".join(EXTRA.format(k=k) for k in range(3, vehicles + 1))
    always = "".join(EXTRA_ALWAYS.format(k=k, gap=60 * (k - 2)) for k in range(3, vehicles + 1))
    # The extra actors go at the end of the actors: block, before the next top-level key.
    after_actors = next(k for k in ("quantities:\n", "constraints:\n") if k in text)
    text = text.replace(after_actors, extra + after_actors, 1)
    return text.replace("always:\n", "always:\n" + always, 1)


def measure(name: str, yaml: str, seeds: int, models: int) -> dict[str, Any]:
    """First-solution time and models per second of one variant, medians over seeds."""
    spec = parse_scenario(yaml, name=name)
    first, rates = [], []
    for seed in range(seeds):
        e = Enumerator(spec, config=SolverConfig(seed=seed, timeout=300))
        start = time.perf_counter()
        for found, _ in enumerate(e.run(models + 1)):
            if found == 0:
                first.append(time.perf_counter() - start)
        t = e.stats.times
        if len(t) > 1:
            rates.append((len(t) - 1) / (t[-1] - t[0]))
    return {
        "variant": name,
        "first_solution_s": median(first),
        "models_per_s": median(rates) if rates else 0.0,
        "seeds": seeds,
        "models": models,
    }


def main(argv: list[str] | None = None) -> int:
    """Run every variant, print the table, write JSON and the plot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="1 seed, 10 models, no variant over 3 vehicles, 2 intervals or 20 slices",
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--models", type=int, default=50)
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="NAME",
        help="run only this variant (repeatable), keeping the last run's other rows",
    )
    args = parser.parse_args(argv)
    seeds, models = (1, 10) if args.quick else (args.seeds, args.models)
    groups: dict[str, list[tuple[str, str]]] = {
        "slices": [
            (f"N={n}", variant(slices=n))
            for n in ((10, 20) if args.quick else (10, 20, 30, 40, 50, 60))
        ],
        "vehicles": [
            (f"{v} vehicles", variant(vehicles=v))
            for v in ((2, 3) if args.quick else (2, 3, 4, 5, 6))
        ],
        "intervals": [
            (f"{i} intervals", variant(intervals=i)) for i in ((2,) if args.quick else (2, 4))
        ],
    }
    known = {name for variants in groups.values() for name, _ in variants}
    unknown = sorted(set(args.variant) - known)
    if unknown:
        parser.error(f"no variant {', '.join(unknown)}; the variants: {', '.join(sorted(known))}")
    previous = _previous() if args.variant else {}
    rows: dict[str, list[dict[str, Any]]] = {}
    print(f"{'variant':<14} {'first s':>8} {'models/s':>9}")
    for group, variants in groups.items():
        rows[group] = []
        for name, yaml in variants:
            if args.variant and name not in args.variant:
                if name in previous:
                    rows[group].append(previous[name])
                continue
            r = measure(name, yaml, seeds, models)
            rows[group].append(r)
            print(f"{name:<14} {r['first_solution_s']:>8.2f} {r['models_per_s']:>9.1f}", flush=True)
    path = write_json("scaling", {"groups": rows})
    _plot(rows)
    print(f"wrote {path} and {RESULTS / 'scaling.png'}")
    return 0


def _previous() -> dict[str, dict[str, Any]]:
    """The rows of the last run's ``scaling.json`` by variant name (empty if there is none)."""
    groups = (read_results("scaling") or {}).get("groups", {})
    return {r["variant"]: r for items in groups.values() for r in items}


def _plot(rows: dict[str, list[dict[str, Any]]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(rows), figsize=(4 * len(rows), 5.5), squeeze=False)
    for col, (group, items) in enumerate(rows.items()):
        names = [r["variant"] for r in items]
        axes[0, col].bar(names, [r["first_solution_s"] for r in items], color="tab:blue")
        axes[0, col].set_title(f"first solution [s] by {group}", fontsize=9)
        axes[1, col].bar(names, [r["models_per_s"] for r in items], color="tab:green")
        axes[1, col].set_title(f"models per second by {group}", fontsize=9)
        for ax in axes[:, col]:
            ax.tick_params(labelsize=7)
    fig.tight_layout()
    RESULTS.mkdir(parents=True, exist_ok=True)
    fig.savefig(RESULTS / "scaling.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
