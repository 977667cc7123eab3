"""Driving agents evaluated on tscenv environments: baselines and trained policies.

``make_agent(name_or_path, env, seed)`` returns ``random``, ``idle``, ``idm``, ``overtaker``,
``oracle`` or a saved stable-baselines3 model; all follow SB3's ``predict`` protocol
(:class:`Policy`).
"""

from agents.baselines import AgentError, IdleAgent, IDMAgent, RandomAgent
from agents.policy import Policy
from agents.registry import BASELINES, env_overrides, load_model, make_agent

__all__ = [
    "BASELINES",
    "AgentError",
    "IDMAgent",
    "IdleAgent",
    "Policy",
    "RandomAgent",
    "env_overrides",
    "load_model",
    "make_agent",
]
