"""Entry points of the verifier: one scenario, or a library of them."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Sequence

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import iter_scenarios
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.config import VerifyConfig
from tscenv.verify.dynamics import check_actor, check_c2, check_steering_rate
from tscenv.verify.keys import check_library
from tscenv.verify.overlap import check_overlaps
from tscenv.verify.report import LibraryReport, VerifyReport, Violation
from tscenv.verify.sampling import sample_actor


def verify_scenario(
    sc: ConcreteScenario, config: VerifyConfig | None = None, *, source: str = ""
) -> VerifyReport:
    """Check every actor's trajectory against the single-track model and every pair for overlap.

    Args:
        sc: The scenario.
        config: Sampling density and tolerances (default ``VerifyConfig()``).
        source: Where the scenario came from, for the report.

    Returns:
        The report; ``report.ok`` is true when no check failed.
    """
    config = config or VerifyConfig()
    m = config.samples_per_slice
    actors = [sample_actor(name, traj, sc.slice_duration, m) for name, traj in sc.actors.items()]
    violations: list[Violation] = []
    max_ratio: dict[str, float] = {}
    c2 = sc.extra.get("continuity") == "C2"
    rate_deg = sc.extra.get("steering_rate_max_deg")
    rate_limit = math.radians(float(rate_deg)) if rate_deg is not None else None
    for samples in actors:
        result = check_actor(samples, config)
        violations += result.violations
        if c2 and not samples.static:
            violations += check_c2(samples, config)
        if rate_limit is not None and not samples.static:
            found, ratio = check_steering_rate(samples, rate_limit, sc.slice_duration, config)
            violations += found
            max_ratio["steering_rate"] = max(max_ratio.get("steering_rate", 0.0), ratio)
        for key, value in result.max_ratio.items():
            max_ratio[key] = max(max_ratio.get(key, 0.0), value)
    min_gap = None
    if config.check_overlap and len(actors) > 1:
        overlaps, min_gap = check_overlaps(actors, config)
        violations += overlaps
    violations.sort(key=lambda v: (v.time, v.actor, v.other, v.quantity))
    return VerifyReport(
        scenario_id=sc.id,
        violations=tuple(violations),
        max_ratio=max_ratio,
        min_gap=min_gap,
        n_samples=sc.n_slices * m,
        n_actors=len(actors),
        source=source,
    )


def verify_library(
    items: Iterable[ConcreteScenario | str | os.PathLike[str]] | str | os.PathLike[str],
    config: VerifyConfig | None = None,
    *,
    allow_truncated_tail: bool = False,
    spec: ScenarioSpec | None = None,
    keys: bool = True,
) -> LibraryReport:
    """Verify scenarios given as objects or as files (``.json``: one scenario; else JSON Lines).

    Every scenario gets :func:`verify_scenario`; with ``keys`` the library's class keys are
    checked as well (:func:`with_key_checks`): with ``spec`` every key is recomputed from its
    trajectory, without it the heading labels, driving directions and distinct motions are.

    Raises:
        FormatError: A file is not valid ``tscenv.concrete/1``.
        OSError: A file cannot be read.
    """
    if isinstance(items, (str, os.PathLike)):
        items = [items]
    reports = []
    scenarios: list[ConcreteScenario] = []
    for item in items:
        if isinstance(item, ConcreteScenario):
            reports.append(verify_scenario(item, config))
            scenarios.append(item)
            continue
        for sc in load_scenarios(item, allow_truncated_tail=allow_truncated_tail):
            reports.append(verify_scenario(sc, config, source=str(item)))
            scenarios.append(sc)
    if keys:
        reports = with_key_checks(reports, scenarios, spec)
    return LibraryReport(reports=tuple(reports))


def with_key_checks(
    reports: Sequence[VerifyReport],
    scenarios: Sequence[ConcreteScenario],
    spec: ScenarioSpec | None,
) -> list[VerifyReport]:
    """Return ``reports`` (one per scenario, in order) with the library's class-key checks added.

    See ``tscenv.verify.keys``: each scenario's labels (and with ``spec`` its split, features and
    key, recomputed), then the distinctness of the library as a whole.
    """
    return [
        dataclasses.replace(
            report,
            key_check=keyed.check,
            class_key=keyed.class_key,
            key_failures=keyed.failures,
        )
        for report, keyed in zip(reports, check_library(spec, scenarios), strict=True)
    ]


def load_scenarios(
    path: str | os.PathLike[str], *, allow_truncated_tail: bool = False
) -> list[ConcreteScenario]:
    """Read a ``.json`` file (one scenario) or a JSON Lines library (any other name)."""
    return list(iter_scenarios(path, allow_truncated_tail=allow_truncated_tail))
