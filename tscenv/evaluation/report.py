"""The files an evaluation writes: ``episodes.csv``, ``summary.json``, ``report.md``, a plot.

``episodes.csv`` has one row per episode: ``episode, seed, scenario_index, scenario_id,
class_key, success, crashed, offroad, min_ttc, min_gap, time_to_success, return, steps,
duration, scenes_reached``, then the scenario's features (``bin:<expr>`` = ``lo:hi`` for binned
expressions, ``feature:<name>`` for the others, per-slice lists space-separated) and
``slices:<scene>`` (slices of the plan in each scene). ``summary.json`` holds the rates with
their 95 % Wilson intervals, the means, success per feature bin, the run's settings and its
timing; ``success_by_feature.png`` draws success per bin of every feature that has several bins.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from tscenv.evaluation.metrics import BinRate, EvaluationSummary, coarsen

MAX_PLOTS = 6
""" Features drawn in ``success_by_feature.png`` at most """

MAX_BARS = 12
""" Bars per feature at most: finer bins are merged into equal-width ranges for the plot """

PLOT_FILE = "success_by_feature.png"
""" File name of the plot """


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write rows with the union of their keys as columns (first row's order first)."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(row.get(k)) for k in columns})


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def plot_by_feature(bins: Sequence[BinRate], path: Path, title: str) -> Path | None:
    """Draw success per bin (Wilson 95 % error bars, n above) of features with >= 2 bins.

    A feature with more than :data:`MAX_BARS` bins (positions in 2 m bins) is drawn with its
    bins merged into equal-width ranges labelled by their lower ends.
    """
    groups: dict[str, list[BinRate]] = {}
    for b in bins:
        groups.setdefault(b.feature, []).append(b)
    shown = _shown_features(groups)
    if not shown:
        return None
    cols = min(2, len(shown))
    rows = math.ceil(len(shown) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.0 * cols, 3.2 * rows), squeeze=False)
    for ax, name in zip(axes.flat, shown, strict=False):
        _draw_feature(ax, name, coarsen(groups[name], MAX_BARS))
    for ax in list(axes.flat)[len(shown) :]:
        ax.axis("off")
    fig.suptitle(f"{title}: success by feature bin (95 % Wilson intervals, n above bars)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _shown_features(groups: Mapping[str, Sequence[BinRate]]) -> list[str]:
    """The features to draw, by name: at most :data:`MAX_PLOTS` of those with >= 2 bins."""
    # Features with few bins first: speeds and scene lengths read better than positions.
    ranked = sorted((len(g), name) for name, g in groups.items() if len(g) >= 2)
    return sorted(name for _, name in ranked[:MAX_PLOTS])


def _draw_feature(ax: Any, name: str, g: Sequence[BinRate]) -> None:
    """One panel: a bar per bin with its Wilson interval and its episode count above."""
    x = range(len(g))
    rates = [b.success.value for b in g]
    err = [
        [r - b.success.low for r, b in zip(rates, g, strict=True)],
        [b.success.high - r for r, b in zip(rates, g, strict=True)],
    ]
    ax.bar(x, rates, yerr=err, capsize=3, color="tab:blue", alpha=0.8)
    for i, b in enumerate(g):
        ax.text(i, 1.02, str(b.success.n), ha="center", fontsize=7)
    ax.set_xticks(list(x), [b.bin for b in g], rotation=45 if len(g) > 6 else 0, fontsize=7)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("success")
    ax.set_title(name, fontsize=9)


def write_report(
    out: Path,
    rows: Sequence[Mapping[str, Any]],
    summary: EvaluationSummary,
    settings: Mapping[str, Any],
    timing: Mapping[str, Any],
) -> dict[str, Any]:
    """Write the evaluation's files into ``out``; return the summary as written to JSON.

    ``settings`` (env, agent, split, seed, episodes ...) and ``timing`` (seconds, steps/s) are
    stored beside the metrics; only ``timing`` differs between two runs with the same seed.
    """
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "episodes.csv", rows)
    title = f"{settings.get('agent')} on {settings.get('env')} ({settings.get('split')})"
    plot = plot_by_feature(summary.by_feature, out / PLOT_FILE, title)
    data = {"settings": dict(settings), **summary.to_dict(), "timing": dict(timing)}
    if plot is not None:
        data["plot"] = plot.name
    data = dict(_json_safe(data))
    (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n")
    (out / "report.md").write_text(_markdown(summary, settings, timing, plot))
    return data


def _fmt(value: float | None, unit: str = "") -> str:
    return "n/a" if value is None else f"{value:.2f}{unit}"


def _markdown(
    s: EvaluationSummary,
    settings: Mapping[str, Any],
    timing: Mapping[str, Any],
    plot: Path | None,
) -> str:
    lines = [
        f"# Evaluation: {settings.get('agent')} on {settings.get('env')}",
        "",
        f"{s.episodes} episodes on {s.scenarios} distinct scenarios of the "
        f"`{settings.get('split')}` split, seed {settings.get('seed')}.",
        "",
        "| metric | rate | 95 % CI (Wilson) | episodes |",
        "|---|---|---|---|",
    ]
    for name, rate in (("success", s.success), ("collision", s.collision), ("off-road", s.offroad)):
        value = "n/a" if rate.n == 0 else f"{rate.value:.1%}"
        ci = f"[{rate.low:.1%}, {rate.high:.1%}]"
        lines.append(f"| {name} | {value} | {ci} | {rate.k}/{rate.n} |")
    lines += [
        "",
        f"Mean return {_fmt(s.mean_return)}; mean scenes realised in order "
        f"{_fmt(s.mean_scenes_reached)}; mean policy steps {_fmt(s.mean_steps)}; "
        f"mean time to success {_fmt(s.mean_time_to_success, ' s')}; "
        f"median minimum TTC {_fmt(s.median_min_ttc, ' s')}.",
        "",
        f"Ran in {timing.get('seconds', 0):.1f} s ({timing.get('steps_per_second', 0):.0f} env "
        f"steps/s; backend {settings.get('backend')}, workers: {settings.get('workers')}).",
        "",
    ]
    if plot is not None:
        lines += [f"![success by feature bin]({plot.name})", ""]
    lines += [
        "Files: [episodes.csv](episodes.csv) (one row per episode), "
        "[summary.json](summary.json) (rates, intervals, success per feature bin).",
        "",
    ]
    return "\n".join(lines)


__all__ = ["MAX_PLOTS", "PLOT_FILE", "plot_by_feature", "write_csv", "write_report"]
