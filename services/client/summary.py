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
from cprim.schemas.primitive_v2 import AnyRecord
from cprim.schemas.rotation import RotationalPart

_MODEL_NAMES = ("0 axes (stiff)", "1 axis", "2 axes")


def _vector(values: tuple[float, ...] | list[float]) -> str:
    return "[" + ", ".join(f"{v:+.3f}" for v in values) + "]"


def _stability_table(record: AnyRecord, stability: WindowStability) -> Table:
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


def rotation_table(rotation: RotationalPart | None) -> Table:
    """A version-2 record's rotational part: direction, axes, reference point, gains."""
    table = Table(title="rotation", title_justify="left", box=None, padding=(0, 2))
    table.add_column(style="bold")
    table.add_column()
    if rotation is None:
        table.add_row("rotational part", "none (the demonstrations carry no rotation)")
        return table
    table.add_row("reference point", _vector(rotation.reference_point_m) + " m, tool frame")
    if rotation.direction is None:
        table.add_row("angular direction", "none (the orientation is held)")
    else:
        table.add_row("angular direction", _vector(rotation.direction))
    table.add_row("rotational compliant axes", str(rotation.n_compliant_axes))
    for index, axis in enumerate(rotation.compliant_axes):
        table.add_row(f"  axis {index + 1}", _vector(axis))
    gains = rotation.execution
    table.add_row(
        "gains",
        f"{gains.stiffness_nm_rad:g} N m/rad (compliant {gains.compliant_stiffness_nm_rad:g}), "
        f"damping {gains.damping_nms_rad:g} N m s/rad",
    )
    table.add_row(
        "turn",
        f"{gains.speed_rad_s:.3f} rad/s over {np.degrees(gains.travel_rad):.1f} deg, "
        f"stop above {gains.torque_limit_nm:g} N m",
    )
    evidence = rotation.evidence
    if evidence is not None:
        table.add_row(
            "rotation windows",
            f"{evidence.n_inliers} of {evidence.n_windows} agree, "
            f"{100.0 * evidence.driven_share:.0f} % of the turn not the contact's",
        )
    return table


def record_panel(record: AnyRecord, title: str = "learned primitive") -> Panel:
    """A panel with direction, axes, margin, the BIC table and the warnings.

    A version-2 record also shows its rotational part (:func:`rotation_table`) and its
    warnings.
    """
    head = Table.grid(padding=(0, 2))
    head.add_column(style="bold")
    head.add_column()
    if not isinstance(record, PrimitiveRecord):
        head.add_row("schema version", record.schema_version)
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
    if not isinstance(record, PrimitiveRecord):
        parts.append(rotation_table(record.rotation))
        if record.rotation is not None and record.rotation.evidence is not None:
            parts.extend(
                Text(f"warning [{w.code}]: {w.message}", style="yellow")
                for w in record.rotation.evidence.warnings
            )
    return Panel(Group(*parts), title=title, expand=False)


def print_record(record: AnyRecord, console: Console, title: str = "learned primitive") -> None:
    """Print :func:`record_panel` to ``console``."""
    console.print(record_panel(record, title))
