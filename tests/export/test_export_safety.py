"""Exports are atomic and stay in their folder: kills leave no partial file, ids cannot escape."""

from __future__ import annotations

import dataclasses
import gzip
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

from tscenv.cli import main
from tscenv.export import ExportError, output_path, sample_count
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import write_library

LIBRARY = (
    Path(__file__).resolve().parents[2] / "tscenv" / "data" / "libraries" / "overtake.jsonl.gz"
)

KILLS = 6
""" Exports killed at random moments """


@pytest.mark.parametrize(
    "bad", ["../../x", "/tmp/abs", "a/b", "..", ".", "a\x00b", "a\nb", "", "x" * 300, "-rf"]
)
def test_output_path_refuses_ids_that_could_escape(tmp_path: Path, bad: str) -> None:
    with pytest.raises(ExportError, match="scenario id"):
        output_path(tmp_path, bad, ".xosc")
    assert output_path(tmp_path, "overtake-0000017", ".xosc") == tmp_path / "overtake-0000017.xosc"


def test_sample_count_is_bounded() -> None:
    assert sample_count(40.0, 0.1) == 401
    assert sample_count(40.0, 1e300) == 1
    for dt in (1e-5, 0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ExportError):
            sample_count(40.0, dt)


def test_a_scenario_made_in_code_with_a_bad_id_writes_nothing(
    cubic: ConcreteScenario, tmp_path: Path
) -> None:
    pytest.importorskip("scenariogeneration")
    from tscenv.export.openscenario import export_openscenario

    out = tmp_path / "a" / "b" / "out"
    with pytest.raises(ExportError):
        export_openscenario(dataclasses.replace(cubic, id="../../escaped"), out)
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []


def test_no_export_writes_outside_its_folder(tmp_path: Path) -> None:
    """Libraries with hostile ids are refused by the reader: nothing is written anywhere."""
    with gzip.open(LIBRARY, "rt", encoding="utf-8") as fh:
        lines = fh.readline()
    work = tmp_path / "work"
    work.mkdir()
    for k, bad in enumerate(["../../escaped", str(tmp_path / "absolute"), "a\\u0000b", "a/b"]):
        lib = work / f"lib{k}.jsonl"
        lib.write_text(lines.replace('"id": "overtake-0000000"', f'"id": "{bad}"'))
        for to in ("openscenario", "commonroad"):
            assert main(["export", str(lib), "--to", to, "-o", str(work / "out")]) == 2
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    assert written == sorted(Path("work") / f"lib{k}.jsonl" for k in range(4))


def test_a_failed_write_leaves_no_file_under_its_name(
    cubic: ConcreteScenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    xosc = pytest.importorskip("scenariogeneration.xosc")
    from tscenv.export.openscenario import export_openscenario

    def half(self: Any, filename: str, *args: Any, **kwargs: Any) -> None:
        Path(filename).write_text("<?xml version='1.0'?><OpenSCENARIO><Fi")
        raise OSError("disk full")

    monkeypatch.setattr(xosc.Scenario, "write_xml", half)
    with pytest.raises(OSError, match="disk full"):
        export_openscenario(cubic, tmp_path)
    # The road file was complete and renamed; the scenario file exists under no name at all.
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{cubic.id}.xodr"]
    ET.parse(tmp_path / f"{cubic.id}.xodr")


def _complete(folder: Path) -> list[str]:
    """Problems with the files under their final names: every one must be whole XML."""
    problems = []
    for path in folder.iterdir():
        if path.name.startswith("."):  # a temporary file: never a final name
            continue
        try:
            ET.parse(path)
        except ET.ParseError as exc:
            problems.append(f"{path.name} ({path.stat().st_size} bytes): {exc}")
    return problems


SLOW_DISK = """
import sys, time
import scenariogeneration.helpers as helpers
import scenariogeneration.xodr.opendrive, scenariogeneration.xosc.scenario


def slow(element, filename, prettyprint=True, encoding="utf-8"):
    # A slow disk: the file grows in small pieces, so that a kill lands inside a write.
    data = helpers.prettify(element, encoding=encoding)
    with open(filename, "wb") as fh:
        for i in range(0, len(data), 2048):
            fh.write(data[i : i + 2048])
            fh.flush()
            time.sleep(0.002)


scenariogeneration.xodr.opendrive.printToFile = slow
scenariogeneration.xosc.scenario.printToFile = slow
from tscenv.cli import main

sys.exit(main(sys.argv[1:]))
"""
""" The exporting child: tscenv export with scenariogeneration writing slowly """


def test_killed_exports_leave_no_partial_file(tmp_path: Path) -> None:
    pytest.importorskip("scenariogeneration")
    from tscenv.scenario.io import read_library

    library = tmp_path / "lib.jsonl"
    with gzip.open(LIBRARY, "rb") as fh:
        library.write_bytes(b"".join(fh.readline() for _ in range(20)))
    write_library(library, read_library(library))  # as tscenv writes it
    partial = 0
    for k in range(KILLS):
        out = tmp_path / f"out{k}"
        argv = ["export", str(library), "--to", "openscenario", "-o", str(out)]
        argv += ["--shape", "polyline", "--dt", "0.01"]
        child = subprocess.Popen(
            [sys.executable, "-c", SLOW_DISK, *argv],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 60
        # Kill it while it writes: once the first scenario file is begun, a little later each
        # time (the old writer, straight to the final name, left a partial file 30 times in 30).
        while time.monotonic() < deadline and child.poll() is None:
            if out.is_dir() and any(".xosc" in p.name for p in out.iterdir()):
                break
            time.sleep(0.002)
        time.sleep(0.01 + 0.04 * k)
        if child.poll() is None:
            os.kill(child.pid, signal.SIGKILL)
        child.wait()
        assert child.returncode == -signal.SIGKILL, "the export ended before the kill"
        assert _complete(out) == [], f"kill {k}"
        partial += any(p.name.startswith(".") for p in out.iterdir())
    assert partial > 0, "no kill landed inside a write: the test proves nothing"
