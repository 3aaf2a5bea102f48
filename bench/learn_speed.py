"""How fast is learning, and how much does vectorised voting buy? (``make bench``).

Run as ``.venv/bin/python -m bench.learn_speed [--reps 30] [--literal-reps 5]``.

Demonstrations come from the analytic funnel (:func:`pipeline.synthetic.sets.funnel_set`,
45-degree cone, 10 s at 100 Hz each, ground truth -z). Timings are wall-clock medians (and
10th / 90th percentiles) over repeated runs after warm-up runs; the demonstrations are
generated once, outside the timing.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.literal_voting import literal_vote
from cprim.pipeline import analyse, learn
from cprim.pipeline.direction import vote
from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.synthetic.sets import DOWN, funnel_set
from cprim.schemas import Demonstration, LearningParams, PolygonMode

#: Start of each slide, metres from the funnel's axis: far enough for 10 s of sliding.
RADIUS_M = 0.2
WARMUP = 3
#: Goals: learning time per set of demonstrations (ms) and the voting speed-up.
GOAL_MS = {2: 20.0, 32: 300.0}
GOAL_SPEEDUP = 50.0


@dataclass(frozen=True)
class Timing:
    """Wall-clock times of repeated runs, milliseconds."""

    ms: np.ndarray

    @property
    def median(self) -> float:
        return float(np.median(self.ms))

    def cells(self) -> list[str]:
        p10, p50, p90 = np.percentile(self.ms, [10, 50, 90])
        return [f"{p50:.2f}", f"{p10:.2f}", f"{p90:.2f}", str(len(self.ms))]


def timed(run: Callable[[], object], reps: int, warmup: int = WARMUP) -> Timing:
    """Call ``run`` ``warmup`` times untimed, then ``reps`` times timed."""
    for _ in range(warmup):
        run()
    ms = np.empty(reps)
    for k in range(reps):
        start = time.perf_counter_ns()
        run()
        ms[k] = (time.perf_counter_ns() - start) * 1e-6
    return Timing(ms)


def verdict(met: bool) -> str:
    return "[green]met[/]" if met else "[bold red]NOT met[/]"


def demonstration_sets() -> dict[int, list[Demonstration]]:
    """2 demonstrations from perpendicular sides; 32 from 4 sides at 90 degrees, 8 each."""
    return {
        2: funnel_set([0.0, 90.0], seed=1, radius_m=RADIUS_M),
        32: funnel_set([0.0, 90.0, 180.0, 270.0] * 8, seed=2, radius_m=RADIUS_M),
    }


def learn_rows(sets: dict[int, list[Demonstration]], reps: int) -> tuple[Table, Table, list[bool]]:
    speed = Table(title="learn(): demonstrations -> primitive record")
    for name in ("demos", "polygon mode", "windows", "median ms", "p10 ms", "p90 ms", "runs"):
        speed.add_column(name, justify="right")
    speed.add_column("goal")
    accuracy = Table(title="arcs vs corners: accuracy against the ground truth -z")
    for name in ("demos", "polygon mode", "direction error deg", "margin deg", "axes", "inliers"):
        accuracy.add_column(name, justify="right")
    goals: list[bool] = []
    for n, demos in sets.items():
        for mode in PolygonMode:
            params = LearningParams(polygon=mode)
            timing = timed(partial(learn, demos, params), reps)
            result = analyse(demos, params)
            met = timing.median <= GOAL_MS[n]
            goals.append(met)
            goal = f"<= {GOAL_MS[n]:g} ms: {verdict(met)}"
            speed.add_row(str(n), mode.value, str(len(result.polygons)), *timing.cells(), goal)
            error = float(angle_between_deg(np.asarray(result.record.direction), DOWN))
            accuracy.add_row(
                str(n),
                mode.value,
                f"{error:.2f}",
                f"{np.degrees(result.margin_rad):.2f}",
                str(result.compliance.n_axes),
                f"{int(result.inliers.sum())}/{len(result.inliers)}",
            )
    return speed, accuracy, goals


def voting_rows(demos: Sequence[Demonstration], reps: int, literal_reps: int) -> tuple[Table, bool]:
    table = Table(title="voting (Alg. 1 rows 6-13) on the 2-demonstration polygons")
    columns = ("polygon mode", "polygons x cells", "vectorised median ms", "vectorised p10-p90")
    for name in (*columns, "literal median ms", "literal p10-p90", "speed-up", "counts"):
        table.add_column(name, justify="right")
    table.add_column("goal")
    met_all = True
    for mode in PolygonMode:
        params = LearningParams(polygon=mode)
        result = analyse(demos, params)
        polygons, cell = result.polygons, float(np.radians(params.grid_deg))
        grid = vote(polygons, cell)
        literal = literal_vote(polygons, grid)
        assert np.array_equal(literal, grid.counts), (
            f"{mode.value}: literal and vectorised votes differ in "
            f"{int(np.sum(literal != grid.counts))} of {literal.size} cells"
        )
        fast = timed(partial(vote, polygons, cell), reps)
        slow = timed(partial(literal_vote, polygons, grid), literal_reps, warmup=1)
        ratio = slow.median / fast.median
        met = ratio >= GOAL_SPEEDUP
        met_all &= met
        fast_p10, fast_p90 = np.percentile(fast.ms, [10, 90])
        slow_p10, slow_p90 = np.percentile(slow.ms, [10, 90])
        table.add_row(
            mode.value,
            f"{len(polygons)} x {grid.counts.size}",
            f"{fast.median:.3f}",
            f"{fast_p10:.3f}-{fast_p90:.3f}",
            f"{slow.median:.1f}",
            f"{slow_p10:.1f}-{slow_p90:.1f}",
            f"{ratio:,.0f}x",
            "identical",
            f">= {GOAL_SPEEDUP:g}x: {verdict(met)}",
        )
    return table, met_all


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=30, help="timed runs of learn and vote")
    parser.add_argument("--literal-reps", type=int, default=5, help="timed literal votes")
    args = parser.parse_args(argv)
    console = Console(width=None if sys.stdout.isatty() else 150)
    sets = demonstration_sets()
    console.print(
        f"funnel demonstrations: {', '.join(f'{n} x {sets[n][0].duration_s:.1f} s' for n in sets)}"
        f" at 100 Hz; {WARMUP} warm-up runs, then {args.reps} timed "
        f"({args.literal_reps} for the literal voting)"
    )
    speed, accuracy, goals = learn_rows(sets, args.reps)
    console.print(speed)
    console.print(accuracy)
    voting, fast_enough = voting_rows(sets[2], args.reps, args.literal_reps)
    console.print(voting)
    met = sum(goals) + fast_enough
    console.print(f"goals met: {met} of {len(goals) + 1}")


if __name__ == "__main__":
    main()
