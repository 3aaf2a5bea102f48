"""Databases for the registry tests: a SQLite file, and a scratch PostgreSQL database.

PostgreSQL is the one on 127.0.0.1:5432 (``test`` database, trust authentication). If it
cannot be reached the PostgreSQL tests are skipped, except under ``CI=true``, where they fail.
"""

import os

import pytest

from services.registry.database import Database
from services.registry.migrate import upgrade
from services.registry.scratch import DEFAULT_SERVER_URL, reachable, scratch_database


def require_postgres() -> None:
    why = reachable()
    if why is None:
        return
    message = f"PostgreSQL at {DEFAULT_SERVER_URL} is unreachable: {why}"
    if os.environ.get("CI") == "true":
        pytest.fail(f"{message} (CI=true: the PostgreSQL tests must run)")
    pytest.skip(message)


@pytest.fixture
def postgres_url():
    require_postgres()
    with scratch_database(prefix="cprim_test") as url:
        yield url


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path):
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'catalog.sqlite'}"
    return request.getfixturevalue("postgres_url")


@pytest.fixture
def database(database_url):
    db = Database(database_url)
    upgrade(db)
    yield db
    db.close()
