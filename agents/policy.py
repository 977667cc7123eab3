"""The policy protocol every agent follows: stable-baselines3's ``predict``.

It lives in tscenv (:mod:`tscenv.evaluation.policy`), which plays agents without importing
this package; it is re-exported here for the agents' own code.
"""

from tscenv.evaluation.policy import Policy

__all__ = ["Policy"]
