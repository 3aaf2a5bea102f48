"""The catalog of logs on a real SQLite file (PostgreSQL when its driver is installed)."""

from __future__ import annotations

import importlib.util
import threading
import uuid

import pytest

from cprim.services.registry import Catalog, TeachEvent
from cprim.services.registry.errors import CatalogError, LogNotFoundError

POSTGRES_URL = "postgresql://postgres@127.0.0.1:5432/test"
HAVE_PSYCOPG = importlib.util.find_spec("psycopg") is not None


@pytest.fixture(params=["sqlite", "postgresql"])
def catalog(request, tmp_path):
    """A catalog on a SQLite file, and on a scratch PostgreSQL database (``postgres_url`` of
    this directory's conftest: skipped when the server is unreachable)."""
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'catalog.sqlite'}"
    else:
        if not HAVE_PSYCOPG:
            pytest.skip("no PostgreSQL driver (psycopg) is installed")
        url = request.getfixturevalue("postgres_url")
    catalog = Catalog(url)
    yield catalog
    catalog.close()


def register(catalog, robot="robot_7", name=None, **fields):
    path = f"/data/{robot}/{name or uuid.uuid4().hex}.mcap"
    return catalog.register(robot=robot, path=path, **fields)


def test_register_get_update_list(catalog):
    first = register(catalog, name="a")
    assert first.status == "recording"
    assert first.created_at.tzinfo is not None
    assert catalog.get(first.id) == first
    second = register(catalog, robot="robot_8", name="b")
    closed = catalog.update(
        first.id,
        status="closed",
        start_ns=1_700_000_000_000_000_000,
        end_ns=1_700_000_010_000_000_000,
        topics={"/robot_7/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped"},
        message_counts={"/robot_7/ft_sensor/wrench": 1000},
        sha256="ab" * 32,
        size_bytes=12345,
    )
    assert closed.status == "closed"
    assert closed.end_ns == 1_700_000_010_000_000_000  # beyond int32, kept exactly
    assert closed.message_counts == {"/robot_7/ft_sensor/wrench": 1000}
    assert catalog.get(first.id) == closed
    assert catalog.find_by_path(first.path) == closed
    assert catalog.find_by_path("/nowhere.mcap") is None
    ids = {record.id for record in catalog.list()}
    assert {first.id, second.id} <= ids
    assert [r.id for r in catalog.list(robot="robot_8")] == [second.id]
    assert first.id in {r.id for r in catalog.list(status="closed")}
    assert second.id not in {r.id for r in catalog.list(status="closed")}
    assert len(catalog.list(limit=1)) == 1


def test_teach_events_per_log(catalog):
    log = register(catalog)
    other = register(catalog)
    events = [TeachEvent(20, "stop", "funnel"), TeachEvent(10, "start", "funnel")]
    assert catalog.add_teach_events(log.id, events) == 2
    catalog.add_teach_events(other.id, [TeachEvent(5, "discard")])
    assert catalog.teach_events(log.id) == sorted(events, key=lambda e: e.t_ns)
    assert catalog.teach_events(other.id) == [TeachEvent(5, "discard", "")]
    assert catalog.set_teach_events(log.id, [TeachEvent(30, "start", "groove")]) == 1
    assert catalog.teach_events(log.id) == [TeachEvent(30, "start", "groove")]


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda c, log: c.update(log.id, status="finished"), "status 'finished'"),
        (lambda c, log: c.update(log.id, colour="red"), "unknown log field(s) colour"),
        (lambda c, log: c.update("no-such-id", status="closed"), "no log no-such-id"),
        (lambda c, log: c.get("no-such-id"), "no log no-such-id"),
        (lambda c, log: c.add_teach_events(log.id, [TeachEvent(1, "pause")]), "'pause'"),
        (lambda c, log: c.add_teach_events("no-such-id", [TeachEvent(1, "start")]), "no log"),
        (lambda c, log: c.register(robot="r", path=log.path), "already registered"),
    ],
)
def test_bad_calls_are_one_line_catalog_errors(catalog, call, needle):
    log = register(catalog)
    with pytest.raises(CatalogError) as info:
        call(catalog, log)
    message = str(info.value)
    assert needle in message
    assert "\n" not in message


def test_missing_log_is_log_not_found(catalog):
    with pytest.raises(LogNotFoundError):
        catalog.get(str(uuid.uuid4()))


def test_threads_share_one_catalog(tmp_path):
    catalog = Catalog(f"sqlite:///{tmp_path / 'catalog.sqlite'}")
    errors = []

    def work(robot):
        try:
            for k in range(20):
                record = catalog.register(robot=robot, path=tmp_path / robot / f"{k}.mcap")
                catalog.update(record.id, status="closed")
                catalog.add_teach_events(record.id, [TeachEvent(k, "start")])
        except CatalogError as exc:  # pragma: no cover - the failure being tested for
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(f"robot_{n}",)) for n in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert len(catalog.list(status="closed")) == 80
    catalog.close()


def test_two_catalogs_on_one_sqlite_file_see_each_other(tmp_path):
    url = f"sqlite:///{tmp_path / 'catalog.sqlite'}"
    writer, reader = Catalog(url), Catalog(url)
    record = writer.register(robot="robot_7", path=tmp_path / "a.mcap")
    assert reader.get(record.id) == record
    writer.close()
    reader.close()


def test_unreachable_or_driverless_database_is_one_line_error(tmp_path):
    with pytest.raises(CatalogError) as info:
        Catalog(f"sqlite:///{tmp_path / 'missing-dir' / 'catalog.sqlite'}")
    assert "\n" not in str(info.value)
    if not HAVE_PSYCOPG:
        with pytest.raises(CatalogError, match="driver not installed"):
            Catalog(POSTGRES_URL)
        return
    with pytest.raises(CatalogError) as info:  # nothing listens on port 1
        Catalog("postgresql://postgres@127.0.0.1:1/test")
    assert "\n" not in str(info.value)


def test_paths_are_stored_absolute_and_files_found_by_hash(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with Catalog.for_data_dir(tmp_path) as catalog:
        log = catalog.register(robot="r1", path="logs/a.mcap", sha256="ab" * 32)
        assert log.path == str(tmp_path / "logs" / "a.mcap")
        assert catalog.find_by_path("logs/a.mcap") == log  # relative asks find it too
        assert catalog.find_by_sha256("ab" * 32) == log
        assert catalog.find_by_sha256("ab" * 32, robot="r2") is None
        assert catalog.update(log.id, path="logs/b.mcap").path == str(tmp_path / "logs" / "b.mcap")
        catalog.add_teach_events(log.id, [TeachEvent(t_ns=1, event="start")])
        catalog.delete(log.id)
        assert catalog.list() == []
        assert catalog.teach_events(log.id) == []


@pytest.mark.skipif(not HAVE_PSYCOPG, reason="no PostgreSQL driver (psycopg) is installed")
def test_services_starting_together_on_a_new_postgres_database_each_get_the_catalog(
    postgres_url,
):
    # An ingest and the API starting at once on a new database both create the tables; on
    # PostgreSQL an unserialised CREATE TABLE fails on the type's unique index
    # ("pg_type_typname_nsp_index"), seen in the fleet test on a loaded machine.
    barrier = threading.Barrier(6)
    failures: list[BaseException] = []
    opened: list[Catalog] = []

    def start() -> None:
        barrier.wait()
        try:
            opened.append(Catalog(postgres_url))
        except CatalogError as exc:
            failures.append(exc)

    threads = [threading.Thread(target=start) for _ in range(barrier.parties)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []
    assert len(opened) == barrier.parties
    log = register(opened[0])
    assert opened[-1].get(log.id).path == log.path  # one schema, seen by every service
    for catalog in opened:
        catalog.close()
