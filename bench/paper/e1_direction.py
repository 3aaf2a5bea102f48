"""E1 (Fig. 8): the error of the learned direction against the number of demonstrations.

A session is 32 funnel demonstrations in the MuJoCo cell (`funnel`: 12 plates at 45
degrees), from 4 directions at 90 degrees: demonstration ``i`` starts on the wall at azimuth
``90 (i mod 4)`` degrees (jittered by up to 5 degrees, 5.5-6.5 cm from the axis), so every
4th comes from the same side, and each has its own draw of the teacher
(:func:`bench.paper.demonstration_params`). The 32 are cut into consecutive sets of 2, 4, 8
and 16 (a set of 2 is two perpendicular sides, as the paper's method asks: one
demonstration per approach direction); each set learns a direction, and its error is the
angle to the ground truth, straight down the axis. The paper ran one session; the report
runs ``Settings.e1_sessions`` of them with different draws and pools the sets (session 1
alone is shown beside).

Beside each median stands the limit that the teacher's random per-demonstration bias sets:
a bias of a magnitude drawn from the style's range at a uniform azimuth averages down only
as 1/sqrt(n), so even a learner that recovered each demonstration's pushed direction
exactly would be off by the mean of n such vectors (a Monte Carlo here, :func:`bias_limit_deg`).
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
    Outcome,
    Settings,
    TableData,
    demonstration_params,
    funnel_start,
)
from cprim.pipeline.figures import plot_learning
from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.learn import LearningResult, analyse
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

SESSION = 32
GROUPS = (2, 4, 8, 16)
#: Goals of the median error (degrees) per set size (issue 10); 16 is reported only.
GOAL_MEDIAN_DEG = {2: 6.0, 4: 4.0, 8: 3.0}
AZIMUTH_JITTER_DEG = 5.0
RADIUS_M = (0.055, 0.065)
#: What the starts of a session are, for the claims.
STARTS = "starts 5.5-6.5 cm from the axis at azimuths 0/90/180/270 +- 5°"
SIDES = {
    2: "2 perpendicular sides",
    4: "one from each of 4 sides",
    8: "2 from each of 4 sides",
    16: "4 from each of 4 sides",
}
LIMIT_TRIALS = 100_000
#: Sub-stream of E1 for the bias limit's Monte Carlo (sessions use 0, 1, ...).
LIMIT_STREAM = 1_000_000


@dataclass(frozen=True)
class E1Data:
    """Errors (degrees) per set size, pooled over sessions and of session 1 alone."""

    errors: dict[int, FloatArray]
    first_session: dict[int, FloatArray]
    axes: dict[int, FloatArray]
    limit_deg: dict[int, float]
    first_pair: LearningResult
    n_sessions: int
    demo_seconds: float


def bias_limit_deg(
    bias_deg: tuple[float, float], count: int, rng: np.random.Generator, trials: int
) -> float:
    """Median angle of the mean of ``count`` random bias vectors, degrees.

    Parameters
    ----------
    bias_deg
        Range of the bias magnitude (uniform), degrees; the azimuth is uniform.
    count
        Demonstrations averaged.
    rng
        Source of the ``trials`` draws.
    trials
        Monte Carlo draws.

    Returns
    -------
    float
        The median over the trials of ``|mean of count tangent vectors|``, degrees.
    """
    magnitude = rng.uniform(*bias_deg, size=(trials, count))
    azimuth = rng.uniform(0.0, 2.0 * np.pi, size=(trials, count))
    mean = np.stack(
        [np.mean(magnitude * np.cos(azimuth), axis=1), np.mean(magnitude * np.sin(azimuth), axis=1)]
    )
    return float(np.median(np.hypot(*mean)))


def session_demonstrations(
    cell: Cell, style: TeachingStyle, rng: np.random.Generator, advance: Advance
) -> tuple[list[Demonstration], float]:
    """The 32 demonstrations of one session, and their simulated duration (s)."""
    demos, simulated = [], 0.0
    for i in range(SESSION):
        azimuth = 90.0 * (i % 4) + rng.uniform(-AZIMUTH_JITTER_DEG, AZIMUTH_JITTER_DEG)
        start = funnel_start(cell.scene, azimuth, rng.uniform(*RADIUS_M))
        teacher, sensor = demonstration_params(style, rng)
        run = demonstrate(
            cell, start, rng, teacher=teacher, sensor=sensor, source=f"funnel-{i:02d}"
        )
        demos.append(run.demonstration)
        simulated += run.duration_s
        advance()
    return demos, simulated


def collect(settings: Settings, style: TeachingStyle, advance: Advance) -> E1Data:
    """Run the sessions and learn every set."""
    cell = Cell(build_scene("funnel"), CellParams())
    errors: dict[int, list[float]] = {g: [] for g in GROUPS}
    axes: dict[int, list[int]] = {g: [] for g in GROUPS}
    first: dict[int, FloatArray] = {}
    first_pair: LearningResult | None = None
    simulated = 0.0
    for session in range(settings.e1_sessions):
        demos, seconds = session_demonstrations(cell, style, settings.rng(1, session), advance)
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
    limit_rng = settings.rng(1, LIMIT_STREAM)
    return E1Data(
        errors={g: np.array(v) for g, v in errors.items()},
        first_session=first,
        axes={g: np.array(v, dtype=np.float64) for g, v in axes.items()},
        limit_deg={g: bias_limit_deg(style.bias_deg, g, limit_rng, LIMIT_TRIALS) for g in GROUPS},
        first_pair=first_pair,
        n_sessions=settings.e1_sessions,
        demo_seconds=simulated,
    )


def work_units(settings: Settings) -> int:
    return settings.e1_sessions * (SESSION + sum(SESSION // g for g in GROUPS))


def box_figure(data: E1Data, style: TeachingStyle, path: Path) -> Path:
    """Fig. 8: box plot of the error per set size, with the goals and the bias limit."""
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
    for i, size in enumerate(GROUPS, start=1):
        if size in GOAL_MEDIAN_DEG:
            goal = GOAL_MEDIAN_DEG[size]
            ax.hlines(goal, i - 0.35, i + 0.35, color="green", ls=":", lw=1.6)
        ax.hlines(data.limit_deg[size], i - 0.35, i + 0.35, color="purple", ls="-.", lw=1.2)
    ax.plot([], [], color="green", ls=":", label="goal of the median")
    ax.plot([], [], color="purple", ls="-.", label="bias limit (median)")
    ax.legend(loc="upper right", fontsize=9)
    top = max(float(max(v.max() for v in values)) * 1.15, max(GOAL_MEDIAN_DEG.values()) * 1.3)
    ax.set_ylim(0.0, top)
    ax.set_xlabel("number of demonstrations")
    ax.set_ylabel("error angle (deg)")
    ax.grid(visible=True, axis="y", ls=":", color="gray")
    counts = "/".join(f"{len(v)}" for v in values)
    ax.set_title(
        f"Fig. 8 re-measured ({style.name} teacher): error of the learned direction\n"
        f"{data.n_sessions} session(s) of 32 funnel demonstrations, {counts} sets\n"
        f"(the paper's human-error bound alpha = {ALPHA_DEG:g}°)",
        fontsize=10,
    )
    fig.savefig(path)
    return path


def _row(data: E1Data, size: int) -> list[str]:
    pooled, alone, axes = data.errors[size], data.first_session[size], data.axes[size]
    p25, p50, p75, p90 = np.percentile(pooled, [25, 50, 75, 90])
    goal = GOAL_MEDIAN_DEG.get(size)
    return [
        str(size),
        str(len(pooled)),
        f"{p25:.2f}",
        f"{p50:.2f}",
        f"{p75:.2f}",
        f"{p90:.2f}",
        f"{pooled.max():.2f}",
        f"<= {goal:g}" if goal is not None else "-",
        f"{data.limit_deg[size]:.2f}",
        f"{np.median(alone):.2f} (n={len(alone)})",
        f"{np.mean(axes == 2):.0%}",
    ]


def _claims(data: E1Data, style: TeachingStyle) -> list[Claim]:
    teacher = f"{style.name} teacher"
    claims = []
    for size, goal in GOAL_MEDIAN_DEG.items():
        errors = data.errors[size]
        p25, median, p75, p90 = np.percentile(errors, [25, 50, 75, 90])
        claims.append(
            Claim(
                "E1",
                f"{teacher}, sets of {size} funnel demonstrations ({SIDES[size]}), {STARTS}: "
                "median angle of the learned direction to the axis",
                f"median {median:.2f}° (p25 {p25:.2f}, p75 {p75:.2f}, p90 {p90:.2f}) over "
                f"{len(errors)} sets; limit from the bias {data.limit_deg[size]:.2f}°",
                f"median <= {goal:g}°",
                bool(median <= goal),
                style.name,
            )
        )
    largest = max(float(v.max()) for v in data.errors.values())
    medians = [float(np.median(data.errors[g])) for g in GROUPS]
    claims += [
        Claim(
            "E1",
            f"{teacher}, sets of 2/4/8/16 funnel demonstrations, {STARTS}: every set's error "
            f"below alpha = {ALPHA_DEG:g}°, the cap of the teacher's error per push (any mean "
            "of the demonstrations' pushes is within it; the learner sees the push along a "
            "sliding plane only in the approach, so it is a goal, not a guarantee)",
            f"max {largest:.2f}° over {sum(len(v) for v in data.errors.values())} sets",
            f"max < {ALPHA_DEG:g}°",
            largest < ALPHA_DEG,
            style.name,
        ),
        Claim(
            "E1",
            f"{teacher}: the error does not decrease with more demonstrations (2 -> 16)",
            "medians "
            + " / ".join(f"{m:.2f}" for m in medians)
            + "° at 2/4/8/16; bias limits "
            + " / ".join(f"{data.limit_deg[g]:.2f}" for g in GROUPS)
            + "°",
            "reported (no goal)",
            None,
            style.name,
        ),
    ]
    return claims


def run(settings: Settings, style: TeachingStyle, out: Path, advance: Advance) -> Outcome:
    """E1 with the teacher ``style``: collect, draw, and summarise."""
    began = time.perf_counter()
    data = collect(settings, style, advance)
    outcome = Outcome(
        "e1",
        f"E1 - desired direction vs number of demonstrations (Fig. 8), {style.name} teacher",
        teacher=style.name,
    )
    box_png = box_figure(data, style, out / f"e1_fig8_boxplot_{style.name}.png")
    outcome.figures.append((box_png, f"Fig. 8 re-measured, {style.name} teacher"))
    pair_png = plot_learning(
        data.first_pair,
        out / f"e1_pair_learning_{style.name}.png",
        title=f"E1: the first pair (0 and 90 deg), {style.name} teacher",
    )
    outcome.figures.append((pair_png, "Figs. 7b/9/10 for the first perpendicular pair"))
    outcome.tables.append(
        TableData(
            f"E1: direction error (deg) against -z, by set size, {style.name} teacher",
            [
                "demos/set",
                "sets",
                "p25",
                "median",
                "p75",
                "p90",
                "max",
                "goal (median)",
                "bias limit (median)",
                "session 1 median",
                "2 axes chosen",
            ],
            [_row(data, size) for size in GROUPS],
        )
    )
    outcome.claims += _claims(data, style)
    medians = [float(np.median(data.errors[g])) for g in GROUPS]
    outcome.notes.append(
        f"{data.n_sessions} session(s) x 32 demonstrations ({data.demo_seconds:.0f} s "
        f"simulated), {STARTS}, each with its own draw of the {style.name} teacher (see the "
        f"teacher table). The median falls from {medians[0]:.2f}° at 2 to {medians[-1]:.2f}° "
        "at 16. The bias limit is the median of |mean of n bias vectors| (magnitudes uniform "
        f"in {style.bias_deg[0]:g}-{style.bias_deg[1]:g}°, uniform azimuth, "
        f"{LIMIT_TRIALS} draws): below it only a learner that knew each demonstration's bias "
        "could go; a median near it means the learner loses little beyond the teacher's bias."
    )
    outcome.seconds = time.perf_counter() - began
    return outcome
