"""``tscenv replay``: watch a concrete scenario in highway-env, every actor on its plan."""

from __future__ import annotations

import argparse

from tscenv.arguments import non_negative_int, positive_float
from tscenv.cli.common import pick_scenario
from tscenv.errors import SpecError, TscenvError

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
    import importlib.util

    from tscenv.data import bundled_names

    if (
        str(args.output).lower().endswith(".mp4")
        and importlib.util.find_spec("imageio_ffmpeg") is None
    ):
        raise TscenvError(
            f"{args.output}: writing .mp4 needs the video extra: pip install 'tscenv[video]' "
            "(or write a .gif, or a folder of PNG frames)"
        )
    sc = pick_scenario(str(args.scenario), args.index, require_actor="ego")
    if args.abstract is None and sc.abstract not in bundled_names():
        raise SpecError(
            f"scenario {sc.id!r} is of {sc.abstract!r}, which is not a bundled scenario "
            f"({', '.join(bundled_names())}): pass its abstract scenario with --abstract YAML",
            key="--abstract",
        )
    if args.abstract is not None:
        from tscenv.replay.env import resolve_spec

        resolve_spec(args.abstract)  # a bad YAML fails here, before the replay
    from tscenv.replay.render import record_replay

    path, info = record_replay(sc, args.output, scenario=args.abstract, fps=args.fps)
    verdict = "success" if info["success"] else "no success"
    print(f"wrote {path}")
    print(
        f"{sc.id}: scene tracker: {verdict} ({info['scenes_reached']} scenes reached"
        f"{', crashed' if info['crashed'] else ''}{', off road' if info['offroad'] else ''})"
    )
    return 0 if info["success"] else 1
