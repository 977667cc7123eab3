"""Mutations of scenario YAML and of library JSON lines, and a harness that runs the CLI on them.

Shared by ``test_fuzz_specs.py`` and ``test_fuzz_libraries.py``, and runnable on its own to
count failures of any checkout (``python tests/fuzz/fuzz_mutations.py N`` with ``PYTHONPATH``
set to the checkout): every consumer is run in process through ``tscenv.cli.main``, and a run
fails when it raises (a traceback), exits with a code the consumer must not use, takes longer
than its time bound, or writes outside its output folder.
"""

from __future__ import annotations

import contextlib
import copy
import gzip
import io
import json
import os
import random
import re
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "tscenv" / "data" / "scenarios"
LIBRARIES = ROOT / "tscenv" / "data" / "libraries"

SPEC_NAMES = ("overtake", "parking", "left_turn")
""" The scenarios whose YAML is mutated """

SPECIAL_NUMBERS = (
    "1.0e+308", "-1.0e+308", "1e308", ".nan", ".inf", "-.inf", "-1", "0", "-0.0", "1.0e-300",
    "3000000", "1e40", "1.0e+40", "1000000", "99999999999999999999999999999999999999999", "2.5",
    "1.0e+9", "0.001", "-3",
)  # fmt: skip
""" What a number in a YAML file is replaced by """

SWAPPED_VALUES = (
    "[1, 2]", "{a: 1}", "true", "null", "'text'", "[]", "{}", "~", "2020-01-01", "*nowhere",
    "!!python/object/apply:os.system ['true']", "&a [*a]", "[[[[[[[[[[1]]]]]]]]]]", "-", "|",
)  # fmt: skip
""" What a YAML value is replaced by (types swapped, tags, aliases) """

ATOMS = (
    "1e308 * ego.x >= 1e308 * other.x", "speed(ego, 0, 1e308)", "ego.x@1e308 >= 0",
    "in_lane(ego, 99)", "ego.x >= other.x + 1e-320", "ahead_of(ego, ego, 1)", "gapp >= 1",
    " + ".join(["ego.x"] * 200) + " >= 0", "ego.v ≥ 3", "stopped()", "headway(ego, other, -1)",
)  # fmt: skip
""" Atoms injected into a spec """

CHARACTERS = ("\x00", "\x07", "\x1b", "\ufeff", "\u2028", "\t", "\r", "\u202e", "\ud800")
""" Characters injected into a spec (the last one is not even encodable as UTF-8) """

NAME_ATTACKS = (
    "../../escaped", "ABSOLUTE", "a\x00b", "a/b", ".", "..", "x" * 500, "", " ", "-rf",
    "\u202e", "con", "a\nb", "é", "ego/../../x", ".hidden",
)  # fmt: skip
""" Scenario ids, abstract names and actor names an attacker writes (ABSOLUTE: a path) """

JSON_SPECIALS: tuple[Any, ...] = (
    1e308, -1e308, float("nan"), float("inf"), -1, 0, 1e-320, 10**30, 10**400, "text", None,
    True, [], {}, [1e308, 1e308], {"deep": "__DEEP__"}, "__DEEP__", 2.5, -0.0, 10**9,
)  # fmt: skip
""" What a JSON value is replaced by ("__DEEP__": 2000 nested arrays) """

DEEP = "[" * 2000 + "]" * 2000


# --------------------------------------------------------------------------- specs


def spec_bases() -> dict[str, str]:
    """The YAML text of the mutated scenarios, by name."""
    return {name: (SPECS / f"{name}.yaml").read_text(encoding="utf-8") for name in SPEC_NAMES}


def mutate_spec(text: str, rng: random.Random, count: int) -> bytes:
    """Return ``text`` with ``count`` random mutations (module doc), as the bytes of a file."""
    raw: bytes | None = None
    for _ in range(count):
        op = rng.choice(_SPEC_OPS)
        result = op(text, rng)
        if isinstance(result, bytes):
            raw = result
            break
        text = result
    return raw if raw is not None else text.encode("utf-8", errors="surrogatepass")


def _numbers(text: str, rng: random.Random) -> str:
    spans = [m.span() for m in re.finditer(r"(?<![\w.@])-?\d+(?:\.\d+)?(?![\w.])", text)]
    if not spans:
        return text
    a, b = rng.choice(spans)
    return text[:a] + rng.choice(SPECIAL_NUMBERS) + text[b:]


def _lines(text: str) -> list[str]:
    return text.split("\n")


def _delete_line(text: str, rng: random.Random) -> str:
    lines = _lines(text)
    del lines[rng.randrange(len(lines))]
    return "\n".join(lines)


def _duplicate_line(text: str, rng: random.Random) -> str:
    lines = _lines(text)
    k = rng.randrange(len(lines))
    lines[k:k] = [lines[k]] * rng.choice((1, 1, 2, 3000))
    return "\n".join(lines)


def _misspell_key(text: str, rng: random.Random) -> str:
    spans = [m.span(1) for m in re.finditer(r"^\s*(?:- )?([A-Za-z_]\w*):", text, re.M)]
    if not spans:
        return text
    a, b = rng.choice(spans)
    key = list(text[a:b])
    k = rng.randrange(len(key))
    how = rng.randrange(3)
    if how == 0 and len(key) > 1:
        del key[k]
    elif how == 1:
        key.insert(k, rng.choice("aexz_"))
    else:
        key[k] = key[k].upper()
    return text[:a] + "".join(key) + text[b:]


def _swap_type(text: str, rng: random.Random) -> str:
    spans = [m.span(1) for m in re.finditer(r":[ \t]+([^\s#][^\n#]*)", text)]
    if not spans:
        return text
    a, b = rng.choice(spans)
    return text[:a] + rng.choice(SWAPPED_VALUES) + text[b:]


def _nest(text: str, rng: random.Random) -> str:
    spans = [m.span(1) for m in re.finditer(r":[ \t]+([^\s#\[{][^\n#]*)", text)]
    if not spans:
        return text
    a, b = rng.choice(spans)
    depth = rng.choice((5, 50, 2000))
    return text[:a] + "[" * depth + text[a:b] + "]" * depth + text[b:]


def _inject_atom(text: str, rng: random.Random) -> str:
    spans = [m.end() for m in re.finditer(r"^(\s+)- (?=\w+\()", text, re.M)]
    atom = rng.choice(ATOMS)
    if spans:
        at = rng.choice(spans)
        end = text.index("\n", at) if "\n" in text[at:] else len(text)
        return text[:at] + f"'{atom}'" + text[end:]
    return text + f"\nalways:\n  - '{atom}'\n"


def _inject_character(text: str, rng: random.Random) -> str:
    k = rng.randrange(len(text) + 1)
    return text[:k] + rng.choice(CHARACTERS) + text[k:]


def _bytes(text: str, rng: random.Random) -> bytes:
    raw = text.encode("utf-8", errors="surrogatepass")
    k = rng.randrange(len(raw) + 1)
    how = rng.randrange(3)
    if how == 0:
        return raw[:k] + rng.choice((b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x00")) + raw[k:]
    if how == 1:
        return raw[:k]  # truncated
    return raw + b"x: " + b"a" * rng.choice((10, 2_000_000))  # a large file


def _indent(text: str, rng: random.Random) -> str:
    lines = _lines(text)
    k = rng.randrange(len(lines))
    lines[k] = " " * rng.choice((1, 2, 3)) + lines[k] if rng.random() < 0.5 else lines[k].lstrip()
    return "\n".join(lines)


def _alias_bomb(text: str, rng: random.Random) -> str:
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, rng.choice((3, 9))):
        levels.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return text + "\nregions:\n" + "\n".join("  " + line for line in levels) + "\n"


_SPEC_OPS: tuple[Callable[[str, random.Random], str | bytes], ...] = (
    _numbers, _numbers, _numbers, _delete_line, _duplicate_line, _misspell_key, _swap_type,
    _swap_type, _nest, _inject_atom, _inject_atom, _inject_character, _bytes, _indent,
    _alias_bomb,
)  # fmt: skip


# --------------------------------------------------------------------------- libraries


def library_bases() -> list[dict[str, Any]]:
    """Two valid scenarios to mutate: an overtaking and a parking one (with a static actor)."""
    out = []
    for name in ("overtake", "parking"):
        with gzip.open(LIBRARIES / f"{name}.jsonl.gz", "rt", encoding="utf-8") as fh:
            out.append(json.loads(fh.readline()))
    return out


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _paths(item, (*prefix, i))


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for key in path[:-1]:
        data = data[key]
    return data


def mutate_scenario(data: dict[str, Any], rng: random.Random, count: int, root: Path) -> bytes:
    """Return one JSON line: ``data`` with ``count`` mutations; ``ABSOLUTE`` names a path in
    ``root`` (a file written there would have escaped the output folder)."""
    data = copy.deepcopy(data)
    text_ops: list[str] = []
    for _ in range(count):
        how = rng.randrange(9)
        paths = [p for p in _paths(data) if p]
        if how <= 2:  # a value replaced
            path = rng.choice(paths)
            _parent(data, path)[path[-1]] = copy.deepcopy(rng.choice(JSON_SPECIALS))
        elif how == 3:  # a key deleted
            path = rng.choice([p for p in paths if isinstance(p[-1], str)])
            del _parent(data, path)[path[-1]]
        elif how == 4:  # a key added
            dicts = [p for p in _paths(data) if isinstance(_get(data, p), dict)]
            _get(data, rng.choice(dicts))[rng.choice(("zz", "points", "id", ""))] = 1
        elif how == 5:  # the id or the abstract name
            name = rng.choice(NAME_ATTACKS).replace("ABSOLUTE", str(root / "absolute"))
            data[rng.choice(("id", "id", "abstract"))] = name
        elif how == 6 and isinstance(data.get("actors"), dict) and data["actors"]:
            actors = data["actors"]
            old = rng.choice(list(actors))
            new = rng.choice(NAME_ATTACKS).replace("ABSOLUTE", str(root / "absolute"))
            actors[new] = actors.pop(old)
        elif how == 7:  # a text-level mutation
            text_ops.append(rng.choice(("truncate", "garbage", "duplicate", "deep", "nan")))
        else:  # the road made huge
            road = data.get("road")
            if isinstance(road, dict):
                road[rng.choice(("lanes", "bays", "length", "lane_width"))] = rng.choice(
                    (10**9, 1e308, 1e-300, -1, 3_000_000)
                )
    text = json.dumps(data, allow_nan=True).replace('"__DEEP__"', DEEP)
    raw = text.encode("utf-8", errors="surrogatepass")
    for op in text_ops:
        if op == "truncate":
            raw = raw[: rng.randrange(len(raw) + 1)]
        elif op == "garbage":
            k = rng.randrange(len(raw) + 1)
            raw = raw[:k] + rng.choice((b"\xff", b"\x00", b"}", b'"', b"\n{")) + raw[k:]
        elif op == "duplicate":
            raw = raw + b"\n" + raw
        elif op == "deep":
            raw = b'{"format": ' + DEEP.encode() + b"}"
        else:
            raw = re.sub(rb"\d+\.\d+", b"NaN", raw, count=1)
    return raw + b"\n"


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        data = data[key]
    return data


# --------------------------------------------------------------------------- harness


@dataclass
class Run:
    """One consumer on one input."""

    argv: list[str]
    code: int | None
    """ The exit status, or None when main raised """
    seconds: float
    err: str
    error: str = ""
    """ The traceback, when main raised """


@dataclass
class Tally:
    """Runs and failures per consumer."""

    runs: dict[str, int] = field(default_factory=dict)
    failures: list[tuple[str, str]] = field(default_factory=list)
    """ (consumer, what went wrong) """

    def add(self, consumer: str, problem: str | None) -> None:
        self.runs[consumer] = self.runs.get(consumer, 0) + 1
        if problem:
            self.failures.append((consumer, problem))


class _Timeout(BaseException):
    """Raised by the alarm (a BaseException: no ``except Exception`` swallows it)."""


def run_cli(argv: Sequence[str], *, limit: float = 60.0) -> Run:
    """Run ``tscenv.cli.main(argv)`` in process, capturing its output, at most ``limit`` s."""
    from tscenv.cli import main

    out, err = io.StringIO(), io.StringIO()
    armed = [True]

    def alarm(_signum: int, _frame: Any) -> None:
        if armed[0]:
            raise _Timeout(f"over {limit:g} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, limit, 1.0)  # again every second if caught
    start = time.perf_counter()
    code: int | None = None
    error = ""
    try:
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(list(argv))
                except SystemExit as exc:  # argparse
                    code = exc.code if isinstance(exc.code, int) else 2
        finally:
            armed[0] = False
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    except _Timeout as exc:
        error = f"timeout: {exc}"
    except BaseException:  # a traceback: what the harness looks for
        error = traceback.format_exc(limit=-4)
    return Run(list(argv), code, time.perf_counter() - start, err.getvalue(), error)


def problem_of(run: Run, allowed: Sequence[int], source: str, *, line: bool) -> str | None:
    """What is wrong with ``run`` (None: success, or a clean error naming ``source``)."""
    if run.error:
        return run.error.strip().splitlines()[-1]
    if run.code not in allowed:
        return f"exit {run.code}: {run.err.strip()[-300:]}"
    if "Traceback" in run.err:
        return f"traceback on stderr: {run.err[-300:]}"
    if run.code == 2 and "pip install 'tscenv[" in run.err:
        return None  # a missing optional package, reported before any input is read
    if run.code == 2:
        if not run.err.startswith("tscenv"):
            return f"exit 2 without a tscenv message: {run.err[:300]!r}"
        if source not in run.err:
            return f"exit 2 without the file name: {run.err[:300]!r}"
        if line and not re.search(re.escape(source) + r":\d+", run.err) and not _whole_file(run):
            return f"exit 2 without a line: {run.err[:300]!r}"
    return None


def _whole_file(run: Run) -> bool:
    """Errors about the file as a whole, which have no line."""
    whole = ("MAX_SCENARIO_FILE_BYTES", "is empty", "no scenarios", "holds 0 scenarios")
    return any(w in run.err for w in whole)


def outside(root: Path, allowed: set[Path]) -> list[Path]:
    """Files under ``root`` that are not under one of ``allowed``."""
    return [
        p
        for p in root.rglob("*")
        if p.is_file() and not any(p == a or a in p.parents for a in allowed)
    ]


def fuzz_specs(n: int, folder: Path, *, seed: int = 0, solve_every: int = 0) -> Tally:
    """Check ``n`` spec mutants (and solve every ``solve_every``-th that checks); tally them."""
    rng = random.Random(seed)
    bases = spec_bases()
    tally = Tally()
    for k in range(n):
        name = rng.choice(SPEC_NAMES)
        path = folder / f"m{k:04d}.yaml"
        path.write_bytes(mutate_spec(bases[name], rng, rng.choice((1, 1, 2, 3))))
        run = run_cli(["check", str(path)], limit=20)
        tally.add("check", problem_of(run, (0, 2), str(path), line=True))
        if solve_every and run.code == 0 and k % solve_every == 0:
            argv = ["solve", str(path), "-o", str(folder / "out.json"), "--timeout", "1"]
            run = run_cli(argv, limit=120)
            tally.add("solve", problem_of(run, (0, 1, 2, 3), str(path), line=False))
    return tally


LIBRARY_CONSUMERS = ("verify", "stats", "plot", "export-openscenario", "export-commonroad")


def fuzz_libraries(
    n: int, folder: Path, *, seed: int = 0, plot_every: int = 4, progress: bool = False
) -> Tally:
    """Run every library consumer on ``n`` mutated libraries; tally them."""
    rng = random.Random(seed)
    bases = library_bases()
    tally = Tally()
    for k in range(n):
        root = folder / f"l{k:04d}"
        work = root / "work"
        work.mkdir(parents=True)
        base = rng.choice(bases)
        line = mutate_scenario(base, rng, rng.choice((1, 1, 2, 3)), root)
        lines = [json.dumps(bases[0]).encode() + b"\n", line] if rng.random() < 0.3 else [line]
        lib = work / "lib.jsonl"
        lib.write_bytes(b"".join(lines))
        for consumer in LIBRARY_CONSUMERS:
            if consumer == "plot" and k % plot_every:
                continue
            out = work / "out"
            argv = {
                "verify": ["verify", str(lib)],
                "stats": ["stats", str(lib)],
                "plot": ["plot", str(lib), "-o", str(work / "plot.png"), "--index", "0"],
                "export-openscenario": ["export", str(lib), "--to", "openscenario", "-o", str(out)],
                "export-commonroad": ["export", str(lib), "--to", "commonroad", "-o", str(out)],
            }[consumer]
            if progress:
                print(f"library {k} {consumer}", file=sys.stderr, flush=True)
            run = run_cli(argv, limit=60)
            allowed = (0, 1, 2) if consumer == "verify" else (0, 2)
            problem = problem_of(run, allowed, str(lib), line=True)
            escaped = outside(root, {lib, out, work / "plot.png"})
            if escaped and not problem:
                problem = f"wrote outside -o: {[str(p) for p in escaped]}"
            tally.add(consumer, problem)
    return tally


def main(argv: Sequence[str]) -> int:
    """Fuzz the checkout on ``sys.path`` (``N [SEED]``) and print the failures per consumer."""
    import resource
    import tempfile

    # A memory bomb becomes a MemoryError (a failure), not a dead machine.
    memory = int(float(os.environ.get("FUZZ_MEMORY_GB", "6")) * 2**30)
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    n = int(argv[0]) if argv else 50
    seed = int(argv[1]) if len(argv) > 1 else 0
    plot_every = int(argv[2]) if len(argv) > 2 else 4
    with tempfile.TemporaryDirectory() as tmp:
        specs = fuzz_specs(n, Path(tmp), seed=seed, solve_every=10)
        libraries = fuzz_libraries(n, Path(tmp), seed=seed, plot_every=plot_every, progress=True)
    for tally in (specs, libraries):
        for consumer, count in tally.runs.items():
            failed = [p for c, p in tally.failures if c == consumer]
            kinds: dict[str, int] = {}
            for p in failed:
                kinds[category(p)] = kinds.get(category(p), 0) + 1
            print(f"{consumer}: {count} runs, {len(failed)} failures {kinds}")
            for p in sorted(set(failed))[:15]:
                print(f"    {p[:240]}")
    return 0


def category(problem: str) -> str:
    """The kind of a failure: traceback, timeout, exit code, no file, no line, outside -o."""
    for prefix, kind in (
        ("timeout:", "timeout"),
        ("exit 2 without the file", "no file name"),
        ("exit 2 without a line", "no line"),
        ("exit 2 without a tscenv", "no message"),
        ("wrote outside", "outside -o"),
        ("traceback on stderr", "traceback"),
        ("exit ", "exit code"),
    ):
        if problem.startswith(prefix):
            return kind
    return "traceback"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
