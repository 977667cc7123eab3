"""The feature encoding: a model's class key, read off the projection's literals, is the one the
independent verifier recomputes from the trajectories, and every position has a defined value."""

from __future__ import annotations

import dataclasses

import pytest
import z3

from tscenv.data import bundled_scenario
from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.solve.scenario import concrete_from_model
from tscenv.solve.solver import make_solver
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import parse_feature
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.keys import check_key

SOLVER = SolverConfig(seed=0, timeout=120.0)

FEATURES = (
    "scenes",
    "headings(ego)",
    "reverse(ego)",
    "lanes(other)",
    "lane(ego)@end",
    "other.v@0 in 0:40:2",
    "other.rear@0 - ego.front@0 in 0:200:10",
)
""" Every kind of feature, over the overtaking """


@pytest.fixture(scope="module")
def solved() -> tuple[ScenarioSpec, FeatureEncoding, list[bool], z3.ModelRef, ScenarioEncoding]:
    spec = load_scenario(bundled_scenario("overtake"))
    names = tuple(a.name for a in spec.actors)
    features = tuple(
        parse_feature(t, names, slice_duration=spec.time.slice_duration) for t in FEATURES
    )
    spec = dataclasses.replace(spec, coverage=features)
    enc = ScenarioEncoding(spec, 20)
    proj = FeatureEncoding(enc, spec.features())
    solver = make_solver(enc, SOLVER)
    solver.add(*enc.assertions(), *proj.definitions)
    assert solver.check() == z3.sat
    model = solver.model()
    return spec, proj, proj.truth(model), model, enc


def test_the_key_of_a_model_is_the_one_the_verifier_recomputes(solved: tuple) -> None:
    spec, proj, truth, model, enc = solved
    key, record = proj.key(truth)
    sc = concrete_from_model(enc, model, class_key=key, features=record)
    report = check_key(spec, sc)
    assert report.ok, report.failures
    assert report.class_key == key
    assert dict(report.features) == record
    assert set(record) == set(FEATURES)


def test_scene_and_bin_positions_have_exactly_one_true_literal(solved: tuple) -> None:
    _, proj, truth, _, _ = solved
    checked = 0
    for ef, per in proj.values(truth):
        if ef.feature.kind in ("scenes", "bins", "headings", "reverse"):
            assert all(len(ks) == 1 for ks in per), (ef.feature.text, per)
            checked += len(per)
        else:  # a point on a lane border lies in both lanes: at least one
            assert all(len(ks) >= 1 for ks in per), (ef.feature.text, per)
    assert checked == 20 + 20 + 20 + 1 + 1
