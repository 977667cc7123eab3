"""Run every benchmark, print their tables, and regenerate the README's performance section.

Run: ``python -m benchmarks [--quick] [--only NAME ...] [--no-readme]`` (or ``tscenv bench`` in
a checkout). Each benchmark writes ``benchmarks/results/NAME.json`` with the machine
description. In the README section between ``<!-- bench:start -->`` and ``<!-- bench:end -->``,
each benchmark has a part between ``<!-- bench:NAME:start -->`` and ``<!-- bench:NAME:end -->``;
the parts whose result file exists are rebuilt from it, so that they show the last measured
figures and where they came from, while the other parts and the notes written between parts
stay (the agent table, between ``<!-- agents:start -->`` and ``<!-- agents:end -->``, is
rewritten by a full run of ``benchmarks.agents``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.common import read_results, replace_section, training_summary
from tscenv.scenario.io import atomic_write

BENCHMARKS = (
    "solve_paper",
    "enumerate",
    "siblings",
    "verify_speed",
    "workers",
    "peers",
    "scaling",
    "tracking",
    "env_speed",
    "profile",
    "agents",
)
""" In the order they run """
QUICK_SKIP = frozenset({"workers"})
""" Not run by ``--quick`` (it would take the run past three minutes; its figures stay) """
QUICK_ARGS: dict[str, list[str]] = {
    "solve_paper": ["--seeds", "3"],
    "enumerate": ["-n", "100"],
    "siblings": ["--quick"],
    "verify_speed": ["--quick"],
    "workers": [],
    "peers": ["--quick"],
    "scaling": ["--quick"],
    "tracking": ["--quick"],
    "env_speed": ["--quick"],
    "profile": ["--quick"],
    "agents": ["--quick"],
}
ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
START, END = "<!-- bench:start -->", "<!-- bench:end -->"


def _f(v: Any, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def part_markers(name: str) -> tuple[str, str]:
    """The markers around one benchmark's part of the performance section."""
    return f"<!-- bench:{name}:start -->", f"<!-- bench:{name}:end -->"


def parts() -> dict[str, list[str]]:
    """Each benchmark's part of the performance section, for the result files there are.

    A benchmark without a result file has no part: :func:`update_readme` then leaves its part
    of the README as it is.
    """
    out: dict[str, list[str]] = {}
    machine = None
    d = read_results("solve_paper")
    if d:
        machine = d["machine"]
        out["solve_paper"] = [
            "First solution of the paper's four demonstrations, median over "
            f"{d['rows'][0]['seeds']} seeds (`python -m benchmarks.solve_paper`; the paper "
            f"reports < {d['paper_seconds']:g} s each with Z3 4.8). The first solution is "
            "`tscenv solve`'s, start-up aside: the check with the canonical labels in, then the "
            "extraction; beside it, measured in the same run, the previous way (a check without "
            "the labels, then one with them added):",
            "",
            "| scenario | N | variables | assertions | encode s | check s | first solution s "
            "| labels after s | ratio |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        out["solve_paper"] += [
            f"| {r['scenario']} | {r['n_slices']} | {r['variables']} | {r['assertions']} | "
            f"{_f(r['encode_s'])} | {_f(r['check_s'])} | {_f(r['first_solution_s'])} | "
            f"{_f(r.get('labels_after_s'))} | "
            f"{_f(r.get('labels_after_over_first'))} |"
            for r in d["rows"]
        ]
    d = read_results("enumerate")
    if d:
        marks = ", ".join(f"{k}: {v:.1f} s" for k, v in d["time_to"].items())
        out["enumerate"] = [
            f"All-SMT enumeration of the overtaking (`python -m benchmarks.enumerate`): {d['n']} "
            f"verified, monitored scenarios, {d['distinct_classes']} distinct classes; time to "
            f"model {marks}; sustained {_f(d['sustained_rate'], 1)} scenarios/s; time per model "
            f"at the end / at 50: {_f(d['time_per_model_end_over_50'])}; peak RSS "
            f"{d['peak_rss_mb']:.0f} MB.",
        ]
        q = d.get("quick_checks")
        if q:
            out["enumerate"] += [
                "",
                f"With `tscenv sample --quick-checks` (another search, so another library), "
                f"same run: sustained {_f(q['sustained_rate'], 1)} scenarios/s "
                f"({_f(d['quick_over_default'])} times the default), time per model at the "
                f"end / at 50: {_f(q['time_per_model_end_over_50'])}.",
            ]
    for name, section in (
        ("siblings", _siblings_section),
        ("verify_speed", _verify_speed_section),
        ("workers", _workers_section),
        ("peers", _peers_section),
    ):
        d = read_results(name)
        if d:
            out[name] = _trimmed(section(d))
    d = read_results("scaling")
    if d:
        out["scaling"] = [
            "Scaling (`python -m benchmarks.scaling`, plot in `benchmarks/results/scaling.png`):",
            "",
            "| variant | first solution s | models / s |",
            "|---|---|---|",
        ]
        for items in d["groups"].values():
            out["scaling"] += [
                f"| {r['variant']} | {_f(r['first_solution_s'])} | {_f(r['models_per_s'], 1)} |"
                for r in items
            ]
    d = read_results("tracking")
    if d:
        units = d.get("units", {})
        metrics = list(d.get("max", {}))
        out["tracking"] = [
            "Follower tracking error, maximum over the replayed scenarios "
            "(`python -m benchmarks.tracking`; the paper's Table 3 in brackets):",
            "",
            "| | " + " | ".join(f"{m} [{units.get(m, '')}]" for m in metrics) + " |",
            "|---|" + "---|" * len(metrics),
        ]
        paper = d.get("paper_carla_max", {})
        out["tracking"].append(
            "| all | "
            + " | ".join(f"{_f(d['max'][m], 3)} [{paper.get(m, '-')}]" for m in metrics)
            + " |"
        )
    d = read_results("env_speed")
    if d:
        med = d["median_steps_per_second"]
        speeds = ", ".join(f"{k}: {v:.0f} steps/s" for k, v in med.items())
        ratio = d.get("ratio")
        out["env_speed"] = [
            f"Environment speed (`python -m benchmarks.env_speed`): {speeds}"
            + (f"; ratio {ratio:.2f}." if isinstance(ratio, (int, float)) else "."),
        ]
    d = read_results("agents")
    if d and d.get("training"):
        trained = training_summary(d["training"], "; ")
        out["agents"] = [
            f"Agent training (`python -m benchmarks.agents`{' --quick' if d.get('quick') else ''}"
            f"): {trained}; the agent table is in [Environments](#environments).",
        ]
    if machine:
        out["machine"] = [
            f"Measured with Python {machine['python']}, z3 {machine['z3']}, on {machine['cpus']} "
            f"CPUs ({machine['platform']}). Regenerate with `python -m benchmarks` "
            "(`--quick`: about three minutes).",
        ]
    return out


def _trimmed(lines: list[str]) -> list[str]:
    """``lines`` without the blank lines at their end."""
    while lines and not lines[-1]:
        lines = lines[:-1]
    return lines


def _wrapped(name: str, lines: list[str]) -> str:
    """One part between its markers."""
    start, end = part_markers(name)
    return "\n".join([start, "", *lines, "", end])


def render() -> str:
    """Return the README's whole performance section, built from the result files."""
    body = [_wrapped(name, lines) for name, lines in parts().items()]
    return "\n\n".join([START + "\n\n## Performance", *body, END])


PEER_SCENARIOS = {
    "overtake": "the overtaking",
    "left_turn": "the left turn: the ego waits in its lane until the oncoming car has passed",
    "overtake_oncoming": (
        "the hard case (`benchmarks/scenarios/overtake_oncoming.yaml`): the ego passes a slow car "
        "and cuts into the gap ahead of it before an oncoming car arrives"
    ),
}
""" How the README names each scenario of ``benchmarks.peers`` """


def _peers_section(d: dict[str, Any]) -> list[str]:
    """Every scenario's behaviour table, grid key, and rejection reasons (``benchmarks.peers``).

    Results written before the behaviour key (one table, no ``scenarios``) render nothing.
    """
    scenarios = d.get("scenarios")
    if not isinstance(scenarios, dict) or not scenarios:
        return []
    out = [
        "All-SMT against rejection sampling, one judge, same run (`python -m benchmarks.peers`; "
        "the peers and the judge are described in its module doc). A run's behaviour is the "
        "judge's, from its sampled states: every vehicle's lane at every second, initial speeds "
        "in 2 m/s bins, initial gaps in 10 m bins; two runs are distinct when their behaviours "
        "differ.",
        "",
    ]
    for name, s in scenarios.items():
        out += _peers_scenario(name, s)
    return out


def _ratios(ratios: dict[str, dict[str, float | None]]) -> str:
    """Per peer, a generator's ratios per second and in the budget, as one clause."""
    return "; ".join(
        f"{k}: "
        + ", ".join(
            f"{what} {'-' if v.get(key) is None else f'{v[key]:.2f}x'}"
            for key, what in (
                ("behaviours_per_second", "per second"),
                ("behaviours_in_budget", "in the budget"),
            )
        )
        for k, v in ratios.items()
    )


def _peers_scenario(name: str, d: dict[str, Any]) -> list[str]:
    """One scenario's behaviour table, ratios, grid line, grid-key table and rejections."""
    budget = d.get("budget_s")
    grid = d.get("grid") or {}
    feasible = grid.get("feasible")
    quick = " (`--quick`)" if d.get("quick") else ""
    out = [
        f"**{d.get('description', name)}**, {PEER_SCENARIOS.get(name, name)}{quick}:",
        "",
        f"| generator | attempts | valid | distinct behaviours | distinct / valid | s | "
        f"distinct / s | distinct in {_f(budget, 0)} s | scene patterns | grid cells hit |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d["rows"]:
        cells = "-" if r.get("cells_hit") is None else f"{r['cells_hit']} / {feasible}"
        out.append(
            f"| {r['generator']} | {r['attempts']} | {r['valid']} | "
            f"{r['distinct_behaviours']} | {_f(r['distinct_per_valid'])} | "
            f"{_f(r['seconds'], 1)} | {_f(r['behaviours_per_second'])} | "
            f"{r['behaviours_in_budget']} | {r['scene_patterns']} | {cells} |"
        )
    out += ["", "all-SMT / peer (- where the peer found none): " + _ratios(d["ratios"]) + "."]
    if d.get("sibling_ratios"):
        out += [
            "",
            _sibling_label(d) + _ratios(d["sibling_ratios"]) + ".",
        ]
    smt = d["rows"][-1]
    if grid:
        out += [
            "",
            f"Grid `{' x '.join(grid['axes'])}`: the sweep decides {feasible} cells feasible "
            f"and {grid['infeasible']} infeasible"
            + (f" ({grid['undecided']} undecided)" if grid.get("undecided") else "")
            + f" in {_f(grid['sweep_s'], 1)} s; with its "
            f"witnesses all-SMT hits {smt.get('cells_hit', '-')} of them "
            f"({smt.get('cells_hit_by_enumeration', '-')} by the enumerated models alone). "
            f"all-SMT's models are distinct by its own class key "
            f"({smt.get('own_distinct_classes', '-')}); the table counts the judge's behaviours.",
        ]
    out += _peers_grid_key(d.get("grid_key"), budget, feasible)
    reasons = [
        f"{r['generator']}: " + ", ".join(f"{k} {v}" for k, v in list(r["rejections"].items())[:4])
        for r in d["rows"]
        if r.get("rejections")
    ]
    if reasons:
        out += ["", "Rejected by (first failing check): " + "; ".join(reasons) + "."]
    return [*out, ""]


def _peers_grid_key(g: dict[str, Any] | None, budget: Any, feasible: Any) -> list[str]:
    """The peers' second table: every generator counted by its runs' grid cells."""
    if not g:
        return []

    def seconds(v: Any) -> str:
        return "never" if v is None else f"{v:.1f}"

    complete = {None: "cannot tell", True: "yes (UNSAT)", False: "no"}
    feasible = "-" if feasible is None else feasible
    out = [
        "",
        "Grid key: the same runs counted by their cell of the grid (the judge's, from the "
        "sampled states); `all-SMT grid` enumerates on the grid's binned features alone:",
        "",
        f"| generator | grid cells | s | cells / s | cells in {_f(budget, 0)} s | "
        "s to 25% / 50% / 100% | complete |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in g["rows"]:
        to = " / ".join(seconds(r["time_to"].get(k)) for k in ("25%", "50%", "100%"))
        out.append(
            f"| {r['generator']} | {r['cells']} / {feasible} | {_f(r['seconds'], 1)} | "
            f"{_f(r['grid_distinct_per_second'])} | {r['cells_in_budget']} | {to} | "
            f"{complete.get(r['complete'], '-')} |"
        )
    ratios = [
        f"{k}: "
        + ", ".join(
            f"{what} {'-' if v.get(key) is None else f'{v[key]:.2f}x'}"
            for key, what in (
                ("cells_in_budget", "in the budget"),
                ("grid_distinct_per_second", "per second"),
            )
        )
        for k, v in g["ratios"].items()
    ]
    s = g.get("all_smt") or {}
    out += [
        "",
        "all-SMT grid / peer (- where the peer found none): " + "; ".join(ratios) + ".",
    ]
    if s:
        out += [
            "",
            f"all-SMT grid: {s['models']} models ({s['open_bin_models']} in the open outer "
            f"bins), stopped by `{s['stopped_by']}`; its cells are the sweep's feasible ones: "
            f"{'yes' if s['cells_are_the_sweeps']['judged'] else 'no'}; models whose encoded "
            f"cell differs from the judge's: {s['encoded_cell_mismatches']}; rejected by the "
            f"judge: {s['judge_rejected']}.",
        ]
    return out


def _sibling_label(d: dict[str, Any]) -> str:
    """The peers' siblings row and its options, as the ratios' heading."""
    blends = d.get("blends")
    if blends:
        options = f"--siblings {d['siblings']} --blends {blends}"
        return f"all-SMT K={d['siblings']}+{blends} (`{options}`) / peer: "
    return f"all-SMT K={d['siblings']} (`--siblings {d['siblings']}`) / peer: "


def _siblings_section(d: dict[str, Any]) -> list[str]:
    """The siblings' table per scenario (``benchmarks.siblings``)."""
    from benchmarks.siblings import table_lines

    out = [
        "Siblings (`tscenv sample --siblings K`, `python -m benchmarks.siblings`): after each "
        "model, up to K more classes from its convex cell, on a solver of their own (the same "
        "scenes, scene timing and heading labels; other speeds, gaps and lanes over time; "
        "[docs/encoding.md](docs/encoding.md#siblings-several-classes-from-one-models-cell---"
        "siblings-k)). K+B adds up to B blends per cell (`--blends B`): convex combinations "
        "of the cell's models, with no solver check "
        "([docs/encoding.md](docs/encoding.md#blends-convex-combinations-of-a-cells-models---"
        "blends-b)). Whole runs, verification on other processes as `tscenv sample` does it "
        "(one per core, here 2), the configurations in turn in one run; behaviours, lane "
        "patterns, speed-gap bins and scene timings are counted from the trajectories:",
        "",
    ]
    for name, rows in d["scenarios"].items():
        out += [f"**{name}**:", "", *table_lines(rows), ""]
    return out


def _repeats(count: int) -> str:
    """``one run`` or ``medians of K repeats``."""
    return "one run" if count == 1 else f"medians of {count} repeats"


def _verify_speed_section(d: dict[str, Any]) -> list[str]:
    """The verifier's and the monitor's time per scenario (``benchmarks.verify_speed``)."""
    from benchmarks.verify_speed import table_lines

    return [
        "The independent checks per scenario (`python -m benchmarks.verify_speed`): the "
        "verifier, the scene monitor, and both (`tscenv.verify.accepts`, what every emitted "
        f"scenario passes), on the first {d['n']} scenarios of each shipped library (at most "
        f"the library) and on {d['n']} enumerated ones of the four-vehicle hard case "
        f"(`overtake_oncoming`, see the peers below), {_repeats(d['repeats'])}, one process:",
        "",
        *table_lines(d["rows"]),
    ]


def _workers_section(d: dict[str, Any]) -> list[str]:
    """The parallel enumeration's table and its scaling model."""
    out = [
        f"Parallel enumeration (`python -m benchmarks.workers`): {d['n']} overtakings, medians "
        f"of {d['repeats']} runs, each run beside a bare z3 loop of the project's encoding and "
        "blocking clauses (no steering, extraction or verification) measured in the same repeat:",
        "",
        "| run | s | scenarios / s | time / bare loop |",
        "|---|---|---|---|",
    ]
    out += [
        f"| {r['run']} | {_f(r['seconds'], 1)} | {_f(r['per_second'], 1)} | "
        f"{_f(r['time_over_bare'])} |"
        for r in d["rows"]
    ]
    sp = d["speedup"]
    same = "yes" if d["same_library_for_1_and_2_workers"] else "NO"
    m = d["model"]
    out += [
        "",
        f"2 workers against 1 worker: {_f(sp['2_workers_over_1'])}x; against one solver: "
        f"{_f(sp['2_workers_over_one_solver'])}x; the same library on 1 and 2 workers: {same}. "
        f"Scaling model, fitted on {m['cubes']} cubes ({m['models']} models on one worker): "
        f"first model of a cube {_f(m['first_model_s'])} s, then "
        f"{1000 * m['per_model_s']:.0f} ms per model, merge {1000 * m['merge_per_model_s']:.1f} "
        "ms per model; predicted wall time on K workers with K cubes (assumptions in the "
        "module doc):",
        "",
        "| workers | 300 models s | 1000 models s | 10000 models s |",
        "|---|---|---|---|",
    ]
    out += [
        f"| {k} | " + " | ".join(_f(t, 1) for t in by_n.values()) + " |"
        for k, by_n in m["predicted_seconds"].items()
    ]
    two = next((r for r in d["rows"] if r["run"].endswith(", 2 workers")), None)
    predicted = m["predicted_seconds"].get("2", {}).get(str(d["n"]))
    if two and predicted:
        out += [
            "",
            f"Check of the model: for {d['n']} models on 2 workers it predicts "
            f"{_f(predicted, 1)} s, against {_f(two['seconds'], 1)} s measured on "
            f"{d['cubes']} cubes (measured / predicted {_f(two['seconds'] / predicted)}). A "
            "cube worker verifies its own models in its process, where one solver hands them "
            "to a verifier process on the other core: so 1 worker is slower than one solver.",
        ]
    out.append("")
    return out


def update_readme(path: Path = README) -> bool:
    """Renew the parts of the README's performance section that have results; say if it changed.

    Each part (one benchmark's, between :func:`part_markers`) whose result file exists is
    replaced; a part the section lacks is added at its end. Parts without a result file, and
    whatever is written between the parts (notes on a run, by hand), stay as they are. A README
    without the section gets the whole of it appended.
    """
    text = path.read_text(encoding="utf-8")
    if START not in text or END not in text:
        return replace_section(path, START, END, render(), append=True)
    head, rest = text.split(START, 1)
    section, tail = rest.split(END, 1)
    for name, lines in parts().items():
        start, end = part_markers(name)
        part = _wrapped(name, lines)
        if start in section and end in section:
            before, after = section.split(start, 1)
            section = before + part + after.split(end, 1)[1]
        else:
            section = section.rstrip("\n") + "\n\n" + part + "\n\n"
    new = head + START + section + END + tail
    if new == text:
        return False
    atomic_write(path, new)
    return True


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks and regenerate the README section."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small runs (about three minutes)")
    parser.add_argument("--only", nargs="+", choices=BENCHMARKS, help="run only these")
    parser.add_argument("--no-readme", action="store_true", help="do not touch README.md")
    args = parser.parse_args(argv)
    failed = []
    for name in args.only or BENCHMARKS:
        if args.quick and not args.only and name in QUICK_SKIP:
            continue
        print(f"== {name}", flush=True)
        start = time.perf_counter()
        # Each benchmark in its own process: clean peak-memory figures, no shared caches.
        extra = QUICK_ARGS[name] if args.quick else []
        code = subprocess.call([sys.executable, "-m", f"benchmarks.{name}", *extra], cwd=ROOT)
        print(f"== {name}: {time.perf_counter() - start:.0f} s", flush=True)
        if code:
            failed.append(name)
    if not args.no_readme and update_readme():
        print(f"updated the performance section of {README}")
    if failed:
        print(f"failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
