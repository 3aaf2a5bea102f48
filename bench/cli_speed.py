"""How long does ``cprim`` take to start? Medians of whole processes, as ratios to Python's.

Run as ``.venv/bin/python -m bench.cli_speed [--runs 10]``.

Each command runs ``--runs`` times in a new process (after one untimed warm-up run each, so
that the bytecode and the page cache are warm), with the console script's own import, as
``cprim`` does: ``python -c "from cprim.services.cli import main; main()" ARGS``. The
baseline is ``python -c pass`` (the interpreter's start-up, ``site`` and the editable
install's finder included), measured the same way. Printed: the median, p10 and p90 of the
wall-clock time in milliseconds, the median CPU time (user + system, which other jobs on
the machine inflate less than the wall clock), each median's ratio to the baseline's, the
load average, and whether the wall-clock median meets the goal (300 ms for ``--help`` and
``learn --help``).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

#: What is timed: (label, argv after the interpreter).
CLI = "from cprim.services.cli import main; main()"
COMMANDS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("python -c pass", ("-c", "pass")),
    ("cprim --help", ("-c", CLI, "--help")),
    ("cprim learn --help", ("-c", CLI, "learn", "--help")),
    ("cprim --version", ("-c", CLI, "--version")),
)
#: The goal for a median, milliseconds (the labels without one are only reported).
GOAL_MS = {"cprim --help": 300.0, "cprim learn --help": 300.0}


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(argv: Sequence[str]) -> tuple[float, float, int]:
    """One process ``python argv``: wall-clock and CPU (user + system) ms, exit status."""
    cpu_s = _children_cpu_s()
    began = time.perf_counter()
    done = subprocess.run(  # noqa: S603 - our own interpreter and fixed arguments
        [sys.executable, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False
    )
    wall_ms = (time.perf_counter() - began) * 1e3
    return wall_ms, (_children_cpu_s() - cpu_s) * 1e3, done.returncode


@dataclass(frozen=True)
class Timing:
    """The runs of one command: wall-clock and CPU milliseconds, the last exit status."""

    label: str
    wall_ms: list[float]
    cpu_ms: list[float]
    code: int


def measure(runs: int) -> list[Timing]:
    """Every command of :data:`COMMANDS`: ``runs`` timed runs after one warm-up.

    The status is the last run's (a command this version does not have exits 2).
    """
    timings = []
    for label, argv in COMMANDS:
        run_once(argv)
        walls, cpus, code = [], [], 0
        for _ in range(runs):
            wall_ms, cpu_ms, code = run_once(argv)
            walls.append(wall_ms)
            cpus.append(cpu_ms)
        timings.append(Timing(label, walls, cpus, code))
    return timings


def _percentile(values: list[float], q: int) -> float:
    return statistics.quantiles(values, n=10, method="inclusive")[q // 10 - 1]


def main(argv: Sequence[str] | None = None) -> int:
    """Print the table; exit 1 if a goal is missed (with ``--check``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="timed runs per command")
    parser.add_argument("--check", action="store_true", help="exit 1 if a goal is missed")
    args = parser.parse_args(argv)
    if args.runs < 2:
        parser.error("--runs must be at least 2")
    timings = measure(args.runs)
    base_wall_ms = statistics.median(timings[0].wall_ms)
    base_cpu_ms = statistics.median(timings[0].cpu_ms)
    print(f"{'command':<20}{'wall':>7}{'p10':>6}{'p90':>6}{'ratio':>7}{'cpu':>7}{'ratio':>7}  goal")
    missed = []
    for timing in timings:
        wall_ms = statistics.median(timing.wall_ms)
        cpu_ms = statistics.median(timing.cpu_ms)
        goal_ms = GOAL_MS.get(timing.label)
        verdict = f"(exit {timing.code})" if timing.code else ""
        if goal_ms is not None and not timing.code:
            met = wall_ms <= goal_ms
            verdict = f"<= {goal_ms:.0f} ms {'met' if met else 'NOT met'}"
            if not met:
                missed.append(timing.label)
        elif goal_ms is not None:
            missed.append(timing.label)
        print(
            f"{timing.label:<20}{wall_ms:>7.0f}{_percentile(timing.wall_ms, 10):>6.0f}"
            f"{_percentile(timing.wall_ms, 90):>6.0f}{wall_ms / base_wall_ms:>6.1f}x"
            f"{cpu_ms:>7.0f}{cpu_ms / base_cpu_ms:>6.1f}x  {verdict}"
        )
    load = ", ".join(f"{value:.1f}" for value in os.getloadavg())
    print(
        f"medians of {args.runs} runs, ms; load average {load} on {os.cpu_count()} cores; "
        f"{len(GOAL_MS) - len(missed)} of {len(GOAL_MS)} goals met (wall)"
    )
    return 1 if missed and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
