"""Every malformed spec in ``tests/spec/bad/`` gets its expected message, line and exit code 2.

Each file starts with ``# expect: TEXT`` (a substring of the message) and optionally
``# line: N`` (the line the error must name). The catalogue runs through ``tscenv check`` in
process, so a traceback from anywhere would fail the test; two files also run as a real
sub-process to check the exit code and that stderr holds no traceback.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tscenv.cli import main
from tscenv.errors import SpecError
from tscenv.spec.loader import load_scenario

BAD = Path(__file__).parent / "bad"
FILES = sorted(BAD.glob("*.yaml"))


def _expectation(path: Path) -> tuple[str, int | None]:
    text = path.read_text(encoding="utf-8")
    expect = re.search(r"^# expect: (.+)$", text, re.M)
    assert expect is not None, f"{path.name} has no '# expect:' header"
    line = re.search(r"^# line: (\d+)$", text, re.M)
    return expect.group(1).strip(), int(line.group(1)) if line else None


def test_catalogue_is_large_enough() -> None:
    assert len(FILES) >= 30


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_bad_spec_is_rejected_with_its_message(
    path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    expect, line = _expectation(path)
    with pytest.raises(SpecError) as info:
        load_scenario(path)
    err = info.value
    assert expect in str(err), f"{path.name}: {err}"
    assert err.file is not None and Path(err.file).name == path.name
    if line is not None:
        assert err.line == line, f"{path.name}: expected line {line}, got {err}"
    assert main(["check", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert expect in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize("name", ["unknown_atom", "yaml_tab_indent"])
def test_bad_spec_exit_code_from_a_real_process(name: str) -> None:
    path = BAD / f"{name}.yaml"
    expect, _ = _expectation(path)
    proc = subprocess.run(
        [sys.executable, "-m", "tscenv", "check", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert expect in proc.stderr
    assert "Traceback" not in proc.stderr


def test_missing_file_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err
    assert "nope.yaml" in err and "Traceback" not in err
