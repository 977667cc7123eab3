from __future__ import annotations

import argparse
import io
import json
from pathlib import Path

import numpy as np
import pytest

from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.scenario.io import dumps_scenario, write_library, write_scenario
from tscenv.spec.road import RoadSpec
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify import verify_library
from tscenv.verify.command import add_arguments, run


def make(index: int, speed: float = 20.0) -> ConcreteScenario:
    # Each index starts elsewhere: a library must not repeat a motion (tscenv.verify.keys).
    step, start = speed * 2.0, 10.0 * index
    slices = tuple(
        SliceCurve(points=np.array([[start + step * (i + s), 0.0] for s in (0.0, 0.5, 1.0)]))
        for i in range(2)
    )
    return ConcreteScenario(
        id=f"lib-{index:07d}",
        abstract="lib",
        degree=2,
        slice_duration=2.0,
        n_slices=2,
        index=index,
        actors={"ego": ActorTrajectory(params=VehicleParams(), slices=slices)},
        road=RoadSpec().to_json_dict(),
    )


def cli(*argv: str) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="tscenv verify")
    add_arguments(parser)
    out, err = io.StringIO(), io.StringIO()
    code = run(parser.parse_args(list(argv)), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_valid_library_exits_zero(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make(i) for i in range(3)])
    code, out, err = cli(str(path))
    assert code == 0, out + err
    assert "checked 3 scenarios" in out and "3 passed, 0 failed" in out
    assert "speed / v_max" in out
    assert err == ""


def test_violation_exits_one_with_table(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make(0), make(1, speed=40.0), make(2, speed=50.0)])
    single = tmp_path / "one.json"
    write_scenario(single, make(3))
    code, out, _ = cli(str(path), str(single), "--max-violations", "3", "--samples", "11")
    assert code == 1
    assert "checked 4 scenarios" in out and "2 passed, 2 failed" in out
    assert "lib-0000001" in out and "speed" in out
    assert "... and 1 more violations" in out  # 4 violations, 3 shown
    assert "11" in out.splitlines()[-2]  # samples column: 11 per slice


def test_json_report(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make(0), make(1, speed=40.0)])
    report = tmp_path / "report.json"
    code, _, _ = cli(str(path), "--json", str(report))
    assert code == 1
    data = json.loads(report.read_text())
    assert data["n_checked"] == 2 and data["n_failed"] == 1 and data["unreadable_files"] == 0
    assert data["reports"][1]["violations"][0]["quantity"] == "speed"
    assert data["reports"][1]["source"] == str(path)


def test_unreadable_inputs_exit_two_without_traceback(tmp_path: Path) -> None:
    good = tmp_path / "good.jsonl"
    write_library(good, [make(0)])
    bad = tmp_path / "bad.jsonl"
    bad.write_text(
        dumps_scenario(make(1)) + "\n" + '{"format": "tscenv.concrete/1"}\n', encoding="utf-8"
    )
    code, out, err = cli(str(good), str(bad), str(tmp_path / "missing.jsonl"))
    assert code == 2
    assert f"{bad}:2: field 'degree': is missing" in err
    assert "missing.jsonl: cannot read" in err
    assert "Traceback" not in err + out
    assert "checked 1 scenarios" in out and "2 input file(s) could not be read" in out


def test_truncated_tail(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    path.write_text(dumps_scenario(make(0)) + "\n" + dumps_scenario(make(1))[:30], encoding="utf-8")
    code, _, err = cli(str(path))
    assert code == 2 and ":2: the last line is truncated" in err and "--allow-truncated-tail" in err
    code, out, err = cli(str(path), "--allow-truncated-tail")
    assert code == 0 and "checked 1 scenarios" in out
    assert "warning" in err and "skipped" in err


def test_bad_sample_count_exits_two(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make(0)])
    code, _, err = cli(str(path), "--samples", "1")
    assert code == 2 and "samples_per_slice" in err


def test_verify_library_accepts_paths_and_objects(tmp_path: Path) -> None:
    path = tmp_path / "lib.jsonl"
    write_library(path, [make(0), make(1, speed=40.0)])
    report = verify_library([path, make(2)])
    assert (report.n_checked, report.n_passed, report.n_failed) == (3, 2, 1)
    assert not report.ok and report.failed[0].scenario_id == "lib-0000001"
    assert verify_library(path).n_checked == 2
    assert "2 passed, 1 failed" in report.summary()
    assert report.max_ratio["speed"] == pytest.approx(40.0 / VehicleParams().v_max, rel=1e-9)
