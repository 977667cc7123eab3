"""tscenv: correct-by-construction driving scenarios, encoded for Z3, replayed in highway-env."""

from tscenv.errors import (
    FormatError,
    SolverTimeout,
    SpecError,
    TscenvError,
    UnsatisfiableError,
)

__version__ = "0.1.0"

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
            register(id=env_id, entry_point="tscenv.replay.env:TSCEnv", kwargs=kwargs)


register_envs()

__all__ = [
    "ENV_IDS",
    "FormatError",
    "SolverTimeout",
    "SpecError",
    "TscenvError",
    "UnsatisfiableError",
    "__version__",
    "register_envs",
]
