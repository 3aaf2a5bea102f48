"""``cprim demo``: the whole product on one machine, from teaching over Zenoh to execution.

1. **Services** (:class:`~services.demo.stack.Stack`, embedded defaults): ``cprim serve``
   (SQLite under ``<out>/data``) with one ``cprim worker``, and ``cprim ingest`` (a Zenoh
   peer on a loopback port, rotating its file after each teach ``stop``).
2. **Teaching**: one simulated robot per lesson (``cprim sim robot --teach 2``) connects to
   the ingest and demonstrates twice (perpendicular funnel sides, both groove walls),
   marking each demonstration with teach events; the ingest records them into MCAP files.
3. **Learning**: for each lesson, the segments the API cuts from the closed logs by their
   teach events go to ``POST /primitives``; the worker learns the version. Every call is
   the typed client's (:class:`services.client.Client`), as in a user's script.
4. **Execution**: the executor pulls ``<lesson>@latest`` (ETag, disk cache) and runs it
   from random starts on changed workpieces (the funnel shifted and tilted, the groove),
   reporting every run to the API: over Zenoh (``--backend zenoh``) on one simulated robot
   per workpiece, all at once (set-point and 3x3 K, D to each robot's 1 kHz impedance
   loop), or in-process on the cell (``--backend sim``).
5. **Results**: a table, the learning and execution figures and ``report.md``; every
   service is stopped with ``SIGTERM`` and must exit cleanly.
"""

from __future__ import annotations

import re
import secrets
import shutil
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from cprim.schemas import PrimitiveRecord
from cprim.schemas.api import SegmentView
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.cell_run import reproduce, reproduce_peg
from cprim.services.client.client import Client
from cprim.services.demo.errors import DemoError
from cprim.services.demo.peg import learn_options, peg_row
from cprim.services.demo.report import LEGEND, Row, plot_executions, table, write_report
from cprim.services.demo.stack import Stack
from cprim.services.executor.run import (
    RunResult,
    ZenohRobot,
    post_reports,
    pull,
    reports_of,
    run_zenoh,
)
from cprim.services.sim.scenes import build_scene

Backend = Literal["zenoh", "sim"]
_TAUGHT = re.compile(r"^demonstration \d+", re.MULTILINE)
#: One request to the API, seconds (a learning request waits longer: ``LEARN_WAIT_S``).
_TIMEOUT_S = 30.0
#: How long a lesson's learning may take, seconds.
LEARN_WAIT_S = 120.0


@dataclass(frozen=True)
class Lesson:
    """What the teacher shows, where the learned primitive is then run, what to expect.

    ``six_d``: a peg scene's lesson, learned in 6-D about the peg's tip with its thresholds
    (:func:`services.demo.peg.learn_options`) and executed with the 6-D law.
    """

    name: str
    taught_on: str
    run_on: tuple[str, ...]
    expected_axes: int
    six_d: bool = False


LESSONS = (
    Lesson("funnel", "funnel", ("funnel-shifted", "funnel-tilted"), 2),
    Lesson("groove", "groove", ("groove",), 1),
    Lesson("peg", "peg-chamfer", ("peg-chamfer",), 2, six_d=True),
)
#: Demonstrations per lesson.
DEMONSTRATIONS = 2


def _fresh(out: Path) -> None:
    # The demo's own subdirectories only: a second run starts from an empty registry.
    for name in ("data", "logs", "cache", "figures", "records"):
        shutil.rmtree(out / name, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)


def _progress(console: Console) -> Progress:
    return Progress(
        TextColumn("{task.description:<28}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
    )


@dataclass(frozen=True)
class _Run:
    """One demo run's settings and the things its phases share."""

    out: Path
    seed: int
    starts: int
    backend: Backend
    lessons: tuple[Lesson, ...]
    teacher: str
    stack: Stack
    api: Client
    url: str
    token: str
    progress: Progress


def run_demo(
    out: Path,
    *,
    seed: int,
    starts: int,
    console: Console,
    backend: Backend = "zenoh",
    lessons: tuple[Lesson, ...] = LESSONS,
    teacher: str = "human",
) -> list[Row]:
    """Run the whole demo into ``out`` (module docstring); return the table's rows.

    Raises
    ------
    DemoError
        A service did not start, answer or stop cleanly (one line, naming its log).
    ServiceError
        The executor refused a record or lost the robot.
    """
    began = time.perf_counter()
    _fresh(out)
    token = secrets.token_urlsafe(24)
    timings: dict[str, float] = {}
    with Stack(out, token) as stack, _progress(console) as progress:
        mark = time.perf_counter()
        url = stack.start_api()
        stack.start_ingest()
        timings["start services"] = time.perf_counter() - mark
        with Client(url, token, timeout_s=_TIMEOUT_S) as api:
            run = _Run(
                out, seed, starts, backend, lessons, teacher, stack, api, url, token, progress
            )
            mark = time.perf_counter()
            _teach(run)
            timings["teach"] = time.perf_counter() - mark
            mark = time.perf_counter()
            _learn(run)
            timings["learn"] = time.perf_counter() - mark
            mark = time.perf_counter()
            rows = _execute(run)
            timings["execute"] = time.perf_counter() - mark
        mark = time.perf_counter()
        codes = stack.stop()
        timings["shut down"] = time.perf_counter() - mark
    unclean = {name: code for name, code in codes.items() if code != 0}
    if unclean:
        raise DemoError(f"services did not stop cleanly: {unclean} (logs in {out / 'logs'})")
    elapsed_s = time.perf_counter() - began
    timings["total"] = elapsed_s
    console.print(table(rows, f"taught over Zenoh, learned by the API, executed ({backend})"))
    console.print(LEGEND, style="dim")
    plot_executions(rows, out / "figures" / "executions.png")
    write_report(out, rows, intro=_intro(backend, starts, seed), timings=timings)
    console.print(
        f"{elapsed_s:.0f} s; services stopped cleanly. MCAP logs in {out / 'data'}, records, "
        f"figures and report.md in {out}/"
    )
    return rows


def _teach(run: _Run) -> None:
    """One teaching robot per lesson; advance the bar as they report; wait for them."""
    task = run.progress.add_task("teaching (sim robots)", total=DEMONSTRATIONS * len(run.lessons))
    names = []
    for lesson in run.lessons:
        name = f"teacher_{lesson.name}"
        names.append(name)
        teach = (DEMONSTRATIONS, lesson.name)
        run.stack.start_robot(
            name, lesson.taught_on, seed=run.seed, teach=teach, teacher=run.teacher
        )
    deadline_s = time.monotonic() + 120.0
    while not all(run.stack.exited(name) for name in names):
        done = sum(len(_TAUGHT.findall(run.stack.output(name))) for name in names)
        run.progress.update(task, completed=done)
        if time.monotonic() > deadline_s:
            raise DemoError(f"teaching did not finish in 120 s (logs in {run.stack.logs_dir})")
        time.sleep(0.1)
    run.progress.update(task, completed=DEMONSTRATIONS * len(run.lessons))
    for name in names:
        run.stack.wait_exit(name, 10.0)


def _learn(run: _Run) -> None:
    """``POST /primitives`` for each lesson's demonstrations; keep the records and figures."""
    task = run.progress.add_task("learning (API + worker)", total=len(run.lessons))
    (run.out / "records").mkdir(exist_ok=True)
    (run.out / "figures").mkdir(exist_ok=True)
    for lesson in run.lessons:
        segments = _wait_for_segments(run.api, f"teacher_{lesson.name}", lesson.name)
        options = learn_options(lesson.taught_on) if lesson.six_d else {}
        version = run.api.primitives.learn(lesson.name, segments, wait_s=LEARN_WAIT_S, **options)
        path = run.out / "records" / f"{lesson.name}.json"
        path.write_text(version.record.model_dump_json(indent=2), encoding="utf-8")
        figure = run.api.primitives.figure(lesson.name, version.number)
        (run.out / "figures" / f"{lesson.name}.png").write_bytes(figure)
        run.progress.advance(task)


def _execute(run: _Run) -> list[Row]:
    """Run each primitive on each of its scenes, all at once: one robot per scene.

    Over Zenoh every scene has its own simulated robot (``robot_<scene>``), as a fleet
    would; each robot's executor runs in its own thread. In-process the runs are sequential
    (they take a fraction of a second).
    """
    plan = [(lesson, scene) for lesson in run.lessons for scene in lesson.run_on]
    if run.backend == "sim":
        return [_execute_one(run, lesson, scene, None) for lesson, scene in plan]
    robots = {}
    for _lesson, scene in plan:
        name = "robot_" + scene.replace("-", "_")
        robots[scene] = (name, run.stack.start_robot(name, scene, seed=run.seed))
    with ThreadPoolExecutor(max_workers=len(plan), thread_name_prefix="cprim-demo") as pool:
        futures = [
            pool.submit(_execute_one, run, lesson, scene, robots[scene]) for lesson, scene in plan
        ]
        return [future.result() for future in futures]


def _execute_one(run: _Run, lesson: Lesson, scene: str, robot: tuple[str, str] | None) -> Row:
    """Pull ``lesson``'s primitive, run it from the random starts on ``scene``, report."""
    who = f"cell/{scene}" if robot is None else robot[0]
    task = run.progress.add_task(f"{who}: {lesson.name}", total=run.starts)
    pulled = pull(
        f"{lesson.name}@latest",
        run.url,
        token=run.token,
        cache_dir=run.out / "cache",
        accept_6d=lesson.six_d,
    )
    assert pulled.name is not None  # pulled from the API, so named and numbered
    assert pulled.version is not None

    def advance(_result: RunResult) -> None:
        run.progress.advance(task)

    if robot is None and isinstance(pulled.runnable, PrimitiveRecordV2):
        results = reproduce_peg(
            pulled.runnable, scene, count=run.starts, seed=run.seed, on_result=advance
        )
    elif robot is None:
        results = reproduce(
            pulled.record, scene, count=run.starts, seed=run.seed, on_result=advance
        )
    else:
        with ZenohRobot.connect(robot[0], connect=[robot[1]]) as link:
            results = run_zenoh(
                pulled.runnable, link, count=run.starts, seed=run.seed, on_result=advance
            )
    cache_dir = run.out / "cache"
    reports = reports_of(results, who)
    post_reports(
        run.url, pulled.name, pulled.version, reports, token=run.token, cache_dir=cache_dir
    )
    executions = run.api.executions.list(pulled.name, pulled.version).executions
    count = sum(1 for execution in executions if execution.robot == who)
    if lesson.six_d:
        return peg_row(lesson, pulled.runnable, pulled.version, scene, results, count)
    return _row(lesson, pulled.record, pulled.version, scene, results, count)


def _wait_for_segments(
    api: Client, robot: str, label: str, timeout_s: float = 30.0
) -> list[SegmentView]:
    """The robot's demonstrations labelled ``label``, once all are in finished logs.

    They are the segments its teach events mark (``client.logs.taught_segments``).
    """
    deadline_s = time.monotonic() + timeout_s
    found: list[SegmentView] = []
    while time.monotonic() < deadline_s:
        found = api.logs.taught_segments(robot, label=label)
        if len(found) >= DEMONSTRATIONS:
            return found[:DEMONSTRATIONS]
        time.sleep(0.2)
    raise DemoError(
        f"{len(found)} of {DEMONSTRATIONS} demonstrations of {label!r} by {robot} were "
        f"recorded and closed within {timeout_s:g} s"
    )


def _row(  # noqa: PLR0917 - one call site, names in order
    lesson: Lesson,
    record: PrimitiveRecord,
    version: int,
    scene: str,
    results: list[RunResult],
    reports: int,
) -> Row:
    goal = build_scene(scene).goal
    return Row(
        primitive=lesson.name,
        version=version,
        direction=record.direction,
        axes=record.n_compliant_axes,
        expected_axes=lesson.expected_axes,
        scene=scene,
        successes=tuple(result.success for result in results),
        distances_m=tuple(result.distance_to_goal_m for result in results),
        peak_force_n=max((result.peak_force_n for result in results), default=0.0),
        reports=reports,
        starts_m=np.array([result.start_m for result in results]).reshape(-1, 3),
        finals_m=np.array([result.final_m for result in results]).reshape(-1, 3),
        goal_m=goal.point_m,
        goal_direction=goal.direction,
    )


def _intro(backend: Backend, starts: int, seed: int) -> list[str]:
    executed = (
        "on a simulated robot over Zenoh (the executor streams the set-point and the 3x3 "
        "stiffness and damping; the robot's own 1 kHz loop applies them)"
        if backend == "zenoh"
        else "in-process on the MuJoCo cell"
    )
    return [
        (
            f"Simulated robots demonstrated {DEMONSTRATIONS} times per lesson in the MuJoCo cell "
            "(mu = 0.25), publishing F/T, tool pose and teach events on Zenoh under rmw_zenoh "
            "keys; `cprim ingest` recorded them into MCAP files; each lesson's demonstrations, "
            "cut by their teach events, went to `POST /primitives` and the worker learned them "
            "with the paper's default parameters. The executor pulled each version from the "
            f"API and ran it {executed} from {starts} random starts (seed {seed}), reporting "
            "every run to the API."
        ),
    ]


__all__ = ["LESSONS", "Lesson", "run_demo"]
