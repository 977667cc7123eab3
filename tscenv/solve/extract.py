"""Turn a z3 model into a ConcreteScenario of floats: the point where z3 stops."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

import numpy as np
import z3

from tscenv.encoding.dynamics import ActorEncoding
from tscenv.encoding.problem import Encoding
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.config import EncodingConfig


def model_value(model: z3.ModelRef, term: z3.ExprRef) -> Fraction:
    """Return the exact rational value of an arithmetic term (unconstrained terms give 0)."""
    value = model.eval(term, model_completion=True)
    if not z3.is_rational_value(value):
        raise TypeError(f"{term} has no rational value in the model: {value}")
    return Fraction(value.numerator_as_long(), value.denominator_as_long())


def model_float(model: z3.ModelRef, term: z3.ExprRef) -> float:
    """Return the value of an arithmetic term as the nearest float.

    Python's int / int division rounds correctly, subnormals and huge numerators included;
    z3's own ``Z3_get_numeral_double`` does not (it overflows to inf for large numerators and
    denominators, which hypothesis found).
    """
    value = model.eval(term, model_completion=True)
    if not z3.is_rational_value(value):
        raise TypeError(f"{term} has no rational value in the model: {value}")
    return float(value.numerator_as_long() / value.denominator_as_long())


def model_bool(model: z3.ModelRef, term: z3.BoolRef) -> bool:
    """Return the truth value of a Boolean term (unconstrained terms give False)."""
    return bool(z3.is_true(model.eval(term, model_completion=True)))


def actor_trajectory(actor: ActorEncoding, model: z3.ModelRef) -> ActorTrajectory:
    """Read one actor's control points, reverse flags and heading intervals from ``model``."""
    slices = []
    for sv in actor.slices:
        points = np.array(
            [
                [model_float(model, x), model_float(model, y)]
                for x, y in zip(sv.x, sv.y, strict=True)
            ]
        )
        chosen = [j for j, h in enumerate(sv.heading) if model_bool(model, h)]
        slices.append(
            SliceCurve(
                points=points,
                reverse=model_bool(model, sv.reverse),
                heading_interval_deg=actor.constants[chosen[0]].degrees,
            )
        )
    return ActorTrajectory(params=actor.params, slices=tuple(slices))


def to_concrete(
    encoding: Encoding,
    model: z3.ModelRef,
    *,
    abstract: str,
    seed: int = 0,
    index: int = 0,
    scene_of_slice: Sequence[str] = (),
    class_key: str = "",
    features: Mapping[str, Any] | None = None,
    road: Mapping[str, Any] | None = None,
) -> ConcreteScenario:
    """Build the ConcreteScenario of ``model``; floats are the nearest doubles to z3's rationals."""
    return ConcreteScenario(
        id=f"{abstract}-{index:07d}",
        abstract=abstract,
        seed=seed,
        index=index,
        degree=encoding.config.degree,
        slice_duration=float(encoding.slice_duration),
        n_slices=encoding.n_slices,
        scene_of_slice=tuple(scene_of_slice),
        class_key=class_key,
        features=dict(features or {}),
        actors={name: actor_trajectory(actor, model) for name, actor in encoding.actors.items()},
        road=dict(road or {}),
        extra=smoothness_record(encoding.config),
    )


def smoothness_record(config: EncodingConfig) -> dict[str, Any]:
    """The ``continuity`` and ``steering_rate_max_deg`` fields a concrete scenario records.

    The verifier checks C2 and the steering rate of scenarios that claim them.
    """
    out: dict[str, Any] = {}
    if config.continuity == "C2":
        out["continuity"] = "C2"
    if config.steering_rate_max is not None:
        out["steering_rate_max_deg"] = math.degrees(config.steering_rate_max)
    return out
