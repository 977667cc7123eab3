"""Recording replays: ``render_replay`` and the ``tscenv replay`` command."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tscenv.cli import main
from tscenv.envs.library import default_library
from tscenv.errors import FormatError
from tscenv.replay.env import ReplayEnv
from tscenv.replay.render import (
    CROSSING_FRAME,
    FRAME_HEIGHT,
    FRAME_WIDTH,
    render_replay,
    write_frames,
)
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
        assert image.size == (CROSSING_FRAME, CROSSING_FRAME)  # a crossing: square frames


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


def test_cli_replay_writes_an_mp4_of_every_step(
    tmp_path: Path, libraries: dict[str, list[ConcreteScenario]]
) -> None:
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    sc = libraries["overtake"][0]
    write_scenario(tmp_path / "one.json", sc)
    out = tmp_path / "video" / "out.mp4"
    assert main(["replay", str(tmp_path / "one.json"), "--video", str(out)]) == 0
    assert [p.name for p in out.parent.iterdir()] == ["out.mp4"]  # no partial file left
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = [np.frombuffer(f, dtype=np.uint8) for f in reader]
    assert meta["size"] == (FRAME_WIDTH, FRAME_HEIGHT) and meta["fps"] == 5.0
    assert len(frames) == round(sc.duration * 5) + 1
    # Not a blank video: road, markings and vehicles differ in colour.
    assert frames[0].std() > 10


def test_write_frames_pads_odd_sizes_and_explains_a_missing_encoder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    frames = [np.full((31, 45, 3), k * 20, dtype=np.uint8) for k in range(6)]
    path = write_frames(frames, tmp_path / "odd.mp4", fps=2.0)
    meta = next(imageio_ffmpeg.read_frames(str(path)))
    assert meta["size"] == (46, 32)
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda n, *a: None if n == "imageio_ffmpeg" else real(n, *a)
    )
    with pytest.raises(FormatError, match=r"tscenv\[video\]"):
        write_frames(frames, tmp_path / "none.mp4")
    assert not (tmp_path / "none.mp4").exists()


def test_framing_camera_keeps_every_actor_in_view() -> None:
    # highway-env's camera follows the ego; in an overtaking that starts far behind the other car
    # (here up to 200 m: 900 px wide at the framing camera's closest zoom), the other car is out
    # of its frame.
    sc = max(
        (s for s in default_library("overtake") if abs(_gap0(s)) <= 200.0),
        key=lambda s: abs(_gap0(s)),
    )
    seen = {"ego": [], "all": []}
    for camera in seen:
        env = ReplayEnv(
            config={
                "scenario": "overtake",
                "library": [sc],
                "ego": "replay",
                "camera": camera,
                "screen_width": 900,
                "screen_height": 300,
            },
            render_mode="rgb_array",
        )
        env.reset(seed=0)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(1)
            env.render()
            surface = env.viewer.sim_surface
            w, h = surface.get_width(), surface.get_height()
            pixels = [surface.vec2pix(v.position) for v in env.road.vehicles]
            seen[camera].append(all(0 <= x < w and 0 <= y < h for x, y in pixels))
            done = terminated or truncated
        env.close()
    assert all(seen["all"])
    assert not all(seen["ego"])  # the case the framing camera exists for


def _gap0(sc: ConcreteScenario) -> float:
    return float(
        sc.actors["other"].slices[0].points[0][0] - sc.actors["ego"].slices[0].points[0][0]
    )


def test_a_recorded_replay_of_close_cars_is_drawn_large(tmp_path: Path) -> None:
    # The framing camera zooms in as far as REPLAY_SCALING: with the cars within 20 m, the
    # ego's 4.3 m body is about 50 px long in a 900 px frame (highway-env's 5.5 px/m gave 24).
    from tscenv.replay.render import REPLAY_SCALING, record_replay

    sc = min(default_library("overtake", 50), key=lambda s: abs(_gap0(s)))
    assert abs(_gap0(sc)) <= 20.0
    folder, _ = record_replay(sc, tmp_path / "frames")
    first = np.asarray(Image.open(sorted(Path(folder).glob("*.png"))[0]).convert("RGB"))
    green = (first[:, :, 1] > 150) & (first[:, :, 0] < 100) & (first[:, :, 2] < 100)  # the ego
    columns = np.nonzero(green.any(axis=0))[0]
    length = sc.actors["ego"].params.length
    assert columns.max() - columns.min() + 1 >= 0.9 * REPLAY_SCALING * length
