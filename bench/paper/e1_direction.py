"""E1 (Fig. 8): the error of the learned direction against the number of demonstrations.

A session is 32 funnel demonstrations in the MuJoCo cell (`funnel`: 12 plates at 45
degrees), from 4 directions at 90 degrees: demonstration ``i`` starts on the wall at azimuth
``90 (i mod 4)`` degrees (jittered by up to 5 degrees, 6 +- 0.5 cm from the axis), so every
4th comes from the same side, and each has its own teacher (push, speed, deviation, bias).
The 32 are cut into consecutive groups of 2, 4, 8 and 16 (a group of 2 is two perpendicular
sides, as the paper's method asks: one demonstration per approach direction); each group
learns a direction, and its error is the angle to the ground truth, straight down the axis.
The paper ran one session; the report runs ``Settings.e1_sessions`` of them with different
draws and pools the groups (session 1 alone is shown beside).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bench.paper import (
    ALPHA_DEG,
    DOWN,
    Advance,
    Claim,
    FloatArray,
    Outcome,
    Settings,
    TableData,
    funnel_start,
    varied_teacher,
    yes_no,
)
from pipeline.figures import plot_learning
from pipeline.geometry import angle_between_deg
from pipeline.learn import LearningResult, analyse
from schemas import Demonstration
from services.sim.cell import Cell
from services.sim.params import CellParams
from services.sim.scenes import build_scene
from services.sim.teacher import demonstrate

SESSION = 32
GROUPS = (2, 4, 8, 16)
GOAL_MEDIAN_DEG = 5.0
AZIMUTH_JITTER_DEG = 5.0
RADIUS_M = (0.055, 0.065)


@dataclass(frozen=True)
class E1Data:
    """Errors (degrees) per group size, pooled over sessions and of session 1 alone."""

    errors: dict[int, FloatArray]
    first_session: dict[int, FloatArray]
    axes: dict[int, FloatArray]
    first_pair: LearningResult
    n_sessions: int
    demo_seconds: float


def session_demonstrations(
    cell: Cell, rng: np.random.Generator, advance: Advance
) -> tuple[list[Demonstration], float]:
    """The 32 demonstrations of one session, and their simulated duration (s)."""
    demos, simulated = [], 0.0
    for i in range(SESSION):
        azimuth = 90.0 * (i % 4) + rng.uniform(-AZIMUTH_JITTER_DEG, AZIMUTH_JITTER_DEG)
        start = funnel_start(cell.scene, azimuth, rng.uniform(*RADIUS_M))
        run = demonstrate(cell, start, rng, teacher=varied_teacher(rng), source=f"funnel-{i:02d}")
        demos.append(run.demonstration)
        simulated += run.duration_s
        advance()
    return demos, simulated


def collect(settings: Settings, advance: Advance) -> E1Data:
    """Run the sessions and learn every group."""
    cell = Cell(build_scene("funnel"), CellParams())
    errors: dict[int, list[float]] = {g: [] for g in GROUPS}
    axes: dict[int, list[int]] = {g: [] for g in GROUPS}
    first: dict[int, FloatArray] = {}
    first_pair: LearningResult | None = None
    simulated = 0.0
    for session in range(settings.e1_sessions):
        demos, seconds = session_demonstrations(cell, settings.rng(1, session), advance)
        simulated += seconds
        for size in GROUPS:
            mine = []
            for k in range(SESSION // size):
                result = analyse(demos[k * size : (k + 1) * size])
                if first_pair is None:
                    first_pair = result
                mine.append(float(angle_between_deg(np.array(result.record.direction), DOWN)))
                axes[size].append(result.compliance.n_axes)
                advance()
            errors[size] += mine
            if session == 0:
                first[size] = np.array(mine)
    assert first_pair is not None
    return E1Data(
        errors={g: np.array(v) for g, v in errors.items()},
        first_session=first,
        axes={g: np.array(v, dtype=np.float64) for g, v in axes.items()},
        first_pair=first_pair,
        n_sessions=settings.e1_sessions,
        demo_seconds=simulated,
    )


def work_units(settings: Settings) -> int:
    return settings.e1_sessions * (SESSION + sum(SESSION // g for g in GROUPS))


def box_figure(data: E1Data, path: Path) -> Path:
    """Fig. 8: box plot of the error per group size (MATLAB-style boxes, as in the paper)."""
    fig = Figure(figsize=(7.0, 5.0), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    values = [data.errors[g] for g in GROUPS]
    ax.boxplot(
        values,
        tick_labels=[str(g) for g in GROUPS],
        widths=0.5,
        whis=1.5,
        boxprops={"color": "blue", "linewidth": 1.2},
        medianprops={"color": "red", "linewidth": 1.5},
        whiskerprops={"color": "black", "linestyle": "--", "linewidth": 1.0},
        capprops={"color": "black", "linewidth": 1.0},
        flierprops={"marker": "+", "markeredgecolor": "red", "markersize": 8},
    )
    rng = np.random.default_rng(0)  # jitter of the dots only
    for i, v in enumerate(values, start=1):
        ax.plot(i + rng.uniform(-0.12, 0.12, len(v)), v, ".", color="0.55", ms=3, zorder=0)
    ax.axhline(GOAL_MEDIAN_DEG, color="green", ls=":", lw=1.2)
    ax.text(
        4.45,
        GOAL_MEDIAN_DEG,
        f"goal: median at 2 <= {GOAL_MEDIAN_DEG:g}°",
        color="green",
        ha="right",
        va="bottom",
        fontsize=9,
    )
    top = max(float(max(v.max() for v in values)) * 1.15, GOAL_MEDIAN_DEG * 1.3)
    ax.set_ylim(0.0, top)
    ax.set_xlabel("number of demonstrations")
    ax.set_ylabel("error angle (deg)")
    ax.grid(visible=True, axis="y", ls=":", color="gray")
    counts = "/".join(f"{len(v)}" for v in values)
    ax.set_title(
        "Fig. 8 re-measured: error of the learned direction against -z\n"
        f"{data.n_sessions} session(s) of 32 funnel demonstrations, {counts} groups\n"
        f"(the paper's human-error bound alpha = {ALPHA_DEG:g}° is far above the top)",
        fontsize=10,
    )
    fig.savefig(path)
    return path


def run(settings: Settings, out: Path, advance: Advance) -> Outcome:
    """E1: collect, draw, and summarise."""
    began = time.perf_counter()
    data = collect(settings, advance)
    outcome = Outcome("e1", "E1 - desired direction vs number of demonstrations (Fig. 8)")
    outcome.figures.append((box_figure(data, out / "e1_fig8_boxplot.png"), "Fig. 8 re-measured"))
    pair_png = plot_learning(
        data.first_pair, out / "e1_pair_learning.png", title="E1: the first pair (0 and 90 deg)"
    )
    outcome.figures.append((pair_png, "Figs. 7b/9/10 for the first perpendicular pair"))
    rows = []
    for size in GROUPS:
        pooled, alone, axes = data.errors[size], data.first_session[size], data.axes[size]
        p25, p50, p75 = np.percentile(pooled, [25, 50, 75])
        rows.append(
            [
                str(size),
                str(len(pooled)),
                f"{p25:.2f}",
                f"{p50:.2f}",
                f"{p75:.2f}",
                f"{pooled.max():.2f}",
                f"{np.median(alone):.2f} (n={len(alone)})",
                f"{np.mean(axes == 2):.0%}",
            ]
        )
    outcome.tables.append(
        TableData(
            "E1: direction error (deg) against -z, by group size",
            [
                "demos/group",
                "groups",
                "p25",
                "median",
                "p75",
                "max",
                "session 1 median",
                "2 axes chosen",
            ],
            rows,
        )
    )
    median2 = float(np.median(data.errors[2]))
    below = all(float(np.max(v)) < ALPHA_DEG for v in data.errors.values())
    medians = [float(np.median(data.errors[g])) for g in GROUPS]
    decreasing = medians[-1] < 0.5 * medians[0]
    outcome.claims += [
        Claim(
            "E1",
            f"error below the {ALPHA_DEG:g}° human-error bound already at 2 demonstrations",
            f"median {median2:.2f}°, max {data.errors[2].max():.2f}° at 2; max over all "
            f"groups {max(float(v.max()) for v in data.errors.values()):.2f}°",
            f"median at 2 <= {GOAL_MEDIAN_DEG:g}°",
            median2 <= GOAL_MEDIAN_DEG and below,
        ),
        Claim(
            "E1",
            "error does not decrease with more demonstrations (2 -> 16)",
            "medians " + " / ".join(f"{m:.2f}" for m in medians) + "° at 2/4/8/16",
            "reported (no goal)",
            None,
        ),
    ]
    outcome.notes.append(
        f"{data.n_sessions} session(s) x 32 demonstrations ({data.demo_seconds:.0f} s "
        f"simulated). Each demonstration has its own teacher: push 5-10 N, free-space speed "
        f"4-6 cm/s, deviation 2-6°, bias 0-4°. The median falls from "
        f"{medians[0]:.2f}° at 2 to {medians[-1]:.2f}° at 16: "
        + (
            "it *does* decrease here (more windows average out the teacher's bias), unlike "
            "the paper's statement, but all errors stay far below alpha."
            if decreasing
            else "no clear decrease, as in the paper."
        )
        + f" {yes_no(median2 <= GOAL_MEDIAN_DEG)} the goal."
    )
    outcome.seconds = time.perf_counter() - began
    return outcome
