"""Train the shipped agent configs and evaluate them beside the baselines on held-out overtakings.

Run: ``python -m benchmarks.agents [--quick] [--episodes 200] [--algos ppo dqn]
[--model LABEL=PATH ...] [--traffic replay|reactive] [-o DIR]``.

Trains ``configs/agents/ppo_overtake.yaml`` (and ``dqn_overtake.yaml`` with ``--algos ppo dqn``)
unless ``--model`` names a trained one, then runs ``tscenv evaluate`` for ``oracle``, each model,
``overtaker``, ``idm``, ``idle`` and ``random`` on the test split of ``TSCOvertake-v0`` with one
seed. Writes
``benchmarks/results/agents.json`` (one row per agent: success, collision and off-road rates with
95 % Wilson intervals, mean scenes realised, mean return; training time and env steps per
second) and each agent's evaluation folder (``episodes.csv``, ``summary.json``, ``report.md``)
under ``-o`` (default ``benchmarks/results/agents/``). A full run also rewrites the README's
agent table (between ``<!-- agents:start -->`` and ``<!-- agents:end -->``); ``--quick`` (1024
training steps, 10 episodes per agent) only checks that the pipeline runs and leaves it alone.
``--traffic reactive`` evaluates with reactive traffic (``tscenv evaluate --traffic reactive``;
train once, then pass the models with ``--model``): ``agents_reactive.json``, the folders under
``-o`` (default ``benchmarks/results/agents_reactive/``) and the README's table between
``<!-- agents-reactive:start -->`` and ``<!-- agents-reactive:end -->``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.config import TRAINABLE, load_train_config
from agents.train import MODEL_FILE, train
from benchmarks.common import RESULTS, replace_section, training_summary, write_json
from tscenv.cli import main as tscenv_main
from tscenv.errors import TscenvError

CONFIGS = Path(__file__).parents[1] / "configs" / "agents"
""" The shipped training configs, ``ALGO_overtake.yaml`` """

ENV = "TSCOvertake-v0"
""" Environment of the benchmark """

BASELINES = ("overtaker", "idm", "idle", "random")
""" Scripted agents evaluated after the oracle and the models """

LABELS = {
    "oracle": "oracle (follows its plan)",
    "ppo": "PPO, `configs/agents/ppo_overtake.yaml`",
    "dqn": "DQN, `configs/agents/dqn_overtake.yaml`",
    "overtaker": "overtaker (scripted: pull out, pass, cut back)",
    "idm": "IDM/MOBIL",
    "idle": "idle",
    "random": "random",
}
""" README names of the agents """

QUICK_STEPS = 1024
""" Training steps of ``--quick`` """

START, END = "<!-- agents:start -->", "<!-- agents:end -->"


def _markers(traffic: str) -> tuple[str, str]:
    """The README markers of the agent table of ``traffic``."""
    if traffic == "replay":
        return START, END
    return f"<!-- agents-{traffic}:start -->", f"<!-- agents-{traffic}:end -->"


README = Path(__file__).parents[1] / "README.md"


def _rate(r: dict[str, Any]) -> str:
    if r["rate"] is None:
        return "n/a"
    return f"{r['rate']:.1%} [{r['ci95'][0]:.1%}, {r['ci95'][1]:.1%}]"


def table_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Return the Markdown table of the benchmark rows."""
    lines = [
        "| agent | success [95 % CI] | collision [95 % CI] | off-road [95 % CI] "
        "| scenes reached | mean return |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {LABELS.get(r['agent'], r['agent'])} | {_rate(r['success'])} "
            f"| {_rate(r['collision'])} | {_rate(r['offroad'])} "
            f"| {r['mean_scenes_reached']:.2f} | {r['mean_return']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def readme_section(result: dict[str, Any]) -> str:
    """Return the README's agent section (table and how it was made) of a benchmark result."""
    trained = training_summary(result["training"])
    traffic = result.get("traffic", "replay")
    start, end = _markers(traffic)
    flag = "" if traffic == "replay" else f" --traffic {traffic}"
    return "\n".join(
        [
            start,
            f"Agents on {result['episodes']} held-out overtakings with {traffic} traffic "
            f"(`python -m benchmarks.agents{flag}`: `tscenv evaluate --env {result['env']} "
            f"--split test --episodes {result['episodes']} --seed {result['seed']}{flag}` for "
            "each agent"
            + (f"; trained with `python -m agents.train`: {trained}" if trained else "")
            + "; mean return in the env's default reward, normalised to [0, 1] per step as "
            "highway-env does, so it mostly counts the steps survived; see "
            "[docs/evaluation.md](docs/evaluation.md)):",
            "",
            table_markdown(result["rows"]).rstrip("\n"),
            end,
        ]
    )


def update_readme(result: dict[str, Any], path: Path = README) -> bool:
    """Replace the README's agent section; return whether it changed (False: no markers)."""
    start, end = _markers(result.get("traffic", "replay"))
    return replace_section(path, start, end, readme_section(result), append=False)


def run(
    output: Path,
    episodes: int,
    seed: int,
    algos: Sequence[str],
    models: dict[str, Path],
    steps: int | None,
    traffic: str = "replay",
) -> dict[str, Any]:
    """Train what ``models`` lacks, evaluate every agent; return the result.

    Raises:
        TscenvError: Training or an evaluation failed on bad input.
    """
    output.mkdir(parents=True, exist_ok=True)
    training: dict[str, Any] = {}
    for algo in algos:
        if algo in models:
            continue
        config = load_train_config(CONFIGS / f"{algo}_overtake.yaml", total_timesteps=steps)
        info = train(config, output / algo, progress=True)
        training[algo] = {k: info[k] for k in ("total_timesteps", "seconds", "steps_per_second")}
        models[algo] = output / algo / MODEL_FILE
    agents = [("oracle", "oracle")] + [(a, str(models[a])) for a in algos]
    agents += [(a, a) for a in BASELINES]
    rows = []
    for label, agent in agents:
        folder = output / label
        argv = ["evaluate", "--env", ENV, "--agent", agent, "--episodes", str(episodes)]
        argv += ["--split", "test", "--seed", str(seed), "-o", str(folder), "-q"]
        argv += ["--traffic", traffic]
        status = tscenv_main(argv)
        if status != 0:
            raise TscenvError(f"tscenv evaluate failed for {label} (exit {status})")
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        rows.append({"agent": label, **{k: summary[k] for k in _KEYS}})
    return {
        "env": ENV,
        "episodes": episodes,
        "seed": seed,
        "traffic": traffic,
        "training": training,
        "rows": rows,
    }


_KEYS = ("success", "collision", "offroad", "mean_scenes_reached", "mean_return", "scenarios")


def _model(text: str) -> tuple[str, Path]:
    label, sep, path = text.partition("=")
    if not sep or label not in TRAINABLE or not path:
        raise argparse.ArgumentTypeError(f"expected ppo=PATH or dqn=PATH, got {text!r}")
    return label, Path(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark command line; return the exit status (2 on bad input)."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.agents", description=__doc__)
    parser.add_argument("-o", "--output", type=Path, default=None, help="evaluation folders")
    parser.add_argument("--traffic", choices=("replay", "reactive"), default="replay")
    parser.add_argument("--episodes", type=int, default=None, help="per agent (200; quick 20)")
    parser.add_argument("--seed", type=int, default=0, help="evaluation seed")
    parser.add_argument("--algos", nargs="+", choices=TRAINABLE, default=["ppo"])
    parser.add_argument(
        "--model", type=_model, action="append", default=[], help="LABEL=PATH: skip its training"
    )
    parser.add_argument("--steps", type=int, default=None, help="training steps (config's)")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_STEPS} steps, 10 episodes")
    args = parser.parse_args(argv)
    episodes = args.episodes or (10 if args.quick else 200)
    steps = args.steps or (QUICK_STEPS if args.quick else None)
    try:
        name = "agents" if args.traffic == "replay" else f"agents_{args.traffic}"
        output = args.output or RESULTS / name
        result = run(output, episodes, args.seed, args.algos, dict(args.model), steps, args.traffic)
    except TscenvError as exc:
        print(f"benchmarks.agents: error: {exc}", file=sys.stderr)
        return 2
    result["quick"] = bool(args.quick)
    write_json(name, result)
    print(table_markdown(result["rows"]))
    for algo, t in result["training"].items():
        print(
            f"{algo}: {t['total_timesteps']} steps in {t['seconds']:.0f} s "
            f"({t['steps_per_second']:.0f} env steps/s)"
        )
    if not args.quick and update_readme(result):
        print(f"updated the agent table of {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
