"""Helpers that several ``tscenv`` sub-commands share: reading a scenario, slices, features."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from tscenv.arguments import non_negative_int, slice_span
from tscenv.errors import FormatError, SpecError

if TYPE_CHECKING:
    from tscenv.scenario.concrete import ConcreteScenario
    from tscenv.spec.coverage import Feature
    from tscenv.spec.scenario import ScenarioSpec


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional ``scenario``: an abstract scenario's YAML file or bundled name."""
    parser.add_argument(
        "scenario", help="abstract scenario: a YAML file, or a bundled name (overtake, ...)"
    )


def add_seed_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--seed``, z3's random seed."""
    parser.add_argument("--seed", type=non_negative_int, default=0, help="z3 random seed")


def add_slices_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """Add ``--slices N|LO..HI`` (read by :func:`with_slices`)."""
    parser.add_argument("--slices", type=slice_span, default=None, metavar="N|LO..HI", help=help)


def pick_scenario(source: str, index: int, *, require_actor: str | None = None) -> ConcreteScenario:
    """The scenario of a ``.json`` file, or the ``index``-th of a library (read up to it).

    Raises:
        FormatError: Unreadable, invalid, or no such index.
    """
    from pathlib import Path

    from tscenv.scenario.io import iter_library, read_scenario

    path = Path(source)
    if not path.is_file():
        what = "no such file" if not path.exists() else "not a file"
        raise FormatError(f"cannot read {source}: {what}")
    if path.suffix.lower() == ".json":
        if index:
            raise FormatError(f"{source} holds one scenario; --index {index} is for a library")
        return read_scenario(path, require_actor=require_actor)
    count = 0
    for sc in iter_library(path, require_actor=require_actor):
        if count == index:
            return sc
        count += 1
    raise FormatError(
        f"{source} holds {count} scenarios; --index {index} is outside "
        + (f"0..{count - 1}" if count else "an empty library")
    )


def with_slices(
    spec: ScenarioSpec, span: tuple[int, int] | None
) -> tuple[ScenarioSpec, int | None]:
    """The spec and the fixed N of ``--slices N``, or the spec trying ``--slices LO..HI``."""
    import dataclasses

    if span is None:
        return spec, None
    lo, hi = span
    if lo == hi:
        return spec, lo
    try:
        time = dataclasses.replace(spec.time, min_slices=lo, max_slices=hi)
    except SpecError as exc:
        raise SpecError(exc.message, key="--slices") from None
    return dataclasses.replace(spec, time=time), None


def parse_features(spec: ScenarioSpec, texts: Sequence[str] | None) -> tuple[Feature, ...] | None:
    """The class-key features of ``--feature`` (None when there are none: the spec's own).

    Raises:
        SpecError: Too many features, or one that does not parse (named by ``--feature``).
    """
    from tscenv.spec.limits import MAX_FEATURES, over_limit

    if not texts:
        return None
    if len(texts) > MAX_FEATURES:
        raise SpecError(
            over_limit(f"{len(texts)} features", MAX_FEATURES, "MAX_FEATURES"), key="--feature"
        )
    out = []
    for text in texts:
        try:
            out.append(spec.parse_feature(text))
        except SpecError as exc:
            raise SpecError(exc.message, key="--feature") from None
    return tuple(out)


def plural(count: int, one: str, many: str | None = None) -> str:
    """``one`` for a count of 1, else ``many`` (``one + 's'`` if None)."""
    return one if count == 1 else (many if many is not None else one + "s")


def spans(values: Sequence[int]) -> str:
    """Slice counts as people write them: ``3..6, 8`` for 3, 4, 5, 6, 8."""
    runs: list[list[int]] = []
    for v in values:
        if runs and v == runs[-1][1] + 1:
            runs[-1][1] = v
        else:
            runs.append([v, v])
    return ", ".join(f"{a}" if a == b else f"{a}..{b}" for a, b in runs)


def check_agent(agent: str, scenario: str) -> None:
    """An agent that ``sweep --agent`` can play: a baseline, or a model file with the rl extra.

    Raises:
        TscenvError: Unknown agent, no such model file, or stable-baselines3 missing.
    """
    import warnings

    from tscenv.evaluation.policy import agent_registry
    from tscenv.replay.scenarios import resolve_spec

    agents = agent_registry()
    agents.env_overrides(agent, resolve_spec(scenario))  # unknown name or no such file
    if agents.is_model(agent):
        agents.require_rl()
        print(f"tscenv: warning: {agents.model_warning(agent)}", file=sys.stderr)
        warnings.simplefilter("ignore", agents.UntrustedModelWarning)  # said once, here


__all__ = [
    "check_agent",
    "parse_features",
    "pick_scenario",
    "plural",
    "spans",
    "with_slices",
]
