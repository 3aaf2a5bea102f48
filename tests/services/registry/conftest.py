"""Databases for the registry tests: a SQLite file, or a scratch PostgreSQL database.

PostgreSQL is the one on 127.0.0.1:5432 (``test`` database, trust authentication). If it
cannot be reached the PostgreSQL tests are skipped, except under ``CI=true``, where they fail.
"""

import pytest

from cprim.services.registry.database import Database
from cprim.services.registry.migrate import upgrade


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
