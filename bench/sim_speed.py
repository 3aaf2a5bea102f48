"""How fast does the robot cell run with the Python controller in the loop?

Run as ``.venv/bin/python -m bench.sim_speed [--reps 7] [--starts 5]``.

The real-time factor is simulated time / wall-clock time of
:func:`services.executor.backend.execute` (the impedance controller in Python, one control
period per 1 ms physics step, the MuJoCo backend writing ``ctrl`` directly), for a 2-axis
funnel primitive (direction -z, axes x and y, the execution parameters a funnel
demonstration gives) from ``--starts`` fixed random starts; the cell is compiled once,
outside the timing. Each repetition times all starts; the table shows the median over the
repetitions with the 10th and 90th percentiles. For comparison: the physics alone on the
same motions (the controller's commands replayed, one ``ctrl`` write and ``mj_step`` per
step: the floor of any Python loop), the same loop with 2 physics steps per control
period, the other scenes, and the simulated teacher.
Goal: the controller-in-the-loop median >= 50x real time on the straight funnel.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import numpy as np
from rich.console import Console
from rich.table import Table

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.services.executor.backend import execute
from cprim.services.executor.control import ImpedanceController
from cprim.services.sim.backend import MujocoBackend
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import demonstrate

GOAL_RT = 50.0
WARMUP = 1

RECORD = PrimitiveRecord(
    frame_id="base",
    direction=(0.0, 0.0, -1.0),
    compliant_axes=[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)],
    execution=ExecutionParams(
        speed_m_s=0.027,
        travel_m=0.076,
        stall_speed_m_s=0.0027,
        force_limit_n=20.0,
        time_limit_s=10.7,
    ),
)


def rt_factors(run: Callable[[], float], reps: int) -> np.ndarray:
    """Real-time factors of ``reps`` calls of ``run`` (which returns simulated seconds)."""
    for _ in range(WARMUP):
        run()
    factors = np.empty(reps)
    for k in range(reps):
        start = time.perf_counter()
        simulated_s = run()
        factors[k] = simulated_s / (time.perf_counter() - start)
    return factors


def controller_run(
    scene_name: str, starts: np.ndarray, steps_per_period: int
) -> Callable[[], float]:
    cell = Cell(build_scene(scene_name), CellParams())
    backend = MujocoBackend(cell, physics_steps_per_period=steps_per_period)
    controller = ImpedanceController(RECORD, mass_kg=backend.mass_kg, period_s=backend.period_s)

    def run() -> float:
        simulated = 0.0
        for start in starts:
            cell.reset(start)
            simulated += execute(backend, controller).duration_s
        return simulated

    return run


def replay_run(scene_name: str, starts: np.ndarray) -> Callable[[], float]:
    """The same motions without the controller: replay its commands, one step each."""
    cell = Cell(build_scene(scene_name), CellParams())
    backend = MujocoBackend(cell)
    controller = ImpedanceController(RECORD, mass_kg=backend.mass_kg, period_s=backend.period_s)
    commands = []
    for start in starts:
        cell.reset(start)
        trace = execute(backend, controller, trace_period_s=cell.timestep_s).trace
        assert trace is not None
        commands.append([tuple(row) for row in trace.command_n.tolist()])

    def run() -> float:
        ctrl, step = cell.force_command_n, cell.step
        for start, forces in zip(starts, commands, strict=True):
            cell.reset(start)
            for force in forces:
                ctrl[:] = force
                step()
        return sum(len(forces) for forces in commands) * cell.timestep_s

    return run


def teacher_run(scene_name: str, count: int) -> Callable[[], float]:
    scene = build_scene(scene_name)
    cell = Cell(scene, CellParams())
    starts = scene.demonstration_starts_m(count)

    def run() -> float:
        rng = np.random.default_rng(0)
        return sum(demonstrate(cell, start, rng).duration_s for start in starts)

    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--starts", type=int, default=5)
    args = parser.parse_args(argv)
    console = Console()
    starts = {
        name: build_scene(name).random_starts_m(args.starts, np.random.default_rng(1))
        for name in ("funnel", "funnel-curved", "groove")
    }
    reps = args.reps
    rows: list[tuple[str, np.ndarray]] = [
        (f"controller, {name}", rt_factors(controller_run(name, starts[name], 1), reps))
        for name in ("funnel", "funnel-curved", "groove")
    ]
    rows += [
        (
            "controller, funnel, 2 steps/period",
            rt_factors(controller_run("funnel", starts["funnel"], 2), reps),
        ),
        (
            "physics only (replayed commands), funnel",
            rt_factors(replay_run("funnel", starts["funnel"]), reps),
        ),
        ("teacher, funnel", rt_factors(teacher_run("funnel", 2), reps)),
    ]
    table = Table(
        title=f"real-time factor (simulated s / wall s), {args.reps} reps, "
        f"{args.starts} starts, 1 ms physics step",
        title_justify="left",
    )
    for column in ("loop", "median", "p10", "p90"):
        table.add_column(column, justify="left" if column == "loop" else "right")
    for label, factors in rows:
        p10, p50, p90 = np.percentile(factors, [10, 50, 90])
        table.add_row(label, f"{p50:.0f}x", f"{p10:.0f}x", f"{p90:.0f}x")
    console.print(table)
    median = float(np.median(rows[0][1]))
    met = median >= GOAL_RT
    console.print(
        f"controller in the loop on the funnel: {median:.0f}x real time "
        f"(goal >= {GOAL_RT:.0f}x: {'met' if met else 'NOT met'})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
