"""Does a primitive run the same over Zenoh against ``cprim sim robot`` as in-process?

Run as ``.venv/bin/python -m bench.robot_link [--starts 10] [--seed 1] [--real-time-factor 1]``.

1. **Learn**: the simulated teacher demonstrates the funnel twice (``record_demonstrations``,
   perpendicular sides, seed 0) into a temporary folder; the MCAP files are read back with
   ``pipeline.logs.read_demonstration`` and learned with ``pipeline.analyse``.
2. **In-process** (``services.cell_run.reproduce``): the primitive on the MuJoCo cell of
   ``funnel-shifted`` and ``funnel-tilted``, from ``--starts`` random starts drawn with
   ``--seed``. The controller runs at every 1 ms physics step on the true, noise-free state.
3. **Over Zenoh** (``run_zenoh``): the same starts (the robot's ``sim/reset`` draws start
   ``i`` of the same ``random_starts_m(N, rng(seed))``) against a ``cprim sim robot`` child
   process listening on a free loopback port, at ``--real-time-factor``. The executor gets
   noisy poses and wrenches at 100 Hz, fits the velocity over 80 ms of poses and answers
   each pose with an ImpedanceCommand; the robot's 1 kHz loop applies the latest one. After
   every run the robot's ``sim/status`` gives that run's command ages (``command_age_ms``:
   robot clock at take-up minus the stamp of the pose the command answers; each reset
   clears them), and the wall time from one run's end to the next one's (reset, run,
   status queries) is kept.

Tables: per backend and scene the success count, the final distance to the goal (median,
max; mm; over Zenoh the robot's true distance from ``sim/status``, a few ms after the
HOLD), the goal distance of the position at the stop (over Zenoh the last measured pose),
the median duration (robot time), the median peak contact force (in-process the true force,
over Zenoh the measured one), the stop reasons and the wall time; for the Zenoh runs the
command ages (per-run percentiles, their median over the runs; the worst run's p99; the
maximum of all), commands taken up / IMPEDANCE commands sent, the robot's command timeouts,
its largest lag behind schedule and the wall time per run;
then Zenoh against in-process: the ratio of the median durations, the difference of the
median final distances, and how far apart the measured starts are (position noise).
Fewer commands taken up than sent means that some came so late that the next one overtook
them (a superseded command's age is not seen).
There is no goal: it is a comparison. The same tables go to ``--out`` (default
``bench/results/robot_link.md``, gitignored).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich import box
from rich.console import Console
from rich.table import Table

from cprim.pipeline import analyse
from cprim.pipeline.logs import read_demonstration
from cprim.schemas import PrimitiveRecord
from cprim.services.cell_run import reproduce
from cprim.services.demo.processes import ChildProcess, free_port
from cprim.services.executor.errors import RobotLinkError
from cprim.services.executor.run import RunResult, ZenohRobot, run_zenoh
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.session import record_demonstrations

REPO = Path(__file__).resolve().parents[1]
SCENES = ("funnel-shifted", "funnel-tilted")
ROBOT = "sim_robot"
NOTE = (
    "final dist: in-process at the stop (pressing at 10 N); over Zenoh the robot's true "
    "distance in sim/status after the HOLD, where the robot holds the tool still and the "
    "released contact lets it back out of the soft contact a little. dist at stop: "
    "the goal distance of the last measured pose (position noise 0.05 mm). Command ages "
    "are whole 10 ms sample periods: 0 = the command came before the period after its pose."
)
#: How long the robot child may take to say that it listens, seconds.
READY_TIMEOUT_S = 30.0


@dataclass
class SceneRuns:
    """The runs of one backend on one scene, and what the robot said about each."""

    backend: str
    scene: str
    results: list[RunResult] = field(default_factory=list)
    ages: list[dict[str, Any]] = field(default_factory=list)
    sent: list[int] = field(default_factory=list)
    walls_s: list[float] = field(default_factory=list)
    timeouts: int = 0
    lag_s: float = 0.0
    wall_s: float = 0.0


@dataclass(frozen=True)
class TableData:
    """A table both printed and written as markdown."""

    title: str
    header: list[str]
    rows: list[list[str]]


def learn_funnel(folder: Path) -> PrimitiveRecord:
    """Two teacher demonstrations of the funnel, written as MCAP, read back and learned."""
    written = record_demonstrations("funnel", folder, count=2, seed=0)
    demos = [read_demonstration(item.path).demonstration for item in written]
    return analyse(demos).record


def run_in_process(record: PrimitiveRecord, scene: str, count: int, seed: int) -> SceneRuns:
    runs = SceneRuns("in-process", scene)
    start = time.perf_counter()
    runs.results = reproduce(record, scene, count=count, seed=seed)
    runs.wall_s = time.perf_counter() - start
    return runs


def start_robot(folder: Path, rtf: float) -> tuple[ChildProcess, str]:
    """``cprim sim robot`` on a free loopback port; returns once it says it listens."""
    listen = f"tcp/127.0.0.1:{free_port()}"
    # --connect to a port nobody listens on: not the default 7447, where another job's
    # router may run.
    child = ChildProcess(
        [
            "sim",
            "robot",
            "--robot",
            ROBOT,
            "--scene",
            SCENES[0],
            "--listen",
            listen,
            "--connect",
            f"tcp/127.0.0.1:{free_port()}",
            "--real-time-factor",
            f"{rtf:g}",
        ],
        folder / "robot.log",
    )
    child.spawn()
    deadline = time.monotonic() + READY_TIMEOUT_S
    while "listening on" not in child.output():
        assert child.process is not None
        if child.process.poll() is not None or time.monotonic() > deadline:
            child.kill()
            raise RuntimeError(f"cprim sim robot did not start:\n{child.output()}")
        time.sleep(0.05)
    return child, listen


def run_over_zenoh(
    record: PrimitiveRecord, robot: ZenohRobot, scene: str, count: int, seed: int
) -> SceneRuns:
    runs = SceneRuns("zenoh", scene)
    before = robot.status() or {}
    marks = {"wall": time.perf_counter(), "sent": robot.commands_sent}

    def on_result(_result: RunResult) -> None:
        now = time.perf_counter()
        runs.walls_s.append(now - marks["wall"])
        # HOLD goes out HOLD_REPEATS times at every stop; only IMPEDANCE commands are aged.
        runs.sent.append(robot.commands_sent - int(marks["sent"]) - 3)
        try:
            status = robot.status() or {}
        except RobotLinkError:
            status = {}
        runs.ages.append(status.get("command_age_ms") or {"count": 0})
        runs.lag_s = max(runs.lag_s, float(status.get("lag_s") or 0.0))
        marks["wall"] = time.perf_counter()
        marks["sent"] = robot.commands_sent

    start = time.perf_counter()
    runs.results = run_zenoh(
        record, robot, count=count, seed=seed, scene=scene, on_result=on_result
    )
    runs.wall_s = time.perf_counter() - start
    after = robot.status() or {}
    runs.timeouts = int(after.get("timeouts", 0)) - int(before.get("timeouts", 0))
    return runs


# -- tables ----------------------------------------------------------------------------------


def _mm(metres: float) -> str:
    return "-" if np.isnan(metres) else f"{1e3 * metres:.2f}"


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def _median(values: Sequence[float]) -> float:
    finite = [v for v in values if not np.isnan(v)]
    return statistics.median(finite) if finite else float("nan")


def _stops(results: list[RunResult]) -> str:
    counts = Counter(str(result.stop_reason) for result in results)
    return ", ".join(f"{reason} {n}" for reason, n in sorted(counts.items()))


def results_table(all_runs: list[SceneRuns], count: int, seed: int) -> TableData:
    rows = []
    for runs in all_runs:
        results = runs.results
        distances = [r.distance_to_goal_m for r in results]
        goal = build_scene(runs.scene).goal
        at_stop = [goal.distance_m(r.final_m) for r in results]
        rows.append(
            [
                runs.scene,
                runs.backend,
                f"{sum(r.success for r in results)}/{len(results)}",
                _mm(_median(distances)),
                _mm(max(distances, default=float("nan"))),
                _mm(_median(at_stop)),
                f"{_median([r.duration_s for r in results]):.2f}",
                f"{_median([r.peak_force_n for r in results]):.2f}",
                _stops(results),
                f"{runs.wall_s:.1f}",
            ]
        )
    return TableData(
        f"funnel primitive (2 demonstrations), {count} random starts, seed {seed}",
        [
            "scene",
            "backend",
            "success",
            "final dist median mm",
            "final dist max mm",
            "dist at stop median mm",
            "duration median s",
            "peak force median N",
            "stops",
            "wall s",
        ],
        rows,
    )


def _age_summary(ages: list[dict[str, Any]]) -> dict[str, float | None]:
    with_ages = [a for a in ages if a.get("count")]
    if not with_ages:
        return dict.fromkeys(("p50", "p90", "p99", "worst p99", "max"))
    return {
        "p50": statistics.median(a["p50"] for a in with_ages),
        "p90": statistics.median(a["p90"] for a in with_ages),
        "p99": statistics.median(a["p99"] for a in with_ages),
        "worst p99": max(a["p99"] for a in with_ages),
        "max": max(a["max"] for a in with_ages),
    }


def link_table(zenoh_runs: list[SceneRuns], rtf: float) -> TableData:
    rows = []
    for runs in zenoh_runs:
        ages = _age_summary(runs.ages)
        taken = sum(int(a.get("count", 0)) for a in runs.ages)
        sent = sum(runs.sent)
        rows.append(
            [
                runs.scene,
                _ms(ages["p50"]),
                _ms(ages["p90"]),
                _ms(ages["p99"]),
                _ms(ages["worst p99"]),
                _ms(ages["max"]),
                f"{taken}/{sent}",
                str(runs.timeouts),
                f"{1e3 * runs.lag_s:.0f}",
                f"{statistics.median(runs.walls_s):.2f}" if runs.walls_s else "-",
                f"{runs.wall_s:.1f}",
            ]
        )
    return TableData(
        f"over Zenoh at {rtf:g}x real time: command age when the robot takes a command up "
        "(robot ms; p50/p90/p99: median over the runs of each run's percentile)",
        [
            "scene",
            "age p50",
            "age p90",
            "age p99",
            "worst run p99",
            "age max",
            "taken up / sent",
            "robot timeouts",
            "robot lag max ms",
            "wall per run s",
            "wall total s",
        ],
        rows,
    )


def comparison_table(all_runs: list[SceneRuns]) -> TableData:
    by_key = {(runs.backend, runs.scene): runs for runs in all_runs}
    rows = []
    for scene in SCENES:
        sim, zen = by_key[("in-process", scene)].results, by_key[("zenoh", scene)].results
        ratio = _median([r.duration_s for r in zen]) / _median([r.duration_s for r in sim])
        diff = _median([r.distance_to_goal_m for r in zen]) - _median(
            [r.distance_to_goal_m for r in sim]
        )
        offsets = [
            float(np.linalg.norm(z.start_m - s.start_m)) for z, s in zip(zen, sim, strict=False)
        ]
        rows.append(
            [
                scene,
                f"{ratio:.2f}",
                f"{1e3 * diff:+.2f}",
                f"{sum(r.success for r in sim)} -> {sum(r.success for r in zen)}",
                _mm(max(offsets, default=float("nan"))),
            ]
        )
    return TableData(
        "Zenoh against in-process, same starts",
        [
            "scene",
            "duration median ratio zenoh/sim",
            "final dist median diff mm (zenoh - sim)",
            "successes sim -> zenoh",
            "start offset max mm",
        ],
        rows,
    )


def print_table(console: Console, data: TableData) -> None:
    table = Table(title=data.title, title_justify="left", box=box.SIMPLE_HEAD)
    for index, column in enumerate(data.header):
        table.add_column(column, justify="left" if index == 0 or column == "stops" else "right")
    for row in data.rows:
        table.add_row(*row)
    console.print(table)


def markdown(data: TableData) -> str:
    lines = [f"**{data.title}**", "", "| " + " | ".join(data.header) + " |"]
    lines.append("|" + "---|" * len(data.header))
    lines += [
        "| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in data.rows
    ]
    return "\n".join(lines)


def write_report(
    path: Path,
    tables: list[TableData],
    notes: list[str],
    args: argparse.Namespace,
    total_s: float,
) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = [
        "# A funnel primitive in-process and over Zenoh (`bench.robot_link`)",
        "",
        (
            f"`.venv/bin/python -m bench.robot_link --starts {args.starts} --seed {args.seed} "
            f"--real-time-factor {args.real_time_factor:g}`; {platform.node()}, "
            f"{platform.python_version()}, {total_s:.0f} s in all."
        ),
        "",
    ]
    for data in tables:
        parts += [markdown(data), ""]
    parts += [f"- {note}" for note in notes]
    path.write_text("\n".join(parts) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--real-time-factor", type=float, default=1.0)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "robot_link.md")
    args = parser.parse_args(argv)
    console = Console(width=160)
    began = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cprim-bench-link-") as tmp:
        folder = Path(tmp)
        record = learn_funnel(folder / "demos")
        console.print(
            f"learned from 2 funnel demonstrations: direction "
            f"{np.round(record.direction, 3).tolist()}, {record.n_compliant_axes} compliant axes"
        )
        all_runs = [run_in_process(record, scene, args.starts, args.seed) for scene in SCENES]
        child, listen = start_robot(folder, args.real_time_factor)
        try:
            with ZenohRobot.connect(ROBOT, connect=[listen]) as robot:
                robot.first_state(10.0)
                all_runs += [
                    run_over_zenoh(record, robot, scene, args.starts, args.seed) for scene in SCENES
                ]
        finally:
            code = child.stop()
            log = child.output()
        if code != 0:
            console.print(f"[red]cprim sim robot exited with {code}[/]:\n{log}")
        warnings = [line for line in log.splitlines() if " WARNING " in line or " ERROR " in line]
    total_s = time.perf_counter() - began
    tables = [
        results_table(all_runs, args.starts, args.seed),
        link_table([r for r in all_runs if r.backend == "zenoh"], args.real_time_factor),
        comparison_table(all_runs),
    ]
    for data in tables:
        print_table(console, data)
    notes = [NOTE, *(f"robot log: {line}" for line in warnings)]
    for note in notes:
        console.print(note, highlight=False)
    console.print(f"{total_s:.0f} s in all; written to {args.out}")
    write_report(args.out, tables, notes, args, total_s)
    return 0


if __name__ == "__main__":
    sys.exit(main())
