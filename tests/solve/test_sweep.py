"""Coverage sweeps: known feasible and infeasible cells, on the process and the Ray backends."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.errors import SpecError
from tscenv.evaluation.sweep_plot import plot_sweep
from tscenv.scenario.io import read_scenario
from tscenv.solve.sweep import parse_axis, run_sweep
from tscenv.solve.sweep_files import write_sweep
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import parse_scenario
from tscenv.verify import verify_scenario

SMALL = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 1000.0}
time: {slice_duration: 2.0, slices: 3}
actors:
  ego:
    heading_intervals_deg: [[0, 0]]
    initial: {x: 10, y: -1.5, heading_deg: 0}
always:
  - speed(ego, 5, 25)
scenes:
  - {name: drive, all: ["in_lane(ego, right)"]}
"""
# ego.v@0 in [0, 10) and [10, 20) and [20, 30) are feasible (5..25 m/s), [30, 40) is not.
EXPECTED = ["SAT", "SAT", "SAT", "UNSAT"]


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def spec() -> object:
    return parse_scenario(SMALL, name="small")


def test_process_backend_decides_known_cells(spec: object, tmp_path: Path) -> None:
    axes = [parse_axis("ego.v@0=0:40:10", spec)]  # type: ignore[arg-type]
    results = run_sweep(spec, axes, config=SolverConfig(timeout=30), workers=2)  # type: ignore[arg-type]
    assert [r.verdict for r in results] == EXPECTED
    unsat = results[-1]
    assert set(unsat.core) == {"always: speed(ego, 5, 25)", "cell", "dynamics:ego"}
    summary = write_sweep(results, axes, spec, tmp_path, plot=plot_sweep)  # type: ignore[arg-type]
    assert (summary["SAT"], summary["UNSAT"], summary["UNKNOWN"]) == (3, 1, 0)
    rows = _rows(tmp_path / "cells.csv")
    assert [row["verdict"] for row in rows] == EXPECTED
    assert (tmp_path / "heatmap.png").stat().st_size > 1000
    for row in rows[:3]:
        witness = read_scenario(tmp_path / row["witness"])
        assert verify_scenario(witness).ok
        p = witness.actors["ego"].slices[0].points
        v0 = 2 * float(((p[1] - p[0]) ** 2).sum() ** 0.5) / witness.slice_duration
        assert float(row["ego.v@0 lo"]) - 1e-6 <= v0 < float(row["ego.v@0 hi"]) + 1e-6
    assert json.loads((tmp_path / "summary.json").read_text())["cells"] == 4


def test_ray_backend_gives_the_same_verdicts(spec: object) -> None:
    pytest.importorskip("ray")
    axes = [parse_axis("ego.v@0=0:40:10", spec)]  # type: ignore[arg-type]
    results = run_sweep(spec, axes, config=SolverConfig(timeout=30), backend="ray", workers=2)  # type: ignore[arg-type]
    assert [r.verdict for r in results] == EXPECTED


def test_two_axes_and_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL, encoding="utf-8")
    out = tmp_path / "sweep"
    code = main(
        [
            *("sweep", str(path), "--grid", "ego.v@0=0:40:20", "--grid", "ego.x@6=0:400:200"),
            *("-o", str(out), "-q", "--workers", "1"),
        ]
    )
    assert code == 0
    rows = _rows(out / "cells.csv")
    assert len(rows) == 4
    # x at 6 s is at least 10 + 5 * 6 = 40 m and at most 10 + 25 * 6 = 160 m: never in [200, 400).
    verdicts = {(row["ego.v@0 lo"], row["ego.x@6 lo"]): row["verdict"] for row in rows}
    assert verdicts[("0.0", "200.0")] == verdicts[("20.0", "200.0")] == "UNSAT"
    assert verdicts[("0.0", "0.0")] == verdicts[("20.0", "0.0")] == "SAT"
    assert "2 SAT" in capsys.readouterr().out
    # Another grid into the same folder: only its own witnesses are left there.
    grid = ("--grid", "ego.v@0=0:40:10")
    assert main(["sweep", str(path), *grid, "-o", str(out), "-q", "--workers", "1"]) == 0
    named = {Path(row["witness"]).name for row in _rows(out / "cells.csv") if row["witness"]}
    assert named == {"cell_0.json", "cell_1.json", "cell_2.json"}
    assert {p.name for p in (out / "witnesses").iterdir()} == named


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("ego.v@0", "EXPR=LO:HI:STEP"),
        ("nobody.v@0=0:10:1", "unknown actor"),
        ("eg.v@0=0:10:1", "did you mean 'ego'"),
        ("ego.v@0=10:0:1", "LO < HI"),
        ("ego.v=0:10:1", "needs a time"),
    ],
)
def test_bad_axes_are_clear_errors(spec: object, text: str, message: str) -> None:
    with pytest.raises(SpecError, match=message):
        parse_axis(text, spec)  # type: ignore[arg-type]


def test_witnesses_do_not_depend_on_the_workers(spec: object) -> None:
    axes = [parse_axis("ego.v@0=0:30:2", spec)]  # type: ignore[arg-type]
    config = SolverConfig(timeout=30)
    one = run_sweep(spec, axes, config=config, workers=1)  # type: ignore[arg-type]
    two = run_sweep(spec, axes, config=config, workers=2)  # type: ignore[arg-type]
    assert [r.verdict for r in one] == [r.verdict for r in two]
    assert [r.witness for r in one] == [r.witness for r in two]


def test_a_killed_sweep_resumes_from_its_journal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import tscenv.solve.sweep as sweep_module

    path = tmp_path / "small.yaml"
    path.write_text(SMALL, encoding="utf-8")
    grid = ("--grid", "ego.v@0=0:40:4")  # 10 cells: chunks of 8 and 2
    once, twice = tmp_path / "once", tmp_path / "twice"
    assert main(["sweep", str(path), *grid, "-o", str(once), "-q", "--workers", "1"]) == 0
    decide = sweep_module.decide_cell
    calls = []
    dies_at = [10]

    def dies_on_the_tenth(*args: object, **kwargs: object) -> object:
        calls.append(1)
        if len(calls) in dies_at:
            raise KeyboardInterrupt  # as a Ctrl-C or a kill would stop it, mid-chunk
        return decide(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(sweep_module, "decide_cell", dies_on_the_tenth)
    assert main(["sweep", str(path), *grid, "-o", str(twice), "-q", "--workers", "1"]) == 130
    journal = twice / "cells.journal.jsonl"
    # The header and the first chunk: results arrive a chunk at a time, the cut one never.
    assert len(journal.read_text().splitlines()) == 1 + 8
    assert not (twice / "cells.csv").exists()
    calls.clear()
    dies_at.clear()
    capsys.readouterr()
    argv = ["sweep", str(path), *grid, "-o", str(twice), "-q", "--workers", "1", "--resume"]
    assert main(argv) == 0
    assert "resuming: 8 cells decided before" in capsys.readouterr().err
    assert len(calls) == 2  # the whole first chunk kept; the cut one decided again, whole
    assert not journal.exists()

    def table(folder: Path) -> list[dict[str, str]]:
        return [
            {k: v for k, v in row.items() if k != "seconds"} for row in _rows(folder / "cells.csv")
        ]

    assert table(twice) == table(once)
    for row in table(once):
        if row["witness"]:
            assert (twice / row["witness"]).read_bytes() == (once / row["witness"]).read_bytes()


def test_a_journal_of_another_sweep_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL, encoding="utf-8")
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "cells.journal.jsonl").write_text('{"format": "tscenv.sweep-journal/1"}\n')
    argv = ["sweep", str(path), "--grid", "ego.v@0=0:40:10", "-o", str(out), "-q", "--resume"]
    assert main(argv) == 2
    assert "belongs to another sweep" in capsys.readouterr().err


@pytest.mark.parametrize("labelled", ["unsat", "over budget"])
def test_a_cell_is_decided_without_the_labels_when_they_give_no_model(
    spec: object, labelled: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A labelled UNSAT proves nothing (the labels exclude the trajectories within key_margin of
    # a boundary); past its budget it says nothing either: the cells' verdicts must not change.
    import z3

    from tscenv.solve import sweep

    calls: list[str] = []

    def no_labelled_model(solver: z3.Solver, labels: z3.BoolRef) -> tuple[object, bool]:
        calls.append(labelled)
        return (z3.unsat, False) if labelled == "unsat" else (z3.unknown, True)

    monkeypatch.setattr(sweep, "_labelled_check", no_labelled_model)
    axes = [parse_axis("ego.v@0=0:40:10", spec)]  # type: ignore[arg-type]
    results = run_sweep(spec, axes, config=SolverConfig(timeout=30), workers=1)  # type: ignore[arg-type]
    assert [r.verdict for r in results] == EXPECTED and len(calls) == 4
    assert set(results[-1].core) == {"always: speed(ego, 5, 25)", "cell", "dynamics:ego"}
