"""E2 (Figs. 9a-c): the number of compliant axes in free space, on a wall, groove and funnel.

Per scene a pool of ``Settings.e2_pool`` demonstrations, each with its own draw of the
teacher (:func:`bench.paper.demonstration_params`):

- ``free``: straight downward pushes from random points of a 10 cm cube (truth: 0 axes);
- ``wall``: sliding along the vertical wall (the push +x, 40 degrees into it) from random
  points of its face, 3-7 cm before its middle, +-5 cm in height (truth: 1 axis);
- ``groove``: sliding down the V-groove, alternately from wall +y and wall -y, 3-5 cm from
  the groove line (truth: 1 axis, across the groove);
- ``funnel``: into the funnel from azimuths 0/90/180/270 (+-5 degrees) in turn, 5.5-6.5 cm
  from the axis (truth: 2 axes).

From each pool ``Settings.e2_sets`` distinct sets of 2, 4 and 8 are drawn (fixed seeds;
the sets of one pool share demonstrations) and each set decides its number of axes. The
method needs one demonstration per approach direction (paper Sec. III-A), so a set is what
a teacher who follows that rule gives: in free space and on the wall any demonstrations; in
the groove half from each wall; in the funnel two perpendicular sides (2), one from each
side (4), two from each side (8).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bench.paper import (
    Advance,
    Claim,
    Outcome,
    Settings,
    TableData,
    demonstration_params,
    funnel_start,
    surface_start,
)
from bench.paper.e2_figure import bic_figure
from cprim.pipeline.errors import PipelineError
from cprim.pipeline.learn import analyse
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

#: Scene, its true number of compliant axes (paper Sec. IV-B) and its starts, for claims.
SCENES = (
    ("free", 0, "random starts in a 10 cm cube, push -z"),
    ("wall", 1, "starts on the wall's face 3-7 cm before its middle, +-5 cm in height"),
    ("groove", 1, "starts 3-5 cm from the line, half on each wall"),
    ("funnel", 2, "starts 5.5-6.5 cm from the axis, azimuths 0/90/180/270 +- 5°"),
)
SIZES = (2, 4, 8)
GOAL_CORRECT = 0.95
_DRAW_ATTEMPTS = 50


@dataclass(frozen=True)
class SceneDecisions:
    """Decisions and BIC values for one scene: per set size, and of the whole pool."""

    scene: str
    truth: int
    starts: str
    sets: dict[int, list[tuple[int, ...]]]
    axes: dict[int, FloatArray]  # (S,) per size
    bic: dict[int, FloatArray]  # (S, 3) per size
    full_axes: int
    full_bic: FloatArray  # (3,)
    n_demos: int

    def counts(self, size: int) -> np.ndarray:
        """How many sets of ``size`` chose 0, 1 and 2 axes or were refused, shape (4,)."""
        return np.bincount(self.axes[size].astype(int), minlength=4)

    def correct(self, size: int) -> float:
        return float(np.mean(self.axes[size] == self.truth))


def _start(scene_name: str, cell: Cell, index: int, rng: np.random.Generator) -> FloatArray:
    scene = cell.scene
    if scene_name == "free":
        start: FloatArray = rng.uniform(-0.05, 0.05, size=3)
        return start
    if scene_name == "wall":
        wall_start: FloatArray = scene.random_starts_m(1, rng)[0]
        return wall_start
    if scene_name == "groove":
        side = 1.0 if index % 2 == 0 else -1.0
        return surface_start(scene, rng.uniform(-0.03, 0.03), side * rng.uniform(0.03, 0.05))
    azimuth = 90.0 * (index % 4) + rng.uniform(-5.0, 5.0)
    return funnel_start(scene, azimuth, rng.uniform(0.055, 0.065))


def demonstrations(
    scene_name: str,
    style: TeachingStyle,
    count: int,
    rng: np.random.Generator,
    advance: Advance,
) -> list[Demonstration]:
    """The pool of one scene: demonstration ``i`` starts as :func:`_start` says for ``i``."""
    cell = Cell(build_scene(scene_name), CellParams())
    demos = []
    for i in range(count):
        start = _start(scene_name, cell, i, rng)
        teacher, sensor = demonstration_params(style, rng)
        if scene_name in {"free", "wall"}:
            # No goal ends these: a stroke of STROKE_M at the drawn speed, not the scene's
            # 3 s (3 cm at a person's slowest 1 cm/s, no longer than the lift-off after it).
            duration_s = max(
                cell.scene.duration_s, (teacher.approach_m + STROKE_M) / teacher.speed_m_s
            )
            teacher = teacher.model_copy(update={"max_duration_s": duration_s})
        run = demonstrate(
            cell, start, rng, teacher=teacher, sensor=sensor, source=f"{scene_name}-{i}"
        )
        demos.append(run.demonstration)
        advance()
    return demos


def draw_set(scene_name: str, size: int, pool: int, rng: np.random.Generator) -> tuple[int, ...]:
    """Indices into a pool of ``pool`` (a multiple of 4) of one set the rule above allows."""
    indices = np.arange(pool)
    if scene_name == "groove":
        chosen = [
            rng.choice(indices[indices % 2 == side], size // 2, replace=False) for side in (0, 1)
        ]
    elif scene_name == "funnel" and size == 2:
        first = int(rng.integers(4))
        chosen = [rng.choice(indices[indices % 4 == c % 4], 1) for c in (first, first + 1)]
    elif scene_name == "funnel":
        chosen = [rng.choice(indices[indices % 4 == c], size // 4, replace=False) for c in range(4)]
    else:
        chosen = [rng.choice(indices, size, replace=False)]
    return tuple(sorted(int(i) for i in np.concatenate(chosen)))


def draw_sets(
    scene_name: str, size: int, pool: int, count: int, rng: np.random.Generator
) -> list[tuple[int, ...]]:
    """Up to ``count`` distinct sets (fewer only if the pool allows fewer)."""
    sets: list[tuple[int, ...]] = []
    for _ in range(_DRAW_ATTEMPTS * count):
        drawn = draw_set(scene_name, size, pool, rng)
        if drawn not in sets:
            sets.append(drawn)
        if len(sets) == count:
            break
    return sets


#: Length of a free-space or wall stroke, metres (the scenes have no goal to end it).
STROKE_M = 0.1
#: The decision recorded for a set the learner refused (a one-line PipelineError).
REFUSED = 3


def _learn(demos: list[Demonstration]) -> tuple[int, FloatArray]:
    """The axes chosen and the BIC of each model; ``REFUSED`` and NaN if the learner refuses."""
    try:
        model = analyse(demos).compliance
    except PipelineError:
        return REFUSED, np.full(3, np.nan)
    return model.n_axes, np.asarray(model.bic, dtype=np.float64)


def decide(
    scene: tuple[str, int, str],
    style: TeachingStyle,
    settings: Settings,
    advance: Advance,
    index: int,
) -> SceneDecisions:
    """Give the pool of one scene and decide every set of every size, and the whole pool."""
    name, truth, starts = scene
    demos = demonstrations(name, style, settings.e2_pool, settings.rng(2, index), advance)
    rng = settings.rng(2, index, 1)
    sets, axes, bic = {}, {}, {}
    for size in SIZES:
        sets[size] = draw_sets(name, size, len(demos), settings.e2_sets, rng)
        chosen, values = [], []
        for members in sets[size]:
            n_axes, model_bic = _learn([demos[i] for i in members])
            chosen.append(n_axes)
            values.append(model_bic)
            advance()
        axes[size] = np.array(chosen, dtype=np.float64)
        bic[size] = np.array(values, dtype=np.float64).reshape(-1, 3)
    full_axes, full_bic = _learn(demos)
    advance()
    return SceneDecisions(name, truth, starts, sets, axes, bic, full_axes, full_bic, len(demos))


def work_units(settings: Settings) -> int:
    return len(SCENES) * (settings.e2_pool + len(SIZES) * settings.e2_sets + 1)


def _tables(decisions: list[SceneDecisions], style: TeachingStyle) -> list[TableData]:
    confusion = []
    for d in decisions:
        for size in SIZES:
            counts = d.counts(size)
            confusion.append(
                [
                    d.scene,
                    str(d.truth),
                    str(size),
                    str(len(d.sets[size])),
                    *(str(c) for c in counts),
                    f"{d.correct(size):.0%}",
                    "MET" if d.correct(size) >= GOAL_CORRECT else "NOT MET",
                ]
            )
    bic_rows = [
        [
            d.scene,
            str(d.truth),
            *(" / ".join(f"{v:.1f}" for v in np.nanmedian(d.bic[size], axis=0)) for size in SIZES),
            str(d.full_axes),
            " / ".join(f"{v:.1f}" for v in d.full_bic),
        ]
        for d in decisions
    ]
    return [
        TableData(
            f"E2: axes chosen per scene and set size (truth vs chosen), {style.name} teacher",
            [
                "scene",
                "true axes",
                "demos/set",
                "sets",
                "chose 0",
                "chose 1",
                "chose 2",
                "refused",
                "correct",
                f">= {GOAL_CORRECT:.0%}?",
            ],
            confusion,
        ),
        TableData(
            f"E2: BIC of the 0 / 1 / 2-axis models, {style.name} teacher",
            [
                "scene",
                "true axes",
                *(f"sets of {size}: median BIC" for size in SIZES),
                f"whole pool ({decisions[0].n_demos}): chose",
                "whole pool: BIC",
            ],
            bic_rows,
        ),
    ]


def _claim(d: SceneDecisions, style: TeachingStyle) -> Claim:
    sizes = "/".join(str(s) for s in SIZES)
    counts = "/".join(str(len(d.sets[s])) for s in SIZES)
    axes = f"{d.truth} {'axis' if d.truth == 1 else 'axes'}"
    return Claim(
        "E2",
        f"{style.name} teacher, {d.scene}, sets of {sizes} demonstrations ({counts} sets from "
        f"a pool of {d.n_demos}), {d.starts}: {axes} chosen",
        ", ".join(f"{s}: {d.correct(s):.0%}" for s in SIZES) + " correct",
        f">= {GOAL_CORRECT:.0%} at each set size",
        all(d.correct(s) >= GOAL_CORRECT for s in SIZES),
        style.name,
    )


def run(settings: Settings, style: TeachingStyle, out: Path, advance: Advance) -> Outcome:
    """E2 with the teacher ``style``: every scene, every set size."""
    began = time.perf_counter()
    decisions = [
        decide(scene, style, settings, advance, index) for index, scene in enumerate(SCENES)
    ]
    outcome = Outcome(
        "e2", f"E2 - number of compliant axes (Figs. 9a-c), {style.name} teacher", style.name
    )
    figure = bic_figure(decisions, SIZES, style.name, out / f"e2_fig9_bic_{style.name}.png")
    outcome.figures.append((figure, f"Figs. 9a-c, {style.name} teacher"))
    outcome.tables += _tables(decisions, style)
    outcome.claims += [_claim(d, style) for d in decisions]
    outcome.notes.append(
        "Sets follow the method's rule of one demonstration per approach direction: a groove "
        "set has half from each wall, a funnel set perpendicular sides (two demonstrations "
        "from one wall of the groove are, to the method, a one-sided motion). The sets of a "
        f"scene are distinct but drawn from one pool of {settings.e2_pool} demonstrations, so "
        "they share demonstrations. With k = 0/1/2, the 1-axis model beats 0 when S0 - S1 > "
        "sigma ln n and 2 beats 1 when S1 > sigma ln n (S: sums of squared errors, sigma = "
        "0.03 rad²): for n = 2, roughly when two motions leave the direction 6° apart or a "
        "line through the origin misses them by 6°."
    )
    outcome.seconds = time.perf_counter() - began
    return outcome
