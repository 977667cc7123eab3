"""The ``tscenv verify`` sub-command: check scenario files, print margins and violations.

The input files are checked as one library. Besides each scenario's dynamics and overlaps, its
class key is checked (``tscenv.verify.keys``): without ``--spec`` its heading labels and driving
directions, and that no two scenarios repeat one motion; with ``--spec`` also the scene split,
every feature value and the class key itself, recomputed from the trajectory, and that the
recomputed keys are pairwise distinct (with the spec's features, or those ``--feature`` names,
as ``tscenv sample --feature`` made the library with). Its record is checked too
(``tscenv.verify.records``): an input without a scenario, a repeated id or line, a missing or
inconsistent road, a number that is not finite, no moving ``ego`` fail the library; with
``--spec`` the trajectories are checked against the spec's vehicle limits and heading intervals
(plus the encoding's documented slack), and every difference between the record and the spec
(actors, parameters, intervals, road, encoding) is named (``tscenv.verify.conformance``).

Exit status: 0 when there is a scenario and every one passes, 1 when any check fails (an empty
input included), 2 when an input cannot be read (the message names the file and line; readable
inputs are still verified and reported).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from tscenv.errors import TscenvError
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import TruncatedLibraryWarning
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.checker import load_numbered, verify_scenario, with_key_checks
from tscenv.verify.config import VerifyConfig
from tscenv.verify.records import empty_input, with_record_checks
from tscenv.verify.report import LibraryReport, RecordFailure, VerifyReport

EXIT_OK = 0
""" There was a scenario, and every one passed """
EXIT_VIOLATION = 1
""" At least one check failed """
EXIT_UNREADABLE = 2
""" An input file (or an argument) could not be used """


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv verify`` to ``parser``.

    Destinations: ``files`` (list of Path), ``samples`` (int), ``json_report`` (Path or None),
    ``max_violations`` (int), ``allow_truncated_tail`` (bool), ``no_overlap`` (bool),
    ``spec`` (Path or None), ``feature`` (list of str or None).
    """
    parser.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="LIBRARY",
        help="scenario files: .json holds one scenario, any other name is a JSON Lines library",
    )
    parser.add_argument(
        "--samples",
        type=int,
        default=VerifyConfig().samples_per_slice,
        help="samples per slice, both ends included (default: %(default)s)",
    )
    parser.add_argument(
        "--json",
        dest="json_report",
        type=Path,
        default=None,
        metavar="REPORT.json",
        help="also write the full report (margins and every violation) as JSON",
    )
    parser.add_argument(
        "--max-violations",
        type=int,
        default=20,
        help="violations to list in the table (default: %(default)s)",
    )
    parser.add_argument(
        "--allow-truncated-tail",
        action="store_true",
        help="skip a cut-off last line of a library (an interrupted run) instead of failing",
    )
    parser.add_argument(
        "--spec",
        type=Path,
        default=None,
        metavar="SCENARIO",
        help="also run the scene monitor (do the scenes of this abstract scenario, a YAML file "
        "or a bundled name, hold in order?) and recompute every class key from its trajectory",
    )
    parser.add_argument(
        "--feature",
        action="append",
        default=None,
        metavar="FEATURE",
        help="a class-key feature the library was made with, repeatable, in place of the spec's "
        "coverage (as for tscenv sample --feature); needs --spec",
    )
    parser.add_argument(
        "--no-overlap",
        action="store_true",
        help="do not check that the actors' bodies stay apart",
    )


class _Refused(Exception):
    """``--samples``, ``--spec`` or ``--feature`` cannot be used (the message says which, why)."""


def _spec(args: argparse.Namespace) -> ScenarioSpec | None:
    """The abstract scenario of ``--spec`` with the features of ``--feature`` (None: no spec).

    Raises:
        _Refused: The spec cannot be read, or the features do not parse or lack the spec.
    """
    spec = None
    if getattr(args, "spec", None) is not None:
        from tscenv.spec.loader import load_scenario

        try:
            spec = load_scenario(args.spec)
        except (TscenvError, OSError) as exc:
            raise _Refused(f"--spec {exc}") from None
    texts = getattr(args, "feature", None)
    if texts:
        if spec is None:
            raise _Refused("--feature needs --spec")
        try:
            spec = with_features(spec, texts)
        except TscenvError as exc:
            raise _Refused(f"--feature {exc}") from None
    return spec


def run(args: argparse.Namespace, *, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run ``tscenv verify`` with parsed ``args``; return the exit status."""
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        config = _config(args)
        spec = _spec(args)
    except _Refused as exc:
        print(f"tscenv verify: error: {exc}", file=err)
        return EXIT_UNREADABLE
    library, unreadable, monitor_failed = _check_files(args, config, spec, out, err)
    _print_verdicts(library, spec, unreadable, monitor_failed, args.max_violations, out)
    if args.json_report is not None and not _write_report(
        args.json_report, library, unreadable, err
    ):
        return EXIT_UNREADABLE
    return _exit_status(library, unreadable, monitor_failed)


def _config(args: argparse.Namespace) -> VerifyConfig:
    """The verifier's configuration from ``--samples`` and ``--no-overlap``.

    Raises:
        _Refused: ``--samples`` is not a valid number of samples.
    """
    try:
        return VerifyConfig(
            samples_per_slice=args.samples, check_overlap=not getattr(args, "no_overlap", False)
        )
    except TscenvError as exc:
        raise _Refused(f"--samples {exc}") from None


def _print_verdicts(
    library: LibraryReport,
    spec: ScenarioSpec | None,
    unreadable: int,
    monitor_failed: int,
    max_violations: int,
    out: TextIO,
) -> None:
    """Print the library's summary, the scene monitor's verdict and the unreadable files."""
    print(library.summary(max_violations=max_violations), file=out)
    if spec is not None:
        print(
            f"scene monitor ({spec.name}): "
            + ("PASS" if not monitor_failed else f"FAIL ({monitor_failed} scenario(s))"),
            file=out,
        )
    if unreadable:
        print(f"{unreadable} input file(s) could not be read", file=out)


def _write_report(path: Path, library: LibraryReport, unreadable: int, err: TextIO) -> bool:
    """Write the library's JSON report to ``path``; False (the error printed) if it cannot."""
    data = library.to_json_dict()
    data["unreadable_files"] = unreadable
    try:
        path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    except OSError as exc:
        print(f"tscenv verify: error: {path}: cannot write: {exc}", file=err)
        return False
    return True


def _exit_status(library: LibraryReport, unreadable: int, monitor_failed: int) -> int:
    """The exit status: an unreadable input, else any violation or monitor failure, else OK."""
    if unreadable:
        return EXIT_UNREADABLE
    return EXIT_OK if library.ok and not monitor_failed else EXIT_VIOLATION


def _check_files(
    args: argparse.Namespace,
    config: VerifyConfig,
    spec: ScenarioSpec | None,
    out: TextIO,
    err: TextIO,
) -> tuple[LibraryReport, int, int]:
    """Verify (and with ``spec`` monitor) every input file as one library.

    Returns:
        The library's report, how many files could not be read and how many scenarios failed
        the scene monitor.
    """
    unreadable = 0
    monitor_failed = 0
    reports: list[VerifyReport] = []
    everything: list[ConcreteScenario] = []
    empty: list[RecordFailure] = []
    for path in args.files:
        numbered = _read(path, getattr(args, "allow_truncated_tail", False), err)
        if numbered is None:
            unreadable += 1
            continue
        if not numbered:
            empty.append(empty_input(str(path)))
        scenarios = [sc for _, sc in numbered]
        reports += [
            verify_scenario(sc, config, source=str(path), line=line, spec=spec)
            for line, sc in numbered
        ]
        everything += scenarios
        if spec is not None:
            monitor_failed += _monitor(spec, scenarios, config.samples_per_slice, out, err)
    # The input files are one library: its class keys and ids are checked across all of them.
    reports = with_record_checks(with_key_checks(reports, everything, spec), everything, spec)
    library = LibraryReport(reports=tuple(reports), failures=tuple(empty))
    return library, unreadable, monitor_failed


def _read(
    path: Path, allow_truncated_tail: bool, err: TextIO
) -> list[tuple[int, ConcreteScenario]] | None:
    """The numbered scenarios of one input file, its warnings printed; None if unreadable."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", TruncatedLibraryWarning)
            numbered = load_numbered(path, allow_truncated_tail=allow_truncated_tail)
    except TscenvError as exc:
        print(f"tscenv verify: error: {exc}", file=err)
        return None
    except OSError as exc:
        print(f"tscenv verify: error: {path}: cannot read: {exc.strerror or exc}", file=err)
        return None
    for warning in caught:
        print(f"tscenv verify: warning: {warning.message}", file=err)
    return numbered


def with_features(spec: ScenarioSpec, texts: Sequence[str]) -> ScenarioSpec:
    """Return ``spec`` with the class-key features ``texts`` as its coverage.

    Raises:
        SpecError: A text is no feature of ``spec``.
    """
    features = tuple(spec.parse_feature(text) for text in texts)
    return dataclasses.replace(spec, coverage=features)


def _monitor(
    spec: ScenarioSpec,
    scenarios: Sequence[ConcreteScenario],
    samples: int,
    out: TextIO,
    err: TextIO,
) -> int:
    """Run the scene monitor on ``scenarios``; print each failure; return how many failed."""
    from tscenv.verify.monitor import monitor_scenario

    failed = 0
    for sc in scenarios:
        try:
            report = monitor_scenario(spec, sc, samples_per_slice=samples)
        except TscenvError as exc:
            print(f"tscenv verify: error: {exc}", file=err)
            failed += 1
            continue
        if not report.ok:
            failed += 1
            print(report.summary(), file=out)
    return failed


def main(argv: list[str] | None = None) -> int:
    """Run the sub-command standalone (``python -m tscenv.verify.command``)."""
    parser = argparse.ArgumentParser(prog="tscenv verify", description=__doc__)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
