"""Agents by name or model file: ``make_agent("idm", env)``, ``make_agent("run/model.zip", env)``.

Names: ``random``, ``idle``, ``idm`` (:mod:`agents.baselines`), ``overtaker``
(:class:`agents.overtaker.OvertakerAgent`, a scripted overtaking driver on a straight road) and
``oracle`` (:class:`agents.oracle.OracleAgent`, which needs ``ContinuousAction``).
Anything else is read as the path of a stable-baselines3 model saved by :mod:`agents.train` (or
by SB3 itself), exactly as given: ``evil`` never means ``evil.zip``.

Loading a model runs :mod:`pickle` (SB3's ``load`` unpickles parts of the zip): a crafted file
can execute any code. Load only model files you made or trust; every load issues an
:class:`UntrustedModelWarning`. Before anything is unpickled, the zip's ``data`` entry (plain
JSON) is read with :mod:`zipfile`: it tells the algorithm (so the file is loaded once, by that
algorithm, not tried by each) and the observation and action spaces, which
:func:`check_model_spaces` compares with the env's. A process loads a model file once
(:func:`load_model` keeps it).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import warnings
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from agents.baselines import AgentError, IdleAgent, IDMAgent, RandomAgent
from agents.config import ALGOS
from agents.oracle import OracleAgent
from agents.overtaker import OvertakerAgent
from agents.policy import Policy
from tscenv.replay.ego import continuous_action
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.vehicle import VehicleParams

BASELINES = ("random", "idle", "idm", "overtaker", "oracle")
""" Names of the scripted agents """

META_FILE = "meta.json"
""" File beside a trained model: algorithm, seed, env id and env kwargs (agents.train) """

MAX_MODEL_DATA_BYTES = 16_777_216
""" Largest ``data`` entry of a model zip read for its metadata [bytes] """

MAX_META_BYTES = 1_048_576
""" Largest ``meta.json`` read beside a model [bytes] """

SPACE_KEYS = ("observation", "action")
""" Env config keys that make a model's observation and action spaces """


class UntrustedModelWarning(UserWarning):
    """A model file is being unpickled: it can run any code it holds."""


def model_warning(path: str | Path) -> str:
    """Return the warning given wherever a model file is loaded."""
    return (
        f"loading the model {path} unpickles it: a model file can run any code it holds; "
        "load only files you made or trust"
    )


_LOADED: dict[tuple[str, int, int, str], Policy] = {}
""" Models loaded by this process: (real path, size, mtime, algorithm) -> model """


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
        with open(path, "rb") as fh:
            raw = fh.read(MAX_META_BYTES + 1)
        if len(raw) > MAX_META_BYTES:
            raise ValueError(f"larger than {MAX_META_BYTES} bytes")
        meta = json.loads(raw.decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise AgentError(f"{path}: unreadable ({exc})") from None
    if not isinstance(meta, dict):
        raise AgentError(f"{path}: not a JSON object")
    return meta


def read_model_data(model: str | Path) -> dict[str, Any]:
    """Return the ``data`` entry of an SB3 model zip: plain JSON, read without unpickling.

    Raises:
        AgentError: Not a zip, no ``data`` entry, or it is not a JSON object.
    """
    path = Path(model)
    try:
        with zipfile.ZipFile(path) as archive, archive.open("data") as fh:
            raw = fh.read(MAX_MODEL_DATA_BYTES + 1)
    except KeyError:
        raise AgentError(f"{path}: not a stable-baselines3 model (no 'data' entry)") from None
    except (OSError, zipfile.BadZipFile, RuntimeError, NotImplementedError) as exc:
        raise AgentError(f"{path}: not a stable-baselines3 model ({exc})") from None
    if len(raw) > MAX_MODEL_DATA_BYTES:
        raise AgentError(f"{path}: its 'data' entry is larger than {MAX_MODEL_DATA_BYTES} bytes")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError) as exc:
        raise AgentError(f"{path}: not a stable-baselines3 model (data: {exc})") from None
    if not isinstance(data, dict):
        raise AgentError(f"{path}: not a stable-baselines3 model (data is not an object)")
    return data


def model_algorithm(data: Mapping[str, Any]) -> str | None:
    """Return the algorithm of a model's ``data`` (:func:`read_model_data`), or None.

    The policy class's module names it (``stable_baselines3.dqn.policies``: dqn, likewise sac
    and td3); PPO and A2C share ``common.policies``, and only PPO keeps ``clip_range``.
    """
    policy = data.get("policy_class")
    module = policy.get("__module__") if isinstance(policy, Mapping) else None
    if not isinstance(module, str):
        return None
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "stable_baselines3":
        return None
    if parts[1] in ALGOS:
        return parts[1]
    if parts[1] == "common":
        return "ppo" if "clip_range" in data else "a2c"
    return None


def _space(entry: Any) -> tuple[str, tuple[int, ...] | None, int | None]:
    """(class name, shape, n) of a space as SB3's ``data`` records it (strings mostly)."""
    if not isinstance(entry, Mapping):
        return ("?", None, None)
    kind = re.search(r"\.(\w+)'>", str(entry.get(":type:", "")))
    shape = _recorded_shape(entry.get("_shape"))
    count = _recorded_count(entry.get("n"))
    return (kind.group(1) if kind else "?", shape, count)


def _recorded_shape(raw_shape: Any) -> tuple[int, ...] | None:
    """A space's shape from its ``_shape`` entry (a JSON list or a list), or None."""
    try:
        value = json.loads(raw_shape) if isinstance(raw_shape, str) else raw_shape
    except ValueError:
        return None
    if isinstance(value, list) and all(isinstance(v, int) for v in value):
        return tuple(value)
    return None


def _recorded_count(n: Any) -> int | None:
    """A discrete space's size from its ``n`` entry, or None."""
    try:
        return int(n) if n is not None else None
    except (TypeError, ValueError):
        return None


def _describe_space(kind: str, shape: tuple[int, ...] | None, n: int | None) -> str:
    if n is not None:
        return f"{kind}({n})"
    return f"{kind}(shape {shape})" if shape is not None else kind


def check_model_spaces(model: str | Path, env: Any) -> None:
    """Check that the model's observation and action spaces are the env's, before loading it.

    The spaces come from the zip's JSON metadata (:func:`read_model_data`), so a mismatch is
    found without unpickling anything.

    Raises:
        AgentError: The spaces differ (the message shows both and how to pass the config the
            model was trained with), or the file is not a model.
    """
    data = read_model_data(model)
    problems = []
    for name, space in (
        ("observation", env.observation_space),
        ("action", env.action_space),
    ):
        problem = _space_mismatch(name, data.get(f"{name}_space"), space)
        if problem is not None:
            problems.append(problem)
    if problems:
        raise AgentError(
            f"{model} was trained on another env config ({'; '.join(problems)}): pass the "
            "config it was trained with (--env-config FILE.yaml|json with its observation and "
            f"action keys, or keep its {META_FILE} from agents.train beside it)"
        )


def _space_mismatch(name: str, entry: Any, space: Any) -> str | None:
    """How the model's ``name`` space (its ``data`` entry) differs from the env's, or None."""
    kind, shape, n = _space(entry)
    env_n = getattr(space, "n", None)
    env_kind = type(space).__name__
    env_shape = _env_shape(space)
    if kind == "?":
        return None
    if _same_count(n, env_n) and _same_kind_and_shape(name, kind, shape, env_kind, env_shape):
        return None
    theirs = _describe_space(env_kind, env_shape, None if env_n is None else int(env_n))
    return f"{name}s: the model takes {_describe_space(kind, shape, n)}, the env gives {theirs}"


def _same_count(n: int | None, env_n: Any) -> bool:
    """Whether a model's and an env's discrete sizes agree, where both spaces have one."""
    return n is None or env_n is None or int(env_n) == n


def _same_kind_and_shape(
    name: str,
    kind: str,
    shape: tuple[int, ...] | None,
    env_kind: str,
    env_shape: tuple[int, ...] | None,
) -> bool:
    """Whether a model's space has the env's class and shape (if it records one)."""
    if name == "observation" and _flattened(kind, shape, env_kind, env_shape):
        return True  # trained behind FlattenObservation: make_agent flattens for it
    return kind == env_kind and (shape is None or shape == env_shape)


def _env_shape(space: Any) -> tuple[int, ...] | None:
    """The shape of a gymnasium space, or None for a space without one."""
    return tuple(space.shape) if getattr(space, "shape", None) is not None else None


def _flattened(
    kind: str, shape: tuple[int, ...] | None, env_kind: str, env_shape: tuple[int, ...] | None
) -> bool:
    """Whether a model's Box observation is the env's Box observation flattened."""
    if kind != "Box" or env_kind != "Box" or shape is None or env_shape is None:
        return False
    size = 1
    for extent in env_shape:
        size *= extent
    return len(shape) == 1 and len(env_shape) > 1 and shape[0] == size


def flattens_observation(model: str | Path, env: Any) -> bool:
    """Whether ``model`` was trained on ``env``'s observations flattened (FlattenObservation)."""
    kind, shape, _ = _space(read_model_data(model).get("observation_space"))
    space = env.observation_space
    return _flattened(kind, shape, type(space).__name__, _env_shape(space))


class FlatObservationPolicy:
    """A model trained behind gymnasium's ``FlattenObservation``, driving the unwrapped env.

    Args:
        model: The loaded model (its observation space is the env's, flattened).
        shape: The env's observation shape.
    """

    def __init__(self, model: Policy, shape: tuple[int, ...]) -> None:
        self.model = model
        """ The model, which takes flat observations """
        self.shape = shape
        """ The env's observation shape (one observation; a batch adds a leading axis) """

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return the model's action for the observation flattened as FlattenObservation does."""
        import numpy as np

        array = np.asarray(observation)
        flat = array.reshape(-1) if array.shape == self.shape else array.reshape(len(array), -1)
        return self.model.predict(flat, state, episode_start, deterministic)


def env_overrides(name_or_path: str | Path, spec: ScenarioSpec) -> dict[str, Any]:
    """Return the env kwargs an agent needs (``gym.make(id, **overrides)``).

    ``oracle`` needs ``ContinuousAction`` with the ego's limits (``idm`` works in either action
    space and ``overtaker`` drives the default ``DiscreteMetaAction``, so they get none); a
    trained model needs the observation and action config it was trained with, read from its
    ``meta.json`` (``env_config``, as the training env resolved them, else its ``env_kwargs``,
    at the top level or under ``config``; none without one).

    Raises:
        AgentError: Unknown name and no such model file.
    """
    if _is_name(name_or_path):
        return {"action": continuous_action(_ego_params(spec))} if name_or_path == "oracle" else {}
    model = _model_path(name_or_path)
    meta = read_meta(model)
    resolved = meta.get("env_config", {})
    kwargs = meta.get("env_kwargs", {})
    resolved = dict(resolved) if isinstance(resolved, Mapping) else {}
    kwargs = dict(kwargs) if isinstance(kwargs, Mapping) else {}
    config = kwargs.get("config")
    nested = dict(config) if isinstance(config, Mapping) else {}
    # What the env resolved at training, else what was asked (a top-level key over config's).
    merged = {**nested, **kwargs, **resolved}
    return {k: merged[k] for k in SPACE_KEYS if k in merged}


def _model_path(name_or_path: str | Path) -> Path:
    """The model file, exactly as named (no ``.zip`` added, nothing looked up elsewhere)."""
    path = Path(name_or_path)
    if not path.is_file():
        sibling = Path(f"{path}.zip")
        hint = f" (there is {sibling}: pass that path exactly)" if sibling.is_file() else ""
        if path.suffix == ".zip" or len(path.parts) > 1:
            raise AgentError(f"no such model file: {name_or_path}{hint}")
        raise AgentError(
            f"unknown agent {str(name_or_path)!r}: not one of {', '.join(BASELINES)} and no "
            f"such model file{hint}"
        )
    return path


def is_model(name_or_path: str | Path) -> bool:
    """Whether ``name_or_path`` names a model file rather than a baseline."""
    return not _is_name(name_or_path)


def require_rl() -> None:
    """Check that stable-baselines3 (the ``rl`` extra) is installed, before any work.

    Raises:
        AgentError: It is not.
    """
    if importlib.util.find_spec("stable_baselines3") is None:
        raise AgentError("loading a model needs stable-baselines3: pip install 'tscenv[rl]'")


def load_model(path: str | Path, algo: str | None = None) -> Policy:
    """Load a stable-baselines3 model, once per process (trusted files only: this unpickles).

    The algorithm is ``algo``, else the ``algo`` of the ``meta.json`` beside the file, else the
    one the zip's JSON metadata names (:func:`model_algorithm`); the file is unpickled by that
    algorithm alone, with an :class:`UntrustedModelWarning`.

    Raises:
        AgentError: No such file, stable-baselines3 missing, not a model, an unknown
            algorithm, or the algorithm cannot read it.
    """
    model = _model_path(path)
    require_rl()
    import stable_baselines3 as sb3

    data = read_model_data(model)
    name = algo or read_meta(model).get("algo") or model_algorithm(data)
    if not name:
        raise AgentError(
            f"{model}: cannot tell its algorithm from its metadata; name it as 'algo' in a "
            f"{META_FILE} beside it ({', '.join(ALGOS)})"
        )
    candidate = str(name).lower()
    if candidate not in ALGOS:
        raise AgentError(f"{model}: unknown algorithm {candidate!r} (known: {', '.join(ALGOS)})")
    stat = model.stat()
    key = (os.path.realpath(model), stat.st_size, stat.st_mtime_ns, candidate)
    if key in _LOADED:
        return _LOADED[key]
    warnings.warn(model_warning(model), UntrustedModelWarning, stacklevel=2)
    cls = getattr(sb3, candidate.upper())
    try:
        with open(model, "rb") as fh:  # a file object: SB3 adds no suffix and looks nowhere else
            loaded: Policy = cls.load(fh, device="cpu")
    except Exception as exc:  # SB3 raises many kinds for a corrupt file or another algorithm
        raise AgentError(
            f"{model}: not a {candidate.upper()} model ({type(exc).__name__}: {exc})"
        ) from None
    _LOADED[key] = loaded
    return loaded


def make_agent(name_or_path: str | Path, env: Any, seed: int = 0) -> Policy:
    """Return the agent ``name_or_path`` for ``env`` (made with :func:`env_overrides`).

    Args:
        name_or_path: ``random``, ``idle``, ``idm``, ``overtaker``, ``oracle`` or a model file.
        env: The environment the agent will drive (wrappers allowed).
        seed: Seed of the agent's own randomness (``random``).

    Raises:
        AgentError: Unknown agent, missing or unreadable model, or an env the agent cannot drive.
    """
    if not _is_name(name_or_path):
        model = _model_path(name_or_path)
        check_model_spaces(model, env)
        loaded = load_model(name_or_path)
        if flattens_observation(model, env):
            return FlatObservationPolicy(loaded, tuple(env.observation_space.shape))
        return loaded
    factories: dict[str, Callable[[], Policy]] = {
        "random": lambda: RandomAgent(env, seed),
        "idle": lambda: IdleAgent(env),
        "idm": lambda: IDMAgent(env),
        "overtaker": lambda: _overtaker(env),
        "oracle": lambda: _oracle(env),
    }
    return factories[str(name_or_path)]()


def _overtaker(env: Any) -> Policy:
    from highway_env.envs.common.action import DiscreteMetaAction

    base = env.unwrapped
    if not isinstance(base.action_type, DiscreteMetaAction):
        raise AgentError("the overtaker needs DiscreteMetaAction (the env's default action)")
    if base.spec_.road.kind != "straight":
        raise AgentError(
            f"the overtaker drives on a straight road; {base.spec_.name!r} has a "
            f"{base.spec_.road.kind} road"
        )
    return OvertakerAgent(env)


def _oracle(env: Any) -> Policy:
    from highway_env.envs.common.action import ContinuousAction

    if not isinstance(env.unwrapped.action_type, ContinuousAction):
        raise AgentError("the oracle needs ContinuousAction: make the env with env_overrides()")
    return OracleAgent(env)


__all__ = [
    "ALGOS",
    "BASELINES",
    "META_FILE",
    "FlatObservationPolicy",
    "UntrustedModelWarning",
    "check_model_spaces",
    "continuous_action",
    "env_overrides",
    "is_model",
    "load_model",
    "make_agent",
    "model_algorithm",
    "model_warning",
    "read_meta",
    "read_model_data",
    "require_rl",
]
