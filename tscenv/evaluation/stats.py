"""``tscenv stats``: what a scenario library covers (classes, feature histograms, bin coverage)."""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tscenv.scenario.concrete import ConcreteScenario


@dataclass
class FeatureStats:
    """Histogram of one feature over a library."""

    name: str
    counts: Counter[str] = field(default_factory=Counter)
    """ Occurrences of each value (per slice for per-slice features) """
    per_slice: bool = False
    rank: dict[str, float] = field(default_factory=dict)
    """ A value's place in the scenarios (its mean first slice, as a share of N): scene order """

    def items(self) -> list[tuple[str, int]]:
        """The values and their counts: bins by their lower edge, scenes in scenario order."""
        if self.rank:
            return sorted(self.counts.items(), key=lambda kv: (self.rank.get(kv[0], 1.0), kv[0]))
        return sorted(self._with_empty_bins().items(), key=_order)

    def _with_empty_bins(self) -> Counter[str]:
        """The counts with the empty bins between the lowest and the highest one as zeros."""
        width = self._bin_width()
        finite = [e for e in (_order(item)[0] for item in self.counts.items()) if math.isfinite(e)]
        if width is None or not finite:
            return self.counts
        lo, hi = min(finite), max(finite)
        if (hi - lo) / width > 200:
            return self.counts
        out = Counter(self.counts)
        for k in range(round((hi - lo) / width) + 1):
            edge = lo + k * width
            out.setdefault(f"[{edge:g}, {edge + width:g})", 0)
        return out

    def _bin_width(self) -> float | None:
        """The width of a binned expression's bins (``x in lo:hi:width``), None if not binned."""
        m = re.fullmatch(r".* in (-?[\d.]+):(-?[\d.]+):([\d.]+)", self.name)
        if m is None or self.per_slice:
            return None
        width = float(m.group(3))
        return width if width > 0 else None

    def axis_label(self) -> str:
        """What the values are, with their unit."""
        if self.name.startswith("headings("):
            return f"{self.name}: heading interval of a slice [deg]"
        if self.name.startswith("lanes("):
            return f"{self.name}: lanes over time (a/b: across both)"
        if self.name == "scenes":
            return "scene of a slice, in scenario order"
        expression = self.name.split(" in ")[0]
        unit = "m/s" if re.search(r"\.v@", expression) else "m"
        return f"{expression} [{unit}]" if " in " in self.name else self.name


@dataclass
class LibraryStats:
    """Summary of a library."""

    scenarios: int
    classes: int
    abstracts: Counter[str]
    n_slices: Counter[int]
    features: list[FeatureStats]

    def summary(self) -> str:
        """Return a readable report."""
        lines = [
            f"{self.scenarios} scenarios, {self.classes} distinct classes",
            "abstract scenarios: " + ", ".join(f"{k} ({v})" for k, v in self.abstracts.items()),
            "slices: " + ", ".join(f"N = {k} ({v})" for k, v in sorted(self.n_slices.items())),
        ]
        for f in self.features:
            total = sum(f.counts.values())
            what = "slices" if f.per_slice else "scenarios"
            lines.append(f"feature {f.name}: {len(f.counts)} values over {total} {what}")
            for value, count in f.items():
                lines.append(f"  {value:<24} {count:>7}  {100 * count / total:5.1f} %")
        return "\n".join(lines)


def library_stats(scenarios: Sequence[ConcreteScenario]) -> LibraryStats:
    """Compute the statistics of ``scenarios`` from their ``class_key`` and ``features``."""
    return LibraryStats(
        scenarios=len(scenarios),
        classes=len({sc.class_key for sc in scenarios}),
        abstracts=Counter(sc.abstract for sc in scenarios),
        n_slices=Counter(sc.n_slices for sc in scenarios),
        features=_feature_stats(scenarios),
    )


def _feature_stats(scenarios: Sequence[ConcreteScenario]) -> list[FeatureStats]:
    """The histogram of every feature, scenes ranked by where they first come in a scenario."""
    features: dict[str, FeatureStats] = {}
    firsts: dict[str, list[float]] = {}
    for sc in scenarios:
        for name, value in sc.features.items():
            _count(features.setdefault(name, FeatureStats(name)), sc, value)
        for scene, share in _first_slices(sc).items():
            firsts.setdefault(scene, []).append(share)
    if "scenes" in features:
        features["scenes"].rank = {s: sum(v) / len(v) for s, v in firsts.items()}
    return list(features.values())


def _count(f: FeatureStats, sc: ConcreteScenario, value: Any) -> None:
    """Add one scenario's ``value`` of feature ``f``: per slice, as lane runs, or as one label."""
    if isinstance(value, list) and f.name.startswith(("scenes", "headings", "reverse")):
        f.per_slice = True
        f.counts.update(_slice_labels(sc, f.name, value))
    elif f.name.startswith("lanes(") and isinstance(value, list):
        f.counts[_lane_runs(value)] += 1
    else:
        f.counts[_label(value)] += 1


def _first_slices(sc: ConcreteScenario) -> dict[str, float]:
    """Each scene's first slice in ``sc``, as a share of its slices (scene order)."""
    firsts: dict[str, float] = {}
    for k, scene in enumerate(sc.scene_of_slice):
        if scene not in firsts:
            firsts[scene] = k / max(1, sc.n_slices)
    return firsts


def plot_stats(stats: LibraryStats, path: Path) -> Path:
    """Draw one bar chart per feature into ``path`` (PNG), each with its axis labels.

    Binned quantities (speeds, gaps) are columns by bin, with their unit; categories (scenes in
    scenario order, heading intervals in degrees, lane patterns) are horizontal bars, so that
    long labels stay readable.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = stats.features or [FeatureStats("no features")]
    heights = [_panel_height(f) for f in panels]
    fig, axes = plt.subplots(
        len(panels),
        1,
        figsize=(9, sum(heights) + 0.6),
        squeeze=False,
        gridspec_kw={"height_ratios": heights},
        constrained_layout=True,
    )
    for ax, f in zip(axes[:, 0], panels, strict=True):
        _draw_feature(ax, f)
    fig.suptitle(f"{stats.scenarios} scenarios, {stats.classes} classes", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


MAX_BARS = 25
""" Categories drawn per feature (the most frequent; the text summary lists all) """


def _categorical(f: FeatureStats) -> bool:
    """Whether a feature's values are categories rather than bins of a quantity."""
    return " in " not in f.name or f.per_slice


def _panel_height(f: FeatureStats) -> float:
    """Inches for a feature's chart: horizontal bars need a line each."""
    if _categorical(f):
        return 0.9 + 0.22 * min(MAX_BARS, max(1, len(f.counts)))
    return 2.4


def _draw_feature(ax: Any, f: FeatureStats) -> None:
    """One feature's histogram with its labels."""
    what = "slices" if f.per_slice else "scenarios"
    if _categorical(f):
        _draw_categories(ax, f, what)
        return
    items = f.items()
    ax.bar(range(len(items)), [v for _, v in items], color="tab:blue")
    ax.set_xticks(range(len(items)), [k for k, _ in items], fontsize=7, rotation=30, ha="right")
    ax.set_title(f.name, fontsize=9)
    ax.set_xlabel(f.axis_label())
    ax.set_ylabel(what)


def _draw_categories(ax: Any, f: FeatureStats, what: str) -> None:
    """A categorical feature as horizontal bars, only the :data:`MAX_BARS` most frequent."""
    items = f.items()
    if len(items) > MAX_BARS:
        items = sorted(items, key=lambda kv: -kv[1])[:MAX_BARS]
        ax.set_title(
            f"{f.axis_label()}: the {MAX_BARS} most frequent of {len(f.counts)}", fontsize=9
        )
    else:
        ax.set_title(f.axis_label(), fontsize=9)
    ax.barh(range(len(items)), [v for _, v in items], color="tab:blue")
    ax.set_yticks(range(len(items)), [k for k, _ in items], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel(what)


def _slice_labels(sc: ConcreteScenario, name: str, value: list[Any]) -> list[str]:
    """Per-slice values as a person reads them: heading intervals in degrees, not indices."""
    actor = name[name.find("(") + 1 : name.rfind(")")]
    if name.startswith("headings(") and actor in sc.actors:
        return _heading_labels(sc, actor, value)
    if name.startswith("reverse("):
        return ["reverse" if v else "forward" for v in value]
    return [str(v) for v in value]


def _heading_labels(sc: ConcreteScenario, actor: str, value: list[Any]) -> list[str]:
    """An actor's heading interval of each slice in degrees (the value itself past the plan)."""
    out = []
    for k, v in enumerate(value):
        curve = sc.actors[actor].slices[k] if k < sc.n_slices else None
        if curve is None:
            out.append(str(v))
            continue
        lo, hi = (round(float(v), 1) + 0.0 for v in curve.heading_interval_deg)
        out.append(f"[{lo:g}, {hi:g}] deg")  # widened by the exact rotation's 1e-5 deg
    return out


def _lane_runs(value: list[Any]) -> str:
    """A lane feature over time as its runs: ``0 > 0/1 > 1 > 0`` (``0/1``: across both)."""
    runs: list[str] = []
    for lanes in value:
        text = _lanes_text(lanes)
        if not runs or runs[-1] != text:
            runs.append(text or "none")
    return " > ".join(runs) or "none"


def _lanes_text(lanes: Any) -> str:
    """The lanes of one second: ``0``, or ``0/1`` across both (empty for none)."""
    return "/".join(str(v) for v in lanes) if isinstance(lanes, list) else str(lanes)


def _label(value: Any) -> str:
    """A feature's value as a histogram label: ``[lo, hi)`` for a bin, ``a+b`` for a list."""
    if _is_bin(value):
        lo, hi = value
        return f"[{_edge(lo, '-inf')}, {_edge(hi, 'inf')})"
    if isinstance(value, list):
        return "+".join(str(v) for v in value) or "none"
    return str(value)


def _is_bin(value: Any) -> bool:
    """Whether ``value`` is a bin ``[lo, hi]`` of numbers, ``None`` for an open end."""
    return (
        isinstance(value, list)
        and len(value) == 2
        and all(v is None or isinstance(v, (int, float)) for v in value)
    )


def _edge(value: float | None, missing: str) -> str:
    """A bin's edge as written, ``missing`` for an open end."""
    return missing if value is None else f"{value:g}"


def _order(item: tuple[str, int]) -> tuple[float, str]:
    key = item[0]
    text = key.lstrip("[(")
    try:
        return (float(text.split(",")[0]), key)
    except ValueError:
        return (float("inf"), key)
