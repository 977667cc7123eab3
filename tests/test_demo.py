"""The Quickstart's main job runs end to end and writes a report whose links all exist."""

from __future__ import annotations

import re
from pathlib import Path

from tscenv.demo import run_demo
from tscenv.scenario.io import read_library


def test_demo_writes_a_linked_report(tmp_path: Path) -> None:
    assert run_demo(tmp_path, n=5) == 0
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)]+)\)", report)
    assert len(links) >= 6
    for link in links:
        assert (tmp_path / link).is_file(), link
    assert len(read_library(tmp_path / "library.jsonl")) == 5
    assert "proved infeasible" in report
