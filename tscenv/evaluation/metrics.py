"""Metrics of an evaluation: rates with Wilson 95 % intervals, overall and per feature bin."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

Z_95 = 1.959963984540054
""" Standard normal quantile of a two-sided 95 % interval """


@dataclass(frozen=True, slots=True, kw_only=True)
class Rate:
    """``k`` of ``n`` episodes, with the Wilson score interval of the proportion."""

    k: int
    n: int
    low: float
    """ Lower end of the 95 % interval """
    high: float
    """ Upper end of the 95 % interval """

    @property
    def value(self) -> float:
        """The proportion k / n (nan when n = 0)."""
        return self.k / self.n if self.n else math.nan

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"k", "n", "rate", "ci95": [low, high]}`` (rate None when n = 0)."""
        return {
            "k": self.k,
            "n": self.n,
            "rate": None if self.n == 0 else self.value,
            "ci95": [self.low, self.high],
        }

    def __str__(self) -> str:
        if self.n == 0:
            return "n/a (0 episodes)"
        return f"{self.value:.1%} [{self.low:.1%}, {self.high:.1%}] ({self.k}/{self.n})"


def wilson(k: int, n: int, z: float = Z_95) -> Rate:
    """Return the rate k / n with its Wilson score interval.

    The interval is (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n); unlike the
    normal approximation it stays inside [0, 1] and is not empty at k = 0 or k = n.
    For n = 0 it is [0, 1].

    Raises:
        ValueError: k outside [0, n].
    """
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k = {k}, n = {n}")
    if n == 0:
        return Rate(k=0, n=0, low=0.0, high=1.0)
    p = k / n
    z2 = z * z
    centre = p + z2 / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    scale = 1 + z2 / n
    low = 0.0 if k == 0 else max(0.0, (centre - half) / scale)
    high = 1.0 if k == n else min(1.0, (centre + half) / scale)
    return Rate(k=k, n=n, low=low, high=high)


def rate_of(rows: Iterable[Mapping[str, Any]], key: str) -> Rate:
    """Return the rate of episodes whose ``key`` is true."""
    values = [bool(r[key]) for r in rows]
    return wilson(sum(values), len(values))


def _mean(values: Sequence[float]) -> float | None:
    finite = [v for v in values if math.isfinite(v)]
    return sum(finite) / len(finite) if finite else None


@dataclass(frozen=True, slots=True, kw_only=True)
class BinRate:
    """Success in one bin of one feature."""

    feature: str
    bin: str
    """ The bin's label (``4:6`` for [4, 6), or a count) """
    order: float
    """ Sort key of the bin (its lower end) """
    success: Rate


@dataclass(frozen=True, slots=True, kw_only=True)
class EvaluationSummary:
    """What an evaluation found: rates with 95 % intervals, means, success per feature bin."""

    episodes: int
    success: Rate
    collision: Rate
    offroad: Rate
    mean_return: float | None
    mean_steps: float | None
    mean_scenes_reached: float | None
    """ Mean number of the abstract scenario's scenes realised in order """
    mean_time_to_success: float | None
    """ Mean over successful episodes [s] (None without any) """
    median_min_ttc: float | None
    """ Median over episodes with a finite minimum time to collision [s] """
    scenarios: int
    """ Distinct scenarios played """
    by_feature: tuple[BinRate, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Return the summary as JSON-able data (no infinities)."""
        groups: dict[str, list[dict[str, Any]]] = {}
        for b in self.by_feature:
            groups.setdefault(b.feature, []).append({"bin": b.bin, **b.success.to_dict()})
        return {
            "episodes": self.episodes,
            "scenarios": self.scenarios,
            "success": self.success.to_dict(),
            "collision": self.collision.to_dict(),
            "offroad": self.offroad.to_dict(),
            "mean_return": self.mean_return,
            "mean_steps": self.mean_steps,
            "mean_scenes_reached": self.mean_scenes_reached,
            "mean_time_to_success": self.mean_time_to_success,
            "median_min_ttc": self.median_min_ttc,
            "success_by_feature": groups,
        }


def feature_bins(row: Mapping[str, Any]) -> dict[str, tuple[str, float]]:
    """Return the binnable features of an episode row: name -> (bin label, sort key).

    Binned expressions (``feature:other.v@0 in 0:34:2`` holding ``[8.0, 10.0]``) give their
    bin; ``slices:<scene>`` (slices the plan spends in each scene) give the count.
    """
    out: dict[str, tuple[str, float]] = {}
    for key, value in row.items():
        if key.startswith("bin:") and value not in (None, ""):
            lo, hi = (float(x) for x in str(value).split(":"))
            out[key[len("bin:") :]] = (f"{lo:g}:{hi:g}", lo)
        elif key.startswith("slices:") and value not in (None, ""):
            out[key] = (str(int(value)), float(value))
    return out


def by_feature(
    rows: Sequence[Mapping[str, Any]], bins: Callable[[Mapping[str, Any]], Any] = feature_bins
) -> tuple[BinRate, ...]:
    """Return the success rate in every bin of every binnable feature (see :func:`feature_bins`)."""
    counts: dict[tuple[str, str], list[int]] = {}
    order: dict[tuple[str, str], float] = {}
    for row in rows:
        for name, (label, key) in bins(row).items():
            c = counts.setdefault((name, label), [0, 0])
            c[0] += int(bool(row["success"]))
            c[1] += 1
            order[(name, label)] = key
    keys = sorted(counts, key=lambda nk: (nk[0], order[nk]))
    return tuple(
        BinRate(feature=n, bin=b, order=order[(n, b)], success=wilson(*counts[(n, b)]))
        for n, b in keys
    )


def coarsen(bins: Sequence[BinRate], max_bins: int) -> list[BinRate]:
    """Merge one feature's bins (sorted) into at most ``max_bins`` equal-width ranges of ``order``.

    Counts are summed and the intervals recomputed; labels become ``lo:hi`` of the range's
    lower ends. Returns the bins unchanged when there are few enough.
    """
    if len(bins) <= max_bins:
        return list(bins)
    lo, hi = bins[0].order, bins[-1].order
    width = (hi - lo) / max_bins or 1.0
    groups: dict[int, list[BinRate]] = {}
    for b in bins:
        groups.setdefault(min(int((b.order - lo) / width), max_bins - 1), []).append(b)
    out = []
    for _, group in sorted(groups.items()):
        k = sum(b.success.k for b in group)
        n = sum(b.success.n for b in group)
        label = f"{group[0].order:g}..{group[-1].order:g}"
        out.append(
            BinRate(feature=group[0].feature, bin=label, order=group[0].order, success=wilson(k, n))
        )
    return out


def summarize(rows: Sequence[Mapping[str, Any]]) -> EvaluationSummary:
    """Return the summary of episode rows (``tscenv.evaluation.episodes.EpisodeResult.row()``)."""
    return EvaluationSummary(
        episodes=len(rows),
        success=rate_of(rows, "success"),
        collision=rate_of(rows, "crashed"),
        offroad=rate_of(rows, "offroad"),
        mean_return=_mean([float(r["return"]) for r in rows]),
        mean_steps=_mean([float(r["steps"]) for r in rows]),
        mean_scenes_reached=_mean([float(r["scenes_reached"]) for r in rows]),
        mean_time_to_success=_mean(
            [float(r["time_to_success"]) for r in rows if r["time_to_success"] not in (None, "")]
        ),
        median_min_ttc=_median_min_ttc(rows),
        scenarios=len({r["scenario_id"] for r in rows}),
        by_feature=by_feature(rows),
    )


def _median_min_ttc(rows: Sequence[Mapping[str, Any]]) -> float | None:
    """The median of the episodes' finite minimum TTC [s], None if no episode has one."""
    ttc = sorted(float(r["min_ttc"]) for r in rows if math.isfinite(float(r["min_ttc"])))
    if not ttc:
        return None
    mid = len(ttc) // 2
    return ttc[mid] if len(ttc) % 2 else (ttc[mid - 1] + ttc[mid]) / 2


__all__ = [
    "Z_95",
    "BinRate",
    "EvaluationSummary",
    "Rate",
    "by_feature",
    "coarsen",
    "feature_bins",
    "rate_of",
    "summarize",
    "wilson",
]
