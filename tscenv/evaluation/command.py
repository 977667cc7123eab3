"""The ``tscenv evaluate`` sub-command: an agent on held-out scenarios, rates with intervals.

``tscenv evaluate --env TSCOvertake-v0 --agent idm --episodes 200 --split test --seed 0 -o
results/`` writes ``episodes.csv``, ``summary.json``, ``report.md`` and
``success_by_feature.png`` (:mod:`tscenv.evaluation.report`). The agent is a baseline name
(``random``, ``idle``, ``idm``, ``oracle``) or a stable-baselines3 model file, taken exactly as
given; loading a model unpickles it, so load only files you trust (a warning says so). A model
is checked before any episode: stable-baselines3 must be installed, and its observation and
action spaces (read from the zip's JSON metadata, without unpickling) must be the env's; the
env config it was trained with comes from its ``meta.json`` (written by ``agents.train``) or
from ``--env-config FILE`` (YAML or JSON: ``gym.make`` keywords such as ``observation`` and
``action``). Exit status 0, or 2 on bad input (unknown env or agent, missing model file, spaces
that differ, bad library or config).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from tscenv.arguments import episode_count, non_negative_int, positive_int, worker_count
from tscenv.envs import ENV_IDS
from tscenv.errors import SpecError, TscenvError
from tscenv.spec.limits import MAX_CONFIG_FILE_BYTES, over_limit

if TYPE_CHECKING:
    from tscenv.evaluation.episodes import Backend, EpisodePlan, EpisodeResult
    from tscenv.evaluation.policy import AgentRegistry

EXIT_OK = 0
""" The evaluation ran """


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv evaluate`` to ``parser``.

    Destinations: ``env``, ``agent``, ``episodes``, ``split``, ``seed``, ``output`` (Path),
    ``backend``, ``workers``, ``address``, ``scenario``, ``library``, ``library_size``,
    ``traffic``, ``quiet``.
    """
    parser.add_argument("--env", required=True, help="environment id, e.g. TSCOvertake-v0")
    parser.add_argument(
        "--agent",
        required=True,
        help="random, idle, idm, oracle, or a stable-baselines3 model.zip, the path exactly "
        "(trusted files only: loading unpickles, and a model file can run any code)",
    )
    parser.add_argument(
        "--env-config",
        type=Path,
        default=None,
        metavar="FILE",
        help="YAML or JSON mapping of gym.make keywords the model was trained with (e.g. "
        "observation, action); default: the model's meta.json from agents.train",
    )
    parser.add_argument("--episodes", type=episode_count, default=100, help="default 100")
    parser.add_argument(
        "--split", choices=("train", "test", "all"), default="test", help="default test"
    )
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="picks scenarios and reset seeds (default 0)",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument("--backend", choices=("process", "ray"), default="process")
    parser.add_argument(
        "--workers", type=worker_count, default=1, help="parallel workers (default 1: serial)"
    )
    parser.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    parser.add_argument(
        "--scenario", default=None, help="bundled name or YAML (needed by TSC-v0 with --library)"
    )
    parser.add_argument("--library", type=Path, default=None, help="JSON Lines library to play")
    parser.add_argument(
        "--library-size",
        type=positive_int,
        default=None,
        help="size of the default library of a bundled scenario (default: the whole shipped "
        "library, see docs/replay.md; another size is enumerated once, then cached)",
    )
    parser.add_argument(
        "--traffic",
        choices=("replay", "reactive"),
        default="replay",
        help="traffic follows its plan (replay, default) or keeps its path and yields to the ego "
        "along it (reactive: IDM speed, docs/replay.md)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """Return the ``gym.make`` kwargs of the evaluation env (agent overrides not included).

    Raises:
        TscenvError: Unknown env id, or TSC-v0 without ``--scenario``.
    """
    if args.env not in ENV_IDS:
        raise TscenvError(f"unknown environment id {args.env!r} (known: {', '.join(ENV_IDS)})")
    scenario = args.scenario or ENV_IDS[args.env]
    if scenario is None:
        raise SpecError(f"{args.env} needs --scenario (and --library for a YAML)", key="--scenario")
    kwargs: dict[str, Any] = {"scenario": str(scenario)}
    if getattr(args, "traffic", "replay") != "replay":
        kwargs["traffic"] = args.traffic
    if args.split != "all":
        kwargs["split"] = args.split
    return kwargs | _library_kwargs(args)


def _library_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The ``library`` file (which must exist) or the ``library_size`` of the env, if given.

    Raises:
        SpecError: ``--library`` names no file.
    """
    if args.library is not None:
        if not Path(args.library).is_file():
            raise SpecError(f"no such library file: {args.library}", key="--library")
        return {"library": str(args.library)}
    if args.library_size is not None:
        return {"config": {"library_size": args.library_size}}
    return {}


def read_env_config(path: Path) -> dict[str, Any]:
    """Read ``--env-config``: a YAML (or JSON, a subset of YAML) mapping of ``gym.make`` keywords.

    Raises:
        SpecError: Unreadable, too large, not YAML, or not a mapping (the message names the file).
    """
    data = _parse_yaml(_read_bounded(path), path)
    if not isinstance(data, Mapping) or not all(isinstance(k, str) for k in data):
        raise SpecError(
            "an env config is a mapping of gym.make keywords, e.g. observation: {type: Kinematics}",
            file=str(path),
        )
    try:
        json.dumps(data)  # plain data only (no dates or other YAML types)
    except (TypeError, ValueError) as exc:
        raise SpecError(f"holds a value that is not plain data ({exc})", file=str(path)) from None
    return dict(data)


def _read_bounded(path: Path) -> bytes:
    """The bytes of ``path``, refused past :data:`MAX_CONFIG_FILE_BYTES` or if unreadable."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_FILE_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"cannot read it: {exc.strerror or exc}", file=str(path)) from None
    if len(raw) > MAX_CONFIG_FILE_BYTES:
        raise SpecError(
            over_limit("the file", MAX_CONFIG_FILE_BYTES, "MAX_CONFIG_FILE_BYTES", "bytes"),
            file=str(path),
        )
    return raw


def _parse_yaml(raw: bytes, path: Path) -> Any:
    """The YAML document in ``raw`` (UTF-8), a SpecError with its line if it is not one."""
    try:
        return yaml.safe_load(raw.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError, RecursionError) as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        raise SpecError(
            f"not YAML or JSON: {type(exc).__name__}",
            file=str(path),
            line=None if line is None else line + 1,
        ) from None


def merge_env_kwargs(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``base`` updated by ``extra``, the two ``config`` mappings merged key by key."""
    out = {**base, **extra}
    if isinstance(base.get("config"), Mapping) and isinstance(extra.get("config"), Mapping):
        out["config"] = {**base["config"], **extra["config"]}
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``tscenv evaluate``; return the exit status (bad input raises TscenvError: 2)."""
    from tscenv.evaluation.episodes import plan_episodes
    from tscenv.evaluation.metrics import summarize
    from tscenv.evaluation.policy import agent_registry
    from tscenv.evaluation.report import write_report

    agents = agent_registry()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    kwargs = _run_env_kwargs(args, agents)
    model = agents.is_model(args.agent)
    if model:
        agents.require_rl()
    n_scenarios = _library_size(args, kwargs, agents, model)
    if model:
        print(f"tscenv: warning: {agents.model_warning(args.agent)}", file=sys.stderr)
        warnings.simplefilter("ignore", agents.UntrustedModelWarning)  # said once, here
    plans = plan_episodes(n_scenarios, args.episodes, args.seed)
    backend: Backend = "serial" if args.backend == "process" and args.workers <= 1 else args.backend
    start = time.perf_counter()
    results = _play(args, kwargs, plans, backend)
    seconds = time.perf_counter() - start
    rows = [r.row() for r in results]
    summary = summarize(rows)
    settings = {
        "env": args.env,
        "agent": str(args.agent),
        "split": args.split,
        "seed": args.seed,
        "episodes": args.episodes,
        "library_scenarios": n_scenarios,
        "env_kwargs": kwargs,
        "traffic": kwargs.get("traffic", "replay"),
        "backend": backend,
        "workers": args.workers,
    }
    timing = _timing(seconds, sum(r.steps for r in results))
    write_report(Path(args.output), rows, summary, settings, timing)
    print(
        f"{args.agent} on {args.env} ({args.split}, {summary.episodes} episodes, "
        f"{summary.scenarios} scenarios): success {summary.success}, "
        f"collision {summary.collision}, off-road {summary.offroad}"
    )
    print(f"wrote {Path(args.output) / 'episodes.csv'}, summary.json, report.md")
    return EXIT_OK


def _run_env_kwargs(args: argparse.Namespace, agents: AgentRegistry) -> dict[str, Any]:
    """The env's ``gym.make`` kwargs: the command line's, the agent's overrides, --env-config."""
    from tscenv.replay.scenarios import resolve_spec

    kwargs = env_kwargs(args)
    spec = resolve_spec(kwargs["scenario"])
    kwargs.update(agents.env_overrides(args.agent, spec))
    if getattr(args, "env_config", None) is not None:
        kwargs = merge_env_kwargs(kwargs, read_env_config(args.env_config))
    return kwargs


def _timing(seconds: float, steps: int) -> dict[str, Any]:
    """A run's wall time [s], its env steps and their rate [1/s] (None for no time at all)."""
    return {
        "seconds": round(seconds, 3),
        "env_steps": steps,
        "steps_per_second": round(steps / seconds, 1) if seconds > 0 else None,
    }


def _library_size(
    args: argparse.Namespace, kwargs: dict[str, Any], agents: AgentRegistry, model: bool
) -> int:
    """The scenarios of the env's library; a model's spaces are checked against the env's."""
    from tscenv.evaluation.episodes import make_env

    env = make_env(args.env, kwargs)
    try:
        n_scenarios = len(env.unwrapped.scenarios)
        if model:  # before any episode, and before anything is unpickled
            agents.check_model_spaces(args.agent, env)
    finally:
        env.close()
    return n_scenarios


def _play(
    args: argparse.Namespace,
    kwargs: dict[str, Any],
    plans: Sequence[EpisodePlan],
    backend: Backend,
) -> list[EpisodeResult]:
    """Play the planned episodes, with a progress bar unless ``--quiet``."""
    from tscenv.evaluation.episodes import run_episodes

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(plans), unit="episode", desc=f"{args.agent} on {args.env}")
    try:
        return run_episodes(
            args.env,
            kwargs,
            str(args.agent),
            plans,
            backend=backend,
            workers=args.workers,
            address=args.address,
            on_episode=(lambda _r: bar.update(1)) if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()


__all__ = [
    "EXIT_OK",
    "add_arguments",
    "env_kwargs",
    "merge_env_kwargs",
    "read_env_config",
    "run",
]
