"""The demo's execution figure: stops over the goal, a key by success, the groove's goal a line.

Real matplotlib (Agg canvas) on rows made from the cell's own scenes and goals; the runs are
hand-placed (a stop on the goal, one short of it), since what is checked is the drawing.
"""

import numpy as np
import pytest
from matplotlib.lines import AxLine, Line2D

from cprim.services.demo.executions_figure import executions_figure
from cprim.services.demo.report import Row, plot_executions
from cprim.services.sim.scenes import build_scene


def _row(scene: str, primitive: str, successes: tuple[bool, ...]) -> Row:
    goal = build_scene(scene).goal
    starts = goal.point_m + np.array([[0.03, 0.02, 0.04], [-0.02, 0.03, 0.05], [0.0, -0.03, 0.03]])
    finals = np.array([goal.point_m, goal.point_m, goal.point_m + np.array([0.0, 0.004, 0.01])])
    return Row(
        primitive=primitive,
        version=1,
        direction=(0.0, 0.0, -1.0),
        axes=2 if primitive == "funnel" else 1,
        expected_axes=2 if primitive == "funnel" else 1,
        scene=scene,
        successes=successes,
        distances_m=(0.0, 0.0, 0.01),
        peak_force_n=12.0,
        reports=3,
        starts_m=starts,
        finals_m=finals,
        goal_m=goal.point_m,
        goal_direction=goal.direction,
    )


@pytest.fixture(scope="module")
def figure():
    rows = [
        _row("funnel-shifted", "funnel", (True, True, False)),
        _row("groove", "groove", (True, True, True)),
    ]
    return executions_figure(rows)


def _axes(figure, primitive, scene):
    found = [ax for ax in figure.axes if ax.get_label().startswith(f"{primitive}/{scene}/")]
    assert len(found) == 2  # top and side view
    return found


def _stops(ax):
    return [line for line in ax.get_lines() if line.get_marker() in {"x", "D"}]


def _stars(ax):
    return [line for line in ax.get_lines() if line.get_marker() == "*"]


def test_stops_are_drawn_over_the_goal(figure):
    for ax in figure.axes:
        goals = _stars(ax) + [line for line in ax.get_lines() if isinstance(line, AxLine)]
        assert len(goals) == 1
        stops = _stops(ax)
        assert len(stops) == 3
        assert min(stop.get_zorder() for stop in stops) > goals[0].get_zorder()


def test_stops_are_keyed_by_success(figure):
    for ax in _axes(figure, "funnel", "funnel-shifted"):
        stops = _stops(ax)
        assert [line.get_marker() for line in stops] == ["x", "x", "D"]
        assert [line.get_label() for line in stops] == [
            "stop, succeeded",
            "stop, succeeded",
            "stop, failed",
        ]
    (legend,) = figure.legends
    texts = [text.get_text() for text in legend.get_texts()]
    assert texts == [
        "start",
        "path and stop, succeeded",
        "path and stop, failed",
        "goal: the funnel's rest point",
        "goal: the groove's rest line",
    ]
    markers = [
        handle.get_marker() for handle in legend.legend_handles if isinstance(handle, Line2D)
    ]
    assert markers[:3] == ["o", "x", "D"]


def test_the_groove_goal_is_a_line_and_the_funnel_goal_a_point(figure):
    groove = build_scene("groove").goal
    for ax in _axes(figure, "groove", "groove"):
        assert _stars(ax) == []
        (line,) = [line for line in ax.get_lines() if isinstance(line, AxLine)]
        # Through the rest line's point, along x (the groove's line) in both views.
        (x1, y1), (x2, y2) = line.get_xy1(), line.get_xy2()
        assert x1 == pytest.approx(1e3 * groove.point_m[0])
        assert y2 == pytest.approx(y1)
        assert x2 != pytest.approx(x1)
    for ax in _axes(figure, "funnel", "funnel-shifted"):
        assert len(_stars(ax)) == 1
        assert not [line for line in ax.get_lines() if isinstance(line, AxLine)]


def test_titles_count_successes_and_the_png_is_written(figure, tmp_path):
    (top, _side) = _axes(figure, "funnel", "funnel-shifted")
    assert top.get_title().endswith("2 of 3 succeeded")
    rows = [_row("groove", "groove", (True, False, True))]
    path = tmp_path / "figures" / "executions.png"
    plot_executions(rows, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
