"""Readable terminal output of a primitive record (rich): ``cprim learn``, ``primitives``.

``cprim learn`` (local files), ``cprim primitives learn --wait`` and ``cprim primitives
show`` print a record with :func:`print_record`; it sits beside :mod:`.tables`, the
registry's other rich output. Imported only by the commands that print (rich and numpy).
"""

from __future__ import annotations

import numpy as np
from rich.console import Console, Group
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive import WindowStability

_MODEL_NAMES = ("0 axes (stiff)", "1 axis", "2 axes")


def _vector(values: tuple[float, ...] | list[float]) -> str:
    return "[" + ", ".join(f"{v:+.3f}" for v in values) + "]"


def _stability_table(record: PrimitiveRecord, stability: WindowStability) -> Table:
    """The learning at each window length, and whether it holds."""
    verdict = "[green]stable[/]" if stability.stable else "[bold yellow]depends on window_s[/]"
    table = Table(
        title=f"window length: {verdict} (directions {stability.max_angle_deg:.1f} deg apart)",
        title_justify="left",
        box=None,
        padding=(0, 2),
    )
    table.add_column("window_s", justify="right")
    table.add_column("axes", justify="right")
    table.add_column("direction", no_wrap=True)
    table.add_column("off, deg", justify="right")
    table.add_column("windows", justify="right")
    own = np.asarray(record.direction)
    for run in stability.runs:
        if run.direction is None:
            table.add_row(f"{run.window_s:g} s", "-", f"not learned: {run.error}", "", "")
            continue
        angle = np.degrees(np.arccos(np.clip(own @ np.asarray(run.direction), -1.0, 1.0)))
        table.add_row(
            f"{run.window_s:g} s",
            str(run.n_compliant_axes),
            _vector(run.direction),
            f"{angle:.1f}",
            "" if run.n_windows is None else str(run.n_windows),
        )
    return table


def record_panel(record: PrimitiveRecord, title: str = "learned primitive") -> Panel:
    """A panel with direction, axes, margin, the BIC table and the warnings."""
    head = Table.grid(padding=(0, 2))
    head.add_column(style="bold")
    head.add_column()
    head.add_row("frame", record.frame_id)
    head.add_row("direction", _vector(record.direction))
    head.add_row("compliant axes", str(record.n_compliant_axes))
    for index, axis in enumerate(record.compliant_axes):
        head.add_row(f"  axis {index + 1}", _vector(axis))
    parts: list[Table | Text] = [head]
    evidence = record.evidence
    if evidence is not None:
        head.add_row(
            "margin", f"{np.degrees(evidence.margin_rad):.2f} deg (Chebyshev radius of Phi)"
        )
        head.add_row(
            "windows",
            f"{evidence.n_inliers} of {evidence.n_windows} agree, "
            f"{evidence.n_demonstrations} demonstration(s)",
        )
        bic = Table(title="BIC (lowest wins)", title_justify="left", box=None, padding=(0, 2))
        bic.add_column("model")
        bic.add_column("k", justify="right")
        bic.add_column("ln L", justify="right")
        bic.add_column("BIC", justify="right")
        best = int(np.argmin(evidence.bic))
        for i, name in enumerate(_MODEL_NAMES):
            style = "bold green" if i == best else ""
            bic.add_row(
                name,
                str(evidence.bic_parameters[i]),
                f"{evidence.log_likelihood[i]:.2f}",
                f"{evidence.bic[i]:.2f}",
                style=style,
            )
        parts.append(bic)
        if evidence.window_stability is not None:
            parts.append(_stability_table(record, evidence.window_stability))
        parts.extend(
            Text(f"warning [{w.code}]: {w.message}", style="yellow") for w in evidence.warnings
        )
    return Panel(Group(*parts), title=title, expand=False)


def print_record(
    record: PrimitiveRecord, console: Console, title: str = "learned primitive"
) -> None:
    """Print :func:`record_panel` to ``console``."""
    console.print(record_panel(record, title))
