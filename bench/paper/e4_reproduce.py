"""E4 (Fig. 12): reproduction from random starts, on the funnel and on changed funnels.

Learning: 2 perpendicular demonstrations on ``funnel`` (the scene's default starts, at
azimuths 0 and 90 degrees), each going all the way to the bottom (teacher goal radius
0.5 mm, so the DMP's learned goal is the bottom, not 3 mm short of it) -> the 2-axis
primitive. For the groove, its own primitive from 2 groove demonstrations (one from each
wall); the funnel primitive is run there too.

Reproduction: ``Settings.e4_starts`` random starts per scene (``Scene.random_starts_m``:
3-6 cm from a funnel's axis at any azimuth, 1.5-5 cm from the groove's line), the same
starts for every controller:

- the learned primitive (``services.executor.reproduce``);
- the same primitive with 0 compliant axes (``axes=0``: stiff on every axis);
- a DMP learned on ONE of the demonstrations, tracked by a stiff impedance
  (:mod:`bench.paper.dmp`) through the same ``execute`` loop and MuJoCo backend.

Every run is judged by ``services.executor.reproduce.is_success``: a stall or travel stop
within 2 mm of the funnel's rest point (the groove's rest line).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bench.paper import Advance, Claim, FloatArray, Outcome, Settings, TableData, surface_start
from bench.paper.dmp import DmpBaseline, run_dmp
from pipeline.learn import learn
from schemas import Demonstration, PrimitiveRecord
from services.executor.backend import Trace
from services.executor.reproduce import reproduce
from services.sim.cell import Cell
from services.sim.params import CellParams, TeacherParams
from services.sim.scene import Scene
from services.sim.scenes import build_scene
from services.sim.teacher import demonstrate

SCENES = ("funnel", "funnel-tilted", "funnel-shifted", "funnel-curved", "groove")
FUNNELS = SCENES[:4]
GOAL_SUCCESS = 0.95
DESIGN_WITHIN_M = 0.25e-3
DESIGN_DMP_MISS_M = (0.017, 0.028)
TEACHER = TeacherParams(goal_radius_m=0.0005)


@dataclass(frozen=True)
class Runs:
    """One controller from every start of one scene."""

    scene: str
    controller: str
    success: np.ndarray  # bool (N,)
    distance_m: FloatArray
    peak_force_n: FloatArray
    duration_s: FloatArray
    stops: list[str]
    final_m: FloatArray  # (N, 3)
    wall_s: float

    @property
    def rate(self) -> float:
        return float(np.mean(self.success))


@dataclass
class Learned:
    """The primitives and DMPs E4 runs."""

    funnel: PrimitiveRecord
    groove: PrimitiveRecord
    funnel_dmp: DmpBaseline
    groove_dmp: DmpBaseline
    demos: dict[str, list[Demonstration]] = field(default_factory=dict)


@dataclass
class E4Data:
    learned: Learned
    starts: dict[str, FloatArray]
    runs: list[Runs]
    traces: dict[tuple[str, str], list[Trace]]

    def get(self, scene: str, controller: str) -> Runs:
        return next(r for r in self.runs if r.scene == scene and r.controller == controller)

    @property
    def simulated_s(self) -> float:
        return float(sum(r.duration_s.sum() for r in self.runs))

    @property
    def wall_s(self) -> float:
        return float(sum(r.wall_s for r in self.runs))


def _two_demos(name: str, seed: int) -> list[Demonstration]:
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    return [
        demonstrate(
            cell, start, np.random.default_rng([seed, i]), teacher=TEACHER, source=f"{name}-{i}"
        ).demonstration
        for i, start in enumerate(scene.demonstration_starts_m(2))
    ]


def learn_all(settings: Settings) -> Learned:
    funnel_demos = _two_demos("funnel", settings.seed)
    groove_demos = _two_demos("groove", settings.seed + 1)
    return Learned(
        funnel=learn(funnel_demos),
        groove=learn(groove_demos),
        funnel_dmp=DmpBaseline.learn(funnel_demos[0]),
        groove_dmp=DmpBaseline.learn(groove_demos[0]),
        demos={"funnel": funnel_demos, "groove": groove_demos},
    )


def controllers(scene: str, learned: Learned) -> list[tuple[str, PrimitiveRecord, object]]:
    """(label, record, how): how is an axes override (int or None) or a DmpBaseline."""
    rows: list[tuple[str, PrimitiveRecord, object]] = [
        ("2-axis primitive (funnel)", learned.funnel, None),
    ]
    if scene == "groove":
        rows.append(("groove primitive (1 axis)", learned.groove, None))
    rows += [
        ("stiff, 0 axes (funnel, axes=0)", learned.funnel, 0),
        ("DMP (1 funnel demo)", learned.funnel, learned.funnel_dmp),
    ]
    if scene == "groove":
        rows.append(("DMP (1 groove demo)", learned.groove, learned.groove_dmp))
    return rows


def _measure(
    scene: Scene,
    label: str,
    record: PrimitiveRecord,
    how: object,
    *,
    starts: FloatArray,
    advance: Advance,
) -> Runs:
    began = time.perf_counter()
    if isinstance(how, DmpBaseline):
        rows, _ = run_dmp(scene, how, record, starts, advance=advance)
    else:
        axes = how if isinstance(how, int) else None
        results = reproduce(record, scene, starts_m=starts, axes=axes)
        rows = [
            (
                r.success,
                r.distance_to_goal_m,
                r.peak_force_n,
                r.duration_s,
                str(r.stop_reason),
                r.final_m,
            )
            for r in results
        ]
        for _ in results:
            advance()
    wall = time.perf_counter() - began
    return Runs(
        scene.name,
        label,
        np.array([r[0] for r in rows], dtype=bool),
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        [r[4] for r in rows],
        np.array([r[5] for r in rows]).reshape(-1, 3),
        wall,
    )


def figure_starts(scene: Scene) -> FloatArray:
    """Two starts in the section plane through the goal, one on each side (for Fig. 12)."""
    goal = scene.goal.point_m
    points = []
    for sign in (-1.0, 1.0):
        if scene.name == "groove":
            points.append(surface_start(scene, 0.0, sign * 0.04))
        else:
            points.append(surface_start(scene, goal[0] + sign * 0.045, goal[1]))
    return np.array(points)


def _traces(scene: Scene, learned: Learned) -> dict[tuple[str, str], list[Trace]]:
    starts = figure_starts(scene)
    out: dict[tuple[str, str], list[Trace]] = {}
    for label, record, how in controllers(scene.name, learned):
        if isinstance(how, DmpBaseline):
            _, traces = run_dmp(scene, how, record, starts, trace_period_s=0.01)
        else:
            axes = how if isinstance(how, int) else None
            results = reproduce(record, scene, starts_m=starts, axes=axes, trace_period_s=0.01)
            traces = [r.trace for r in results if r.trace is not None]
        out[(scene.name, label)] = traces
    return out


def work_units(settings: Settings) -> int:
    per_scene = {name: 5 if name == "groove" else 3 for name in SCENES}
    return settings.e4_starts * sum(per_scene.values()) + len(SCENES)


def collect(settings: Settings, advance: Advance) -> E4Data:
    learned = learn_all(settings)
    starts: dict[str, FloatArray] = {}
    runs: list[Runs] = []
    traces: dict[tuple[str, str], list[Trace]] = {}
    for index, name in enumerate(SCENES):
        scene = build_scene(name, CellParams().tool_radius_m)
        starts[name] = scene.random_starts_m(settings.e4_starts, settings.rng(4, index))
        for label, record, how in controllers(name, learned):
            runs.append(_measure(scene, label, record, how, starts=starts[name], advance=advance))
        traces.update(_traces(scene, learned))
        advance()
    return E4Data(learned, starts, runs, traces)


def _stops(stops: list[str]) -> str:
    kinds, counts = np.unique(np.array(stops), return_counts=True)
    return ", ".join(f"{k} {c}" for k, c in zip(kinds.tolist(), counts.tolist(), strict=True))


def _mm(values: FloatArray, q: float) -> str:
    return f"{1e3 * float(np.percentile(values, q)):.2f}"


def results_table(data: E4Data) -> TableData:
    rows = [
        [
            r.scene,
            r.controller,
            f"{int(r.success.sum())}/{len(r.success)} ({r.rate:.0%})",
            _mm(r.distance_m, 50),
            _mm(r.distance_m, 90),
            _mm(r.distance_m, 100),
            f"{np.median(r.peak_force_n):.1f} / {r.peak_force_n.max():.1f}",
            f"{np.median(r.duration_s):.1f}",
            _stops(r.stops),
        ]
        for r in data.runs
    ]
    header = [
        "scene",
        "controller",
        "success",
        "median mm",
        "p90 mm",
        "max mm",
        "peak force N med/max",
        "time s",
        "stops",
    ]
    return TableData("E4: reproduction from the same random starts", header, rows)


def _learned_note(data: E4Data) -> str:
    funnel, groove = data.learned.funnel, data.learned.groove
    bottom = build_scene("funnel").goal
    miss = 1e3 * bottom.distance_m(data.learned.funnel_dmp.learned_goal_m)
    return (
        f"Funnel primitive: direction ({', '.join(f'{v:+.3f}' for v in funnel.direction)}), "
        f"{funnel.n_compliant_axes} compliant axes, speed "
        f"{1e3 * funnel.execution.speed_m_s:.0f} mm/s, force limit "
        f"{funnel.execution.force_limit_n:.0f} N (set-point cap half of it). Groove "
        f"primitive: direction ({', '.join(f'{v:+.3f}' for v in groove.direction)}), "
        f"{groove.n_compliant_axes} compliant axis. The DMP's learned goal (the end of "
        f"demonstration 1) is {miss:.2f} mm from the funnel's rest point. The DMP is "
        "tracked with F = clip(K(x_ref - x), cap) + D(xdot_ref - xdot), K = 500 N/m, "
        "zeta = 0.7, the same force cap, force limit, stall rule and time limit as the "
        "primitive. On the groove the funnel primitive (2 axes, straight down) is run as "
        "well as the groove's own primitive; the stiff row there is the funnel primitive "
        "with axes=0."
    )


def _dmp_note(data: E4Data) -> str:
    goal = data.learned.funnel_dmp.learned_goal_m
    offsets = {s: 1e3 * build_scene(s).goal.distance_m(goal) for s in FUNNELS}
    reached = {
        s: 1e3 * float(np.median(data.get(s, "DMP (1 funnel demo)").distance_m)) for s in FUNNELS
    }
    return (
        "The DMP goes back to the goal it learned, wherever the funnel is: its learned goal "
        "is "
        + ", ".join(f"{offsets[s]:.1f} mm" for s in FUNNELS)
        + " from the rest point of "
        + ", ".join(FUNNELS)
        + ", and it ends "
        + ", ".join(f"{reached[s]:.2f} mm" for s in FUNNELS)
        + " from it. On the curved funnel the learned goal hovers above its shallower "
        "bottom (within 2 mm, so counted a success, with almost no contact force); on the "
        "tilted funnel the learned goal lies inside the material under the +x wall, and "
        "the capped tracker holds the tool against that wall, which is why the miss is "
        "smaller than the goal's offset; on the shifted funnel it stays on the wall above "
        "the learned goal. From starts on the other side the DMP first swings over to the "
        "side it was shown (the forcing term reproduces the demonstrated path, Fig. 12a). "
        "The stiff controller descends until it touches a wall and stops there, its "
        "spring at the cap."
    )


def _in_range(distance_m: float) -> str:
    if DESIGN_DMP_MISS_M[0] <= distance_m <= DESIGN_DMP_MISS_M[1]:
        return "in DESIGN's range"
    return "below DESIGN's range" if distance_m < DESIGN_DMP_MISS_M[0] else "above it"


def outcome(data: E4Data, figures: list[tuple[Path, str]], seconds: float) -> Outcome:
    result = Outcome(
        "e4", "E4 - reproduction on the funnel, changed funnels and the groove (Fig. 12)"
    )
    result.figures += figures
    result.tables.append(results_table(data))
    primitive = [data.get(s, "2-axis primitive (funnel)") for s in FUNNELS]
    result.claims.append(
        Claim(
            "E4",
            "2 perpendicular demonstrations suffice: the funnel motion is reproduced from "
            "starts anywhere over the funnel, also tilted 15° (and shifted, curved)",
            ", ".join(f"{r.scene} {r.rate:.0%}" for r in primitive),
            f">= {GOAL_SUCCESS:.0%} on every funnel variant",
            all(r.rate >= GOAL_SUCCESS for r in primitive),
        )
    )
    p90 = max(float(np.percentile(r.distance_m, 90)) for r in primitive)
    result.claims.append(
        Claim(
            "E4",
            "DESIGN: the 2-axis primitive ends within 0.25 mm of the funnel's bottom",
            f"worst p90 over the funnel variants {1e3 * p90:.2f} mm (median "
            + ", ".join(f"{1e3 * np.median(r.distance_m):.2f}" for r in primitive)
            + " mm)",
            "p90 <= 0.25 mm",
            p90 <= DESIGN_WITHIN_M,
        )
    )
    dmp = [data.get(s, "DMP (1 funnel demo)") for s in ("funnel-shifted", "funnel-tilted")]
    result.claims.append(
        Claim(
            "E4",
            "DESIGN: a DMP from one demonstration misses a shifted or rim-tilted funnel's "
            "bottom by 17-28 mm",
            "; ".join(
                f"{r.scene}: median {1e3 * np.median(r.distance_m):.1f} mm "
                f"({_in_range(float(np.median(r.distance_m)))}), success {r.rate:.0%}"
                for r in dmp
            )
            + "; on the same funnel "
            + f"{data.get('funnel', 'DMP (1 funnel demo)').rate:.0%} success",
            "baseline, reported",
            None,
        )
    )
    stiff = [data.get(s, "stiff, 0 axes (funnel, axes=0)") for s in FUNNELS]
    result.claims.append(
        Claim(
            "E4",
            "a stiff (0-axis) controller cannot use the funnel's walls",
            ", ".join(f"{r.scene} {r.rate:.0%}" for r in stiff)
            + f" success; median miss {1e3 * np.median([r.distance_m for r in stiff]):.1f} mm",
            "baseline, reported",
            None,
        )
    )
    groove = data.get("groove", "groove primitive (1 axis)")
    result.claims.append(
        Claim(
            "E4",
            "reproduction down the valley after two demonstrations",
            f"groove primitive {groove.rate:.0%} (median "
            f"{1e3 * np.median(groove.distance_m):.2f} mm); funnel primitive on the groove "
            f"{data.get('groove', '2-axis primitive (funnel)').rate:.0%}",
            f">= {GOAL_SUCCESS:.0%}",
            groove.rate >= GOAL_SUCCESS,
        )
    )
    result.notes += [_learned_note(data), _dmp_note(data)]
    result.seconds = seconds
    return result
