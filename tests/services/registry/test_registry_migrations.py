"""Alembic migrations: head matches the models, upgrades are idempotent, concurrent and adopt
a database the catalog made before any migration ran."""

import threading

from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import inspect

import cprim.services.registry.primitives  # noqa: F401 - the registry's tables on Base.metadata
from cprim.services.registry import Catalog
from cprim.services.registry.database import Database
from cprim.services.registry.migrate import current_revision, head_revision, upgrade
from cprim.services.registry.models import Base
from cprim.services.registry.tokens import create_token, list_tokens, lookup_token, revoke_token

TABLES = {
    "logs",
    "teach_events",
    "segments",
    "jobs",
    "primitives",
    "versions",
    "aliases",
    "executions",
    "tokens",
}


def test_head_matches_the_models(database):
    assert current_revision(database) == head_revision()
    with database.engine.connect() as connection:
        names = set(inspect(connection).get_table_names())
        differences = compare_metadata(MigrationContext.configure(connection), Base.metadata)
    assert names >= TABLES
    assert differences == []  # a model changed without a migration if this fails
    upgrade(database)  # idempotent
    assert current_revision(database) == head_revision()


def test_adopts_a_catalog_made_database_and_keeps_its_logs(database_url):
    catalog = Catalog(database_url)  # create_all: logs and teach_events, no alembic_version
    log = catalog.register(robot="robot_7", path="/data/robot_7/a.mcap", status="closed")
    catalog.close()
    database = Database(database_url)
    try:
        upgrade(database)
        assert current_revision(database) == head_revision()
        with Catalog(database_url, create=False) as again:
            assert again.get(log.id).robot == "robot_7"
    finally:
        database.close()


def test_concurrent_upgrades(database_url):
    errors = []
    start = threading.Barrier(3)

    def migrate():
        database = Database(database_url)
        try:
            start.wait()
            upgrade(database)
        except Exception as exc:  # noqa: BLE001 - collected and asserted below
            errors.append(exc)
        finally:
            database.close()

    threads = [threading.Thread(target=migrate) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    database = Database(database_url)
    assert current_revision(database) == head_revision()
    database.close()


def test_tokens_are_stored_hashed(database):
    token, info = create_token(database, ["primitives:read"], "robot 7")
    assert token.startswith("cprim_")
    assert len(token) > 40
    assert lookup_token(database, token).id == info.id
    assert lookup_token(database, token + "x") is None
    with database.engine.connect() as connection:
        dump = repr(connection.exec_driver_sql("SELECT * FROM tokens").fetchall())
    assert token not in dump
    assert token.removeprefix("cprim_") not in dump
    revoke_token(database, info.id)
    assert lookup_token(database, token) is None
    assert list_tokens(database)[0].revoked_at is not None
