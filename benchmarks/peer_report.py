"""The printed tables of ``benchmarks.peers``: behaviours per generator, and the grid key."""

from __future__ import annotations

from typing import Any


def _times(v: float | None) -> str:
    return "inf (none)" if v is None else f"{v:.2f}x"


def report(
    scenario: str,
    rows: list[dict[str, Any]],
    ratios: dict[str, dict[str, float | None]],
    budget: float,
    grid: dict[str, Any],
    witness_hits: int,
) -> None:
    """Print the behaviour table, the ratios all-SMT / peer, and every peer's rejections."""
    feasible = grid["feasible"]
    print(f"{scenario}: behaviours (the judge's, from the sampled states)")
    print(
        f"{'generator':<15} {'attempts':>8} {'valid':>6} {'distinct':>8} {'d/valid':>7} "
        f"{'s':>7} {'distinct/s':>10} {f'in {budget:g} s':>8} {'first s':>7} {'scenes':>6} "
        f"{'lanes':>6} {'cells':>7}"
    )
    for r in rows:
        share = "-" if r["distinct_per_valid"] is None else f"{r['distinct_per_valid']:.2f}"
        first = "never" if r["first_valid_s"] is None else f"{r['first_valid_s']:.1f}"
        print(
            f"{r['generator']:<15} {r['attempts']:>8} {r['valid']:>6} "
            f"{r['distinct_behaviours']:>8} {share:>7} {r['seconds']:>7.1f} "
            f"{r['behaviours_per_second']:>10.2f} {r['behaviours_in_budget']:>8} {first:>7} "
            f"{r['scene_patterns']:>6} {r['lane_patterns']:>6} {r['cells_hit']:>3}/{feasible:<3}"
        )
    for name, v in ratios.items():
        print(
            f"all-SMT / {name}: distinct/s {_times(v['behaviours_per_second'])}, "
            f"in budget {_times(v['behaviours_in_budget'])}"
        )
    smt = rows[-1]
    print(
        f"grid {' x '.join(grid['axes'])}: {feasible} feasible cells (sweep SAT), "
        f"{grid['infeasible']} UNSAT, {grid['undecided']} undecided; the sweep's witnesses hit "
        f"{witness_hits} of them"
        f"{', all judged valid' if grid['witnesses_judged_valid'] else ', NOT all judged valid'}"
    )
    print(
        f"all-SMT: {smt['own_distinct_classes']} distinct by its own class key; its enumerated "
        f"models hit {smt['cells_hit_by_enumeration']} cells, with the sweep's witnesses "
        f"{smt['cells_hit']}"
    )
    for r in rows:
        if r["rejections"]:
            first = ", ".join(f"{k} {v}" for k, v in r["rejections"].items())
            every = ", ".join(f"{k} {v}" for k, v in r["failing_checks"].items())
            print(f"{r['generator']} rejected by (first failing check): {first}")
            print(f"{r['generator']} failing checks (every one): {every}")


def _seconds(v: float | None) -> str:
    return "never" if v is None else f"{v:.1f}"


def report_grid(
    rows: list[dict[str, Any]],
    ratios: dict[str, dict[str, float | None]],
    summary: dict[str, Any],
    budget: float,
    feasible: int,
) -> None:
    """Print the grid key's table, its ratios, and how the grid enumeration ended."""
    print(f"grid key (the judge's cell of a valid run; {feasible} feasible cells):")
    print(
        f"{'generator':<15} {'cells':>7} {'s':>7} {'cells/s':>8} {f'in {budget:g} s':>8} "
        f"{'to 25%':>7} {'to 50%':>7} {'to 100%':>7} complete"
    )
    for r in rows:
        to = [_seconds(r["time_to"][k]) for k in ("25%", "50%", "100%")]
        complete = {None: "cannot tell", True: "yes (UNSAT)", False: "no"}[r["complete"]]
        print(
            f"{r['generator']:<15} {r['cells']:>3}/{feasible:<3} {r['seconds']:>7.1f} "
            f"{r['grid_distinct_per_second']:>8.2f} {r['cells_in_budget']:>8} "
            f"{to[0]:>7} {to[1]:>7} {to[2]:>7} {complete}"
        )
    for name, v in ratios.items():
        print(
            f"all-SMT grid / {name}: in budget {_times(v['cells_in_budget'])}, "
            f"/s {_times(v['grid_distinct_per_second'])}"
        )
    print(
        f"all-SMT grid ({'; '.join(summary['features'])}): {summary['models']} models, stopped by "
        f"{summary['stopped_by']}; {summary['open_bin_models']} in open bins; judge rejected "
        f"{summary['judge_rejected']}; encoded cell != judge's cell: "
        f"{summary['encoded_cell_mismatches']}; cells = the sweep's feasible: "
        f"{summary['cells_are_the_sweeps']}"
    )
