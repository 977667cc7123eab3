"""Agents by name or model file: ``make_agent("idm", env)``, ``make_agent("run/model.zip", env)``.

Names: ``random``, ``idle``, ``idm`` (:mod:`agents.baselines`) and ``oracle``
(:class:`tscenv.replay.oracle.OracleAgent`, which needs ``ContinuousAction``). Anything else is
read as the path of a stable-baselines3 model saved by :mod:`agents.train` (or by SB3 itself).

Loading a model runs :mod:`pickle` (SB3's ``load`` unpickles parts of the zip): a crafted file
can execute any code. Load only model files you made or trust.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents.baselines import AgentError, IdleAgent, IDMAgent, RandomAgent
from agents.policy import Policy
from tscenv.replay.oracle import OracleAgent
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.vehicle import VehicleParams

BASELINES = ("random", "idle", "idm", "oracle")
""" Names of the scripted agents """

ALGOS = ("ppo", "dqn", "a2c", "sac", "td3")
""" stable-baselines3 algorithms a model file may hold """

META_FILE = "meta.json"
""" File beside a trained model: algorithm, seed, env id and env kwargs (agents.train) """


def continuous_action(params: VehicleParams) -> dict[str, Any]:
    """Return the ``ContinuousAction`` config for an ego with these limits (as the env's own)."""
    a = max(-params.a_min, params.a_max)
    return {
        "type": "ContinuousAction",
        "acceleration_range": (-a, a),
        "steering_range": (-params.max_steering, params.max_steering),
    }


def _ego_params(spec: ScenarioSpec) -> VehicleParams:
    for actor in spec.actors:
        if actor.name == "ego":
            return actor.params
    raise AgentError(f"scenario {spec.name!r} has no actor named ego")


def _is_name(name_or_path: str | Path) -> bool:
    return isinstance(name_or_path, str) and name_or_path in BASELINES


def read_meta(model: str | Path) -> dict[str, Any]:
    """Return the ``meta.json`` beside a model file ({} if there is none).

    Raises:
        AgentError: The file exists but is not a JSON object.
    """
    path = Path(model).with_name(META_FILE)
    if not path.is_file():
        return {}
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise AgentError(f"{path}: unreadable ({exc})") from None
    if not isinstance(meta, dict):
        raise AgentError(f"{path}: not a JSON object")
    return meta


def env_overrides(name_or_path: str | Path, spec: ScenarioSpec) -> dict[str, Any]:
    """Return the env kwargs an agent needs (``gym.make(id, **overrides)``).

    ``oracle`` needs ``ContinuousAction`` with the ego's limits (``idm`` works in either action
    space, so it gets none); a trained model needs the observation and action config it was
    trained with, read from its ``meta.json`` (none if there is no such file).

    Raises:
        AgentError: Unknown name and no such model file.
    """
    if _is_name(name_or_path):
        return {"action": continuous_action(_ego_params(spec))} if name_or_path == "oracle" else {}
    model = _model_path(name_or_path)
    kwargs = read_meta(model).get("env_kwargs", {})
    return {k: v for k, v in kwargs.items() if k in ("observation", "action")}


def _model_path(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if not path.is_file() and path.suffix != ".zip" and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        if path.suffix == ".zip" or len(path.parts) > 1:
            raise AgentError(f"no such model file: {name_or_path}")
        raise AgentError(
            f"unknown agent {str(name_or_path)!r}: not one of {', '.join(BASELINES)} and no "
            "such model file"
        )
    return path


def load_model(path: str | Path, algo: str | None = None) -> Policy:
    """Load a stable-baselines3 model (trusted files only: this unpickles).

    The algorithm is ``algo``, else the ``algo`` of the ``meta.json`` beside the file, else
    each of :data:`ALGOS` in turn.

    Raises:
        AgentError: No such file, stable-baselines3 missing, or no algorithm reads it.
    """
    model = _model_path(path)
    try:
        import stable_baselines3 as sb3
    except ImportError:
        raise AgentError(
            "loading a model needs stable-baselines3: pip install 'tscenv[rl]'"
        ) from None
    name = algo or read_meta(model).get("algo")
    candidates = (str(name).lower(),) if name else ALGOS
    errors: dict[str, list[str]] = {}
    for candidate in candidates:
        cls = getattr(sb3, candidate.upper(), None)
        if cls is None:
            raise AgentError(f"{model}: unknown algorithm {candidate!r}")
        try:
            loaded: Policy = cls.load(str(model), device="cpu")
        except Exception as exc:  # SB3 raises many kinds for a file of another algorithm
            errors.setdefault(f"{type(exc).__name__}: {exc}", []).append(candidate)
            continue
        return loaded
    reasons = "; ".join(f"{'/'.join(algos)}: {text}" for text, algos in errors.items())
    raise AgentError(f"{model}: not a stable-baselines3 model ({reasons})")


def make_agent(name_or_path: str | Path, env: Any, seed: int = 0) -> Policy:
    """Return the agent ``name_or_path`` for ``env`` (made with :func:`env_overrides`).

    Args:
        name_or_path: ``random``, ``idle``, ``idm``, ``oracle`` or a model file.
        env: The environment the agent will drive (wrappers allowed).
        seed: Seed of the agent's own randomness (``random``).

    Raises:
        AgentError: Unknown agent, missing or unreadable model, or an env the agent cannot drive.
    """
    if not _is_name(name_or_path):
        return load_model(name_or_path)
    factories: dict[str, Callable[[], Policy]] = {
        "random": lambda: RandomAgent(env, seed),
        "idle": lambda: IdleAgent(env),
        "idm": lambda: IDMAgent(env),
        "oracle": lambda: _oracle(env),
    }
    return factories[str(name_or_path)]()


def _oracle(env: Any) -> Policy:
    from highway_env.envs.common.action import ContinuousAction

    if not isinstance(env.unwrapped.action_type, ContinuousAction):
        raise AgentError("the oracle needs ContinuousAction: make the env with env_overrides()")
    return OracleAgent(env)


__all__ = [
    "ALGOS",
    "BASELINES",
    "META_FILE",
    "continuous_action",
    "env_overrides",
    "load_model",
    "make_agent",
    "read_meta",
]
