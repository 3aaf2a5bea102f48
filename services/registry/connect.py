"""Open the registry of a data directory: the database (migrated to head) and the catalog.

Every process that uses the registry (``cprim serve``, ``cprim worker``, ``cprim token``)
starts here, so they all agree on where the database is: ``database_url`` if given (flag or
``CPRIM_DATABASE_URL``), else the SQLite file ``<data_dir>/catalog.sqlite`` that the catalog
and the ingest use too.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from cprim.services.errors import ConfigError
from cprim.services.registry.catalog import Catalog
from cprim.services.registry.database import Database, default_url
from cprim.services.registry.errors import DatabaseUnavailableError
from cprim.services.registry.migrate import upgrade

logger = logging.getLogger("cprim.registry")


@dataclass
class Registry:
    """The database and the catalog of one data directory (both on the same database)."""

    data_dir: Path
    database: Database
    catalog: Catalog

    def close(self) -> None:
        """Release both connection pools."""
        self.catalog.close()
        self.database.close()


def resolve_url(data_dir: Path | None, database_url: str | None) -> str:
    """``database_url``, or the SQLite file of ``data_dir``.

    Raises
    ------
    ConfigError
        If neither is given.
    """
    if database_url:
        return database_url
    if data_dir is None:
        raise ConfigError("give --data-dir (or CPRIM_DATA_DIR), or --database-url")
    return default_url(data_dir)


def open_registry(
    data_dir: Path,
    database_url: str | None = None,
    *,
    migrate: bool = True,
    wait_s: float = 0.0,
    stop: threading.Event | None = None,
) -> Registry:
    """The registry of ``data_dir``; migrated to head unless ``migrate`` is false.

    Parameters
    ----------
    wait_s
        Keep retrying an unreachable database for this long (0: fail at once).
    stop
        Give up waiting when this is set.

    Raises
    ------
    DatabaseUnavailableError
        If the database stays unreachable.
    ConfigError
        If the URL is invalid.
    """
    data_dir.mkdir(parents=True, exist_ok=True)
    url = resolve_url(data_dir, database_url)
    database = Database(url)
    deadline_s = time.monotonic() + wait_s
    while migrate:
        try:
            upgrade(database)
            break
        except DatabaseUnavailableError as exc:
            if time.monotonic() >= deadline_s or (stop is not None and stop.is_set()):
                database.close()
                raise
            logger.warning("registry: %s; retrying", exc)
            time.sleep(1.0)
    return Registry(data_dir=data_dir, database=database, catalog=Catalog(url, create=False))


__all__ = ["Registry", "open_registry", "resolve_url"]
