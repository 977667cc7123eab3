"""The Quickstart's main job: the pipeline end to end on the bundled overtaking.

It solves the overtaking once and plots it (as Fig. 6 of the paper does), enumerates a small
library of distinct scenarios, checks all of them with the independent verifier and the scene
monitor, draws how the library spreads (every ego path, the initial speeds and gaps) and its
feature histograms, decides a small coverage sweep, and writes a
short Markdown report that links everything. If the replay stage is installed, it also renders
one scenario replayed in highway-env.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from tscenv.data import bundled_scenario
from tscenv.evaluation.plots import plot_scenario
from tscenv.evaluation.spread import plot_spread
from tscenv.evaluation.stats import library_stats, plot_stats
from tscenv.evaluation.sweep_plot import plot_sweep
from tscenv.scenario.behaviour import scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library, write_scenario
from tscenv.solve.library import sample_library
from tscenv.solve.scenario import solve_scenario
from tscenv.solve.sweep import parse_axis, run_sweep
from tscenv.solve.sweep_files import write_sweep
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify import accepts

LIBRARY_SIZE = 30
""" Scenarios the demo enumerates """
SWEEP = ("other.v@0=4:26:2",)
""" The demo's coverage grid: the overtaken vehicle's initial speed in 2 m/s cells """


def run_demo(output: str | Path, *, seed: int = 0, n: int = LIBRARY_SIZE) -> int:
    """Run the pipeline on the bundled overtaking into ``output``; return the exit code."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    spec = load_scenario(bundled_scenario("overtake"))
    lines = [f"# tscenv demo: {spec.name}", ""]

    start = time.perf_counter()
    sc, solved_ok, solved = _solve_once(spec, out, seed)
    lines += solved
    library = out / "library.jsonl"
    scenarios, library_ok, sampled = _sample(spec, library, out, n, seed)
    lines += sampled
    lines += _sweep(spec, out, seed)
    replay = _replay(scenarios[0] if scenarios else sc, out)
    lines += ["## Replay in highway-env", "", replay, ""]
    lines += _evaluate(library, out, seed)
    report = out / "report.md"
    report.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {report} ({time.perf_counter() - start:.0f} s in all)")
    return 0 if solved_ok and library_ok else 1


def _solve_once(
    spec: ScenarioSpec, out: Path, seed: int
) -> tuple[ConcreteScenario, bool, list[str]]:
    """Solve, write and plot one scenario; return it, whether it passes, and its report part."""
    result = solve_scenario(spec, SolverConfig(seed=seed))
    # Its own id: the library's first scenario is overtake-0000000.
    sc = dataclasses.replace(result.scenario, id=f"{spec.name}-solved")
    write_scenario(out / "overtake.json", sc)
    plot_scenario(sc, out / "overtake.png")
    ok = accepts(spec, sc)
    print(
        f"solved {spec.name}: N = {sc.n_slices} slices of {sc.slice_duration:g} s in "
        f"{result.seconds:.2f} s ({result.variables} variables, {result.assertions} assertions); "
        f"verifier and scene monitor: {'PASS' if ok else 'FAIL'}"
    )
    lines = [
        "## One solution",
        "",
        f"Solved in {result.seconds:.2f} s with N = {sc.n_slices} slices of "
        f"{sc.slice_duration:g} s; scenes per slice: {' '.join(sc.scene_of_slice)}.",
        f"Verifier and scene monitor: **{'PASS' if ok else 'FAIL'}**.",
        "",
        "![overtake](overtake.png)  ",
        "[overtake.json](overtake.json) (format `tscenv.concrete/1`)",
        "",
    ]
    return sc, ok, lines


def _sample(
    spec: ScenarioSpec, library: Path, out: Path, n: int, seed: int
) -> tuple[list[ConcreteScenario], bool, list[str]]:
    """Enumerate the library and plot it; return it, whether all pass, and its report part."""
    stats = sample_library(spec, library, n, config=SolverConfig(seed=seed), progress=False)
    scenarios = read_library(library)
    passed = sum(accepts(spec, s) for s in scenarios)
    summary = library_stats(scenarios)
    plot_stats(summary, out / "library_features.png")
    plot_spread(scenarios, out / "library_spread.png", quantities=spec.quantities)
    behaviours = len({scenario_behaviour(s, spec.quantities).key for s in scenarios})
    for k, s in enumerate(scenarios[:3]):
        plot_scenario(s, out / f"library_{k}.png")
    print(
        f"sampled {len(scenarios)} distinct scenarios in {stats.seconds:.1f} s: "
        f"{summary.classes} classes, {behaviours} distinct behaviours; {passed} pass the "
        "verifier and the scene monitor"
    )
    lines = [
        "## A library of distinct scenarios (all-SMT)",
        "",
        f"{len(scenarios)} scenarios with {summary.classes} distinct class keys in "
        f"{stats.seconds:.1f} s, {behaviours} distinct behaviours (each vehicle's lane at every "
        "second, initial speeds and gaps: what the vehicles do, computed from the trajectories); "
        f"{passed} of {len(scenarios)} pass the verifier and the scene monitor. "
        "[library.jsonl](library.jsonl)",
        "",
        "![spread](library_spread.png)",
        "",
        "![features](library_features.png)",
        "",
        *[f"![scenario {k}](library_{k}.png)" for k in range(min(3, len(scenarios)))],
        "",
    ]
    return scenarios, passed == len(scenarios), lines


def _sweep(spec: ScenarioSpec, out: Path, seed: int) -> list[str]:
    """Decide the demo's coverage grid; return its report part."""
    axes = [parse_axis(text, spec) for text in SWEEP]
    cells = run_sweep(spec, axes, config=SolverConfig(seed=seed, timeout=60.0), workers=2)
    sweep = write_sweep(cells, axes, spec, out / "sweep", plot=plot_sweep)
    print(
        f"sweep over {', '.join(SWEEP)}: {sweep['SAT']} SAT, {sweep['UNSAT']} UNSAT (proved), "
        f"{sweep['UNKNOWN']} UNKNOWN"
    )
    return [
        "## Coverage sweep",
        "",
        f"Grid {', '.join(SWEEP)}: {sweep['SAT']} cells feasible (verified witness), "
        f"{sweep['UNSAT']} proved infeasible, {sweep['UNKNOWN']} unknown. "
        "[cells.csv](sweep/cells.csv)",
        "",
        "![sweep](sweep/heatmap.png)",
        "",
    ]


EVAL_AGENTS = ("oracle", "idm", "idle")
""" Baselines the demo evaluates on the held-out scenarios of its library """
EVAL_EPISODES = 8


def _evaluate(library: Path, out: Path, seed: int) -> list[str]:
    """Evaluate a few baselines on the library's held-out split; return report lines."""
    import argparse
    import json

    from tscenv.evaluation.command import run

    lines = [
        "## Baselines on held-out scenarios",
        "",
        f"`tscenv evaluate` on the test split of the library ({EVAL_EPISODES} episodes each; "
        "success: the ego realised every scene in order without a collision):",
        "",
        "| agent | success | collision | off-road | report |",
        "|---|---|---|---|---|",
    ]
    for agent in EVAL_AGENTS:
        folder = out / f"eval_{agent}"
        args = argparse.Namespace(
            env="TSCOvertake-v0",
            agent=agent,
            episodes=EVAL_EPISODES,
            split="test",
            seed=seed,
            output=folder,
            backend="process",
            workers=1,
            address=None,
            scenario=None,
            library=library,
            library_size=None,
            quiet=True,
        )
        run(args)
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        rates = summary.get("rates", summary)

        def pct(key: str, rates: dict[str, object] = rates) -> str:
            value = rates.get(key)
            if isinstance(value, dict):
                value = value.get("rate")
            return f"{100 * float(value):.0f} %" if isinstance(value, (int, float)) else "-"

        lines.append(
            f"| {agent} | {pct('success')} | {pct('collision')} | {pct('offroad')} | "
            f"[report](eval_{agent}/report.md) |"
        )
    return [*lines, ""]


def _replay(sc: ConcreteScenario, out: Path) -> str:
    """Render a replay of ``sc`` in highway-env; return a Markdown line linking the GIF."""
    from tscenv.replay.render import render_replay

    path = render_replay(sc, out / "replay")
    return f"![replay]({Path(path).relative_to(out)})"
