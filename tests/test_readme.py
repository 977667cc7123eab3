"""The README and docs as a new user reads them: runnable commands, ignored outputs, no jargon."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = {p.name: p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("*.md"))}


def _section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : end if end >= 0 else None]


def _outputs() -> list[str]:
    """Every file or folder the commands of the README's command list write."""
    block = _section("Command line").split("```bash\n", 1)[1].split("```", 1)[0]
    found = re.findall(r"(?:-o|--plot|--video)\s+([^\s\[\]]+)", block)
    return sorted({path.rstrip("/") + ("/" if path.endswith("/") else "") for path in found})


def test_the_commands_say_how_to_run_them_after_the_quickstart() -> None:
    section = _section("Command line")
    assert "source .venv/bin/activate" in section
    assert "`.venv/bin/tscenv`" in section


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_what_the_readme_commands_write_is_ignored_by_git() -> None:
    outputs = _outputs()
    assert {"out.json", "lib.jsonl", "sweep/", "replay.mp4", "results/", "xosc/"} <= set(outputs)
    inside = subprocess.run(
        ["git", "rev-parse", "--is-inside-work-tree"], cwd=ROOT, capture_output=True, text=True
    )
    if inside.returncode != 0:
        pytest.skip("not a git checkout")
    paths = [*outputs, "out/demo/report.md", "lib.jsonl.lock"]
    for path in paths:
        ignored = subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT)
        assert ignored.returncode == 0, f"{path} is not ignored by .gitignore"


def test_no_doc_carries_an_internal_label() -> None:
    for name, text in {"README.md": README, **DOCS}.items():
        assert not re.search(r"\bissue \d+|\(issue\b|issue's", text, re.I), name


def test_every_relative_link_of_the_docs_exists() -> None:
    for name, text in {"README.md": README, **DOCS}.items():
        folder = ROOT if name == "README.md" else ROOT / "docs"
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if re.match(r"[a-z]+://", target):
                continue
            path = (folder / target).resolve()
            assert path.is_relative_to(ROOT), f"{name} points outside the repository: {target}"
            assert path.exists(), f"{name}: {target} does not exist"


def test_the_readme_lists_every_extra() -> None:
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"][
        "optional-dependencies"
    ]
    listed = README[README.index("Extras:") :].split("\n\n")[0]
    for extra in extras:
        assert f"`{extra}`" in listed, extra
    assert "commonroad" in extras


def test_the_quick_checks_speed_is_one_measured_figure(capsys: pytest.CaptureFixture[str]) -> None:
    from tscenv.cli import main

    with pytest.raises(SystemExit):
        main(["sample", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    said = help_text[help_text.index("--quick-checks") :].split(" -q,")[0]
    prose = README[README.index("`--quick-checks` runs") :].split("\n\n")[0]
    figure = re.compile(r"\d(\.\d+)? ?(x|times)\b")
    assert not figure.search(said) and not figure.search(prose)  # they point to Performance
    measured = [line for line in _section("Performance").splitlines() if "--quick-checks" in line]
    assert len(measured) == 1 and figure.search(measured[0])
