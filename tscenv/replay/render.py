"""Render an episode of a TSC environment to PNG frames or an animated GIF, headless.

Rendering uses highway-env's ``rgb_array`` mode with SDL's dummy video driver (set here unless
``SDL_VIDEODRIVER`` is already set), so no display is needed. GIFs are written with Pillow,
``.mp4`` videos (H.264) with imageio-ffmpeg (the ``video`` extra); any other suffix gets PNG
frames in a folder of that name.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tscenv.errors import FormatError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import atomic_path

Frame = NDArray[np.uint8]

REPLAY_FPS = 5.0
""" Frames per second of a recorded replay: the policy frequency, so it plays in real time """

FRAME_WIDTH = 900
""" Width of a recorded replay's frames [px] """

FRAME_HEIGHT = 300
""" Height of a recorded replay's frames [px] """

CROSSING_FRAME = 600
""" Width and height of a recorded replay's frames on a crossing [px] """

REPLAY_SCALING = 12.0
""" Closest zoom of a recorded replay [px/m]: a 4.3 m car is 52 px long when the cars are close """


def run_episode(
    env: Any, policy: Any = None, *, seed: int | None = None, scenario_index: int | None = None
) -> tuple[list[Frame], dict[str, Any]]:
    """Run one episode; return a frame per policy step (the reset frame first) and the last info.

    Args:
        env: A TSC environment made with ``render_mode="rgb_array"``.
        policy: An object with ``predict(obs) -> (action, state)``; None: the env's ``IDLE``
            meta-action (index 1) or a zero continuous action (the ego coasts).
        seed: Reset seed.
        scenario_index: Scenario to replay (None: the seed picks).
    """
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    options = None if scenario_index is None else {"scenario_index": scenario_index}
    obs, info = env.reset(seed=seed, options=options)
    frames = [np.asarray(env.render(), dtype=np.uint8)]
    done = False
    while not done:
        if policy is not None:
            action = policy.predict(obs)[0]
        elif env.action_space.shape == ():
            action = 1
        else:
            action = np.zeros(env.action_space.shape, dtype=np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        frames.append(np.asarray(env.render(), dtype=np.uint8))
        done = bool(terminated or truncated)
    return frames, dict(info)


def episode_frames(
    env: Any, policy: Any = None, *, seed: int | None = None, scenario_index: int | None = None
) -> list[Frame]:
    """Run one episode and return a frame per policy step (:func:`run_episode`'s frames)."""
    return run_episode(env, policy, seed=seed, scenario_index=scenario_index)[0]


def write_frames(frames: list[Frame], out: str | Path, *, fps: float = 5.0) -> Path:
    """Write frames as a video (``.mp4``), an animated GIF (``.gif``) or PNGs in folder ``out``.

    The file is written beside its destination and renamed into place, so an interrupted run
    leaves no partial video. ``.mp4`` (H.264) needs the ``video`` extra
    (``pip install "tscenv[video]"``, which brings a static ffmpeg build with imageio-ffmpeg).

    Returns:
        The path written (the video or GIF, or the folder of PNGs).

    Raises:
        ValueError: No frames.
        FormatError: ``.mp4`` asked for without the ``video`` extra.
    """
    if not frames:
        raise ValueError("no frames to write")
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise FormatError(
            f'{path}: writing .mp4 needs the video extra: pip install "tscenv[video]" '
            "(or write a .gif, or a folder of PNG frames)"
        )
    if suffix in (".gif", ".mp4"):
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as partial:
            if suffix == ".gif":
                _write_gif(frames, partial, fps)
            else:
                _write_mp4(frames, partial, fps)
        return path
    from PIL import Image

    folder = path.with_suffix("") if path.suffix else path
    folder.mkdir(parents=True, exist_ok=True)
    for k, frame in enumerate(frames):
        Image.fromarray(frame).save(folder / f"frame_{k:04d}.png")
    return folder


def _write_gif(frames: list[Frame], path: Path, fps: float) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=int(1000 / fps),
        loop=0,
    )


def _write_mp4(frames: list[Frame], path: Path, fps: float) -> None:
    import imageio_ffmpeg

    # H.264 in yuv420p needs even frame sizes: pad by one black row/column where odd.
    h, w = frames[0].shape[:2]
    ph, pw = h + h % 2, w + w % 2
    writer = imageio_ffmpeg.write_frames(
        str(path), (pw, ph), fps=fps, macro_block_size=2, ffmpeg_log_level="error"
    )
    writer.send(None)
    try:
        for frame in frames:
            padded = np.zeros((ph, pw, 3), dtype=np.uint8)
            padded[:h, :w] = frame[..., :3]
            writer.send(padded.tobytes())
    finally:
        writer.close()


def record_replay(
    sc: ConcreteScenario,
    out: str | Path,
    *,
    scenario: str | Path | None = None,
    fps: float = REPLAY_FPS,
    width: int | None = None,
    height: int | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Replay ``sc`` with ``ego="replay"`` (every actor follows its plan) and record it.

    Args:
        sc: The concrete scenario.
        out: A ``.mp4`` or ``.gif`` file, or a folder for PNG frames (:func:`write_frames`).
        scenario: The abstract scenario (bundled name or YAML) the scene tracker judges the run
            by; None: ``sc.abstract``, which must then be a bundled name.
        fps: Frames per second of the video (one frame per policy step).
        width: Frame width [px]; None: the env's default.
        height: Frame height [px]; None: the env's default.

    Returns:
        The path written and the episode's last ``info`` (``success``, ``crashed``, ...).

    Raises:
        SpecError: No abstract scenario given and ``sc.abstract`` is not bundled.
    """
    from tscenv.data import bundled_names
    from tscenv.errors import SpecError
    from tscenv.replay.env import ReplayEnv

    if scenario is None:
        if sc.abstract not in bundled_names():
            raise SpecError(
                f"scenario {sc.id!r} is of {sc.abstract!r}, not a bundled scenario: "
                "pass its abstract scenario YAML",
                key="scenario",
            )
        scenario = sc.abstract
    config: dict[str, Any] = {
        "scenario": str(scenario),
        "library": [sc],
        "ego": "replay",
        "camera": "all",  # every actor in view (tscenv.replay.camera)
        "scaling": REPLAY_SCALING,  # zoomed out only as far as that needs
    }
    crossing = sc.road.get("type") == "crossing"
    config["screen_width"] = (
        (CROSSING_FRAME if crossing else FRAME_WIDTH) if width is None else width
    )
    config["screen_height"] = (
        (CROSSING_FRAME if crossing else FRAME_HEIGHT) if height is None else height
    )
    env = ReplayEnv(config=config, render_mode="rgb_array")
    try:
        frames, info = run_episode(env, seed=0, scenario_index=0)
    finally:
        env.close()
    return write_frames(frames, out, fps=fps), info


def render_replay(sc: ConcreteScenario, out: Path) -> Path:
    """Write a GIF of a replay of ``sc`` (``ego="replay"``) to ``out.gif``; return its path.

    The abstract scenario is ``sc.abstract`` (a bundled name); frames are :func:`record_replay`'s,
    at :data:`REPLAY_FPS` frames per second, one per policy step, so the GIF plays in real time.

    Raises:
        SpecError: ``sc.abstract`` is not a bundled scenario.
    """
    path, _ = record_replay(sc, Path(out).with_suffix(".gif"))
    return path


__all__ = [
    "CROSSING_FRAME",
    "FRAME_HEIGHT",
    "FRAME_WIDTH",
    "REPLAY_FPS",
    "episode_frames",
    "record_replay",
    "render_replay",
    "run_episode",
    "write_frames",
]
