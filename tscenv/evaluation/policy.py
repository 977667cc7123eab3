"""What tscenv needs of an agent, and where it finds the agents its commands play.

Every agent follows stable-baselines3's ``predict(observation, state, episode_start,
deterministic) -> (action, state)`` (:class:`Policy`, as
``stable_baselines3.common.type_aliases.PolicyPredictor``), so a scripted baseline and a trained
model are evaluated by the same code.

tscenv does not import any agent package: ``tscenv evaluate``, ``sweep --agent`` and
``falsify`` resolve agent names through an :class:`AgentRegistry`, the module that the
``tscenv.agents`` entry point names (``default``; this project's ``agents.registry``, declared
in ``pyproject.toml``). Another package can provide its own registry under another entry-point
name, chosen with ``$TSCENV_AGENTS``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from functools import cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, cast, runtime_checkable

from tscenv.errors import TscenvError

if TYPE_CHECKING:
    from tscenv.spec.scenario import ScenarioSpec

ENTRY_POINT_GROUP = "tscenv.agents"
""" Entry-point group of agent registries """

REGISTRY_ENV = "TSCENV_AGENTS"
""" Environment variable naming the registry's entry point (default: ``default``) """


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


class AgentRegistry(Protocol):
    """Agents by name or model file: what the commands that play an agent call."""

    BASELINES: tuple[str, ...]
    """ Names of the scripted agents (made afresh per episode with its seed) """

    UntrustedModelWarning: type[Warning]
    """ The warning issued whenever a model file is unpickled """

    def make_agent(self, name_or_path: str | Path, env: Any, seed: int = 0) -> Policy:
        """Return the agent ``name_or_path`` for ``env``."""
        ...

    def env_overrides(self, name_or_path: str | Path, spec: ScenarioSpec) -> dict[str, Any]:
        """Return the env keywords the agent needs (e.g. its action space); check the name."""
        ...

    def is_model(self, name_or_path: str | Path) -> bool:
        """Whether ``name_or_path`` is a model file rather than a baseline name."""
        ...

    def model_warning(self, path: str | Path) -> str:
        """The warning to print before a model file is unpickled."""
        ...

    def require_rl(self) -> None:
        """Raise a clear error when the packages that load models are missing."""
        ...

    def check_model_spaces(self, model: str | Path, env: Any) -> None:
        """Raise a clear error when the model's spaces are not ``env``'s."""
        ...


@cache
def agent_registry(name: str | None = None) -> AgentRegistry:
    """Return the agent registry of entry point ``name`` (``$TSCENV_AGENTS``, else ``default``).

    Raises:
        TscenvError: No installed package provides that registry.
    """
    wanted = name or os.environ.get(REGISTRY_ENV) or "default"
    found: Mapping[str, Any] = {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
    if wanted not in found:
        have = ", ".join(sorted(found)) or "none"
        raise TscenvError(
            f"no agent registry {wanted!r} is installed (entry points {ENTRY_POINT_GROUP!r}: "
            f"{have}); reinstall tscenv from its checkout (pip install -e .), which provides "
            "'default'"
        )
    return cast(AgentRegistry, found[wanted].load())


__all__ = ["ENTRY_POINT_GROUP", "REGISTRY_ENV", "AgentRegistry", "Policy", "agent_registry"]
