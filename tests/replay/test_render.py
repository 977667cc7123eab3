"""Recording replays: ``render_replay`` and the ``tscenv replay`` command."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from tscenv.cli import main
from tscenv.replay.render import render_replay
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import write_library, write_scenario


def test_render_replay_writes_a_gif(
    tmp_path: Path, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    sc = libraries["right_turn"][0]
    path = render_replay(sc, tmp_path / "replay")
    assert path == tmp_path / "replay.gif"
    with Image.open(path) as image:
        # One frame per policy step at 5 fps (Pillow merges identical frames: fewer, longer).
        total = 0
        for k in range(image.n_frames):
            image.seek(k)
            total += image.info["duration"]
        assert total == pytest.approx((sc.duration * 5 + 1) * 200)
        assert 10 < image.n_frames <= sc.duration * 5 + 1
        assert max(image.size) <= 400


def test_cli_replay_library_and_scenario(
    tmp_path: Path,
    libraries: dict[str, list[ConcreteScenario]],
    capsys: pytest.CaptureFixture[str],
) -> None:
    lib = tmp_path / "lib.jsonl"
    write_library(lib, libraries["parking"])
    assert main(["replay", str(lib), "--index", "2", "-o", str(tmp_path / "p.gif")]) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'p.gif'}" in out and "scene tracker: success" in out
    single = tmp_path / "one.json"
    write_scenario(single, libraries["overtake"][1])
    frames = tmp_path / "frames"
    assert main(["replay", str(single), "-o", str(frames), "--fps", "10"]) == 0
    assert len(list(frames.glob("frame_*.png"))) == round(libraries["overtake"][1].duration * 5) + 1


def test_cli_replay_bad_input(
    tmp_path: Path,
    libraries: dict[str, list[ConcreteScenario]],
    capsys: pytest.CaptureFixture[str],
) -> None:
    lib = tmp_path / "lib.jsonl"
    write_library(lib, libraries["parking"])
    out = str(tmp_path / "x.gif")
    assert main(["replay", str(lib), "--index", "3", "-o", out]) == 2
    assert "--index 3" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.json"), "-o", out]) == 2
    assert "cannot read" in capsys.readouterr().err
    bad = tmp_path / "bad.jsonl"
    bad.write_text("not json\n", encoding="utf-8")
    assert main(["replay", str(bad), "-o", out]) == 2
    assert not Path(out).exists()
