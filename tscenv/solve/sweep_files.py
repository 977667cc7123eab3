"""A sweep's files: ``cells.csv``, ``summary.json``, the witnesses and a plot's heatmap.

The solver stage draws nothing: :func:`write_sweep` takes the evaluation stage's plot
(``tscenv.evaluation.sweep_plot.plot_sweep``) as a :class:`SweepPlot`. Every file is written
atomically, and witnesses an earlier sweep into the same folder left behind are removed.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

from tscenv.scenario.io import atomic_path, atomic_write
from tscenv.solve.sweep import Axis, CellResult
from tscenv.spec.scenario import ScenarioSpec


class SweepPlot(Protocol):
    """Draws a sweep's cells into ``path`` (``tscenv.evaluation.sweep_plot.plot_sweep``)."""

    def __call__(
        self,
        results: Sequence[CellResult],
        axes: Sequence[Axis],
        title: str,
        path: Path,
        *,
        rates: dict[tuple[int, ...], float] | None = ...,
        agent: str = ...,
    ) -> Path:
        """Draw the cells of ``results`` over ``axes`` into ``path``; return the path."""
        ...


def write_sweep(
    results: Sequence[CellResult],
    axes: Sequence[Axis],
    spec: ScenarioSpec,
    out: Path,
    *,
    rates: dict[tuple[int, ...], float] | None = None,
    agent: str = "",
    plot: SweepPlot | None = None,
) -> dict[str, Any]:
    """Write ``cells.csv``, ``summary.json`` and the witnesses into ``out``.

    ``plot`` draws ``heatmap.png`` of a grid of 1 or 2 axes (the evaluation stage's
    ``tscenv.evaluation.sweep_plot.plot_sweep``; the solver draws nothing itself).
    """
    out.mkdir(parents=True, exist_ok=True)
    witnesses = out / "witnesses"
    witnesses.mkdir(exist_ok=True)
    rows = []
    written = set()
    for r in results:
        path = ""
        if r.witness is not None:
            target = witnesses / f"cell_{'_'.join(str(k) for k in r.index)}.json"
            atomic_write(target, r.witness + "\n")
            written.add(target.name)
            path = str(target.relative_to(out))
        row = _row(r, axes, path)
        if rates is not None:
            row[f"{agent} success"] = rates.get(r.index, "")
        rows.append(row)
    with atomic_path(out / "cells.csv") as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    # An earlier sweep into this folder (another grid, or a cell now UNSAT) may have left
    # witnesses that this one's cells.csv does not name: they are not this sweep's.
    for stale in witnesses.glob("cell_*.json"):
        if stale.name not in written:
            stale.unlink()
    summary = _summary(results, axes, spec, rates, agent)
    if plot is not None and 1 <= len(axes) <= 2:
        heatmap = plot(results, axes, spec.name, out / "heatmap.png", rates=rates, agent=agent)
        summary["heatmap"] = heatmap.name
    atomic_write(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary


def _row(r: CellResult, axes: Sequence[Axis], witness: str) -> dict[str, Any]:
    """The ``cells.csv`` row of one cell: its bounds per axis, verdict, N, time, core, witness."""
    row: dict[str, Any] = {}
    for axis, (lo, hi) in zip(axes, r.bounds, strict=True):
        row[f"{axis.text} lo"] = lo
        row[f"{axis.text} hi"] = hi
    row.update(
        verdict=r.verdict,
        n_slices=r.n_slices,
        seconds=round(r.seconds, 4),
        core="; ".join(r.core),
        reason=r.reason,
        witness=witness,
    )
    return row


def _summary(
    results: Sequence[CellResult],
    axes: Sequence[Axis],
    spec: ScenarioSpec,
    rates: dict[tuple[int, ...], float] | None,
    agent: str,
) -> dict[str, Any]:
    """The ``summary.json`` of a sweep (without the heatmap's name): counts per verdict, time."""
    counts = {v: sum(r.verdict == v for r in results) for v in ("SAT", "UNSAT", "UNKNOWN")}
    summary: dict[str, Any] = {
        "scenario": spec.name,
        "axes": [{"expr": a.text, "lo": a.lo, "hi": a.hi, "step": a.step} for a in axes],
        "cells": len(results),
        **counts,
        "seconds_total": sum(r.seconds for r in results),
    }
    if rates is not None:
        summary["agent"] = agent
        summary["agent_mean_success"] = sum(rates.values()) / len(rates) if rates else None
    return summary


__all__ = ["SweepPlot", "write_sweep"]
