"""Point labels that do not overlap: boxes pushed apart in display space, then drawn.

:func:`place_labels` annotates points of an axes so that no two label boxes overlap, nor a
label box a point's marker, where the axes leave room: each label starts up and to the right
of its point; :func:`separate` then moves the boxes apart, repeatedly, along the axis of
least overlap of each overlapping pair (both boxes half the overlap; a box overlapping a
marker, which stays, all of it), keeping them inside the axes. A label moved away from its
point is joined to it by a thin line.

Call it after the figure's layout has run (``Figure.draw_without_rendering``) and with the
axes' limits set: the boxes are measured in pixels for the axes as they will be drawn. The
labels take no part in later layouts (``set_in_layout(False)``), so a layout run again keeps
them where they were put.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.text import Annotation

from cprim.schemas.arrays import FloatArray

#: Where a label starts, points right of and above its point.
START_OFFSET_PT = (6.0, 6.0)
#: Gap kept between two text boxes, pixels (more than twice the backing box's pad).
GAP_PX = 4.0
#: A label moved more than this from its start gets a line to its point, pixels.
LEADER_PX = 10.0
_MAX_ROUNDS = 400
#: Overlaps below this are rounding (a push leaves boxes exactly the gap apart), pixels.
_TOLERANCE_PX = 1e-3


def _overlap(a: FloatArray, b: FloatArray) -> tuple[float, float]:
    """Overlap (x, y) of boxes ``[x0, y0, x1, y1]`` widened by the gap (<= 0: apart)."""
    dx = min(a[2], b[2]) - max(a[0], b[0]) + GAP_PX
    dy = min(a[3], b[3]) - max(a[1], b[1]) + GAP_PX
    return float(dx), float(dy)


def _push(a: FloatArray, b: FloatArray, order: int) -> FloatArray:
    """The shift (x, y) that moves box ``a`` clear of box ``b`` along the axis of least overlap.

    ``order`` breaks the case of boxes with the same centre: +1 moves ``a`` up, -1 down.
    """
    dx, dy = _overlap(a, b)
    centre_a = 0.5 * (a[:2] + a[2:])
    centre_b = 0.5 * (b[:2] + b[2:])
    away = centre_a - centre_b
    if dx < dy:
        sign = np.sign(away[0]) or float(order)
        return np.array([sign * dx, 0.0])
    sign = np.sign(away[1]) or float(order)
    return np.array([0.0, sign * dy])


def _inside(box: FloatArray, bounds: FloatArray) -> FloatArray:
    """``box`` moved (not resized) into ``bounds`` ``[x0, y0, x1, y1]`` where it fits."""
    shift = np.zeros(2)
    for axis in (0, 1):
        low, high = bounds[axis], bounds[axis + 2]
        if box[axis + 2] > high:
            shift[axis] = high - box[axis + 2]
        if box[axis] + shift[axis] < low:
            shift[axis] = low - box[axis]
    return box + np.tile(shift, 2)


def separate(boxes: FloatArray, fixed: FloatArray, bounds: FloatArray) -> FloatArray:
    """Move ``boxes`` apart until none overlaps another or a ``fixed`` box.

    Parameters
    ----------
    boxes
        Shape (N, 4): label boxes ``[x0, y0, x1, y1]``, pixels.
    fixed
        Shape (M, 4): boxes that stay (the points' markers), pixels.
    bounds
        Shape (4,): the box every label is kept inside, pixels.

    Returns
    -------
    numpy.ndarray
        Shape (N, 4): the boxes, moved (same sizes). Where there is no room (more labels
        than the bounds hold), the last round's boxes, which may still overlap.
    """
    moved = np.array(boxes, dtype=np.float64).reshape(-1, 4)
    obstacles = np.array(fixed, dtype=np.float64).reshape(-1, 4)
    area = np.asarray(bounds, dtype=np.float64)
    for _ in range(_MAX_ROUNDS):
        shifts = np.zeros((len(moved), 2))
        for i in range(len(moved)):
            for j in range(i + 1, len(moved)):
                if min(_overlap(moved[i], moved[j])) > _TOLERANCE_PX:
                    half = 0.5 * _push(moved[i], moved[j], +1)
                    shifts[i] += half
                    shifts[j] -= half
            for obstacle in obstacles:
                if min(_overlap(moved[i], obstacle)) > _TOLERANCE_PX:
                    shifts[i] += _push(moved[i], obstacle, +1)
        if not shifts.any():
            break
        moved = np.array(
            [_inside(box + np.tile(s, 2), area) for box, s in zip(moved, shifts, strict=True)]
        )
    return moved


def _marker_boxes(ax: Axes, points_px: FloatArray, marker_pt: float) -> FloatArray:
    half = 0.5 * (marker_pt + 2.0) * ax.figure.dpi / 72.0  # with the marker's edge
    return np.hstack([points_px - half, points_px + half])


def place_labels(
    ax: Axes,
    points: FloatArray,
    texts: Sequence[str],
    *,
    marker_pt: float = 11.0,
    avoid: FloatArray | None = None,
    **text_kwargs: Any,
) -> list[Annotation]:
    """Label each of ``points`` (data coordinates) with its text, the labels apart.

    Parameters
    ----------
    ax
        The axes, laid out and with its limits set (module docstring).
    points
        Shape (N, 2): the labelled points, data coordinates.
    texts
        One label per point.
    marker_pt
        Size of the points' markers, points: labels keep off them.
    avoid
        Shape (K, 2): other markers (data coordinates, of ``marker_pt``) to keep off.
    **text_kwargs
        For each label's :class:`matplotlib.text.Annotation` (colour, size).

    Returns
    -------
    list of matplotlib.text.Annotation
        The labels, in the order of ``points``.
    """
    xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    renderer = ax.figure.canvas.get_renderer()  # type: ignore[attr-defined]
    scale = 72.0 / ax.figure.dpi
    drafts = [
        ax.annotate(t, tuple(p), START_OFFSET_PT, textcoords="offset points", **text_kwargs)
        for p, t in zip(xy, texts, strict=True)
    ]
    start = np.array([d.get_window_extent(renderer).extents for d in drafts]).reshape(-1, 4)
    for draft in drafts:
        draft.remove()
    others = np.zeros((0, 2)) if avoid is None else np.asarray(avoid, dtype=np.float64)
    markers = np.vstack([xy, others.reshape(-1, 2)])
    markers = markers[np.isfinite(markers).all(axis=1)]
    markers_px = ax.transData.transform(markers) if len(markers) else np.zeros((0, 2))
    bounds = np.asarray(ax.get_window_extent(renderer).extents)
    final = separate(start, _marker_boxes(ax, markers_px, marker_pt), bounds)
    labels = []
    for p, t, before, after in zip(xy, texts, start, final, strict=True):
        shift_px = after[:2] - before[:2]
        offset = (
            START_OFFSET_PT[0] + scale * shift_px[0],
            START_OFFSET_PT[1] + scale * shift_px[1],
        )
        extra: dict[str, Any] = {}
        if float(np.hypot(*shift_px)) > LEADER_PX:
            colour = text_kwargs.get("color", "black")
            extra["arrowprops"] = {"arrowstyle": "-", "lw": 0.6, "color": colour, "shrinkB": 4}
        label = ax.annotate(t, tuple(p), offset, textcoords="offset points", **text_kwargs, **extra)
        label.set_in_layout(False)
        labels.append(label)
    return labels


__all__ = ["GAP_PX", "place_labels", "separate"]
