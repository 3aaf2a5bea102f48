"""Read and write a demonstration as CSV: one row per sample, one time for both streams.

Columns (order free, names exact, extra columns ignored):

- ``t``: time in seconds (converted to integer nanoseconds, rounded to nearest);
- ``px, py, pz``: tool position in metres;
- ``fx, fy, fz``: force in newtons, base frame;
- optional ``qx, qy, qz, qw``: orientation quaternion (all four or none);
- optional ``tx, ty, tz``: torque in newton-metres (all three or none).
"""

from __future__ import annotations

import csv
from decimal import ROUND_HALF_EVEN, Decimal, InvalidOperation
from pathlib import Path
from typing import Any

import numpy as np

from cprim.pipeline.errors import CsvFormatError, InvalidDemonstrationError, LogReadError
from cprim.pipeline.logs._common import LoadedDemonstration, build_demonstration
from cprim.schemas.arrays import FloatArray
from cprim.schemas.demonstration import Demonstration

REQUIRED_COLUMNS = ("t", "px", "py", "pz", "fx", "fy", "fz")
ORIENTATION_COLUMNS = ("qx", "qy", "qz", "qw")
TORQUE_COLUMNS = ("tx", "ty", "tz")

_NS_PER_S = 1_000_000_000


def _column_index(path: Path, header: list[str]) -> dict[str, int]:
    """Map each known column name to its position; check required and optional groups."""
    names = [name.strip() for name in header]
    duplicated = sorted({name for name in names if names.count(name) > 1})
    if duplicated:
        raise CsvFormatError(f"{path}: duplicate columns {', '.join(duplicated)}")
    index = {name: position for position, name in enumerate(names)}
    missing = [name for name in REQUIRED_COLUMNS if name not in index]
    if missing:
        raise CsvFormatError(
            f"{path}: missing columns {', '.join(missing)} "
            f"(needs {','.join(REQUIRED_COLUMNS)}; header is {','.join(names)})"
        )
    for group in (ORIENTATION_COLUMNS, TORQUE_COLUMNS):
        present = [name for name in group if name in index]
        if present and len(present) < len(group):
            absent = [name for name in group if name not in index]
            raise CsvFormatError(
                f"{path}: columns {', '.join(group)} go together; "
                f"has {', '.join(present)} but misses {', '.join(absent)}"
            )
    return index


def _numbers(
    path: Path, rows: list[list[str]], lines: list[int], column: int, name: str
) -> FloatArray:
    """Parse one column into float64 (NaN and inf accepted: the schema rejects them)."""
    cells = [row[column] for row in rows]
    try:
        return np.asarray(cells, dtype=np.float64)
    except ValueError:
        pass  # a cell is not a number: the loop below finds it and names its line
    parsed: list[float] = []
    for line, cell in zip(lines, cells, strict=True):
        try:
            parsed.append(float(cell))
        except ValueError:
            raise CsvFormatError(
                f"{path}: line {line}, column {name}: {cell!r} is not a number"
            ) from None
    return np.asarray(parsed, dtype=np.float64)


def _seconds_to_ns(cells: list[str], t_s: FloatArray) -> Any:
    """Return exact integer nanoseconds of the ``t`` cells (decimal, half-even rounding).

    Non-finite times are passed on as float nanoseconds so that the schema names the sample.
    """
    if not np.isfinite(t_s).all():
        return t_s * _NS_PER_S
    try:
        t_ns = [
            int((Decimal(cell.strip()) * _NS_PER_S).to_integral_value(ROUND_HALF_EVEN))
            for cell in cells
        ]
    except (InvalidOperation, ValueError):
        return np.round(t_s * _NS_PER_S).astype(np.int64)
    return np.asarray(t_ns, dtype=np.int64)


def _read_rows(path: Path) -> tuple[list[str], list[list[str]], list[int]]:
    """Return the header, the non-blank data rows and their 1-based line numbers."""
    try:
        with path.open(newline="", encoding="utf-8-sig") as stream:
            reader = csv.reader(stream)
            header = next(reader, None)
            if header is None:
                raise CsvFormatError(
                    f"{path}: empty file (needs a header {','.join(REQUIRED_COLUMNS)})"
                )
            rows: list[list[str]] = []
            lines: list[int] = []
            for row in reader:
                if row and any(cell.strip() for cell in row):
                    rows.append(row)
                    lines.append(reader.line_num)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise CsvFormatError(f"{path}: not a readable CSV file ({exc})") from exc
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    return header, rows, lines


def read_demonstration_csv(path: str | Path) -> LoadedDemonstration:
    """Read the demonstration held in one CSV file (see the module docstring for columns).

    Returns
    -------
    LoadedDemonstration
        ``pose_t_ns`` and ``wrench_t_ns`` are both the ``t`` column (ns); frame ``"base"``.

    Raises
    ------
    CsvFormatError
        If columns are missing, a row is short, or a cell is not a number (names the line
        and column).
    InvalidDemonstrationError
        If the rows do not make a valid demonstration (fewer than 2, not finite, time not
        increasing); the message names the file, field, sample and line.
    """
    source = Path(path)
    header, rows, lines = _read_rows(source)
    index = _column_index(source, header)
    used = [
        index[name]
        for name in (*REQUIRED_COLUMNS, *ORIENTATION_COLUMNS, *TORQUE_COLUMNS)
        if name in index
    ]
    width = max(used) + 1
    for row, line in zip(rows, lines, strict=True):
        if len(row) < width:
            raise CsvFormatError(
                f"{source}: line {line} has {len(row)} fields, the header has {len(header)}"
            )

    def group(names: tuple[str, ...]) -> FloatArray | None:
        if names[0] not in index:
            return None
        columns = [_numbers(source, rows, lines, index[name], name) for name in names]
        return np.stack(columns, axis=1) if rows else np.empty((0, len(names)))

    t_s = _numbers(source, rows, lines, index["t"], "t")
    t_ns = _seconds_to_ns([row[index["t"]] for row in rows], t_s)
    fields: dict[str, Any] = {
        "pose_t_ns": t_ns,
        "position_m": group(("px", "py", "pz")),
        "orientation_xyzw": group(ORIENTATION_COLUMNS),
        "wrench_t_ns": t_ns,
        "force_n": group(("fx", "fy", "fz")),
        "torque_nm": group(TORQUE_COLUMNS),
    }
    demo = build_demonstration(str(source), fields, line_numbers=lines)
    return LoadedDemonstration(demonstration=demo)


def _format_seconds(t_ns: int) -> str:
    sign = "-" if t_ns < 0 else ""
    whole, frac = divmod(abs(t_ns), _NS_PER_S)
    return f"{sign}{whole}.{frac:09d}"


def write_demonstration_csv(path: str | Path, demo: Demonstration) -> Path:
    """Write ``demo`` to ``path`` as CSV; return the path.

    Times are written exactly (seconds with 9 decimals), values with the shortest text that
    reads back to the same float64. The frame id is not stored (it reads back as ``"base"``).

    Raises
    ------
    InvalidDemonstrationError
        If the pose and wrench timestamps differ: the CSV has one time per row.
    """
    out = Path(path)
    if not np.array_equal(demo.pose_t_ns, demo.wrench_t_ns):
        raise InvalidDemonstrationError(
            f"{out}: CSV holds one time per row but the pose and wrench timestamps differ; "
            "resample the streams onto one time base first"
        )
    names = ["t", "px", "py", "pz", "fx", "fy", "fz"]
    blocks = [demo.position_m, demo.force_n]
    if demo.orientation_xyzw is not None:
        names += ORIENTATION_COLUMNS
        blocks.append(demo.orientation_xyzw)
    if demo.torque_nm is not None:
        names += TORQUE_COLUMNS
        blocks.append(demo.torque_nm)
    values = np.concatenate(blocks, axis=1).tolist()
    lines = [",".join(names)]
    for t_ns, row in zip(demo.pose_t_ns.tolist(), values, strict=True):
        lines.append(",".join([_format_seconds(t_ns), *map(repr, row)]))
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out
