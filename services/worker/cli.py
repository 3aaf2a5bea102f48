"""``cprim worker``: run learning jobs from the registry until stopped (heavy imports inside).

Settings: flags over ``CPRIM_*`` variables (``CPRIM_DATA_DIR``, ``CPRIM_DATABASE_URL``,
``CPRIM_LEASE_S``, ``CPRIM_POLL_S``, ``CPRIM_MAX_CHUNK_BYTES``,
``CPRIM_MAX_DECOMPRESSED_BYTES``, ``CPRIM_LEARN_MEMORY_BYTES``: each job learns in a child
process with that address-space limit). Start as many as there are cores to spare; on
PostgreSQL they may run on several hosts (the logs' files must be readable at the paths the
catalog names).
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import logging
import signal
import sys
import threading
from pathlib import Path
from typing import Annotated, Any

import typer

from cprim.services.cli_errors import CliError, one_line_errors, validation_problems


def _run_worker(overrides: dict[str, Any], once: bool) -> None:
    from pydantic import ValidationError  # noqa: PLC0415 - keep `cprim --help` fast

    from cprim.services.registry.connect import open_registry  # noqa: PLC0415
    from cprim.services.worker.run import Worker, WorkerOptions  # noqa: PLC0415
    from cprim.services.worker.settings import WorkerSettings  # noqa: PLC0415

    logging.basicConfig(
        level=logging.INFO, stream=sys.stderr, format="%(asctime)s %(levelname)s %(message)s"
    )
    stop = threading.Event()
    with one_line_errors():
        try:
            settings = WorkerSettings(**{k: v for k, v in overrides.items() if v is not None})
        except ValidationError as exc:
            problems = [f"{where}: {message}" for where, message in validation_problems(exc)]
            raise CliError("; ".join(problems)) from None
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_args: stop.set())
        if settings.data_dir is None and settings.database_url is None:
            raise CliError("give --data-dir or --database-url")
        registry = open_registry(
            settings.data_dir or Path.cwd(), settings.database_url, wait_s=3600.0, stop=stop
        )
    options = WorkerOptions(
        lease_s=settings.lease_s,
        poll_s=settings.poll_s,
        max_attempts=settings.max_attempts,
        figures=settings.figures,
        decode=settings.decode_limits(),
        memory_bytes=settings.learn_memory_bytes,
    )
    worker = Worker(registry.database, registry.catalog, options)
    logging.getLogger("cprim.worker").info("worker %s: started", worker.id)
    try:
        if once:
            while not stop.is_set() and worker.run_once() is not None:
                pass
        else:
            worker.run(stop)
    finally:
        worker.close()
        registry.close()


def register(app: typer.Typer) -> None:
    """Add ``cprim worker`` to ``app``."""

    @app.command()
    def worker(
        *,
        data_dir: Annotated[
            Path | None, typer.Option(help="Data directory (logs; the SQLite database).")
        ] = None,
        database_url: Annotated[
            str | None, typer.Option(help="Database URL (default SQLite in the data dir).")
        ] = None,
        lease_s: Annotated[
            float | None, typer.Option(help="Claim lease in seconds (renewed while running).")
        ] = None,
        poll_s: Annotated[float | None, typer.Option(help="Idle poll interval, seconds.")] = None,
        once: Annotated[bool, typer.Option(help="Run the queued jobs, then exit.")] = False,
        figures: Annotated[
            bool | None, typer.Option(help="Draw the learning figures of each version.")
        ] = None,
    ) -> None:
        """Claim learning jobs, learn, and write primitive versions."""
        overrides = {
            "data_dir": data_dir,
            "database_url": database_url,
            "lease_s": lease_s,
            "poll_s": poll_s,
            "figures": figures,
        }
        _run_worker(overrides, once)
