"""Stage 8: the gymnasium environments, above both the solver and the replay.

``import tscenv.envs`` registers the ids below with gymnasium (or name the module in the id:
``gym.make("tscenv.envs:TSCOvertake-v0")``). This layer owns the default libraries
(``tscenv.envs.library``, shipped with the package and made by ``python -m tscenv.envs.build``)
and :class:`TSCEnv`, the replay environment (``tscenv.replay``) that uses them; the lower stages
import neither gymnasium nor highway-env.
"""

from __future__ import annotations

ENV_IDS = {
    "TSCOvertake-v0": "overtake",
    "TSCLeftTurn-v0": "left_turn",
    "TSCRightTurn-v0": "right_turn",
    "TSCParking-v0": "parking",
    "TSC-v0": None,
}
""" Registered gymnasium ids and the bundled scenario each replays (TSC-v0: any, by keyword) """


def register_envs() -> None:
    """Register the TSC environments with gymnasium (idempotent; highway-env is not imported)."""
    from gymnasium.envs.registration import register, registry

    for env_id, name in ENV_IDS.items():
        if env_id not in registry:
            kwargs = {} if name is None else {"scenario": name}
            register(id=env_id, entry_point="tscenv.envs.env:TSCEnv", kwargs=kwargs)


register_envs()

__all__ = ["ENV_IDS", "register_envs"]
