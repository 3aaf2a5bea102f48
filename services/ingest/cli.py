"""``cprim ingest``: record robots' Zenoh topics into MCAP files (heavy imports inside)."""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import logging
import signal
import sys
import threading
from pathlib import Path
from typing import Annotated

import typer

from cprim.services.cli_errors import one_line_errors
from cprim.services.robotbus.cli_options import (
    ZenohPassword,
    ZenohPasswordFile,
    ZenohTlsCert,
    ZenohTlsKey,
    ZenohTlsRootCa,
    ZenohUser,
    credential_flags,
)


def _run_ingest(
    *,
    data_dir: Path | None,
    listen: list[str] | None,
    connect: list[str] | None,
    key: list[str] | None,
    config: Path | None,
    database_url: str | None,
    mode: str | None,
    rotate_on_teach_stop: bool | None,
    record_executing: bool | None,
    credentials: dict[str, object],
) -> None:
    from cprim.services.ingest.service import Ingest  # noqa: PLC0415 - keep `cprim --help` fast
    from cprim.services.ingest.settings import load_settings  # noqa: PLC0415
    from cprim.services.ingest.status import StatusReporter  # noqa: PLC0415

    logging.basicConfig(
        level=logging.INFO, stream=sys.stderr, format="%(asctime)s %(levelname)s %(message)s"
    )
    stop = threading.Event()
    with one_line_errors():
        settings = load_settings(
            config,
            data_dir=data_dir,
            listen=listen if listen else ([] if connect else None),
            connect=connect or None,
            keys=key or None,
            database_url=database_url,
            mode=mode,
            rotate_on_teach_stop=rotate_on_teach_stop,
            record_executing=record_executing,
            **{f"zenoh_{name}": value for name, value in credentials.items()},
        )
        ingest = Ingest(settings)
        ingest.start()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_args: stop.set())
    status = StatusReporter(ingest.stats, settings.status_interval_s)
    status.start()
    try:
        while not stop.wait(0.2):
            pass
    finally:
        status.stop()
        ingest.stop()
    stats = ingest.stats()
    problems = ", ".join(f"{kind} {count}" for kind, count in sorted(stats.problems.items()))
    skipped = ", ".join(f"{robot} {n}" for robot, n in sorted(stats.executing_skipped.items()))
    logging.getLogger("cprim.ingest").info(
        "ingest: stopped; %d messages recorded%s%s",
        stats.total,
        f"; {problems}" if problems else "",
        f"; not recorded while executing: {skipped}" if skipped else "",
    )


def register(app: typer.Typer) -> None:
    """Add the ingest commands to ``app``."""

    @app.command()
    def ingest(
        *,
        data_dir: Annotated[
            Path | None, typer.Option(help="Directory of the MCAP files and the catalog.")
        ] = None,
        listen: Annotated[
            list[str] | None,
            typer.Option(help="Zenoh endpoint to listen on (default tcp/127.0.0.1:7447)."),
        ] = None,
        connect: Annotated[
            list[str] | None, typer.Option(help="Zenoh endpoint to connect to (a router).")
        ] = None,
        key: Annotated[
            list[str] | None, typer.Option(help="Key expression to record (repeatable).")
        ] = None,
        config: Annotated[Path | None, typer.Option(help="Settings file (.toml or .json).")] = None,
        database_url: Annotated[
            str | None, typer.Option(help="Catalog database URL (default SQLite in data dir).")
        ] = None,
        mode: Annotated[str | None, typer.Option(help="Zenoh mode: peer or client.")] = None,
        rotate_on_teach_stop: Annotated[
            bool | None,
            typer.Option(
                "--rotate-on-teach-stop/--no-rotate-on-teach-stop",
                help="Close the file after each teach 'stop' (each demonstration learnable).",
            ),
        ] = None,
        record_executing: Annotated[
            bool | None,
            typer.Option(
                "--record-executing/--no-record-executing",
                help="Also record robots while they execute (follow impedance commands).",
            ),
        ] = None,
        zenoh_user: ZenohUser = None,
        zenoh_password: ZenohPassword = None,
        zenoh_password_file: ZenohPasswordFile = None,
        zenoh_tls_root_ca: ZenohTlsRootCa = None,
        zenoh_tls_cert: ZenohTlsCert = None,
        zenoh_tls_key: ZenohTlsKey = None,
    ) -> None:
        """Record robots' wrench, pose and teach events into MCAP.

        Force/torque, tool pose and teach events from Zenoh, one file per robot, catalogued.
        """
        _run_ingest(
            data_dir=data_dir,
            listen=listen,
            connect=connect,
            key=key,
            config=config,
            database_url=database_url,
            mode=mode,
            rotate_on_teach_stop=rotate_on_teach_stop,
            record_executing=record_executing,
            credentials=credential_flags(
                zenoh_user,
                zenoh_password,
                zenoh_password_file,
                zenoh_tls_root_ca,
                zenoh_tls_cert,
                zenoh_tls_key,
            ),
        )

    from cprim.services.ingest.import_cli import register as register_import  # noqa: PLC0415

    register_import(app)
