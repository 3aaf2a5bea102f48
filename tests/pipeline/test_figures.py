"""The learning figure: a readable PNG of the expected size, and the paper's markers."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread

from cprim.pipeline import analyse
from cprim.pipeline.figures import DPI, FIGSIZE_IN, learning_figure, plot_learning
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
    assert ticks == ["0 axes (k=0)", "1 axis (k=1)", "2 axes (k=2)"]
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
