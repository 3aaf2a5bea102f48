"""``report.md`` and the console tables of ``python -m bench.paper``.

The first table puts each of the paper's (and DESIGN's) statements beside what was
re-measured here, the goal and whether it was met; then one section per experiment with its
tables, figures and notes.
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from pathlib import Path

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from bench.paper import Claim, Outcome, Settings, TableData

HOW = "`.venv/bin/python -m bench.paper [--quick] [--out DIR]`"


def _met(flag: bool | None) -> str:
    if flag is None:
        return "(baseline)"
    return "MET" if flag else "NOT MET"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def claims_table(outcomes: Sequence[Outcome]) -> TableData:
    claims: list[Claim] = [c for o in outcomes for c in o.claims]
    return TableData(
        "Section IV, re-measured: claim beside measurement",
        ["", "claim (paper / DESIGN)", "re-measured here", "goal", "met?"],
        [[c.experiment, c.claim, c.measured, c.goal, _met(c.met)] for c in claims],
    )


def goals_line(outcomes: Sequence[Outcome]) -> str:
    goals = [c for o in outcomes for c in o.claims if c.met is not None]
    met = sum(bool(c.met) for c in goals)
    return f"{met} of {len(goals)} goals met"


def write(out: Path, outcomes: Sequence[Outcome], settings: Settings, runtime_s: float) -> Path:
    """Write ``out / report.md`` (figures are already in ``out``)."""
    parts = [
        '# Section IV "Experiments and results", re-measured in the MuJoCo cell',
        "",
        (
            f"Regenerate with {HOW}. This run: "
            f"{'--quick (smoke test: small counts, not the report)' if settings.quick else 'full'}"
            f", seed {settings.seed}, {runtime_s:.0f} s wall on {platform.machine()} "
            f"(Python {platform.python_version()}). Everything is deterministic for a seed: the "
            "same numbers come out on every run on the same machine."
        ),
        "",
        (
            "The paper's experiments ran on a KUKA LWR4+ with a human teacher; here the robot "
            "is the project's MuJoCo cell (a sphere of 5 mm radius on three slide joints, "
            "mu = 0.25, elliptic cone, 1 ms step) and the teacher is simulated "
            "(`services.sim.teacher`: a push of 5-10 N whose direction wanders and is biased by "
            "a few degrees, damped by the hand). Learning is `pipeline.analyse` with the "
            "paper's parameters (alpha = 20°, sigma = 0.03 rad², 0.2 s windows, 1° grid); "
            "reproduction is `services.executor` (K = 500 N/m stiff, 0 compliant, damping "
            "ratio 0.7)."
        ),
        "",
        "## Summary",
        "",
        markdown_table(*_parts(claims_table(outcomes))),
        "",
        (
            f"**{goals_line(outcomes)}.** Rows marked (baseline) have no goal: they are reported "
            "whatever they score."
        ),
        "",
    ]
    for outcome in outcomes:
        parts += [f"## {outcome.title}", "", f"({outcome.seconds:.1f} s)", ""]
        for table in outcome.tables:
            parts += [f"**{table.title}**", "", markdown_table(table.header, table.rows), ""]
        for path, caption in outcome.figures:
            parts += [f"![{caption}]({path.name})", ""]
        for note in outcome.notes:
            parts += [note, ""]
    path = out / "report.md"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


def _parts(table: TableData) -> tuple[Sequence[str], Sequence[Sequence[str]]]:
    return table.header, table.rows


def rich_table(table: TableData) -> Table:
    shown = Table(title=table.title, title_justify="left", box=box.SIMPLE_HEAD)
    for column in table.header:
        shown.add_column(column, overflow="fold")
    for row in table.rows:
        styled = [
            f"[green]{c}[/]" if c == "MET" else f"[red]{c}[/]" if c == "NOT MET" else escape(c)
            for c in row
        ]
        shown.add_row(*styled)
    return shown


def show(console: Console, outcomes: Sequence[Outcome]) -> None:
    for outcome in outcomes:
        for table in outcome.tables:
            console.print(rich_table(table))
    console.print(rich_table(claims_table(outcomes)))
    console.print(goals_line(outcomes))
