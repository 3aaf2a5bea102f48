"""Figures of one learning run, like the paper's Figs. 6/7, 9 and 10 (docs/algorithm.md).

:func:`learning_figure` builds a four-panel :class:`matplotlib.figure.Figure` from a
:class:`pipeline.learn.LearningResult`; :func:`plot_learning` writes it as a PNG. The figure
is drawn on an Agg canvas of its own, so no global ``pyplot`` state is touched.

(a) the polygons Theta of every window in angular coordinates, one colour per
    demonstration, outliers dashed grey, Phi black, the Chebyshev centre and its circle;
(b) the vote grid as a heatmap and the consensus point (vector median);
(c) the compliance plane: each demonstration's ``phi_a``, the fitted line ``u`` and, with
    one compliant axis, the compliant direction on the 90-degree circle;
(d) the BIC of the 0-, 1- and 2-axis models.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch
from matplotlib.patches import Polygon as PolygonPatch

from cprim.pipeline.compliance import BIC_PARAMETERS
from cprim.pipeline.figure_labels import place_labels
from cprim.pipeline.learn import LearningResult
from cprim.schemas.arrays import FloatArray

#: Pixel size of the figure: FIGSIZE_IN * DPI.
FIGSIZE_IN = (16.0, 12.0)
DPI = 100
#: One colour per demonstration (the paper draws red and blue), cycled.
_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")
#: Demonstrations named one by one in legends and labels up to this many.
_MAX_NAMED = 8
_PANELS = ("polygons", "votes", "compliance", "bic")


#: File suffixes of logs, left out of a demonstration's name (its file's stem).
_LOG_SUFFIXES = (".mcap", ".csv", ".dat", ".bag", ".db3", ".json", ".npz")
#: The registry's sources name logs and segments by id (``log:<uuid>/segment:<uuid>``).
_REGISTRY_SOURCE = "log:"


def source_name(source: str, index: int) -> str:
    """How a figure names demonstration ``index`` (0-based) learned from ``source``.

    A file's stem (``trial_03`` for ``/data/trial_03.mcap``); ``demonstration <k>`` for a
    registry source (``log:<uuid>...``: ids say nothing to a reader, and the worker gives
    the robot and label instead, :func:`learning_figure`'s ``labels``) or an empty one; any
    other text as it is.
    """
    if not source or source.startswith(_REGISTRY_SOURCE):
        return f"demonstration {index + 1}"
    path = Path(source)
    if path.suffix.lower() in _LOG_SUFFIXES:
        return path.stem
    return path.name or source


def _labels(result: LearningResult, labels: Sequence[str] | None) -> list[str]:
    count = len(result.windows)
    if labels is not None:
        if len(labels) != count:
            raise ValueError(f"{len(labels)} labels given for {count} demonstrations")
        return [_short(str(label)) for label in labels]
    evidence = result.record.evidence
    sources = [d.source for d in evidence.demonstrations] if evidence else []
    return [_short(source_name(sources[i] if i < len(sources) else "", i)) for i in range(count)]


def _short(label: str, width: int = 40) -> str:
    return label if len(label) <= width else label[: width - 1] + "…"


def _square_limits(result: LearningResult) -> tuple[FloatArray, FloatArray]:
    """The x and y limits (degrees) of panels (a) and (b): a padded square around all Theta."""
    points = np.degrees(result.polygons.vertices_rad.reshape(-1, 2))
    low, high = points.min(axis=0), points.max(axis=0)
    middle, half = 0.5 * (low + high), 0.55 * float(np.max(high - low))
    return middle[0] + np.array([-half, half]), middle[1] + np.array([-half, half])


def _angular_axes(ax: Axes, symbol: str, limits: tuple[FloatArray, FloatArray]) -> None:
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(rf"${symbol}_x$ (deg)")
    ax.set_ylabel(rf"${symbol}_y$ (deg)")
    ax.grid(visible=True, linewidth=0.4, alpha=0.5)


def _legend_right(ax: Axes, handles: list[Artist] | None = None) -> None:
    handles = handles or ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=10)


def _mark(ax: Axes, xy: FloatArray, style: str, size: float, label: str, **kwargs: Any) -> None:
    """Markers at ``xy`` (2,) or (K, 2); ``style`` is marker then colour, e.g. ``"x red"``."""
    marker, colour = style.split()
    points = np.atleast_2d(xy)
    kwargs.setdefault("markeredgewidth", size / 5.0)
    ax.plot(*points.T, marker=marker, color=colour, ms=size, ls="none", label=label, **kwargs)


def _draw_polygons(ax: Axes, result: LearningResult, labels: list[str]) -> None:
    """Panel (a), Figs. 6/7: Theta per demonstration, outliers, Phi, Chebyshev centre."""
    rings = np.degrees(result.polygons.vertices_rad)
    named = len(labels) <= _MAX_NAMED
    handles: list[Artist] = []
    for demo, label in enumerate(labels):
        mine = (result.polygon_owner == demo) & result.inliers
        count = int(mine.sum())
        colour = _COLOURS[demo % len(_COLOURS)]
        # Light fills that stay light where a demonstration's polygons pile up.
        fill = float(np.clip(0.5 / max(count, 1), 0.005, 0.15))
        edge = float(np.clip(8.0 / max(count, 1), 0.15, 0.9))
        face, line = to_rgba(colour, fill), to_rgba(colour, edge)
        ax.add_collection(PolyCollection(list(rings[mine]), fc=[face], ec=[line], lw=0.8))
        text = f"{label} ({count} inlier windows)"
        handles += [Patch(fc=to_rgba(colour, 0.25), ec=colour, label=text)] if named else []
    if not named:
        text = f"{len(labels)} demonstrations, one colour each"
        handles.append(Patch(fc="0.85", ec="0.4", label=text))
    outliers = ~result.inliers
    if outliers.any():
        text = f"outliers ({int(outliers.sum())} windows)"
        dashed = PolyCollection(list(rings[outliers]), fc="none", ec="0.45", ls="--", lw=0.7)
        ax.add_collection(dashed).set_label(text)
    phi = np.degrees(result.phi_rad)
    text = r"$\Phi$ (intersection of inliers)"
    ax.add_patch(PolygonPatch(phi, closed=True, fc="0.05", ec="black", alpha=0.85, label=text))
    center = np.degrees(result.center_rad)
    margin = float(np.degrees(result.margin_rad))
    text = f"inscribed circle, margin {margin:.2f}°"
    ax.add_patch(Circle((center[0], center[1]), margin, fill=False, ec="gold", lw=1.8, label=text))
    _mark(ax, center, "o gold", 7, r"Chebyshev centre of $\Phi$", markeredgecolor="black")
    chosen = np.degrees(result.chosen_rad)
    text = r"chosen direction $\phi^*$ (least squares in $\Phi$)"
    _mark(ax, chosen, "* red", 12, text, markeredgecolor="black")
    _angular_axes(ax, r"\theta", _square_limits(result))
    ax.set_title(r"(a) constraint polygons $\Theta$ and feasible region $\Phi$")
    _legend_right(ax, handles + ax.get_legend_handles_labels()[0])


def _draw_votes(fig: Figure, ax: Axes, result: LearningResult) -> None:
    """Panel (b), Fig. 10: the vote grid and the consensus point."""
    grid = result.grid
    rows, columns = grid.counts.shape
    x0, y0 = np.degrees(grid.origin_rad)
    cell = float(np.degrees(grid.cell_rad))
    extent = (x0, x0 + columns * cell, y0, y0 + rows * cell)
    image = ax.imshow(grid.counts, "inferno", origin="lower", extent=extent, interpolation="none")
    fig.colorbar(image, ax=ax, label="polygons containing the cell", shrink=0.85)
    phi = np.degrees(np.vstack([result.phi_rad, result.phi_rad[:1]]))
    ax.plot(phi[:, 0], phi[:, 1], color="cyan", linewidth=1.0, label=r"$\Phi$")
    text = f"consensus (vector median), {int(grid.counts.max())} votes"
    _mark(ax, np.degrees(result.consensus_rad), "+ lime", 16, text)
    ax.set_facecolor(image.cmap(0))  # outside the grid no polygon votes
    _angular_axes(ax, r"\theta", _square_limits(result))
    ax.grid(visible=False)
    ax.set_title(
        f"(b) vote grid, {cell:g}° cells\n{int(result.inliers.sum())} of "
        f"{len(result.inliers)} polygons contain the consensus"
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=10)


def _draw_compliance(ax: Axes, result: LearningResult) -> None:
    """Panel (c), Fig. 9: ``phi_a``, the line ``u`` and the compliant direction.

    The names of the demonstrations are put in after the layout (:func:`_label_compliance`).
    """
    model = result.compliance
    phi = np.degrees(model.phi_rad)
    turn = np.linspace(0.0, 2.0 * np.pi, 361)
    text = "90°: perpendicular to the direction"
    ax.plot(90.0 * np.cos(turn), 90.0 * np.sin(turn), color="black", lw=1.2, label=text)
    line: FloatArray = 90.0 * model.line_rad
    ax.plot(*np.outer([-1.0, 1.0], line).T, color="blue", lw=1.8, label=r"fitted line $u$")
    text = r"desired direction $\hat v_d^*$ (origin)"
    _mark(ax, np.zeros(2), "o black", 8, text, markerfacecolor="none", markeredgewidth=1.5)
    used = model.used
    _mark(ax, phi[used], "x green", 11, r"$\phi_a$ of each demonstration")
    psi = np.degrees(model.psi_rad)
    _mark(ax, psi[used], "o blue", 6, r"$\psi$: the part contact explains (fitted)")
    if not used.all():
        _mark(ax, phi[~used], "x 0.5", 11, r"$\phi_a$ left out (disagrees)")
    if model.n_axes == 1:
        _mark(ax, line, "x red", 16, "compliant direction")
    half = _compliance_half_width(phi, psi)
    view = np.array([-half, half])
    _angular_axes(ax, r"\phi", (view, view))
    ticks = np.arange(-45.0 * np.floor(half / 45.0), half + 1e-9, 45.0)
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.set_title(f"(c) compliance plane: {_axes_text(model.n_axes)} chosen")
    _legend_right(ax)


def _compliance_half_width(*points_deg: FloatArray) -> float:
    """Half the side of panel (c), degrees: the 90-degree circle and every point, padded.

    A demonstration may lie past the circle (it moved more than 90 degrees away from the
    learned direction, e.g. up a wall): the panel grows to show it rather than clip it.
    """
    stacked = np.vstack([np.reshape(p, (-1, 2)) for p in points_deg])
    finite = np.abs(stacked[np.isfinite(stacked).all(axis=1)])
    reach = max(90.0, float(finite.max())) if finite.size else 90.0
    return reach * 7.0 / 6.0  # 105 degrees around the circle alone, as the paper's Fig. 9


def _label_compliance(ax: Axes, result: LearningResult, labels: list[str]) -> None:
    """Name each demonstration's ``phi_a`` in panel (c), the names apart (after layout)."""
    if len(labels) > 2 * _MAX_NAMED:
        return
    model = result.compliance
    phi = np.degrees(model.phi_rad)
    shown = np.asarray(np.isfinite(phi).all(axis=1), dtype=bool)
    texts = [label for label, keep in zip(labels, shown.tolist(), strict=True) if keep]
    # Off the origin, the fitted points and the compliant direction too.
    avoid = np.vstack([np.zeros((1, 2)), np.degrees(model.psi_rad), 90.0 * model.line_rad])
    backing = {"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.75}
    place_labels(
        ax, phi[shown], texts, marker_pt=11.0, avoid=avoid, color="darkgreen", bbox=backing
    )


def _axes_text(n_axes: int) -> str:
    return f"{n_axes} compliant {'axis' if n_axes == 1 else 'axes'}"


def _draw_bic(ax: Axes, result: LearningResult) -> None:
    """Panel (d): BIC of the 0-, 1- and 2-axis models, the chosen (lowest) one highlighted."""
    bic = result.compliance.bic
    chosen = result.compliance.n_axes
    colours = ["tab:blue" if i == chosen else "0.75" for i in range(len(bic))]
    names = [f"{i} {'axis' if i == 1 else 'axes'} (k={k})" for i, k in enumerate(BIC_PARAMETERS)]
    bars = ax.bar(names, bic, color=colours, edgecolor="black", linewidth=1.0)
    bars[chosen].set_linewidth(2.5)
    ax.bar_label(bars, labels=[f"{value:.2f}" for value in bic], padding=4, fontsize=11)
    ax.axhline(0.0, color="black", linewidth=0.8)
    low, high = float(min(bic.min(), 0.0)), float(max(bic.max(), 0.0))
    pad = 0.15 * max(high - low, 1.0)
    ax.set_ylim(low - pad, high + pad)
    ax.set_ylabel(r"BIC $= k \ln n - 2 \ln L$")
    ax.grid(visible=True, axis="y", linewidth=0.4, alpha=0.5)
    n = int(result.compliance.used.sum())
    ax.set_title(f"(d) model choice, n = {n}: lowest BIC wins ({_axes_text(chosen)})")


def learning_figure(
    result: LearningResult, *, title: str | None = None, labels: Sequence[str] | None = None
) -> Figure:
    """Build the four-panel figure of one learning run.

    Parameters
    ----------
    result
        What :func:`pipeline.learn.analyse` returned.
    title
        First line of the suptitle (e.g. the scene); the second states the result.
    labels
        A name per demonstration for the legends and labels (e.g. ``robot_7 · funnel 2``,
        the robot and the teach label); default: :func:`source_name` of each source.

    Returns
    -------
    matplotlib.figure.Figure
        ``FIGSIZE_IN`` at ``DPI``, on its own Agg canvas. Its panel axes carry the labels
        ``"polygons"``, ``"votes"``, ``"compliance"`` and ``"bic"`` (``Axes.get_label``).
    """
    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI, layout="compressed")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2).ravel()
    for ax, name in zip(axes, _PANELS, strict=True):
        ax.set_label(name)
    names = _labels(result, labels)
    _draw_polygons(axes[0], result, names)
    _draw_votes(fig, axes[1], result)
    _draw_compliance(axes[2], result)
    _draw_bic(axes[3], result)
    x, y, z = result.record.direction
    summary = (
        f"direction ({x:+.3f}, {y:+.3f}, {z:+.3f}) in '{result.record.frame_id}'   "
        f"{_axes_text(result.compliance.n_axes)}   "
        f"margin {np.degrees(result.margin_rad):.2f}°   "
        f"{len(names)} demonstrations, {len(result.polygons)} windows"
    )
    fig.suptitle(f"{title}\n{summary}" if title else summary, fontsize=15)
    fig.draw_without_rendering()  # lay out, so that the labels are placed as drawn
    _label_compliance(axes[2], result, names)
    fig.set_layout_engine("none")  # keep that layout: the labels were placed for it
    return fig


def plot_learning(
    result: LearningResult,
    path: Path,
    *,
    title: str | None = None,
    labels: Sequence[str] | None = None,
) -> Path:
    """Write the figure of :func:`learning_figure` to ``path`` as a PNG.

    Parameters
    ----------
    result
        What :func:`pipeline.learn.analyse` returned.
    path
        The PNG to write; its parent directory is created.
    title
        First line of the suptitle.
    labels
        A name per demonstration (:func:`learning_figure`).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    learning_figure(result, title=title, labels=labels).savefig(path, format="png", dpi=DPI)
    return path
