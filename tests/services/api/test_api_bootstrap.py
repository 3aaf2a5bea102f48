"""Start-up that cannot brick: CPRIM_ADMIN_TOKEN revoked, rotated, empty or weak (live servers).

On SQLite and PostgreSQL (the revoked token's row is what made the unique constraint fire).
A database "as an earlier server left it" is made in the test's process with the two functions
a server's start-up runs (``upgrade``, ``bootstrap_token``); the server under test is always a
live one.
"""

import hashlib
import os
import sqlite3
import subprocess
import uuid

import httpx
import pytest
from api_helpers import assert_error
from harness.launch import CPRIM, ServerProcess
from helpers import STARTUP_TIMEOUT_S, wait_until

from cprim.services.registry.database import Database
from cprim.services.registry.migrate import upgrade
from cprim.services.registry.tokens import bootstrap_token


def _secret() -> str:
    return "bootstrap-" + uuid.uuid4().hex


@pytest.fixture(params=["sqlite", "postgresql"])
def database_flags(request):
    if request.param == "sqlite":
        return []
    return ["--database-url", request.getfixturevalue("postgres_url")]


def _serve(data_dir, flags, secret, name):
    server = ServerProcess(
        data_dir,
        flags=[*flags, "--no-worker"],
        env={"CPRIM_ADMIN_TOKEN": secret, "CPRIM_TOKEN_CACHE_S": "0"},
        name=name,
    )
    return server.start(timeout_s=STARTUP_TIMEOUT_S)


def _started_with(data_dir, flags, secret):
    """The database of ``data_dir`` (or ``--database-url``) as a server with ``secret`` left it."""
    database = Database.for_data_dir(data_dir, flags[1] if flags else None)
    try:
        upgrade(database)
        assert bootstrap_token(database, secret).outcome == "created"
    finally:
        database.close()


def _as(server, secret):
    return httpx.Client(
        base_url=server.url, headers={"Authorization": f"Bearer {secret}"}, timeout=30
    )


def test_a_revoked_bootstrap_token_stays_revoked_across_restarts(tmp_path, database_flags):
    first = _secret()
    server = _serve(tmp_path, database_flags, first, "serve-1")
    try:
        with _as(server, first) as admin:
            other = admin.post("/tokens", json={"scopes": ["admin"], "label": "ops"}).json()
            mine = next(t for t in admin.get("/tokens").json()["tokens"] if t["label"] != "ops")
            assert mine["label"] == "CPRIM_ADMIN_TOKEN"
            assert admin.delete(f"/tokens/{mine['id']}").status_code == 200
    finally:
        server.stop()
    server = _serve(tmp_path, database_flags, first, "serve-2")  # the same value again
    try:
        ready = httpx.get(server.url + "/readyz", timeout=10)
        assert ready.status_code == 200, ready.text
        step = ready.json()["steps"]["admin_token"]
        assert step.startswith(f"revoked (token {mine['id']})")
        with _as(server, first) as revoked:
            assert_error(revoked.get("/tokens"), 401, "unauthorized")
        with _as(server, other["token"]) as ops:
            assert ops.get("/tokens").status_code == 200
        assert httpx.get(server.url + "/healthz", timeout=10).status_code == 200
    finally:
        server.stop()
    log = server.output()
    assert "stays revoked" in log
    assert hashlib.sha256(first.encode()).hexdigest() not in log
    assert first not in log


def test_a_new_value_replaces_the_old_one(tmp_path, database_flags):
    old, new = _secret(), _secret()
    _started_with(tmp_path, database_flags, old)
    server = _serve(tmp_path, database_flags, new, "serve-new")
    try:
        step = httpx.get(server.url + "/readyz", timeout=10).json()["steps"]["admin_token"]
        assert step.startswith("ok (created")
        with _as(server, old) as stale:
            assert_error(stale.get("/tokens"), 401, "unauthorized")
        with _as(server, new) as admin:
            tokens = admin.get("/tokens").json()["tokens"]
        bootstrap = [t for t in tokens if t["label"] == "CPRIM_ADMIN_TOKEN"]
        assert len(bootstrap) == 2
        assert [t["revoked_at"] is None for t in bootstrap] == [False, True]
    finally:
        server.stop()
    server = _serve(tmp_path, database_flags, new, "serve-again")  # idempotent
    try:
        step = httpx.get(server.url + "/readyz", timeout=10).json()["steps"]["admin_token"]
        assert step.startswith("ok (kept")
    finally:
        server.stop()


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        ("", "is empty"),
        ("   ", "is empty"),
        ("short", "is 5 characters long: give at least 16"),
        ("a" * 40, "has only 1 different characters"),
        ("1234" * 8, "has only 4 different characters"),
    ],
)
def test_an_empty_or_weak_value_refuses_to_start_in_one_line(tmp_path, value, reason):
    done = subprocess.run(
        [*CPRIM, "serve", "--data-dir", str(tmp_path), "--port", "0"],
        env={**os.environ, "CPRIM_ADMIN_TOKEN": value},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("cprim: error: ")
    assert f"CPRIM_ADMIN_TOKEN {reason}" in lines[0]
    if value.strip():
        assert value not in lines[0]


def test_the_token_label_of_the_bootstrap_is_reserved(client):
    answer = client.post("/tokens", json={"scopes": ["admin"], "label": "CPRIM_ADMIN_TOKEN"})
    assert_error(answer, 422, "invalid_request", "label")


def test_readyz_names_a_failed_start_up_step(tmp_path):
    secret = _secret()
    _started_with(tmp_path, [], secret)
    database = tmp_path / "catalog.sqlite"
    with sqlite3.connect(database) as connection:  # as if a newer release had migrated it
        connection.execute("UPDATE alembic_version SET version_num = '9999_future'")
    server = ServerProcess(tmp_path, env={"CPRIM_ADMIN_TOKEN": secret}, name="serve-future")
    server.start(timeout_s=STARTUP_TIMEOUT_S, ready=False)
    try:

        def failed():
            answer = httpx.get(server.url + "/readyz", timeout=10)
            return answer if "failed" in answer.text else None

        answer = wait_until(failed, what="/readyz to name the failed step")
        error = assert_error(answer, 503, "not_ready", "migrate")
        assert error["message"].startswith("start-up step 'migrate' failed: ")
        assert "9999_future" in error["message"]
        assert httpx.get(server.url + "/healthz", timeout=10).status_code == 200
    finally:
        server.stop()
