"""``tscenv sweep``: decide every cell of a parameter grid (SAT, UNSAT, UNKNOWN)."""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from typing import TYPE_CHECKING, Any

from tscenv.arguments import episode_count, positive_float, worker_count
from tscenv.cli.common import add_scenario_argument, add_seed_argument, check_agent
from tscenv.cli.status import Interrupted
from tscenv.errors import FormatError, SpecError, is_interrupt

if TYPE_CHECKING:
    from pathlib import Path

    from tscenv.solve.sweep import Axis, CellResult
    from tscenv.solve.sweep_journal import SweepJournal
    from tscenv.spec.scenario import ScenarioSpec

HELP = "decide every cell of a parameter grid: SAT, UNSAT, UNKNOWN"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv sweep``."""
    add_scenario_argument(parser)
    parser.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="EXPR=LO:HI:STEP",
        help="grid axis, repeatable: other.v@0=10:30:2, 'other.rear@0 - ego.front@0=10:60:5'",
    )
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the cells that a killed or interrupted sweep into -o decided (its "
        "cells.journal.jsonl) and decide the rest; the same witnesses as one uninterrupted run",
    )
    parser.add_argument("--backend", choices=("process", "ray"), default="process")
    parser.add_argument(
        "--workers", type=worker_count, default=os.cpu_count() or 1, help="parallel workers"
    )
    parser.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    add_seed_argument(parser)
    parser.add_argument(
        "--timeout",
        type=positive_float,
        default=60.0,
        help="seconds per cell and N (UNKNOWN after)",
    )
    parser.add_argument(
        "--agent",
        default=None,
        help="also play this agent (random, idle, idm, oracle, or a stable-baselines3 "
        "model.zip, the path exactly: trusted files only, loading unpickles and a model file "
        "can run any code) on each SAT cell",
    )
    parser.add_argument(
        "--episodes-per-cell", type=episode_count, default=4, help="episodes per cell (default 4)"
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Decide every cell (journalled for ``--resume``), write the sweep's files, summarise."""
    from pathlib import Path

    from tscenv.data import load_named_scenario

    spec = load_named_scenario(args.scenario)
    axes = _axes(spec, args.grid)
    if args.agent is not None:  # before the sweep: an unknown agent or a missing extra
        check_agent(args.agent, args.scenario)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise FormatError(f"-o {out}: not a folder; give a folder for the sweep's files")
    journal = _journal(args, axes, out)
    try:
        results = _decide(args, spec, axes, journal)
        rates, summary = _write(args, spec, axes, results, out)
    except BaseException:
        journal.close(remove=False)  # kept for --resume: the decided cells are not lost
        raise
    journal.close(remove=True)
    print(
        f"{spec.name}: {summary['cells']} cells: {summary['SAT']} SAT (verified witness), "
        f"{summary['UNSAT']} UNSAT (proved), {summary['UNKNOWN']} UNKNOWN (solver gave up)"
    )
    if rates is not None and summary.get("agent_mean_success") is not None:
        print(
            f"{args.agent}: mean success {100 * summary['agent_mean_success']:.0f} % over SAT cells"
        )
    print(
        f"wrote {Path(args.output) / 'cells.csv'}, summary.json"
        + (", heatmap.png" if "heatmap" in summary else "")
    )
    return 0


def _axes(spec: ScenarioSpec, texts: list[str]) -> list[Axis]:
    """The grid's axes, refused before any work when the grid has too many cells.

    Raises:
        SpecError: An axis does not parse, or the grid is over ``MAX_GRID_CELLS``.
    """
    from tscenv.solve.sweep import parse_axis
    from tscenv.spec.limits import MAX_GRID_CELLS, over_limit

    axes = [parse_axis(text, spec) for text in texts]
    n_cells = 1
    for axis in axes:
        n_cells *= len(axis.bins())
        if n_cells > MAX_GRID_CELLS:
            raise SpecError(
                over_limit(
                    f"a grid of {' x '.join(str(len(a.bins())) for a in axes)} cells",
                    MAX_GRID_CELLS,
                    "MAX_GRID_CELLS",
                ),
                key="--grid",
            )
    return axes


def _journal(args: argparse.Namespace, axes: list[Axis], out: Path) -> SweepJournal:
    """The journal of decided cells in ``out`` (the one to resume with ``--resume``)."""
    from pathlib import Path

    from tscenv.solve.sweep_journal import SweepJournal, journal_header

    digest = hashlib.sha256(Path(args.scenario).read_bytes()).hexdigest()
    header = journal_header(digest, [a.text for a in axes], args.seed, args.timeout)
    journal = SweepJournal(out, header, resume=args.resume)
    if args.resume:
        print(f"resuming: {len(journal.decided)} cells decided before", file=sys.stderr)
    return journal


def _decide(
    args: argparse.Namespace, spec: ScenarioSpec, axes: list[Axis], journal: SweepJournal
) -> list[CellResult]:
    """Decide the cells the journal lacks, with a progress bar that counts decided cells only."""
    from tscenv.solve.sweep import run_sweep
    from tscenv.spec.config import SolverConfig

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        n_cells = 1
        for axis in axes:
            n_cells *= len(axis.bins())
        bar = tqdm(total=n_cells, unit="cell", desc=f"{spec.name} sweep")

    def on_cell(result: CellResult) -> None:
        # z3 turns Ctrl-C into an UNKNOWN cell: stop as interrupted, and count no such cell.
        if result.verdict == "UNKNOWN" and is_interrupt(result.reason):
            raise Interrupted
        journal.record(result)
        if bar is not None:
            bar.update(1)

    try:
        return run_sweep(
            spec,
            axes,
            config=SolverConfig(seed=args.seed, timeout=args.timeout),
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            on_cell=on_cell,
            decided=journal.decided,
        )
    finally:
        if bar is not None:
            bar.close()


def _write(
    args: argparse.Namespace,
    spec: ScenarioSpec,
    axes: list[Axis],
    results: list[CellResult],
    out: Path,
) -> tuple[Any, dict[str, Any]]:
    """Play the agent on the SAT cells (with ``--agent``) and write the sweep's files."""
    from pathlib import Path

    from tscenv.evaluation.sweep_plot import plot_sweep
    from tscenv.solve.sweep_files import write_sweep

    rates = None
    if args.agent is not None:
        from tscenv.evaluation.sweep_agent import cell_success_rates

        rates = cell_success_rates(
            results, args.scenario, args.agent, args.episodes_per_cell, seed=args.seed
        )
    label = args.agent or ""
    if label.endswith(".zip"):  # a model: name it by its run folder (runs/ppo_overtake/...)
        label = Path(label).parent.name or Path(label).stem
    summary = write_sweep(results, axes, spec, out, rates=rates, agent=label, plot=plot_sweep)
    return rates, summary
