"""E3 (Fig. 11): sliding along the side of the groove needs exactly one compliant axis.

The teacher starts on wall +y of the ``groove`` scene (6.5 cm before the middle, 4 cm from
the groove line) and pushes along the groove line (+x) while pressing into the wall:
direction ``unit(x + n_in)`` with ``n_in`` the wall's inward normal, for 3 s. The tool slides
along the wall at about constant height. Two demonstrations make a pair:

- *well aligned*: both teachers err little (wander 1.5-2.5°, bias 0.5-1.5°);
- *poorly aligned*: both err more (wander 5-7°, bias 6-10°, the bias in a random
  direction each time), so the two motions run in different directions along the wall.

Both kinds are the chosen teaching style (its push, speed and sensor) with its wander and
bias ranges replaced by the kind's: the experiment is about how well two demonstrations
agree, so it sets that agreement itself.

For every pair the method decides the number of axes; the figure shows one pair of each
kind in the compliance plane (as Fig. 11) and, for all pairs, BIC(1) - BIC(2) against the
angle between the two mean motions (above 0: 2 axes win).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bench.paper import (
    Advance,
    Claim,
    Outcome,
    Settings,
    TableData,
    demonstration_params,
    surface_start,
)
from cprim.pipeline.geometry import angle_between_deg, rotation_to_z
from cprim.pipeline.learn import LearningResult, analyse
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

WALL_NORMAL = np.array([0.0, -math.sqrt(0.5), math.sqrt(0.5)])  # wall +y, out of the material
PUSH = np.array([1.0, 0.0, 0.0]) - WALL_NORMAL
PUSH /= np.linalg.norm(PUSH)
#: Teacher errors of each kind of pair: (wander range, bias range), degrees.
KINDS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "good": ((1.5, 2.5), (0.5, 1.5)),
    "poor": ((5.0, 7.0), (6.0, 10.0)),
}
GOAL_GOOD_ONE_AXIS = 0.95
DURATION_S = 3.0
STARTS = "starts 6.5 +- 0.5 cm before the middle, 3.5-4.5 cm from the line"


@dataclass(frozen=True)
class PairResult:
    kind: str
    n_axes: int
    bic: FloatArray
    spread_deg: float  # angle between the two demonstrations' mean motions
    axis_from_vertical_deg: float  # of the first compliant axis (the fitted line, lifted)
    result: LearningResult


def kind_style(style: TeachingStyle, kind: str) -> TeachingStyle:
    """``style`` with the wander and bias ranges of the pair kind ``kind``."""
    wander, bias = KINDS[kind]
    return style.model_copy(
        update={"name": f"{style.name} ({kind})", "wander_deg": wander, "bias_deg": bias}
    )


def side_demo(
    cell: Cell, style: TeachingStyle, rng: np.random.Generator, source: str
) -> Demonstration:
    start = surface_start(
        cell.scene, -0.065 + rng.uniform(-0.005, 0.005), rng.uniform(0.035, 0.045)
    )
    teacher, sensor = demonstration_params(style, rng)
    # DURATION_S of sliding after the approach onto the wall (the time limit counts it too).
    approach_s = teacher.approach_m / teacher.speed_m_s
    teacher = teacher.model_copy(update={"max_duration_s": DURATION_S + approach_s})
    return demonstrate(
        cell, start, rng, teacher=teacher, sensor=sensor, direction=PUSH, source=source
    ).demonstration


def _axis_from_vertical(result: LearningResult) -> float:
    """Angle (deg) between the vertical and the fitted line lifted to 3-D (the 1-axis axis)."""
    line = result.compliance.line_rad
    to_z = rotation_to_z(np.array(result.record.direction))
    lifted = to_z.T @ np.array([line[0], line[1], 0.0])
    return float(np.degrees(np.arccos(min(1.0, abs(float(lifted[2]))))))


def pair(demos: list[Demonstration], kind: str) -> PairResult:
    result = analyse(demos)
    evidence = result.record.evidence
    assert evidence is not None
    a, b = (np.array(d.mean_direction) for d in evidence.demonstrations)
    return PairResult(
        kind,
        result.compliance.n_axes,
        np.asarray(result.compliance.bic),
        float(angle_between_deg(a, b)),
        _axis_from_vertical(result),
        result,
    )


def work_units(settings: Settings) -> int:
    return len(KINDS) * (max(2 * settings.e3_pairs, settings.e3_set) + settings.e3_pairs)


def collect(
    settings: Settings, style: TeachingStyle, advance: Advance
) -> tuple[list[PairResult], dict[str, LearningResult]]:
    cell = Cell(build_scene("groove"), CellParams())
    pairs: list[PairResult] = []
    sets: dict[str, LearningResult] = {}
    for k, kind in enumerate(KINDS):
        rng = settings.rng(3, k)
        count = max(2 * settings.e3_pairs, settings.e3_set)
        demos = []
        mine = kind_style(style, kind)
        for i in range(count):
            demos.append(side_demo(cell, mine, rng, f"side-{kind}-{i}"))
            advance()
        for i in range(settings.e3_pairs):
            pairs.append(pair(demos[2 * i : 2 * i + 2], kind))
            advance()
        sets[kind] = analyse(demos[: settings.e3_set])
    return pairs, sets


def _plane(ax: Axes, item: PairResult, title: str) -> None:
    """One panel of Fig. 11: phi_a, the line u and (1 axis) the compliant direction."""
    model = item.result.compliance
    phi = np.degrees(model.phi_rad)
    turn = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(90.0 * np.cos(turn), 90.0 * np.sin(turn), color="black", lw=1.0)
    line = 90.0 * model.line_rad
    ax.plot([-line[0], line[0]], [-line[1], line[1]], color="blue", lw=1.6, label="line $u$")
    ax.plot(0, 0, "o", mfc="none", mec="black", ms=7, label=r"$\hat v_d^*$ (origin)")
    ax.plot(*phi.T, "x", color="green", ms=11, mew=2.2, label=r"$\phi_a$ per demonstration")
    if model.n_axes == 1:
        ax.plot(*line, "x", color="red", ms=14, mew=2.5, label="compliant direction")
    ax.set_xlim(-100, 100)
    ax.set_ylim(-100, 100)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\phi_x$ (deg)")
    ax.set_ylabel(r"$\phi_y$ (deg)")
    ax.grid(visible=True, ls=":", color="gray")
    bic = " / ".join(f"{v:.2f}" for v in item.bic)
    ax.set_title(
        f"{title}\nmotions {item.spread_deg:.1f}° apart; BIC 0/1/2 = {bic}\n"
        f"chosen: {model.n_axes} compliant {'axis' if model.n_axes == 1 else 'axes'}",
        fontsize=10,
    )
    ax.legend(loc="lower left", fontsize=8)


def figure(pairs: list[PairResult], teacher: str, path: Path) -> Path:
    fig = Figure(figsize=(15.0, 5.4), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    left, middle, right = fig.subplots(1, 3)
    good = [p for p in pairs if p.kind == "good"]
    poor = [p for p in pairs if p.kind == "poor"]
    shown_good = next((p for p in good if p.n_axes == 1), good[0])
    shown_poor = next((p for p in poor if p.n_axes == 2), poor[0])
    _plane(left, shown_good, "(a) valid demonstration (well-aligned pair)")
    _plane(middle, shown_poor, "(b) poor demonstration (poorly aligned pair)")
    for kind, marker, colour in (("good", "o", "tab:blue"), ("poor", "^", "tab:orange")):
        mine = [p for p in pairs if p.kind == kind]
        x = [p.spread_deg for p in mine]
        y = [p.bic[1] - p.bic[2] for p in mine]
        right.plot(x, y, marker, color=colour, ms=5, ls="none", label=f"{kind} pairs")
    right.axhline(0.0, color="black", lw=1.0)
    right.set_xlabel("angle between the two mean motions (deg)")
    right.set_ylabel("BIC(1 axis) - BIC(2 axes)")
    right.text(0.98, 0.04, "below 0: 1 axis chosen", transform=right.transAxes, ha="right")
    right.text(0.98, 0.94, "above 0: 2 axes chosen", transform=right.transAxes, ha="right")
    right.grid(visible=True, ls=":", color="gray")
    right.legend(loc="upper left")
    right.set_title("(c) every pair", fontsize=10)
    fig.suptitle(
        f"Fig. 11 re-measured ({teacher} teacher): sliding along the side of the groove",
        fontsize=12,
    )
    fig.savefig(path)
    return path


def run(settings: Settings, style: TeachingStyle, out: Path, advance: Advance) -> Outcome:
    """E3 with the teacher ``style`` (its wander and bias set per kind of pair)."""
    began = time.perf_counter()
    pairs, sets = collect(settings, style, advance)
    outcome = Outcome(
        "e3",
        f"E3 - sliding along the side of the groove (Fig. 11), {style.name} teacher",
        style.name,
    )
    png = figure(pairs, style.name, out / f"e3_fig11_side_{style.name}.png")
    outcome.figures.append((png, f"Fig. 11, {style.name} teacher"))
    rows = []
    rates = {}
    for kind in KINDS:
        mine = [p for p in pairs if p.kind == kind]
        counts = np.bincount([p.n_axes for p in mine], minlength=3)
        rates[kind] = counts[1] / len(mine)
        spread = np.array([p.spread_deg for p in mine])
        vertical = np.array([p.axis_from_vertical_deg for p in mine if p.n_axes == 1])
        whole = sets[kind]
        rows.append(
            [
                kind,
                str(len(mine)),
                f"{counts[0]}/{counts[1]}/{counts[2]}",
                f"{rates[kind]:.0%}",
                f"{np.median(spread):.1f} ({spread.min():.1f}-{spread.max():.1f})",
                f"{np.median(vertical):.0f}" if len(vertical) else "-",
                f"{whole.compliance.n_axes} (n={len(whole.windows)})",
            ]
        )
    outcome.tables.append(
        TableData(
            f"E3: sliding along the side of the groove, decisions per pair, {style.name} teacher",
            [
                "pairs",
                "count",
                "decided 0/1/2",
                "1 axis",
                "motions apart, deg: median (range)",
                "axis from vertical, deg",
                "all together",
            ],
            rows,
        )
    )
    good_rate = float(rates["good"])
    good, poor = (KINDS[kind][0] + KINDS[kind][1] for kind in ("good", "poor"))
    outcome.claims += [
        Claim(
            "E3",
            f"{style.name} teacher with wander {good[0]:g}-{good[1]:g}° and bias "
            f"{good[2]:g}-{good[3]:g}° (well aligned), pairs of {DURATION_S:g} s slides along "
            f"groove wall +y, {STARTS}: exactly 1 compliant axis (Fig. 11a)",
            f"{good_rate:.0%} of {settings.e3_pairs} good pairs",
            f">= {GOAL_GOOD_ONE_AXIS:.0%} 1 axis",
            good_rate >= GOAL_GOOD_ONE_AXIS,
            style.name,
        ),
        Claim(
            "E3",
            f"{style.name} teacher with wander {poor[0]:g}-{poor[1]:g}° and bias "
            f"{poor[2]:g}-{poor[3]:g}° (poorly aligned), the same slides: the 2-axis model "
            "wins (Fig. 11b)",
            f"{1.0 - float(rates['poor']):.0%} of {settings.e3_pairs} poor pairs not 1 axis",
            "reported (depends on how poor)",
            None,
            style.name,
        ),
    ]
    good_axes = [p.axis_from_vertical_deg for p in pairs if p.kind == "good" and p.n_axes == 1]
    outcome.notes.append(
        "The compliant axis the method finds is the fitted line lifted to 3-D: perpendicular "
        "to the learned direction, towards the motion (+x). Here it is "
        f"{np.median(good_axes) if good_axes else float('nan'):.0f}° from vertical (median "
        "over the good pairs): the desired direction lies between the motion (+x) and the "
        "force into the 45° wall, so the axis has as much x as wall normal in it. The paper's "
        "'aligned vertically' refers to its own valley's geometry; what is re-measured here "
        "is the count (exactly one axis) and that misalignment between the two "
        "demonstrations flips it to two."
    )
    outcome.seconds = time.perf_counter() - began
    return outcome
