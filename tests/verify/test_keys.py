from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from tscenv.data import bundled_scenario
from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.geometry.bezier import elevation_matrix
from tscenv.geometry.body import bbox_extremes, bbox_inner_extremes
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.scenario.io import write_library
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.scenario import concrete_from_model
from tscenv.solve.solver import make_solver
from tscenv.spec.classkey import class_key
from tscenv.spec.config import SolverConfig
from tscenv.spec.coverage import parse_feature
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify import verify_library
from tscenv.verify.bounds import aabb, body_box, elevate
from tscenv.verify.command import add_arguments, run
from tscenv.verify.features import bin_of
from tscenv.verify.keys import check_key, check_library
from tscenv.verify.labels import check_labels
from tscenv.verify.split import canonical_split

SOLVER = SolverConfig(seed=0, timeout=120.0)

Library = tuple[ScenarioSpec, list[ConcreteScenario]]


def enumerate_library(spec: ScenarioSpec, n: int) -> list[ConcreteScenario]:
    return list(Enumerator(spec, config=SOLVER, samples_per_slice=20).run(n))


PARKING_FEATURES = (
    "scenes",
    "headings(ego)",
    "reverse(ego)",
    "lanes(ego)",
    "lane(ego)@end",
    "ego.v@3 in 0:6:1",  # models pin speeds on bin edges (a standstill: 0)
    "ego.rear@end - other.front@0 in -20:20:1",  # a static actor's box
)
""" A projection of the parking manoeuvre that reads every kind of feature """


def parking_spec() -> ScenarioSpec:
    spec = load_scenario(bundled_scenario("parking"))
    names = tuple(a.name for a in spec.actors)
    features = tuple(parse_feature(t, names, slice_duration=3.0) for t in PARKING_FEATURES)
    return dataclasses.replace(spec, coverage=features)


@pytest.fixture(scope="module")
def overtake() -> Library:
    spec = load_scenario(bundled_scenario("overtake"))
    return spec, enumerate_library(spec, 15)


@pytest.fixture(scope="module")
def parking() -> Library:
    spec = parking_spec()
    return spec, enumerate_library(spec, 6)


def failures(spec: ScenarioSpec | None, sc: ConcreteScenario) -> list[tuple[str, str, int | None]]:
    return [(f.check, f.actor, f.slice) for f in check_key(spec, sc).failures]


def cli(*argv: str) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="tscenv verify")
    add_arguments(parser)
    out, err = io.StringIO(), io.StringIO()
    code = run(parser.parse_args(list(argv)), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def rekeyed(
    spec: ScenarioSpec, sc: ConcreteScenario, **changes: Any
) -> tuple[ConcreteScenario, dict[str, Any]]:
    """``sc`` with feature values changed and its class key rebuilt from them (a consistent lie)."""
    record = {**sc.features, **changes}
    key = class_key([(f.kind, f.text) for f in spec.features()], record)
    return dataclasses.replace(sc, features=record, class_key=key), record


# -- enumerated libraries pass ---------------------------------------------------------------


def assert_library_passes(spec: ScenarioSpec, scenarios: list[ConcreteScenario]) -> None:
    assert scenarios
    reports = check_library(spec, scenarios)
    for sc, report in zip(scenarios, reports, strict=True):
        assert report.ok, (sc.id, report.failures)
        assert report.class_key == sc.class_key
        assert report.scene_of_slice == sc.scene_of_slice
        assert dict(report.features) == dict(sc.features)
    assert all(r.ok for r in check_library(None, scenarios))


def test_enumerated_overtaking_passes(overtake: Library) -> None:
    spec, scenarios = overtake
    assert len(scenarios) == 15
    assert_library_passes(spec, scenarios)
    assert len({r.class_key for r in check_library(spec, scenarios)}) == 15


def test_enumerated_parking_passes(parking: Library) -> None:
    spec, scenarios = parking
    assert any(c.reverse for sc in scenarios for c in sc.actors["ego"].slices)
    assert_library_passes(spec, scenarios)


def test_enumerated_left_turn_passes() -> None:
    # The turn through the crossing chains four intervals, two curved ones that touch.
    spec = load_scenario(bundled_scenario("left_turn"))
    texts = ("scenes", "headings(ego)", "lane(ego)@6", "ego.v@0 in 0:14:2")
    names = tuple(a.name for a in spec.actors)
    features = tuple(parse_feature(t, names, slice_duration=3.0) for t in texts)
    spec = dataclasses.replace(spec, coverage=features)
    scenarios = enumerate_library(spec, 2)
    assert {1, 2} <= set(scenarios[0].features["headings(ego)"])
    assert_library_passes(spec, scenarios)


@pytest.mark.slow
def test_enumerated_left_turn_with_the_default_features_passes() -> None:
    spec = load_scenario(bundled_scenario("left_turn"))
    assert_library_passes(spec, enumerate_library(spec, 3))


def test_key_check_is_fast(overtake: Library) -> None:
    spec, scenarios = overtake
    start = time.perf_counter()
    for sc in scenarios:
        check_key(spec, sc)
    assert (time.perf_counter() - start) / len(scenarios) < 0.05  # about 2 ms here


def test_cli_recomputes_keys_of_a_library(overtake: Library, tmp_path: Path) -> None:
    _, scenarios = overtake
    path = tmp_path / "lib.jsonl"
    write_library(path, scenarios)
    code, out, err = cli(str(path), "--spec", str(bundled_scenario("overtake")), "--samples", "5")
    assert code == 0, out + err
    assert "class keys of 15 scenarios (labels, scene split, feature values" in out
    code, out, err = cli(str(path), "--samples", "5")
    assert code == 0, out + err
    assert "class keys of 15 scenarios (heading labels" in out


def test_cli_takes_the_features_a_library_was_made_with(parking: Library, tmp_path: Path) -> None:
    _, scenarios = parking
    path = tmp_path / "lib.jsonl"
    write_library(path, scenarios)
    spec = str(bundled_scenario("parking"))
    code, out, _ = cli(str(path), "--spec", spec, "--samples", "5")
    assert code == 1 and "headings(ego): recorded, but not a feature of the spec" in out
    chosen = [arg for text in PARKING_FEATURES for arg in ("--feature", text)]
    code, out, err = cli(str(path), "--spec", spec, "--samples", "5", *chosen)
    assert code == 0, out + err
    code, _, err = cli(str(path), "--feature", "scenes")
    assert code == 2 and "--feature needs --spec" in err
    code, _, err = cli(str(path), "--spec", spec, "--feature", "lanes(nobody)")
    assert code == 2 and "unknown actor 'nobody'" in err


# -- tampering is caught ---------------------------------------------------------------------


def test_straight_slice_relabelled_wider_is_caught(overtake: Library) -> None:
    spec, scenarios = overtake
    sc = scenarios[0]
    ego = sc.actors["ego"]
    i = next(k for k, c in enumerate(ego.slices) if c.heading_interval_deg == (0.0, 0.0))
    assert ego.intervals_deg[0] == (0.0, 0.0) and ego.intervals_deg[1][0] < 0
    slices = list(ego.slices)
    slices[i] = dataclasses.replace(slices[i], heading_interval_deg=ego.intervals_deg[1])
    bad = dataclasses.replace(
        sc, actors={**sc.actors, "ego": dataclasses.replace(ego, slices=tuple(slices))}
    )
    assert ("heading_label", "ego", i) in failures(None, bad)
    assert ("heading_label", "ego", i) in failures(spec, bad)
    assert failures(spec, sc) == []


def test_label_outside_the_set_is_caught(overtake: Library) -> None:
    _, scenarios = overtake
    ego = scenarios[0].actors["ego"]
    slices = list(ego.slices)
    slices[2] = dataclasses.replace(slices[2], heading_interval_deg=(-5.0, 5.0))
    found = check_labels("ego", dataclasses.replace(ego, slices=tuple(slices)), 1e-5)
    assert [(f.check, f.slice) for f in found] == [("heading_label", 2)]


def alternative_split(spec: ScenarioSpec, n_slices: int) -> tuple[ConcreteScenario, list[str]]:
    """A model's scenario, and another valid split of its very trajectory (found by z3)."""
    enc = ScenarioEncoding(spec, n_slices)
    proj = FeatureEncoding(enc, spec.features())
    solver = make_solver(enc, SOLVER)
    solver.add(*enc.assertions(), *proj.definitions)
    assert solver.check() == z3.sat
    model = solver.model()
    truth = [bool(z3.is_true(model.eval(lit, model_completion=True))) for lit in proj.literals]
    key, record = proj.key(truth)
    sc = concrete_from_model(enc, model, class_key=key, features=record)
    # The encoding without canonical labels, on the same control points, labels and flags: the
    # scenes hold (with the key's fixed bounds) on another split.
    free = ScenarioEncoding(spec, n_slices, canonical=False)
    other = make_solver(free, SOLVER)
    other.add(*free.assertions())
    for name, actor in free.actors.items():
        for sv, cv in zip(actor.slices, enc.actors[name].slices, strict=True):
            for a, b in zip(sv.x + sv.y, cv.x + cv.y, strict=True):
                v = model.eval(b, model_completion=True)
                exact = f"{v.numerator_as_long()}/{v.denominator_as_long()}"
                other.add(a == z3.RealVal(exact, free.ctx))
            for p, q in zip((*sv.heading, sv.reverse), (*cv.heading, cv.reverse), strict=True):
                other.add(
                    p == z3.BoolVal(z3.is_true(model.eval(q, model_completion=True)), free.ctx)
                )
    for i in range(n_slices):
        for j, scene in enumerate(spec.scenes):
            holds = free.scenes.cond(scene.formula, i, fixed=True).holds(free.ctx)
            other.add(z3.Implies(free.active[i][j], holds))
    names = [s.name for s in spec.scenes]
    other.add(
        z3.Or(
            [
                z3.Not(free.active[i][names.index(scene)])
                for i, scene in enumerate(sc.scene_of_slice)
            ]
        )
    )
    assert other.check() == z3.sat
    return sc, free.scene_of_slice(other.model())


def test_non_canonical_scene_split_is_caught(overtake: Library) -> None:
    spec, _ = overtake
    sc, split = alternative_split(spec, 20)
    assert failures(spec, sc) == []
    first = next(i for i, (a, b) in enumerate(zip(split, sc.scene_of_slice, strict=True)) if a != b)
    bad, _ = rekeyed(spec, sc, scenes=split)
    bad = dataclasses.replace(bad, scene_of_slice=tuple(split))
    found = failures(spec, bad)
    assert ("scene_split", "", first) in found
    assert ("class_key", "", None) in found  # the rebuilt key is not the recomputed one


def test_edited_bin_is_caught(overtake: Library) -> None:
    spec, scenarios = overtake
    sc = scenarios[0]
    text = next(f.text for f in spec.features() if f.kind == "bins")
    lo, hi = sc.features[text]
    assert lo is not None and hi is not None
    bad, _ = rekeyed(spec, sc, **{text: [hi, hi + (hi - lo)]})
    found = check_key(spec, bad).failures
    assert [f.check for f in found] == ["feature", "class_key"]
    assert text in found[0].message


def test_duplicate_motion_under_two_keys_is_caught(overtake: Library, tmp_path: Path) -> None:
    spec, scenarios = overtake
    sc = scenarios[3]
    twin, _ = rekeyed(spec, sc, scenes=list(sc.scene_of_slice))
    twin = dataclasses.replace(twin, id="overtake-9999999", class_key=sc.class_key + ";again")
    library = [*scenarios[:5], twin]
    without = check_library(None, library)
    assert all(r.ok for r in without[:5])
    assert [(f.check, f.other) for f in without[5].failures] == [("duplicate_motion", sc.id)]
    with_spec = check_library(spec, library)
    assert all(r.ok for r in with_spec[:5])
    checks = {(f.check, f.other) for f in with_spec[5].failures}
    assert checks == {("class_key", ""), ("duplicate_key", sc.id), ("duplicate_motion", sc.id)}
    # ... and in the command's summary, JSON report and exit status, across two files.
    first, second = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    write_library(first, scenarios[:5])
    write_library(second, [twin])
    report = tmp_path / "report.json"
    code, out, _ = cli(str(first), str(second), "--samples", "5", "--json", str(report))
    assert code == 1
    assert f"overtake-9999999: duplicate_motion: the same motion as {sc.id}" in out
    assert "5 passed, 1 failed" in out
    data = json.loads(report.read_text())
    assert data["key_failures"] == 1 and data["reports"][5]["key_failures"][0]["other"] == sc.id
    code, out, _ = cli(
        str(first), str(second), "--samples", "5", "--spec", str(bundled_scenario("overtake"))
    )
    assert code == 1 and "duplicate_key" in out


def test_verify_library_takes_a_spec(overtake: Library) -> None:
    spec, scenarios = overtake
    report = verify_library(scenarios[:3], spec=spec)
    assert report.ok and all(r.key_check == "full" for r in report.reports)
    assert [r.class_key for r in report.reports] == [sc.class_key for sc in scenarios[:3]]
    bad = dataclasses.replace(scenarios[1], class_key="scenes=follow*20")
    report = verify_library([scenarios[0], bad], spec=spec)
    assert not report.ok and report.failed[0].key_failures[0].check == "class_key"
    assert "class_key" in report.summary()


def test_parking_reverse_flag_on_a_standstill_is_caught(parking: Library) -> None:
    spec, scenarios = parking
    sc = scenarios[0]
    ego = sc.actors["ego"]
    i = sc.scene_of_slice.index("halt")  # ego stands still
    slices = list(ego.slices)
    slices[i] = dataclasses.replace(slices[i], reverse=True)
    bad = dataclasses.replace(
        sc, actors={**sc.actors, "ego": dataclasses.replace(ego, slices=tuple(slices))}
    )
    assert ("direction", "ego", i) in failures(None, bad)
    assert ("feature", "", None) in failures(spec, bad)  # reverse(ego) differs from the record


# -- parts -----------------------------------------------------------------------------------


def test_canonical_split_is_the_earliest() -> None:
    t = np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1], [0, 1, 1], [0, 0, 1]], dtype=bool)
    assert canonical_split(t) == [0, 0, 1, 1, 2]
    t[1, 0] = False
    assert canonical_split(t) == [0, 1, 1, 1, 2]
    t[4, 2] = False
    assert canonical_split(t) is None
    assert canonical_split(np.array([[False, True]])) is None


def test_bins() -> None:
    edges, mu = [0.0, 2.0, 4.0], 1e-5
    assert bin_of(2.0, edges, mu) == ([2.0, 4.0], None)  # on an edge: the bin above
    assert bin_of(2.0 - mu, edges, mu) == ([0.0, 2.0], None)
    assert bin_of(2.0 - mu / 2, edges, mu)[1] == 2.0  # in the band below an edge
    assert bin_of(-mu, edges, mu) == ([None, 0.0], None)
    assert bin_of(4.0, edges, mu) == ([4.0, None], None)
    assert bin_of(1.0, edges, mu) == ([0.0, 2.0], None)


def straight(
    points: list[list[float]], interval: tuple[float, float], reverse: bool = False
) -> SliceCurve:
    return SliceCurve(points=np.array(points), reverse=reverse, heading_interval_deg=interval)


def test_labels_on_hand_made_slices() -> None:
    wide = (-10.0, 10.0)
    intervals = ((0.0, 0.0), wide)
    along = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]
    bent = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.5]]
    backwards = [[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0]]
    standing = [[3.0, 0.0], [3.0, 0.0], [3.0, 0.0]]

    def check(*slices: SliceCurve, sets: tuple[tuple[float, float], ...] = intervals) -> list[Any]:
        traj = ActorTrajectory(params=VehicleParams(), slices=slices, intervals_deg=sets)
        return [(f.check, f.slice) for f in check_labels("a", traj, 1e-5)]

    assert check(straight(along, (0.0, 0.0)), straight(bent, wide)) == []
    assert check(straight(along, wide)) == [("heading_label", 0)]
    assert check(straight(backwards, wide, reverse=True)) == [("heading_label", 0)]
    assert check(straight(backwards, (0.0, 0.0), reverse=True)) == []
    assert check(straight(standing, (0.0, 0.0), reverse=True)) == [("direction", 0)]
    assert check(straight(along, (0.0, 0.0)), sets=((0.0, 0.0), (0.0, 0.0))) == []
    assert check(straight(along, (0.0, 0.0)), sets=((5.0, 5.0), (0.0, 0.0))) == []
    # No interval set recorded: nothing to check.
    assert (
        check_labels(
            "a", ActorTrajectory(params=VehicleParams(), slices=(straight(along, wide),)), 1e-5
        )
        == []
    )


params = st.builds(
    VehicleParams,
    wheelbase=st.floats(0.5, 6.0),
    front_overhang=st.floats(0.0, 2.0),
    rear_overhang=st.floats(0.0, 2.0),
    width=st.floats(0.5, 3.0),
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    params=params,
    lo=st.floats(-2 * math.pi, 2 * math.pi),
    width=st.one_of(st.just(0.0), st.floats(0.0, 3.1)),
)
def test_body_box_over_an_interval(params: VehicleParams, lo: float, width: float) -> None:
    hi = lo + width
    box = body_box(params, lo, hi)
    theta = np.linspace(lo, hi, 4001)
    sampled = aabb(params, theta)
    reach = math.hypot(params.wheelbase + params.front_overhang, params.width / 2)
    slack = reach * (theta[1] - theta[0]) ** 2 + 1e-12  # the extremes are smooth in theta
    low, high = sampled.min(axis=0), sampled.max(axis=0)
    for k, (outer, sampled_outer) in enumerate(
        zip(box.outer, (low[0], high[1], low[2], high[3]), strict=True)
    ):
        sign = -1 if k % 2 == 0 else 1  # xmin, ymin: lower; xmax, ymax: higher
        assert sign * (outer - sampled_outer) >= -1e-12
    inner_sampled = (high[0], low[1], high[2], low[3])
    for k, (inner, sampled_inner) in enumerate(zip(box.inner, inner_sampled, strict=True)):
        sign = 1 if k % 2 == 0 else -1  # max xmin may not be beaten by a sample, and so on
        assert sign * (inner - sampled_inner) >= -1e-12
    # Where the extremes are smooth the samples come close; corners are at the candidates.
    assert np.allclose(box.outer, (low[0], high[1], low[2], high[3]), atol=reach * 1e-3 + slack)
    assert np.allclose(box.inner, inner_sampled, atol=reach * 1e-3 + slack)
    # ... and agree with the geometry stage's own computation.
    outer, inner = bbox_extremes(params, lo, hi), bbox_inner_extremes(params, lo, hi)
    np.testing.assert_allclose(
        box.outer, (outer.xmin, outer.xmax, outer.ymin, outer.ymax), atol=1e-12
    )
    np.testing.assert_allclose(
        box.inner, (inner.xmin, inner.xmax, inner.ymin, inner.ymax), atol=1e-12
    )


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    coefficients=st.lists(st.floats(-100.0, 100.0), min_size=1, max_size=6),
    s=st.floats(0.0, 1.0),
)
def test_elevation_keeps_the_polynomial(coefficients: list[float], s: float) -> None:
    v = np.array(coefficients)
    w = elevate(v[None, :])[0]
    matrix = np.array(elevation_matrix(len(v) - 1), dtype=float)
    np.testing.assert_allclose(w, matrix @ v, atol=1e-12)

    def bernstein(c: np.ndarray) -> float:
        n = len(c) - 1
        return float(sum(c[k] * math.comb(n, k) * (1 - s) ** (n - k) * s**k for k in range(n + 1)))

    assert bernstein(w) == pytest.approx(bernstein(v), abs=1e-9)
