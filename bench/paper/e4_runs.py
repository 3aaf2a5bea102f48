"""What E4 runs: the learned primitives and DMPs, the controllers, one controller's runs.

:func:`learn_all` learns the funnel and groove primitives from 2 demonstrations each and
the DMPs from one; :func:`controllers` lists the rows of Fig. 12 for a scene (the learned
primitive, the groove's own, the stiff 0-axis controller, the DMPs) and
:func:`error_rows` the learned primitive run with its direction turned
(:class:`DirectionError`); :func:`measure` runs one of them from every start of a scene
into :class:`Runs`. See :mod:`bench.paper.e4_reproduce` for the experiment.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from bench.paper import Advance, Settings, demonstration_params, surface_start
from bench.paper.dmp import DmpBaseline, run_dmp
from bench.paper.e4_workpiece import DIRECTION_ERROR_DEG, ERROR_AZIMUTHS_DEG, turned
from cprim.pipeline.learn import learn
from cprim.pipeline.segmentation import cut_span
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import Demonstration, PrimitiveRecord
from cprim.schemas.arrays import FloatArray
from cprim.services.cell_run import reproduce
from cprim.services.executor.backend import Trace
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scene import Scene
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

SCENES = ("funnel", "funnel-tilted", "funnel-shifted", "funnel-curved", "groove")
FUNNELS = SCENES[:4]
GOAL_RADIUS_M = 0.0005
FUNNEL_OFF = f"{DIRECTION_ERROR_DEG:g} deg off: 2-axis primitive (funnel)"
GROOVE_OFF = f"{DIRECTION_ERROR_DEG:g} deg off: groove primitive"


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
    teacher: str  # the teaching style the primitives were learned from
    learned: Learned
    starts: dict[str, FloatArray]
    start_distance_m: dict[str, FloatArray]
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


def _two_demos(name: str, seed: int, style: TeachingStyle) -> list[Demonstration]:
    scene = build_scene(name)
    cell = Cell(scene, CellParams())
    demos = []
    for i, start in enumerate(scene.demonstration_starts_m(2)):
        rng = np.random.default_rng([seed, i])
        teacher, sensor = demonstration_params(style, rng, goal_radius_m=GOAL_RADIUS_M)
        run = demonstrate(cell, start, rng, teacher=teacher, sensor=sensor, source=f"{name}-{i}")
        demos.append(run.demonstration)
    return demos


def _primitive_span(record: PrimitiveRecord, demo: Demonstration) -> Demonstration:
    """The first demonstration as the learning used it (no approach across, no lift-off).

    The DMP imitates a whole trajectory and goes to its end: learned on a recording that
    ends with the hand lifting the tool away, it would go there.
    """
    assert record.evidence is not None
    used = record.evidence.demonstrations[0]
    if used.used_start_ns is None or used.used_end_ns is None:
        return demo
    return cut_span(demo, used.used_start_ns, used.used_end_ns)


def learn_all(settings: Settings, style: TeachingStyle) -> Learned:
    funnel_demos = _two_demos("funnel", settings.seed, style)
    groove_demos = _two_demos("groove", settings.seed + 1, style)
    funnel, groove = learn(funnel_demos), learn(groove_demos)
    return Learned(
        funnel=funnel,
        groove=groove,
        funnel_dmp=DmpBaseline.learn(_primitive_span(funnel, funnel_demos[0])),
        groove_dmp=DmpBaseline.learn(_primitive_span(groove, groove_demos[0])),
        demos={"funnel": funnel_demos, "groove": groove_demos},
    )


@dataclass(frozen=True)
class DirectionError:
    """Run the record with its direction turned ``angle_deg`` (:data:`ERROR_AZIMUTHS_DEG`)."""

    angle_deg: float = DIRECTION_ERROR_DEG


def error_rows(scene: str, learned: Learned) -> list[tuple[str, PrimitiveRecord, object]]:
    """The learned primitive of ``scene`` run with a direction error (not in Fig. 12)."""
    if scene == "groove":
        return [(GROOVE_OFF, learned.groove, DirectionError())]
    return [(FUNNEL_OFF, learned.funnel, DirectionError())]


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


def measure(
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
    elif isinstance(how, DirectionError):
        rows = _with_error(scene, record, how, starts, advance)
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


def _with_error(
    scene: Scene, record: PrimitiveRecord, how: DirectionError, starts: FloatArray, advance: Advance
) -> list[tuple[bool, float, float, float, str, FloatArray]]:
    """Start ``i`` runs the record turned towards azimuth ``i mod 4`` of the list."""
    rows: list[tuple[bool, float, float, float, str, FloatArray] | None] = [None] * len(starts)
    n = len(ERROR_AZIMUTHS_DEG)
    for k, azimuth in enumerate(ERROR_AZIMUTHS_DEG):
        indices = range(k, len(starts), n)
        if not indices:
            continue
        off = turned(record, how.angle_deg, azimuth)
        results = reproduce(off, scene, starts_m=starts[k::n])
        for i, r in zip(indices, results, strict=True):
            rows[i] = (
                r.success,
                r.distance_to_goal_m,
                r.peak_force_n,
                r.duration_s,
                str(r.stop_reason),
                r.final_m,
            )
            advance()
    return [row for row in rows if row is not None]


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


def traces_of(scene: Scene, learned: Learned) -> dict[tuple[str, str], list[Trace]]:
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
