"""``cprim logs``, ``cprim segments``, ``cprim jobs`` (and ``cprim primitives``): the registry.

Every command talks to the REST API through :class:`services.client.Client`: ``--url`` and
``--token``, or ``CPRIM_API_URL`` and ``CPRIM_TOKEN``. It prints a table, or with
``--json`` the API's body unchanged (one line per body); a failure is one line
``cprim: error: ...`` with exit status 2, an API error naming its status, code and field.

::

    cprim logs list [--robot R] [--status closed]     cprim logs show LOG
    cprim logs upload FILE... [--robot R]             cprim segments LOG
    cprim primitives learn NAME --robot R [--since 2h] [--wait]
    cprim primitives list | show REF | versions NAME | alias NAME ALIAS [VERSION]
    cprim jobs list [--name N] [--state S]            cprim jobs show JOB [--wait]
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

from pathlib import Path
from typing import Annotated

import typer

from cprim.services.client.cli_common import (
    JsonOption,
    TokenOption,
    UrlOption,
    connect,
    console,
    failures,
    note,
    print_json,
)
from cprim.services.client.cli_primitives import primitives_app

logs_app = typer.Typer(help="Catalogued logs: list, show, upload.", no_args_is_help=True)
jobs_app = typer.Typer(help="Learning jobs: list, show, wait for one.", no_args_is_help=True)

LogArgument = Annotated[str, typer.Argument(help="The log's id (from `cprim logs list`).")]


@logs_app.command("list")
def logs_list(
    robot: Annotated[str | None, typer.Option(help="Only this robot's logs.")] = None,
    status: Annotated[
        str | None, typer.Option(help="Only logs in this state: recording, closed, recovered.")
    ] = None,
    limit: Annotated[int | None, typer.Option(help="At most this many (1000).")] = None,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """List the catalogued logs, oldest first."""
    from cprim.services.client.tables import logs_table

    with failures(), connect(url, token) as client:
        body = client.logs.list(robot=robot, status=status, limit=limit)
    if as_json:
        print_json(body)
    else:
        console().print(logs_table(body))


@logs_app.command("show")
def logs_show(
    log_id: LogArgument,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Show a log: robot, state, time range, topics and message counts."""
    from cprim.services.client.tables import log_table

    with failures(), connect(url, token) as client:
        log = client.logs.get(log_id)
    if as_json:
        print_json(log)
    else:
        console().print(log_table(log))


@logs_app.command("upload")
def logs_upload(
    files: Annotated[list[Path], typer.Argument(help="MCAP files recorded on a robot.")],
    robot: Annotated[
        str | None, typer.Option(help="Their robot (default: each file's metadata).")
    ] = None,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Upload MCAP logs to the registry (logs:write); print their ids."""
    from cprim.services.client.tables import logs_table

    with failures(), connect(url, token) as client:
        from cprim.schemas.api import LogList

        uploaded = LogList(logs=[])
        for path in files:
            log = client.logs.upload(path, robot=robot)
            uploaded.logs.append(log)
            if as_json:
                print_json(log)
            else:
                note(f"uploaded {path} as log {log.id}")
    if not as_json:
        console().print(logs_table(uploaded))


def segments(
    log_id: LogArgument,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """List a log's demonstrations (by teach events, else motion).

    Cut by the log's teach events if it has any, else where the tool moves and touches.
    """
    from cprim.services.client.tables import segments_table

    with failures(), connect(url, token) as client:
        body = client.logs.segments(log_id)
    if as_json:
        print_json(body)
    else:
        console().print(segments_table(body))


@jobs_app.command("list")
def jobs_list(
    name: Annotated[str | None, typer.Option(help="Only this primitive's jobs.")] = None,
    state: Annotated[
        str | None, typer.Option(help="Only jobs in this state: queued, running, done, failed.")
    ] = None,
    limit: Annotated[int | None, typer.Option(help="At most this many (100).")] = None,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """List learning jobs, newest first (scope primitives:write)."""
    from cprim.services.client.tables import jobs_table

    with failures(), connect(url, token) as client:
        body = client.jobs.list(name=name, state=state, limit=limit)
    if as_json:
        print_json(body)
    else:
        console().print(jobs_table(body))


@jobs_app.command("show")
def jobs_show(
    job_id: Annotated[str, typer.Argument(help="The job's id.")],
    wait: Annotated[bool, typer.Option("--wait", help="Wait until it is done or failed.")] = False,
    wait_s: Annotated[float, typer.Option(min=0.0, help="Wait at most this long, s.")] = 300.0,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Show a learning job: state, the version it made or why it failed."""
    from cprim.services.client.tables import jobs_table

    with failures(), connect(url, token) as client:
        if wait:
            job = client.jobs.wait(
                job_id, timeout_s=wait_s, on_change=lambda j: note(f"job {j.id}: {j.state}")
            )
        else:
            job = client.jobs.get(job_id)
    if as_json:
        print_json(job)
    else:
        console().print(jobs_table(job))


def register(app: typer.Typer) -> None:
    """Add ``cprim logs``, ``segments``, ``primitives`` and ``jobs`` to ``app``."""
    app.add_typer(logs_app, name="logs")
    app.command("segments")(segments)
    app.add_typer(primitives_app, name="primitives")
    app.add_typer(jobs_app, name="jobs")


__all__ = ["register"]
