"""Training configuration: a frozen dataclass read once from ``configs/agents/*.yaml``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tscenv.errors import SpecError

ALGOS: Mapping[str, bool] = {"ppo": True, "dqn": True, "a2c": False, "sac": False, "td3": False}
""" The stable-baselines3 algorithms a model file may hold (``agents.registry`` loads any), each
with whether ``agents.train`` trains it """

TRAINABLE = tuple(name for name, trained in ALGOS.items() if trained)
""" The algorithms ``agents.train`` trains (``ppo``, ``dqn``) """

_KEYS = (
    "algo",
    "env",
    "env_kwargs",
    "total_timesteps",
    "n_envs",
    "policy",
    "hyperparams",
    "policy_kwargs",
    "checkpoint_every",
    "seed",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class TrainConfig:
    """What :mod:`agents.train` trains, and how (the YAML keys are the field names)."""

    algo: str = "ppo"
    """ ``ppo`` or ``dqn`` """
    env: str = "TSCOvertake-v0"
    """ Gymnasium id of the environment """
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """ ``gym.make`` kwargs besides ``split`` (e.g. ``config: {library_size: 500}``) """
    total_timesteps: int = 100_000
    """ Environment steps, summed over the vectorised envs """
    n_envs: int = 2
    """ Environments stepped together (``DummyVecEnv``) """
    policy: str = "MlpPolicy"
    """ stable-baselines3 policy name """
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    """ Keyword arguments of the algorithm (``learning_rate``, ``n_steps``, ...) """
    policy_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """ ``policy_kwargs`` of the algorithm (``net_arch``, ...) """
    checkpoint_every: int = 20_000
    """ Environment steps between checkpoints """
    seed: int = 0
    """ Seed of the algorithm and of the envs """

    def __post_init__(self) -> None:
        if self.algo not in TRAINABLE:
            raise SpecError(
                f"algo must be one of {', '.join(TRAINABLE)}, got {self.algo!r}", key="algo"
            )
        self._check_numbers()
        self._check_mappings()

    def _check_numbers(self) -> None:
        """Check that the step counts are positive integers and the seed is not negative."""
        for name in ("total_timesteps", "n_envs", "checkpoint_every"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise SpecError(f"must be a positive integer, got {value!r}", key=name)
        if not isinstance(self.seed, int) or self.seed < 0:
            raise SpecError(f"must be a non-negative integer, got {self.seed!r}", key="seed")

    def _check_mappings(self) -> None:
        """Check that the keyword arguments are mappings and the env's leave the split alone."""
        for name in ("env_kwargs", "hyperparams", "policy_kwargs"):
            if not isinstance(getattr(self, name), Mapping):
                raise SpecError("must be a mapping", key=name)
        if "split" in self.env_kwargs:
            raise SpecError("training always uses split=train", key="env_kwargs.split")

    def to_dict(self) -> dict[str, Any]:
        """Return the config as plain YAML-able data."""
        return {
            "algo": self.algo,
            "env": self.env,
            "env_kwargs": _plain(self.env_kwargs),
            "total_timesteps": self.total_timesteps,
            "n_envs": self.n_envs,
            "policy": self.policy,
            "hyperparams": _plain(self.hyperparams),
            "policy_kwargs": _plain(self.policy_kwargs),
            "checkpoint_every": self.checkpoint_every,
            "seed": self.seed,
        }


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def load_train_config(path: str | Path, **overrides: Any) -> TrainConfig:
    """Read a training config YAML; ``overrides`` that are not None replace its keys.

    Raises:
        SpecError: Unreadable file, unknown key or invalid value (the message names the file).
    """
    path = Path(path)
    data = _read_keys(path)
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return TrainConfig(**data)
    except SpecError as exc:
        raise SpecError(exc.message, file=str(path), key=exc.key) from None
    except TypeError as exc:
        raise SpecError(str(exc), file=str(path)) from None


def _read_keys(path: Path) -> dict[str, Any]:
    """The keys of the training config YAML at ``path``, all of them known."""
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise SpecError(f"cannot read the training config: {exc}", file=str(path)) from None
    if not isinstance(data, dict):
        raise SpecError("a training config is a mapping of keys", file=str(path))
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise SpecError(
            f"unknown keys {', '.join(unknown)} (known: {', '.join(_KEYS)})", file=str(path)
        )
    return data


__all__ = ["ALGOS", "TRAINABLE", "TrainConfig", "load_train_config"]
