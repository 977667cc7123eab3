from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import pytest

import tscenv.envs  # noqa: F401
from tscenv.cli import main
from tscenv.envs import ENV_IDS
from tscenv.evaluation.metrics import wilson
from tscenv.scenario.concrete import ConcreteScenario

ENVS = [env_id for env_id, name in ENV_IDS.items() if name is not None]
SMALL_LIBRARY = 50
""" Library size of the quick tests (enumerated once, then cached on disk) """


def _evaluate(out: Path, *extra: str, env: str = "TSCLeftTurn-v0", agent: str = "random") -> int:
    return main(
        [
            "evaluate",
            "--env",
            env,
            "--agent",
            agent,
            "--library-size",
            str(SMALL_LIBRARY),
            "-o",
            str(out),
            "-q",
            *extra,
        ]
    )


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as fh:
        return list(csv.DictReader(fh))


def test_rates_agree_with_a_hand_count(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert _evaluate(out, "--episodes", "6", "--seed", "1") == 0
    rows = _rows(out)
    summary = json.loads((out / "summary.json").read_text())
    assert len(rows) == 6
    metrics = (("success", "success"), ("crashed", "collision"), ("offroad", "offroad"))
    for column, metric in metrics:
        k = sum(1 for r in rows if r[column] == "True")
        assert summary[metric]["k"] == k
        assert summary[metric]["n"] == 6
        assert summary[metric]["rate"] == pytest.approx(k / 6)
        expected = wilson(k, 6)
        assert summary[metric]["ci95"] == pytest.approx([expected.low, expected.high])
    returns = [float(r["return"]) for r in rows]
    assert summary["mean_return"] == pytest.approx(sum(returns) / 6)
    assert len({r["scenario_id"] for r in rows}) == summary["scenarios"]
    assert all(r["class_key"] for r in rows)
    assert any(c.startswith("bin:") for c in rows[0])
    report = (out / "report.md").read_text()
    assert "95 % CI (Wilson)" in report
    assert (out / "success_by_feature.png").is_file()


def test_same_seed_same_results_any_backend(tmp_path: Path) -> None:
    args = ("--episodes", "3", "--seed", "7")
    assert _evaluate(tmp_path / "a", *args) == 0
    assert _evaluate(tmp_path / "b", *args) == 0
    assert _evaluate(tmp_path / "c", *args, "--backend", "process", "--workers", "2") == 0
    csv_a = (tmp_path / "a" / "episodes.csv").read_text()
    assert csv_a == (tmp_path / "b" / "episodes.csv").read_text()
    assert csv_a == (tmp_path / "c" / "episodes.csv").read_text()
    sa, sb = (json.loads((tmp_path / x / "summary.json").read_text()) for x in "ab")
    sa.pop("timing")
    sb.pop("timing")
    assert sa == sb


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "TSCNowhere-v0", "--agent", "idm"], "unknown environment id 'TSCNowhere-v0'"),
        (["--env", "TSCOvertake-v0", "--agent", "nobody"], "unknown agent 'nobody'"),
        (["--env", "TSCOvertake-v0", "--agent", "missing/model.zip"], "no such model file"),
        (["--env", "TSC-v0", "--agent", "idm"], "needs --scenario"),
    ],
)
def test_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    assert main(["evaluate", *argv, "-o", str(tmp_path / "x"), "-q"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_no_test_class_key_in_the_train_split() -> None:
    for env_id in ENVS:
        keys = {}
        for split in ("train", "test"):
            env = gym.make(env_id, split=split, config={"library_size": SMALL_LIBRARY})
            scenarios: list[ConcreteScenario] = env.unwrapped.scenarios
            keys[split] = {sc.class_key for sc in scenarios}
            assert all(keys[split]), f"{env_id}: empty class keys"
            env.close()
        assert keys["train"] and keys["test"]
        assert not keys["train"] & keys["test"], env_id


@pytest.mark.slow
def test_ray_backend_gives_the_serial_rows(tmp_path: Path) -> None:
    args = ("--episodes", "3", "--seed", "7")
    assert _evaluate(tmp_path / "serial", *args) == 0
    assert _evaluate(tmp_path / "ray", *args, "--backend", "ray", "--workers", "2") == 0
    serial = (tmp_path / "serial" / "episodes.csv").read_text()
    assert serial == (tmp_path / "ray" / "episodes.csv").read_text()


def test_unreadable_model_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "model.zip"
    model.write_bytes(b"not a zip file")
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", str(model), "--episodes", "1"]
    assert main([*argv, "--library-size", str(SMALL_LIBRARY), "-o", str(tmp_path / "x"), "-q"]) == 2
    assert "not a stable-baselines3 model" in capsys.readouterr().err


def test_traffic_mode_reaches_the_env_and_the_summary(tmp_path: Path) -> None:
    from tscenv.evaluation.episodes import make_env

    out = tmp_path / "reactive"
    argv = ("--episodes", "2", "--traffic", "reactive")
    assert _evaluate(out, *argv, env="TSCOvertake-v0", agent="idle") == 0
    settings = json.loads((out / "summary.json").read_text())["settings"]
    assert settings["traffic"] == "reactive"
    env = make_env("TSCOvertake-v0", settings["env_kwargs"])
    try:
        env.reset(seed=0)
        traffic = [v for v in env.unwrapped.road.vehicles if v is not env.unwrapped.vehicle]
        assert traffic and all(type(v).__name__ == "ReactiveVehicle" for v in traffic)
    finally:
        env.close()
    plain = tmp_path / "replay"
    assert _evaluate(plain, "--episodes", "2", env="TSCOvertake-v0", agent="idle") == 0
    assert json.loads((plain / "summary.json").read_text())["settings"]["traffic"] == "replay"
