"""The episode runner: an agent on a TSC environment, one row per episode, serial or parallel.

Which scenario an episode plays and the seed of its reset are fixed by the evaluation seed
alone (:func:`plan_episodes`), and every episode is run with a fresh reset and, for the
scripted agents, a fresh agent seeded with the episode's seed; so results do not depend on the
backend, the number of workers or the order episodes finish in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from tscenv.errors import TscenvError
from tscenv.parallel import ray_map
from tscenv.scenario.concrete import ConcreteScenario

Backend = Literal["serial", "process", "ray"]

CHUNKS_PER_WORKER = 4
""" Jobs per worker: each job makes its env and agent once and plays a chunk of episodes """


@dataclass(frozen=True, slots=True, kw_only=True)
class EpisodePlan:
    """One episode to play: which scenario of the (split) library, and the reset's seed."""

    episode: int
    scenario_index: int
    seed: int


@dataclass(frozen=True, slots=True, kw_only=True)
class EvaluationJob:
    """What a worker needs to play episodes: the env, the agent and the plans."""

    env_id: str
    env_kwargs: Mapping[str, Any]
    agent: str
    """ A baseline name or a model path (``agents.registry.make_agent``) """
    plans: tuple[EpisodePlan, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class EpisodeResult:
    """What happened in one episode."""

    episode: int
    seed: int
    scenario_index: int
    scenario_id: str
    class_key: str
    success: bool
    """ The ego realised every scene in order, the last one holding at the end, without a crash """
    crashed: bool
    offroad: bool
    min_ttc: float
    """ Smallest time to collision over the episode [s] (inf if never closing) """
    min_gap: float
    """ Smallest distance between the ego's body and another's [m] """
    time_to_success: float | None
    """ First time at which the run had realised the scenario [s] (None if never) """
    episode_return: float
    steps: int
    """ Policy steps """
    duration: float
    """ Scenario time at the end [s] """
    scenes_reached: int
    features: Mapping[str, Any] = field(default_factory=dict)
    """ The scenario's ``features`` record """
    scene_slices: Mapping[str, int] = field(default_factory=dict)
    """ Slices the plan spends in each scene """

    def row(self) -> dict[str, Any]:
        """Return the flat row of ``episodes.csv`` (module doc of ``tscenv.evaluation.report``)."""
        out: dict[str, Any] = {
            "episode": self.episode,
            "seed": self.seed,
            "scenario_index": self.scenario_index,
            "scenario_id": self.scenario_id,
            "class_key": self.class_key,
            "success": self.success,
            "crashed": self.crashed,
            "offroad": self.offroad,
            "min_ttc": self.min_ttc,
            "min_gap": self.min_gap,
            "time_to_success": self.time_to_success,
            "return": self.episode_return,
            "steps": self.steps,
            "duration": self.duration,
            "scenes_reached": self.scenes_reached,
        }
        for name, value in sorted(self.features.items()):
            if _is_bin(name, value):
                out[f"bin:{name}"] = f"{float(value[0]):g}:{float(value[1]):g}"
            elif isinstance(value, list | tuple):
                out[f"feature:{name}"] = " ".join(str(v) for v in value)
            else:
                out[f"feature:{name}"] = value
        for scene, n in self.scene_slices.items():
            out[f"slices:{scene}"] = n
        return out


def _is_bin(name: str, value: Any) -> bool:
    return (
        " in " in name
        and isinstance(value, list | tuple)
        and len(value) == 2
        and all(isinstance(v, int | float) for v in value)
    )


def scene_slices(sc: ConcreteScenario, scenes: Sequence[str]) -> dict[str, int]:
    """Return how many slices of the plan each scene (in the abstract scenario's order) holds."""
    return {name: sum(1 for s in sc.scene_of_slice if s == name) for name in scenes}


def plan_episodes(n_scenarios: int, episodes: int, seed: int) -> tuple[EpisodePlan, ...]:
    """Return the episodes' scenarios and reset seeds, fixed by ``seed``.

    Scenarios are drawn as successive random permutations of the library (every scenario once
    before any twice) and reset seeds from a second generator, both seeded by ``seed``; so the
    first k plans of a longer run are the plans of a run of k episodes.

    Raises:
        ValueError: No scenarios, or fewer than one episode.
    """
    if n_scenarios < 1 or episodes < 1:
        raise ValueError(f"need scenarios and episodes, got {n_scenarios} and {episodes}")
    scenarios = np.random.default_rng([seed, 0])
    order: list[int] = []
    while len(order) < episodes:
        order += [int(i) for i in scenarios.permutation(n_scenarios)]
    seeds = np.random.default_rng([seed, 1]).integers(0, 2**31 - 1, size=episodes)
    return tuple(
        EpisodePlan(episode=i, scenario_index=order[i], seed=int(seeds[i])) for i in range(episodes)
    )


def run_episode(env: Any, agent: Any, plan: EpisodePlan) -> EpisodeResult:
    """Play one episode of ``plan`` with ``agent`` (SB3's ``predict``, deterministic)."""
    obs, info = env.reset(seed=plan.seed, options={"scenario_index": plan.scenario_index})
    state: Any = None
    start = np.ones((1,), dtype=bool)
    total, steps = 0.0, 0
    time_to_success: float | None = None
    done = False
    while not done:
        action, state = agent.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if time_to_success is None and info["success"]:
            time_to_success = float(info["time"])
        done = bool(terminated or truncated)
    base = env.unwrapped
    sc = base.scenario
    return EpisodeResult(
        episode=plan.episode,
        seed=plan.seed,
        scenario_index=plan.scenario_index,
        scenario_id=str(info["scenario_id"]),
        class_key=str(info["class_key"]),
        success=bool(info["success"]),
        crashed=bool(info["crashed"]),
        offroad=bool(info["offroad"]),
        min_ttc=float(info["min_ttc"]),
        min_gap=float(info["min_gap"]),
        time_to_success=time_to_success if info["success"] else None,
        episode_return=total,
        steps=steps,
        duration=float(info["time"]),
        scenes_reached=int(info["scenes_reached"]),
        features=dict(sc.features),
        scene_slices=scene_slices(sc, [s.name for s in base.spec_.scenes]),
    )


def make_env(env_id: str, env_kwargs: Mapping[str, Any]) -> Any:
    """Return ``gym.make(env_id, **env_kwargs)`` after registering the TSC environments.

    Raises:
        TscenvError: No environment has that id.
    """
    import gymnasium as gym

    import tscenv.envs  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        tsc = sorted(k for k in gym.registry if k.startswith("TSC"))
        raise TscenvError(f"unknown environment id {env_id!r} (TSC ids: {', '.join(tsc)})")
    return gym.make(env_id, **dict(env_kwargs))


def run_job(
    job: EvaluationJob, on_episode: Callable[[EpisodeResult], None] | None = None
) -> list[EpisodeResult]:
    """Play a job's episodes in one env (a worker's unit of work)."""
    from tscenv.evaluation.policy import agent_registry

    agents = agent_registry()
    env = make_env(job.env_id, job.env_kwargs)
    try:
        shared = None if job.agent in agents.BASELINES else agents.make_agent(job.agent, env)
        out = []
        for plan in job.plans:
            agent = (
                shared if shared is not None else agents.make_agent(job.agent, env, seed=plan.seed)
            )
            out.append(run_episode(env, agent, plan))
            if on_episode:
                on_episode(out[-1])
        return out
    finally:
        env.close()


def chunk(plans: Sequence[EpisodePlan], jobs: int) -> list[tuple[EpisodePlan, ...]]:
    """Split plans into at most ``jobs`` contiguous chunks of near-equal size."""
    jobs = max(1, min(jobs, len(plans)))
    size = math.ceil(len(plans) / jobs)
    return [tuple(plans[i : i + size]) for i in range(0, len(plans), size)]


def run_episodes(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    agent: str,
    plans: Sequence[EpisodePlan],
    *,
    backend: Backend = "serial",
    workers: int = 1,
    address: str | None = None,
    on_episode: Callable[[EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Play every plan; return the results in episode order.

    Args:
        env_id: Gymnasium id.
        env_kwargs: ``gym.make`` kwargs (split, library, action ...).
        agent: Baseline name or model path.
        plans: The episodes (:func:`plan_episodes`).
        backend: ``serial``, ``process`` (a local pool of ``workers``) or ``ray``.
        workers: Parallel workers (ignored by ``serial``).
        address: Ray cluster address (None: a local instance with ``workers`` CPUs).
        on_episode: Called with each result as it arrives (progress).

    Raises:
        TscenvError: Ray was asked for but is not installed, or the env cannot be made.
    """
    results: dict[int, EpisodeResult] = {}

    def done(batch: list[EpisodeResult]) -> None:
        for r in batch:
            results[r.episode] = r
            if on_episode:
                on_episode(r)

    if backend == "serial" or (backend == "process" and workers <= 1):
        job = EvaluationJob(env_id=env_id, env_kwargs=env_kwargs, agent=agent, plans=tuple(plans))
        run_job(job, lambda r: done([r]))
    else:
        jobs = [
            EvaluationJob(env_id=env_id, env_kwargs=env_kwargs, agent=agent, plans=c)
            for c in chunk(plans, workers * CHUNKS_PER_WORKER)
        ]
        _run_parallel(jobs, backend, workers, address, done)
    return [results[p.episode] for p in plans]


def _run_parallel(
    jobs: list[EvaluationJob],
    backend: Backend,
    workers: int,
    address: str | None,
    done: Callable[[list[EpisodeResult]], None],
) -> None:
    """Run the jobs on Ray or on a local pool of ``workers`` processes, each batch to ``done``."""
    if backend == "ray":
        ray_map(run_job, jobs, workers=workers, address=address, done=done)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for batch in pool.map(run_job, jobs):
            done(batch)


__all__ = [
    "CHUNKS_PER_WORKER",
    "Backend",
    "EpisodePlan",
    "EpisodeResult",
    "EvaluationJob",
    "chunk",
    "make_env",
    "plan_episodes",
    "run_episode",
    "run_episodes",
    "run_job",
    "scene_slices",
]
