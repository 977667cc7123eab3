"""Entry points of the verifier: one scenario, or a library of them."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Sequence

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import iter_numbered
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.config import VerifyConfig
from tscenv.verify.conformance import spec_intervals, spec_params
from tscenv.verify.dynamics import (
    check_actor,
    check_c2,
    check_spec_headings,
    check_steering_rate,
)
from tscenv.verify.keys import check_library
from tscenv.verify.overlap import check_overlaps
from tscenv.verify.records import empty_input, with_record_checks
from tscenv.verify.report import LibraryReport, RecordFailure, VerifyReport, Violation
from tscenv.verify.sampling import ActorSamples, sample_actor


def verify_scenario(
    sc: ConcreteScenario,
    config: VerifyConfig | None = None,
    *,
    source: str = "",
    line: int | None = None,
    spec: ScenarioSpec | None = None,
) -> VerifyReport:
    """Check every actor's trajectory against the single-track model and every pair for overlap.

    With ``spec``, an actor the spec names is checked with the spec's vehicle parameters, not the
    recorded ones, its headings also against the spec's intervals plus the encoding's slack
    (``tscenv.verify.conformance``), and the spec's C2 continuity and steering-rate bound apply
    beside any the scenario records. Whether the record matches the spec is a record check
    (:func:`tscenv.verify.records.with_record_checks`).

    Args:
        sc: The scenario.
        config: Sampling density and tolerances (default ``VerifyConfig()``).
        source: Where the scenario came from, for the report.
        line: Its line in ``source``, for the report.
        spec: The abstract scenario ``sc`` is an instance of, or None.

    Returns:
        The report; ``report.ok`` is true when no check failed.
    """
    config = config or VerifyConfig()
    m = config.samples_per_slice
    actors = [_sample(name, sc, m, spec) for name in sc.actors]
    violations: list[Violation] = []
    max_ratio: dict[str, float] = {}
    c2, rate_limit = _smoothness(sc, spec)
    for samples in actors:
        result = check_actor(samples, config)
        violations += result.violations
        if not samples.static:
            violations += _moving_checks(samples, sc, spec, c2, rate_limit, config, max_ratio)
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
        line=line,
    )


def _smoothness(sc: ConcreteScenario, spec: ScenarioSpec | None) -> tuple[bool, float | None]:
    """Whether C2 continuity applies, and the least steering-rate bound [rad/s] if any.

    Both from what ``sc`` records and from what ``spec`` asks.
    """
    c2 = sc.extra.get("continuity") == "C2"
    rate_limits = [math.radians(float(sc.extra["steering_rate_max_deg"]))] if _rate(sc) else []
    if spec is not None:
        c2 = c2 or spec.encoding.continuity == "C2"
        if spec.encoding.steering_rate_max is not None:
            rate_limits.append(spec.encoding.steering_rate_max)
    return c2, min(rate_limits) if rate_limits else None


def _moving_checks(
    samples: ActorSamples,
    sc: ConcreteScenario,
    spec: ScenarioSpec | None,
    c2: bool,
    rate_limit: float | None,
    config: VerifyConfig,
    max_ratio: dict[str, float],
) -> list[Violation]:
    """The checks of a moving actor beyond the single-track model's (``max_ratio`` updated)."""
    violations: list[Violation] = []
    if c2:
        violations += check_c2(samples, config)
    if rate_limit is not None:
        found, ratio = check_steering_rate(samples, rate_limit, sc.slice_duration, config)
        violations += found
        max_ratio["steering_rate"] = max(max_ratio.get("steering_rate", 0.0), ratio)
    if spec is not None:
        actor = next((a for a in spec.moving if a.name == samples.name), None)
        if actor is not None:
            interval = spec_intervals(actor, sc.actors[samples.name])
            violations += check_spec_headings(samples, interval, config)
    return violations


def _sample(name: str, sc: ConcreteScenario, m: int, spec: ScenarioSpec | None) -> ActorSamples:
    """Sample actor ``name``, with the spec's parameters if ``spec`` names it."""
    traj = sc.actors[name]
    samples = sample_actor(name, traj, sc.slice_duration, m)
    if spec is None:
        return samples
    return dataclasses.replace(samples, params=spec_params(spec, name, traj))


def _rate(sc: ConcreteScenario) -> bool:
    """Whether ``sc`` records a usable steering-rate bound (an invalid one is a record failure)."""
    rate = sc.extra.get("steering_rate_max_deg")
    return isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate > 0


def verify_library(
    items: Iterable[ConcreteScenario | str | os.PathLike[str]] | str | os.PathLike[str],
    config: VerifyConfig | None = None,
    *,
    allow_truncated_tail: bool = False,
    spec: ScenarioSpec | None = None,
    keys: bool = True,
) -> LibraryReport:
    """Verify scenarios given as objects or as files (``.json``: one scenario; else JSON Lines).

    Every scenario gets :func:`verify_scenario` and the record checks
    (``tscenv.verify.records``: roads, finite numbers, unique ids, the ego or, with ``spec``, the
    spec's actors, parameters and road); with ``keys`` the library's class keys are checked as
    well (:func:`with_key_checks`): with ``spec`` every key is recomputed from its trajectory,
    without it the heading labels, driving directions and distinct motions are. A file without
    a scenario, or no scenario at all, fails the library.

    Raises:
        FormatError: A file is not valid ``tscenv.concrete/1``.
        OSError: A file cannot be read.
    """
    if isinstance(items, (str, os.PathLike)):
        items = [items]
    reports = []
    scenarios: list[ConcreteScenario] = []
    failures: list[RecordFailure] = []
    for item in items:
        if isinstance(item, ConcreteScenario):
            reports.append(verify_scenario(item, config, spec=spec))
            scenarios.append(item)
            continue
        numbered = load_numbered(item, allow_truncated_tail=allow_truncated_tail)
        if not numbered:
            failures.append(empty_input(str(item)))
        for line, sc in numbered:
            reports.append(verify_scenario(sc, config, source=str(item), line=line, spec=spec))
            scenarios.append(sc)
    if keys:
        reports = with_key_checks(reports, scenarios, spec)
    reports = with_record_checks(reports, scenarios, spec)
    return LibraryReport(reports=tuple(reports), failures=tuple(failures))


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
    return [sc for _, sc in load_numbered(path, allow_truncated_tail=allow_truncated_tail)]


def load_numbered(
    path: str | os.PathLike[str], *, allow_truncated_tail: bool = False
) -> list[tuple[int, ConcreteScenario]]:
    """Read a file as :func:`load_scenarios` does, each scenario with its 1-based line."""
    return list(iter_numbered(path, allow_truncated_tail=allow_truncated_tail))
