"""A sweep's map: every cell of a 1-D or 2-D grid, feasible, proved infeasible or undecided.

Drawn for ``tscenv sweep`` and the demo (``tscenv.solve.sweep.write_sweep`` takes it as its
``plot``), here in the evaluation stage so that the solver imports no plotting library.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tscenv.solve.sweep import Axis, CellResult


def axis_label(axis: Axis) -> str:
    """A grid axis as written, with its unit: m/s for speeds, m for positions and extents."""
    attributes = {term.attribute for term in axis.expr.terms}
    if attributes == {"v"}:
        return f"{axis.text} [m/s]"
    if attributes and "v" not in attributes:
        return f"{axis.text} [m]"
    return axis.text


def plot_sweep(
    results: Sequence[CellResult],
    axes: Sequence[Axis],
    title: str,
    path: Path,
    *,
    rates: dict[tuple[int, ...], float] | None = None,
    agent: str = "",
) -> Path:
    """Draw every cell (1 or 2 axes): feasible, proved infeasible, unknown.

    With ``rates`` (an agent's success rate per feasible cell), feasible cells are shaded by the
    rate and labelled with it, so cells where the agent fails stand apart from the hatched,
    proved-infeasible ones.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax_x = axes[0]
    ax_y = axes[1] if len(axes) > 1 else None
    fig, ax = plt.subplots(figsize=_figsize(ax_x, ax_y))
    cmap = plt.get_cmap("RdYlGn")
    for r in results:
        _draw_cell(ax, r, ax_y is not None, None if rates is None else rates.get(r.index), cmap)
    _draw_grid(ax, ax_x, ax_y)
    what = f"{agent} success [%] per feasible cell" if rates is not None else "feasibility"
    ax.set_title(f"{title}: {what}", fontsize=9)
    handles = _legend({r.verdict for r in results}, rates is not None, agent, cmap)
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _figsize(ax_x: Axis, ax_y: Axis | None) -> tuple[float, float]:
    """The figure's (width, height): wide enough for every column, one row drawn as a strip."""
    nx = len(ax_x.bins())
    height = max(3.0, 1.4 + 0.45 * len(ax_y.bins())) if ax_y else 1.9
    return (max(6.0, 3.5 + 0.45 * nx), height)


def _draw_grid(ax: Any, ax_x: Axis, ax_y: Axis | None) -> None:
    """Cell borders, limits, labels and ticks at the bin edges (no y axis for a strip)."""
    for edge in ax_x.edges():
        ax.axvline(edge, color="white", lw=1.5)
    if ax_y:
        for edge in ax_y.edges():
            ax.axhline(edge, color="white", lw=1.5)
    ax.set_xlim(ax_x.lo, ax_x.hi)
    ax.set_xlabel(axis_label(ax_x))
    ax.set_xticks(ax_x.edges())
    if ax_y:
        ax.set_ylim(ax_y.lo, ax_y.hi)
        ax.set_ylabel(axis_label(ax_y))
        ax.set_yticks(ax_y.edges())
    else:
        ax.set_ylim(0, 1)
        ax.set_yticks([])
    ax.tick_params(labelsize=7)


def _draw_cell(ax: Any, r: CellResult, two_axes: bool, rate: float | None, cmap: Any) -> None:
    """One cell: green (or shaded by the agent's success ``rate``), hatched grey, or pale."""
    from matplotlib.patches import Rectangle

    (x0, x1) = r.bounds[0]
    (y0, y1) = r.bounds[1] if two_axes else (0.0, 1.0)
    if r.verdict == "SAT":
        color = "#27ae60" if rate is None else cmap(rate)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=color, lw=0))
        if rate is not None:
            ax.text(
                (x0 + x1) / 2,
                (y0 + y1) / 2,
                f"{100 * rate:.0f}",
                ha="center",
                va="center",
                fontsize=6,
            )
    elif r.verdict == "UNSAT":
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                facecolor="#7f8c8d",
                hatch="xx",
                edgecolor="white",
                lw=0,
            )
        )
    else:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="#ecf0f1", lw=0))


def _legend(verdicts: set[str], with_rates: bool, agent: str, cmap: Any) -> list[Any]:
    """The legend's entries: only the verdicts the map shows."""
    from matplotlib.patches import Patch

    handles = []
    if "SAT" in verdicts:
        handles.append(
            Patch(
                color="#27ae60" if not with_rates else cmap(1.0),
                label="SAT (verified witness)" if not with_rates else f"SAT, {agent} succeeds",
            )
        )
        if with_rates:
            handles.append(Patch(color=cmap(0.0), label=f"SAT, {agent} fails"))
    if "UNSAT" in verdicts:
        handles.append(
            Patch(facecolor="#7f8c8d", hatch="xx", edgecolor="white", label="UNSAT (proved)")
        )
    if "UNKNOWN" in verdicts:
        handles.append(Patch(color="#ecf0f1", label="UNKNOWN (timeout)"))
    return handles


__all__ = ["axis_label", "plot_sweep"]
