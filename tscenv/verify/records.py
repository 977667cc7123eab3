"""What a library records beside its trajectories, checked so that a broken library cannot pass.

Reading checks the format (``tscenv.scenario.io``); a library that reads can still be broken.
These checks fail it, each naming the scenario, its line and how to fix the record:

- ``empty``: an input holds no scenario (nothing checked is nothing passed);
- ``duplicate_id``, ``duplicate_record``: a scenario repeats the id, or the whole record, of an
  earlier one of the library (all input files together), which is named by file and line;
- ``road``: the scenario records no road, or a record that is not the road it describes (a
  field that is not one of its type's, a missing field, regions other than the road's own);
- ``number``: a number in a free-form field (``features``, any field the format does not name)
  that is not finite, as a literal too large for a float (``1e999``) reads;
- ``ego``: without a spec, no moving actor ``ego`` (the vehicle that replays, the environments
  and the exports drive); with one, the spec's actors are required instead
  (``tscenv.verify.conformance``);
- ``encoding``: an invalid ``key_margin``, ``continuity`` or ``steering_rate_max_deg``, which the
  checks would otherwise read as absent.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from tscenv.errors import FormatError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import dumps_scenario
from tscenv.spec.config import MAX_KEY_MARGIN
from tscenv.spec.road import RoadSpec
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.conformance import conformance_failures
from tscenv.verify.report import RecordFailure, VerifyReport

EGO = "ego"
""" The actor a library's consumers drive (replay, environments, exports) """

RESAMPLE = "re-sample the scenario (tscenv sample) or restore the line from the library's source"
""" How to fix a record that tscenv itself never writes """


def empty_input(path: str) -> RecordFailure:
    """The failure of an input that reads but holds no scenario."""
    return RecordFailure(
        check="empty",
        message=f"{path}: holds no scenario (a library has one scenario per line); sample into "
        "it again, or leave it out",
    )


def record_failures(sc: ConcreteScenario, spec: ScenarioSpec | None) -> list[RecordFailure]:
    """The failed checks of one scenario's record (module doc; with ``spec``, its conformance)."""
    out = _road(sc.road)
    out += _numbers(sc)
    out += _encoding(sc.extra)
    if spec is None:
        out += _ego(sc)
    else:
        out += conformance_failures(spec, sc)
    return out


def duplicate_failures(
    scenarios: Sequence[ConcreteScenario], places: Sequence[str]
) -> dict[int, list[RecordFailure]]:
    """By position, the failures of every scenario that repeats an earlier one's id or record.

    Args:
        scenarios: The library, every input file in order.
        places: Where each scenario was read (``lib.jsonl:3``), or its position if not from a file.
    """
    out: dict[int, list[RecordFailure]] = {}
    first_id: dict[str, int] = {}
    first_record: dict[str, int] = {}
    for i, sc in enumerate(scenarios):
        try:
            text = dumps_scenario(sc)
        except FormatError:  # a record tscenv cannot write (a ``number`` failure) repeats none
            text = f"unwritable record {i}"
        if text in first_record:
            j = first_record[text]
            out.setdefault(i, []).append(
                RecordFailure(
                    check="duplicate_record",
                    message=f"the whole record repeats {places[j]} (the same scenario twice); "
                    "remove one of them",
                    other=places[j],
                )
            )
        elif sc.id in first_id:
            j = first_id[sc.id]
            out.setdefault(i, []).append(
                RecordFailure(
                    check="duplicate_id",
                    message=f"id {sc.id!r} is also the id of {places[j]}: ids name scenarios in "
                    "reports, replays and exports and must be unique; give one of them a new id",
                    other=places[j],
                )
            )
        first_id.setdefault(sc.id, i)
        first_record.setdefault(text, i)
    return out


def with_record_checks(
    reports: Sequence[VerifyReport],
    scenarios: Sequence[ConcreteScenario],
    spec: ScenarioSpec | None,
) -> list[VerifyReport]:
    """Return ``reports`` (one per scenario, in order) with the record checks added."""
    places = [r.place or f"scenario {i + 1} ({r.scenario_id})" for i, r in enumerate(reports)]
    duplicates = duplicate_failures(scenarios, places)
    return [
        dataclasses.replace(
            report,
            record_failures=(*record_failures(sc, spec), *duplicates.get(i, ())),
        )
        for i, (report, sc) in enumerate(zip(reports, scenarios, strict=True))
    ]


def _road(road: Mapping[str, Any]) -> list[RecordFailure]:
    if not road:
        return [
            RecordFailure(
                check="road",
                message="the scenario records no road (the field is missing or {}): every "
                "scenario records the road it drives on (type, lanes, lane_width, ...); "
                + RESAMPLE,
            )
        ]
    try:
        canonical = RoadSpec.from_json_dict(road).to_json_dict()
    except FormatError as exc:  # the reader checks this too; kept for scenarios made in code
        return [RecordFailure(check="road", message=f"{exc}; {RESAMPLE}")]
    out = []
    for key in sorted(set(road) | set(canonical)):
        if key not in canonical:
            problem = f"road.{key} is not a field of a {canonical['type']} road"
        elif key not in road:
            problem = f"road.{key} is missing (the reader would take {canonical[key]!r})"
        elif road[key] != canonical[key]:
            shown = "the regions" if key == "regions" else f"road.{key}"
            problem = f"{shown} recorded differ from those of the road the record describes"
        else:
            continue
        out.append(RecordFailure(check="road", message=f"{problem}; {RESAMPLE}"))
    return out


def _numbers(sc: ConcreteScenario) -> list[RecordFailure]:
    """Free-form fields hold finite numbers only (the typed ones are checked on reading)."""
    found: list[str] = []
    _non_finite(sc.features, "features", found)
    for key in sorted(sc.extra):
        _non_finite(sc.extra[key], key, found)
    for name, traj in sc.actors.items():
        for key in sorted(traj.extra):
            _non_finite(traj.extra[key], f"actors.{name}.{key}", found)
        for i, curve in enumerate(traj.slices):
            for key in sorted(curve.extra):
                _non_finite(curve.extra[key], f"actors.{name}.slices[{i}].{key}", found)
    return [
        RecordFailure(
            check="number",
            message=f"{path} is not a finite number (a literal too large for a float, such as "
            f"1e999, reads as infinity); tscenv writes finite numbers only: {RESAMPLE}",
        )
        for path in found
    ]


def _non_finite(value: Any, path: str, found: list[str]) -> None:
    """Append to ``found`` the path of every non-finite float inside ``value`` (iteratively)."""
    stack = [(value, path)]
    while stack:
        item, where = stack.pop()
        if isinstance(item, float) and not math.isfinite(item):
            found.append(where)
        elif isinstance(item, Mapping):
            stack += [(v, f"{where}[{k!r}]") for k, v in reversed(list(item.items()))]
        elif isinstance(item, (list, tuple)):
            stack += [(v, f"{where}[{k}]") for k, v in reversed(list(enumerate(item)))]


def _encoding(extra: Mapping[str, Any]) -> list[RecordFailure]:
    """Failures of the encoding settings the scenario records (each checked where present)."""
    return [
        RecordFailure(check="encoding", message=f"{p} (as tscenv sample records it); {RESAMPLE}")
        for key, valid, p in _ENCODING_RULES
        if key in extra and not valid(extra[key])
    ]


def valid_key_margin(value: Any) -> bool:
    """A key margin is a number in (0, MAX_KEY_MARGIN]."""
    return _is_number(value) and 0 < value <= MAX_KEY_MARGIN


def _valid_continuity(value: Any) -> bool:
    """Continuity is C1 or C2."""
    return value in ("C1", "C2")


def _valid_steering_rate(value: Any) -> bool:
    """A steering rate limit is a positive finite number."""
    return _is_number(value) and math.isfinite(value) and value > 0


_ENCODING_RULES: tuple[tuple[str, Callable[[Any], bool], str], ...] = (
    ("key_margin", valid_key_margin, f"key_margin must be a number in (0, {MAX_KEY_MARGIN:g}] m"),
    ("continuity", _valid_continuity, "continuity must be 'C1' or 'C2'"),
    (
        "steering_rate_max_deg",
        _valid_steering_rate,
        "steering_rate_max_deg must be a positive number [deg/s]",
    ),
)
""" (setting, test, what it must be) of every encoding setting a scenario may record """


def _ego(sc: ConcreteScenario) -> list[RecordFailure]:
    ego = sc.actors.get(EGO)
    if ego is not None and not ego.static:
        return []
    what = f"no actor {EGO!r}" if ego is None else f"a static (parked) {EGO!r}"
    return [
        RecordFailure(
            check="ego",
            message=f"the scenario has {what} (its actors: {', '.join(sc.actors)}): replays, "
            f"environments and exports drive a moving actor named {EGO!r}; name the vehicle "
            "under test ego in the spec, or, if the spec names it otherwise, verify with --spec",
            actor=EGO,
        )
    ]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


__all__ = [
    "EGO",
    "duplicate_failures",
    "empty_input",
    "record_failures",
    "valid_key_margin",
    "with_record_checks",
]
