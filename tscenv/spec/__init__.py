"""Stage 1: user-written specifications, parsed and validated into frozen dataclasses (no z3)."""

from tscenv.spec.config import AccBound, EncodingConfig, SolverConfig
from tscenv.spec.vehicle import GRAVITY, KMH, HeadingInterval, VehicleParams

__all__ = [
    "GRAVITY",
    "KMH",
    "AccBound",
    "EncodingConfig",
    "HeadingInterval",
    "SolverConfig",
    "VehicleParams",
]
