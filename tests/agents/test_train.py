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


@pytest.mark.expensive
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
