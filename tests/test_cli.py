"""The ``tscenv`` command line: help of every command, exit codes, interrupts, bench, errors."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import tscenv
from tscenv import cli
from tscenv.cli import app, bench, build_parser, main, status
from tscenv.errors import SolverTimeout
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve
from tscenv.spec.vehicle import VehicleParams

ROOT = Path(__file__).resolve().parents[1]
OVERTAKE = ROOT / "tscenv" / "data" / "scenarios" / "overtake.yaml"


def straight_scenario(*, abstract: str = "overtake", ego: str = "ego") -> ConcreteScenario:
    """Two actors driving straight along a straight road for two slices (no solver)."""
    actors = {}
    for name, y in ((ego, -1.5), ("other", 1.5)):
        slices = tuple(
            SliceCurve(points=np.array([[40.0 * i + 20.0 * k, y] for k in range(3)]))
            for i in range(2)
        )
        actors[name] = ActorTrajectory(params=VehicleParams(), slices=slices)
    return ConcreteScenario(
        id=f"{abstract}-0000000",
        abstract=abstract,
        degree=2,
        slice_duration=2.0,
        n_slices=2,
        actors=actors,
        road={"type": "straight", "lanes": 2, "lane_width": 3.0, "length": 200.0},
    )


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(sub.choices)


@pytest.mark.parametrize("command", ["", *_commands()])
def test_help_of_every_command(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main([*([command] if command else []), "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: tscenv")
    if not command:
        assert "95% intervals" in out  # a literal '%' in a help text needs '%%'


def test_help_from_a_real_process() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "tscenv", "evaluate", "--help"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"tscenv {tscenv.__version__}"


def test_exit_code_table_matches_the_code_and_the_readme() -> None:
    doc = status.__doc__ or ""
    codes = {int(m) for m in re.findall(r"^(\d+)\s{2,}\S", doc, re.M)}
    constants = {
        cli.EXIT_OK,
        cli.EXIT_CHECK_FAILED,
        cli.EXIT_BAD_INPUT,
        cli.EXIT_TIMEOUT,
        cli.EXIT_INTERRUPTED,
        cli.EXIT_BROKEN_PIPE,
    }
    assert codes == constants == {0, 1, 2, 3, 130, 141}
    assert {code for code, _ in status.EXIT_CODES} == constants
    paragraph = readme_exit_paragraph()
    assert "`tscenv/cli/status.py`" in paragraph
    for code in constants:
        assert re.search(rf"\b{code}\b", paragraph), code


def readme_exit_paragraph() -> str:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    return readme[readme.index("Exit codes") :].split("\n\n")[0]


def test_the_main_help_lists_the_exit_codes_of_the_table(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    for code, what in status.EXIT_CODES:
        assert f"{code} {what}" in out


def test_every_sub_command_is_a_module_with_add_arguments_and_run() -> None:
    import importlib
    import inspect

    assert _commands() == sorted(app.COMMANDS)
    for name in app.COMMANDS:
        module = importlib.import_module(f"tscenv.cli.{name}")
        assert isinstance(module.HELP, str) and module.HELP
        assert list(inspect.signature(module.add_arguments).parameters) == ["parser"]
        first, *rest = inspect.signature(module.run).parameters.values()
        assert first.name == "args"
        assert all(p.default is not inspect.Parameter.empty for p in rest)


def test_no_function_of_the_command_line_is_over_80_lines() -> None:
    import ast

    long = []
    for path in sorted((ROOT / "tscenv" / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = (node.end_lineno or node.lineno) - node.lineno + 1
                if lines > 80:
                    long.append(f"{path.name}:{node.name} ({lines} lines)")
    assert long == []


# ---------------------------------------------------------------- clean errors for bad input


@pytest.mark.parametrize(
    "argv",
    [
        ["check", "{missing}.yaml"],
        ["solve", "{missing}.yaml", "-o", "{tmp}/x.json"],
        ["plot", "{missing}.json", "-o", "{tmp}/x.png"],
        ["plot", "{missing}.jsonl", "-o", "{tmp}/x.png"],
        ["stats", "{missing}.jsonl"],
        ["verify", "{missing}.jsonl"],
        ["export", "{missing}.jsonl", "--to", "openscenario", "-o", "{tmp}/out"],
        ["replay", "{missing}.jsonl", "-o", "{tmp}/x.gif"],
        ["sweep", "{missing}.yaml", "--grid", "other.v@0=10:20:2", "-o", "{tmp}/sw"],
    ],
)
def test_a_missing_file_exits_2_with_its_name(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = str(tmp_path / "nowhere")
    argv = [a.format(missing=missing, tmp=tmp_path) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    if argv[0] == "export" and "pip install" in err:
        pytest.skip("the export extra is not installed")
    assert code == 2, err
    assert missing in err
    assert "Traceback" not in err


def test_scenario_commands_take_a_bundled_name_and_suggest_one_for_a_typo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    assert main(["check", "parking"]) == 0
    assert "valid scenario 'parking'" in capsys.readouterr().out
    lib = tmp_path / "lib.jsonl"
    assert main(["sample", "parking", "-n", "2", "-o", str(lib), "-q"]) == 0
    assert main(["verify", str(lib), "--spec", "parking"]) == 0
    assert "scene monitor (parking): PASS" in capsys.readouterr().out
    for command in (["check", "parkin"], ["solve", "parkin", "-o", str(tmp_path / "x.json")]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert "did you mean 'parking'?" in err
        assert "neither a bundled scenario (left_turn, overtake, parking, right_turn)" in err
    # A file of a bundled name wins over the bundled scenario.
    (tmp_path / "parking").write_text("road: {type: straight}\n")
    monkeypatch.chdir(tmp_path)
    assert main(["check", "parking"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tscenv: error: parking") and "bundled" not in err


def test_arguments_over_their_limits_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for argv in (
        ["solve", str(OVERTAKE), "-o", str(tmp_path / "x.json"), "--slices", "1000000"],
        ["solve", str(OVERTAKE), "-o", str(tmp_path / "x.json"), "--timeout", "inf"],
        ["sweep", str(OVERTAKE), "--grid", "other.v@0=10:20:2", "-o", "x", "--workers", "10000"],
    ):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
    assert "MAX_SLICES" in capsys.readouterr().err


def test_a_grid_with_too_many_cells_is_refused_before_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = ["--grid", "other.v@0=0:1000:1", "--grid", "gap@0=0:1000:1"]
    assert main(["sweep", str(OVERTAKE), *grid, "-o", str(tmp_path / "sw"), "-q"]) == 2
    assert "MAX_GRID_CELLS" in capsys.readouterr().err
    assert not (tmp_path / "sw").exists()


def test_a_misspelt_grid_quantity_gets_a_suggestion(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["sweep", str(OVERTAKE), "--grid", "gapp@0=0:60:10", "-o", str(tmp_path / "sw")]
    assert main(argv) == 2
    assert "did you mean 'gap'" in capsys.readouterr().err


def test_slice_ranges_are_printed_as_people_write_them() -> None:
    assert (
        app._readable("no scenario with N in range(3, 7); run") == "no scenario with N in 3..6; run"
    )
    assert app._readable("N in range(4, 5)") == "N in 4"


# ---------------------------------------------------------------- interrupts and timeouts


def _fail_with(monkeypatch: pytest.MonkeyPatch, exc: BaseException) -> None:
    def solve(*_args: Any, **_kwargs: Any) -> None:
        raise exc

    monkeypatch.setattr("tscenv.solve.scenario.solve_scenario", solve)


@pytest.mark.parametrize(
    ("exc", "code", "text"),
    [
        (SolverTimeout("z3 gave up", reason="interrupted from keyboard"), 130, "interrupted"),
        (SolverTimeout("z3 gave up", reason="canceled"), 130, "interrupted"),
        (KeyboardInterrupt(), 130, "interrupted"),
        (SolverTimeout("z3 gave up after 60 s (timeout)", reason="timeout"), 3, "solver timeout"),
    ],
)
def test_interrupts_exit_130_and_timeouts_3(
    exc: BaseException,
    code: int,
    text: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _fail_with(monkeypatch, exc)
    assert main(["solve", str(OVERTAKE), "-o", str(tmp_path / "x.json")]) == code
    err = capsys.readouterr().err
    assert text in err


def test_an_interrupted_sweep_stops_at_130_without_filling_its_bar(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from tscenv.solve.sweep import CellResult

    def run_sweep(*_args: Any, on_cell: Any, **_kwargs: Any) -> list[CellResult]:
        on_cell(CellResult((0,), ((10.0, 12.0),), "SAT", 0.1, 20, witness="{}"))
        for k in range(1, 5):  # z3 turns Ctrl-C into UNKNOWN cells, "canceled" after the first
            reason = "interrupted from keyboard" if k == 1 else "canceled"
            on_cell(CellResult((k,), ((10.0, 12.0),), "UNKNOWN", 0.0, 20, reason=reason))
        raise AssertionError("the sweep must stop at the first interrupted cell")

    monkeypatch.setattr("tscenv.solve.sweep.run_sweep", run_sweep)
    argv = ["sweep", str(OVERTAKE), "--grid", "other.v@0=10:20:2", "-o", str(tmp_path / "sw")]
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err
    assert "100%" not in err
    # No outputs, only the journal of the one cell decided before the interrupt (--resume).
    assert [p.name for p in (tmp_path / "sw").iterdir()] == ["cells.journal.jsonl"]
    lines = (tmp_path / "sw" / "cells.journal.jsonl").read_text().splitlines()
    assert len(lines) == 2 and '"verdict": "SAT"' in lines[1]


# ---------------------------------------------------------------- replay and bench


def test_replay_of_an_unbundled_scenario_names_abstract(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tscenv.scenario.io import write_scenario

    path = tmp_path / "one.json"
    write_scenario(path, straight_scenario(abstract="my_own"))
    assert main(["replay", str(path), "-o", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert "--abstract" in err and "my_own" in err


def test_replay_needs_an_ego(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tscenv.scenario.io import write_library

    path = tmp_path / "lib.jsonl"
    write_library(path, [straight_scenario(), straight_scenario(ego="car")])
    assert main(["replay", str(path), "--index", "1", "-o", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert re.search(r"lib\.jsonl:2: .*no actor 'ego'", err), err


def test_replay_checks_the_video_extra_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "imageio_ffmpeg" else real(name, *a),
    )
    # The input does not even exist: the missing extra is reported before it is looked at.
    assert main(["replay", str(tmp_path / "none.jsonl"), "-o", str(tmp_path / "x.mp4")]) == 2
    assert "tscenv[video]" in capsys.readouterr().err


def test_bench_runs_only_the_project_benchmarks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A benchmarks/__main__.py in the current folder is never run.
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "__main__.py").write_text("raise SystemExit(99)\n")
    monkeypatch.chdir(tmp_path)
    calls: list[tuple[list[str], Path]] = []

    def call(command: list[str], cwd: Path) -> int:
        calls.append((command, cwd))
        return 0

    monkeypatch.setattr(subprocess, "call", call)
    monkeypatch.setattr(bench, "BENCH_EXTRAS", {})
    assert main(["bench", "--quick"]) == 0
    assert main(["bench", "--only", "solve_paper", "--update-readme"]) == 0
    (first, cwd), (second, _) = calls
    assert cwd == ROOT
    assert first[1:] == ["-m", "benchmarks", "--quick", "--no-readme"]
    assert second[1:] == ["-m", "benchmarks", "--only", "solve_paper"]
    monkeypatch.setattr(bench, "project_root", lambda: None)
    assert main(["bench"]) == 2
    assert "checkout" in capsys.readouterr().err
    assert len(calls) == 2


def test_bench_checks_its_extras_before_running(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(bench, "BENCH_EXTRAS", {"agents": (("no_such_module_x", "rl"),)})
    ran: list[list[str]] = []
    monkeypatch.setattr(subprocess, "call", lambda command, cwd: ran.append(command) or 0)
    assert main(["bench"]) == 2
    assert "tscenv[rl]" in capsys.readouterr().err
    assert ran == []
    assert main(["bench", "--only", "solve_paper"]) == 0  # needs no extra: it runs
    assert len(ran) == 1
