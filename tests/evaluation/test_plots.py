"""Figures: a scenario plot says when each body is drawn and what the shading means."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from tscenv.evaluation import plots
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams


def _scenario() -> ConcreteScenario:
    """A moving ego (20 m per 2 s slice) and a car parked beside it, on a 2-lane road."""
    moving = tuple(
        SliceCurve(points=np.array([[20.0 + 20.0 * i + 10.0 * k, -1.5] for k in range(3)]))
        for i in range(2)
    )
    parked = tuple(SliceCurve(points=np.array([[60.0, 1.5]] * 3)) for _ in range(2))
    return ConcreteScenario(
        id="two-0000000",
        abstract="two",
        degree=2,
        slice_duration=2.0,
        n_slices=2,
        actors={
            "ego": ActorTrajectory(params=VehicleParams(), slices=moving),
            "other": ActorTrajectory(params=VehicleParams(), slices=parked),
        },
        road={"type": "straight", "lanes": 2, "lane_width": 3.0, "length": 200.0},
    )


@pytest.fixture
def figure(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    """The figures plot_scenario draws, kept open for the test."""
    kept: list[Any] = []
    close = plt.close
    monkeypatch.setattr(plots.plt, "close", kept.append)
    yield kept
    for fig in kept:
        close(fig)


def test_bodies_carry_their_times_and_a_body_at_rest_one_label(
    figure: list[Any], tmp_path: Path
) -> None:
    out = plots.plot_scenario(_scenario(), tmp_path / "x.png", snapshots=3)
    assert out.is_file()
    (fig,) = figure
    ax_map, ax_speed = fig.axes
    labels = [t.get_text() for t in ax_map.texts if t.get_text().endswith(" s")]
    assert sorted(labels) == ["0 s", "0-4 s", "2 s", "4 s"]  # ego at 0, 2, 4 s; other parked
    legend = [t.get_text() for t in ax_map.get_legend().get_texts()]
    assert legend == [
        "ego",
        "other",
        "slice envelope (body provably inside)",
        "body at the time marked",
    ]
    dotted = [line for line in ax_speed.lines if line.get_linestyle() == ":"]
    assert sorted(float(line.get_xdata()[0]) for line in dotted) == [0.0, 2.0, 4.0]


@pytest.mark.parametrize(
    ("equal", "length", "stretched"),
    [(True, 20.0, False), (False, 20.0, True), (None, 20.0, False), (None, 200.0, True)],
)
def test_the_map_aspect_is_equal_unless_stretched(
    figure: list[Any], tmp_path: Path, equal: bool | None, length: float, stretched: bool
) -> None:
    # By default a map longer than ELONGATED times its height stretches y (the ego's slices
    # of `length` m against 15 m across)
    sc = _scenario()
    ego = sc.actors["ego"]
    slices = tuple(
        SliceCurve(points=np.array([[20.0 + length * (i + k / 2), -1.5] for k in range(3)]))
        for i in range(2)
    )
    sc.actors["ego"] = ActorTrajectory(params=ego.params, slices=slices)
    plots.plot_scenario(sc, tmp_path / "x.png", equal_aspect=equal)
    ax_map = figure[0].axes[0]
    assert (ax_map.get_aspect() == 1.0) is not stretched
    assert any(t.get_text() == "y axis stretched" for t in ax_map.texts) is stretched


def _turn(index: int, headings: tuple[tuple[float, float], ...], scenes: tuple[str, ...]) -> Any:
    """A two-slice scenario of one actor with the given heading labels, scenes and features."""
    base = _scenario()
    ego = base.actors["ego"]
    slices = tuple(
        SliceCurve(points=curve.points, heading_interval_deg=h)
        for curve, h in zip(ego.slices, headings, strict=True)
    )
    return ConcreteScenario(
        id=f"turn-{index:07d}",
        abstract="turn",
        degree=2,
        slice_duration=2.0,
        n_slices=2,
        actors={"ego": ActorTrajectory(params=ego.params, slices=slices)},
        scene_of_slice=scenes,
        class_key=str(index),
        features={
            "headings(ego)": [0, 1],  # indices: the labels come from the slices
            "scenes": list(scenes),
            "ego.v@0 in 0:10:2": [2.0 * (3 * index), 2.0 * (3 * index) + 2.0],
            "lanes(ego)": [["0"], ["0", "1"], ["1"]] if index else [["0"], ["0"], ["0"]],
        },
        road=base.road,
    )


def test_feature_histograms_read_as_a_person_reads_them(tmp_path: Path) -> None:
    from tscenv.evaluation.stats import library_stats, plot_stats

    narrow = ((-7.04e-06, 45.0), (45.0, 90.0))  # the exact rotation widens by 1e-5 deg
    library = [
        _turn(0, narrow, ("wait", "wait")),
        _turn(1, narrow, ("wait", "turn")),
    ]
    stats = library_stats(library)
    features = {f.name: f for f in stats.features}
    assert [k for k, _ in features["headings(ego)"].items()] == ["[0, 45] deg", "[45, 90] deg"]
    # scenes in the order the scenarios run through them, not alphabetical
    assert [k for k, _ in features["scenes"].items()] == ["wait", "turn"]
    # the speed bins between the lowest and the highest, empty ones included, with the unit
    speeds = features["ego.v@0 in 0:10:2"]
    assert speeds.items() == [("[0, 2)", 1), ("[2, 4)", 0), ("[4, 6)", 0), ("[6, 8)", 1)]
    assert speeds.axis_label() == "ego.v@0 [m/s]"
    assert sorted(features["lanes(ego)"].counts) == ["0", "0 > 0/1 > 1"]
    assert "[0, 45] deg" in stats.summary()
    assert plot_stats(stats, tmp_path / "f.png").is_file()


def test_a_one_axis_sweep_is_a_strip_of_bordered_cells_with_units(
    figure: list[Any], tmp_path: Path
) -> None:
    from tscenv.data import bundled_scenario
    from tscenv.evaluation.sweep_plot import axis_label, plot_sweep
    from tscenv.solve.sweep import CellResult, parse_axis
    from tscenv.spec.loader import load_scenario

    spec = load_scenario(bundled_scenario("overtake"))
    speed = parse_axis("other.v@0=4:10:2", spec)
    assert axis_label(speed) == "other.v@0 [m/s]"
    assert axis_label(parse_axis("gap@0=0:60:10", spec)) == "gap@0 [m]"
    results = [
        CellResult(index=(k,), bounds=(b,), verdict="UNSAT" if k == 0 else "SAT", seconds=0.1)
        for k, b in enumerate(speed.bins())
    ]
    plot_sweep(results, [speed], "overtake", tmp_path / "map.png")
    (fig,) = figure
    ax = fig.axes[0]
    width, height = fig.get_size_inches()
    assert height < width / 3  # a strip, not a square of one row
    assert ax.get_xlabel() == "other.v@0 [m/s]"
    borders = sorted(float(line.get_xdata()[0]) for line in ax.lines)
    assert borders == [4.0, 6.0, 8.0, 10.0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["SAT (verified witness)", "UNSAT (proved)"]  # no UNKNOWN: none occurs


def test_empty_bins_are_filled_between_finite_ones_beside_open_outer_bins() -> None:
    from collections import Counter

    from tscenv.evaluation.stats import FeatureStats

    f = FeatureStats("gap@0 in 0:20:5", Counter({"[-inf, 0)": 2, "[0, 5)": 1, "[15, 20)": 3}))
    assert [k for k, _ in f.items()] == ["[-inf, 0)", "[0, 5)", "[5, 10)", "[10, 15)", "[15, 20)"]
