"""TSCEnv: a gymnasium environment that replays concrete scenarios in highway-env."""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from highway_env.envs.common.abstract import AbstractEnv
from highway_env.envs.common.action import DiscreteMetaAction
from highway_env.envs.common.observation import KinematicObservation
from highway_env.vehicle.graphics import VehicleGraphics

from tscenv.errors import SpecError
from tscenv.replay.ego import EgoMDPVehicle, EgoVehicle, continuous_action
from tscenv.replay.observation import FastKinematicObservation
from tscenv.replay.reactive import ReactiveVehicle
from tscenv.replay.road import arm_of, build_road, road_spec_from_dict
from tscenv.replay.scenarios import LIBRARY_KEYS, judged_spec, load_library, resolve_spec
from tscenv.replay.vehicle import TrajectoryVehicle
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.library import Library
from tscenv.scenario.state import actor_state
from tscenv.spec.road import RoadSpec
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.overlap import separation
from tscenv.verify.semantics import SceneTracker
from tscenv.verify.states import SampledActor, road_margin


def check_keys(config: dict[str, Any], known: dict[str, Any]) -> None:
    """Refuse configuration keys that ``known`` lacks, suggesting the closest known one.

    Raises:
        SpecError: Some key is unknown.
    """
    for key in config:
        if key not in known:
            close = difflib.get_close_matches(str(key), list(known), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SpecError(
                f"unknown configuration key {key!r}{hint} (the keys: docs/replay.md, "
                "configuration)",
                key=str(key),
            )


ActorState = tuple[float, float, float, float, float]
""" An actor at one simulation step: (t, x, y, heading, signed speed), rear axle """


class ReplayEnv(AbstractEnv):  # type: ignore[misc]
    """Replay of a given library of concrete scenarios, with the agent driving the ego.

    The environment of :class:`tscenv.envs.TSCEnv` (its docstring documents the spaces, rewards,
    episode end and arguments), without the default libraries: ``library`` must be given. The
    envs layer, above the solver, adds the default libraries (:meth:`default_library`).
    """

    observation_type: Any
    """ highway-env's observation type of the env """

    def __init__(
        self,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        merged = {**(config or {}), **{k: v for k, v in kwargs.items() if v is not None}}
        check_keys(merged, self.default_config())
        self._user_keys: set[str] = set(merged)
        """ The keys the user set (the others follow the scenario: action, screen height) """
        self.spec_: ScenarioSpec
        """ The abstract scenario """
        self.scenarios: Library
        """ The concrete scenarios episodes are drawn from """
        self._library_config: dict[str, Any] = {}
        """ The configuration the library was loaded with (reloaded at a reset when it changed) """
        base = {**self.default_config(), **merged}
        merged.update(self._load(base))
        self.scenario: ConcreteScenario = self.scenarios[0]
        """ The scenario of the current episode """
        self.tracker = SceneTracker(self.spec_)
        self._options: dict[str, Any] = {}
        self._reached = -1
        self._violated = False
        self._offroad = False
        self._last_rewards: dict[str, float] = {}
        self._top_speed = 1.0
        """ The current scenario's ego top planned speed [m/s] (meta-action speeds, reward) """
        self._speed_range_ = (0.0, 1.0)
        self._min_gap = math.inf
        self._min_ttc = math.inf
        self._names: list[str] = []
        self._index = 0
        self._road_cache: tuple[ConcreteScenario, RoadSpec] | None = None
        """ The current scenario and its parsed road """
        self.viewer: Any = None
        self._initialised = False
        super().__init__(merged, render_mode)
        self._initialised = True

    def _load(self, config: dict[str, Any]) -> dict[str, Any]:
        """Load the spec and library of ``config``; return the keys that follow the scenario."""
        self.spec_ = resolve_spec(config["scenario"])
        self.scenarios = load_library(config, self.default_library)
        self._library_config = {k: config[k] for k in LIBRARY_KEYS}
        derived: dict[str, Any] = {}
        if "action" not in self._user_keys:
            reverse = any(a.reverse for a in self.spec_.moving if a.name == "ego")
            derived["action"] = self._action_config(reverse)
        if "screen_height" not in self._user_keys:
            crossing = self.spec_.road.kind == "crossing"
            derived["screen_height"] = 600 if crossing else self.default_config()["screen_height"]
        return derived

    def configure(self, config: dict[str, Any] | None) -> None:
        """Update the configuration, as highway-env does; every key takes effect at the next reset.

        Raises:
            SpecError: A key is not one of :meth:`default_config` (the message suggests the
                closest one).
        """
        if config:
            check_keys(config, self.default_config())
            if getattr(self, "_initialised", False):
                self._user_keys |= set(config)
        super().configure(config)

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Return the default configuration (highway-env's keys plus the TSC keys)."""
        config: dict[str, Any] = super().default_config()
        config.update(
            {
                "scenario": "overtake",
                "library": None,
                "library_size": None,
                "library_seed": 0,
                "split": None,
                "ego": "agent",
                "target_speeds": None,
                "observation": {"type": "Kinematics"},
                "action": {"type": "DiscreteMetaAction"},
                "simulation_frequency": 15,
                "policy_frequency": 5,
                "monitor_tolerance": 0.1,
                "monitor_speed_tolerance": 0.1,
                "offroad_tolerance": 0.3,
                "progress_reward": 1.0,
                "high_speed_reward": 0.5,
                "reward_speed_range": None,
                "success_reward": 1.0,
                "violation_reward": -0.5,
                "collision_reward": -1.0,
                "offroad_reward": -1.0,
                "normalize_reward": True,
                "screen_width": 600,
                "screen_height": 300,
                "centering_position": [0.5, 0.5],
                "scaling": 5.5,
                "camera": "ego",
                "traffic": "replay",
            }
        )
        return config

    def define_spaces(self) -> None:
        """Make the spaces as highway-env does, the action space seeded from the env's generator.

        highway-env makes new spaces at every reset; unseeded, their samples (one is drawn for the
        reset's info) would differ between two runs with the same seed. highway-env's
        ``Kinematics`` observation is replaced by its pandas-free equivalent
        (``tscenv.replay.observation``), which gives the same arrays several times faster.
        """
        super().define_spaces()
        if type(self.observation_type) is KinematicObservation:
            self.observation_type = FastKinematicObservation(self, **self.config["observation"])
        self.action_space.seed(int(self.np_random.integers(2**31)))

    def _action_config(self, reverse: bool) -> dict[str, Any]:
        if not reverse:
            return {"type": "DiscreteMetaAction"}
        return continuous_action(self.scenarios[0].actors["ego"].params)

    def default_library(self, name: str, size: int | None, seed: int) -> Library:
        """Return the default library of bundled scenario ``name`` (``tscenv.envs`` has them).

        Raises:
            SpecError: Always, here: pass ``library``, or use ``tscenv.envs.TSCEnv``.
        """
        raise SpecError(
            f"{type(self).__name__} replays a given library: pass library=PATH, or make the "
            "environment with gym.make after `import tscenv.envs` for the default libraries",
            key="library",
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset to a scenario: ``options["scenario_index"]``, else one drawn by the seed.

        A configuration changed since the last reset (:meth:`configure`, or ``options["config"]``
        as highway-env takes it) takes effect here, the scenario and library keys included.
        """
        self._options = dict(options or {})
        if options and "config" in options:
            self.configure(options["config"])
        if {k: self.config[k] for k in LIBRARY_KEYS} != self._library_config:
            self.config.update(self._load(self.config))
        obs, info = super().reset(
            seed=seed, options={k: v for k, v in self._options.items() if k != "config"} or None
        )
        return obs, info

    def _reset(self) -> None:
        index = self._options.get("scenario_index")
        if index is None:
            index = int(self.np_random.integers(len(self.scenarios)))
        if not 0 <= int(index) < len(self.scenarios):
            raise IndexError(f"scenario_index {index} outside [0, {len(self.scenarios)})")
        self.scenario = self.scenarios[int(index)]
        self._index = int(index)
        self.tracker = SceneTracker(
            judged_spec(self.spec_, str(self.config["traffic"])),
            tol=float(self.config["monitor_tolerance"]),
            speed_tol=float(self.config["monitor_speed_tolerance"]),
        )
        self._reached = -1
        self._violated = self._offroad = False
        self._min_gap = self._min_ttc = math.inf
        self._last_rewards = {}
        self._top_speed = self._top_planned_speed()
        self._speed_range_ = self._speed_range()
        self._create_road()
        self._create_vehicles()
        self._observe_state()
        self._reached = self.tracker.reached

    @property
    def road_spec(self) -> RoadSpec:
        """The RoadSpec of the current scenario (parsed once per scenario, not per step)."""
        cached = self._road_cache
        if cached is None or cached[0] is not self.scenario:
            cached = (self.scenario, road_spec_from_dict(self.scenario.road))
            self._road_cache = cached
        return cached[1]

    def _create_road(self) -> None:
        self.road = build_road(
            self.road_spec, self.np_random, record_history=self.config["show_trajectories"]
        )

    def _dt(self) -> float:
        return 1.0 / float(self.config["simulation_frequency"])

    def _create_vehicles(self) -> None:
        sc = self.scenario
        traj = sc.actors["ego"]
        ego: Any
        if self.config["ego"] == "replay":
            ego = TrajectoryVehicle(self.road, traj, sc.slice_duration, dt=self._dt(), name="ego")
        elif self.config["ego"] == "agent":
            ego = self._make_ego()
        else:
            raise SpecError(f"ego must be 'agent' or 'replay', got {self.config['ego']!r}")
        ego.color = VehicleGraphics.EGO_COLOR
        self.road.vehicles.append(ego)
        self.controlled_vehicles = [ego]
        self._names = ["ego"]
        traffic = self.config["traffic"]
        if traffic not in ("replay", "reactive"):
            raise SpecError(f"traffic must be 'replay' or 'reactive', got {traffic!r}")
        for name, other in sc.actors.items():
            if name == "ego":
                continue
            v: TrajectoryVehicle
            if traffic == "reactive" and not other.static:
                v = ReactiveVehicle(self.road, other, sc.slice_duration, dt=self._dt(), name=name)
                v.ego = ego
            else:
                v = TrajectoryVehicle(self.road, other, sc.slice_duration, dt=self._dt(), name=name)
            v.color = VehicleGraphics.BLUE
            self.road.vehicles.append(v)
            self._names.append(name)

    def _make_ego(self) -> Any:
        sc = self.scenario
        traj = sc.actors["ego"]
        s0 = actor_state(traj, sc.slice_duration, 0.0)
        pose = {
            "x": float(s0.x),
            "y": float(s0.y),
            "heading": float(s0.heading),
            "speed": float(s0.signed_speed),
        }
        if not isinstance(self.action_type, DiscreteMetaAction):
            reverse = any(c.reverse for c in traj.slices)
            return EgoVehicle(self.road, traj.params, reverse=reverse, **pose)
        speeds = self.config["target_speeds"]
        if speeds is None:
            speeds = np.linspace(0.0, self._top_speed, 5)
        ego = EgoMDPVehicle(self.road, traj.params, target_speeds=speeds, **pose)
        road = self.road_spec
        if road.kind == "crossing":
            end = traj.slices[-1].points[-1]
            arm = arm_of(road, float(end[0]), float(end[1]))
            if arm is not None:
                ego.plan_route_to(f"o_{arm}")
        return ego

    def _simulate(self, action: Any = None) -> None:
        """Run the simulation steps of one policy step, then judge the run at each of them."""
        frames = int(self.config["simulation_frequency"] // self.config["policy_frequency"])
        states = []
        for frame in range(frames):
            if action is not None and not self.config["manual_control"] and frame == 0:
                self.action_type.act(action)
            self.road.act()
            self.road.step(self._dt())
            self.steps += 1
            states.append(self._state())
            if frame < frames - 1:
                self._automatic_rendering()
        self._observe_state(states)
        self.enable_auto_render = False

    @property
    def scenario_time(self) -> float:
        """Time since the start of the scenario [s]."""
        return float(self.steps * self._dt())

    def _state(self) -> list[ActorState]:
        """Every actor's (t, x, y, heading, signed speed) now (rear axle, scenario frame)."""
        t = self.scenario_time
        return [
            (t, float(b.x), float(b.y), float(b.heading), float(b.speed))
            for b in (v.body for v in self.road.vehicles)
        ]

    def _sampled(self, states: Sequence[Sequence[ActorState]]) -> dict[str, SampledActor]:
        """The actors' states at the simulation steps ``states`` (from :meth:`_state`)."""
        out = {}
        for i, (name, vehicle) in enumerate(zip(self._names, self.road.vehicles, strict=False)):
            t, x, y, heading, speed = (list(c) for c in zip(*(s[i] for s in states), strict=True))
            out[name] = SampledActor.of(
                vehicle.body.params,
                t=t,
                x=x,
                y=y,
                heading=heading,
                speed=np.abs(speed),
                signed_speed=speed,
            )
        return out

    def sampled_actors(self) -> dict[str, SampledActor]:
        """Return every actor's current state (rear axle, scenario frame) as one sample."""
        return self._sampled([self._state()])

    def _observe_state(self, states: Sequence[Sequence[ActorState]] | None = None) -> None:
        """Judge the run at the simulation steps ``states`` (None: now): scenes, road, gaps."""
        states = [self._state()] if states is None else states
        actors = self._sampled(states)
        self.tracker.update(actors)
        ego = actors["ego"]
        margin = float(np.min(road_margin(ego, self.road_spec)))
        self._offroad = self._offroad or margin < -float(self.config["offroad_tolerance"])
        corners = ego.corners()
        for i, name in enumerate(self._names[1:], start=1):
            gaps = separation(corners, actors[name].corners())
            self._min_gap = min(self._min_gap, float(np.min(gaps)))
            for state, gap in zip(states, gaps.tolist(), strict=True):
                self._closing(state[0], state[i], gap)

    def _closing(
        self,
        ego: ActorState,
        other: ActorState,
        gap: float,
    ) -> None:
        """Take the time to collision of one pair of actors at one simulation step."""
        rx, ry = other[1] - ego[1], other[2] - ego[2]
        vx = other[4] * math.cos(other[3]) - ego[4] * math.cos(ego[3])
        vy = other[4] * math.sin(other[3]) - ego[4] * math.sin(ego[3])
        closing = -(rx * vx + ry * vy) / max(math.sqrt(rx * rx + ry * ry), 1e-9)
        if closing > 1e-6:
            self._min_ttc = min(self._min_ttc, max(gap, 0.0) / closing)

    def render(self) -> Any:
        """Render as highway-env does; ``rgb_array`` frames are drawn even with SDL's dummy driver.

        highway-env skips drawing altogether when ``SDL_VIDEODRIVER=dummy``, which would make
        headless frames black; off-screen frames need no display, so drawing is re-enabled.
        """
        if self.viewer is None and (
            self.render_mode == "rgb_array" or self.config["camera"] == "all"
        ):
            from tscenv.replay.camera import viewer

            self.viewer = viewer(self)
        if self.viewer is not None and self.viewer.offscreen:
            self.viewer.enabled = True
        return super().render()

    @property
    def success(self) -> bool:
        """Whether the run so far realises the scenario, without a collision."""
        return self.tracker.completed and not self.vehicle.crashed

    def _top_planned_speed(self) -> float:
        """The ego trajectory's top speed, sampled 20 times per slice (at least 1 m/s)."""
        sc = self.scenario
        t = np.linspace(0.0, sc.duration, 20 * sc.n_slices + 1)
        top = float(np.max(actor_state(sc.actors["ego"], sc.slice_duration, t).speed))
        return max(top, 1.0)

    def _speed_range(self) -> tuple[float, float]:
        configured = self.config["reward_speed_range"]
        if configured is not None:
            low, high = (float(v) for v in configured)
            return low, high
        return 0.0, self._top_speed

    def _rewards(self, action: Any) -> dict[str, float]:
        n = len(self.spec_.scenes)
        low, high = self._speed_range_
        speed = (abs(float(self.vehicle.speed)) - low) / max(high - low, 1e-9)
        steps = max(math.ceil(self.scenario.duration * self.config["policy_frequency"] - 1e-9), 1)
        reached = self.tracker.reached
        progress = max(reached - self._reached, 0) / n
        self._reached = max(self._reached, reached)
        violated = self.tracker.violation is not None and not self._violated
        self._violated = self._violated or violated
        return {
            "progress": progress,
            "high_speed": float(np.clip(speed, 0.0, 1.0)) / steps,
            "success": float(self._is_truncated() and self.success),
            "violation": float(violated),
            "collision": float(self.vehicle.crashed),
            "offroad": float(self._offroad),
        }

    def _reward(self, action: Any) -> float:
        rewards = self._rewards(action)
        self._last_rewards = rewards
        reward = float(sum(self.config[f"{k}_reward"] * v for k, v in rewards.items()))
        if self.config["normalize_reward"]:
            weights = [float(self.config[f"{k}_reward"]) for k in rewards]
            low = sum(w for w in weights if w < 0)
            high = sum(w for w in weights if w > 0)
            reward = (reward - low) / (high - low)
        return reward

    def _is_terminated(self) -> bool:
        return bool(self.vehicle.crashed or self._offroad)

    def _is_truncated(self) -> bool:
        return self.scenario_time >= self.scenario.duration - 1e-9

    def _info(self, obs: Any, action: Any = None) -> dict[str, Any]:
        current = self.tracker.current
        tracking = {
            name: v.errors.as_dict()
            for name, v in zip(self._names, self.road.vehicles, strict=False)
            if isinstance(v, TrajectoryVehicle) and not v.static
        }
        return {
            "action": action,
            "scenario_id": self.scenario.id,
            "class_key": self.scenario.class_key,
            "scenario_index": self._index,
            "time": self.scenario_time,
            "scene": self.spec_.scenes[current].name if current >= 0 else None,
            "scenes_reached": self.tracker.reached + 1,
            "success": self.success,
            "violation": self.tracker.violation,
            "crashed": bool(self.vehicle.crashed),
            "offroad": self._offroad,
            "min_ttc": self._min_ttc,
            "min_gap": self._min_gap,
            "tracking": tracking,
            "lat_acc_breaches": int(getattr(self.vehicle, "lat_acc_breaches", 0)),
            "speed": float(self.vehicle.speed),
            "rewards": dict(self._last_rewards),
        }


__all__ = ["ReplayEnv"]
