"""Train the shipped PPO config and evaluate it beside the baselines on held-out overtaking.

``python -m agents.benchmark -o results/agents [--episodes 200] [--model runs/ppo/model.zip]``
trains ``configs/agents/ppo_overtake.yaml`` (unless ``--model`` names a trained one), runs
``tscenv evaluate`` for ``oracle``, the model, ``idm``, ``idle`` and ``random`` on the test split
of ``TSCOvertake-v0`` with one seed, and writes ``table.json`` and ``table.md`` (one row per
agent: success, collision and off-road rates with 95 % Wilson intervals, mean scenes realised,
mean return) with each agent's evaluation folder beside them.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.config import load_train_config
from agents.train import MODEL_FILE, train
from tscenv.cli import main as tscenv_main
from tscenv.errors import TscenvError

CONFIG = Path(__file__).parents[1] / "configs" / "agents" / "ppo_overtake.yaml"
""" The shipped PPO config """

ENV = "TSCOvertake-v0"
""" Environment of the benchmark """

BASELINES = ("oracle", "idm", "idle", "random")
""" Scripted agents evaluated beside the model """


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
            f"| {r['agent']} | {_rate(r['success'])} | {_rate(r['collision'])} "
            f"| {_rate(r['offroad'])} | {r['mean_scenes_reached']:.2f} | {r['mean_return']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def run(output: Path, episodes: int, seed: int, model: Path | None, steps: int | None) -> int:
    """Train (unless ``model``) and evaluate every agent; write the table; return 0.

    Raises:
        TscenvError: Training or an evaluation failed on bad input.
    """
    output.mkdir(parents=True, exist_ok=True)
    training: dict[str, Any] = {}
    if model is None:
        config = load_train_config(CONFIG, total_timesteps=steps)
        training = train(config, output / "ppo", progress=True)
        model = output / "ppo" / MODEL_FILE
    agents = [("oracle", "oracle"), ("ppo", str(model))] + [(a, a) for a in BASELINES[1:]]
    rows = []
    for label, agent in agents:
        folder = output / label
        argv = ["evaluate", "--env", ENV, "--agent", agent, "--episodes", str(episodes)]
        argv += ["--split", "test", "--seed", str(seed), "-o", str(folder), "-q"]
        status = tscenv_main(argv)
        if status != 0:
            raise TscenvError(f"tscenv evaluate failed for {label} (exit {status})")
        summary = json.loads((folder / "summary.json").read_text())
        rows.append({"agent": label, **{k: summary[k] for k in _KEYS}})
    result = {"env": ENV, "episodes": episodes, "seed": seed, "training": training, "rows": rows}
    (output / "table.json").write_text(json.dumps(result, indent=2) + "\n")
    (output / "table.md").write_text(table_markdown(rows))
    print(table_markdown(rows))
    if training:
        print(
            f"training: {training['total_timesteps']} steps in {training['seconds']:.0f} s "
            f"({training['steps_per_second']} env steps/s)"
        )
    return 0


_KEYS = ("success", "collision", "offroad", "mean_scenes_reached", "mean_return", "scenarios")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark command line; return the exit status (2 on bad input)."""
    parser = argparse.ArgumentParser(prog="python -m agents.benchmark", description=__doc__)
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per agent")
    parser.add_argument("--seed", type=int, default=0, help="evaluation seed")
    parser.add_argument("--model", type=Path, default=None, help="skip training: this model")
    parser.add_argument("--steps", type=int, default=None, help="training steps (config's)")
    args = parser.parse_args(argv)
    try:
        return run(args.output, args.episodes, args.seed, args.model, args.steps)
    except TscenvError as exc:
        print(f"agents.benchmark: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
