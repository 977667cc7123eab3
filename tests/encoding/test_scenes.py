"""The scene encoding: the attribute bounds and scene conditions it states for a model are what
the independent verifier recomputes from the model's control points (property P1, Example 2)."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
import z3

from tscenv.data import bundled_scenario
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.encoding.scenes import FIXED_SPEED
from tscenv.solve.scenario import concrete_from_model
from tscenv.solve.solver import make_solver
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.verify.bounds import BOUNDED, actor_bounds
from tscenv.verify.keys import key_margin
from tscenv.verify.split import SceneTruth, road_hull

SOLVER = SolverConfig(seed=0, timeout=120.0)


def test_bounds_and_truths_agree_with_the_encoding() -> None:
    spec = load_scenario(bundled_scenario("overtake"))
    enc = ScenarioEncoding(spec, 20)
    solver = make_solver(enc, SOLVER)
    solver.add(*enc.assertions())
    assert solver.check() == z3.sat
    model = solver.model()
    sc = concrete_from_model(enc, model)
    margin = key_margin(sc, spec)

    def value(e: Any) -> float:
        if isinstance(e, Fraction):
            return float(e)
        return float(model.eval(e, model_completion=True).as_fraction())

    bounds = {
        name: actor_bounds(sc.actors[name], sc.slice_duration, static=False) for name in sc.actors
    }
    for name, b in bounds.items():
        for attribute in BOUNDED:
            for i in range(0, 20, 3):
                lower, upper = enc.scenes.bounds(
                    name, FIXED_SPEED if attribute == "v" else attribute, i
                )
                np.testing.assert_allclose(
                    b.lower[attribute][i], [value(e) for e in lower], atol=1e-7
                )
                np.testing.assert_allclose(
                    b.upper[attribute][i], [value(e) for e in upper], atol=1e-7
                )
    truth = SceneTruth(bounds, spec.all_regions(), margin=margin, hull=road_hull(spec.road))
    decided = 0
    for scene in spec.scenes:
        ours = truth.formula(scene.formula)
        for i in range(20):
            cond = enc.scenes.cond(scene.formula, i, fixed=True)
            holds = z3.is_true(model.eval(cond.holds(enc.ctx), model_completion=True))
            violated = z3.is_true(
                model.eval(cond.violated(enc.ctx, enc.margin), model_completion=True)
            )
            if holds or violated:
                decided += 1
                assert bool(ours[i]) == holds, (scene.name, i)
    assert decided > 50
