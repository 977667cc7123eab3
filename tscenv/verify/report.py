"""What the verifier found: violation records, per-scenario and library reports with margins."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

KeyCheck = Literal["", "labels", "full"]
""" Which class-key checks ran on a scenario: none, the heading labels and driving directions
(no spec), or everything, the key recomputed from the trajectory (``tscenv.verify.keys``) """

KEY_CHECK_LABELS = {
    "labels": "heading labels and driving directions canonical, motions distinct; no spec",
    "full": "labels, scene split, feature values and key recomputed, keys distinct",
}
""" How the summary names each level of key checks """

RATIO_LABELS = {
    "speed": "speed / v_max",
    "heading": "|heading - centre| / eta (eta > 0 only)",
    "curvature": "|curvature| / (tan(max_steering) / L)",
    "lateral_acceleration": "|lateral acc| / a_lat_max",
    "acceleration": "d(speed)/dt / a_max or a_min",
}
""" How the summary names each margin ratio """

LIBRARY_SCOPE = "library"
""" The ``scope`` of a record failure that concerns the library as a whole, not one scenario """


@dataclass(frozen=True, slots=True, kw_only=True)
class Violation:
    """One failed check, summarised over the samples of one actor, slice and quantity.

    ``time`` is the first sample that broke the limit, ``value`` the worst one on the slice.

    Quantities: ``speed``, ``heading``, ``direction`` (motion opposite to the reverse flag),
    ``curvature``, ``lateral_acceleration``, ``acceleration`` (d(speed)/dt against a_max when
    speeding up, a_min when braking), ``continuity_c0`` [m], ``continuity_c1`` [m/s],
    ``direction_flip`` (reverse flag changed at boundary speed ``value``), ``standstill_turn``
    (heading changed while stopped [rad]), ``static_motion`` [m], ``overlap`` (penetration
    depth of two bodies [m], the second actor in ``other``) and, with a spec, ``heading_spec``
    (|heading - centre| of the spec's interval against its deviation plus the encoding's slack,
    ``tscenv.verify.conformance``). Angles are in radians.
    """

    actor: str
    """ Actor name """
    slice: int
    """ 0-based slice (for a boundary check: the slice that starts there) """
    time: float
    """ Time of the first sample that broke the limit [s] """
    quantity: str
    """ What was checked """
    value: float
    """ The worst value found on the slice, in SI units """
    limit: float
    """ The limit it broke, same unit """
    other: str = ""
    """ The second actor of an ``overlap`` """
    count: int = 1
    """ How many samples of this slice broke the limit """

    def to_json_dict(self) -> dict[str, Any]:
        """Return the violation as a JSON object."""
        return asdict(self)


@dataclass(frozen=True, slots=True, kw_only=True)
class KeyFailure:
    """A failed class-key check: the key, or a label it is made of, is not what the motion gives.

    Checks: ``heading_label`` (a slice's heading interval is not the canonical one, or not one of
    the actor's set), ``direction`` (a reverse slice that does not move), ``scene_split``
    (``scene_of_slice`` is not the earliest valid split), ``feature`` (a recorded feature value
    differs from its recomputation, or lies on a bin edge), ``class_key`` (the recorded key is
    not the recomputed one), ``duplicate_key`` and ``duplicate_motion`` (the scenario repeats
    the scenario ``other``), ``key_input`` (the spec and the scenario do not fit together).
    """

    check: str
    """ What was checked (class doc) """
    message: str
    """ What was found, for a person """
    actor: str = ""
    """ The actor concerned, if one """
    slice: int | None = None
    """ The 0-based slice concerned, if one """
    other: str = ""
    """ The id of the scenario a duplicate repeats """

    def to_json_dict(self) -> dict[str, Any]:
        """Return the failure as a JSON object."""
        return asdict(self)


@dataclass(frozen=True, slots=True, kw_only=True)
class RecordFailure:
    """A failed check of what a library records beside its trajectories (``tscenv.verify.records``).

    Checks: ``empty`` (an input holds no scenario), ``duplicate_id`` and ``duplicate_record``
    (the scenario repeats the id, or the whole record, of the one at ``other``), ``road`` (no
    road, or a record that is not the road it describes), ``number`` (a number that is not
    finite), ``ego`` (no moving actor ``ego``), ``encoding`` (an invalid encoding field), and,
    with a spec (``tscenv.verify.conformance``), ``spec_actors``, ``spec_params``,
    ``spec_headings``, ``spec_road`` and ``spec_encoding`` (the record differs from the spec).
    """

    check: str
    """ What was checked (class doc) """
    message: str
    """ What was found and how to fix it, for a person """
    actor: str = ""
    """ The actor concerned, if one """
    other: str = ""
    """ Where the record a duplicate repeats is (``lib.jsonl:3``, or its id) """

    def to_json_dict(self) -> dict[str, Any]:
        """Return the failure as a JSON object."""
        return asdict(self)


@dataclass(frozen=True, slots=True, kw_only=True)
class VerifyReport:
    """The result of verifying one concrete scenario."""

    scenario_id: str
    """ The scenario's ``id`` """
    violations: tuple[Violation, ...] = ()
    """ Every failed check, in time order """
    max_ratio: Mapping[str, float] = field(default_factory=dict)
    """ Largest value / limit per quantity over all actors and samples (<= 1 passes) """
    min_gap: float | None = None
    """ Smallest separating-axis gap between two bodies, a lower bound of their distance
    (negative: overlap depth) [m]; None with fewer than two actors or overlap checks off """
    n_samples: int = 0
    """ Samples evaluated per actor (N * samples_per_slice) """
    n_actors: int = 0
    """ Number of actors checked """
    source: str = ""
    """ Where the scenario was read from, if from a file """
    line: int | None = None
    """ Its 1-based line in ``source`` (a library's line; 1 for a ``.json``), if from a file """
    key_check: KeyCheck = ""
    """ Which class-key checks ran (:data:`KeyCheck`) """
    class_key: str | None = None
    """ The class key recomputed from the trajectory (``key_check == "full"``), if it could be """
    key_failures: tuple[KeyFailure, ...] = ()
    """ Every failed class-key check """
    record_failures: tuple[RecordFailure, ...] = ()
    """ Every failed check of the scenario's record (road, numbers, ids, the spec's actors) """

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return not self.violations and not self.key_failures and not self.record_failures

    @property
    def place(self) -> str:
        """Where the scenario was read from, ``lib.jsonl:3`` (empty if not from a file)."""
        if not self.source:
            return ""
        return self.source if self.line is None else f"{self.source}:{self.line}"

    def summary(self, max_violations: int = 20) -> str:
        """Return a human-readable summary: verdict, margins and the first violations."""
        problems = len(self.violations) + len(self.key_failures) + len(self.record_failures)
        verdict = "OK" if self.ok else f"FAILED ({problems} violations)"
        where = f" [{self.place}]" if self.place else ""
        lines = [
            f"scenario {self.scenario_id}{where}: {verdict}; {self.n_actors} actors x "
            f"{self.n_samples} samples"
        ]
        lines += format_margins(self.max_ratio, self.min_gap)
        if self.key_check:
            lines.append(f"class key checks: {KEY_CHECK_LABELS[self.key_check]}")
        lines += _failure_tables(
            [(self.scenario_id, v) for v in self.violations],
            [(self.scenario_id, f) for f in self.key_failures],
            [(self.scenario_id, f) for f in self.record_failures],
            max_violations,
        )
        return "\n".join(lines)

    def to_json_dict(self) -> dict[str, Any]:
        """Return the report as a JSON object."""
        return {
            "scenario_id": self.scenario_id,
            "source": self.source,
            "line": self.line,
            "ok": self.ok,
            "n_actors": self.n_actors,
            "n_samples": self.n_samples,
            "max_ratio": {k: _finite_or_none(v) for k, v in self.max_ratio.items()},
            "min_gap": self.min_gap,
            "violations": [v.to_json_dict() for v in self.violations],
            "key_check": self.key_check,
            "class_key": self.class_key,
            "key_failures": [f.to_json_dict() for f in self.key_failures],
            "record_failures": [f.to_json_dict() for f in self.record_failures],
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class LibraryReport:
    """The results of verifying many scenarios, with the margins over all of them."""

    reports: tuple[VerifyReport, ...] = ()
    """ One report per scenario, in input order """
    failures: tuple[RecordFailure, ...] = ()
    """ Failed checks of the library as a whole (an input without a scenario) """

    @property
    def n_checked(self) -> int:
        """Number of scenarios verified."""
        return len(self.reports)

    @property
    def n_passed(self) -> int:
        """Number of scenarios without violations."""
        return sum(r.ok for r in self.reports)

    @property
    def n_failed(self) -> int:
        """Number of scenarios with at least one violation."""
        return self.n_checked - self.n_passed

    @property
    def ok(self) -> bool:
        """Whether there is a scenario, every one passed and the library has no failure."""
        return bool(self.reports) and not self.failures and all(r.ok for r in self.reports)

    @property
    def failed(self) -> tuple[VerifyReport, ...]:
        """The reports with violations."""
        return tuple(r for r in self.reports if not r.ok)

    @property
    def max_ratio(self) -> dict[str, float]:
        """Largest value / limit per quantity over every scenario."""
        out: dict[str, float] = {}
        for report in self.reports:
            for key, value in report.max_ratio.items():
                out[key] = max(out.get(key, 0.0), value)
        return out

    @property
    def min_gap(self) -> float | None:
        """Smallest gap between two bodies over every scenario [m]."""
        values = [r.min_gap for r in self.reports if r.min_gap is not None]
        return min(values) if values else None

    def summary(self, max_violations: int = 20) -> str:
        """Return counts, margins over the library and the first violations as a table."""
        samples = sum(r.n_samples * r.n_actors for r in self.reports)
        lines = [
            f"checked {self.n_checked} scenarios ({samples} actor samples): "
            f"{self.n_passed} passed, {self.n_failed} failed"
        ]
        if self.reports:
            lines += format_margins(self.max_ratio, self.min_gap)
        lines += self._key_verdicts()
        lines += _failure_tables(*self._failure_rows(), max_violations)
        # With no scenario and no library failure every table above is empty.
        if not self.reports and not self.failures:
            lines.append("no scenario was checked: the library is empty or could not be read")
        return "\n".join(lines)

    def _failure_rows(
        self,
    ) -> tuple[
        list[tuple[str, Violation]], list[tuple[str, KeyFailure]], list[tuple[str, RecordFailure]]
    ]:
        """Return every violation, class-key and record failure, by scenario id (or scope)."""
        violations = [(r.scenario_id, v) for r in self.failed for v in r.violations]
        key_failures = [(r.scenario_id, f) for r in self.reports for f in r.key_failures]
        records = [(LIBRARY_SCOPE, f) for f in self.failures]
        records += [(r.scenario_id, f) for r in self.reports for f in r.record_failures]
        return violations, key_failures, records

    def _key_verdicts(self) -> list[str]:
        """One line per level of class-key checks that ran: how many scenarios, and the verdict."""
        lines = []
        for level, label in KEY_CHECK_LABELS.items():
            checked = [r for r in self.reports if r.key_check == level]
            if checked:
                failed = sum(bool(r.key_failures) for r in checked)
                verdict = "PASS" if not failed else f"FAIL ({failed} scenario(s))"
                lines.append(f"class keys of {len(checked)} scenarios ({label}): {verdict}")
        return lines

    def to_json_dict(self) -> dict[str, Any]:
        """Return the library report as a JSON object."""
        return {
            "n_checked": self.n_checked,
            "n_passed": self.n_passed,
            "n_failed": self.n_failed,
            "ok": self.ok,
            "max_ratio": {k: _finite_or_none(v) for k, v in self.max_ratio.items()},
            "min_gap": self.min_gap,
            "key_failures": sum(len(r.key_failures) for r in self.reports),
            "record_failures": sum(len(r.record_failures) for r in self.reports),
            "library_failures": [f.to_json_dict() for f in self.failures],
            "reports": [r.to_json_dict() for r in self.reports],
        }


def _failure_tables(
    violations: Sequence[tuple[str, Violation]],
    key_failures: Sequence[tuple[str, KeyFailure]],
    records: Sequence[tuple[str, RecordFailure]],
    max_rows: int,
) -> list[str]:
    """Return the violation, class-key and record tables of a summary, each only if it has rows."""
    tables = []
    if violations:
        tables.append(format_violations(violations, max_rows))
    if key_failures:
        tables.append(format_key_failures(key_failures, max_rows))
    if records:
        tables.append(format_record_failures(records, max_rows))
    return tables


def format_margins(max_ratio: Mapping[str, float], min_gap: float | None) -> list[str]:
    """Return the margin lines of a summary."""
    lines = ["margins (largest value / limit; <= 1 passes):"]
    for key, label in RATIO_LABELS.items():
        if key in max_ratio:
            lines.append(f"  {label:<42} {max_ratio[key]:.6g}")
    if min_gap is not None:
        lines.append(f"  {'smallest gap between bodies [m]':<42} {min_gap:.6g}")
    return lines


def format_violations(rows: Sequence[tuple[str, Violation]], max_rows: int) -> str:
    """Return the first ``max_rows`` violations as a text table."""
    header = ("scenario", "actor", "slice", "t [s]", "quantity", "value", "limit", "samples")
    table = [header]
    for scenario_id, v in rows[: max(max_rows, 0)]:
        actor = f"{v.actor}/{v.other}" if v.other else v.actor
        table.append(
            (
                scenario_id,
                actor,
                str(v.slice),
                f"{v.time:.6g}",
                v.quantity,
                f"{v.value:.6g}",
                f"{v.limit:.6g}",
                str(v.count),
            )
        )
    widths = [max(len(row[c]) for row in table) for c in range(len(header))]
    text = [
        ("  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True))).rstrip()
        for row in table
    ]
    hidden = len(rows) - (len(table) - 1)
    if hidden > 0:
        text.append(f"  ... and {hidden} more violations")
    return "\n".join(["violations:", *text])


def format_key_failures(rows: Sequence[tuple[str, KeyFailure]], max_rows: int) -> str:
    """Return the first ``max_rows`` class-key failures, one per line."""
    text = ["class key failures:"]
    for scenario_id, f in rows[: max(max_rows, 0)]:
        where = [w for w in (f.actor, "" if f.slice is None else f"slice {f.slice}") if w]
        place = f" ({', '.join(where)})" if where else ""
        text.append(f"  {scenario_id}: {f.check}{place}: {f.message}")
    hidden = len(rows) - max(max_rows, 0)
    if hidden > 0:
        text.append(f"  ... and {hidden} more class key failures")
    return "\n".join(text)


def format_record_failures(rows: Sequence[tuple[str, RecordFailure]], max_rows: int) -> str:
    """Return the first ``max_rows`` record failures, one per line, by scenario id (or scope)."""
    text = ["record failures:"]
    for scope, f in rows[: max(max_rows, 0)]:
        place = f" ({f.actor})" if f.actor else ""
        text.append(f"  {scope}: {f.check}{place}: {f.message}")
    hidden = len(rows) - max(max_rows, 0)
    if hidden > 0:
        text.append(f"  ... and {hidden} more record failures")
    return "\n".join(text)


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None
