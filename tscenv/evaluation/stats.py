"""``tscenv stats``: what a scenario library covers (classes, feature histograms, bin coverage)."""

from __future__ import annotations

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
            for value, count in sorted(f.counts.items(), key=_order):
                lines.append(f"  {value:<24} {count:>7}  {100 * count / total:5.1f} %")
        return "\n".join(lines)


def library_stats(scenarios: Sequence[ConcreteScenario]) -> LibraryStats:
    """Compute the statistics of ``scenarios`` from their ``class_key`` and ``features``."""
    features: dict[str, FeatureStats] = {}
    for sc in scenarios:
        for name, value in sc.features.items():
            f = features.setdefault(name, FeatureStats(name))
            if isinstance(value, list) and name.startswith(("scenes", "headings", "reverse")):
                f.per_slice = True
                f.counts.update(str(v) for v in value)
            else:
                f.counts[_label(value)] += 1
    return LibraryStats(
        scenarios=len(scenarios),
        classes=len({sc.class_key for sc in scenarios}),
        abstracts=Counter(sc.abstract for sc in scenarios),
        n_slices=Counter(sc.n_slices for sc in scenarios),
        features=list(features.values()),
    )


def plot_stats(stats: LibraryStats, path: Path) -> Path:
    """Draw one bar chart per feature into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(stats.features))
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.4 * n), squeeze=False)
    for ax, f in zip(axes[:, 0], stats.features, strict=False):
        items = sorted(f.counts.items(), key=_order)
        ax.bar([k for k, _ in items], [v for _, v in items], color="tab:blue")
        ax.set_title(f"{f.name} ({'slices' if f.per_slice else 'scenarios'})", fontsize=9)
        ax.tick_params(axis="x", labelsize=7, rotation=45)
    fig.suptitle(f"{stats.scenarios} scenarios, {stats.classes} classes", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _label(value: Any) -> str:
    if (
        isinstance(value, list)
        and len(value) == 2
        and all(v is None or isinstance(v, (int, float)) for v in value)
    ):
        lo, hi = value
        return f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'})"
    if isinstance(value, list):
        return "+".join(str(v) for v in value) or "none"
    return str(value)


def _order(item: tuple[str, int]) -> tuple[float, str]:
    key = item[0]
    text = key.lstrip("[(")
    try:
        return (float(text.split(",")[0]), key)
    except ValueError:
        return (float("inf"), key)
