from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.export.command import add_arguments, run
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import write_library, write_scenario


def cli(*argv: str) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="tscenv export")
    add_arguments(parser)
    out, err = io.StringIO(), io.StringIO()
    code = run(parser.parse_args(list(argv)), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_openscenario_from_a_library_and_a_file(
    libraries: dict[str, list[ConcreteScenario]], cubic: ConcreteScenario, tmp_path: Path
) -> None:
    pytest.importorskip("scenariogeneration")
    library = tmp_path / "lib.jsonl"
    write_library(library, libraries["overtake"])
    single = tmp_path / "one.json"
    write_scenario(single, cubic)
    out = tmp_path / "out"
    code, text, err = cli(str(library), str(single), "--to", "openscenario", "-o", str(out))
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    ids = [sc.id for sc in libraries["overtake"]] + [cubic.id]
    assert names == sorted([f"{i}.xosc" for i in ids] + [f"{i}.xodr" for i in ids])
    assert f"exported {len(ids)} scenario(s)" in text
    code, _, err = cli(
        str(single), "--to", "openscenario", "--shape", "polyline", "--dt", "0.5", "-o", str(out)
    )
    assert code == 0, err
    assert "<Polyline>" in (out / f"{cubic.id}.xosc").read_text()


def test_commonroad_through_the_main_command(
    libraries: dict[str, list[ConcreteScenario]], tmp_path: Path
) -> None:
    pytest.importorskip("commonroad")
    library = tmp_path / "lib.jsonl"
    write_library(library, libraries["left_turn"][:2])
    code = main(["export", str(library), "--to", "commonroad", "-o", str(tmp_path / "cr")])
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "cr").iterdir()) == sorted(
        f"{sc.id}.xml" for sc in libraries["left_turn"][:2]
    )


def test_bad_inputs_exit_two(cubic: ConcreteScenario, tmp_path: Path) -> None:
    pytest.importorskip("scenariogeneration")
    code, _, err = cli(str(tmp_path / "missing.jsonl"), "--to", "openscenario", "-o", str(tmp_path))
    assert code == 2 and "missing.jsonl" in err
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{not json\n")
    code, _, err = cli(str(bad), "--to", "openscenario", "-o", str(tmp_path))
    assert code == 2 and "bad.jsonl" in err
    single = tmp_path / "one.json"
    write_scenario(single, cubic)
    code, _, err = cli(str(single), "--to", "commonroad", "--ego", "nobody", "-o", str(tmp_path))
    try:
        import commonroad  # noqa: F401
    except ImportError:  # the missing extra is reported first, before any input is read
        assert code == 2 and "tscenv[commonroad]" in err
    else:
        assert code == 2 and "no actor 'nobody'" in err
    code, _, err = cli(str(single), "--to", "openscenario", "--dt", "0", "-o", str(tmp_path))
    assert code == 2 and "--dt" in err


def test_missing_dependency_exits_two_with_the_extra(
    cubic: ConcreteScenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    single = tmp_path / "one.json"
    write_scenario(single, cubic)
    monkeypatch.setitem(sys.modules, "commonroad.common.file_writer", None)
    code, _, err = cli(str(single), "--to", "commonroad", "-o", str(tmp_path / "cr"))
    assert code == 2
    assert "pip install 'tscenv[commonroad]'" in err
