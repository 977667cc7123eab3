"""Figures of concrete scenarios: paths, the solver's bounding-box envelopes, bodies and speeds."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Polygon, Rectangle
from numpy.typing import NDArray

from tscenv.geometry.body import bbox_extremes, body_polygon
from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario
from tscenv.scenario.state import ActorState, actor_state

ELONGATED = 8.0
""" Width / height ratio beyond which the map is drawn with a stretched y axis """

COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")
""" One colour per actor, in the scenario's actor order """


_SURFACE: dict[str, Any] = {"color": "0.9", "zorder": 0, "lw": 0}
""" Style of the road's surface """
_MARKING: dict[str, Any] = {"color": "0.55", "lw": 1.0, "ls": (0, (6, 6)), "zorder": 1}
""" Style of a dashed lane marking """


def draw_road(ax: Axes, road: Mapping[str, Any], xlim: tuple[float, float]) -> None:
    """Draw the road of a concrete scenario's ``road`` object: surface, edges, markings, bays."""
    kind = road.get("type")
    regions = {k: [float(v) for v in box] for k, box in road.get("regions", {}).items()}
    if kind in ("straight", "parking"):
        _draw_straight(ax, road, regions, xlim)
    elif kind == "crossing":
        _draw_crossing(ax, road, regions)


def _draw_straight(
    ax: Axes, road: Mapping[str, Any], regions: Mapping[str, list[float]], xlim: tuple[float, float]
) -> None:
    """A straight road's surface, edges and lane markings, and a parking road's bays."""
    kind = road.get("type")
    width = float(road.get("lane_width", 3.0))
    lanes = int(road.get("lanes", 2))
    x0, x1 = xlim if "road" not in regions else regions["road"][:2]
    lo, hi = -width, (lanes - 1) * width
    ax.add_patch(Rectangle((x0, lo), x1 - x0, hi - lo, **_SURFACE))
    ax.plot([x0, x1], [hi, hi], color="0.3", lw=1.5, zorder=1)
    for k in range(1, lanes):
        ax.plot([x0, x1], [lo + k * width] * 2, **_MARKING)
    if kind == "parking":
        bays = sorted((k, b) for k, b in regions.items() if k.startswith("bay"))
        for name, (bx0, bx1, by0, by1) in bays:
            ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, **_SURFACE))
            ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, fill=False, ec="0.5", lw=0.8))
            ax.text((bx0 + bx1) / 2, by0 + 0.3, name, ha="center", fontsize=7, color="0.4")
        ax.plot([x0, x1], [lo - float(road.get("bay_width", 2.5))] * 2, color="0.3", lw=1.5)
    else:
        ax.plot([x0, x1], [lo, lo], color="0.3", lw=1.5, zorder=1)


def _draw_crossing(ax: Axes, road: Mapping[str, Any], regions: Mapping[str, list[float]]) -> None:
    """A crossing's two roads, its rounded corners and the centre lines of its arms."""
    width = float(road.get("lane_width", 3.0))
    lanes = int(road.get("lanes", 2))
    for name in ("horizontal", "vertical"):
        bx0, bx1, by0, by1 = regions[name]
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, **_SURFACE))
    h = lanes * width
    r = float(road.get("corner_radius", 6.0))
    arc = np.linspace(0.0, np.pi / 2, 30)
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            cx, cy = sx * (h + r), sy * (h + r)
            # The fillet: from the corner along both edges, closed by the arc (centre cx, cy).
            xs = cx - sx * r * np.cos(arc)
            ys = cy - sy * r * np.sin(arc)
            pts = np.column_stack([np.r_[sx * h, xs], np.r_[sy * h, ys]])
            ax.add_patch(Polygon(pts, closed=True, **_SURFACE))
            ax.plot(xs, ys, color="0.3", lw=1.5, zorder=1)
    far = float(road.get("arm_length", 60.0)) + h
    for sign in (-1.0, 1.0):
        ax.plot([sign * h, sign * far], [0.0, 0.0], **_MARKING)
        ax.plot([0.0, 0.0], [sign * h, sign * far], **_MARKING)
        for e in (-1.0, 1.0):
            ax.plot([sign * (h + r), sign * far], [e * h, e * h], color="0.3", lw=1.5)
            ax.plot([e * h, e * h], [sign * (h + r), sign * far], color="0.3", lw=1.5)


def slice_envelopes(
    traj: ActorTrajectory,
) -> list[tuple[float, float, float, float]]:
    """Return per slice the box (xmin, xmax, ymin, ymax) the body provably stays in.

    It is the hull of the control points widened by the body's bounding-box extremes over the
    slice's heading interval: the conservative approximation the encoding reasons with.
    """
    out = []
    for curve in traj.slices:
        lo, hi = (math.radians(v) for v in curve.heading_interval_deg)
        box = bbox_extremes(traj.params, lo, hi)
        pts = curve.points
        out.append(
            (
                float(pts[:, 0].min()) + box.xmin,
                float(pts[:, 0].max()) + box.xmax,
                float(pts[:, 1].min()) + box.ymin,
                float(pts[:, 1].max()) + box.ymax,
            )
        )
    return out


def plot_scenario(
    sc: ConcreteScenario,
    path: str | Path,
    *,
    snapshots: int = 5,
    title: str | None = None,
    equal_aspect: bool | None = None,
) -> Path:
    """Draw ``sc`` as the paper's Figure 6 does, plus speed over time, and save it as PNG.

    The bodies are drawn at ``snapshots`` instants, each labelled with its time; the same
    instants are marked on the speed plot.

    Args:
        sc: The concrete scenario.
        path: Output file (PNG).
        snapshots: Number of instants at which the real bodies are drawn.
        title: Figure title; defaults to the scenario id.
        equal_aspect: True: metres on both axes drawn alike; False: the y axis stretched to
            fill the frame; None: equal unless the map is longer than ``ELONGATED`` times its
            height (a long road would be a thin strip).

    Returns:
        The path written.
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    t = np.linspace(0.0, sc.duration, 40 * sc.n_slices + 1)
    states = {name: actor_state(traj, sc.slice_duration, t) for name, traj in sc.actors.items()}
    span_x, span_y = _spans(states.values())
    equal_aspect, map_height = _map_layout(span_x, span_y, equal_aspect)
    fig, (ax, ax_v) = plt.subplots(
        2,
        1,
        figsize=(12, map_height + 3.2),
        gridspec_kw={"height_ratios": [map_height, 2.2]},
        constrained_layout=True,
    )
    draw_road(ax, sc.road, span_x)
    snap_times = np.linspace(0.0, sc.duration, snapshots)
    for k, ((name, traj), color) in enumerate(zip(sc.actors.items(), COLORS, strict=False)):
        _draw_actor(ax, sc, traj, color, snap_times, above=k % 2 == 0)
        ax.plot(states[name].x, states[name].y, color=color, lw=1.8, label=name)
        ax_v.plot(states[name].t, states[name].signed_speed, color=color, label=name)
    _frame_map(ax, span_x, span_y, equal_aspect=equal_aspect)
    outside = {"loc": "upper left", "bbox_to_anchor": (1.005, 1.0)} if map_height < 3 else {}
    ax.legend(handles=_map_legend(ax), **({"loc": "upper left"} | outside), fontsize=8)
    ax.set_title(title or f"{sc.id}: paths, bounding-box envelope per slice (shaded), bodies")
    _draw_speeds_axes(ax_v, sc, snap_times)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _spans(states: Iterable[ActorState]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The map's x and y ranges [m]: every path with a margin of 10 m along and 6 m across."""
    paths = list(states)
    xs = np.concatenate([s.x for s in paths])
    ys = np.concatenate([s.y for s in paths])
    span_x = (float(xs.min()) - 10.0, float(xs.max()) + 10.0)
    span_y = (float(ys.min()) - 6.0, float(ys.max()) + 6.0)
    return span_x, span_y


def _map_layout(
    span_x: tuple[float, float], span_y: tuple[float, float], equal_aspect: bool | None
) -> tuple[bool, float]:
    """Whether the map is drawn to scale (None: unless elongated) and its height [in]."""
    ratio = (span_y[1] - span_y[0]) / (span_x[1] - span_x[0])
    if equal_aspect is None:
        equal_aspect = ratio * ELONGATED >= 1.0
    return equal_aspect, (min(6.0, max(1.0, 9.5 * ratio)) if equal_aspect else 4.8)


def _frame_map(
    ax: Axes, span_x: tuple[float, float], span_y: tuple[float, float], *, equal_aspect: bool
) -> None:
    """The map's limits and labels, to scale or with a note that the y axis is stretched."""
    ax.set_xlim(*span_x)
    ax.set_ylim(*span_y)
    if equal_aspect:
        ax.set_aspect("equal", adjustable="box")
    else:
        ax.text(0.99, 0.02, "y axis stretched", transform=ax.transAxes, ha="right", fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _draw_actor(
    ax: Axes,
    sc: ConcreteScenario,
    traj: ActorTrajectory,
    color: str,
    snap_times: NDArray[np.float64],
    *,
    above: bool,
) -> None:
    """One actor's slice envelopes and its bodies at ``snap_times``, each labelled with its time."""
    for xmin, xmax, ymin, ymax in slice_envelopes(traj):
        ax.add_patch(
            Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, color=color, alpha=0.12, lw=0)
        )
    snap = actor_state(traj, sc.slice_duration, snap_times)
    for (x, y, h), times in _poses(snap_times, snap).items():
        corners = body_polygon(traj.params, x, y, h)
        ax.add_patch(Polygon(corners, closed=True, fill=False, edgecolor=color, lw=1.2))
        edge = corners[:, 1].max() if above else corners[:, 1].min()
        ax.annotate(
            f"{_times_label(times)} s",
            (float(corners[:, 0].mean()), float(edge)),
            xytext=(0, 3 if above else -3),
            textcoords="offset points",
            ha="center",
            va="bottom" if above else "top",
            fontsize=7,
            color=color,
        )


def _poses(
    snap_times: NDArray[np.float64], snap: ActorState
) -> dict[tuple[float, float, float], list[float]]:
    """The distinct poses (x, y, heading, rounded) at ``snap_times``, each with its instants."""
    poses: dict[tuple[float, float, float], list[float]] = {}  # one label for a body at rest
    for when, x, y, h in zip(snap_times, snap.x, snap.y, snap.heading, strict=True):
        poses.setdefault((round(float(x), 2), round(float(y), 2), round(float(h), 3)), []).append(
            float(when)
        )
    return poses


def _times_label(times: Sequence[float]) -> str:
    """The instants of one pose: ``1, 2`` for up to two, else the range ``0-4``."""
    return ", ".join(f"{v:g}" for v in times) if len(times) <= 2 else f"{times[0]:g}-{times[-1]:g}"


def _map_legend(ax: Axes) -> list[Any]:
    """The actors' paths, then what the shading and the outlines mean."""
    from matplotlib.patches import Patch

    handles, _ = ax.get_legend_handles_labels()
    return [
        *handles,
        Patch(facecolor="0.5", alpha=0.3, lw=0, label="slice envelope (body provably inside)"),
        Patch(fill=False, edgecolor="0.2", lw=1.2, label="body at the time marked"),
    ]


def _draw_speeds_axes(ax: Axes, sc: ConcreteScenario, snap_times: NDArray[np.float64]) -> None:
    """Slice borders, scene names and the bodies' instants on the speed plot."""
    for k in range(sc.n_slices + 1):
        ax.axvline(k * sc.slice_duration, color="0.85", lw=0.8, zorder=0)
    for when in snap_times:
        ax.axvline(float(when), color="0.4", lw=0.8, ls=":", zorder=0)
    _label_scenes(ax, sc.scene_of_slice, sc.slice_duration)
    ax.set_xlabel("t [s] (dotted: the bodies' times in the map)")
    ax.set_ylabel("signed speed [m/s]")
    ax.legend(loc="best")


def _label_scenes(ax: Axes, scenes: Sequence[str], delta: float) -> None:
    """Write each run of equal scene names above the speed plot."""
    start = 0
    for i in range(1, len(scenes) + 1):
        if i == len(scenes) or scenes[i] != scenes[start]:
            ax.text(
                (start + i) / 2 * delta,
                1.01,
                scenes[start],
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=8,
            )
            start = i
