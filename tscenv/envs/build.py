"""Make the shipped default libraries: ``python -m tscenv.envs.build [NAME ...] [--check N]``.

Each bundled scenario is enumerated with seed 0 (``tscenv.envs.library.enumerate_library``,
every scenario verified and monitored) up to its size in :data:`SIZES`, or until its classes
run out, and written to ``tscenv/data/libraries/NAME.jsonl.gz`` (gzip, without a time stamp, so the
bytes are reproducible too); ``manifest.json`` records the size, the seed, the SHA-256 of the
JSON Lines text, the YAML's SHA-256 and the versions it was made with. Beside each library,
``NAME.behaviours.txt`` holds every scenario's behaviour digest
(``tscenv.scenario.behaviour.behaviour_digest``, its SHA-256 in the manifest too), so that the
environments split a library without computing its trajectories. The enumeration is
deterministic, so the files are reproducible: ``--check N`` enumerates the first N scenarios of
each again and compares them byte for byte with the shipped files' first N lines (the test suite
runs it), verifies every shipped scenario with the independent verifier and the scene monitor,
and recomputes the behaviour digests.
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import json
import platform
import sys
from collections.abc import Sequence

from tscenv import __version__
from tscenv.data import bundled_names, bundled_scenario
from tscenv.envs.library import (
    SEED,
    behaviours_path,
    enumerate_library,
    manifest,
    shipped_library,
    shipped_path,
    shipped_text,
)
from tscenv.scenario.behaviour import behaviour_digests as digests_of
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import atomic_write, atomic_write_bytes, dumps_scenario

SIZES = {"overtake": 500, "left_turn": 300, "right_turn": 300, "parking": 300}
""" Scenarios per shipped library (fewer where the scenario has fewer classes) """


def build(names: Sequence[str]) -> dict[str, dict[str, object]]:
    """Enumerate and write the shipped libraries of ``names``; return the new manifest."""
    from tscenv.solve.solver import z3_version

    entries = manifest()
    for name in names:
        yaml_path = bundled_scenario(name)
        size = SIZES.get(name, 200)
        scenarios = enumerate_library(yaml_path, size, SEED, progress=True, fewer=True)
        text = "".join(dumps_scenario(sc) + "\n" for sc in scenarios)
        path = shipped_path(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, gzip.compress(text.encode("utf-8"), mtime=0))
        entries[name] = {
            "size": len(scenarios),
            "seed": SEED,
            "sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
            "yaml_sha256": hashlib.sha256(yaml_path.read_bytes()).hexdigest(),
            "tscenv": __version__,
            "z3": z3_version(),
            "python": platform.python_version(),
        }
        entries[name].update(write_behaviours(name, scenarios))
        # The manifest after each library: an interrupted build leaves every file it wrote
        # described (a library written without its manifest entry would fail its digest).
        folder = shipped_path("manifest").parent
        atomic_write(folder / "manifest.json", json.dumps(entries, indent=1, sort_keys=True) + "\n")
        print(f"{name}: {len(scenarios)} scenarios -> {path}", file=sys.stderr)
    return entries


def behaviour_digests(name: str, scenarios: Sequence[ConcreteScenario]) -> list[str]:
    """Each scenario's behaviour digest, with the named quantities of bundled scenario ``name``."""
    from tscenv.spec.loader import load_scenario

    return digests_of(scenarios, load_scenario(bundled_scenario(name)).quantities)


def write_behaviours(name: str, scenarios: Sequence[ConcreteScenario]) -> dict[str, str]:
    """Write the behaviour digests of a library beside it; return its manifest entry's keys."""
    data = "".join(d + "\n" for d in behaviour_digests(name, scenarios)).encode("ascii")
    atomic_write_bytes(behaviours_path(name), data)
    return {"behaviours_sha256": hashlib.sha256(data).hexdigest()}


def check(names: Sequence[str], n: int) -> list[str]:
    """Return the problems of the shipped libraries of ``names`` (none: an empty list).

    A library whose first ``n`` scenarios differ from a new enumeration's, or that holds a
    scenario the verifier or the scene monitor rejects, is a problem.
    """
    from tscenv.spec.loader import load_scenario
    from tscenv.verify import accepts

    problems = []
    for name in names:
        lines = shipped_text(name).splitlines(keepends=True)
        k = min(n, len(lines))
        again = enumerate_library(bundled_scenario(name), k, SEED)
        if [dumps_scenario(sc) + "\n" for sc in again] != lines[:k]:
            problems.append(f"{name}: the first {k} scenarios differ from a new enumeration")
        spec = load_scenario(bundled_scenario(name))
        library = shipped_library(name)
        for sc in library:
            if not accepts(spec, sc):
                problems.append(f"{name}: {sc.id} fails the verifier or the scene monitor")
        if library.behaviour_digests != tuple(behaviour_digests(name, library)):
            problems.append(f"{name}: the recorded behaviour digests differ from the scenarios'")
    return problems


def main(argv: list[str] | None = None) -> int:
    """Run the command (module doc)."""
    parser = argparse.ArgumentParser(prog="python -m tscenv.envs.build", description=__doc__)
    parser.add_argument("names", nargs="*", help="bundled scenarios (default: all)")
    parser.add_argument(
        "--check",
        type=int,
        default=None,
        metavar="N",
        help="do not write: compare the first N scenarios with a new enumeration",
    )
    args = parser.parse_args(argv)
    names = args.names or list(bundled_names())
    unknown = sorted(set(names) - set(bundled_names()))
    if unknown:
        parser.error(f"not bundled: {', '.join(unknown)}; bundled: {', '.join(bundled_names())}")
    if args.check is not None:
        problems = check(names, args.check)
        for p in problems:
            print(p, file=sys.stderr)
        print("ok" if not problems else f"{len(problems)} problem(s)")
        return 1 if problems else 0
    build(names)
    return 0


if __name__ == "__main__":
    sys.exit(main())
