"""What a falsification run writes: the failures, a summary, a map of them, a report.

``failures.jsonl`` holds every failure as a verified concrete scenario, its failure under
``extra["failure"]`` (``mode``, ``detail``, ``time``, ``phase``); ``summary.json`` the counts
(scenarios played, failures, distinct failure behaviours, neighbourhoods proved empty, time)
and the search's settings; ``failures.png`` every played scenario over the first two binned
features, failures by mode, the neighbourhoods proved empty hatched; ``report.md`` links them
and gives the command that runs the same search again.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tscenv.evaluation.falsify import FalsifyConfig, FalsifyReport, binned
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.coverage import Feature
from tscenv.spec.scenario import ScenarioSpec


def search_settings(config: FalsifyConfig) -> dict[str, Any]:
    """The settings a run depends on besides its seed and traffic (``summary.json``).

    Each key is the ``tscenv falsify`` option of the same name (``_`` read as ``-``).
    """
    return {
        "neighbourhoods": config.kinds,
        "neighbourhood_size": config.neighbourhood,
        "blends": config.blends,
        "explore_every": config.explore_every,
        "workers": config.workers,
        "max_evaluations": config.max_evaluations,
    }


def rerun_command(scenario: str, agent: str, config: FalsifyConfig) -> str:
    """The ``tscenv falsify`` command line of a run with ``config`` (output folder ``DIR``)."""
    parts = ["tscenv falsify", shlex.quote(scenario)]
    parts += ["--agent", shlex.quote(agent), "--budget", f"{config.budget:g}", "-o DIR"]
    parts += ["--seed", str(config.seed), "--traffic", config.traffic]
    for name, value in search_settings(config).items():
        if value is not None:
            parts += [f"--{name.replace('_', '-')}", str(value)]
    return " ".join(parts)


def write_falsify(
    report: FalsifyReport,
    spec: ScenarioSpec,
    out: Path,
    *,
    agent: str,
    config: FalsifyConfig,
    scenario: str | None = None,
) -> dict[str, Any]:
    """Write ``failures.jsonl``, ``summary.json``, ``failures.png`` and ``report.md`` to ``out``.

    Every failure is a verified concrete scenario with its failure under ``extra["failure"]``
    (``mode``, ``detail``, ``time``, ``phase``); replaying ``failures.jsonl`` with
    ``tscenv evaluate --library`` plays the same episodes again.

    Returns:
        The summary.
    """
    from tscenv.scenario.io import atomic_write, dumps_scenario

    out.mkdir(parents=True, exist_ok=True)
    lines = []
    for o in report.failures:
        extra = {**o.scenario.extra}
        extra["failure"] = {"mode": o.mode, "detail": o.detail, "time": o.time, "phase": o.phase}
        lines.append(dumps_scenario(dataclasses.replace(o.scenario, extra=extra)) + "\n")
    atomic_write(out / "failures.jsonl", "".join(lines))
    modes: dict[str, int] = {}
    for o in report.failures:
        modes[str(o.mode)] = modes.get(str(o.mode), 0) + 1
    summary: dict[str, Any] = {
        "scenario": spec.name,
        "agent": agent,
        "seed": config.seed,
        "budget_s": config.budget,
        "traffic": config.traffic,
        "settings": search_settings(config),
        "seconds": round(report.seconds, 2),
        "stopped_by": report.stopped_by,
        "evaluated": len(report.outcomes),
        "explored": sum(o.phase == "explore" for o in report.outcomes),
        "failures": len(report.failures),
        "failure_modes": modes,
        "distinct_failure_behaviours": report.distinct_failures(spec.quantities),
        "neighbourhoods_proved_empty": len(report.exhausted),
        "proved_empty": report.exhausted,
        "near_failures": {
            kind: {"played": played, "failures": failed}
            for kind, (failed, played) in report.tries.items()
        },
    }
    atomic_write(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    plot_failures(report, spec, out / "failures.png")
    rerun = rerun_command(scenario or spec.source or spec.name, agent, config)
    md = [
        f"# Falsification of {agent} on {spec.name}",
        "",
        f"{summary['evaluated']} scenarios played in {summary['seconds']:.0f} s "
        f"({summary['explored']} explored, the rest near failures; seed {config.seed}, "
        f"traffic {config.traffic}); stopped by {report.stopped_by}.",
        "",
        f"The same search again: `{rerun}`"
        " (the same seed, settings and workers give the same run, up to where its time budget "
        "stops it).",
        "",
        f"**{summary['failures']} failures, {summary['distinct_failure_behaviours']} distinct by "
        "behaviour** (each vehicle's lane at every second, initial speeds and gaps); modes: "
        + (", ".join(f"{m} {n}" for m, n in sorted(modes.items())) or "none")
        + ". Each is a verified scenario in [failures.jsonl](failures.jsonl); replay them with "
        "`tscenv evaluate --library failures.jsonl --split all`.",
        "",
        "Near failures: "
        + ", ".join(
            f"{kind} neighbourhoods {failed} failures in {played} played"
            for kind, (failed, played) in report.tries.items()
        )
        + " (a cell: the failure's siblings, its scene timing kept; a box: its binned features "
        "within a bin).",
        "",
        f"{len(report.exhausted)} neighbourhoods of failures were searched to the end: the solver "
        "proved that they hold no further scenario (hatched in the map).",
        "",
        "![failures over the features](failures.png)",
        "",
    ]
    atomic_write(out / "report.md", "\n".join(md))
    return summary


MODE_COLORS = {
    "collision": "tab:red",
    "offroad": "tab:purple",
    "always": "tab:orange",
    "scene": "tab:brown",
}
""" Marker colour of each failure mode in the map """


def plot_failures(report: FalsifyReport, spec: ScenarioSpec, path: Path) -> Path:
    """Draw every played scenario over the first two binned features, failures by mode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = binned(spec, spec.features())[:2]
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    if len(axes) < 2:
        ax.text(0.5, 0.5, "fewer than two binned features: no map", ha="center")
        ax.set_axis_off()
    else:
        _draw_map(ax, report, axes[0], axes[1])
    ax.set_title(f"{spec.name}: {len(report.failures)} failures in {len(report.outcomes)} played")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _draw_map(ax: Any, report: FalsifyReport, fx: Feature, fy: Feature) -> None:
    """The map over ``fx`` and ``fy``: proved-empty boxes hatched, passes grey, failures by mode."""
    _draw_exhausted(ax, report.exhausted, fx, fy)
    passed = _points([o.scenario for o in report.outcomes if o.mode is None], fx, fy)
    _scatter(ax, passed, s=12, color="0.7", label="realised")
    for mode, color in MODE_COLORS.items():
        failed = _points([o.scenario for o in report.failures if o.mode == mode], fx, fy)
        _scatter(ax, failed, s=30, marker="x", color=color, label=f"failed: {mode}")
    ax.set(xlabel=f"{fx.text} (bin centre)", ylabel=f"{fy.text} (bin centre)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


def _scatter(ax: Any, points: Sequence[tuple[float, float]], **style: Any) -> None:
    """Scatter ``points`` in ``style``; draw nothing (and no legend entry) if there are none."""
    if points:
        xs, ys = zip(*points, strict=True)
        ax.scatter(xs, ys, **style)


def _draw_exhausted(
    ax: Any, boxes: Sequence[dict[str, tuple[float, float]]], fx: Feature, fy: Feature
) -> None:
    """Hatch every neighbourhood proved empty that spans both features."""
    from matplotlib.patches import Rectangle

    for box in boxes:
        if fx.text in box and fy.text in box:
            (x0, x1), (y0, y1) = box[fx.text], box[fy.text]
            ax.add_patch(
                Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, hatch="//", ec="0.6", lw=0.5)
            )


def _bin_centre(sc: ConcreteScenario, f: Feature) -> float | None:
    """The centre of the bin ``sc`` realises for ``f``, or None if it realises none."""
    value = sc.features.get(f.text)
    if not isinstance(value, list) or None in value:
        return None
    return (float(value[0]) + float(value[1])) / 2.0


def _points(
    scenarios: Sequence[ConcreteScenario], fx: Feature, fy: Feature
) -> list[tuple[float, float]]:
    """The (x, y) bin centres of the scenarios that realise a bin of both features."""
    centres = [(_bin_centre(sc, fx), _bin_centre(sc, fy)) for sc in scenarios]
    return [(x, y) for x, y in centres if x is not None and y is not None]


__all__ = ["MODE_COLORS", "plot_failures", "write_falsify"]
