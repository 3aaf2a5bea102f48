"""``python -m bench.paper [--quick] [--teacher NAME] [--compare] [--check] [--out DIR]``.

Also ``[--only e1,e2,e3,e4,e5] [--seed N]``.

Runs E1-E5 and the speed measurement with fixed seeds, shows progress bars, prints the
tables and writes ``report.md``, ``claims.json`` and the PNG figures into ``--out``
(default ``bench/results/paper``, which git ignores). ``--teacher`` picks the teaching style
of E1-E3 (``human``, the default, or ``precise``); ``--compare`` runs E1-E3 with both, the
chosen one first. ``--check`` exits with status 1, naming them, when goals were missed.
``--quick`` is a smoke test of the same code with small counts (under a minute); its
numbers are not the report's. ``--only`` runs some experiments (``e4`` includes the speed
measurement, which reports E4's runs too), for example E1 alone while the estimator
changes; ``--seed`` draws everything from another seed (the report's is 2017), to check
that a change holds beyond the report's draw.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from bench.paper import (
    Advance,
    Claim,
    Outcome,
    Settings,
    TableData,
    e1_direction,
    e2_axes,
    e3_side,
    e4_figure,
    e4_reproduce,
    e5_peg,
    report,
)
from bench.sim_speed import GOAL_RT, controller_run, rt_factors
from cprim.pipeline.synthetic.person import STYLES, TeachingStyle
from cprim.services.sim.scenes import build_scene

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "results" / "paper"
SPEED_STARTS = 5
EXPERIMENTS = ("e1", "e2", "e3", "e4", "e5")


def experiments(text: str) -> tuple[str, ...]:
    """``--only``: the experiments named in ``text`` (comma-separated), in the report's order.

    Raises
    ------
    argparse.ArgumentTypeError
        Naming an unknown experiment and the known ones (argparse: one line, exit 2).
    """
    named = {item.strip().lower() for item in text.split(",") if item.strip()}
    unknown = sorted(named - set(EXPERIMENTS))
    if unknown or not named:
        raise argparse.ArgumentTypeError(
            f"unknown experiment(s) {', '.join(unknown) or '(none)'}; "
            f"known: {','.join(EXPERIMENTS)}"
        )
    return tuple(name for name in EXPERIMENTS if name in named)


def speed(settings: Settings, data: e4_reproduce.E4Data, advance: Advance) -> Outcome:
    """Real-time factor: ``bench.sim_speed``'s measurement, and E4's runs as they went."""
    began = time.perf_counter()
    starts = build_scene("funnel").random_starts_m(SPEED_STARTS, np.random.default_rng(1))
    factors = rt_factors(controller_run("funnel", starts, 1), settings.speed_reps)
    advance()
    kinds: dict[str, list[e4_reproduce.Runs]] = {"primitive / stiff": [], "DMP": []}
    for run in data.runs:
        kinds["DMP" if run.controller.startswith("DMP") else "primitive / stiff"].append(run)
    rows = [
        [
            "bench.sim_speed: impedance controller, funnel, 1 ms step",
            f"{len(factors)} reps x {SPEED_STARTS} starts",
            (
                f"{np.median(factors):.0f}x (p10 {np.percentile(factors, 10):.0f}x, "
                f"p90 {np.percentile(factors, 90):.0f}x)"
            ),
        ]
    ]
    for kind, runs in kinds.items():
        simulated = sum(float(r.duration_s.sum()) for r in runs)
        wall = sum(r.wall_s for r in runs)
        rows.append(
            [
                f"E4 as run: {kind} (incl. building the cell per scene)",
                f"{sum(len(r.success) for r in runs)} runs, {simulated:.0f} s simulated",
                f"{simulated / wall:.0f}x",
            ]
        )
    median = float(np.median(factors))
    outcome = Outcome("speed", "Speed of the simulation")
    outcome.tables.append(
        TableData("Real-time factor (simulated s / wall s)", ["loop", "work", "factor"], rows)
    )
    outcome.claims.append(
        Claim(
            "speed",
            "docs: roughly 45-90x real time with a Python controller at a 1 ms step",
            f"{median:.0f}x (bench.sim_speed), E4 primitive runs "
            + rows[1][2]
            + f", DMP runs {rows[2][2]}",
            f">= {GOAL_RT:.0f}x (bench.sim_speed's goal)",
            median >= GOAL_RT,
        )
    )
    outcome.seconds = time.perf_counter() - began
    return outcome


def e4_and_speed(
    settings: Settings, style: TeachingStyle, out: Path, task: Callable[[str, int], Advance]
) -> list[Outcome]:
    """E4 (learned from ``style``) and the speed measurement, which reports E4's runs too."""
    step = task("E4 reproductions", e4_reproduce.work_units(settings))
    began = time.perf_counter()
    data = e4_reproduce.collect(settings, step, style)
    figures = [
        (e4_figure.trajectories_figure(data, out / "e4_fig12_trajectories.png"), "Fig. 12"),
        (e4_figure.distance_figure(data, out / "e4_final_distance.png"), "final distances"),
    ]
    return [
        e4_reproduce.outcome(data, figures, time.perf_counter() - began),
        speed(settings, data, task("speed (bench.sim_speed)", 1)),
    ]


def teachers(name: str, compare: bool) -> list[TeachingStyle]:
    """The styles E1-E3 run with: ``name``'s, then (with ``compare``) every other preset."""
    chosen = STYLES[name]
    return [chosen, *(s for s in STYLES.values() if s is not chosen)] if compare else [chosen]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small counts, a smoke test")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    parser.add_argument(
        "--teacher", choices=list(STYLES), default="human", help="teaching style of E1-E3"
    )
    parser.add_argument(
        "--compare", action="store_true", help="run E1-E3 with every teacher, --teacher first"
    )
    parser.add_argument(
        "--check", action="store_true", help="exit 1, naming them, when goals were missed"
    )
    parser.add_argument(
        "--only",
        type=experiments,
        default=EXPERIMENTS,
        help="experiments to run, comma-separated (e1,e2,e3,e4,e5; e4 includes the speed)",
    )
    parser.add_argument("--seed", type=int, default=None, help="seed of every draw (2017)")
    args = parser.parse_args(argv)
    settings = Settings.quick_run() if args.quick else Settings.full()
    if args.seed is not None:
        settings = dataclasses.replace(settings, seed=args.seed)
    only: tuple[str, ...] = args.only
    styles = teachers(args.teacher, args.compare)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    console = Console()
    began = time.perf_counter()
    outcomes: list[Outcome] = []
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console, transient=False) as progress:

        def task(label: str, total: int) -> Advance:
            handle = progress.add_task(label, total=total)
            advance: Callable[[], None] = lambda: progress.advance(handle)  # noqa: E731
            return advance

        for name, experiment, label in (
            ("e1", e1_direction, "E1 funnel sessions, sets"),
            ("e2", e2_axes, "E2 free/wall/groove/funnel, sets"),
            ("e3", e3_side, "E3 groove side, pairs"),
        ):
            for style in styles if name in only else []:
                step = task(f"{label} ({style.name})", experiment.work_units(settings))
                outcomes.append(experiment.run(settings, style, out, step))
        if "e4" in only:
            outcomes += e4_and_speed(settings, styles[0], out, task)
        if "e5" in only:
            step = task("E5 peg-in-hole runs", e5_peg.work_units(settings))
            outcomes.append(e5_peg.run(settings, styles[0], step))
    runtime = time.perf_counter() - began
    path = report.write(out, outcomes, styles, settings, runtime)
    report.show(console, outcomes, styles)
    console.print(
        f"wrote {path} and {sum(len(o.figures) for o in outcomes)} figures in {runtime:.0f} s"
    )
    return check(console, outcomes) if args.check else 0


def check(console: Console, outcomes: list[Outcome]) -> int:
    """``--check``: 1, with a line per missed goal, when any goal was missed; else 0."""
    missed = report.missed(outcomes)
    for claim in missed:
        console.print(
            f"goal missed: {claim.experiment} [{claim.teacher or '-'}] {claim.claim}: "
            f"{claim.measured} (goal {claim.goal})",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
