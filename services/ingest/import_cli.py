"""``cprim import PATH``: the command (flags, progress, the table, ``--json``, exit status).

Standard output carries the id of every log created, one a line, as each is done (with
``--json`` instead: one JSON array of rows, :meth:`ImportRow.as_json`). Standard error
carries the warnings and, for a folder, a progress bar (on a terminal) and a table of every
input: imported, duplicate (the existing log's id) or refused (why).

Exit status: 0 when nothing was refused (duplicates are not refusals); 1 when a folder's
import refused some inputs (the others are imported); 2 on bad input (a bad flag or path,
a single input that is refused: one line, ``cprim: error: ...``) and when the import had
to stop (the catalog or the disk failed: what was done before stands, and its ids are
printed); 130 after Ctrl-C (likewise).
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.cli_errors import CliError, one_line_errors

if TYPE_CHECKING:
    from rich.progress import Progress

    from cprim.services.ingest.importer import ImportRow

DataDirOption = Annotated[
    Path, typer.Option(help="Directory of the logs and the catalog.", metavar="DIR")
]


def _table(rows: "list[ImportRow]", root: Path) -> None:
    """The table of every input, then why each was refused and what each warned (stderr)."""
    from rich.console import Console  # noqa: PLC0415 - keep `cprim --help` fast
    from rich.markup import escape  # noqa: PLC0415
    from rich.table import Table  # noqa: PLC0415

    table = Table()
    table.add_column("log", overflow="fold")
    table.add_column("status", no_wrap=True)
    table.add_column("log id", no_wrap=True)
    table.add_column("messages", justify="right", no_wrap=True)
    style = {"imported": "green", "duplicate": "yellow", "refused": "red"}
    notes: list[str] = []
    for row in rows:
        try:
            shown = str(row.source.relative_to(root))
        except ValueError:
            shown = str(row.source)
        table.add_row(
            escape(shown),
            f"[{style[row.status]}]{row.status}[/]",
            row.log_id or "-",
            str(row.messages) if row.status != "refused" else "-",
        )
        said = [row.reason] if row.status != "imported" else list(row.warnings)
        # Each message starts with the input's path, which the line starts with already.
        notes += [f"{shown}: {n.removeprefix(f'{row.source}: ')}" for n in said]
    probe = Console(stderr=True)
    console = Console(stderr=True, width=None if probe.is_terminal else 200)  # logs: no folds
    console.print(table)
    for note in notes:
        console.print(escape(note), highlight=False)
    counts = {status: sum(r.status == status for r in rows) for status in style}
    console.print(
        f"{counts['imported']} imported, {counts['duplicate']} duplicate, "
        f"{counts['refused']} refused of {len(rows)}",
        highlight=False,
    )


def _emit(row: "ImportRow", *, as_json: bool, folder: bool) -> None:
    """What is printed as soon as one input is done."""
    if as_json:
        return
    if row.status == "imported":
        print(row.log_id, flush=True)
    if not folder:
        for warning in row.warnings:
            print(f"warning: {warning}", file=sys.stderr)
        if row.status == "duplicate":
            print(f"{row.source}: not stored again: {row.reason}", file=sys.stderr)


def _parse_tf(text: str | None, pose_topic: str | None) -> tuple[str, str] | None:
    if text is None:
        return None
    if pose_topic is not None:
        raise CliError("--pose-from-tf and --pose-topic: give one of them, not both")
    from cprim.pipeline.logs.tf import parse_frame_pair  # noqa: PLC0415 - scipy on demand

    try:
        return parse_frame_pair(text)
    except ValueError as exc:
        raise CliError(f"--pose-from-tf: {exc}") from None


def run_import(
    path: Path,
    data_dir: Path,
    *,
    robot: str,
    tool: Path | None,
    wrench_topic: str | None,
    pose_topic: str | None,
    pose_from_tf: str | None,
    as_json: bool,
) -> None:
    """The command's body (module docstring)."""
    from cprim.pipeline.errors import PipelineError  # noqa: PLC0415
    from cprim.schemas.robot import robot_name_problem  # noqa: PLC0415
    from cprim.services.errors import ServiceError  # noqa: PLC0415
    from cprim.services.ingest.import_inputs import check_data_dir, find_inputs  # noqa: PLC0415
    from cprim.services.ingest.importer import ReadOptions, iter_import  # noqa: PLC0415
    from cprim.services.limits import decode_limits_from_env  # noqa: PLC0415

    with one_line_errors():
        problem = robot_name_problem(robot)
        if problem is not None:
            raise CliError(f"--robot: {problem}")
        frames = _parse_tf(pose_from_tf, pose_topic)
        if tool is not None:
            from cprim.pipeline.tool_file import load_tool  # noqa: PLC0415

            load_tool(tool)  # a bad tool file is bad input: one line before anything is read
        options = ReadOptions(wrench_topic, pose_topic, frames, decode_limits_from_env())
        target = check_data_dir(data_dir)
        inputs = find_inputs(path, target)
    rows: list[ImportRow] = []
    stopped: str | None = None
    interrupted = False
    progress = _progress(len(inputs.paths), enabled=inputs.folder and not as_json)
    try:
        with progress as bar:
            task = bar.add_task("importing", total=len(inputs.paths))
            for row in iter_import(
                inputs.paths, target, robot=robot, tool_file=tool, options=options
            ):
                rows.append(row)
                _emit(row, as_json=as_json, folder=inputs.folder)
                bar.update(task, advance=1, description=row.source.name)
    except (PipelineError, ServiceError, OSError) as exc:
        stopped = " ".join(str(exc).split())
    except KeyboardInterrupt:
        interrupted = True
    if as_json:
        print(json.dumps([row.as_json() for row in rows], indent=2))
    elif inputs.folder and rows:
        _table(rows, path)
    if stopped is not None or interrupted:
        done = sum(row.status == "imported" for row in rows)
        why = "interrupted" if interrupted else stopped
        at = inputs.paths[min(len(rows), len(inputs.paths) - 1)]
        kept = f"; the {done} imported before stand, ids above" if done else ""
        print(
            f"cprim: error: {why} (stopped at {at}, input {len(rows) + 1} of "
            f"{len(inputs.paths)}{kept})",
            file=sys.stderr,
        )
        raise typer.Exit(130 if interrupted else 2)
    refused = [row for row in rows if row.status == "refused"]
    if refused and not inputs.folder:
        print(f"cprim: error: {refused[0].reason}", file=sys.stderr)
        raise typer.Exit(2)
    if refused:
        raise typer.Exit(1)


def _progress(total: int, *, enabled: bool) -> "Progress":
    """A rich progress bar on standard error (only on a terminal, and for folders)."""
    from rich.console import Console  # noqa: PLC0415
    from rich.progress import (  # noqa: PLC0415
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    console = Console(stderr=True)
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not (enabled and console.is_terminal and total > 0),
    )


def register(app: typer.Typer) -> None:
    """Add ``cprim import`` to ``app``."""

    @app.command("import")
    def import_command(
        path: Annotated[
            Path,
            typer.Argument(
                help="A log (MCAP, ROS 1 .bag, CSV, .dat), a rosbag2 folder, or a folder of "
                "them (walked recursively).",
            ),
        ],
        *,
        data_dir: DataDirOption,
        tool: Annotated[
            Path | None,
            typer.Option(help="Tool file (JSON or TOML) for compensation.", metavar="FILE"),
        ] = None,
        robot: Annotated[
            str,
            typer.Option(
                help="Robot the logs belong to (a ROS namespace: robot_7).", metavar="NAME"
            ),
        ] = "imported",
        wrench_topic: Annotated[
            str | None,
            typer.Option(help="The WrenchStamped topic, where a log has several.", metavar="TOPIC"),
        ] = None,
        pose_topic: Annotated[
            str | None,
            typer.Option(help="The PoseStamped topic, where a log has several.", metavar="TOPIC"),
        ] = None,
        pose_from_tf: Annotated[
            str | None,
            typer.Option(
                help="Take the pose of TOOL in BASE from TF (/tf, /tf_static) instead.",
                metavar="BASE:TOOL",
            ),
        ] = None,
        as_json: Annotated[
            bool, typer.Option("--json", help="Print the rows as one JSON array instead.")
        ] = False,
    ) -> None:
        """Import logs recorded elsewhere; print the new log ids.

        Exit status 1 if some were refused (the others are imported).
        """
        run_import(
            path,
            data_dir,
            robot=robot,
            tool=tool,
            wrench_topic=wrench_topic,
            pose_topic=pose_topic,
            pose_from_tf=pose_from_tf,
            as_json=as_json,
        )


__all__ = ["register", "run_import"]
