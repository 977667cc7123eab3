"""Class keys recomputed from the trajectory alone, and the distinctness of a library.

A scenario's class key (``tscenv.spec.classkey``) is meant to be a function of its motion
(``docs/encoding.md``, class keys): two scenarios with the same motion get the same key, so a
library of distinct keys holds distinct motions. This module recomputes each key from the
control points, with the file layer, the spec and numpy only (no z3, no encoding), and fails a
scenario where anything the key is made of is not what its trajectory gives:

1. the heading labels and reverse flags (``tscenv.verify.labels``; needs only the file);
2. the scene split: the earliest valid one, with each scene's truth on each slice read from the
   conservative bounds (``tscenv.verify.split``, ``tscenv.verify.bounds``);
3. every feature value of the spec's projection (``spec.features()``) and the key built from them.

Every truth is decided with half the key margin mu recorded in the scenario (``key_margin``):
the encoding keeps each condition it reads either true (every row >= 0) or false by at least mu,
and each binned value out of the band of width mu below every bin edge
(``tscenv.verify.features``). A library then passes only if the recomputed keys are pairwise
distinct and no two scenarios have the same motion.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.classkey import class_key
from tscenv.spec.config import EncodingConfig
from tscenv.spec.coverage import Feature
from tscenv.spec.road import Box
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.bounds import ActorBounds, actor_bounds
from tscenv.verify.features import FeatureReader
from tscenv.verify.labels import check_labels
from tscenv.verify.motion import duplicate_motions
from tscenv.verify.records import valid_key_margin
from tscenv.verify.report import KeyCheck, KeyFailure
from tscenv.verify.split import SceneTruth, canonical_split, road_hull


@dataclass(frozen=True, slots=True, kw_only=True)
class KeyReport:
    """The class-key checks of one scenario."""

    scenario_id: str
    """ The scenario's ``id`` """
    check: KeyCheck
    """ ``labels`` (no spec: heading labels and directions only) or ``full`` """
    margin: float
    """ The key margin mu the checks used [m, m/s] """
    failures: tuple[KeyFailure, ...] = ()
    """ Every failed check """
    class_key: str | None = None
    """ The recomputed class key (``full``; None where a part of it could not be computed) """
    features: Mapping[str, Any] = field(default_factory=dict)
    """ The recomputed feature values, in the shapes ``features`` records them """
    scene_of_slice: tuple[str, ...] | None = None
    """ The canonical scene split (``full``; None when no valid split exists) """

    @property
    def ok(self) -> bool:
        """Whether every class-key check passed."""
        return not self.failures


def key_margin(sc: ConcreteScenario, spec: ScenarioSpec | None = None) -> float:
    """The key margin mu: the scenario's ``key_margin``, else the spec's, else the default."""
    recorded: Any = sc.extra.get("key_margin")
    if valid_key_margin(recorded):  # the record check reports any other value
        return float(recorded)
    return (spec.encoding if spec is not None else EncodingConfig()).key_margin


def check_key(
    spec: ScenarioSpec | None,
    sc: ConcreteScenario,
    *,
    features: Sequence[Feature] | None = None,
) -> KeyReport:
    """Recompute the class key of ``sc`` from its trajectory and compare it with the record.

    Without a spec only the heading labels and driving directions are checked (module doc, 1).
    A few milliseconds for the bundled overtaking (N = 20, two actors, degree 2).

    Args:
        spec: The abstract scenario ``sc`` is an instance of, or None.
        sc: The concrete scenario.
        features: The projection the key was made with; ``spec.features()`` if None.

    Returns:
        The report; ``report.ok`` when the recorded labels, split, features and key are the
        recomputed ones.
    """
    margin = key_margin(sc, spec)
    failures = [f for name, traj in sc.actors.items() for f in check_labels(name, traj, margin)]
    if spec is None:
        return KeyReport(scenario_id=sc.id, check="labels", margin=margin, failures=tuple(failures))
    static = {a.name: a.static is not None for a in spec.actors}
    unfit = _unfit(spec, sc, static)
    if unfit:
        return KeyReport(
            scenario_id=sc.id, check="full", margin=margin, failures=(*failures, *unfit)
        )
    features = spec.features() if features is None else features
    return _full_report(spec, sc, static, margin, failures, features)


def _full_report(
    spec: ScenarioSpec,
    sc: ConcreteScenario,
    static: Mapping[str, bool],
    margin: float,
    failures: list[KeyFailure],
    features: Sequence[Feature],
) -> KeyReport:
    """The ``full`` report of a scenario that fits its spec, after the label ``failures``."""
    bounds = {
        name: actor_bounds(sc.actors[name], sc.slice_duration, static=static[name])
        for name in static
    }
    hull = road_hull(spec.road) if spec.on_road else None
    scenes = _canonical_scenes(spec, bounds, margin, hull)
    failures += _split_failures(sc, scenes)
    reader = FeatureReader(spec, sc, bounds, scenes=scenes, margin=margin, hull=hull)
    record, found = _read_features(reader, features)
    failures += found
    key, found = _recomputed_key(sc, features, record)
    failures += found
    return KeyReport(
        scenario_id=sc.id,
        check="full",
        margin=margin,
        failures=tuple(failures),
        class_key=key,
        features=record,
        scene_of_slice=scenes,
    )


def _recomputed_key(
    sc: ConcreteScenario, features: Sequence[Feature], record: Mapping[str, Any]
) -> tuple[str | None, list[KeyFailure]]:
    """The key of ``record`` (None: a feature is unread), and where the recorded one differs."""
    # A scenario that records no class (``tscenv solve``'s) has no key to disagree with; its
    # labels and split are still checked, and its recomputed key still counts for duplicates.
    keyed = bool(sc.class_key or sc.features)
    failures = _record_failures(sc, features, record) if keyed else []
    if len(record) != len(features):
        return None, failures
    key = class_key([(f.kind, f.text) for f in features], record)
    if keyed and key != sc.class_key:
        failures.append(
            KeyFailure(
                check="class_key",
                message=f"recorded {sc.class_key!r}, recomputed {key!r}",
            )
        )
    return key, failures


def _canonical_scenes(
    spec: ScenarioSpec, bounds: Mapping[str, ActorBounds], margin: float, hull: Box | None
) -> tuple[str, ...] | None:
    """The scene of every slice under the canonical split (None: the scenes allow no split)."""
    truth = SceneTruth(bounds, spec.all_regions(), margin=margin, hull=hull)
    split = canonical_split(np.stack([truth.formula(s.formula) for s in spec.scenes], axis=1))
    names = [s.name for s in spec.scenes]
    return None if split is None else tuple(names[j] for j in split)


def _read_features(
    reader: FeatureReader, features: Sequence[Feature]
) -> tuple[dict[str, Any], list[KeyFailure]]:
    """Every feature's recomputed value (those that can be computed), and the failures."""
    record: dict[str, Any] = {}
    failures: list[KeyFailure] = []
    for f in features:
        value, found = reader.value(f)
        failures += found
        if value is not None:
            record[f.text] = value
    return record, failures


def check_library(
    spec: ScenarioSpec | None,
    scenarios: Sequence[ConcreteScenario],
    *,
    features: Sequence[Feature] | None = None,
) -> list[KeyReport]:
    """Run :func:`check_key` on every scenario, then check that the library is distinct.

    A scenario whose recomputed key (with a spec) or whose motion (always) repeats an earlier
    one's gets a ``duplicate_key`` or ``duplicate_motion`` failure naming that one.

    Args:
        spec: The abstract scenario of the library, or None.
        scenarios: The library.
        features: The projection the keys were made with; ``spec.features()`` if None.

    Returns:
        One report per scenario, in order.
    """
    if spec is not None and features is None:
        features = spec.features()
    reports = [check_key(spec, sc, features=features) for sc in scenarios]
    extra: dict[int, list[KeyFailure]] = {}
    if spec is not None:
        _add_duplicate_keys(extra, reports, scenarios)
    for i, j in duplicate_motions(scenarios):
        other = scenarios[i].id
        extra.setdefault(j, []).append(
            KeyFailure(
                check="duplicate_motion",
                message=f"the same motion as {other} (every actor's control points, reverse "
                "flags, and headings where it stands)",
                other=other,
            )
        )
    return [
        dataclasses.replace(r, failures=(*r.failures, *extra.get(i, ())))
        for i, r in enumerate(reports)
    ]


def _add_duplicate_keys(
    extra: dict[int, list[KeyFailure]],
    reports: Sequence[KeyReport],
    scenarios: Sequence[ConcreteScenario],
) -> None:
    """Add to ``extra`` a ``duplicate_key`` failure for each report repeating an earlier key."""
    first: dict[str, int] = {}
    for i, r in enumerate(reports):
        if r.class_key is None:
            continue
        if r.class_key in first:
            other = scenarios[first[r.class_key]].id
            extra.setdefault(i, []).append(
                KeyFailure(
                    check="duplicate_key",
                    message=f"the same recomputed class key as {other}",
                    other=other,
                )
            )
        else:
            first[r.class_key] = i


def _unfit(
    spec: ScenarioSpec, sc: ConcreteScenario, static: Mapping[str, bool]
) -> list[KeyFailure]:
    """Failures where the spec and the scenario do not fit together (no key can be computed)."""
    out = []
    missing = [name for name in static if name not in sc.actors]
    unknown = [name for name in sc.actors if name not in static]
    if missing or unknown:
        out.append(
            KeyFailure(
                check="key_input",
                message=f"the spec {spec.name!r} has actors {list(static)}, the scenario "
                f"{list(sc.actors)}",
            )
        )
    return out + _static_mismatches(sc, static)


def _static_mismatches(sc: ConcreteScenario, static: Mapping[str, bool]) -> list[KeyFailure]:
    """Failures for the actors of both that are static in only one of spec and scenario."""
    return [
        KeyFailure(
            check="key_input",
            message="static in the " + ("spec" if is_static else "scenario") + " only",
            actor=name,
        )
        for name, is_static in static.items()
        if name in sc.actors and sc.actors[name].static != is_static
    ]


def _split_failures(sc: ConcreteScenario, scenes: tuple[str, ...] | None) -> list[KeyFailure]:
    """Failures where ``scene_of_slice`` is not the canonical split ``scenes``."""
    if scenes is None:
        return [
            KeyFailure(
                check="scene_split",
                message="no valid scene split: the scenes do not hold in order on the slices "
                "(read with the class key's bounds)",
            )
        ]
    if tuple(sc.scene_of_slice) == scenes:
        return []
    first = next(
        (i for i, (a, b) in enumerate(zip(sc.scene_of_slice, scenes, strict=False)) if a != b),
        min(len(scenes), len(sc.scene_of_slice)),
    )
    recorded = sc.scene_of_slice[first] if first < len(sc.scene_of_slice) else None
    return [
        KeyFailure(
            check="scene_split",
            message=f"scene {recorded!r} recorded, the earliest valid split has {scenes[first]!r}"
            if first < len(scenes)
            else f"{len(sc.scene_of_slice)} scenes recorded for {len(scenes)} slices",
            slice=first,
        )
    ]


def _record_failures(
    sc: ConcreteScenario, features: Sequence[Feature], record: Mapping[str, Any]
) -> list[KeyFailure]:
    """Failures where the recorded ``features`` differ from the recomputed ``record``."""
    out = []
    for f in features:
        if f.text not in record:
            continue
        if f.text not in sc.features:
            out.append(KeyFailure(check="feature", message=f"{f.text}: not recorded"))
        elif sc.features[f.text] != record[f.text]:
            out.append(
                KeyFailure(check="feature", message=_difference(f, sc.features[f.text], record))
            )
    known = {f.text for f in features}
    for text in sc.features:
        if text not in known:
            out.append(
                KeyFailure(
                    check="feature",
                    message=f"{text}: recorded, but not a feature of the spec (made with other "
                    "coverage features?)",
                )
            )
    return out


def _difference(f: Feature, recorded: Any, record: Mapping[str, Any]) -> str:
    """Say where a recorded feature value differs from the recomputed one."""
    value = record[f.text]
    if f.kind in ("scenes", "headings", "reverse", "lanes") and isinstance(recorded, list):
        for k, (a, b) in enumerate(itertools.zip_longest(recorded, value)):
            if a != b:
                where = "boundary" if f.kind == "lanes" else "slice"
                return f"{f.text}: {where} {k}: recorded {a!r}, recomputed {b!r}"
    return f"{f.text}: recorded {recorded!r}, recomputed {value!r}"


__all__ = ["KeyReport", "check_key", "check_library", "key_margin"]
