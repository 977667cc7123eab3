"""Train a stable-baselines3 agent on the ``train`` split of a TSC environment.

``python -m agents.train --env TSCOvertake-v0 --algo ppo --config configs/agents/ppo_overtake.yaml
-o runs/ppo`` writes ``runs/ppo/model.zip``, ``config.yaml`` (the effective config), ``meta.json``
(algorithm, env id and kwargs, the observation and action config the env resolved, which
``tscenv evaluate`` makes its env with, seed, steps, wall time, steps/s, library versions) and
``checkpoints/``; with TensorBoard installed also ``tb/``. Exit status 0, or 2 on bad input.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from agents.config import TRAINABLE, TrainConfig, load_train_config
from agents.registry import META_FILE, SPACE_KEYS
from tscenv.errors import TscenvError

MODEL_FILE = "model.zip"
""" Name of the trained model in the output folder """

TORCH_THREADS = 1
""" Default torch threads: the envs step in this one process and the networks are small, so
more threads only contend with the envs (a DQN gradient step per env step ran 10x slower with 2) """


def env_kwargs(config: TrainConfig, split: str = "train") -> dict[str, Any]:
    """Return the ``gym.make`` kwargs of the training envs (``split`` added)."""
    return {**dict(config.env_kwargs), "split": split}


def _progress_callback(total: int) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class TqdmProgress(BaseCallback):
        """A tqdm bar over environment steps (SB3's own bar needs ``rich``)."""

        def __init__(self) -> None:
            super().__init__()
            self.bar: Any = None

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, unit="step", desc="training", mininterval=2.0)

        def _on_step(self) -> bool:
            self.bar.update(min(int(self.num_timesteps), total) - self.bar.n)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return TqdmProgress()


def train(
    config: TrainConfig, output: Path, *, progress: bool = True, threads: int = TORCH_THREADS
) -> dict[str, Any]:
    """Train ``config`` and save the model, config and meta data in ``output``; return the meta.

    Raises:
        TscenvError: stable-baselines3 is missing, or the env cannot be made.
    """
    try:
        import stable_baselines3 as sb3
        from stable_baselines3.common.callbacks import CheckpointCallback  # noqa: F401 (used in _learn)
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv
    except ImportError:
        raise TscenvError("training needs stable-baselines3: pip install 'tscenv[rl]'") from None
    import gymnasium as gym
    import torch

    import tscenv.envs  # registers the environments

    torch.set_num_threads(threads)

    if config.env not in gym.registry:
        raise TscenvError(f"unknown environment id {config.env!r}")
    output.mkdir(parents=True, exist_ok=True)
    kwargs = env_kwargs(config)
    venv = make_vec_env(
        config.env,
        n_envs=config.n_envs,
        seed=config.seed,
        env_kwargs=kwargs,
        vec_env_cls=DummyVecEnv,
    )
    model = _new_model(sb3, config, venv, output)
    seconds = _learn(model, config, output, progress)
    model.save(str(output / MODEL_FILE))
    # The observation and action config the model was trained with, as the env resolved them
    # (defaults included), so that an evaluation can make its env with the same spaces.
    env_config = venv.get_attr("config", indices=[0])[0]
    spaces = {k: env_config[k] for k in SPACE_KEYS if k in env_config}
    venv.close()
    (output / "config.yaml").write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))
    meta = {
        "algo": config.algo,
        "env": config.env,
        "env_kwargs": _jsonable(kwargs),
        "env_config": _jsonable(spaces),
        "seed": config.seed,
        "total_timesteps": int(model.num_timesteps),
        "seconds": round(seconds, 3),
        "steps_per_second": round(model.num_timesteps / seconds, 2) if seconds > 0 else None,
        "n_envs": config.n_envs,
        "torch_threads": threads,
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": sb3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "tscenv": tscenv.__version__,
        },
    }
    (output / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return meta


def _new_model(sb3: Any, config: TrainConfig, venv: Any, output: Path) -> Any:
    """The untrained model of ``config``, logging to ``output/tb`` if tensorboard is installed."""
    tensorboard = importlib.util.find_spec("tensorboard") is not None
    algo_cls = getattr(sb3, config.algo.upper())
    return algo_cls(
        config.policy,
        venv,
        seed=config.seed,
        device="cpu",
        verbose=0,
        policy_kwargs=dict(config.policy_kwargs) or None,
        tensorboard_log=str(output / "tb") if tensorboard else None,
        **dict(config.hyperparams),
    )


def _learn(model: Any, config: TrainConfig, output: Path, progress: bool) -> float:
    """Train ``model`` with checkpoints in ``output`` and a progress bar; return the seconds."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    callbacks: list[Any] = [
        CheckpointCallback(
            save_freq=max(config.checkpoint_every // config.n_envs, 1),
            save_path=str(output / "checkpoints"),
            name_prefix=config.algo,
        )
    ]
    rich = importlib.util.find_spec("rich") is not None
    if progress and not rich:
        callbacks.append(_progress_callback(config.total_timesteps))
    start = time.perf_counter()
    model.learn(
        total_timesteps=config.total_timesteps,
        callback=callbacks,
        progress_bar=progress and rich,
    )
    return time.perf_counter() - start


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=list))


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``python -m agents.train``."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.train", description="Train an SB3 agent on the train split."
    )
    parser.add_argument("--config", required=True, help="training config YAML (configs/agents/)")
    parser.add_argument("--env", default=None, help="environment id (default: the config's)")
    parser.add_argument("--algo", choices=TRAINABLE, default=None, help="default: the config's")
    parser.add_argument("--steps", type=int, default=None, help="environment steps")
    parser.add_argument("--seed", type=int, default=None, help="seed of algorithm and envs")
    parser.add_argument("--n-envs", type=int, default=None, help="vectorised environments")
    parser.add_argument(
        "--threads", type=int, default=TORCH_THREADS, help="torch threads (default 1)"
    )
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the training command line; return the exit status."""
    args = build_parser().parse_args(argv)
    try:
        config = load_train_config(
            args.config,
            env=args.env,
            algo=args.algo,
            total_timesteps=args.steps,
            seed=args.seed,
            n_envs=args.n_envs,
        )
        if args.threads < 1:
            raise TscenvError(f"--threads must be a positive integer, got {args.threads}")
        meta = train(config, Path(args.output), progress=not args.quiet, threads=args.threads)
    except TscenvError as exc:
        print(f"agents.train: error: {exc}", file=sys.stderr)
        return 2
    print(
        f"trained {config.algo} on {config.env} (train split) for {meta['total_timesteps']} steps "
        f"in {meta['seconds']:.0f} s ({meta['steps_per_second']} steps/s); "
        f"wrote {Path(args.output) / MODEL_FILE}, config.yaml, {META_FILE}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
