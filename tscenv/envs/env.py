"""The registered TSC environment: replay in highway-env with the default libraries."""

from __future__ import annotations

from tscenv.envs.library import default_library
from tscenv.replay.env import ReplayEnv
from tscenv.scenario.library import Library


class TSCEnv(ReplayEnv):
    """Replay of concrete traffic-sequence-chart scenarios, with the agent driving the ego.

    ## Description

    Each episode replays one concrete scenario (solver output, ``tscenv.concrete/1``) on a
    highway-env road built from its RoadSpec (``tscenv.replay.road``). Every actor but ``ego``
    is a :class:`~tscenv.replay.vehicle.TrajectoryVehicle` that follows its planned trajectory;
    parked obstacles stand still. The ego starts at the ego trajectory's state at t = 0 (pose and
    speed) with the scenario ego's body, and is driven by the agent (``ego="agent"``) or follows
    its own trajectory (``ego="replay"``, to watch a scenario and confirm it is drivable in
    highway-env). A scene tracker (``tscenv.verify.semantics.SceneTracker``) judges the actual
    states at every simulation step: which scenes of the abstract scenario the run has realised,
    in order.

    ## Action Space

    highway-env's action types. Default: ``DiscreteMetaAction`` (lane changes and target speeds
    from 0 to the ego's top planned speed in 5 steps), except for scenarios in which the ego may
    reverse (``TSCParking-v0``), which default to ``ContinuousAction`` (acceleration in
    [-5, 5] m/s^2 and steering in +-max_steering, both clipped to the ego's VehicleParams by the
    vehicle; negative speeds down to -v_max_reverse). In the crossing the ego's route is set to the
    arm where its trajectory ends, so lane following drives the turn.

    ## Observation Space

    highway-env's observation types; default ``Kinematics`` (5 vehicles, 5 features).

    ## Rewards

    Built as highway-env builds its rewards: a weighted sum of terms, each weight a config key,
    mapped to [0, 1] when ``normalize_reward`` is True (the default). The terms of a step:

    - ``progress_reward`` (1) times the share of the scenes newly realised at this step;
    - ``high_speed_reward`` (0.5) times the ego's speed mapped from ``reward_speed_range``
      (default: 0 to the ego's top planned speed) onto [0, 1], clipped, and divided by the number
      of policy steps of the scenario, so that it adds at most 0.5 over an episode;
    - ``success_reward`` (1) at the last step if the run realised the scenario;
    - ``violation_reward`` (-0.5) once, when the run stops realising it;
    - ``collision_reward`` (-1) on a crash and ``offroad_reward`` (-1) on leaving the road.

    Normalised, the sum is mapped linearly from [collision + offroad + violation, progress +
    high_speed + success] (the lowest and highest a step can give, -2.5 and 2.5 by default) onto
    [0, 1], as highway-env maps [collision, high_speed + right_lane]: a step that gives nothing is
    worth 0.5, so ending an episode early by a crash or off the road costs the rest of it.
    ``info["rewards"]`` holds the terms before weighting. Unnormalised, an episode's return lies
    in [-2.5, 2.5]. The shipped training configs (``configs/agents/``) train on the scene terms
    alone, unnormalised and without the speed term: PPO on the normalised reward learnt never to
    finish the overtaking (a crash costs the rest of the episode's survival value), and with the
    speed term it learnt to speed into the car ahead (docs/replay.md).

    ## Episode End

    Terminated on a collision or when the ego's body leaves the drivable area by more than
    ``offroad_tolerance``; truncated when the scenario's duration (n_slices * slice_duration) is
    over. ``info["success"]`` is True when every scene has been realised in order, the last
    one still holding, without a collision.

    ## Arguments

    Every key of :meth:`default_config` (the table in docs/replay.md) as a ``gym.make`` keyword,
    ``gym.make("TSCOvertake-v0", split="test", library_size=100)``, or in ``config={...}``; a
    misspelt key is refused with the closest one suggested. ``env.unwrapped.configure({...})`` or
    ``reset(options={"config": {...}})`` change keys as in highway-env; every change takes effect
    at the next reset, the scenario and library included. ``scenario`` is a bundled name or a YAML
    path; ``library`` a JSON Lines file of concrete scenarios of it (or a list of them), else the
    default library of a bundled scenario: the shipped one (``library_size`` None: all of it; see
    ``tscenv.envs.library``), or one enumerated on first use for another size or ``library_seed``.
    ``split`` ``"train"`` or ``"test"`` keeps the scenarios of disjoint behaviours
    (``tscenv.scenario.behaviour.split_library``: no test scenario moves as a training one does,
    and a library of two behaviours or more has both splits non-empty); None
    keeps all. ``reset(options={"scenario_index": k})`` selects scenario k of the (split) library,
    otherwise the reset's random generator picks one.

    ## Version History

    - v0: initial version.
    """

    def default_library(self, name: str, size: int | None, seed: int) -> Library:
        """Return the default library of bundled scenario ``name`` (``tscenv.envs.library``)."""
        return default_library(name, size, seed)


__all__ = ["TSCEnv"]
