"""``report.md``, ``claims.json`` and the console tables of ``python -m bench.paper``.

The first table states the teacher(s) the run used; the second puts each of the paper's
(and the docs', and the issue's) statements, worded by what was tested, beside what was
re-measured here, the goal and whether it was met (with ``--compare`` each claim once per
teacher, one row after the other); then one section per experiment and teacher with its
tables, figures and notes. ``claims.json`` holds the same claims for programs.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import platform
from collections.abc import Sequence
from pathlib import Path

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from bench.paper import DRAW_USED, Claim, Outcome, Settings, TableData
from cprim.pipeline.synthetic.person import TeachingStyle

HOW = "`.venv/bin/python -m bench.paper [--quick] [--teacher human|precise] [--compare] [--check]`"


def _met(flag: bool | None) -> str:
    if flag is None:
        return "(baseline)"
    return "MET" if flag else "NOT MET"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _span(values: tuple[float, float], scale: float = 1.0) -> str:
    low, high = values[0] * scale, values[1] * scale
    return f"{low:g}" if low == high else f"{low:g}-{high:g}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def teacher_table(styles: Sequence[TeachingStyle]) -> TableData:
    """The teaching styles of the run, with their main numbers (ranges drawn per demo)."""
    rows = []
    for style in styles:
        push = f"{_span(style.push_n)} ({'varies within' if style.push_varies else 'constant'})"
        sensor = (
            f"noise {style.force_noise_n:g} N, {style.position_noise_m * 1e3:g} mm; "
            f"bias sd {style.ft_bias_n:g} N, drift {style.ft_drift_n:g} N / 10 s, "
            f"gravity residual +-{style.gravity_residual_n:g} N"
        )
        hand = (
            f"pauses {style.pauses_per_s:g}/s, tremor {_span(style.tremor_n)} N, "
            f"approach {_span(style.approach_m, 100.0)} cm"
        )
        rows.append(
            [
                style.name,
                _span(style.wander_deg),
                _span(style.bias_deg),
                f"{style.max_error_deg:g}",
                push,
                _span(style.speed_m_s),
                sensor,
                hand,
            ]
        )
    return TableData(
        "Teacher (pipeline.synthetic.person): ranges each demonstration draws from",
        [
            "teacher",
            "wander, deg",
            "bias, deg",
            "cap, deg",
            "push, N",
            "speed, m/s",
            "sensor",
            "hand",
        ],
        rows,
    )


def ordered_claims(outcomes: Sequence[Outcome]) -> list[Claim]:
    """Every claim, experiment by experiment; the teachers' versions of a claim adjacent."""
    claims: list[Claim] = []
    for key in dict.fromkeys(o.key for o in outcomes):
        mine = [o.claims for o in outcomes if o.key == key]
        for row in itertools.zip_longest(*mine):
            claims += [c for c in row if c is not None]
    return claims


def claims_table(outcomes: Sequence[Outcome]) -> TableData:
    return TableData(
        "Section IV, re-measured: claim beside measurement",
        ["", "teacher", "claim (paper / docs)", "re-measured here", "goal", "met?"],
        [
            [c.experiment, c.teacher or "-", c.claim, c.measured, c.goal, _met(c.met)]
            for c in ordered_claims(outcomes)
        ],
    )


def missed(outcomes: Sequence[Outcome]) -> list[Claim]:
    """The claims with a goal that was not met, in report order."""
    return [c for c in ordered_claims(outcomes) if c.met is False]


def goals_line(outcomes: Sequence[Outcome]) -> str:
    goals = [c for c in ordered_claims(outcomes) if c.met is not None]
    met = sum(bool(c.met) for c in goals)
    return f"{met} of {len(goals)} goals met"


def write(
    out: Path,
    outcomes: Sequence[Outcome],
    styles: Sequence[TeachingStyle],
    settings: Settings,
    runtime_s: float,
) -> Path:
    """Write ``out / report.md`` and ``out / claims.json`` (figures are already in ``out``)."""
    names = " and ".join(style.name for style in styles)
    parts = [
        '# Section IV "Experiments and results", re-measured in the MuJoCo cell',
        "",
        (
            f"Regenerate with {HOW}. This run: "
            f"{'--quick (smoke test: small counts, not the report)' if settings.quick else 'full'}"
            f", teacher {names}, seed {settings.seed}, {runtime_s:.0f} s wall on "
            f"{platform.machine()} (Python {platform.python_version()}). Everything is "
            "deterministic for a seed: the same numbers come out on every run on the same "
            "machine."
        ),
        "",
        (
            "The paper's experiments ran on a KUKA LWR4+ with a human teacher; here the robot "
            "is the project's MuJoCo cell (a sphere of 5 mm radius on three slide joints, "
            "mu = 0.25, elliptic cone, 1 ms step) and the teacher is simulated "
            "(`services.sim.teacher`, one draw of the teaching style below per "
            "demonstration). Learning is `pipeline.analyse` with the paper's parameters "
            "(alpha = 20°, sigma = 0.03 rad², 0.2 s windows, 1° grid); reproduction is "
            "`services.executor` (K = 500 N/m stiff, 0 compliant, damping ratio 0.7)."
        ),
        "",
        "## Teacher",
        "",
        markdown_table(*_parts(teacher_table(styles))),
        "",
        (
            f"E1-E4 use this teacher (E4 learns its primitives from the first one; with "
            f"--compare, E1-E3 run with each). Of each draw the cell takes: {DRAW_USED}. The "
            "speed measurement does not depend on it (teacher column '-')."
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
    claims = [dataclasses.asdict(c) for c in ordered_claims(outcomes)]
    (out / "claims.json").write_text(json.dumps(claims, indent=1) + "\n", encoding="utf-8")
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


def show(console: Console, outcomes: Sequence[Outcome], styles: Sequence[TeachingStyle]) -> None:
    console.print(rich_table(teacher_table(styles)))
    for outcome in outcomes:
        for table in outcome.tables:
            console.print(rich_table(table))
    console.print(rich_table(claims_table(outcomes)))
    console.print(goals_line(outcomes))
