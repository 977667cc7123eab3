"""The scaling benchmark's scenario variants are valid scenarios of the intended size."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from benchmarks import common, scaling
from benchmarks.scaling import variant
from tscenv.spec.loader import parse_scenario


@pytest.mark.parametrize(
    ("slices", "vehicles", "intervals"),
    [(40, 2, 2), (60, 2, 2), (20, 4, 2), (20, 6, 2), (20, 2, 4)],
)
def test_variants_parse_with_their_size(slices: int, vehicles: int, intervals: int) -> None:
    spec = parse_scenario(variant(slices=slices, vehicles=vehicles, intervals=intervals))
    assert spec.time.max_slices == slices
    assert len(spec.moving) == vehicles
    assert all(len(a.intervals) == intervals for a in spec.moving)
    assert "gap" in spec.quantities  # the bundled overtaking's own quantity is kept


def test_named_variants_are_measured_again_and_the_other_rows_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    measured: list[str] = []

    def measure(name: str, yaml: str, seeds: int, models: int) -> dict[str, Any]:
        measured.append(name)
        spec = parse_scenario(yaml)
        return {"variant": name, "first_solution_s": float(len(spec.moving)), "models_per_s": 1.0}

    monkeypatch.setattr(scaling, "measure", measure)
    monkeypatch.setattr(scaling, "RESULTS", tmp_path)
    monkeypatch.setattr(common, "RESULTS", tmp_path)
    monkeypatch.setattr(scaling, "_plot", lambda rows: None)
    old = {"variant": "N=10", "first_solution_s": 9.5, "models_per_s": 3.0}
    (tmp_path / "scaling.json").write_text(json.dumps({"groups": {"slices": [old]}}))
    assert scaling.main(["--variant", "6 vehicles"]) == 0
    assert measured == ["6 vehicles"]
    groups = json.loads((tmp_path / "scaling.json").read_text())["groups"]
    assert groups["slices"] == [old]  # kept as it was
    assert groups["vehicles"] == [
        {"variant": "6 vehicles", "first_solution_s": 6.0, "models_per_s": 1.0}
    ]
    with pytest.raises(SystemExit):
        scaling.main(["--variant", "7 vehicles"])
