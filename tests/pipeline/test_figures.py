"""The learning figure: a readable PNG of the expected size, the paper's markers, names
that say which robot and demonstration (never an id), panel (c) showing every point, and
labels that do not overlap (measured with the Agg renderer)."""

from __future__ import annotations

import re
import uuid

import numpy as np
import pytest
from matplotlib.image import imread
from matplotlib.text import Text

from cprim.pipeline import analyse
from cprim.pipeline.figure_labels import separate
from cprim.pipeline.figures import (
    DPI,
    FIGSIZE_IN,
    learning_figure,
    plot_learning,
    source_name,
)
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import Demonstration

RATE_HZ = 100.0
SPEED_M_S = 0.03
DURATION_S = 3.0
MU = 0.25
NORMAL_N = 5.0
S45 = np.sqrt(0.5)


def sliding(normal, slide, seed: int, source: str, duration_s: float = DURATION_S) -> Demonstration:
    """Straight sliding along ``slide`` on a plane with outward ``normal``, Coulomb friction.

    The force of the environment on the tool is ``N n - mu N v_hat`` (paper eq. 1, steady).
    """
    n = np.asarray(normal, dtype=float)
    v = np.asarray(slide, dtype=float)
    assert abs(n @ v) < 1e-12
    rng = np.random.default_rng(seed)
    t_s = np.arange(round(duration_s * RATE_HZ) + 1) / RATE_HZ
    t_ns = np.round(t_s * 1e9).astype(np.int64)
    position = np.array([0.1, 0.2, 0.3]) + SPEED_M_S * t_s[:, None] * v
    force = NORMAL_N * n - MU * NORMAL_N * v
    return Demonstration(
        source=source,
        pose_t_ns=t_ns,
        position_m=position + rng.normal(0.0, 2e-5, size=position.shape),
        wrench_t_ns=t_ns,
        force_n=force + rng.normal(0.0, 0.05, size=(len(t_s), 3)),
    )


def funnel_demos() -> list[Demonstration]:
    """Down two perpendicular sides of a 45-degree funnel (axis -z): 2 compliant axes."""
    return [
        sliding((-S45, 0.0, S45), (-S45, 0.0, -S45), 1, "funnel +x side"),
        sliding((0.0, -S45, S45), (0.0, -S45, -S45), 2, "funnel +y side"),
    ]


def groove_demos() -> list[Demonstration]:
    """Down the two walls of a 90-degree V-groove along x (axis -z): 1 compliant axis."""
    return [
        sliding((0.0, -S45, S45), (0.0, -S45, -S45), 3, "groove wall A"),
        sliding((0.0, S45, S45), (0.0, S45, -S45), 4, "groove wall B"),
    ]


def _panel(fig, name: str):
    (ax,) = [ax for ax in fig.axes if ax.get_label() == name]
    return ax


def _red_crosses(ax) -> list:
    return [
        line for line in ax.get_lines() if line.get_marker() == "x" and line.get_color() == "red"
    ]


@pytest.mark.parametrize(("demos", "n_axes"), [(funnel_demos, 2), (groove_demos, 1)])
def test_png_has_the_expected_size_and_content(tmp_path, demos, n_axes):
    result = analyse(demos())
    assert result.compliance.n_axes == n_axes
    path = plot_learning(result, tmp_path / "sub" / "learning.png", title="hand-built")
    assert path == tmp_path / "sub" / "learning.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = imread(path)
    width, height = (round(side * DPI) for side in FIGSIZE_IN)
    assert pixels.shape[:2] == (height, width)
    assert float(pixels[..., :3].var()) > 0.0


def test_figure_has_four_panels_and_the_red_cross_only_with_one_axis():
    groove = learning_figure(analyse(groove_demos()))
    panels = [ax for ax in groove.axes if ax.get_label() != "<colorbar>"]
    assert sorted(ax.get_label() for ax in panels) == ["bic", "compliance", "polygons", "votes"]
    (cross,) = _red_crosses(_panel(groove, "compliance"))
    # The compliant direction lies on the 90-degree circle, along the fitted line u.
    x, y = cross.get_xdata()[0], cross.get_ydata()[0]
    assert np.hypot(x, y) == pytest.approx(90.0)
    # Walls A and B are mirror images across the groove: u is along y in this projection.
    assert abs(y) > 89.0

    funnel = learning_figure(analyse(funnel_demos()))
    assert _red_crosses(_panel(funnel, "compliance")) == []


def test_bic_panel_highlights_the_chosen_model_and_names_k():
    result = analyse(groove_demos())
    ax = _panel(learning_figure(result), "bic")
    ticks = [label.get_text() for label in ax.get_xticklabels()]
    assert ticks == ["0 axes (k=0)", "1 axis (k=2)", "2 axes (k=3)"]
    widths = [patch.get_linewidth() for patch in ax.patches]
    assert int(np.argmax(widths)) == result.compliance.n_axes == 1
    texts = [text.get_text() for text in ax.texts]
    assert texts == [f"{value:.2f}" for value in result.compliance.bic]


def test_outlier_polygons_are_drawn_dashed():
    # 1 s sliding along a ceiling in +x: its polygons contradict the groove's, and lose the vote.
    ceiling = sliding((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), 5, "ceiling", duration_s=1.0)
    result = analyse([*groove_demos(), ceiling])
    outliers = int((~result.inliers).sum())
    assert outliers > 0
    assert not result.inliers[result.polygon_owner == 2].any()
    ax = _panel(learning_figure(result), "polygons")
    dashed = [c for c in ax.collections if c.get_linestyle()[0][1] is not None]
    assert [len(c.get_paths()) for c in dashed] == [outliers]
    assert dashed[0].get_label() == f"outliers ({outliers} windows)"


# --- names, limits and labels (issue 13, "Figures") -------------------------------------

UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}")


def _texts(fig) -> list[str]:
    """Every text the figure draws: titles, labels, annotations and legend entries."""
    return [text.get_text() for text in fig.findobj(Text)]


def _legend_texts(ax) -> list[str]:
    return [text.get_text() for text in ax.get_legend().get_texts()]


def _registry(demos):
    """As the worker reads them: sources name the log and segment by id."""
    ids = [str(uuid.UUID(int=i + 1)) for i in range(2 * len(demos))]
    return [
        demo.model_copy(update={"source": f"log:{ids[2 * i]}/segment:{ids[2 * i + 1]}"})
        for i, demo in enumerate(demos)
    ]


def test_legends_use_the_given_names_and_never_an_id():
    names = ["robot_7 · groove 1", "robot_8 · groove 1"]
    fig = learning_figure(analyse(_registry(groove_demos())), labels=names)
    legend = _legend_texts(_panel(fig, "polygons"))
    assert [t.split(" (")[0] for t in legend[:2]] == names
    annotations = [a.get_text() for a in _panel(fig, "compliance").texts]
    assert sorted(annotations) == sorted(names)
    assert not [t for t in _texts(fig) if UUID.search(t) or "log:" in t]


def test_without_names_registry_sources_are_numbered_and_files_named_by_stem():
    fig = learning_figure(analyse(_registry(groove_demos())))
    legend = _legend_texts(_panel(fig, "polygons"))
    assert [t.split(" (")[0] for t in legend[:2]] == ["demonstration 1", "demonstration 2"]
    assert not [t for t in _texts(fig) if UUID.search(t)]
    assert source_name("/data/robot_7/trial_03.mcap", 0) == "trial_03"
    assert source_name("groove-1.5", 0) == "groove-1.5"  # not a file: as it is
    assert source_name("", 4) == "demonstration 5"


def test_a_name_per_demonstration_is_required():
    with pytest.raises(ValueError, match="1 labels given for 2 demonstrations"):
        learning_figure(analyse(groove_demos()), labels=["only one"])


def _up_the_wall() -> Demonstration:
    """Sliding up and along +x, 120 degrees from the groove's direction (-z)."""
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    return sliding((-s, 0.0, c), (c, 0.0, s), 6, "up the wall", duration_s=2.0)


def test_panel_c_shows_a_demonstration_beyond_100_degrees():
    result = analyse([*groove_demos(), _up_the_wall()])
    phi = np.degrees(result.compliance.phi_rad)
    assert float(np.abs(phi).max()) > 110.0  # the case: the old fixed view was +-105
    ax = _panel(learning_figure(result), "compliance")
    (x_low, x_high), (y_low, y_high) = ax.get_xlim(), ax.get_ylim()
    points = np.vstack([phi, np.degrees(result.compliance.psi_rad)])
    points = points[np.isfinite(points).all(axis=1)]
    assert (points[:, 0] > x_low).all()
    assert (points[:, 0] < x_high).all()
    assert (points[:, 1] > y_low).all()
    assert (points[:, 1] < y_high).all()
    # The grey cross of the left-out demonstration is drawn, and inside the view.
    (grey,) = [line for line in ax.get_lines() if line.get_color() == "0.5"]
    assert x_low < float(grey.get_xdata()[0]) < x_high
    # Without such a demonstration the view stays the paper's: the circle, padded.
    plain = _panel(learning_figure(analyse(groove_demos())), "compliance")
    assert plain.get_xlim() == pytest.approx((-105.0, 105.0))


def test_labels_of_clustered_points_do_not_overlap(tmp_path):
    # Four demonstrations a few degrees apart, their phi_a within a marker's width.
    demos = funnel_set([0.0, 4.0, 8.0, 12.0, 90.0, 200.0], seed=3)
    names = [f"robot_7 · funnel {i + 1}" for i in range(len(demos))]
    result = analyse(demos)
    fig = learning_figure(result, labels=names)
    path = tmp_path / "figure.png"
    fig.savefig(path, dpi=DPI)  # as plot_learning draws it: the boxes measured are the drawn
    renderer = fig.canvas.get_renderer()
    ax = _panel(fig, "compliance")
    # The labels' drawn boxes (their white backing), without the leader lines.
    boxes = [a.get_bbox_patch().get_window_extent(renderer) for a in ax.texts]
    assert len(boxes) == len(names)
    clustered = np.degrees(result.compliance.phi_rad)[:4]
    spread_px = np.ptp(ax.transData.transform(clustered), axis=0)
    assert spread_px[1] < boxes[0].height * 3  # the labels would pile up where they start
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not a.overlaps(b), (a, b)
    frame = ax.get_window_extent(renderer)
    for box in boxes:
        assert frame.x0 <= box.x0
        assert box.x1 <= frame.x1
        assert frame.y0 <= box.y0
        assert box.y1 <= frame.y1


def test_separate_moves_boxes_apart_and_keeps_them_inside():
    same = np.array([[10.0, 10.0, 50.0, 20.0]] * 3)
    marker = np.array([[0.0, 0.0, 12.0, 12.0]])
    bounds = np.array([0.0, 0.0, 200.0, 200.0])
    moved = separate(same, marker, bounds)
    assert moved.shape == (3, 4)
    assert np.allclose(moved[:, 2] - moved[:, 0], 40.0)  # sizes kept
    assert np.allclose(moved[:, 3] - moved[:, 1], 10.0)
    for i in range(3):
        for j in range(i + 1, 3):
            apart_x = moved[i, 0] >= moved[j, 2] or moved[j, 0] >= moved[i, 2]
            apart_y = moved[i, 1] >= moved[j, 3] or moved[j, 1] >= moved[i, 3]
            assert apart_x or apart_y
        clear_x = moved[i, 0] >= marker[0, 2] or moved[i, 2] <= marker[0, 0]
        clear_y = moved[i, 1] >= marker[0, 3] or moved[i, 3] <= marker[0, 1]
        assert clear_x or clear_y
    assert (moved[:, :2] >= 0.0).all()
    assert (moved[:, 2:] <= 200.0).all()
    # Apart already: left where they are.
    apart = np.array([[100.0, 100.0, 120.0, 110.0], [150.0, 150.0, 170.0, 160.0]])
    assert np.array_equal(separate(apart, np.zeros((0, 4)), bounds), apart)
