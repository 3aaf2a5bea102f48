"""``cprim serve`` (the REST API) and ``cprim token create|list|revoke`` (heavy imports inside).

``cprim serve --data-dir DIR [--host 127.0.0.1] [--port 8000] [--database-url URL]
[--no-worker]`` runs the API with uvicorn, one process, and an embedded learning worker
unless ``--no-worker``. ``cprim token create --scope primitives:read`` prints a new token
on stdout, once (its record goes to stderr); only its hash is stored.
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import logging
import os
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.cli_errors import CliError, one_line_errors

if TYPE_CHECKING:
    from cprim.services.registry.connect import Registry

token_app = typer.Typer(help="Make, list and revoke API tokens.", no_args_is_help=True)

DataDirOption = Annotated[
    Path | None, typer.Option(help="Data directory (its SQLite database is the default).")
]
DatabaseUrlOption = Annotated[
    str | None, typer.Option(help="Database URL (default: SQLite in the data directory).")
]


def _serve(overrides: dict[str, object]) -> None:
    from cprim.services.api.settings import load_settings, uvicorn_options  # noqa: PLC0415

    with one_line_errors():
        if overrides.get("data_dir") is None and not os.environ.get("CPRIM_DATA_DIR"):
            raise CliError(
                "cprim serve needs a data directory (uploaded logs, the SQLite database): "
                "give --data-dir DIR or set CPRIM_DATA_DIR"
            )
        settings = load_settings(**overrides)
        logging.basicConfig(
            level=settings.log_level.upper(),
            stream=sys.stderr,
            format="%(asctime)s %(levelname)s %(name)s %(message)s",
        )
        # The application (fastapi, alembic: seconds) once the settings are known to be good.
        import uvicorn  # noqa: PLC0415

        from cprim.services.api.app import create_app  # noqa: PLC0415

        app = create_app(settings)
    # Once shut down gracefully, uvicorn re-raises the signal that stopped it: SIGTERM is
    # then a clean exit (status 0), not a death by signal.
    signal.signal(signal.SIGTERM, _exit_cleanly)
    uvicorn.run(app, **uvicorn_options(settings))


def _exit_cleanly(_signum: int, _frame: object) -> None:
    raise SystemExit(0)


def _registry(data_dir: Path | None, database_url: str | None) -> "Registry":
    from cprim.services.registry.connect import open_registry  # noqa: PLC0415

    if data_dir is None and os.environ.get("CPRIM_DATA_DIR"):
        data_dir = Path(os.environ["CPRIM_DATA_DIR"])
    database_url = database_url or os.environ.get("CPRIM_DATABASE_URL")
    if data_dir is None and database_url is None:
        raise CliError("give --data-dir or --database-url (or CPRIM_DATA_DIR / CPRIM_DATABASE_URL)")
    return open_registry(data_dir or Path.cwd(), database_url)


@token_app.command("create")
def token_create(
    scope: Annotated[
        list[str],
        typer.Option(
            help="A scope (repeatable): primitives:read, "
            "primitives:write, logs:read, logs:write, admin."
        ),
    ],
    label: Annotated[str, typer.Option(help="Who or what the token is for.")] = "",
    robot: Annotated[
        str | None, typer.Option(help="Bind it to this robot (reports for it only).")
    ] = None,
    data_dir: DataDirOption = None,
    database_url: DatabaseUrlOption = None,
) -> None:
    """Make a token and print it (shown once; only its hash is kept)."""
    from cprim.schemas.robot import robot_name_problem  # noqa: PLC0415
    from cprim.services.registry.tokens import create_token  # noqa: PLC0415

    with one_line_errors():
        problem = robot_name_problem(robot) if robot is not None else None
        if problem is not None:
            raise CliError(f"--robot: {problem}")
        registry = _registry(data_dir, database_url)
        try:
            token, info = create_token(registry.database, scope, label, robot)
        finally:
            registry.close()
    print(
        f"token {info.id} ({', '.join(info.scopes)}): store it now, it is not shown again",
        file=sys.stderr,
    )
    print(token)


@token_app.command("list")
def token_list(
    data_dir: DataDirOption = None,
    database_url: DatabaseUrlOption = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print GET /tokens's JSON body instead of a table.")
    ] = False,
) -> None:
    """List tokens: ids, scopes, robots, states (never the tokens)."""
    from cprim.schemas.api import TokenList, TokenView  # noqa: PLC0415
    from cprim.services.client.cli_common import console, print_json  # noqa: PLC0415
    from cprim.services.client.tables import tokens_table  # noqa: PLC0415
    from cprim.services.registry.tokens import list_tokens  # noqa: PLC0415

    with one_line_errors():
        registry = _registry(data_dir, database_url)
        try:
            tokens = list_tokens(registry.database)
        finally:
            registry.close()
    body = TokenList(
        tokens=[
            TokenView(
                id=info.id,
                scopes=list(info.scopes),
                label=info.label,
                created_at=info.created_at,
                revoked_at=info.revoked_at,
                robot=info.robot,
            )
            for info in tokens
        ]
    )
    if as_json:
        print_json(body)
    elif body.tokens:
        console().print(tokens_table(body))
    else:  # nothing on stdout, as before the table
        print("no tokens", file=sys.stderr)


@token_app.command("revoke")
def token_revoke(
    token_id: Annotated[str, typer.Argument(help="The token's id (from `cprim token list`).")],
    data_dir: DataDirOption = None,
    database_url: DatabaseUrlOption = None,
) -> None:
    """Revoke a token."""
    from cprim.services.registry.tokens import revoke_token  # noqa: PLC0415

    with one_line_errors():
        registry = _registry(data_dir, database_url)
        try:
            revoke_token(registry.database, token_id)
        finally:
            registry.close()
    print(f"token {token_id} revoked", file=sys.stderr)


def register(app: typer.Typer) -> None:
    """Add ``cprim serve`` and ``cprim token`` to ``app``."""

    @app.command()
    def serve(
        *,
        data_dir: DataDirOption = None,
        host: Annotated[str | None, typer.Option(help="Address (default 127.0.0.1).")] = None,
        port: Annotated[int | None, typer.Option(help="Port (default 8000).")] = None,
        database_url: DatabaseUrlOption = None,
        worker: Annotated[
            bool | None, typer.Option("--worker/--no-worker", help="Embedded learning worker.")
        ] = None,
        max_upload_bytes: Annotated[
            int | None, typer.Option(help="Largest POST /logs body (default 256 MiB).")
        ] = None,
        access_log: Annotated[
            bool | None, typer.Option("--access-log/--no-access-log", help="uvicorn access log.")
        ] = None,
        log_level: Annotated[str | None, typer.Option(help="critical ... debug.")] = None,
    ) -> None:
        """Serve the REST API, with an embedded learning worker.

        Primitives, logs, jobs and executions; --no-worker leaves learning to `cprim worker`.
        """
        _serve(
            {
                "data_dir": data_dir,
                "host": host,
                "port": port,
                "database_url": database_url,
                "worker": worker,
                "max_upload_bytes": max_upload_bytes,
                "access_log": access_log,
                "log_level": log_level,
            }
        )

    app.add_typer(token_app, name="token")
