"""Playing falsification episodes: one environment and agent reused, or forked player processes.

A falsification run (``tscenv.evaluation.falsify``) plays the agent under test on every scenario
it chooses. :class:`ScenarioPlayer` plays concrete scenarios one after another in one ``TSC-v0``
environment with one agent, swapping the library at each seeded reset, so an episode costs its
reset and steps alone and does not depend on the episodes before it; :func:`play_scenario` plays
one scenario in an environment of its own. :func:`players` gives the search a way to start an
episode and wait for its last ``info``: here, when the result is asked for, or in forked worker
processes (``tscenv.parallel.forked_pool``) that play while the solver chooses the next scenarios.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.scenario import ScenarioSpec

AgentFactory = Callable[[Any, int], Any]
""" ``(env, seed) -> policy`` with SB3's ``predict``: how the agent under test is made """


_WORKER_PLAY: Callable[[ConcreteScenario], Mapping[str, Any]] | None = None
""" In a player process: its ``play`` (inherited from the parent when the process forked) """


def _set_worker_play(play: Callable[[ConcreteScenario], Mapping[str, Any]]) -> None:
    """Make ``play`` this player process's; Ctrl-C is left to the parent (it stops the run)."""
    import signal

    global _WORKER_PLAY
    _WORKER_PLAY = play
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _play_in_worker(sc: ConcreteScenario) -> dict[str, Any]:
    """Play ``sc`` with this player process's ``play``; return the last ``info``."""
    assert _WORKER_PLAY is not None
    return dict(_WORKER_PLAY(sc))


@contextlib.contextmanager
def players(
    play: Callable[[ConcreteScenario], Mapping[str, Any]], workers: int
) -> Iterator[tuple[Callable[[ConcreteScenario], Callable[[], Mapping[str, Any]]], int]]:
    """``(submit, depth)``: ``submit(sc)`` starts an episode, returning a wait for its ``info``.

    With more than one worker, each of ``workers`` processes forks with ``play`` (its own
    environment and agent, made at its first episode) and ``depth`` is ``workers + 1``: one
    scenario is chosen ahead while they play. With one worker, or where processes cannot fork
    (a daemonic process, a platform without ``fork``), ``play`` runs here when the result is
    asked for and ``depth`` is 1.
    """
    from tscenv.parallel import forked_pool

    pool = forked_pool(workers, _set_worker_play, play) if workers > 1 else None
    if pool is None:

        def here(sc: ConcreteScenario) -> Callable[[], Mapping[str, Any]]:
            return lambda: play(sc)

        yield here, 1
        return

    def there(sc: ConcreteScenario) -> Callable[[], Mapping[str, Any]]:
        return pool.submit(_play_in_worker, sc).result

    try:
        yield there, workers + 1
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


class ScenarioPlayer:
    """Plays concrete scenarios one after another in one environment, with one agent.

    The environment (``TSC-v0`` on the scenario) and the agent are made at the first episode;
    each later one swaps the library for its scenario at the reset, as highway-env's
    ``options["config"]`` does, so an episode costs a reset and its steps alone. Every reset is
    seeded with ``seed``, so an episode does not depend on the ones before it (but for the
    agent's own random state, which deterministic agents do not use).

    Args:
        spec: The abstract scenario the scenarios are of (its scenes judge the episodes).
        make_agent: Makes the agent under test for the env.
        seed: The env's reset seed and the agent's seed.
        traffic: The environment's traffic: ``replay`` or ``reactive``.
        env_overrides: Further ``gym.make`` keywords, e.g. the action space an agent needs.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        make_agent: AgentFactory,
        *,
        seed: int = 0,
        traffic: str = "replay",
        env_overrides: Mapping[str, Any] | None = None,
    ) -> None:
        self.spec = spec
        self.make_agent = make_agent
        self.seed = seed
        self.traffic = traffic
        self.env_overrides = dict(env_overrides or {})
        self.env: Any = None
        self.agent: Any = None

    def __call__(self, sc: ConcreteScenario) -> Mapping[str, Any]:
        """Play ``sc`` once; return the episode's last ``info``."""
        import numpy as np

        options: dict[str, Any] = {"scenario_index": 0}
        if self.env is None:
            from tscenv.evaluation.episodes import make_env

            scenario = self.spec.source if self.spec.source else self.spec.name
            kwargs = {
                **self.env_overrides,
                "scenario": scenario,
                "library": [sc],
                "traffic": self.traffic,
            }
            self.env = make_env("TSC-v0", kwargs)
            self.agent = self.make_agent(self.env, self.seed)
        else:
            options["config"] = {"library": [sc]}
        obs, info = self.env.reset(seed=self.seed, options=options)
        state: Any = None
        start = np.ones((1,), dtype=bool)
        done = False
        while not done:
            action, state = self.agent.predict(
                obs, state=state, episode_start=start, deterministic=True
            )
            start = np.zeros((1,), dtype=bool)
            obs, _, terminated, truncated, info = self.env.step(action)
            done = bool(terminated or truncated)
        return dict(info)

    def close(self) -> None:
        """Close the environment (a later episode makes a new one)."""
        if self.env is not None:
            self.env.close()
        self.env = self.agent = None


def play_scenario(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    make_agent: AgentFactory,
    *,
    seed: int = 0,
    traffic: str = "replay",
    env_overrides: Mapping[str, Any] | None = None,
) -> Mapping[str, Any]:
    """Play ``sc`` once with the agent ``make_agent`` makes; return the last ``info``.

    A new environment and agent for the one episode (:class:`ScenarioPlayer` keeps them).
    """
    player = ScenarioPlayer(
        spec, make_agent, seed=seed, traffic=traffic, env_overrides=env_overrides
    )
    try:
        return player(sc)
    finally:
        player.close()


__all__ = ["AgentFactory", "ScenarioPlayer", "play_scenario", "players"]
