"""E2 (Figs. 9a-c): the number of compliant axes, free space / groove / funnel.

Per scene ``Settings.e2_demos`` (30) demonstrations, each with its own teacher:

- ``free``: straight downward pushes from random points (truth: 0 axes);
- ``groove``: sliding down the V-groove, alternately from wall +y and wall -y, 3-5 cm from
  the groove line (truth: 1 axis, across the groove);
- ``funnel``: into the funnel from azimuths 0/90/180/270 in turn (truth: 2 axes).

The decision is evaluated on random pairs and on the full sets. The method needs one
demonstration per approach direction (paper Sec. III-A), so a pair is what a teacher who
follows that rule gives: in free space any two; in the groove one from each wall; in the
funnel two from perpendicular sides. ``Settings.e2_pairs`` distinct pairs per scene.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bench.paper import (
    Advance,
    Claim,
    FloatArray,
    Outcome,
    Settings,
    TableData,
    funnel_start,
    surface_start,
    varied_teacher,
)
from pipeline.learn import analyse
from schemas import Demonstration
from services.sim.cell import Cell
from services.sim.params import CellParams
from services.sim.scenes import build_scene
from services.sim.teacher import demonstrate

#: Scene and its true number of compliant axes (paper Sec. IV-B).
SCENES = (("free", 0), ("groove", 1), ("funnel", 2))
GOAL_CORRECT = 0.95
_LABELS = {"free": "free space", "groove": "down the groove", "funnel": "into the funnel"}


@dataclass(frozen=True)
class SceneDecisions:
    """Decisions and BIC values for one scene."""

    scene: str
    truth: int
    pairs: list[tuple[int, int]]
    pair_axes: FloatArray  # (P,)
    pair_bic: FloatArray  # (P, 3)
    full_axes: int
    full_bic: FloatArray  # (3,)
    n_demos: int


def _start(scene_name: str, cell: Cell, index: int, rng: np.random.Generator) -> FloatArray:
    scene = cell.scene
    if scene_name == "free":
        start: FloatArray = rng.uniform(-0.05, 0.05, size=3)
        return start
    if scene_name == "groove":
        side = 1.0 if index % 2 == 0 else -1.0
        return surface_start(scene, rng.uniform(-0.03, 0.03), side * rng.uniform(0.03, 0.05))
    azimuth = 90.0 * (index % 4) + rng.uniform(-5.0, 5.0)
    return funnel_start(scene, azimuth, rng.uniform(0.055, 0.065))


def demonstrations(
    scene_name: str, count: int, rng: np.random.Generator, advance: Advance
) -> list[Demonstration]:
    cell = Cell(build_scene(scene_name), CellParams())
    demos = []
    for i in range(count):
        start = _start(scene_name, cell, i, rng)
        run = demonstrate(cell, start, rng, teacher=varied_teacher(rng), source=f"{scene_name}-{i}")
        demos.append(run.demonstration)
        advance()
    return demos


def candidate_pairs(scene_name: str, count: int) -> list[tuple[int, int]]:
    """Every pair the rule above allows among ``count`` demonstrations."""
    pairs = itertools.combinations(range(count), 2)
    if scene_name == "groove":
        return [(i, j) for i, j in pairs if (i - j) % 2 == 1]
    if scene_name == "funnel":
        return [(i, j) for i, j in pairs if (j - i) % 4 in (1, 3)]
    return list(pairs)


def decide(
    scene_name: str, truth: int, settings: Settings, advance: Advance, index: int
) -> SceneDecisions:
    demos = demonstrations(scene_name, settings.e2_demos, settings.rng(2, index), advance)
    candidates = candidate_pairs(scene_name, len(demos))
    rng = settings.rng(2, index, 1)
    chosen = rng.choice(
        len(candidates), size=min(settings.e2_pairs, len(candidates)), replace=False
    )
    pairs = [candidates[int(k)] for k in chosen]
    axes, bic = [], []
    for i, j in pairs:
        model = analyse([demos[i], demos[j]]).compliance
        axes.append(model.n_axes)
        bic.append(model.bic)
        advance()
    full = analyse(demos).compliance
    advance()
    return SceneDecisions(
        scene_name,
        truth,
        pairs,
        np.array(axes, dtype=np.float64),
        np.array(bic),
        full.n_axes,
        np.asarray(full.bic),
        len(demos),
    )


def work_units(settings: Settings) -> int:
    return len(SCENES) * (settings.e2_demos + settings.e2_pairs + 1)


def confusion(decisions: list[SceneDecisions]) -> np.ndarray:
    """Rows truth 0/1/2, columns decided 0/1/2, counted over the pairs."""
    matrix = np.zeros((3, 3), dtype=int)
    for d in decisions:
        for n in d.pair_axes.astype(int):
            matrix[d.truth, n] += 1
    return matrix


def bic_figure(decisions: list[SceneDecisions], path: Path) -> Path:
    """Figs. 9a-c: BIC of the 0/1/2-axis models; top the full sets, bottom the pairs."""
    fig = Figure(figsize=(13.0, 8.0), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(2, len(decisions) + 1, width_ratios=[1.0] * len(decisions) + [0.8])
    names = ["0 axes", "1 axis", "2 axes"]
    for col, d in enumerate(decisions):
        letter = "abc"[col]
        top, bottom = grid[0, col], grid[1, col]
        colours = ["tab:blue" if i == d.full_axes else "0.75" for i in range(3)]
        bars = top.bar(names, d.full_bic, color=colours, edgecolor="black")
        top.bar_label(bars, labels=[f"{v:.1f}" for v in d.full_bic], padding=3, fontsize=9)
        low, high = min(0.0, float(d.full_bic.min())), max(0.0, float(d.full_bic.max()))
        pad = 0.15 * max(high - low, 1.0)
        top.set_ylim(low - pad, high + pad)
        top.axhline(0.0, color="black", lw=0.7)
        top.set_title(
            f"(9{letter}) {_LABELS[d.scene]}: all {d.n_demos} demonstrations\n"
            f"truth {d.truth}, chosen {d.full_axes} (lowest BIC)",
            fontsize=10,
        )
        top.set_ylabel("BIC")
        top.grid(visible=True, axis="y", ls=":", color="gray")
        bottom.boxplot(
            [d.pair_bic[:, i] for i in range(3)],
            tick_labels=names,
            widths=0.5,
            boxprops={"color": "blue"},
            medianprops={"color": "red"},
            flierprops={"marker": "+", "markeredgecolor": "red"},
        )
        counts = np.bincount(d.pair_axes.astype(int), minlength=3)
        bottom.set_title(
            f"{len(d.pairs)} random pairs (n = 2)\ndecided 0/1/2 axes: "
            f"{counts[0]}/{counts[1]}/{counts[2]}",
            fontsize=10,
        )
        bottom.set_ylabel("BIC")
        bottom.grid(visible=True, axis="y", ls=":", color="gray")
    matrix = confusion(decisions)
    ax = grid[0, -1]
    ax.imshow(matrix, cmap="Blues")
    for (i, j), value in np.ndenumerate(matrix):
        colour = "white" if value > matrix.max() / 2 else "black"
        ax.text(j, i, str(value), ha="center", va="center", color=colour, fontsize=12)
    ax.set_xticks(range(3))
    ax.set_yticks(range(3))
    ax.set_xlabel("decided axes")
    ax.set_ylabel("true axes")
    ax.set_title("confusion over the pairs", fontsize=10)
    text = grid[1, -1]
    text.set_axis_off()
    text.text(
        0.0,
        0.95,
        "lowest BIC wins; dropping the\ncommon -n ln(2 pi sigma):\n\n"
        "1 axis beats 0 when\n  S0 - S1 > sigma ln n\n2 axes beat 1 when\n  S1 > sigma ln n\n\n"
        "S0 = sum |phi_a|^2\nS1 = sum of squared distances\n      to the fitted line\n\n"
        "pairs: groove = one per wall,\nfunnel = two perpendicular sides",
        va="top",
        family="monospace",
        fontsize=9,
        transform=text.transAxes,
    )
    fig.suptitle(
        "Figs. 9a-c re-measured: BIC = k ln n - 2 ln L, k = 0/1/2, sigma = 0.03 rad²",
        fontsize=12,
    )
    fig.savefig(path)
    return path


def run(settings: Settings, out: Path, advance: Advance) -> Outcome:
    began = time.perf_counter()
    decisions = [
        decide(name, truth, settings, advance, index) for index, (name, truth) in enumerate(SCENES)
    ]
    outcome = Outcome("e2", "E2 - number of compliant axes (Figs. 9a-c)")
    outcome.figures.append((bic_figure(decisions, out / "e2_fig9_bic.png"), "Figs. 9a-c"))
    matrix = confusion(decisions)
    outcome.tables.append(
        TableData(
            f"E2: confusion matrix over random pairs (rows truth, columns decided), "
            f"{settings.e2_pairs} pairs per scene",
            ["truth \\ decided", "0", "1", "2", "correct"],
            [
                [
                    f"{t} ({SCENES[t][0]})",
                    *(str(v) for v in matrix[t]),
                    f"{matrix[t, t] / max(matrix[t].sum(), 1):.0%}",
                ]
                for t in range(3)
            ],
        )
    )
    rows = []
    for d in decisions:
        med = np.median(d.pair_bic, axis=0)
        rows.append(
            [
                d.scene,
                str(d.truth),
                f"{np.mean(d.pair_axes == d.truth):.0%}",
                " / ".join(f"{v:.1f}" for v in med),
                str(d.full_axes),
                " / ".join(f"{v:.1f}" for v in d.full_bic),
            ]
        )
    outcome.tables.append(
        TableData(
            "E2: BIC of the 0 / 1 / 2-axis models",
            [
                "scene",
                "truth",
                "pairs correct",
                "pairs: median BIC",
                f"all {settings.e2_demos}: decided",
                f"all {settings.e2_demos}: BIC",
            ],
            rows,
        )
    )
    correct = float(np.trace(matrix) / matrix.sum())
    full_ok = sum(d.full_axes == d.truth for d in decisions)
    outcome.claims.append(
        Claim(
            "E2",
            "the classification (0 free space, 1 groove, 2 funnel) is correct",
            f"{correct:.1%} of {matrix.sum()} pairs correct; full sets {full_ok}/3 correct",
            f">= {GOAL_CORRECT:.0%} correct",
            correct >= GOAL_CORRECT and full_ok == len(decisions),
        )
    )
    outcome.notes.append(
        "Pairs follow the method's rule of one demonstration per approach direction: a groove "
        "pair has one from each wall, a funnel pair two perpendicular sides (two "
        "demonstrations from one wall of the groove are, to the method, a one-sided motion). "
        "With k = 0/1/2 and n = 2, the 1-axis model beats 0 when S0 - S1 > sigma ln 2 = "
        "0.021 rad² and 2 beats 1 when S1 > 0.021 rad² (S: sums of squared errors), i.e. "
        "roughly when two motions leave the direction 6° apart or a line through the "
        "origin misses them by 6°."
    )
    outcome.seconds = time.perf_counter() - began
    return outcome
