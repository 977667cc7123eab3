"""A few-hundred-step training run saves a model that ``tscenv evaluate`` loads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from agents.config import load_train_config
from agents.train import main as train_main
from tscenv.cli import main
from tscenv.errors import SpecError

CONFIGS = Path(__file__).parents[2] / "configs" / "agents"


def test_shipped_configs_load() -> None:
    ppo = load_train_config(CONFIGS / "ppo_overtake.yaml")
    dqn = load_train_config(CONFIGS / "dqn_overtake.yaml")
    assert (ppo.algo, dqn.algo) == ("ppo", "dqn")
    assert ppo.env == dqn.env == "TSCOvertake-v0"
    assert ppo.total_timesteps <= 100_000


def test_bad_config_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("algo: ppo\nlearning_rate: 3\n")
    with pytest.raises(SpecError, match=r"bad\.yaml: unknown keys learning_rate"):
        load_train_config(path)


def test_smoke_training_saves_a_model_evaluate_loads(tmp_path: Path) -> None:
    config = {
        "algo": "ppo",
        "env": "TSCLeftTurn-v0",
        "env_kwargs": {"config": {"library_size": 50}},
        "total_timesteps": 128,
        "n_envs": 2,
        "hyperparams": {"n_steps": 32, "batch_size": 32, "n_epochs": 1},
        "policy_kwargs": {"net_arch": [16]},
        "checkpoint_every": 64,
    }
    path = tmp_path / "smoke.yaml"
    path.write_text(yaml.safe_dump(config))
    run = tmp_path / "run"
    assert train_main(["--config", str(path), "--seed", "3", "-o", str(run), "-q"]) == 0
    meta = json.loads((run / "meta.json").read_text())
    assert meta["seed"] == 3
    assert meta["total_timesteps"] >= 128
    assert meta["env_kwargs"]["split"] == "train"
    # The spaces' config as the env resolved it, which evaluate makes its env with.
    assert meta["env_config"]["observation"]["type"] == "Kinematics"
    assert "type" in meta["env_config"]["action"]
    assert yaml.safe_load((run / "config.yaml").read_text())["seed"] == 3
    assert list((run / "checkpoints").glob("ppo_*_steps.zip"))
    out = tmp_path / "eval"
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", str(run / "model.zip")]
    argv += ["--episodes", "2", "--library-size", "50", "-o", str(out), "-q"]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 2
    assert summary["settings"]["agent"].endswith("model.zip")


def test_benchmark_table_lists_every_agent() -> None:
    from benchmarks.agents import table_markdown

    rate = {"rate": 0.5, "ci95": [0.2, 0.8]}
    rows = [
        {
            "agent": name,
            "success": rate,
            "collision": rate,
            "offroad": {"rate": None, "ci95": [0.0, 1.0]},
            "mean_scenes_reached": 3.0,
            "mean_return": 0.5,
        }
        for name in ("oracle", "ppo")
    ]
    text = table_markdown(rows)
    assert "| PPO, `configs/agents/ppo_overtake.yaml` | 50.0% [20.0%, 80.0%] |" in text
    assert text.count("\n") == 4


def test_benchmark_rewrites_only_the_readme_agent_section(tmp_path: Path) -> None:
    from benchmarks.agents import END, START, update_readme

    rate = {"rate": 0.25, "ci95": [0.1, 0.5]}
    row = {"agent": "idm", "success": rate, "collision": rate, "offroad": rate}
    result = {
        "env": "TSCOvertake-v0",
        "episodes": 4,
        "seed": 0,
        "training": {"ppo": {"total_timesteps": 2048, "seconds": 10.0, "steps_per_second": 204.8}},
        "rows": [{**row, "mean_scenes_reached": 1.0, "mean_return": 2.0}],
    }
    readme = tmp_path / "README.md"
    readme.write_text(f"# t\n\nbefore\n{START}\nold table\n{END}\nafter\n", encoding="utf-8")
    assert update_readme(result, readme)
    text = readme.read_text(encoding="utf-8")
    assert text.startswith("# t\n\nbefore\n") and text.endswith(f"{END}\nafter\n")
    assert "old table" not in text and "| IDM/MOBIL | 25.0% [10.0%, 50.0%] |" in text
    assert "PPO 2048 steps in 10 s (205 env steps/s)" in text
    assert not update_readme(result, readme)  # unchanged
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n", encoding="utf-8")
    assert not update_readme(result, bare) and bare.read_text() == "no markers\n"


def test_a_reactive_run_rewrites_its_own_table_and_leaves_the_replay_one(tmp_path: Path) -> None:
    from benchmarks.agents import END, START, update_readme

    rate = {"rate": 0.5, "ci95": [0.2, 0.8]}
    row = {"agent": "idle", "success": rate, "collision": rate, "offroad": rate}
    result = {
        "env": "TSCOvertake-v0",
        "episodes": 4,
        "seed": 0,
        "traffic": "reactive",
        "training": {},
        "rows": [{**row, "mean_scenes_reached": 1.0, "mean_return": 2.0}],
    }
    start, end = "<!-- agents-reactive:start -->", "<!-- agents-reactive:end -->"
    readme = tmp_path / "README.md"
    readme.write_text(f"{START}\nreplay table\n{END}\n{start}\nold\n{end}\n", encoding="utf-8")
    assert update_readme(result, readme)
    text = readme.read_text(encoding="utf-8")
    assert "replay table" in text and "old" not in text.split(start)[1]
    assert "--traffic reactive" in text and "| idle | 50.0% [20.0%, 80.0%] |" in text
