"""Where a replay env's scenarios come from, and the spec its episodes are judged by.

The configuration keys that select the scenarios (:data:`LIBRARY_KEYS`) name an abstract
scenario (a bundled name or a YAML path: :func:`resolve_spec`) and a library of its concrete
scenarios: given as a list, read from a file, or the default library of a bundled scenario
(which the envs layer, above the solver, provides); ``split`` keeps its train or held-out test
behaviours. :func:`load_library` turns those keys into the :class:`Library` the env draws its
episodes from; :func:`judged_spec` is the spec an episode is judged by under the env's traffic.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tscenv.data import bundled_names, load_named_scenario
from tscenv.errors import SpecError
from tscenv.scenario.behaviour import behaviour_digests, split_digests
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import read_library
from tscenv.scenario.library import Library
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.scene import actors_of, atoms_of

LIBRARY_KEYS = ("scenario", "library", "library_size", "library_seed", "split")
""" The configuration keys that select the scenarios (a change reloads them at the next reset) """

DefaultLibrary = Callable[[str, int | None, int], Library]
""" ``(bundled name, size or None, seed) -> Library``: a bundled scenario's default library """


def resolve_spec(scenario: str | Path) -> ScenarioSpec:
    """Return the abstract scenario of a bundled name or a YAML path (``load_named_scenario``).

    Raises:
        SpecError: Neither a bundled name nor a readable YAML file.
    """
    return load_named_scenario(scenario)


def load_library(config: dict[str, Any], default_library: DefaultLibrary) -> Library:
    """Return the scenarios that the :data:`LIBRARY_KEYS` of ``config`` select.

    Args:
        config: The env's configuration.
        default_library: Makes a bundled scenario's default library, where ``library`` is None.

    Raises:
        SpecError: A given scenario has no moving ego, the scenario is not bundled and no
            library is given, ``split`` is unknown, or no scenario is left.
    """
    library = config["library"]
    scenarios: Library
    if isinstance(library, (list, tuple)):
        scenarios = _given_library(library)
    elif library is not None:
        scenarios = Library.of(read_library(library, require_actor="ego"))
    else:
        scenarios = _bundled_library(config, default_library)
    split = config["split"]
    if split is not None:
        scenarios = _split(scenarios, split, config["scenario"])
    if not scenarios:
        raise SpecError(
            f"no scenarios in the library{f' for split {split!r}' if split else ''}; "
            "a held-out split needs a library of at least two behaviours: raise "
            "library_size or sample more (`tscenv sample -n N`)",
            key="library",
        )
    return scenarios


def _bundled_library(config: dict[str, Any], default_library: DefaultLibrary) -> Library:
    """The default library of the bundled scenario that ``config`` names."""
    name = str(config["scenario"])
    if name not in bundled_names():
        raise SpecError(
            f"scenario {config['scenario']!r} is not bundled: pass library=PATH "
            f"(e.g. from `tscenv sample`)",
            key="library",
        )
    size = config["library_size"]
    return default_library(name, None if size is None else int(size), int(config["library_seed"]))


def judged_spec(spec: ScenarioSpec, traffic: str) -> ScenarioSpec:
    """The spec an episode is judged by: with reactive traffic, no ``always`` of traffic alone.

    A reactive car leaves its plan to yield to the ego (slower than planned, later into its
    scenes), so what the plan promised about traffic alone, ``speed(other, 8, 25)`` say, is no
    longer the ego's to keep; the formulas that mention the ego, and every scene, still count.
    """
    if traffic != "reactive":
        return spec
    kept = tuple(f for f in spec.always if any("ego" in actors_of(atom) for atom in atoms_of(f)))
    return spec if kept == spec.always else dataclasses.replace(spec, always=kept)


def _given_library(library: list[ConcreteScenario] | tuple[ConcreteScenario, ...]) -> Library:
    """The library of the given scenarios, each of which must have a moving ego.

    Raises:
        SpecError: A scenario has no moving actor named ``ego``.
    """
    scenarios = Library.of(library)
    for sc in scenarios:
        ego = sc.actors.get("ego")
        if ego is None or ego.static:
            raise SpecError(
                f"scenario {sc.id!r} has no moving actor named 'ego' (its actors: "
                f"{', '.join(sc.actors)}): the agent drives the ego",
                key="library",
            )
    return scenarios


def _split(scenarios: Library, split: str, scenario: Any) -> Library:
    """The scenarios of ``split`` (``tscenv.scenario.behaviour.split_library``).

    From the library's recorded behaviour digests if it has them (the shipped libraries do),
    else from its trajectories.

    Raises:
        SpecError: ``split`` is neither ``train`` nor ``test``.
    """
    if split not in ("train", "test"):
        raise SpecError(f"split must be 'train' or 'test', got {split!r}", key="split")
    digests = scenarios.behaviour_digests
    if digests is None:
        digests = tuple(behaviour_digests(scenarios, resolve_spec(scenario).quantities))
    splits = split_digests(digests)
    return scenarios.select(k for k, s in enumerate(splits) if s == split)


__all__ = ["LIBRARY_KEYS", "DefaultLibrary", "judged_spec", "load_library", "resolve_spec"]
