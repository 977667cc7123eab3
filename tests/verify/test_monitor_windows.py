"""The monitor's checks on long windows give the verdicts and margins of slice-by-slice checks.

The monitor first judges whole runs (road, overlap) and runs of slices in one scene (formulas),
in fewer, longer numpy calls; the geometry works in chunks and corner-major arrays. Each of these
must give, bit for bit, what the plain per-slice and per-sample formulas give.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tscenv.verify.monitor as monitor_module
from tscenv.data import bundled_scenario
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.solve.scenario import solve_scenario
from tscenv.spec.loader import load_scenario
from tscenv.spec.road import RoadSpec
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.monitor import MonitorReport, monitor_scenario
from tscenv.verify.overlap import body_corners, separation
from tscenv.verify.semantics import DEFAULT_TOL
from tscenv.verify.states import EDGE_POINTS, SampledActor, box_depth, road_margin

PARAMS = VehicleParams()


def _solved(name: str) -> tuple[ScenarioSpec, ConcreteScenario]:
    spec = load_scenario(bundled_scenario(name))
    return spec, solve_scenario(spec).scenario


@pytest.fixture(scope="module")
def solved() -> dict[str, tuple[ScenarioSpec, ConcreteScenario]]:
    return {name: _solved(name) for name in ("overtake", "parking")}


def _by_slice(
    spec: ScenarioSpec, sc: ConcreteScenario, monkeypatch: pytest.MonkeyPatch, m: int
) -> MonitorReport:
    """The monitor's report with its long-window checks made to fail: slice by slice only."""
    failing = monitor_module._Check(
        "road", "forced", ("ego",), np.zeros(1, np.bool_), np.zeros(1), "forced"
    )
    with monkeypatch.context() as patch:
        patch.setattr(monitor_module, "_run_checks", lambda *args: [failing])
        return monitor_scenario(spec, sc, samples_per_slice=m)


def _mutations(sc: ConcreteScenario, rng: np.random.Generator) -> list[ConcreteScenario]:
    """``sc`` with one slice of one moving actor shaken: small, medium and large."""
    out = []
    moving = [name for name, traj in sc.actors.items() if not traj.static]
    for scale in (0.05, 0.5, 3.0):
        name = moving[int(rng.integers(len(moving)))]
        traj = sc.actors[name]
        k = int(rng.integers(len(traj.slices)))
        slices = list(traj.slices)
        slices[k] = dataclasses.replace(
            slices[k], points=slices[k].points + rng.normal(0.0, scale, slices[k].points.shape)
        )
        actor = dataclasses.replace(traj, slices=tuple(slices))
        out.append(dataclasses.replace(sc, actors={**sc.actors, name: actor}))
    return out


@pytest.mark.parametrize("name", ["overtake", "parking"])
def test_long_windows_give_the_slice_by_slice_report(
    name: str,
    solved: dict[str, tuple[ScenarioSpec, ConcreteScenario]],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spec, sc = solved[name]
    rng = np.random.default_rng(3)
    cases = [sc, *_mutations(sc, rng), *_mutations(sc, rng)]
    verdicts = []
    for case in cases:
        for m in (100, 7):
            fast = monitor_scenario(spec, case, samples_per_slice=m)
            slow = _by_slice(spec, case, monkeypatch, m)
            assert fast == slow
            # The same margins, in the same order of kinds (a report prints them in it).
            assert list(fast.min_margin.items()) == list(slow.min_margin.items())
            verdicts.append(fast.ok)
    # Both a passing scenario and failing ones were compared.
    assert verdicts[0] and not all(verdicts)


def test_a_reversing_scene_is_judged_on_its_own_slices(
    solved: dict[str, tuple[ScenarioSpec, ConcreteScenario]],
) -> None:
    # Parking's reversing scene holds on a slice only if the car moves backwards in that
    # slice: judged on a window of several slices, a slice at a standstill would pass with its
    # neighbours. The long-window path must therefore judge it slice by slice.
    spec, sc = solved["parking"]
    names = {s.name: s for s in spec.scenes}
    reversing = [
        i
        for i, label in enumerate(sc.scene_of_slice)
        if any(
            isinstance(a, monitor_module.Reversing)
            for a in monitor_module.atoms_of(names[label].formula)
        )
    ]
    assert reversing
    windows = monitor_module._windows(
        spec, names[sc.scene_of_slice[reversing[0]]], reversing[0], reversing[-1] + 1
    )
    assert windows == [(i, i + 1) for i in range(reversing[0], reversing[-1] + 1)]
    plain = [
        s
        for s in spec.scenes
        if not any(
            isinstance(a, monitor_module.Reversing) for a in monitor_module.atoms_of(s.formula)
        )
    ]
    assert plain  # a scene without reversing is judged on one window of all its slices
    assert monitor_module._windows(spec, plain[0], 0, 3) == [(0, 3)]


def _separation_by_einsum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The separating-axis gap as first written: einsum projections, reductions on the last axis."""
    best = np.full(a.shape[:-2], -np.inf)
    for rect in (a, b):
        for edge in (0, 1):
            d = rect[..., edge + 1, :] - rect[..., edge, :]
            axis = d / np.linalg.norm(d, axis=-1, keepdims=True)
            pa = np.einsum("...kd,...d->...k", a, axis)
            pb = np.einsum("...kd,...d->...k", b, axis)
            best = np.maximum(best, np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1)))
    return best


@pytest.mark.parametrize("shape", [(1,), (100,), (1400,), (14, 100), (3, 5, 7)])
def test_separation_is_the_plain_formula_bit_for_bit(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(len(shape) * 1000 + shape[-1])
    corners = [
        body_corners(rng.uniform(-6.0, 6.0, (*shape, 2)), rng.uniform(-4.0, 4.0, shape), PARAMS)
        for _ in range(2)
    ]
    gap = separation(*corners)
    assert gap.shape == shape
    assert np.array_equal(gap, _separation_by_einsum(*corners))
    if gap.size > 10:  # near and far pairs both occur: overlapping and apart
        assert (gap < 0).any() and (gap > 0).any()


def _road_margin_by_sample(actor: SampledActor, road: RoadSpec) -> np.ndarray:
    """The road margin as the design states it, one sample at a time."""
    out = []
    boxes = [*road.drivable_boxes(), *(f.box for f in road.fillets())]
    for corners in actor.corners():
        edges = np.roll(corners, -1, axis=0) - corners
        f = np.arange(EDGE_POINTS) / EDGE_POINTS
        points = (corners[:, None, :] + f[:, None] * edges[:, None, :]).reshape(-1, 2)
        margin = np.max([box_depth(points, box) for box in boxes], axis=0).min()
        for fillet in road.fillets():
            centre = np.array([fillet.cx, fillet.cy])
            u = np.clip(((centre - corners) * edges).sum(-1) / (edges * edges).sum(-1), 0.0, 1.0)
            closest = corners + u[:, None] * edges
            margin = min(margin, np.linalg.norm(closest - centre, axis=-1).min() - fillet.radius)
        out.append(margin)
    return np.array(out)


@pytest.mark.parametrize("n", [1, 199, 200, 201, 1000])
def test_road_margin_does_not_depend_on_how_samples_are_chunked(n: int) -> None:
    road = RoadSpec(kind="crossing", lanes=1, lane_width=3.5, corner_radius=8.0)
    rng = np.random.default_rng(n)
    actor = SampledActor.of(
        PARAMS,
        t=np.arange(n) * 0.1,
        x=rng.uniform(-25.0, 25.0, n),
        y=rng.uniform(-25.0, 25.0, n),
        heading=rng.uniform(-math.pi, math.pi, n),
        speed=np.ones(n),
    )
    margin = road_margin(actor, road)
    assert margin.shape == (n,)
    expected = _road_margin_by_sample(actor, road)
    np.testing.assert_allclose(margin, expected, rtol=0, atol=1e-12)
    # Bit for bit the same whether taken whole or sample by sample.
    one_by_one = np.concatenate([road_margin(actor.window(i, i + 1), road) for i in range(n)])
    assert np.array_equal(margin, one_by_one)
    if n > 10:  # bodies on the road and off it both occur
        assert (margin >= -DEFAULT_TOL).any() and (margin < -1.0).any()
