"""The first-check benchmark: both variants find a model, the guided one holds the points."""

from __future__ import annotations

from benchmarks.first_check import first_check, summary
from tscenv.data import bundled_scenario
from tscenv.spec.loader import load_scenario


def test_both_first_checks_find_a_model_and_are_compared() -> None:
    spec = load_scenario(bundled_scenario("parking"))
    steps = first_check(spec, 0, guided=False)
    guided = first_check(spec, 0, guided=True)
    assert steps["answer"] == guided["answer"] == "sat"
    assert steps["path"] == "steps" and guided["path"] in ("held", "held, then free")
    assert steps["units"] > 0 and guided["units"] > 0
    # z3's work units are deterministic: the same check twice costs the same.
    assert first_check(spec, 0, guided=False)["units"] == steps["units"]
    rows = [{"scenario": "parking", "seed": 0, "steps": steps, "guided": guided}]
    ratio = summary(rows)
    assert ratio["parking"] == ratio["all"]
    assert abs(ratio["all"]["units"] - steps["units"] / guided["units"]) < 1e-9
