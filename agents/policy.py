"""The policy protocol every agent follows: stable-baselines3's ``predict``.

A scripted baseline and a trained SB3 model are evaluated by the same code because both offer
``predict(observation, state, episode_start, deterministic) -> (action, state)``, as
``stable_baselines3.common.type_aliases.PolicyPredictor`` does.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Policy(Protocol):
    """Anything with stable-baselines3's ``predict`` method."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Return the action for ``observation`` and the next recurrent state (None if none)."""
        ...


__all__ = ["Policy"]
