"""Model files: the exact path only, the algorithm from the zip's JSON, one load, spaces checked."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

from agents.baselines import AgentError
from agents.registry import (
    UntrustedModelWarning,
    check_model_spaces,
    env_overrides,
    load_model,
    make_agent,
    model_algorithm,
    read_model_data,
)
from tscenv.cli import main
from tscenv.replay.scenarios import resolve_spec

sb3 = pytest.importorskip("stable_baselines3")

SMALL_LIBRARY = 50
""" Library size of the quick tests (enumerated once, then cached on disk) """

OBSERVATION = {"type": "Kinematics", "vehicles_count": 3}
""" An observation config other than the env's default (5 vehicles) """


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Untrained CartPole models of three algorithms (saving needs no training)."""
    folder = tmp_path_factory.mktemp("models")
    env = gym.make("CartPole-v1")
    made = {
        "ppo": sb3.PPO("MlpPolicy", env, n_steps=8, batch_size=8),
        "a2c": sb3.A2C("MlpPolicy", env, n_steps=8),
        "dqn": sb3.DQN("MlpPolicy", env, learning_starts=0),
    }
    out = {}
    for name, model in made.items():
        path = folder / name / "model.zip"
        path.parent.mkdir()
        model.save(str(path))
        out[name] = path
    return out


@pytest.fixture(scope="module")
def tsc_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained PPO model of TSCLeftTurn-v0 with three observed vehicles, no meta.json."""
    import tscenv.envs  # noqa: F401

    env = gym.make(
        "TSCLeftTurn-v0", config={"library_size": SMALL_LIBRARY}, observation=OBSERVATION
    )
    path = tmp_path_factory.mktemp("tsc") / "model.zip"
    sb3.PPO("MlpPolicy", env, n_steps=8, batch_size=8).save(str(path))
    env.close()
    return path


def test_the_algorithm_comes_from_the_zip_metadata(models: dict[str, Path]) -> None:
    for name, path in models.items():
        assert model_algorithm(read_model_data(path)) == name


def test_a_model_is_loaded_once_by_its_algorithm_with_a_warning(
    models: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[str] = []
    for name in ("PPO", "A2C", "DQN", "SAC", "TD3"):
        real = getattr(sb3, name).load

        def counted(*args: Any, _name: str = name, _real: Any = real, **kwargs: Any) -> Any:
            calls.append(_name)
            return _real(*args, **kwargs)

        monkeypatch.setattr(getattr(sb3, name), "load", counted)
    with pytest.warns(UntrustedModelWarning, match="unpickles"):
        first = load_model(models["a2c"])
    second = load_model(models["a2c"])
    assert first is second
    assert calls == ["A2C"]


def test_only_the_path_given_is_loaded(
    models: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "evil.zip").write_bytes(models["ppo"].read_bytes())
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AgentError, match=r"unknown agent 'evil'.*there is evil\.zip"):
        load_model("evil")
    with pytest.raises(AgentError, match="no such model file"):
        load_model(tmp_path / "sub" / "evil")


def test_a_corrupt_or_foreign_zip_is_refused_before_unpickling(tmp_path: Path) -> None:
    import zipfile

    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("data", json.dumps({"policy_class": {"__module__": "evil.module"}}))
    with pytest.raises(AgentError, match="cannot tell its algorithm"):
        load_model(path)
    path.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(AgentError, match="not a stable-baselines3 model"):
        load_model(path)


def test_spaces_that_differ_are_reported_before_loading(models: dict[str, Path]) -> None:
    import tscenv.envs  # noqa: F401

    env = gym.make("TSCLeftTurn-v0", config={"library_size": SMALL_LIBRARY})
    try:
        with pytest.raises(AgentError, match=r"observations: the model takes Box\(shape \(4,\)\)"):
            check_model_spaces(models["ppo"], env)
        with pytest.raises(AgentError, match="--env-config"):
            make_agent(models["dqn"], env)
    finally:
        env.close()


def test_evaluate_refuses_a_model_of_other_spaces_and_takes_its_env_config(
    tsc_model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", str(tsc_model), "--episodes", "1"]
    argv += ["--library-size", str(SMALL_LIBRARY), "-q"]
    assert main([*argv, "-o", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "trained on another env config" in err and "Traceback" not in err
    config = tmp_path / "env.yaml"
    config.write_text("observation: {type: Kinematics, vehicles_count: 3}\n")
    assert main([*argv, "--env-config", str(config), "-o", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "unpickles" in err  # the warning, once
    assert err.count("unpickles") == 1
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["settings"]["env_kwargs"]["observation"] == OBSERVATION


def test_the_env_config_of_meta_json_is_used(tsc_model: Path, tmp_path: Path) -> None:
    model = tmp_path / "run" / "model.zip"
    model.parent.mkdir()
    model.write_bytes(tsc_model.read_bytes())
    meta = {"algo": "ppo", "env_kwargs": {"config": {"observation": OBSERVATION}}}
    (model.parent / "meta.json").write_text(json.dumps(meta))
    assert env_overrides(model, resolve_spec("left_turn")) == {"observation": OBSERVATION}


@pytest.mark.parametrize(
    ("text", "message"),
    [("[1, 2]\n", "a mapping"), ("a: [\n", "not YAML"), ("when: 2024-01-01\n", "plain data")],
)
def test_a_bad_env_config_names_its_file(
    text: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "env.yaml"
    config.write_text(text)
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", "idm", "--episodes", "1"]
    argv += ["--library-size", str(SMALL_LIBRARY), "-q", "--env-config", str(config)]
    assert main([*argv, "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "env.yaml" in err and message in err


def test_a_model_trained_behind_flatten_observation_drives_the_env(tmp_path: Path) -> None:
    from gymnasium.wrappers import FlattenObservation

    import tscenv.envs  # noqa: F401
    from agents.registry import FlatObservationPolicy

    env = gym.make("TSCLeftTurn-v0", config={"library_size": SMALL_LIBRARY})
    path = tmp_path / "flat.zip"
    sb3.PPO("MlpPolicy", FlattenObservation(env), n_steps=8, batch_size=8).save(str(path))
    try:
        check_model_spaces(path, env)  # (5, 5) observations flattened to (25,): accepted
        with pytest.warns(UntrustedModelWarning):
            agent = make_agent(path, env)
        assert isinstance(agent, FlatObservationPolicy)
        obs, _ = env.reset(seed=0)
        action, _ = agent.predict(obs)
        assert env.action_space.contains(action)
    finally:
        env.close()
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", str(path), "--episodes", "1"]
    argv += ["--library-size", str(SMALL_LIBRARY), "-q", "-o", str(tmp_path / "out")]
    assert main(argv) == 0


def test_a_continuous_action_model_without_its_config_fails_clearly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import tscenv.envs  # noqa: F401

    env = gym.make(
        "TSCLeftTurn-v0",
        config={"library_size": SMALL_LIBRARY},
        action={"type": "ContinuousAction"},
    )
    path = tmp_path / "continuous.zip"
    sb3.PPO("MlpPolicy", env, n_steps=8, batch_size=8).save(str(path))
    env.close()
    argv = ["evaluate", "--env", "TSCLeftTurn-v0", "--agent", str(path), "--episodes", "1"]
    argv += ["--library-size", str(SMALL_LIBRARY), "-q"]
    assert main([*argv, "-o", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "actions: the model takes Box(shape (2,)), the env gives Discrete(" in err
    assert "--env-config" in err and "Traceback" not in err
    config = tmp_path / "env.json"
    config.write_text(json.dumps({"action": {"type": "ContinuousAction"}}))
    assert main([*argv, "--env-config", str(config), "-o", str(tmp_path / "b")]) == 0
