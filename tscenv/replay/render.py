"""Render an episode of a TSC environment to PNG frames or an animated GIF, headless.

Rendering uses highway-env's ``rgb_array`` mode with SDL's dummy video driver (set here unless
``SDL_VIDEODRIVER`` is already set), so no display is needed. GIFs are written with Pillow; an
``.mp4`` needs an encoder that tscenv does not require, so any other suffix gets PNG frames in a
folder of that name.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

Frame = NDArray[np.uint8]


def episode_frames(
    env: Any, policy: Any = None, *, seed: int | None = None, scenario_index: int | None = None
) -> list[Frame]:
    """Run one episode and return a frame per policy step (the reset frame first).

    Args:
        env: A TSC environment made with ``render_mode="rgb_array"``.
        policy: An object with ``predict(obs) -> (action, state)``; None: the env's ``IDLE``
            meta-action (index 1) or a zero continuous action (the ego coasts).
        seed: Reset seed.
        scenario_index: Scenario to replay (None: the seed picks).
    """
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    options = None if scenario_index is None else {"scenario_index": scenario_index}
    obs, _ = env.reset(seed=seed, options=options)
    frames = [np.asarray(env.render(), dtype=np.uint8)]
    done = False
    while not done:
        if policy is not None:
            action = policy.predict(obs)[0]
        elif env.action_space.shape == ():
            action = 1
        else:
            action = np.zeros(env.action_space.shape, dtype=np.float32)
        obs, _, terminated, truncated, _ = env.step(action)
        frames.append(np.asarray(env.render(), dtype=np.uint8))
        done = bool(terminated or truncated)
    return frames


def write_frames(frames: list[Frame], out: str | Path, *, fps: float = 5.0) -> Path:
    """Write frames as an animated GIF (``.gif``) or as numbered PNGs in folder ``out``.

    Returns:
        The path written (the GIF, or the folder of PNGs).

    Raises:
        ValueError: No frames.
    """
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write")
    path = Path(out)
    images = [Image.fromarray(f) for f in frames]
    if path.suffix.lower() == ".gif":
        path.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(
            path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
        )
        return path
    folder = path.with_suffix("") if path.suffix else path
    folder.mkdir(parents=True, exist_ok=True)
    for k, image in enumerate(images):
        image.save(folder / f"frame_{k:04d}.png")
    return folder


__all__ = ["episode_frames", "write_frames"]
