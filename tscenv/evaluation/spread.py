"""How a library spreads: every ego path overlaid, the initial speeds and gaps it starts from.

The figure shows what a person would look at to judge whether a library's scenarios are
different motions or one motion many times: (1) every scenario's ego path, coloured by when
the ego first leaves the lane (or region) it started in; on a straight road the lateral position
over time, on a crossing the path in the plane; (2) the initial speeds of the ego and of the
first other moving actor; (3) the initial gaps (``tscenv.scenario.behaviour``). The title
gives how many distinct behaviours the library holds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import Colormap, Normalize

from tscenv.scenario.behaviour import GAP_BIN, Behaviour, scenario_behaviour
from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.state import actor_state
from tscenv.spec.scene import Linear

SAMPLES_PER_SECOND = 4
""" Samples of every path per second of scenario time """


def first_lane_change(b: Behaviour, actor: str = "ego") -> float | None:
    """The first whole second at which ``actor`` is no longer in its initial lane (None: never)."""
    for name, lanes in b.lanes:
        if name == actor:
            start = lanes[0].rstrip("<")
            for t, lane in enumerate(lanes):
                if start not in lane.rstrip("<").split("+"):
                    return float(t)
    return None


def plot_spread(
    scenarios: Sequence[ConcreteScenario],
    path: Path,
    *,
    quantities: Mapping[str, Linear] | None = None,
    title: str = "",
) -> Path:
    """Draw the spread of a library (module doc) to ``path`` (PNG); return ``path``."""
    if not scenarios:
        raise ValueError("plot_spread needs at least one scenario")
    behaviours = [scenario_behaviour(sc, quantities) for sc in scenarios]
    changes = [first_lane_change(b) for b in behaviours]
    duration = max(sc.duration for sc in scenarios)
    norm = Normalize(0.0, duration)
    cmap = colormaps["viridis"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), gridspec_kw={"width_ratios": [2.2, 1, 1]})
    _paths(axes[0], scenarios, changes, norm, cmap)
    bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes[0], pad=0.01)
    bar.set_label("first lane change [s] (grey: none)")
    _speeds(axes[1], scenarios)
    _gaps(axes[2], behaviours)
    distinct = len({b.key for b in behaviours})
    heading = title or f"{scenarios[0].abstract}: {len(scenarios)} scenarios"
    fig.suptitle(f"{heading}, {distinct} distinct behaviours (lanes over time, speeds, gaps)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _paths(
    ax: Axes,
    scenarios: Sequence[ConcreteScenario],
    changes: Sequence[float | None],
    norm: Normalize,
    cmap: Colormap,
) -> None:
    """Every ego path coloured by its first lane change: in the plane on a crossing, else y(t)."""
    crossing = scenarios[0].road.get("type") == "crossing"
    for sc, t_change in zip(scenarios, changes, strict=True):
        times = np.linspace(0.0, sc.duration, int(sc.duration * SAMPLES_PER_SECOND) + 1)
        state = actor_state(sc.actors["ego"], sc.slice_duration, times)
        color = "0.6" if t_change is None else cmap(norm(t_change))
        if crossing:
            ax.plot(state.x, state.y, color=color, lw=0.9, alpha=0.8)
        else:
            ax.plot(times, state.y, color=color, lw=0.9, alpha=0.8)
    if crossing:
        ax.set(xlabel="x [m]", ylabel="y [m]", title="ego paths")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.set(xlabel="time [s]", ylabel="ego lateral position y [m]", title="ego paths")


def _speeds(ax: Axes, scenarios: Sequence[ConcreteScenario]) -> None:
    """Scatter of the initial speeds: the ego against the first other moving actor."""
    others = [n for n, a in scenarios[0].actors.items() if n != "ego" and not a.static]
    ego = [_speed0(sc, "ego") for sc in scenarios]
    if others:
        other = [_speed0(sc, others[0]) for sc in scenarios]
        ax.scatter(ego, other, s=14, alpha=0.7, color="tab:blue")
        ax.set(xlabel="ego initial speed [m/s]", ylabel=f"{others[0]} initial speed [m/s]")
    else:
        ax.hist(ego, bins=20, color="tab:blue")
        ax.set(xlabel="ego initial speed [m/s]", ylabel="scenarios")
    ax.set_title("initial speeds")
    ax.grid(alpha=0.3)


def _gaps(ax: Axes, behaviours: Sequence[Behaviour]) -> None:
    """Histogram of the initial-gap bins (the behaviour's first gap), in metres."""
    if not behaviours[0].gaps:
        ax.text(0.5, 0.5, "one moving actor: no gap", ha="center", va="center")
        ax.set_axis_off()
        return
    name = behaviours[0].gaps[0][0]
    values = [GAP_BIN * dict(b.gaps)[name] for b in behaviours]
    lo, hi = min(values), max(values) + GAP_BIN
    bins = max(1, math.ceil((hi - lo) / GAP_BIN))
    ax.hist(values, bins=bins, range=(lo, lo + bins * GAP_BIN), color="tab:orange")
    ax.set(xlabel=f"initial {name} [m] ({GAP_BIN:g} m bins)", ylabel="scenarios")
    ax.set_title("initial gaps")
    ax.grid(alpha=0.3)


def _speed0(sc: ConcreteScenario, actor: str) -> float:
    return float(actor_state(sc.actors[actor], sc.slice_duration, 0.0).speed)


__all__ = ["first_lane_change", "plot_spread"]
