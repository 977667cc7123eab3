"""The enumerator's first check in steps against a guided one: a proposal, measured.

Run: ``python -m benchmarks.first_check [--seeds 3] [--quick]``.

``tscenv sample`` makes its first check in steps (``Enumerator._first_check``): the scenario's
constraints alone, then its canonical labels and split, then the class key's definitions, each
check starting from the last one's state. The **guided** variant measured beside it checks the
scenario's constraints alone as well, then adds the labels and the definitions together and
checks them with every control point held at that first model's value (one assumption per
coordinate: z3 has only the labels, the auxiliary reals and the definitions' Booleans to find);
when that is UNSAT (the first model lies where the canonical labels leave a margin), it checks
again with nothing held. Both are complete and their SAT answers are models of the same
constraints, but not the same models: the guided variant would change every library, the shipped
ones and what is measured on them included, so it is not the enumerator's (the closing note of
2026-12-25 asks whether to make it so).

For each bundled scenario and seed, both run on fresh solvers in turn (the steps are the
enumerator's own first check); reported are z3's resource units (deterministic: the same on every
machine and load) and seconds of each, the encoding included, the guided one's
path (``held`` or ``held, then free``), and the medians of steps / guided. Writes
``benchmarks/results/first_check.json``.
"""

from __future__ import annotations

import argparse
import re
import time
from typing import Any

import z3

from benchmarks.common import median, write_json
from tscenv.data import bundled_names, bundled_scenario
from tscenv.encoding.features import FeatureEncoding
from tscenv.encoding.scenario import ScenarioEncoding
from tscenv.solve.enumerate import Enumerator
from tscenv.solve.scenario import slice_range
from tscenv.solve.solver import make_solver, rlimit_count
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec

CONTROL_POINT = re.compile(r"\.p\d+\.[xy]$")
""" The names of the control points' coordinates (``actor.sK.pJ.x``) """


def first_check(spec: ScenarioSpec, seed: int, *, guided: bool) -> dict[str, Any]:
    """One first check, in steps or guided (module doc): its answer, work, time and path.

    In steps it is the enumerator's own (``Enumerator.open``); the time includes the encoding.
    """
    start = time.perf_counter()
    if not guided:
        enumerator = Enumerator(spec, config=SolverConfig(seed=seed))
        enumerator.open()
        _, _, solver = enumerator._open()  # the solver its first check left
        answer, path = z3.sat, "steps"
    else:
        enc = ScenarioEncoding(spec, slice_range(spec)[0], canonical=False)
        solver = make_solver(enc, SolverConfig(seed=seed))
        solver.add(*enc.assertions())
        solver.push()  # as the enumerator does: its later clauses come in scopes
        answer, path = solver.check(), "held"
        if answer == z3.sat:
            model = solver.model()
            held = [
                d() == model[d]
                for d in model.decls()
                if d.arity() == 0 and CONTROL_POINT.search(d.name())
            ]
            solver.add(*enc.add_canonical(), *FeatureEncoding(enc, spec.features()).definitions)
            answer = solver.check(*held)
            if answer == z3.unsat:
                answer, path = solver.check(), "held, then free"
    return {
        "answer": str(answer),
        "units": rlimit_count(solver),
        "seconds": time.perf_counter() - start,
        "path": path,
    }


def run(names: list[str], seeds: int) -> list[dict[str, Any]]:
    """Both first checks of every scenario and seed, in turn."""
    rows = []
    for name in names:
        spec = load_scenario(bundled_scenario(name))
        for seed in range(seeds):
            steps = first_check(spec, seed, guided=False)
            guided = first_check(spec, seed, guided=True)
            rows.append({"scenario": name, "seed": seed, "steps": steps, "guided": guided})
            print(
                f"{name} seed {seed}: steps {steps['units'] / 1e6:.2f} M units "
                f"{steps['seconds']:.2f} s, guided {guided['units'] / 1e6:.2f} M units "
                f"{guided['seconds']:.2f} s ({guided['path']})",
                flush=True,
            )
    return rows


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per scenario and over all, the medians of steps / guided in work units and seconds."""

    def ratios(part: list[dict[str, Any]]) -> dict[str, float]:
        return {
            key: median([r["steps"][key] / max(r["guided"][key], 1e-9) for r in part])
            for key in ("units", "seconds")
        }

    out: dict[str, Any] = {
        name: ratios([r for r in rows if r["scenario"] == name])
        for name in dict.fromkeys(r["scenario"] for r in rows)
    }
    out["all"] = ratios(rows)
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the ratios, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per scenario (3)")
    parser.add_argument("--quick", action="store_true", help="one seed, overtake and parking")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    names = ["overtake", "parking"] if args.quick else list(bundled_names())
    rows = run(names, 1 if args.quick else args.seeds)
    ratio = summary(rows)
    for name, r in ratio.items():
        print(f"{name}: steps / guided, median: {r['units']:.2f} in units, {r['seconds']:.2f} in s")
    print(f"wrote {write_json('first_check', {'rows': rows, 'steps_over_guided': ratio})}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
