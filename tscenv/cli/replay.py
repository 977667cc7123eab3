"""``tscenv replay``: watch a concrete scenario in highway-env, every actor on its plan."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from tscenv.arguments import non_negative_int, positive_float
from tscenv.cli.common import pick_scenario
from tscenv.errors import SpecError, TscenvError

if TYPE_CHECKING:
    from tscenv.scenario.concrete import ConcreteScenario

HELP = "replay a concrete scenario in highway-env (every actor on its plan)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv replay``."""
    parser.add_argument("scenario", help="a .json scenario or a .jsonl library")
    parser.add_argument("--index", type=non_negative_int, default=0, help="scenario of a library")
    parser.add_argument(
        "-o",
        "--output",
        "--video",
        required=True,
        help="output .mp4 (needs the video extra) or .gif, or a folder for PNG frames",
    )
    parser.add_argument(
        "--fps", type=positive_float, default=5.0, help="video frames per second (default 5)"
    )
    parser.add_argument(
        "--abstract",
        default=None,
        metavar="YAML",
        help="abstract scenario (bundled name or YAML) the scenes are judged by "
        "(default: the scenario's own, if bundled)",
    )


def run(args: argparse.Namespace) -> int:
    """Record the replay; return 0 if the scene tracker says it realised the scenario, else 1."""
    _check_video_extra(str(args.output))
    sc = pick_scenario(str(args.scenario), args.index, require_actor="ego")
    _check_abstract(args.abstract, sc)
    from tscenv.replay.render import record_replay

    path, info = record_replay(sc, args.output, scenario=args.abstract, fps=args.fps)
    verdict = "success" if info["success"] else "no success"
    print(f"wrote {path}")
    print(
        f"{sc.id}: scene tracker: {verdict} ({info['scenes_reached']} scenes reached"
        f"{', crashed' if info['crashed'] else ''}{', off road' if info['offroad'] else ''})"
    )
    return 0 if info["success"] else 1


def _check_video_extra(output: str) -> None:
    """Check that an ``.mp4`` output can be written.

    Raises:
        TscenvError: It is an ``.mp4`` and the video extra is not installed.
    """
    import importlib.util

    if output.lower().endswith(".mp4") and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise TscenvError(
            f"{output}: writing .mp4 needs the video extra: pip install 'tscenv[video]' "
            "(or write a .gif, or a folder of PNG frames)"
        )


def _check_abstract(abstract: str | None, sc: ConcreteScenario) -> None:
    """Check that the scenes of ``sc`` can be judged: by ``abstract``, else by a bundled one.

    Raises:
        SpecError: No ``abstract`` and the scenario's is not bundled, or a bad ``abstract``.
    """
    from tscenv.data import bundled_names

    if abstract is None and sc.abstract not in bundled_names():
        raise SpecError(
            f"scenario {sc.id!r} is of {sc.abstract!r}, which is not a bundled scenario "
            f"({', '.join(bundled_names())}): pass its abstract scenario with --abstract YAML",
            key="--abstract",
        )
    if abstract is not None:
        from tscenv.replay.scenarios import resolve_spec

        resolve_spec(abstract)  # a bad YAML fails here, before the replay
