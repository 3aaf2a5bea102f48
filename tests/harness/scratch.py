"""Scratch PostgreSQL databases for tests and benchmarks: made fresh, dropped after.

>>> with scratch_database("postgresql://postgres@127.0.0.1:5432/test") as url:
...     ...  # url names an empty database cprim_scratch_<random>

The server URL names any database the role may connect to (``test`` here); the scratch
database is created from it with ``CREATE DATABASE`` and dropped, with any connection still
open to it, with ``DROP DATABASE ... WITH (FORCE)`` (PostgreSQL 13+).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from sqlalchemy.engine import make_url

#: The PostgreSQL of this machine and of CI (trust authentication); another one with
#: ``CPRIM_SCRATCH_POSTGRES_URL``.
DEFAULT_SERVER_URL = os.environ.get(
    "CPRIM_SCRATCH_POSTGRES_URL", "postgresql://postgres@127.0.0.1:5432/test"
)


def _connect(url: str) -> Any:
    import psycopg  # noqa: PLC0415 - only where PostgreSQL is used

    parsed = make_url(url)
    return psycopg.connect(
        host=parsed.host or "127.0.0.1",
        port=parsed.port or 5432,
        user=parsed.username or "postgres",
        password=parsed.password,
        dbname=parsed.database or "postgres",
        autocommit=True,
        connect_timeout=5,
    )


def reachable(server_url: str | None = None) -> str | None:
    """``None`` if the server answers, else why not (one line)."""
    try:
        with _connect(server_url or DEFAULT_SERVER_URL) as connection:
            connection.execute("SELECT 1")
    except Exception as exc:  # noqa: BLE001 - any failure means "not reachable", with why
        return " ".join(str(exc).split()) or type(exc).__name__
    return None


@contextmanager
def scratch_database(
    server_url: str = DEFAULT_SERVER_URL, prefix: str = "cprim_scratch"
) -> Iterator[str]:
    """A new, empty database on the server of ``server_url``; its URL. Dropped on exit."""
    name = f"{prefix}_{uuid.uuid4().hex[:12]}"
    with _connect(server_url) as connection:
        connection.execute(f'CREATE DATABASE "{name}"')
    url = make_url(server_url).set(database=name).render_as_string(hide_password=False)
    try:
        yield url
    finally:
        with _connect(server_url) as connection:
            connection.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


__all__ = ["DEFAULT_SERVER_URL", "reachable", "scratch_database"]
